// A non-finite particle on one rank stops every rank at the same step with
// NonFiniteState (no abort, no hang); only the rank holding it names it.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <limits>

#include "engine/simulation.hpp"

namespace seeddem {
namespace {

TEST(NonFinite, OneRankStopsAllRanksAtTheSameStep) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  MaterialTable mats;
  mats.add_material({"p", 1000, 1e7, 0.3});
  mats.set_interaction(0, 0, {0.3, 0.5, 0.0});
  SimulationConfig cfg;
  cfg.dt = 1e-5;
  cfg.gravity = Vec3(0, 0, -9.81);
  cfg.domain.lo = Vec3(-0.1, -0.01, -0.01);
  cfg.domain.hi = Vec3(0.1, 0.01, 0.05);
  cfg.skin = 5e-4;
  Simulation sim(MPI_COMM_WORLD, cfg, mats);
  if (rank == 0)
    for (int i = 0; i < 40; ++i)
      sim.particles.add_sphere(i, 0, 1e-3, 1000, Vec3(-0.095 + 0.005 * i, 0, 0.01));
  sim.setup();
  sim.run(5);
  // The last rank poisons one of its own particles.
  const bool poison = rank == size - 1 && sim.particles.n_local > 0;
  if (poison) sim.particles.v[0].x() = std::numeric_limits<double>::quiet_NaN();
  long long stopped_at = -1;
  bool here = false;
  for (int s = 0; s < 10 && stopped_at < 0; ++s) {
    try {
      sim.step();
    } catch (const NonFiniteState& e) {
      stopped_at = sim.step_count();
      here = e.here();
    }
  }
  long long lo = 0, hi = 0;
  MPI_Allreduce(&stopped_at, &lo, 1, MPI_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(&stopped_at, &hi, 1, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  EXPECT_GT(lo, 0);   // every rank stopped ...
  EXPECT_EQ(lo, hi);  // ... at the same step
  EXPECT_EQ(here, poison);
}

}  // namespace
}  // namespace seeddem
