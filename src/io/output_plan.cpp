#include "io/output_plan.hpp"

#include <algorithm>
#include <cmath>

#include "core/step_count.hpp"

namespace seeddem {

namespace {
// Interval (s) -> steps; 0 stays 0 ("only first and last step").
long long every_steps(double interval, double dt) {
  if (interval <= 0) return 0;
  return interval_steps(interval, dt);
}
}  // namespace

OutputPlan parse_output_plan(const InputNode& root, double dt) {
  OutputPlan plan;
  const std::optional<InputNode> out = root.optional_child("output");
  if (!out) {
    plan.snapshot_every = every_steps(plan.snapshot_interval, dt);
    plan.vtk_every = every_steps(plan.vtk_interval, dt);
    plan.checkpoint_every = every_steps(plan.checkpoint_interval, dt);
    return plan;
  }
  plan.snapshot_interval =
      out->in_range("snapshot_interval", plan.snapshot_interval, 0.0, 1e30, false, true);
  plan.hdf5 = out->boolean("snapshots", true);
  plan.compression = static_cast<int>(out->integer_in("compression", plan.compression, 0, 9));

  if (const std::optional<InputNode> vtk = out->optional_child("vtk")) {
    plan.vtk = vtk->boolean("enabled", true);
    plan.vtk_interval = vtk->in_range("interval", plan.snapshot_interval, 0.0, 1e30, false, true);
    if (vtk->has("fields")) {
      plan.vtk_fields = vtk->strings("fields");
      for (const std::string& f : plan.vtk_fields)
        if (std::find(kVtkFields.begin(), kVtkFields.end(), f) == kVtkFields.end()) {
          std::string known;
          for (const std::string& k : kVtkFields) known += (known.empty() ? "" : ", ") + k;
          vtk->fail("fields", "'" + f + "' is not one of " + known);
        }
    }
    vtk->finish();
  } else {
    plan.vtk_interval = plan.snapshot_interval;
  }

  if (const std::optional<InputNode> cp = out->optional_child("checkpoint")) {
    plan.checkpoint_interval =
        cp->in_range("interval", plan.checkpoint_interval, 0.0, 1e30, false, true);
    // (4294967296 became 0 through the int; 1 to 10^6 is what a disk holds.)
    const long long keep = cp->integer_in("keep", plan.checkpoints_kept, 1, 1000000);
    plan.checkpoints_kept = static_cast<int>(keep);
    cp->finish();
  }
  out->finish();
  plan.snapshot_every = every_steps(plan.snapshot_interval, dt);
  plan.vtk_every = every_steps(plan.vtk_interval, dt);
  plan.checkpoint_every = every_steps(plan.checkpoint_interval, dt);
  return plan;
}

}  // namespace seeddem
