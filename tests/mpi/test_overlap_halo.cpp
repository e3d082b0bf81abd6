// The overlapped halo (SimulationConfig::overlap_halo): the per-step ghost
// forward is posted before the owned-owned pair forces and waited for
// before the pairs with a ghost. The pair order is the same with and
// without it, so the trajectories must agree bit for bit, on a closed box
// and on a bed periodic in x and y (on 2 ranks the x ring has one
// neighbour on both sides, the case where the two directions' messages
// could be confused).
#include <gtest/gtest.h>
#include <mpi.h>

#include "engine/simulation.hpp"
#include "mpi_test_util.hpp"

namespace seeddem {
namespace {

constexpr int kN = 800;

// The seed bed of mpi_test_util.hpp: 800 seeds, bottom vibrated off vertical.
std::unique_ptr<Simulation> vibrated_bed(MPI_Comm comm, bool periodic, bool overlap,
                                         const std::string& decomposition) {
  SimulationConfig cfg = test::seed_bed_config(Vec3(-0.06, -0.02, -0.006), Vec3(0.06, 0.02, 0.05));
  cfg.domain.periodic = {periodic, periodic, false};
  cfg.overlap_halo = overlap;
  cfg.decomposition = decomposition;
  auto sim = std::make_unique<Simulation>(comm, cfg, test::seed_bed_materials());
  sim->walls = {test::vibrating_bottom(0.08, 0.04, Vec3(0.15, 0.1, 1))};
  if (!periodic) {
    const Wall sides = test::box_sides(Vec3(-0.06, -0.02, -0.005), Vec3(0.06, 0.02, 0.05));
    sim->walls.push_back(sides);
  }
  test::fill_seed_lattice(*sim, comm, kN, 28, 9, Vec3(-0.054, -0.016, test::kSeedRadius + 0.0003),
                          Vec3(0.2, 0.1, -0.1));
  return sim;
}

void expect_bitwise_equal(bool periodic, const std::string& decomposition = "slab") {
  constexpr long long kSteps = 1500;
  std::map<std::int64_t, Vec3> end[2];
  long long rebuilds = 0;
  for (int overlap = 0; overlap < 2; ++overlap) {
    auto sim = vibrated_bed(MPI_COMM_WORLD, periodic, overlap == 1, decomposition);
    sim->setup();
    // The path under test is taken (on one rank there is no halo to overlap).
    EXPECT_EQ(sim->overlapping_halo(), overlap == 1 && sim->decomposition().size() > 1);
    sim->run(kSteps);
    end[overlap] = test::gather_positions(*sim, MPI_COMM_WORLD);
    rebuilds = sim->counters().rebuilds;
  }
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (rank != 0) return;
  // Most steps forward the ghosts (the path under test), not rebuild.
  EXPECT_LT(rebuilds, kSteps / 4);
  ASSERT_EQ(end[0].size(), static_cast<std::size_t>(kN));
  ASSERT_EQ(end[1].size(), static_cast<std::size_t>(kN));
  int differing = 0;
  for (const auto& [id, x] : end[0]) differing += !(x.array() == end[1].at(id).array()).all();
  std::printf(
      "[measured] overlap halo, %s, %s, %d ranks: %lld rebuilds in %lld steps, %d of %d "
      "positions differ\n",
      decomposition.c_str(), periodic ? "periodic x,y" : "closed box", size, rebuilds, kSteps,
      differing, kN);
  EXPECT_EQ(differing, 0);
}

TEST(OverlapHalo, ClosedBoxIsBitwiseTheBlockingForward) { expect_bitwise_equal(false); }

TEST(OverlapHalo, PeriodicRingIsBitwiseTheBlockingForward) { expect_bitwise_equal(true); }

// The recursive bisection posts one message per linked rank (itself too,
// for periodic images): the same bitwise agreement.
TEST(OverlapHalo, RcbClosedBoxIsBitwiseTheBlockingForward) { expect_bitwise_equal(false, "rcb"); }

TEST(OverlapHalo, RcbPeriodicIsBitwiseTheBlockingForward) { expect_bitwise_equal(true, "rcb"); }

}  // namespace
}  // namespace seeddem
