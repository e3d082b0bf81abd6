#pragma once
// A scene turns a validated input into a ready Simulation plus what the run
// needs to know (duration, step, what to report). Scene types are registered
// by name (`scene.type` in the input): generic boxes/meshes now; the tray and
// the metering plate add their machines, sensors and metrics.
#include <mpi.h>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/clump_fill.hpp"
#include "core/cost_estimate.hpp"
#include "engine/particle_factory.hpp"
#include "engine/simulation.hpp"
#include "engine/soft_start.hpp"
#include "engine/stability_monitor.hpp"
#include "io/input_tree.hpp"
#include "io/output_plan.hpp"
#include "io/series_table.hpp"

namespace seeddem {

struct RunPlan {
  OutputPlan output;  // the `output` mapping (io/output_plan.hpp)
  std::string name;
  std::string type;
  double duration = 0;     // s
  double dt = 0;           // s
  double rayleigh_dt = 0;  // s, of the stiffest smallest particle
  long long steps = 0;
  long long thermo_every = 0;      // steps between time-series samples
  double settled_at = -1;          // s: time at which the settled bed is measured (-1: none)
  double average_from = 0;         // s: start of the averaging window for metrics
  double estimated_memory = 0;     // bytes
  StabilityLimits guards;          // the `guards` mapping (engine/stability_monitor.hpp)
  SoftStartPlan soft_start;        // the `soft_start` mapping (engine/soft_start.hpp)
  double max_insertion_speed = 0;  // m/s, fastest insertion velocity (for the speed guard)
  // Per insertion: its bodies and their contact shape (the expected cost of
  // `seeddem check`, core/cost_estimate.hpp).
  std::vector<BodyGroup> body_groups;
};

// One row of the time series written at every thermo sample.
struct ThermoSample {
  double time;
  double kinetic_energy;
  long long contacts;
  double max_overlap_ratio;
  double mean_height;     // mean centre z (m)
  double load_imbalance;  // max/mean owned particles over ranks
  std::vector<Vec3> wall_force;
  std::vector<Vec3> wall_torque;   // about each wall's reference point (N m)
  std::vector<double> wall_power;  // delivered by each wall to the particles (W)
};

class Scene {
 public:
  virtual ~Scene() = default;
  std::unique_ptr<Simulation> sim;
  // The input's factories (insertion.N.rate), registered as a fix of sim;
  // null when the scene has none. Their state is in save_state().
  std::unique_ptr<ParticleFactories> factories;
  // The scene's own default VTK interval (s; 0: the snapshot interval),
  // used when the input gives neither output.vtk.interval nor
  // output.snapshot_interval: the tray's vibration period, so the frames
  // are phase-locked instead of aliasing the shake (issue 25).
  double default_vtk_interval = 0;
  RunPlan plan;
  std::vector<std::pair<std::string, std::string>> derived;  // for `seeddem check`
  std::vector<ThermoSample> series;
  // Scene-specific signals recorded on rank 0 (e.g. the tray's sensor
  // forces and predictions), one value per entry of signal_time. The
  // output layer writes each as a time series (results.h5 /timeseries).
  std::vector<double> signal_time;
  std::map<std::string, std::vector<double>> signals;
  // Units of the signals (the datasets' `unit` attribute; "" if absent).
  std::map<std::string, std::string> signal_units;
  // The signals as the table results.h5 /timeseries/signals holds: time,
  // then every signal by name with its unit (rank 0's; empty if none).
  SeriesTable signal_table() const;

  // Called on every rank after every step (the machine runs here).
  virtual void after_step() {}
  // Collective: records one time-series sample.
  virtual void sample();
  // Scene metrics for summary.json (valid on rank 0 after the run).
  virtual std::map<std::string, double> metrics() const;

  // End-of-run results for results.h5, written as /<scene type>/<table>/
  // <column> after the last step (rank 0's; docs/output.md). None by default.
  virtual std::vector<SeriesTable> result_tables() const { return {}; }

  // The run's output folder (`seeddem run --out`, else out/<scene.name>),
  // set before the run: a scene writing files of its own puts them there
  // unless its input names another folder.
  virtual void set_run_folder(const std::string& /*dir*/) {}

  // Checkpoint hooks: the scene's own state beyond the Simulation, the
  // time series and the signals (RNG and filter states, values measured so
  // far), as named vectors of doubles. Rank 0's map is written; every rank
  // gets it back on restart. A derived scene calls the base and adds its
  // keys (prefix them with the scene type).
  using State = std::map<std::string, std::vector<double>>;
  virtual void save_state(State& state) const;
  virtual void load_state(const State& state);

 protected:
  double settled_height_ = -1;
};

using SceneFactory = std::function<std::unique_ptr<Scene>(const InputNode&, MPI_Comm)>;
// Registers a scene type (one line per scene, in scene_registry.cpp).
void register_scene(const std::string& type, SceneFactory factory);
std::vector<std::string> scene_types();
// Parses and validates the whole input (throws InputError), builds the scene.
std::unique_ptr<Scene> build_scene(const InputNode& root, MPI_Comm comm);

// Shared by all scenes: simulation settings, materials, walls, insertions.
// Reads `simulation`, `materials`, `interactions`, `contact`, `walls`,
// `insertion`; fills scene.sim and scene.plan.
void build_common(Scene& scene, const InputNode& root, MPI_Comm comm);

// The shapes the contact code stands behind (docs/input.md, "insertion"),
// for every scene that reads semi-axes: fails at n's `semi_axes` unless the
// true ellipsoid's aspect ratio is within kMaxEllipsoidAspect (core/shape.hpp).
void check_ellipsoid_axes(const InputNode& n, const Vec3& axes);
// The clump of `spheres` sub-spheres fitted to `axes` by `method`; fails at
// n's `spheres`, `fill` (only with fill_key: the input offers the choice) or
// `semi_axes` when the fill cannot honour the count or the clump cannot stand
// for the ellipsoid (clump_fit_problem, core/clump_fill.hpp), saying what
// would work.
ClumpTemplate fit_clump(const InputNode& n, const Vec3& axes, long long spheres, ClumpMethod method,
                        bool fill_key);

}  // namespace seeddem
