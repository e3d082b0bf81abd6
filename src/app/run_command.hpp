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
  // --restart-anyway: continue a checkpoint of another scene or other
  // overrides (a warning lists the differences; docs/output.md).
  bool restart_anyway = false;
  int ranks = 0;  // check --ranks N: also the wall time on N ranks (0: not asked)
};
// `seeddem run`: returns the process exit code (0 ok, 2 bad input, an
// invalid checkpoint or an incompatible restart, 3 output failure: disk
// full, folder unwritable, 4 guard stop).
int run_command(const RunOptions& opt);
// `seeddem check`: validates and prints the derived quantities and the
// expected cost (core/cost_estimate.hpp).
int check_command(const RunOptions& opt);
}  // namespace seeddem
