// Factories (insertion.N.rate, engine/particle_factory.hpp): the count and
// the mass follow the rate's clock, the particles land inside their source
// without overlapping anything, gids continue from the scene's, the
// inserted energy keeps the ledger closed, a full source reports what it
// could not place, and the state round-trips through save/load.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "scene_from_yaml.hpp"

namespace seeddem {
namespace {

// A tall empty domain, no walls: inserted particles fall freely.
std::string scene_text(const std::string& insertion, const std::string& gravity = "[0, 0, -9.81]",
                       double duration = 0.2) {
  return R"(
scene: {name: factory_test}
simulation:
  duration: )" +
         std::to_string(duration) + R"(
  gravity: )" +
         gravity +
         R"(
  domain: {min: [-0.03, -0.03, -0.5], max: [0.03, 0.03, 0.1]}
  seed: 5
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
interactions:
  - {materials: [seed, seed], friction: 0.5, restitution: 0.4}
insertion:
)" + insertion;
}

double sphere_mass(double r) { return 1080 * 4.0 / 3.0 * M_PI * r * r * r; }

// The smallest gap (distance - sum of radii) between particle i of p
// (owned, one rank) and any other.
double min_gap(const Particles& p, std::size_t i) {
  double g = 1e300;
  for (std::size_t j = 0; j < p.n_local; ++j)
    if (j != i) g = std::min(g, (p.x[i] - p.x[j]).norm() - p.radius[i] - p.radius[j]);
  return g;
}

TEST(Factory, CountRateFollowsItsClockInsideItsRegion) {
  auto scene = test::scene_from_yaml(scene_text(R"(
  - material: seed
    count: 10
    radius: 1.0e-3
    region: {min: [-0.02, -0.02, -0.45], max: [0.02, 0.02, -0.44]}
  - material: seed
    radius: 1.0e-3
    region: {min: [-0.02, -0.02, 0.05], max: [0.02, 0.02, 0.09]}
    rate: {count_per_s: 2000, start: 0.02, end: 0.12}
)"),
                                     "factory_count");
  Simulation& sim = *scene->sim;
  ASSERT_TRUE(scene->factories);
  const double interval = scene->factories->specs()[0].interval;
  // The default interval: the time to fall one diameter from rest.
  EXPECT_NEAR(interval, std::sqrt(4 * 1.0e-3 / 9.81), 1e-12);
  sim.setup();
  EXPECT_EQ(sim.inserted_during_run(), 0);
  std::set<std::int64_t> seen;
  for (std::size_t i = 0; i < sim.particles.n_local; ++i) seen.insert(sim.particles.gid[i]);
  long long last = 0;
  while (sim.time() < 0.2) {
    sim.step();
    const long long n = sim.inserted_during_run();
    const double t = sim.time();
    if (t < 0.02 - 1e-9) {
      EXPECT_EQ(n, 0) << t;
    }
    // A batch brings its interval's particles at its start: the count runs
    // at most one batch (plus rounding) ahead of rate x elapsed, never behind.
    const double expect = 2000 * std::min(std::max(t - 0.02, 0.0), 0.1);
    if (t > 0.02) {
      EXPECT_GE(n + 1, expect) << t;
      EXPECT_LE(n, expect + 2000 * interval + 1) << t;
    }
    if (n != last) {
      // The new particles: inside the region (centres r inside it), gids
      // continuing from the scene's 10, apart from everything.
      for (std::size_t i = 0; i < sim.particles.n_local; ++i) {
        const std::int64_t g = sim.particles.gid[i];
        if (seen.count(g)) continue;
        seen.insert(g);
        EXPECT_GE(g, 10);
        EXPECT_LT(g, 10 + 201);
        const Vec3& x = sim.particles.x[i];
        EXPECT_GE(x.x(), -0.02 + 1e-3 - 1e-12);
        EXPECT_LE(x.x(), 0.02 - 1e-3 + 1e-12);
        EXPECT_GE(x.z(), 0.05 + 1e-3 - 1e-12);
        EXPECT_LE(x.z(), 0.09 - 1e-3 + 1e-12);
        // At rest at the end of the step it was inserted in.
        EXPECT_LT(sim.particles.v[i].norm(), 1e-15);
        EXPECT_GE(min_gap(sim.particles, i), 0.0) << "particle " << g << " inserted at t = " << t;
      }
      last = n;
    }
  }
  EXPECT_EQ(sim.inserted_during_run(), 200);
  EXPECT_EQ(static_cast<long long>(seen.size()), 210);
  EXPECT_EQ(*seen.rbegin(), 209);  // ids 10 .. 209, none skipped
  EXPECT_EQ(scene->factories->totals(0).inserted, 200);
  EXPECT_EQ(scene->factories->totals(0).missed, 0);
  EXPECT_EQ(scene->factories->totals(0).batches,
            static_cast<long long>(std::ceil(0.1 / interval - 1e-9)));
}

