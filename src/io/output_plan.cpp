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

OutputPlan parse_output_plan(const InputNode& root, double dt, double default_vtk_interval) {
  OutputPlan plan;
  if (default_vtk_interval > 0) plan.vtk_interval = default_vtk_interval;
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
  plan.contacts = out->boolean("contacts", false);
  if (plan.contacts && !plan.hdf5)
    out->fail("contacts", "needs the snapshots (output.snapshots: true): they are written there");

  if (const std::optional<InputNode> vtk = out->optional_child("vtk")) {
    plan.vtk = vtk->boolean("enabled", true);
    plan.vtk_interval = vtk->in_range(
        "interval",
        default_vtk_interval > 0 && !out->has("snapshot_interval") ? default_vtk_interval
                                                                   : plan.snapshot_interval,
        0.0, 1e30, false, true);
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
  } else if (!(default_vtk_interval > 0) || out->has("snapshot_interval")) {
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

namespace {
// Writes of an every-N schedule over `steps` (the first and last step too).
long long writes(long long every, long long steps) {
  if (every <= 0) return steps > 0 ? 2 : 1;
  return steps / every + 1 + (steps % every != 0 ? 1 : 0);
}
}  // namespace

OutputVolume estimate_output_volume(const OutputPlan& plan, long long steps, double particles,
                                    double sub_spheres) {
  OutputVolume v;
  // results.h5 snapshot per particle: position, velocity, angular velocity,
  // force (3 doubles each), radius, id (8 B), material, rank (4 B).
  constexpr double kSnapshotBytes = 4 * 24 + 8 + 8 + 4 + 4;
  if (plan.hdf5) {
    v.snapshots = writes(plan.snapshot_every, steps);
    v.results_bytes = static_cast<double>(v.snapshots) * particles * kSnapshotBytes;
    // Contacts: id, lines (2 x 8 B), two centres (48 B), force (24 B),
    // normal force and overlap (16 B) each; a packed bed's coordination
    // number of about 6 gives 3 contacts a particle (an upper bound for a
    // loose or flowing one).
    constexpr double kContactBytes = 32 + 48 + 24 + 16, kContactsPerParticle = 3;
    if (plan.contacts)
      v.results_bytes += static_cast<double>(v.snapshots) * particles * kContactsPerParticle *
                         kContactBytes;
  }
  if (plan.vtk) {
    // Inline base64 of zlib blocks: zlib's gain on the arrays about offsets
    // base64's 4/3, so about the raw array bytes; + the sub-spheres' block
    // (position, radius, velocity, material: 64 B) of clumps. Measured:
    // inputs/demo.yaml (3000 spheres, 18 frames) 3.76 MB, 70 B a particle
    // a frame against 72 B from this rule.
    double raw = 24;  // the points: 3 doubles
    for (const std::string& f : plan.vtk_fields)
      raw += (f == "velocity" || f == "angular_velocity" || f == "force") ? 24
             : (f == "rank" || f == "material")                           ? 4
                                                                          : 8;
    v.vtk_frames = writes(plan.vtk_every, steps);
    v.vtk_bytes = static_cast<double>(v.vtk_frames) * (particles * raw + sub_spheres * 64);
  }
  // A checkpoint: ~0.5 MB of file and scene metadata + ~200 B a particle
  // (state and contact history; measured: 481 kB for the 50-sphere test
  // scene, 1.08 MB for inputs/demo.yaml's 3000 settled spheres); `keep`
  // of them stay on disk.
  // (checkpoints: not at step 0)
  v.checkpoints_written = plan.checkpoint_every <= 0 ? 1
                                                     : steps / plan.checkpoint_every +
                                                           (steps % plan.checkpoint_every != 0);
  const long long kept = std::min<long long>(v.checkpoints_written, plan.checkpoints_kept);
  v.checkpoint_bytes = static_cast<double>(kept) * (particles * 200 + 5e5);
  return v;
}

}  // namespace seeddem
