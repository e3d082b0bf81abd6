#pragma once
// Everything `seeddem run` writes while it runs: results.h5 (snapshots and
// time series), the VTK series and the restart checkpoints, at the
// intervals of the scene's `output` mapping; and the restart itself.
// Layout: docs/output.md.
#include <mpi.h>

#include <functional>
#include <string>
#include <vector>

#include "io/hdf5_output.hpp"
#include "io/vtk_output.hpp"
#include "scenes/scene.hpp"

namespace seeddem {

// A run stopped by an output condition all ranks agree on (disk nearly
// full): the caller exits with code 3 after the message.
class OutputStop : public std::runtime_error {
 public:
  explicit OutputStop(const std::string& what) : std::runtime_error(what) {}
};

// The identity of a run (collective: counts the scene's particles). Call
// after the scene is built and before setup().
RunInfo make_run_info(Scene& scene, const std::string& input_file,
                      const std::vector<std::string>& overrides);

// Restores a run from `checkpoint` into `scene` (before setup()): checks
// compatibility (throws InputError naming every difference), loads the
// simulation state, the time series, the signals and the scene's state.
// Returns the output state stored with the checkpoint. The checkpoint must
// have passed validate_checkpoint (io/checkpoint_validation.hpp) and, for
// a run of the command line, compare_with_checkpoint (run_command does
// both before the scene is built); a scene's load_state may still throw on
// some ranks only, so callers agree on failure (throw_if_any_failed).
RunState restore_run(Scene& scene, const RunInfo& info, const std::string& checkpoint);

class RunOutput {
 public:
  // Collective. `resume` is the restored state of a restarted run (or
  // nullptr); its step is the sim's step at construction.
  RunOutput(MPI_Comm comm, std::string out_dir, Scene& scene, RunInfo info, const RunState* resume);
  // Collective, after every Scene::sample(): records wall poses and region
  // forces on the same time axis.
  void record_sample();
  // Collective, after step `step` (and once at the start of a fresh run):
  // writes what is due at this step; `last` forces every kind of output.
  void after_step(long long step, bool last);
  // Collective, at a stop signal after step `step`: the final checkpoint
  // first (a SIGKILL after mpirun's grace period then still leaves it
  // whole), then everything a last step writes. Returns the seconds the
  // checkpoint took (rank 0's clock).
  double stop_at(long long step);
  // Collective: bytes summed over all ranks, wall time of rank 0 (every
  // output call is collective, so rank 0 waits for the slowest).
  OutputCost total_cost() const;
  const std::string& last_checkpoint() const { return last_checkpoint_; }
  const std::string& results_path() const { return results_path_; }
  // The run's totals so far (wall time, particle-steps, guard maxima, ...;
  // run_command's layout), stored with every checkpoint as "run.totals" so
  // that a restarted run's summary covers the whole run. Called on every
  // rank (it may be collective); rank 0's value is stored.
  std::function<std::vector<double>()> run_totals;

 private:
  MPI_Comm comm_;
  int rank_ = 0;
  std::string out_dir_;
  Scene& scene_;
  RunInfo info_;
  const OutputPlan plan_;
  std::unique_ptr<ResultsFile> results_;
  std::unique_ptr<VtkSeries> vtk_;
  std::string results_path_, last_checkpoint_;
  OutputCost checkpoint_cost_;
  double seconds_ = 0;  // wall time inside this class (this rank)
  // Rows recorded at every sample (rank 0): wall position (W x 3),
  // rotation (W x 9), region forces (regions x 3).
  std::vector<double> wall_position_, wall_rotation_, region_force_;

  std::vector<SeriesTable> tables() const;
  void write_checkpoint_now();
  void write_due(long long step, bool last, bool checkpoint);
  void check_free_space(double bytes_needed, const char* what) const;
};

}  // namespace seeddem
