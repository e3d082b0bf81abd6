// Periodic boundaries under the decomposition (issue 3): a bed periodic in
// x and y on a vibrating bottom, driven sideways so it flows across both
// seams. x is the slab axis (the slabs form a ring), y is held whole by
// every rank (each makes its own images). Particles are never lost or
// duplicated, and a short run matches the one-rank run to round-off.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>

#include "engine/simulation.hpp"
#include "mpi_test_util.hpp"

namespace seeddem {
namespace {

constexpr double kR = 0.0018;
constexpr int kN = 1000;

std::unique_ptr<Simulation> periodic_bed(MPI_Comm comm) {
  SimulationConfig cfg = test::seed_bed_config(Vec3(-0.03, -0.02, -0.006), Vec3(0.03, 0.02, 0.1));
  cfg.domain.periodic = {true, true, false};
  auto sim = std::make_unique<Simulation>(comm, cfg, test::seed_bed_materials());
  // Wider than the box: the images beyond the seams stand on it too. The
  // direction throws the bed sideways.
  sim->walls = {test::vibrating_bottom(0.05, 0.04, Vec3(0.15, 0.1, 1))};
  test::fill_seed_lattice(*sim, comm, kN, 15, 10, Vec3(-0.028, -0.018, kR + 0.0003),
                          Vec3(0.2, 0.1, -0.1));
  return sim;
}

using test::gather_positions;

using test::min_image;

TEST(PeriodicDecomposition, FlowsAcrossTheSeamsWithoutLosingParticles) {
  auto sim = periodic_bed(MPI_COMM_WORLD);
  sim->setup();
  auto prev = gather_positions(*sim, MPI_COMM_WORLD);
  long long crossings = 0;
  for (int block = 0; block < 30; ++block) {
    sim->run(250);
    ASSERT_EQ(sim->global_count(), kN) << "at step " << sim->step_count();
    const auto pos = gather_positions(*sim, MPI_COMM_WORLD);
    ASSERT_EQ(pos.size(), static_cast<std::size_t>(kN))
        << "duplicated or lost ids at step " << sim->step_count();
    for (const auto& [id, x] : pos) {
      const Vec3 jump = x - prev.at(id);
      crossings += std::abs(jump.x()) > 0.03 || std::abs(jump.y()) > 0.02;
      // No particle sinks through the bottom at a seam (its lowest pose is
      // -A along z, a resting centre one radius above it).
      ASSERT_GT(x.z(), -0.004 + 0.5 * kR) << "particle " << id << " fell through the bottom";
    }
    prev = pos;
  }
  EXPECT_EQ(sim->counters().lost_particles, 0);
  const double overlap = sim->max_overlap_ratio();  // collective
  if (sim->decomposition().rank() == 0)
    std::printf("[measured] %lld seam crossings in 7500 steps on %d rank(s), max overlap %.3f\n",
                crossings, sim->decomposition().size(), overlap);
  EXPECT_GT(crossings, 20);
  // Overlaps stay those of a vibrated bed (a missing image lets particles
  // sink into each other across a seam: overlaps of tens of per cent).
  EXPECT_LT(overlap, 0.05);
}

TEST(PeriodicDecomposition, ShortRunMatchesOneRankToRoundOff) {
  // As in Decomposition.ShortRunMatchesOneRankToRoundOff, and across the
  // seams: a ghost sent over the ring seam carries x + L computed by its
  // sender, an image on one rank x + L computed locally: the same numbers.
  // Migration and image order can reorder force sums, so the bound is that
  // of round-off growing through the contact network: 1e-9 m; a missing
  // image or a lost spring gives > 1e-7 m.
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  auto par = periodic_bed(MPI_COMM_WORLD);
  par->setup();
  par->run(1800);
  const auto end_par = gather_positions(*par, MPI_COMM_WORLD);
  double worst = 0;
  if (rank == 0) {
    auto ser = periodic_bed(MPI_COMM_SELF);
    ser->setup();
    ser->run(1800);
    const auto end_ser = gather_positions(*ser, MPI_COMM_SELF);
    ASSERT_EQ(end_ser.size(), end_par.size());
    for (const auto& [id, x] : end_ser)
      worst = std::max(worst, min_image(x - end_par.at(id), ser->config().domain).norm());
    std::printf("[measured] periodic bed: max |x_N - x_1| after 1800 steps: %.3e m\n", worst);
  }
  MPI_Bcast(&worst, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  EXPECT_LT(worst, 1e-9);
}

}  // namespace
}  // namespace seeddem
