// libFuzzer harness: a scene file through the whole input path of
// `seeddem check` (InputNode::load, build_scene: parse, validate, build the
// particles and walls), without a run. Only what the command line maps to
// exit 2 (InputError, std::invalid_argument) is a correct refusal; any
// other exception would be exit 1 for a user's mistake (issue 23) and
// aborts here, as do a crash, a sanitizer report and a hang (-timeout).
#include <mpi.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <stdexcept>
#include <string>

#include "io/input_tree.hpp"
#include "scenes/scene.hpp"

namespace {
std::string g_path;
}

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  MPI_Init(argc, argv);
  g_path = "/dev/shm/seeddem_fuzz_scene_" + std::to_string(::getpid()) + ".yaml";
  std::atexit([] { std::remove(g_path.c_str()); });  // not after a crash (kept for the report)
  // The input check's memory bound (scenes/scene_common.cpp) at 256 MB, so
  // a mutated count is refused like a scene too big for the machine, not
  // run out to -rss_limit_mb or -timeout.
  ::setenv("SEEDDEM_MEMORY_LIMIT", "268435456", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream f(g_path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const seeddem::InputNode root = seeddem::InputNode::load(g_path, {});
    auto scene = seeddem::build_scene(root, MPI_COMM_SELF);
  } catch (const seeddem::InputError&) {
    // refused with exit 2: fine
  } catch (const std::invalid_argument&) {
    // (also exit 2 in run_command.cpp's load_scene)
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_scene: not an input error (the CLI would exit 1): %s\n", e.what());
    std::abort();
  }
  return 0;
}