TEST(Factory, MassRateReachesItsMassFromASizeTable) {
  auto scene = test::scene_from_yaml(scene_text(R"(
  - material: seed
    radius:
      table:
        - {radius: 0.8e-3, mass_fraction: 0.3}
        - {radius: 1.2e-3, mass_fraction: 0.7}
    region: {min: [-0.025, -0.025, 0.076], max: [0.025, 0.025, 0.088]}
    rate: {mass_per_s: 0.05, start: 0.0, end: 0.12, interval: 0.06}
)"),
                                     "factory_mass");
  Simulation& sim = *scene->sim;
  sim.setup();
  // A batch (3 g, 9 % of the region) falls out of its 12 mm region (and
  // one diameter) in 0.054 s, before the next: no collisions, no losses.
  // The batch at t = 0 goes in at setup: the first interval's 3 g.
  EXPECT_GE(scene->factories->totals(0).mass, 0.05 * 0.06);
  EXPECT_LE(scene->factories->totals(0).mass, 0.05 * 0.06 + sphere_mass(1.2e-3) + 1e-15);
  while (sim.time() < 0.15) sim.step();
  const double m = scene->factories->totals(0).mass;
  EXPECT_GE(m, 0.006 - 1e-15);
  EXPECT_LE(m, 0.006 + sphere_mass(1.2e-3));
  EXPECT_EQ(scene->factories->totals(0).batches, 2);
  EXPECT_EQ(scene->factories->totals(0).missed, 0);
  EXPECT_NEAR(sim.global_mass(), m, 1e-15);
  // The table's mass split, loosely (about 1300 particles).
  double small = 0;
  for (std::size_t i = 0; i < sim.particles.n_local; ++i)
    if (sim.particles.radius[i] < 1e-3) small += sim.particles.mass[i];
  EXPECT_NEAR(small / m, 0.3, 0.03);
}

TEST(Factory, ATotalStopsTheFactoryBeforeItsEnd) {
  auto scene = test::scene_from_yaml(scene_text(R"(
  - material: seed
    count: 50
    radius: 1.0e-3
    region: {min: [-0.02, -0.02, 0.05], max: [0.02, 0.02, 0.09]}
    rate: {count_per_s: 1000, interval: 0.01}
)"),
                                     "factory_total");
  Simulation& sim = *scene->sim;
  EXPECT_NEAR(scene->factories->specs()[0].last_time(), 0.05, 1e-15);
  sim.setup();
  while (sim.time() < 0.2) sim.step();
  EXPECT_EQ(sim.inserted_during_run(), 50);
  EXPECT_EQ(scene->factories->totals(0).batches, 5);
}

