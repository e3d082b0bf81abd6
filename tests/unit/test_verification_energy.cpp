// Integration accuracy and static equilibrium through the whole engine:
// energy conservation of elastic frictionless impacts (per contact and in a
// many-body box), the analytic Hertz overlap of a resting sphere, and the
// overlap in a poured pile at the default time step.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "dem_test_util.hpp"

namespace seeddem {
namespace {
using test::Mat;

const Mat kSeed{3.75e8, 0.25, 1080};        // paper 000's rice seed
const Mat kAluminium{7.17e10, 0.33, 2810};  // 7075
constexpr double kR = 0.0018;

// Relative energy error of one elastic, frictionless sphere-wall impact.
double impact_energy_error(double dt_factor, double phase) {
  const double tr = rayleigh_time_step(kR, kSeed.rho, kSeed.E, kSeed.nu);
  MaterialTable mats = test::two_materials(kSeed, kAluminium, 1.0, 0.0);
  auto sim = test::make_sim(mats, dt_factor * tr, Vec3::Zero(), 1.0, 0.5 * kR);
  sim->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3::UnitZ()));
  const double v = 1.0;
  // `phase` shifts where in a step the contact starts.
  sim->particles.add_sphere(0, 0, kR, kSeed.rho,
                            Vec3(0, 0, kR + (1 + phase) * v * sim->config().dt), Vec3(0, 0, -v));
  sim->setup();
  const double e0 = sim->kinetic_energy();
  for (int s = 0; s < 100000; ++s) {
    sim->step();
    if (sim->particles.v[0].z() > 0 && sim->particles.x[0].z() > kR + 1e-9) break;
  }
  return std::abs(sim->kinetic_energy() + sim->elastic_energy() - e0) / e0;
}

TEST(Integration, SphereWallImpactEnergyAndOrder) {
  // Averaged over the phase at which the contact starts (the error of one
  // impact depends on it).
  auto mean_error = [](double f) {
    double s = 0;
    for (int k = 0; k < 64; ++k) s += impact_energy_error(f, k / 64.0);
    return s / 64;
  };
  const double e1 = mean_error(0.2), e2 = mean_error(0.1), e4 = mean_error(0.05);
  std::printf(
      "[measured] impact energy error dt=0.2TR %.3e, 0.1TR %.3e, 0.05TR %.3e, "
      "orders %.2f %.2f\n",
      e1, e2, e4, std::log2(e1 / e2), std::log2(e2 / e4));
  EXPECT_LT(e1, 1e-3);
  // Velocity Verlet is second order. The post-contact error is not a clean
  // C dt^2 (the Hertz force's second derivative is unbounded at first
  // touch, and a symplectic scheme's error leaves with the particle): the
  // local order measured grows from ~1.4 to ~2.5 to ~3.5 (at 0.025 TR) as
  // dt halves. Over the two halvings asked for it averages ~1.9.
  EXPECT_GT(0.5 * std::log2(e1 / e4), 1.8);
}

TEST(Integration, ElasticGasInBoxConservesEnergy) {
  // ~1000 elastic frictionless spheres in a closed box, no gravity: total
  // energy (kinetic + Hertz elastic) within 1e-3 over 1e4 contacts at
  // dt = 0.05 Rayleigh.
  const double tr = rayleigh_time_step(kR, kSeed.rho, kSeed.E, kSeed.nu);
  MaterialTable mats = test::two_materials(kSeed, kAluminium, 1.0, 0.0);
  auto sim = test::make_sim(mats, 0.05 * tr, Vec3::Zero(), 0.05, 0.5 * kR);
  const double L = 0.04;
  Wall box;
  box.name = "box";
  box.material = 1;
  box.facets = make_box_facets(Vec3::Constant(-L / 2), Vec3::Constant(L / 2),
                               kBottom | kTop | kXmin | kXmax | kYmin | kYmax);
  sim->walls.push_back(box);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nv(0.0, 1.0);
  const int n = 10;
  const double a = (L - 2.4 * kR) / (n - 1);
  int id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Vec3 x = Vec3::Constant(-L / 2 + 1.2 * kR) + a * Vec3(i, j, k);
        sim->particles.add_sphere(id++, 0, kR, kSeed.rho, x, Vec3(nv(rng), nv(rng), nv(rng)));
      }
  sim->setup();
  const double e0 = sim->kinetic_energy() + sim->elastic_energy();
  double worst = 0;
  long long steps = 0;
  while (sim->counters().contacts_started < 10000 && steps < 400000) {
    sim->step();
    if (++steps % 200 == 0)
      worst = std::max(worst, std::abs(sim->kinetic_energy() + sim->elastic_energy() - e0) / e0);
  }
  worst = std::max(worst, std::abs(sim->kinetic_energy() + sim->elastic_energy() - e0) / e0);
  std::printf("[measured] elastic gas: %lld contacts in %lld steps, max |dE|/E %.3e\n",
              sim->counters().contacts_started, steps, worst);
  EXPECT_GE(sim->counters().contacts_started, 10000);
  EXPECT_LT(worst, 1e-3);
}

