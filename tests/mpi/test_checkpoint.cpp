// Restart from a checkpoint on 2 and 3 ranks: written collectively, read
// back on the same and on another rank count; the continued run follows
// the uninterrupted one.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "engine/simulation.hpp"
#include "io/hdf5_output.hpp"
#include "mpi_test_util.hpp"

namespace seeddem {
namespace {

constexpr double kR = 0.0018;

// A vibrated bed: 700 spheres poured into a 60 x 40 mm box whose bottom
// moves at 11 Hz, 4 mm, off-vertical (so they flow and the slabs trade
// particles).
// `sort_interval`: the engine's periodic spatial re-sort of owned particles
// (0: off).
// `rolling`: the rolling model (mu_r 0.1 on both pairs when not none).
// `decomposition`: simulation.decomposition.
std::unique_ptr<Simulation> vibrated_bed(MPI_Comm comm, int sort_interval,
                                         RollingModel rolling = RollingModel::none,
                                         const std::string& decomposition = "slab") {
  SimulationConfig cfg =
      test::seed_bed_config(Vec3(-0.031, -0.021, -0.006), Vec3(0.031, 0.021, 0.1));
  cfg.sort_interval = sort_interval;
  cfg.rolling = rolling;
  cfg.decomposition = decomposition;
  MaterialTable mats = test::seed_bed_materials();
  if (rolling != RollingModel::none) {
    mats.set_interaction(0, 0, {0.48, 0.42, 0.1});
    mats.set_interaction(0, 1, {0.32, 0.48, 0.1});
  }
  auto sim = std::make_unique<Simulation>(comm, cfg, mats);
  const Wall sides = test::box_sides(Vec3(-0.03, -0.02, -0.005), Vec3(0.03, 0.02, 0.095));
  sim->walls = {sides, test::vibrating_bottom(0.03, 0.02, Vec3(0.02, 0.01, 1))};
  test::fill_seed_lattice(*sim, comm, 700, 14, 9, Vec3(-0.026, -0.016, kR + 0.0003),
                          Vec3(0, 0, -0.1));
  return sim;
}

RunInfo info_of(const Simulation& sim, int ranks) {
  RunInfo info;
  info.scene_name = "bed";
  info.scene_type = "generic";
  info.code_version = "test";
  info.ranks = ranks;
  for (int m = 0; m < sim.materials().size(); ++m)
    info.materials.push_back(sim.materials().material(m));
  info.particles = 700;
  info.dt = sim.config().dt;
  for (const Wall& w : sim.walls) info.wall_names.push_back(w.name);
  return info;
}

// gid -> (x, v) of every particle, on every rank.
std::map<std::int64_t, std::pair<Vec3, Vec3>> gather(const Simulation& s, MPI_Comm comm) {
  const auto raw = test::gather_owned<6>(s, comm, [&](std::size_t i, std::array<double, 6>& v) {
    for (int d = 0; d < 3; ++d) v[d] = s.particles.x[i][d], v[3 + d] = s.particles.v[i][d];
  });
  std::map<std::int64_t, std::pair<Vec3, Vec3>> out;
  for (const auto& [id, v] : raw) out[id] = {Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5])};
  return out;
}

double max_position_gap(const std::map<std::int64_t, std::pair<Vec3, Vec3>>& a,
                        const std::map<std::int64_t, std::pair<Vec3, Vec3>>& b) {
  double worst = a.size() == b.size() ? 0.0 : 1e300;
  for (const auto& [id, xv] : a) {
    const auto it = b.find(id);
    worst = std::max(worst, it == b.end() ? 1e300 : (xv.first - it->second.first).norm());
  }
  return worst;
}

