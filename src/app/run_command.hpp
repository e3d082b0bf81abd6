#pragma once
#include <string>
#include <vector>

namespace seeddem {
struct RunOptions {
  std::string scene_file;
  std::vector<std::string> overrides;
  std::string out_dir;  // empty: out/<scene name>/
  bool quiet = false;
  std::string restart;  // --restart CHECKPOINT | RESULTS.h5[:STEP] | DIR[:STEP]
  int ranks = 0;        // check --ranks N: also the wall time on N ranks (0: not asked)
};
// `seeddem run`: returns the process exit code (0 ok, 2 bad input or
// incompatible restart, 3 output failure: disk full, folder unwritable).
int run_command(const RunOptions& opt);
// `seeddem check`: validates and prints the derived quantities and the
// expected cost (core/cost_estimate.hpp).
int check_command(const RunOptions& opt);
}  // namespace seeddem