TEST(Equilibrium, RestingSphereHasHertzOverlapAndNoDrift) {
  // delta = (3 m g / (4 E* sqrt(R)))^(2/3) for a sphere resting on a plane.
  const double tr = rayleigh_time_step(kR, kSeed.rho, kSeed.E, kSeed.nu);
  MaterialTable mats = test::two_materials(kSeed, kAluminium, 0.48, 0.32);
  const Vec3 g(0, 0, -9.81);
  auto sim = test::make_sim(mats, 0.2 * tr, g, 1.0, 0.5 * kR);
  sim->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3::UnitZ()));
  sim->particles.add_sphere(0, 0, kR, kSeed.rho, Vec3(0.001, -0.002, kR), Vec3::Zero());
  const Vec3 x0 = sim->particles.x[0];
  sim->setup();
  const double m = sim->particles.mass[0];
  const double E_star = test::e_star(kSeed, kAluminium);
  const double expected = std::pow(3 * m * 9.81 / (4 * E_star * std::sqrt(kR)), 2.0 / 3.0);
  const long long steps = static_cast<long long>(1.0 / sim->config().dt);
  sim->run(steps);
  const double overlap = kR - sim->particles.x[0].z();
  const double drift = (sim->particles.x[0] - x0).head<2>().norm();
  std::printf("[measured] resting overlap %.6e (Hertz %.6e, rel. err %.2e), drift %.2e m\n",
              overlap, expected, overlap / expected - 1, drift);
  EXPECT_NEAR(overlap / expected, 1.0, 1e-3);
  EXPECT_LT(drift, 1e-9);
}

TEST(Equilibrium, PouredPileOverlapBelowOnePercent) {
  // 500 seed-like spheres (E = 375 MPa) poured into a 30 x 30 mm box at the
  // default time step (0.2 Rayleigh): the largest overlap stays below 1 % of
  // the radius, while pouring and once settled.
  const double tr = rayleigh_time_step(kR, kSeed.rho, kSeed.E, kSeed.nu);
  MaterialTable mats = test::two_materials(kSeed, kAluminium, 0.42, 0.48, 0.32, 0.48);
  auto sim = test::make_sim(mats, 0.2 * tr, Vec3(0, 0, -9.81), 0.1, 0.5 * kR);
  Wall box;
  box.name = "box";
  box.material = 1;
  box.facets = make_box_facets(Vec3(-0.015, -0.015, 0), Vec3(0.015, 0.015, 0.08), kBoxOpenTop);
  sim->walls.push_back(box);
  int id = 0;
  for (int k = 0; id < 500; ++k)
    for (int i = 0; i < 7 && id < 500; ++i)
      for (int j = 0; j < 7 && id < 500; ++j) {
        const int g = id++;  // (one statement: the argument order is unspecified)
        sim->particles.add_sphere(g, 0, kR, kSeed.rho,
                                  Vec3(-0.012 + 0.004 * i + 1e-4 * ((g * 7) % 3 - 1),
                                       -0.012 + 0.004 * j, kR + 0.0002 + 0.004 * k),
                                  Vec3::Zero());
      }
  sim->setup();
  double worst_pour = 0;
  const long long steps = static_cast<long long>(0.3 / sim->config().dt);
  for (long long s = 0; s < steps; ++s) {
    sim->step();
    if (s % 50 == 0) worst_pour = std::max(worst_pour, sim->max_overlap_ratio());
  }
  const double settled = sim->max_overlap_ratio();
  std::printf(
      "[measured] poured pile: max overlap/R while pouring %.4f %%, settled %.4f %%, "
      "KE %.2e J\n",
      100 * worst_pour, 100 * settled, sim->kinetic_energy());
  EXPECT_EQ(sim->global_count(), 500);
  EXPECT_LT(worst_pour, 0.01);
  EXPECT_LT(settled, 0.01);
}

}  // namespace
}  // namespace seeddem
