#pragma once
// Parallel HDF5 output: the run's results.h5 and the restart checkpoints.
// Layout and the reasons behind it: docs/output.md.
//
// Every function here is collective over the communicator it is given (all
// ranks call it with the same arguments), because parallel HDF5 requires
// every rank to take part in each file open, dataset creation and extent
// change. Particle data are written by all ranks through MPI-IO; time series
// by rank 0 inside the same collective calls (the other ranks select
// nothing). <hdf5.h> stays in the .cpp so nothing else sees HDF5 types.
#include <mpi.h>

#include <map>
#include <string>
#include <vector>

#include "core/material.hpp"
#include "engine/simulation.hpp"
#include "io/checkpoint_validation.hpp"
#include "io/output_error.hpp"
#include "io/series_table.hpp"
#include "io/xdmf_index.hpp"

namespace seeddem {

// What identifies a run: stored as attributes of results.h5 and checkpoints.
struct RunInfo {
  std::string scene_name, scene_type;
  std::string input_file;              // path as given
  std::string input_text;              // the scene file verbatim
  std::vector<std::string> overrides;  // --set arguments
  std::string code_version, git;
  int ranks = 1;
  std::vector<Material> materials;  // as built from the input (before any staging)
  long long particles = 0;          // inserted by the scene
  // 1 + the largest global id the scene handed out (ids are not dense: a
  // scene may drop particles it inserted, e.g. the metering box); 0: taken
  // from the particles at each checkpoint.
  long long gid_limit = 0;
  double dt = 0;
  std::vector<std::string> wall_names;    // column order of the wall series
  std::vector<std::string> region_names;  // "wall/region", order of region_force
  // Non-spherical shapes of the scene (empty for spheres): written once per
  // results.h5 and into every checkpoint (/shapes), and compared on restart.
  ShapeTable shapes;
  // The built scene's gravity and domain (compared on restart; the
  // checkpoint takes them from the Simulation's configuration).
  Vec3 gravity = Vec3::Zero(), domain_lo = Vec3::Zero(), domain_hi = Vec3::Zero();
};

// Byte and time counters for the cost report.
struct OutputCost {
  double seconds = 0;  // wall time inside output calls (rank 0's clock)
  double bytes = 0;    // payload bytes handed to HDF5 / VTK (all ranks)
};

// results.h5. Opened, written and closed at every write, so that between
// writes the file on disk is always complete (a killed run leaves a
// readable file with every snapshot written before the kill).
class ResultsFile {
 public:
  // Creates `path` (replacing an old file). With `resume_step >= 0` (a
  // restarted run) an existing readable file is kept and snapshots after
  // `resume_step` are removed; an unreadable one, or one whose write was
  // under way when the run was stopped (`path.writing` exists), is renamed
  // to `path.damaged` and a new file started.
  ResultsFile(MPI_Comm comm, std::string path, const RunInfo& info, int compression,
              long long resume_step = -1);
  // One particle snapshot, rows ordered by global id.
  void write_snapshot(const Simulation& sim);
  // Brings /timeseries/<table> up to date: appends the rows written since
  // the last call (all rows the first time). Data are taken from rank 0.
  void write_series(const std::vector<SeriesTable>& tables);
  // Writes a scene's end-of-run results as /<group>/<table>/<column>, each
  // column a dataset with its `unit` attribute and each table's column order
  // in its `columns` attribute; a second call rewrites them. Rank 0's tables
  // are written (the others may pass none); nothing if rank 0 has none.
  void write_results(const std::string& group, const std::vector<SeriesTable>& tables);
  const std::string& path() const { return path_; }
  const OutputCost& cost() const { return cost_; }
  // output.contacts: each snapshot also gets /contacts (the recorded
  // step's touching pairs, Simulation::owned_contacts) and contacts.xdmf.
  void set_contacts(bool on) { contacts_ = on; }

 private:
  // `path.writing` marks a write under way (see hdf5_output.cpp).
  std::string marker_path() const { return path_ + ".writing"; }
  class WriteMarker {
   public:
    explicit WriteMarker(const ResultsFile& f);
    ~WriteMarker();
    WriteMarker(const WriteMarker&) = delete;
    WriteMarker& operator=(const WriteMarker&) = delete;