// One path for all ranks (rank 0's pid), removed at the end.
std::string shared_path(const char* name) {
  long long pid = ::getpid();
  MPI_Bcast(&pid, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  return (std::filesystem::temp_directory_path() /
          ("seeddem_mpi_" + std::string(name) + "_" + std::to_string(pid) + ".h5"))
      .string();
}

class Restart : public ::testing::Test {
 protected:
  static constexpr int kSettle = 3000, kContinue = 40, kLong = 400;
  int rank = 0, size = 1;
  std::string path;
  std::map<std::int64_t, std::pair<Vec3, Vec3>> end_short, end_long;
  long long contacts_at_checkpoint = 0;

  // The uninterrupted run: checkpoint after kSettle steps, positions after
  // kContinue and kLong more.
  RollingModel rolling = RollingModel::none;
  // The decompositions writing and continuing the run.
  std::string written_by = "slab", read_by = "slab";
  HistoryStore history_pair, history_wall;  // the checkpoint's, this rank's part
  void run_uninterrupted(int sort_interval) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    path = shared_path("restart");
    auto sim = vibrated_bed(MPI_COMM_WORLD, sort_interval, rolling, written_by);
    sim->setup();
    sim->run(kSettle);
    write_checkpoint(MPI_COMM_WORLD, path, *sim, info_of(*sim, size), RunState{});
    sim->export_history(history_pair, history_wall);
    contacts_at_checkpoint = sim->contact_count();
    sim->run(kContinue);
    end_short = gather(*sim, MPI_COMM_WORLD);
    sim->run(kLong - kContinue);
    end_long = gather(*sim, MPI_COMM_WORLD);
  }
  // The same from the checkpoint: returns the gaps after kContinue, kLong.
  std::pair<double, double> run_restarted(int sort_interval) {
    auto sim = vibrated_bed(MPI_COMM_WORLD, sort_interval, rolling, read_by);
    read_checkpoint(MPI_COMM_WORLD, path, *sim);
    sim->setup();
    EXPECT_EQ(sim->step_count(), kSettle);
    sim->run(kContinue);
    const double gap_short = max_position_gap(end_short, gather(*sim, MPI_COMM_WORLD));
    sim->run(kLong - kContinue);
    const double gap_long = max_position_gap(end_long, gather(*sim, MPI_COMM_WORLD));
    if (rank == 0)
      std::printf(
          "[measured] %d ranks, sort_interval %d: max |x_restarted - x_uninterrupted| "
          "%.3e m after %d steps, %.3e m after %d\n",
          size, sort_interval, gap_short, kContinue, gap_long, kLong);
    return {gap_short, gap_long};
  }
  void expect_one_rank_continues();
  void TearDown() override {
    MPI_Barrier(MPI_COMM_WORLD);
    if (rank == 0) std::filesystem::remove(path);
  }
};

// The continued run is the uninterrupted one: bitwise over the first 40
// steps (measured 0 m on 2 and 3 ranks, with and without the engine's
// periodic re-sort). The restarted run rebuilds its lists at the
// checkpoint, so later rebuilds (and re-sorts) fall on other steps and the
// contact forces may be summed in another order; the round-off (1e-16
// relative) then grows through the contact network of the vibrated bed
// (measured 5.9e-6 m after 400 steps with the engine of 4472c5c; 0 m with
// the engine before its faster step and re-sort commits): chaos, bounded
// here by R/18 = 1e-4 m. A lost spring gives 1.6e-6 m already after 40
// steps (next test), so the 40-step bound of 1e-12 m catches a broken restart.
TEST_F(Restart, SameRankCountIsTheUninterruptedRunWithoutResorting) {
  run_uninterrupted(0);
  const auto [gap_short, gap_long] = run_restarted(0);
  EXPECT_LT(gap_short, 1e-12);
  EXPECT_LT(gap_long, 1e-4);
}

TEST_F(Restart, SameRankCountWithResortingIsTheUninterruptedRun) {
  run_uninterrupted(SimulationConfig{}.sort_interval);
  const auto [gap_short, gap_long] = run_restarted(SimulationConfig{}.sort_interval);
  EXPECT_LT(gap_short, 1e-12);
  EXPECT_LT(gap_long, 1e-4);
}

// The recursive bisection (issue 24 item 3): its own checkpoint continues
// as the uninterrupted run, and a checkpoint is not tied to the
// decomposition that wrote it (slabs write, rcb continues: the ghost order
// differs, so force sums may be reordered; 40 steps stay far below the
// 1.6e-6 m of a lost spring).
TEST_F(Restart, RcbContinuesItsOwnCheckpointAsTheUninterruptedRun) {
  written_by = read_by = "rcb";
  run_uninterrupted(0);
  const auto [gap_short, gap_long] = run_restarted(0);
  EXPECT_LT(gap_short, 1e-12);
  EXPECT_LT(gap_long, 1e-4);
}

TEST_F(Restart, RcbContinuesASlabCheckpoint) {
  written_by = "slab", read_by = "rcb";
  run_uninterrupted(0);
  const auto [gap_short, gap_long] = run_restarted(0);
  EXPECT_LT(gap_short, 1e-12);
  EXPECT_LT(gap_long, 1e-4);
}

