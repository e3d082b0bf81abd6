// A tray run restarted from a checkpoint continues as the uninterrupted one:
// the sensor chain (force sums of the open sample interval, Butterworth
// states), the ground-truth record and the counters come back with the
// particles, so the sensor series after the restart and Table 1 agree with
// the uninterrupted run's. Both runs go through the run's own output layer
// (RunOutput writes the checkpoint, restore_run reads it), as `seeddem run
// --restart` does.
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "app/run_output.hpp"
#include "scenes/tray_scene.hpp"

namespace seeddem {
namespace {

namespace fs = std::filesystem;

// The tiny tray of tests/data/tray_tiny.yaml (100 x 60 mm, ~340 seeds,
// 0.052 s = 1800 steps, 100 Hz from 0.02 s, sensors at 5 kHz), with no
// snapshots or VTK and checkpoints written only where the test asks.
std::string tiny_tray_yaml() {
  std::ifstream in(std::string(SEEDDEM_TEST_DATA_DIR) + "/tray_tiny.yaml");
  std::stringstream text;
  text << in.rdbuf();
  return text.str() +
         "output: {snapshots: false, vtk: {enabled: false}, checkpoint: {interval: 0, keep: 2}}\n";
}

// One folder for all ranks (rank 0's pid).
fs::path shared_dir(const char* name) {
  long long pid = ::getpid();
  MPI_Bcast(&pid, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  return fs::temp_directory_path() /
         ("seeddem_mpi_" + std::string(name) + "_" + std::to_string(pid));
}

struct LiveRun {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<RunOutput> output;
  RunInfo info;
};

LiveRun build(const fs::path& yaml, const fs::path& out) {
  LiveRun r;
  const InputNode root = InputNode::load(yaml.string(), {"tray.output_dir=" + out.string()});
  r.scene = build_scene(root, MPI_COMM_WORLD);
  r.info = make_run_info(*r.scene, yaml.string(), {});
  return r;
}

// The step loop of `seeddem run` (app/run_command.cpp) without guards.
void run_steps(LiveRun& r, long long last_step) {
  Scene& sc = *r.scene;
  for (long long s = sc.sim->step_count() + 1; s <= last_step; ++s) {
    sc.sim->step();
    sc.after_step();
    const bool last = s == sc.plan.steps;
    const bool sampled = s % sc.plan.thermo_every == 0 || last;
    if (sampled) {
      sc.sample();
      r.output->record_sample();
    }
    r.output->after_step(s, last);
  }
}

double rel_gap(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return 0.0;
  return std::abs(a - b) / std::max(1e-300, std::max(std::abs(a), std::abs(b)));
}

class TrayRestart : public ::testing::Test {
 protected:
  int rank = 0;
  fs::path dir, yaml;
  long long checkpoint_step = 0, steps = 0, sample_every = 0;
  std::map<std::string, std::vector<double>> full_signals;
  std::map<std::string, double> full_metrics;
  std::string checkpoint;

  void SetUp() override {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    dir = shared_dir("tray_restart");
    yaml = dir / "tray.yaml";
    if (rank == 0) {
      fs::create_directories(dir);
      std::ofstream(yaml) << tiny_tray_yaml();
    }
    MPI_Barrier(MPI_COMM_WORLD);
    // The uninterrupted run, with one checkpoint mid-way that does not fall
    // on a sensor sample (the open interval's force sums must be carried).
    LiveRun a = build(yaml, dir / "a");
    auto* tray = dynamic_cast<TrayScene*>(a.scene.get());
    ASSERT_NE(tray, nullptr);
    steps = a.scene->plan.steps;
    sample_every = std::llround(tray->sensor_sample_interval() / a.scene->plan.dt);
    checkpoint_step = steps / 2;
    if (checkpoint_step % sample_every == 0) ++checkpoint_step;
    a.scene->plan.output.checkpoint_every = checkpoint_step;
    a.scene->sim->setup();
    a.output = std::make_unique<RunOutput>(MPI_COMM_WORLD, (dir / "a").string(), *a.scene, a.info,
                                           nullptr);
    a.scene->sample();
    a.output->record_sample();
    a.output->after_step(0, false);
    run_steps(a, checkpoint_step);
    checkpoint = a.output->last_checkpoint();
    run_steps(a, steps);
    ASSERT_TRUE(tray->finished());
    full_signals = a.scene->signals;
    full_metrics = tray->tray_metrics();
  }
  void TearDown() override {
    MPI_Barrier(MPI_COMM_WORLD);
    if (rank == 0) fs::remove_all(dir);
  }

  // The restarted run from the checkpoint into folder `name`; `edit` runs
  // after restore_run (which has loaded the scene state) and may load
  // another one (the negative control).
  LiveRun restarted(const char* name,
                    const std::function<void(Scene&, const Scene::State&)>& edit = {}) {
    LiveRun b = build(yaml, dir / name);
    RunState state = restore_run(*b.scene, b.info, checkpoint);
    EXPECT_EQ(b.scene->sim->step_count(), checkpoint_step);
    if (edit) edit(*b.scene, state.scene_state);
    b.scene->sim->setup();
    b.output = std::make_unique<RunOutput>(MPI_COMM_WORLD, (dir / name).string(), *b.scene, b.info,
                                           &state);
    run_steps(b, steps);
    return b;
  }
  // Largest relative gap of the kappa_i and raw sensor forces to the
  // uninterrupted run's (rank 0).
  double sensor_gap(const Scene& b) const {
    double worst = 0;
    for (const auto& [k, v] : full_signals) {
      if (k.rfind("kappa_", 0) != 0 && k.rfind("sensor_force", 0) != 0) continue;
      const auto& w = b.signals.at(k);
      for (std::size_t i = 0; i < std::min(v.size(), w.size()); ++i)
        worst = std::max(worst, rel_gap(v[i], w[i]));
    }
    return worst;
  }
};

// Sensor series and Table 1 after the restart equal the uninterrupted run's
// to round-off. Measured on 2 and 3 ranks: see the [measured] line. The
// bound 1e-9 (relative) allows the particles' round-off (bitwise for tens of
// steps after a restart, docs/output.md, then growing through the contact
// network) and the reordered sum of the open interval's forces (1e-16); a
// filter restarted in its primed state instead of its running one moves
// kappa_i by percent (next test's control).
TEST_F(TrayRestart, SensorSeriesAndTable1ContinueAsTheUninterruptedRun) {
  LiveRun b = restarted("b");
  auto* tray = dynamic_cast<TrayScene*>(b.scene.get());
  ASSERT_NE(tray, nullptr);
  ASSERT_TRUE(tray->finished());
  if (rank != 0) return;
  const auto& sig = b.scene->signals;
  // Every signal of the uninterrupted run, sample for sample.
  ASSERT_EQ(sig.size(), full_signals.size());
  double worst = 0, worst_sensor = 0;
  std::string worst_key;
  std::size_t after = 0;  // samples recorded after the restart
  for (const auto& [k, v] : full_signals) {
    ASSERT_TRUE(sig.count(k)) << k;
    const auto& w = sig.at(k);
    ASSERT_EQ(w.size(), v.size()) << k;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double g = rel_gap(v[i], w[i]);
      if (g > worst) worst = g, worst_key = k;
      if (k.rfind("kappa_", 0) == 0 || k.rfind("sensor_force", 0) == 0)
        worst_sensor = std::max(worst_sensor, g);
    }
  }
  const double t_ck = checkpoint_step * b.scene->plan.dt;
  for (double t : b.scene->signal_time) after += t > t_ck;
  std::printf(
      "[measured] tray restart at step %lld of %lld (%zu of %zu sensor samples after it): max "
      "relative gap %.3e (%s), sensor channels %.3e\n",
      checkpoint_step, steps, after, b.scene->signal_time.size(), worst, worst_key.c_str(),
      worst_sensor);
  EXPECT_GT(after, 60u);  // the comparison covers a real continuation
  EXPECT_LT(worst, 1e-9);
  // The forces are not zero (the bed is on the sensors): the comparison is not 0 = 0.
  const auto& f1 = sig.at("sensor_force_raw_1_N");
  EXPECT_GT(*std::max_element(f1.begin(), f1.end()), 1e-3);
  // results.h5 of both runs (the restarted one written into a new folder
  // from the checkpoint's series on): the same raw forces, as analyze reads them.
  const TrayRecording ra = read_tray_recording((dir / "a" / "results.h5").string());
  const TrayRecording rb = read_tray_recording((dir / "b" / "results.h5").string());
  EXPECT_EQ(ra.time_s, b.scene->signal_time);
  EXPECT_EQ(rb.time_s, b.scene->signal_time);
  for (int q = 0; q < 4; ++q) {
    EXPECT_EQ(ra.force_n[q], full_signals.at("sensor_force_raw_" + std::to_string(q + 1) + "_N"));
    EXPECT_EQ(rb.force_n[q], sig.at("sensor_force_raw_" + std::to_string(q + 1) + "_N"));
  }
  // Table 1 and the ground-truth metrics of summary.json.
  const auto m = tray->tray_metrics();
  ASSERT_EQ(m.size(), full_metrics.size());
  for (const auto& [k, v] : full_metrics) {
    ASSERT_TRUE(m.count(k)) << k;
    EXPECT_LT(rel_gap(v, m.at(k)), 1e-9) << k << ": " << v << " vs " << m.at(k);
  }
}

// The control: the restart without the tray's state. A checkpoint without
// it is refused with a message (not continued as a silently different run);
// and the state matters: the same restart with the four Butterworth
// filters started afresh (primed on their next input, as a scene that
// saved nothing would) moves kappa_i far beyond the bound above.
TEST_F(TrayRestart, WithoutTheTrayStateTheRestartIsRefusedAndWouldDiffer) {
  LiveRun b = restarted("c", [](Scene& sc, const Scene::State& st) {
    Scene::State none = st;
    for (auto it = none.begin(); it != none.end();)
      it = it->first.rfind("tray.", 0) == 0 ? none.erase(it) : std::next(it);
    EXPECT_THROW(sc.load_state(none), std::runtime_error);
    Scene::State fresh = st;
    fresh["tray.lowpass"].assign(fresh["tray.lowpass"].size(), 0.0);
    sc.load_state(fresh);
  });
  if (rank != 0) return;
  const double gap = sensor_gap(*b.scene);
  std::printf("[measured] restart with fresh Butterworth filters: max relative gap %.3e\n", gap);
  EXPECT_GT(gap, 1e-4);
}

}  // namespace
}  // namespace seeddem
