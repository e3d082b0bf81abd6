#include "app/stop_signal.hpp"

#include <csignal>

namespace seeddem {

namespace {
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int sig) { g_signal = sig; }
}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  // No SA_RESTART needed: the loop does not block in system calls that a
  // signal should interrupt. SA_RESETHAND: a second signal is fatal.
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}

int stop_signal_received() { return static_cast<int>(g_signal); }

}  // namespace seeddem
