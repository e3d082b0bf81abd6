// Rice clumps (multi-sphere rigid bodies, chain fill k = 5) on 1, 2 and 3
// ranks: bodies cross the slab boundaries (ghost bodies, migration with
// orientation, angular momentum and sub-sphere contact history), none is
// lost or duplicated, a short run matches the one-rank run, and a longer
// run's kinetic energy and contact count agree with it.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/clump_fill.hpp"
#include "core/rigid_body.hpp"
#include "engine/simulation.hpp"
#include "mpi_test_util.hpp"
#include "parallel/slab_decomposition.hpp"

namespace seeddem {
namespace {

constexpr int kBodies = 300;
const Vec3 kRice(2.85e-3, 1.55e-3, 1.35e-3);

// 300 rice clumps in a 120 x 19 x 40 mm box with walls (x, the longest
// axis, is the decomposition axis): a 20 x 3 x 5 lattice at 6 mm pitch with
// random orientations, falling (0.3 m/s down) and thrown along x (+-0.6 m/s,
// alternating sign by lattice column and random), so bodies collide, pile up
// and cross the slab boundaries in both directions.
std::unique_ptr<Simulation> clump_box(MPI_Comm comm, const std::string& decomposition = "slab") {
  MaterialTable mats;
  mats.add_material({"rice", 1400, 5e6, 0.3});
  mats.add_material({"steel", 7800, 2e11, 0.3});
  mats.set_interaction(0, 0, {0.3, 0.5, 0.0});
  mats.set_interaction(0, 1, {0.3, 0.4, 0.0});
  const ClumpTemplate t = fill_ellipsoid(kRice, 5);
  double rmin = 1;
  for (const SubSphere& s : t.spheres) rmin = std::min(rmin, s.radius);
  SimulationConfig cfg;
  cfg.dt = 0.2 * rayleigh_time_step(rmin, 1400, 5e6, 0.3);
  cfg.skin = 0.3e-3;
  cfg.gravity = Vec3(0, 0, -9.81);
  cfg.domain.lo = Vec3(-0.062, -0.011, -0.002);
  cfg.domain.hi = Vec3(0.062, 0.011, 0.042);
  cfg.decomposition = decomposition;
  auto sim = std::make_unique<Simulation>(comm, cfg, mats);
  Wall box;
  box.name = "box";
  box.material = 1;
  box.facets = make_box_facets(Vec3(-0.06, -0.0095, 0.0), Vec3(0.06, 0.0095, 0.04), kBoxOpenTop);
  sim->walls = {box};
  Shape shape;
  shape.kind = ShapeKind::multisphere;
  shape.axes = kRice;
  shape.spheres = t.spheres;
  shape.bounding_radius = t.bounding_radius;
  shape.volume = ellipsoid_volume(kRice);
  sim->shapes.shapes.push_back(shape);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) {
    std::mt19937_64 rng(2026);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double m = 1400 * shape.volume;
    const Vec3 inertia = ellipsoid_principal_inertia(m, kRice);
    int id = 0;
    for (int k = 0; k < 5; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 20; ++i, ++id) {
          const Vec3 x(-0.057 + 0.006 * i, -0.006 + 0.006 * j, 0.0032 + 0.006 * k);
          const Quat q = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
          const double vx = ((i / 2) % 2 == 0 ? 0.6 : -0.6) + 0.2 * u(rng);
          const Vec3 v(vx, 0.05 * u(rng), -0.3);
          const std::size_t s =
              sim->particles.add_body(id, 0, 0, shape.bounding_radius, m, inertia, x, q, v);
          sim->particles.angmom[s] = angular_momentum(q, 20 * Vec3(u(rng), u(rng), u(rng)),
                                                      sim->particles.inv_inertia_body[s]);
        }
  }
  return sim;
}

// Position and orientation (q with w >= 0) of every body, keyed by gid.
std::map<std::int64_t, std::array<double, 7>> gather_poses(const Simulation& s, MPI_Comm comm) {
  return test::gather_owned<7>(s, comm, [&](std::size_t i, std::array<double, 7>& v) {
    Quat q = s.particles.q[i];
    if (q.w() < 0) q.coeffs() *= -1;
    for (int d = 0; d < 3; ++d) v[d] = s.particles.x[i][d];
    v[3] = q.w(), v[4] = q.x(), v[5] = q.y(), v[6] = q.z();
  });
}

// (a) At every rebuild: the global body count and mass are unchanged and
// every gid is owned exactly once; count the slab crossings on the way.
TEST(ClumpDecomposition, NoBodyLostOrDuplicatedAtAnyRebuild) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  auto sim = clump_box(MPI_COMM_WORLD);
  sim->setup();
  const double m0 = sim->global_mass();
  ASSERT_EQ(sim->global_count(), kBodies);
  EXPECT_EQ(sim->decomposition().size(), size);
  auto owners = test::gather_owned<1>(*sim, MPI_COMM_WORLD,
                                      [&](std::size_t, std::array<double, 1>& v) { v[0] = rank; });
  long long rebuilds = sim->counters().rebuilds, checked = 0, crossings = 0;
  for (int s = 0; s < 3000; ++s) {
    sim->step();
    if (sim->counters().rebuilds == rebuilds) continue;
    rebuilds = sim->counters().rebuilds;
    ++checked;
    ASSERT_EQ(sim->global_count(), kBodies) << "at step " << sim->step_count();
    ASSERT_NEAR(sim->global_mass(), m0, 1e-12 * m0) << "at step " << sim->step_count();
    const auto now = test::gather_owned<1>(
        *sim, MPI_COMM_WORLD, [&](std::size_t, std::array<double, 1>& v) { v[0] = rank; });
    ASSERT_EQ(now.size(), static_cast<std::size_t>(kBodies))
        << "duplicated or lost ids at step " << sim->step_count();
    for (const auto& [id, r] : now) crossings += r[0] != owners.at(id)[0];
    owners = now;
  }
  const long long contacts = sim->contact_count();  // collective: every rank calls it
  if (rank == 0)
    std::printf("[measured] %d ranks: %lld rebuilds checked, %lld slab crossings, %lld contacts\n",
                size, checked, crossings, contacts);
  EXPECT_GT(checked, 10);
  if (size > 1) {
    EXPECT_GT(crossings, 20);  // the boundaries were crossed
  }
  EXPECT_GT(contacts, 50);  // and the bodies are in contact
}

