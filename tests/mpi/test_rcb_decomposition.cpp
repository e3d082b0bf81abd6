// Recursive coordinate bisection (simulation.decomposition: rcb, issue 24
// item 3) on 2, 3, 4 and 6 ranks (ctest runs these on all four; 4 and 6
// oversubscribed, for correctness only): the boxes tile the domain and
// balance the particle count, no particle is lost or duplicated while the
// bed flows across the cuts, and short runs match the one-rank run to
// round-off on a closed box and on a bed periodic in x and y (where boxes
// send images to themselves and across both seams, corners included).
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>

#include "engine/simulation.hpp"
#include "mpi_test_util.hpp"
#include "parallel/rcb_decomposition.hpp"

namespace seeddem {
namespace {

constexpr int kN = 1200;

// The vibrated bed of test_decomposition.cpp (60 x 40 mm, bottom at 11 Hz,
// 4 mm, off vertical) on rcb; `periodic`: open in x and y, periodic there,
// and thrown sideways so it flows across both seams.
// `threshold`: simulation.balance.threshold.
std::unique_ptr<Simulation> rcb_bed(MPI_Comm comm, bool periodic, double threshold = 1.05) {
  SimulationConfig cfg = test::seed_bed_config(Vec3(-0.03, -0.02, -0.006), Vec3(0.03, 0.02, 0.1));
  cfg.decomposition = "rcb";
  cfg.balance_threshold = threshold;
  cfg.domain.periodic = {periodic, periodic, false};
  auto sim = std::make_unique<Simulation>(comm, cfg, test::seed_bed_materials());
  if (periodic) {
    sim->walls = {test::vibrating_bottom(0.05, 0.04, Vec3(0.15, 0.1, 1))};
  } else {
    const Wall sides = test::box_sides(Vec3(-0.0295, -0.0195, -0.005), Vec3(0.0295, 0.0195, 0.095));
    sim->walls = {sides, test::vibrating_bottom(0.03, 0.02, Vec3(0.02, 0.01, 1))};
  }
  test::fill_seed_lattice(*sim, comm, kN, 14, 9, Vec3(-0.026, -0.016, test::kSeedRadius + 0.0003),
                          periodic ? Vec3(0.2, 0.1, -0.1) : Vec3(0, 0, -0.1));
  return sim;
}

int world_size() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size;
}

using test::min_image;

// Max |x_N - x_1| over all particles after `steps`, on every rank.
double gap_to_one_rank(bool periodic, long long steps) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  auto par = rcb_bed(MPI_COMM_WORLD, periodic);
  par->setup();
  par->run(steps);
  const auto end_par = test::gather_positions(*par, MPI_COMM_WORLD);
  double worst = 0;
  if (rank == 0) {
    auto ser = rcb_bed(MPI_COMM_SELF, periodic);
    ser->setup();
    ser->run(steps);
    const auto end_ser = test::gather_positions(*ser, MPI_COMM_SELF);
    worst = end_ser.size() == end_par.size() ? 0.0 : 1e300;
    for (const auto& [id, x] : end_ser) {
      const auto it = end_par.find(id);
      worst = std::max(worst, it == end_par.end()
                                  ? 1e300
                                  : min_image(x - it->second, ser->config().domain).norm());
    }
    std::printf("[measured] rcb, %s, %d ranks: max |x_N - x_1| after %lld steps: %.3e m\n",
                periodic ? "periodic x,y" : "closed box", world_size(), steps, worst);
  }
  MPI_Bcast(&worst, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  return worst;
}

TEST(Rcb, BoxesTileTheDomainAndBalanceTheCount) {
  if (world_size() < 2) GTEST_SKIP() << "needs 2 ranks";
  auto sim = rcb_bed(MPI_COMM_WORLD, false);
  sim->setup();
  const auto* rcb = dynamic_cast<const RcbDecomposition*>(&sim->decomposition());
  ASSERT_NE(rcb, nullptr) << sim->decomposition().describe();
  const auto& boxes = rcb->boxes();
  ASSERT_EQ(boxes.size(), static_cast<std::size_t>(world_size()));
  // A tiling: the volumes add up to the domain's and no two boxes overlap.
  const DomainBox& dom = sim->config().domain;
  const double vol = (dom.hi - dom.lo).prod();
  double sum = 0;
  for (std::size_t a = 0; a < boxes.size(); ++a) {
    sum += (boxes[a].hi - boxes[a].lo).prod();
    EXPECT_TRUE((boxes[a].hi.array() > boxes[a].lo.array()).all()) << "box " << a << " is empty";
    for (std::size_t b = a + 1; b < boxes.size(); ++b) {
      const Vec3 lo = boxes[a].lo.cwiseMax(boxes[b].lo), hi = boxes[a].hi.cwiseMin(boxes[b].hi);
      EXPECT_FALSE((hi.array() > lo.array()).all()) << "boxes " << a << " and " << b << " overlap";
    }
  }
  EXPECT_NEAR(sum / vol, 1.0, 1e-12);
  // Every owned particle is in its own box, and the counts are balanced
  // (the lattice puts whole columns at one coordinate: within 10 %).
  const DomainBox own = sim->decomposition().subdomain();
  for (std::size_t i = 0; i < sim->particles.n_local; ++i) {
    EXPECT_EQ(rcb->owner_of(sim->particles.x[i]), sim->decomposition().rank());
    ASSERT_TRUE((sim->particles.x[i].array() >= own.lo.array()).all() &&
                (sim->particles.x[i].array() < own.hi.array()).all());
  }
  const double imb = sim->decomposition().imbalance(sim->particles);
  if (sim->decomposition().rank() == 0)
    std::printf("[measured] rcb on %d ranks: imbalance %.3f after setup\n", world_size(), imb);
  EXPECT_LT(imb, 1.10);
  // Ghosts arrive, from linked ranks only.
  EXPECT_GT(sim->decomposition().sum(static_cast<long long>(sim->particles.n_ghost)), 0);
  EXPECT_LT(rcb->recv_peers(), static_cast<std::size_t>(world_size()) + 1);
}

TEST(Rcb, NoParticleLostOrDuplicatedWhileTheBedFlows) {
  for (bool periodic : {false, true}) {
    auto sim = rcb_bed(MPI_COMM_WORLD, periodic);
    sim->setup();
    const double m0 = sim->global_mass();
    for (int block = 0; block < 24; ++block) {
      sim->run(250);
      ASSERT_EQ(sim->global_count(), kN) << "at step " << sim->step_count();
      const auto pos = test::gather_positions(*sim, MPI_COMM_WORLD);
      ASSERT_EQ(pos.size(), static_cast<std::size_t>(kN))
          << "duplicated or lost ids at step " << sim->step_count()
          << (periodic ? " (periodic)" : "");
      ASSERT_NEAR(sim->global_mass(), m0, 1e-12 * m0);
    }
    EXPECT_EQ(sim->counters().lost_particles, 0);
    EXPECT_GT(sim->counters().rebuilds, 10);
    // A missing ghost or image lets seeds sink into each other (overlaps of
    // tens of per cent); a vibrated bed at 5 MPa stays below 5 %.
    EXPECT_LT(sim->max_overlap_ratio(), 0.05) << (periodic ? "periodic" : "closed");
  }
}

// As Decomposition.ShortRunMatchesOneRankToRoundOff: the ghost order
// differs from one rank's (slots by source rank), so force sums may be
// reordered and round-off grows through the contacts; a wrong or missing
// ghost, contact or spring gives > 1e-7 m.
TEST(Rcb, ClosedBoxMatchesOneRankToRoundOff) { EXPECT_LT(gap_to_one_rank(false, 1800), 1e-9); }

TEST(Rcb, PeriodicBedMatchesOneRankToRoundOff) { EXPECT_LT(gap_to_one_rank(true, 1800), 1e-9); }

// Without the cuts ever moving the test above would not see the migration
// of a rebalance: here every rebuild recuts (threshold 1) and the boxes do
// move, and the run still matches one rank.
TEST(Rcb, RecuttingAtEveryRebuildKeepsThePhysics) {
  if (world_size() < 2) GTEST_SKIP() << "needs 2 ranks";
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  auto sim = rcb_bed(MPI_COMM_WORLD, false, 1.0);
  sim->setup();
  const DomainBox first = sim->decomposition().subdomain();
  sim->run(1800);
  const DomainBox last = sim->decomposition().subdomain();
  const double moved =
      sim->decomposition().max((first.lo - last.lo).norm() + (first.hi - last.hi).norm());
  const auto end_par = test::gather_positions(*sim, MPI_COMM_WORLD);
  double worst = 0;
  if (rank == 0) {
    auto ser = rcb_bed(MPI_COMM_SELF, false);
    ser->setup();
    ser->run(1800);
    for (const auto& [id, x] : test::gather_positions(*ser, MPI_COMM_SELF))
      worst = std::max(worst, end_par.count(id) ? (x - end_par.at(id)).norm() : 1e300);
    std::printf(
        "[measured] rcb recut every rebuild, %d ranks: boxes moved %.3e m, max gap %.3e m\n",
        world_size(), moved, worst);
  }
  MPI_Bcast(&worst, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  EXPECT_GT(moved, 0.0);
  EXPECT_LT(worst, 1e-9);
}

}  // namespace
}  // namespace seeddem
