// The same physics on any rank count: particles never lost or duplicated,
// trajectories equal to the one-rank run to round-off over a short window,
// and the global observables of a longer run within statistical bounds.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "engine/simulation.hpp"
#include "mpi_test_util.hpp"
#include "parallel/slab_decomposition.hpp"

namespace seeddem {
namespace {

constexpr double kR = 0.0018;

// A vibrated bed: 1200 spheres in a 60 x 40 mm box, bottom at 11 Hz, 4 mm.
SimulationConfig bed_config() {
  return test::seed_bed_config(Vec3(-0.031, -0.021, -0.006), Vec3(0.031, 0.021, 0.1));
}
std::unique_ptr<Simulation> vibrated_bed(MPI_Comm comm, int nparticles = 1200,
                                         const SimulationConfig& cfg = bed_config()) {
  auto sim = std::make_unique<Simulation>(comm, cfg, test::seed_bed_materials());
  const Wall sides = test::box_sides(Vec3(-0.03, -0.02, -0.005), Vec3(0.03, 0.02, 0.095));
  // Off-vertical: the bed flows sideways.
  sim->walls = {sides, test::vibrating_bottom(0.03, 0.02, Vec3(0.02, 0.01, 1))};
  test::fill_seed_lattice(*sim, comm, nparticles, 14, 9, Vec3(-0.026, -0.016, kR + 0.0003),
                          Vec3(0, 0, -0.1));
  return sim;
}

using test::gather_positions;

TEST(Decomposition, UsesAllRanksAndBalancesByCount) {
  auto sim = vibrated_bed(MPI_COMM_WORLD);
  sim->setup();
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  EXPECT_EQ(sim->decomposition().size(), size);
  const double imb = sim->decomposition().imbalance(sim->particles);
  EXPECT_LT(imb, 1.10) << sim->decomposition().describe();
  EXPECT_GT(sim->decomposition().sum(static_cast<long long>(sim->particles.n_ghost)), 0);
}

TEST(Decomposition, NoParticleLostOrDuplicated) {
  auto sim = vibrated_bed(MPI_COMM_WORLD);
  sim->setup();
  const double m0 = sim->global_mass();
  for (int block = 0; block < 40; ++block) {
    sim->run(250);
    ASSERT_EQ(sim->global_count(), 1200) << "at step " << sim->step_count();
    const auto pos = gather_positions(*sim, MPI_COMM_WORLD);
    ASSERT_EQ(pos.size(), 1200u) << "duplicated or lost ids at step " << sim->step_count();
    ASSERT_NEAR(sim->global_mass(), m0, 1e-12 * m0);
  }
  EXPECT_GT(sim->counters().rebuilds, 10);
}

TEST(Decomposition, ShortRunMatchesOneRankToRoundOff) {
  // Bitwise equality is possible only while every particle sums its contact
  // forces in the same order on every rank count. Migration keeps the
  // relative order of owned particles and ghosts are appended after them,
  // so on this scene the runs are in fact bitwise equal (measured 0 m on 2
  // and 3 ranks); a rebalance or a different insertion order may reorder
  // the sums, after which round-off (1e-16 relative) grows through the
  // contact network. The bound 1e-9 m allows that; a wrong ghost, a lost
  // contact or a lost history gives > 1e-7 m.
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  auto par = vibrated_bed(MPI_COMM_WORLD);
  par->setup();
  par->run(1500);  // settle into contact (same on both sides, below)
  const auto start = gather_positions(*par, MPI_COMM_WORLD);
  par->run(300);
  const auto end_par = gather_positions(*par, MPI_COMM_WORLD);
  double worst = 0;
  if (rank == 0) {
    auto ser = vibrated_bed(MPI_COMM_SELF);
    ser->setup();
    ser->run(1800);
    const auto end_ser = gather_positions(*ser, MPI_COMM_SELF);
    ASSERT_EQ(end_ser.size(), end_par.size());
    for (const auto& [id, x] : end_ser) worst = std::max(worst, (x - end_par.at(id)).norm());
    std::printf("[measured] max |x_N - x_1| after 1800 steps: %.3e m\n", worst);
  }
  MPI_Bcast(&worst, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  EXPECT_LT(worst, 1e-9);
  (void)start;
}

TEST(Decomposition, LongRunObservablesAgreeWithOneRank) {
  // Over 0.5 s of vibration the trajectories decorrelate; the bed's mean
  // height and kinetic energy must still agree within statistical bounds.
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  auto run = [](MPI_Comm comm) {
    auto s = vibrated_bed(comm);
    s->setup();
    s->run(static_cast<long long>(0.25 / s->config().dt));  // settle + start vibrating
    double h = 0, ke = 0;
    int n = 0;
    const long long every = static_cast<long long>(0.005 / s->config().dt);
    for (int k = 0; k < 100; ++k) {  // 0.5 s, 5.5 cycles
      s->run(every);
      double z = 0;
      for (std::size_t i = 0; i < s->particles.n_local; ++i) z += s->particles.x[i].z();
      h += s->decomposition().sum(z) / 1200;
      ke += s->kinetic_energy() / 1200;
      ++n;
    }
    return std::make_pair(h / n, ke / n);
  };
  const auto par = run(MPI_COMM_WORLD);
  double ser[2] = {0, 0};
  if (rank == 0) {
    const auto s = run(MPI_COMM_SELF);
    ser[0] = s.first, ser[1] = s.second;
  }
  MPI_Bcast(ser, 2, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (rank == 0)
    std::printf("[measured] mean height %.5e vs %.5e m, KE/particle %.4e vs %.4e J\n", par.first,
                ser[0], par.second, ser[1]);
  EXPECT_NEAR(par.first / ser[0], 1.0, 0.02);
  EXPECT_NEAR(par.second / ser[1], 1.0, 0.15);
}

// simulation.balance (issue 24 item 5): the threshold and the interval are
// honoured. The cuts of a flowing bed move when every imbalance is acted on
// at every rebuild (threshold 1, interval 1), and stay where setup put them
// when only the first rebuild looks (interval 10^9) or no imbalance is
// large enough (threshold 10^9: the initial equal-width slabs).
std::vector<double> cuts_of(Simulation& sim) {
  return dynamic_cast<SlabDecomposition&>(sim.decomposition()).cuts();
}

TEST(Decomposition, BalanceThresholdAndIntervalAreHonoured) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size < 2) GTEST_SKIP() << "needs 2 ranks";
  struct Case {
    double threshold;
    int interval;
    bool moves;
  } cases[] = {{1.0, 1, true}, {1.0, 1000000000, false}, {1e9, 1, false}};
  for (const Case& c : cases) {
    SimulationConfig cfg = bed_config();
    cfg.balance_threshold = c.threshold;
    cfg.balance_interval = c.interval;
    auto sim = vibrated_bed(MPI_COMM_WORLD, 1200, cfg);
    sim->setup();
    const std::vector<double> first = cuts_of(*sim);
    sim->run(3000);
    ASSERT_GT(sim->counters().rebuilds, 5);
    const std::vector<double> last = cuts_of(*sim);
    EXPECT_EQ(last != first, c.moves) << "threshold " << c.threshold << ", interval " << c.interval
                                      << ": " << sim->decomposition().describe();
    if (c.threshold > 1e8) {
      // Never recut: the equal-width slabs of the constructor.
      const int ax = dynamic_cast<SlabDecomposition&>(sim->decomposition()).axis();
      const double lo = cfg.domain.lo[ax], ext = cfg.domain.hi[ax] - lo;
      for (int r = 1; r < size; ++r) EXPECT_NEAR(last[r], lo + ext * r / size, 1e-12);
    }
    EXPECT_EQ(sim->global_count(), 1200);
  }
}

TEST(Decomposition, RefusesTooManyRanksForTheDomain) {
  DomainBox box{Vec3::Zero(), Vec3(0.01, 0.01, 0.01)};
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size < 2) GTEST_SKIP();
  try {
    make_decomposition(MPI_COMM_WORLD, box, 0.006);
    FAIL() << "expected a refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("largest usable rank count is 1"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace seeddem