TEST(Factory, InsertedEnergyKeepsTheLedgerOfAFreeFallClosed) {
  // Batches fall apart (no contact): velocity Verlet is exact under
  // constant gravity, so the ledger closes to rounding only if the
  // inserted particles' kinetic and potential energy is booked. Each batch
  // is a layer (a region one diameter tall) above the last, which fell
  // longer and is faster: no batch catches up with another.
  auto scene = test::scene_from_yaml(scene_text(R"(
  - material: seed
    radius: 1.0e-3
    velocity: [0.02, 0, -0.2]
    region: {min: [-0.02, -0.02, 0.085], max: [0.02, 0.02, 0.0871]}
    rate: {count_per_s: 1000, start: 0.01, end: 0.1}
)"),
                                     "factory_energy");
  Simulation& sim = *scene->sim;
  sim.setup();
  while (sim.time() < 0.15) sim.step();
  ASSERT_GT(sim.global_count(), 80);
  const EnergyBalance b = sim.energy_balance();
  double expect = 0;  // KE + PE at insertion, from the particles' state now
  for (std::size_t i = 0; i < sim.particles.n_local; ++i) {
    const double m = sim.particles.mass[i];
    expect += 0.5 * m * sim.particles.v[i].squaredNorm() + m * 9.81 * sim.particles.x[i].z();
  }
  EXPECT_GT(b.inserted, 0.0);
  EXPECT_NEAR(b.inserted, expect, 1e-12 * std::abs(expect));
  EXPECT_LT(b.relative_error, 1e-12);
}

TEST(Factory, AFullRegionCarriesItsBatchAndReportsTheShortfall) {
  // Without gravity a lattice (9^3 sites 2.05 mm apart) fills the region
  // and stays: every site of the factory's region is within 1.78 mm of a
  // lattice particle, no candidate is free, every batch passes its
  // particles on, and the end reports them missed.
  auto scene = test::scene_from_yaml(scene_text(R"(
  - material: seed
    count: 729
    radius: 1.0e-3
    spacing: 2.05e-3
    region: {min: [-0.01, -0.01, 0.0], max: [0.01, 0.01, 0.02]}
  - material: seed
    radius: 1.0e-3
    region: {min: [-0.01, -0.01, 0.0], max: [0.0084, 0.0084, 0.0184]}
    rate: {count_per_s: 1000, start: 0.0, end: 0.05, interval: 0.01}
)",
                                                "[0, 0, 0]", 0.1),
                                     "factory_full");
  Simulation& sim = *scene->sim;
  const long long before = sim.particles.n_local;
  sim.setup();
  while (sim.time() < 0.1) sim.step();
  EXPECT_EQ(sim.global_count(), before);
  EXPECT_EQ(scene->factories->totals(0).inserted, 0);
  EXPECT_EQ(scene->factories->totals(0).missed, 50);
  std::map<std::string, double> m;
  scene->factories->add_metrics(m);
  EXPECT_EQ(m.at("factory_0_missed"), 50);
}

TEST(Factory, StateRoundTripsThroughSaveAndLoad) {
  const std::string text = scene_text(R"(
  - material: seed
    radius: 1.0e-3
    region: {min: [-0.02, -0.02, 0.05], max: [0.02, 0.02, 0.09]}
    rate: {count_per_s: 2000, end: 0.1}
)");
  auto a = test::scene_from_yaml(text, "factory_state_a");
  a->sim->setup();
  while (a->sim->time() < 0.05) a->sim->step();
  Scene::State st;
  a->save_state(st);
  auto b = test::scene_from_yaml(text, "factory_state_b");
  b->load_state(st);
  EXPECT_EQ(b->factories->totals(0).inserted, a->factories->totals(0).inserted);
  EXPECT_EQ(b->factories->totals(0).batches, a->factories->totals(0).batches);
  Scene::State st2;
  b->save_state(st2);
  EXPECT_EQ(st, st2);
  // A checkpoint without the factory's state is refused, by name.
  Scene::State none;
  try {
    b->load_state(none);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("insertion.0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace seeddem