// The elastic-plastic rolling model's springs are contact history too:
// carried through migration and the checkpoint (bitwise over 40 steps), and
// dropping them shows (the control).
TEST_F(Restart, RollingSpringsOfModelCAreCarriedThroughTheCheckpoint) {
  rolling = RollingModel::elastic_plastic_spring_dashpot;
  run_uninterrupted(0);
  const auto [gap_short, gap_long] = run_restarted(0);
  EXPECT_LT(gap_short, 1e-12);
  EXPECT_LT(gap_long, 1e-4);
  // Control: the same checkpoint with the rolling springs zeroed.
  auto sim = vibrated_bed(MPI_COMM_WORLD, 0, rolling);
  read_checkpoint(MPI_COMM_WORLD, path, *sim);
  long long springs = 0;
  for (auto* st : {&history_pair, &history_wall})
    for (HistoryRecord& r : st->records()) springs += !r.roll.isZero(0.0), r.roll.setZero();
  EXPECT_GT(springs, 0);
  sim->restore_state(sim->time(), sim->step_count(), history_pair, history_wall);
  sim->setup();
  sim->run(kContinue);
  const double gap = max_position_gap(end_short, gather(*sim, MPI_COMM_WORLD));
  if (rank == 0)
    std::printf("[measured] model C without its rolling springs after %d steps: %.3e m\n",
                kContinue, gap);
  EXPECT_GT(gap, 1e-10);
}

TEST_F(Restart, WithoutTheContactHistoryTheTestWouldSeeIt) {
  // The same continuation with the springs dropped: shows the bounds above
  // can fail (the history matters at this resolution).
  run_uninterrupted(0);
  auto sim = vibrated_bed(MPI_COMM_WORLD, 0);
  read_checkpoint(MPI_COMM_WORLD, path, *sim);
  sim->restore_state(sim->time(), sim->step_count(), HistoryStore{}, HistoryStore{});
  sim->setup();
  sim->run(kContinue);
  const double gap = max_position_gap(end_short, gather(*sim, MPI_COMM_WORLD));
  if (rank == 0)
    std::printf("[measured] without springs after %d steps: %.3e m (%lld contacts)\n", kContinue,
                gap, contacts_at_checkpoint);
  EXPECT_GT(gap, 1e-10);
}

// The validator (issue 23) accepts the checkpoint every rank wrote, and
// every rank gets the same verdict on a damaged copy (rank 0 reads the file
// alone; no rank is left waiting).
TEST_F(Restart, EveryRankGetsTheValidatorsVerdict) {
  run_uninterrupted(0);
  EXPECT_NO_THROW(validate_checkpoint(MPI_COMM_WORLD, path));
  const std::string bad = path + ".bad.h5";
  if (rank == 0) {
    std::filesystem::copy_file(path, bad, std::filesystem::copy_options::overwrite_existing);
    const hid_t f = H5Fopen(bad.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, "/particles/gid", H5P_DEFAULT);
    std::vector<std::int64_t> gid(700);
    H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, gid.data());
    gid[699] = gid[0];  // the last rank's block repeats the first's id
    H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, gid.data());
    H5Dclose(d);
    H5Fclose(f);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  std::string why;
  try {
    validate_checkpoint(MPI_COMM_WORLD, bad);
  } catch (const CheckpointInvalid& e) {
    why = e.what();
  }
  EXPECT_NE(why.find("/particles/gid: global id"), std::string::npos) << why;
  long long len = static_cast<long long>(why.size()), lo = 0, hi = 0;
  MPI_Allreduce(&len, &lo, 1, MPI_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(&len, &hi, 1, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  EXPECT_EQ(lo, hi);  // one message on every rank
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) std::filesystem::remove(bad);
}

void Restart::expect_one_rank_continues() {
  // Read on rank 0 alone (a different rank count from the writer's).
  run_uninterrupted(0);
  double gap = 0;
  long long count = 0;
  if (rank == 0) {
    auto sim = vibrated_bed(MPI_COMM_SELF, 0);
    read_checkpoint(MPI_COMM_SELF, path, *sim);
    sim->setup();
    sim->run(kContinue);
    count = sim->global_count();
    gap = max_position_gap(end_short, gather(*sim, MPI_COMM_SELF));
    std::printf("[measured] 1 rank from a %d-rank %s checkpoint after %d steps: %.3e m\n", size,
                written_by.c_str(), kContinue, gap);
  }
  MPI_Bcast(&gap, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  MPI_Bcast(&count, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  EXPECT_EQ(count, 700);
  EXPECT_LT(gap, 1e-12);
}

TEST_F(Restart, OneRankContinuesACheckpointOfManyAndKeepsEveryParticle) {
  expect_one_rank_continues();
}

TEST_F(Restart, OneRankContinuesAnRcbCheckpointOfManyAndKeepsEveryParticle) {
  written_by = "rcb";
  expect_one_rank_continues();
}

}  // namespace
}  // namespace seeddem
