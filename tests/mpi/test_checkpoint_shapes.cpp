// Restart of a rigid-body (multi-sphere clump) scene from a checkpoint on 2
// (and 3) ranks: the checkpoint carries every body's shape index,
// orientation, angular momentum and inverse principal moments, and the
// continued run follows the uninterrupted one (tests/mpi/test_checkpoint.cpp
// does the same for spheres).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "core/clump_fill.hpp"
#include "core/rigid_body.hpp"
#include "engine/simulation.hpp"
#include "io/hdf5_output.hpp"
#include "mpi_test_util.hpp"

namespace seeddem {
namespace {

const Vec3 kRice{2.85e-3, 1.55e-3, 1.35e-3};  // semi-axes (m), docs/shapes.md
constexpr int kBodies = 400;

Shape rice_shape(ShapeKind kind = ShapeKind::multisphere) {
  Shape s;
  if (kind == ShapeKind::ellipsoid) {
    s.name = "rice";
    s.kind = ShapeKind::ellipsoid;
    s.axes = kRice;
    s.bounding_radius = kRice.maxCoeff();
    s.volume = ellipsoid_volume(kRice);
    return s;
  }
  const ClumpTemplate t = fill_ellipsoid(kRice, 5);
  s.name = "rice";
  s.kind = ShapeKind::multisphere;
  s.axes = kRice;
  s.spheres = t.spheres;
  s.bounding_radius = t.bounding_radius;
  s.volume = ellipsoid_volume(kRice);
  return s;
}

// The vibrated bed of test_checkpoint.cpp with 400 rice clumps (k = 5) in
// random orientations and with some initial spin, thrown down at 0.4 m/s
// onto the bottom that moves at 11 Hz, 4 mm, off-vertical: bodies collide,
// turn and cross the slab boundary within the 3000 steps before the
// checkpoint.
// kind = ellipsoid: the same bed of true ellipsoids (their own, larger dt).
std::unique_ptr<Simulation> clump_bed(MPI_Comm comm, int sort_interval,
                                      ShapeKind kind = ShapeKind::multisphere) {
  MaterialTable mats;
  mats.add_material({"seed", 1080, 5e6, 0.25});
  mats.add_material({"al", 2810, 7.17e10, 0.33});
  mats.set_interaction(0, 0, {0.48, 0.42, 0.0});
  mats.set_interaction(0, 1, {0.32, 0.48, 0.0});
  const Shape shape = rice_shape(kind);
  double r_min = kind == ShapeKind::ellipsoid ? kRice.minCoeff() : 1e300;
  for (const SubSphere& s : shape.spheres) r_min = std::min(r_min, s.radius);
  SimulationConfig cfg;
  cfg.dt = 0.2 * rayleigh_time_step(r_min, 1080, 5e6, 0.25);
  cfg.skin = 0.7e-3;
  cfg.domain.lo = Vec3(-0.031, -0.021, -0.006);
  cfg.domain.hi = Vec3(0.031, 0.021, 0.1);
  cfg.sort_interval = sort_interval;
  auto sim = std::make_unique<Simulation>(comm, cfg, mats);
  sim->shapes.shapes.push_back(shape);
  Wall sides;
  sides.name = "sides";
  sides.material = 1;
  sides.facets = make_box_facets(Vec3(-0.03, -0.02, -0.005), Vec3(0.03, 0.02, 0.095),
                                 kXmin | kXmax | kYmin | kYmax);
  Wall bottom;
  bottom.name = "bottom";
  bottom.material = 1;
  bottom.facets.push_back(make_rectangle(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 0.03, 0.02));
  bottom.motion.translation = MotionLaw::Translation::sine;
  bottom.motion.amplitude = 0.004;
  bottom.motion.frequency = 11;
  bottom.motion.direction = Vec3(0.02, 0.01, 1).normalized();
  sim->walls = {sides, bottom};
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const double a = shape.bounding_radius;
  const double m = 1080 * shape.volume;
  const Vec3 inertia = ellipsoid_principal_inertia(m, kRice);
  if (rank == 0)
    for (int id = 0, k = 0; id < kBodies; ++k)
      for (int j = 0; j < 6 && id < kBodies; ++j)
        for (int i = 0; i < 9 && id < kBodies; ++i, ++id) {
          // Deterministic "random" orientation and spin from the id.
          const Quat q = Quat(Eigen::AngleAxisd(
                                  0.7 * id, Vec3(1, 0.3 * (id % 5), 0.1 * (id % 3)).normalized()))
                             .normalized();
          const std::size_t b =
              sim->particles.add_body(id, 0, 0, a, m, inertia,
                                      Vec3(-0.024 + 0.006 * i + 1e-5 * (id % 7), -0.015 + 0.006 * j,
                                           a + 0.0003 + 0.006 * k),
                                      q, Vec3(0, 0, -0.4));
          sim->particles.angmom[b] =
              angular_momentum(q, Vec3(3.0 * (id % 3 - 1), 2.0 * (id % 5 - 2), 5.0),
                               sim->particles.inv_inertia_body[b]);
        }
  return sim;
}

RunInfo info_of(const Simulation& sim, int ranks) {
  RunInfo info;
  info.scene_name = "clump_bed";
  info.scene_type = "generic";
  info.code_version = "test";
  info.ranks = ranks;
  for (int m = 0; m < sim.materials().size(); ++m)
    info.materials.push_back(sim.materials().material(m));
  info.particles = kBodies;
  info.dt = sim.config().dt;
  info.shapes = sim.shapes;
  return info;
}

struct BodyState {
  Vec3 x;
  Quat q;
};

// gid -> (x, q) of every body, on every rank.
std::map<std::int64_t, BodyState> gather(const Simulation& s, MPI_Comm comm) {
  const Particles& p = s.particles;
  const auto raw = test::gather_owned<7>(s, comm, [&](std::size_t i, std::array<double, 7>& v) {
    for (int d = 0; d < 3; ++d) v[d] = p.x[i][d];
    for (int d = 0; d < 4; ++d) v[3 + d] = p.q[i].coeffs()[d];
  });
  std::map<std::int64_t, BodyState> out;
  for (const auto& [id, v] : raw) {
    BodyState b;
    b.x = Vec3(v[0], v[1], v[2]);
    b.q.coeffs() << v[3], v[4], v[5], v[6];
    out[id] = b;
  }
  return out;
}

// Largest position gap (m) and largest rotation angle between the two
// orientations (rad) over all bodies; 1e300 if a body is missing.
std::pair<double, double> max_gaps(const std::map<std::int64_t, BodyState>& a,
                                   const std::map<std::int64_t, BodyState>& b) {
  double dx = a.size() == b.size() ? 0.0 : 1e300, dq = dx;
  for (const auto& [id, s] : a) {
    const auto it = b.find(id);
    if (it == b.end()) {
      dx = dq = 1e300;
      continue;
    }
    dx = std::max(dx, (s.x - it->second.x).norm());
    dq = std::max(dq, s.q.angularDistance(it->second.q));
  }
  return {dx, dq};
}

std::string shared_path(const char* name) {
  long long pid = ::getpid();
  MPI_Bcast(&pid, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  return (std::filesystem::temp_directory_path() /
          ("seeddem_mpi_" + std::string(name) + "_" + std::to_string(pid) + ".h5"))
      .string();
}

class ClumpRestart : public ::testing::Test {
 protected:
  static constexpr int kSettle = 3000, kContinue = 40, kLong = 400;
  int rank = 0, size = 1;
  std::string path;
  std::map<std::int64_t, BodyState> end_short, end_long;
  long long contacts_at_checkpoint = 0;

  void run_uninterrupted(int sort_interval) {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    path = shared_path("clump_restart");
    auto sim = clump_bed(MPI_COMM_WORLD, sort_interval);
    sim->setup();
    sim->run(kSettle);
    write_checkpoint(MPI_COMM_WORLD, path, *sim, info_of(*sim, size), RunState{});
    contacts_at_checkpoint = sim->contact_count();
    sim->run(kContinue);
    end_short = gather(*sim, MPI_COMM_WORLD);
    sim->run(kLong - kContinue);
    end_long = gather(*sim, MPI_COMM_WORLD);
  }
  void TearDown() override {
    MPI_Barrier(MPI_COMM_WORLD);
    if (rank == 0) std::filesystem::remove(path);
  }
};

// Measured (Release, 2 ranks, 71 contacts at the checkpoint): bitwise (0 m,
// 0 rad) after 40 and after 400 steps, with and without the periodic
// re-sort, like the sphere restart: the
// checkpoint holds q and L exactly, omega = R diag(1/I) R^T L is recomputed
// from them by the same expression the step uses, and the forces, torques
// and sub-sphere springs are those of the checkpoint's step. Later, the
// rebuild at the checkpoint reorders the contact sums (see
// test_checkpoint.cpp) and the round-off grows through the contacts; the
// 400-step bound is the sphere test's (1e-4 m), plus 1e-2 rad.
TEST_F(ClumpRestart, SameRankCountIsTheUninterruptedRun) {
  for (int sort_interval : {0, SimulationConfig{}.sort_interval}) {
    run_uninterrupted(sort_interval);
    auto sim = clump_bed(MPI_COMM_WORLD, sort_interval);
    read_checkpoint(MPI_COMM_WORLD, path, *sim);
    sim->setup();
    EXPECT_EQ(sim->step_count(), kSettle);
    EXPECT_TRUE(sim->particles.shaped);
    sim->run(kContinue);
    const auto [dx, dq] = max_gaps(end_short, gather(*sim, MPI_COMM_WORLD));
    sim->run(kLong - kContinue);
    const auto [dx_long, dq_long] = max_gaps(end_long, gather(*sim, MPI_COMM_WORLD));
    if (rank == 0)
      std::printf(
          "[measured] clumps, %d ranks, sort_interval %d, %lld contacts at the checkpoint: "
          "max |x_restarted - x_uninterrupted| %.3e m, max rotation between them %.3e rad "
          "after %d steps; %.3e m, %.3e rad after %d\n",
          size, sort_interval, contacts_at_checkpoint, dx, dq, kContinue, dx_long, dq_long, kLong);
    EXPECT_LT(dx, 1e-12);
    EXPECT_LT(dq, 1e-9);
    EXPECT_LT(dx_long, 1e-4);
    EXPECT_LT(dq_long, 1e-2);
  }
}

TEST_F(ClumpRestart, WithoutTheAngularMomentumTheTestWouldSeeIt) {
  // The continuation with every body's spin dropped (L = 0): shows that
  // the bounds above can fail on a checkpoint that loses the body state.
  run_uninterrupted(0);
  auto sim = clump_bed(MPI_COMM_WORLD, 0);
  read_checkpoint(MPI_COMM_WORLD, path, *sim);
  for (std::size_t i = 0; i < sim->particles.n_local; ++i) sim->particles.angmom[i].setZero();
  sim->setup();
  sim->run(kContinue);
  const auto [dx, dq] = max_gaps(end_short, gather(*sim, MPI_COMM_WORLD));
  if (rank == 0)
    std::printf("[measured] clumps without L after %d steps: %.3e m, %.3e rad\n", kContinue, dx,
                dq);
  EXPECT_GT(dx, 1e-10);
  EXPECT_GT(dq, 1e-6);
}

TEST_F(ClumpRestart, WithoutTheSubSphereSpringsTheTestWouldSeeIt) {
  // The continuation with the contact springs dropped: what a checkpoint
  // that lost the sub-sphere-keyed springs gives (the writer's owner test
  // once compared sub-sphere ids with body ids and dropped every pair
  // spring of a clump scene; this test then measured 6.1e-6 m after 40 steps).
  run_uninterrupted(0);
  auto sim = clump_bed(MPI_COMM_WORLD, 0);
  read_checkpoint(MPI_COMM_WORLD, path, *sim);
  sim->restore_state(sim->time(), sim->step_count(), HistoryStore{}, HistoryStore{});
  sim->setup();
  sim->run(kContinue);
  const auto [dx, dq] = max_gaps(end_short, gather(*sim, MPI_COMM_WORLD));
  if (rank == 0)
    std::printf("[measured] clumps without springs after %d steps: %.3e m, %.3e rad\n", kContinue,
                dx, dq);
  EXPECT_GT(dx, 1e-10);
}

TEST_F(ClumpRestart, OneRankContinuesACheckpointOfManyAndKeepsEveryBody) {
  run_uninterrupted(0);
  double gaps[2] = {0, 0};
  long long count = 0;
  if (rank == 0) {
    auto sim = clump_bed(MPI_COMM_SELF, 0);
    read_checkpoint(MPI_COMM_SELF, path, *sim);
    sim->setup();
    sim->run(kContinue);
    count = sim->global_count();
    std::tie(gaps[0], gaps[1]) = max_gaps(end_short, gather(*sim, MPI_COMM_SELF));
    std::printf(
        "[measured] clumps, 1 rank from a %d-rank checkpoint after %d steps: %.3e m, "
        "%.3e rad\n",
        size, kContinue, gaps[0], gaps[1]);
  }
  MPI_Bcast(gaps, 2, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  MPI_Bcast(&count, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  EXPECT_EQ(count, kBodies);
  EXPECT_LT(gaps[0], 1e-12);
  EXPECT_LT(gaps[1], 1e-9);
}

TEST_F(ClumpRestart, ACheckpointOfClumpsIsRefusedByASphereScene) {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  path = shared_path("clump_refused");
  {
    auto sim = clump_bed(MPI_COMM_WORLD, 0);
    sim->setup();
    sim->run(10);
    write_checkpoint(MPI_COMM_WORLD, path, *sim, info_of(*sim, size), RunState{});
  }
  // The header names the difference...
  RunInfo spheres = info_of(*clump_bed(MPI_COMM_WORLD, 0), size);
  spheres.shapes = ShapeTable{};
  const CheckpointHeader h = read_checkpoint_header(MPI_COMM_WORLD, path);
  ASSERT_EQ(h.shapes.shapes.size(), 1u);
  EXPECT_EQ(h.shapes.shapes[0].spheres.size(), 5u);
  EXPECT_EQ(checkpoint_incompatibility(h, info_of(*clump_bed(MPI_COMM_WORLD, 0), size)), "");
  EXPECT_NE(checkpoint_incompatibility(h, spheres).find("shaped particles"), std::string::npos);
  RunInfo other = info_of(*clump_bed(MPI_COMM_WORLD, 0), size);
  other.shapes.shapes[0].axes[0] = 3e-3;
  EXPECT_NE(checkpoint_incompatibility(h, other).find("semi_axes"), std::string::npos);
  // ...and the reader refuses to fill a sphere scene with bodies.
  auto sim = clump_bed(MPI_COMM_WORLD, 0);
  sim->shapes = ShapeTable{};
  EXPECT_THROW(read_checkpoint(MPI_COMM_WORLD, path, *sim), OutputError);
}

// True ellipsoids: the checkpoint also carries each pair's last common
// normal (the warm start of the contact search), so the continued run
// searches from where the uninterrupted one stood and follows it bit for
// bit (measured 0 m, 0 rad after 40 steps on 2 and 3 ranks). Without the
// normals the restarted searches start cold and converge to the same
// contacts within the solver tolerance, not to the same bits: the second
// half of the test shows that the comparison sees that difference.
class EllipsoidRestart : public ::testing::Test {
 protected:
  static constexpr int kSettle = 1500, kContinue = 40;
  int rank = 0, size = 1;
  std::string path;
  std::map<std::int64_t, BodyState> end_short;
  void TearDown() override {
    MPI_Barrier(MPI_COMM_WORLD);
    if (rank == 0) std::filesystem::remove(path);
  }
};

TEST_F(EllipsoidRestart, TheWarmNormalsTravelWithTheCheckpoint) {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  path = shared_path("ellipsoid_restart");
  long long contacts = 0;
  {
    auto sim = clump_bed(MPI_COMM_WORLD, SimulationConfig{}.sort_interval, ShapeKind::ellipsoid);
    sim->setup();
    sim->run(kSettle);
    write_checkpoint(MPI_COMM_WORLD, path, *sim, info_of(*sim, size), RunState{});
    contacts = sim->contact_count();
    sim->run(kContinue);
    end_short = gather(*sim, MPI_COMM_WORLD);
  }
  ASSERT_GT(contacts, 50);
  double gap[2][2];
  for (int drop_normals = 0; drop_normals < 2; ++drop_normals) {
    auto sim = clump_bed(MPI_COMM_WORLD, SimulationConfig{}.sort_interval, ShapeKind::ellipsoid);
    if (drop_normals) {
      // The checkpoint without /history/pair/normal: what a checkpoint of
      // the previous version holds (it must still be read).
      MPI_Barrier(MPI_COMM_WORLD);
      if (rank == 0) {
        const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
        ASSERT_GE(f, 0);
        ASSERT_GE(H5Ldelete(f, "/history/pair/normal", H5P_DEFAULT), 0);
        H5Fclose(f);
      }
      MPI_Barrier(MPI_COMM_WORLD);
    }
    read_checkpoint(MPI_COMM_WORLD, path, *sim);
    sim->setup();
    sim->run(kContinue);
    std::tie(gap[drop_normals][0], gap[drop_normals][1]) =
        max_gaps(end_short, gather(*sim, MPI_COMM_WORLD));
  }
  if (rank == 0)
    std::printf(
        "[measured] ellipsoids, %d ranks, %lld contacts at the checkpoint, after %d steps: "
        "with the normals %.3e m, %.3e rad; without %.3e m, %.3e rad\n",
        size, contacts, kContinue, gap[0][0], gap[0][1], gap[1][0], gap[1][1]);
  EXPECT_LT(gap[0][0], 1e-12);
  EXPECT_LT(gap[0][1], 1e-9);
  EXPECT_GT(gap[1][0] + gap[1][1], gap[0][0] + gap[0][1]);
}

}  // namespace
}  // namespace seeddem
