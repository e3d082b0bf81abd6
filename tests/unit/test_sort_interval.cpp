// simulation.sort_interval (issue 24 item 5): 1 sorts the owned particles
// at every list rebuild. The test used to be rebuilds % N == 1, never true
// for N = 1, so 1 ran bitwise as 0 (never). Free-falling spheres (no
// contacts: the order cannot change their bits) crossing cells over many
// rebuilds, inserted in a shuffled order: N = 1 must differ in storage
// order from N = 0 (never sorted) and from N = 10^6 (sorted at the first
// rebuild only), with the same positions to the bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

#include "dem_test_util.hpp"

namespace seeddem {
namespace {

struct FallResult {
  std::vector<std::int64_t> order;
  std::map<std::int64_t, Vec3> x;
  long long rebuilds = 0;
};

FallResult fall(int sort_interval) {
  const test::Mat seed{5e6, 0.25, 1080}, steel{2e11, 0.3, 7800};
  MaterialTable m = test::two_materials(seed, steel, 0.5, 0.5);
  auto sim = test::make_sim(m, 1e-5, Vec3(0, 0, -9.81), 0.2, 1e-4);
  SimulationConfig cfg = sim->config();
  cfg.sort_interval = sort_interval;
  sim = std::make_unique<Simulation>(MPI_COMM_WORLD, cfg, m);
  std::vector<int> slots(216);
  for (int k = 0; k < 216; ++k) slots[k] = k;
  std::shuffle(slots.begin(), slots.end(), std::mt19937_64(7));
  for (int id = 0; id < 216; ++id) {
    const int k = slots[id];
    // 6 x 6 x 6 sites 5 mm apart, a small horizontal speed each so the
    // spheres cross cells sideways too.
    const Vec3 x(-0.0125 + 0.005 * (k % 6), -0.0125 + 0.005 * ((k / 6) % 6), 0.005 * (k / 36));
    sim->particles.add_sphere(id, 0, 1e-3, seed.rho, x, Vec3(0.05 * ((k % 3) - 1), 0.0, 0.0));
  }
  sim->setup();
  sim->run(3000);
  FallResult r;
  r.rebuilds = sim->counters().rebuilds;
  for (std::size_t i = 0; i < sim->particles.n_local; ++i) {
    r.order.push_back(sim->particles.gid[i]);
    r.x[sim->particles.gid[i]] = sim->particles.x[i];
  }
  return r;
}

TEST(SortInterval, OneSortsAtEveryRebuild) {
  const FallResult never = fall(0), every = fall(1), first_only = fall(1000000);
  ASSERT_GT(every.rebuilds, 10);
  EXPECT_NE(every.order, never.order) << "sort_interval 1 never sorted";
  EXPECT_NE(every.order, first_only.order) << "sort_interval 1 sorted at the first rebuild only";
  EXPECT_NE(first_only.order, never.order);
  for (const auto& [gid, x] : never.x) {
    EXPECT_EQ(every.x.at(gid), x) << gid;
    EXPECT_EQ(first_only.x.at(gid), x) << gid;
  }
}

}  // namespace
}  // namespace seeddem
