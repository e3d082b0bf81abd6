#pragma once
// SIGTERM / SIGINT: stop the run cleanly (issue 10). The handler only
// records the signal number in a sig_atomic_t; the run loop reads it every
// guards.interval steps and max-reduces it over the ranks together with the
// stability guards (StabilityMonitor::check), so every rank stops at the
// same step, writes a final checkpoint and the results, and exits with
// 128 + the signal number (143 for SIGTERM, 130 for SIGINT). The handler is
// installed with SA_RESETHAND: a second signal kills the process at once.
namespace seeddem {

// Installs the handlers for SIGTERM and SIGINT (idempotent).
void install_stop_handlers();
// The signal received so far (0: none).
int stop_signal_received();

}  // namespace seeddem
