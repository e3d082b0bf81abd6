#pragma once
// Does a checkpoint belong to the run the command describes? (issue 23)
// `seeddem run --restart` compares the checkpoint's record of its run (the
// scene file text and --set overrides it was started with, scene name,
// gravity, domain, walls, regions, materials, shapes, particle count, time
// step) with the scene built from the command's input. Rules: docs/output.md,
// "Restart: what may change".
#include <string>
#include <vector>

#include "io/hdf5_output.hpp"

namespace seeddem {

struct RestartComparison {
  // Cannot work even with --restart-anyway (particle count, materials,
  // shapes, walls and regions, time step, layout, scene type).
  std::vector<std::string> refused;
  // Another scene or other overrides: refused unless --restart-anyway.
  std::vector<std::string> changed;
  // What a restart may change (simulation.duration, guards.*, output.*,
  // *.output_dir): reported, never refused.
  std::vector<std::string> allowed;
};

// Every difference between the checkpoint `h` and the run `info` (built
// from the command's scene file and its effective overrides). Every rank
// reaches the same verdict (same inputs).
RestartComparison compare_with_checkpoint(const CheckpointHeader& h, const RunInfo& info);

// Whether `key` (a dotted input path, e.g. "simulation.duration") may take
// another value in a restarted run without --restart-anyway.
bool restart_may_change(const std::string& key);

// The overrides that differ between the checkpoint's run (`before`) and
// the command (`now`), one line each ("--set KEY: ..."); keys that
// restart_may_change are left out.
std::vector<std::string> override_differences(const std::vector<std::string>& before,
                                              const std::vector<std::string>& now);

}  // namespace seeddem