   private:
    const ResultsFile& file_;
    int exceptions_;
  };

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::string path_;
  int compression_ = 1;
  long long kill_in_write_step_ = -1;                // test hook, see the constructor
  std::map<std::string, std::size_t> rows_written_;  // "table/column" -> rows on disk
  std::vector<double> send_, recv_;                  // snapshot scratch (kept between calls)
  OutputCost cost_;
  // results.xdmf (io/xdmf_index.hpp): the snapshots in the file, rewritten
  // by rank 0 after each snapshot so that ParaView opens the results.
  std::vector<XdmfSnapshot> index_;
  bool shaped_ = false;
  void write_index() const;
  bool contacts_ = false;
};

// Reads every table under `group` of an HDF5 file written by ResultsFile
// (e.g. "timeseries" or a scene's results group), serially (no MPI: for
// `seeddem analyze` on rank 0). Throws OutputError naming the file and the
// group if either is missing or unreadable.
std::vector<SeriesTable> read_result_tables(const std::string& path, const std::string& group);

// ---- checkpoints -----------------------------------------------------------

// The checkpoint layout (kCheckpointLayout) and the validation of a
// checkpoint before any of it is read: io/checkpoint_validation.hpp.

// Everything a run needs beyond the Simulation to continue.
struct RunState {
  std::vector<SeriesTable> series;                          // time series so far
  std::map<std::string, std::vector<double>> scene_state;   // Scene::save_state
  std::map<std::string, std::vector<double>> output_state;  // e.g. the VTK series entries
};

struct CheckpointHeader {
  int layout = 0;
  std::string code_version, git, scene_name, scene_type;
  long long step = 0;
  double time = 0, dt = 0;
  long long particles = 0;  // in the checkpoint (after any losses)
  long long inserted = 0;   // inserted by the scene that wrote it (factories included)
  long long factory = 0;    // of them, by factories during the run (0: none, or older)
  long long gid_limit = 0;  // RunInfo::gid_limit of its run (0: not recorded)
  int ranks = 0;
  std::vector<Material> materials;
  ShapeTable shapes;  // /shapes of the checkpoint (empty: a sphere checkpoint)
  // The run that wrote it: its scene file text and --set overrides, its
  // walls and "wall/region" names (issue 23: compared on restart).
  std::string input_scene;
  std::vector<std::string> overrides, wall_names, region_names;
  // Recorded since issue 23 (false in older checkpoints).
  bool has_gravity = false, has_domain = false;
  Vec3 gravity = Vec3::Zero(), domain_lo = Vec3::Zero(), domain_hi = Vec3::Zero();
};

// Writes `path` atomically: to `path.tmp`, closed, fsync'ed, then renamed.
// Particles are written in rank order (each rank one hyperslab at its
// MPI_Exscan offset); contact history once per contact.
void write_checkpoint(MPI_Comm comm, const std::string& path, const Simulation& sim,
                      const RunInfo& info, const RunState& state, OutputCost* cost = nullptr);
// Reads the attributes only (every rank). Call validate_checkpoint first.
CheckpointHeader read_checkpoint_header(MPI_Comm comm, const std::string& path);
// Why `h` cannot continue the run described by `info` (none if it can):
// every difference that no restart can bridge (layout, scene type,
// inserted particle count, materials, shapes, time step); the scene's
// identity (name, gravity, input text, overrides) is compared by
// compare_with_checkpoint (io/restart_identity.hpp).
std::vector<std::string> checkpoint_incompatibilities(const CheckpointHeader& h,
                                                      const RunInfo& info);
// The same joined with "; " ("" if it can).
std::string checkpoint_incompatibility(const CheckpointHeader& h, const RunInfo& info);
// Loads particles (each rank reads one block; setup() migrates them to
// their owners), contact history, wall poses, time and step into `sim`
// (before sim.setup()) and returns the run state.
RunState read_checkpoint(MPI_Comm comm, const std::string& path, Simulation& sim);

// Resolves `--restart` arguments: a file the user names is the checkpoint
// (whatever its name; validate_checkpoint then accepts or refuses it);
// results.h5 or an output folder (or its checkpoints/ folder) mean the
// newest complete checkpoint_<step>.h5 in its checkpoints/ folder, or the
// one of STEP given as `PATH:STEP` (STEP: digits, below 2^63). Throws
// OutputError.
std::string resolve_restart(const std::string& spec);

}  // namespace seeddem
