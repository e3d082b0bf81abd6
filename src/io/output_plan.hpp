#pragma once
// What a run writes and how often: the `output:` mapping of a scene file
// (docs/input.md, docs/output.md). Intervals are given in simulated seconds
// and turned into step counts once the time step is known.
#include <string>
#include <vector>

#include "io/input_tree.hpp"

namespace seeddem {

struct OutputPlan {
  // results.h5: particle snapshots (the time series is always written).
  bool hdf5 = true;
  double snapshot_interval = 0.05;  // s; 0: only the first and the last step
  long long snapshot_every = 0;     // steps (0: none between first and last)
  int compression = 1;              // deflate level 0..9 for snapshot datasets (0: none)
  // Each snapshot's particle contacts (pairs, force, overlap) in
  // /snapshots/step_*/contacts and contacts.xdmf (force chains in ParaView).
  bool contacts = false;

  // The ParaView series (vtk/ + series.pvd).
  bool vtk = true;
  double vtk_interval = 0.05;  // s
  long long vtk_every = 0;     // steps
  // Point arrays written for every particle (a subset of kVtkFields).
  std::vector<std::string> vtk_fields{"id", "radius", "velocity", "rank", "material"};

  // Restart checkpoints (checkpoints/checkpoint_<step>.h5).
  double checkpoint_interval = 0.1;  // s; 0: only at the end of the run
  long long checkpoint_every = 0;    // steps
  int checkpoints_kept = 2;          // the newest N are kept, older ones removed
};

// Every VTK point array the writer knows.
inline const std::vector<std::string> kVtkFields{"id",       "radius",           "velocity", "rank",
                                                 "material", "angular_velocity", "force"};

// Reads the optional `output` mapping of `root` (marks it used; rejects
// unknown keys) and derives the step counts from the time step dt (s).
// default_vtk_interval > 0: the VTK interval when the input gives neither
// vtk.interval nor snapshot_interval (a scene's own, e.g. the tray's
// vibration period); else the snapshot interval.
OutputPlan parse_output_plan(const InputNode& root, double dt, double default_vtk_interval = 0);

// What a run will write, for `seeddem check` (issue 25: a user should see a
// 100 GB output before it fills the disk). Counts of writes follow the
// plan (first and last step included); bytes per particle are the raw
// sizes of what is written (snapshot datasets before compression: an upper
// bound), times the measured overheads stated in output_plan.cpp.
struct OutputVolume {
  long long snapshots = 0, vtk_frames = 0, checkpoints_written = 0;
  double results_bytes = 0, vtk_bytes = 0, checkpoint_bytes = 0;  // on disk at the end
  double total() const { return results_bytes + vtk_bytes + checkpoint_bytes; }
};
OutputVolume estimate_output_volume(const OutputPlan& plan, long long steps, double particles,
                                    double sub_spheres);

}  // namespace seeddem