// (b) Trajectories (centres and orientations) after 2000 steps of the pour
// (27 ms: bodies crossing the slab boundaries, 74 contacts at the end)
// against the same scene run on one rank (MPI_COMM_SELF on rank 0).
// Bitwise equality needs every body to sum its sub-sphere forces, and every
// sub-sphere its pair forces, in the same order on every rank count; the
// pair lists are built from the same bins in the same slot order here, so
// the runs are in fact bitwise equal (measured 0 on 2 and 3 ranks). A
// rebalance or sort may reorder a sum; round-off (1e-16 relative) then grows
// through the contacts, fast for clumps (measured on 2 ranks, with the
// order differing somewhere after step 2000: 1e-13 m at 3000 steps, 8e-7 m at
// 4000, 5e-5 m at 5000). The bounds 1e-9 m and 1e-6 (quaternion
// components) allow round-off over this window; a lost ghost, contact or
// history gives > 1e-7 m.
void expect_short_run_matches_one_rank(const std::string& decomposition) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  constexpr int kSteps = 2000;
  auto par = clump_box(MPI_COMM_WORLD, decomposition);
  par->setup();
  par->run(kSteps);
  const auto end_par = gather_poses(*par, MPI_COMM_WORLD);
  double worst[2] = {0, 0};  // m, orientation (|dq|)
  if (rank == 0) {
    auto ser = clump_box(MPI_COMM_SELF);
    ser->setup();
    ser->run(kSteps);
    const auto end_ser = gather_poses(*ser, MPI_COMM_SELF);
    ASSERT_EQ(end_ser.size(), end_par.size());
    for (const auto& [id, a] : end_ser) {
      const auto& b = end_par.at(id);
      worst[0] = std::max(worst[0], std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
      double dq = 0;
      for (int d = 3; d < 7; ++d) dq += (a[d] - b[d]) * (a[d] - b[d]);
      worst[1] = std::max(worst[1], std::sqrt(dq));
    }
    std::printf(
        "[measured] clumps (%s) after %d steps (%lld contacts): max |x_N - x_1| %.3e m, "
        "max |q_N - q_1| %.3e\n",
        decomposition.c_str(), kSteps, ser->contact_count(), worst[0], worst[1]);
  }
  MPI_Bcast(worst, 2, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  EXPECT_LT(worst[0], 1e-9);
  EXPECT_LT(worst[1], 1e-6);
}

TEST(ClumpDecomposition, ShortRunMatchesOneRank) { expect_short_run_matches_one_rank("slab"); }

// The recursive bisection (issue 24 item 3) carries bodies the same way:
// ghost bodies with orientation and angular momentum, migration with the
// sub-sphere springs.
TEST(ClumpDecomposition, RcbShortRunMatchesOneRank) { expect_short_run_matches_one_rank("rcb"); }

// (c) Over 0.1 s (7500 steps) the trajectories decorrelate (from step ~4000,
// see above: the final kinetic energies differ by 7-9 %); the mean kinetic
// energy and contact count of the pouring, settling pile (sampled every 250
// steps from step 2750) must still agree with one rank. Measured: KE +0.13 %
// and contacts +0.5 % on 2 ranks, +0.11 % and +0.6 % on 3; bounds 5 % both.
// Runs on 3 ranks too (11 s oversubscribed), hence not named *LongRun*.
TEST(ClumpDecomposition, PourEnergyAndContactsAgreeWithOneRank) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  auto run = [](MPI_Comm comm) {
    auto s = clump_box(comm);
    s->setup();
    s->run(2500);
    double ke = 0, contacts = 0;
    int n = 0;
    for (int k = 0; k < 20; ++k) {
      s->run(250);
      ke += s->kinetic_energy();
      contacts += static_cast<double>(s->contact_count());
      ++n;
    }
    return std::array<double, 3>{ke / n, contacts / n, s->kinetic_energy()};
  };
  const auto par = run(MPI_COMM_WORLD);
  std::array<double, 3> ser{};
  if (rank == 0) ser = run(MPI_COMM_SELF);
  MPI_Bcast(ser.data(), 3, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (rank == 0)
    std::printf(
        "[measured] clumps, steps 2750-7500: mean KE %.4e vs %.4e J (%+.2f %%), mean contacts "
        "%.1f vs %.1f (%+.2f %%), final KE %.3e vs %.3e J\n",
        par[0], ser[0], 100 * (par[0] / ser[0] - 1), par[1], ser[1], 100 * (par[1] / ser[1] - 1),
        par[2], ser[2]);
  EXPECT_NEAR(par[0] / ser[0], 1.0, 0.05);
  EXPECT_NEAR(par[1] / ser[1], 1.0, 0.05);
}

}  // namespace
}  // namespace seeddem
