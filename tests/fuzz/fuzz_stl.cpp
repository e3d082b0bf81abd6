// libFuzzer harness: bytes as an STL file through read_stl (the layout
// checks, then VTK's reader and the degenerate-triangle filter).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

#include "io/stl_reader.hpp"

namespace {
std::string g_path;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_path = "/dev/shm/seeddem_fuzz_stl_" + std::to_string(::getpid()) + ".stl";
  std::atexit([] { std::remove(g_path.c_str()); });  // not after a crash (kept for the report)
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream f(g_path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    seeddem::read_stl(g_path, 1.0);
  } catch (const seeddem::StlError&) {
    // refused (the scene reports it at the wall's `file` key, exit 2)
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_stl: not an STL error: %s\n", e.what());
    std::abort();
  }
  return 0;
}
