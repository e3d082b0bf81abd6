// The energy ledger (Simulation::energy_balance): kinetic + potential +
// elastic + dissipated + removed = initial + wall work + scene-force work,
// up to the run's numerical error, which is what the ledger reports.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dem_test_util.hpp"

namespace seeddem {
namespace {

using test::Mat;

const Mat kSeed{5e6, 0.3, 1200.0};
const Mat kSteel{2e11, 0.3, 7800.0};
constexpr double kR = 2e-3;

using test::rayleigh;

// Elastic, frictionless bounces under gravity: nothing dissipated, and the
// balance error is the integrator's (it halves at least 3x with dt / 2).
TEST(EnergyLedger, ElasticBouncesDissipateNothing) {
  double err[2];
  for (int level = 0; level < 2; ++level) {
    const auto mats = test::two_materials(kSeed, kSteel, 1.0, 0.0);
    auto sim = test::make_sim(mats, (level ? 0.05 : 0.1) * rayleigh(kR, kSeed), Vec3(0, 0, -9.81),
                              0.1, 0.2 * kR);
    sim->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3(0, 0, 1)));
    sim->particles.add_sphere(0, 0, kR, kSeed.rho, Vec3(0, 0, 3 * kR), Vec3(0, 0, -0.3));
    sim->setup();
    double worst = 0;
    for (int s = 0; s < 20000 * (level + 1); ++s) {
      sim->step();
      worst = std::max(worst, std::abs(sim->energy_balance().relative_error));
    }
    const EnergyBalance b = sim->energy_balance();
    std::printf(
        "[measured] elastic bounces dt %s: max |error|/turnover %.3e, dissipated %.2e J "
        "(initial %.3e J)\n",
        level ? "0.05 T_R" : "0.1 T_R", worst, b.dissipated, b.initial);
    EXPECT_LT(std::abs(b.dissipated), 1e-12);
    EXPECT_LT(worst, level ? 1e-3 : 5e-3);  // measured 2.8e-3 / 5.4e-4
    err[level] = worst;
  }
  EXPECT_GT(err[0] / err[1], 3.0);  // second order (measured 5.2)
}

// A damped ball bouncing to rest on a plane: the lost energy is in
// `dissipated`. The ledger integrates each contact's dissipated power at the
// velocity the force loop sees (half a step behind, as the damping force
// itself), so its error is first order in dt: it halves with dt (measured
// 1.6e-2, 7.8e-3, 3.8e-3 of the turnover at 0.1, 0.05, 0.025 T_R).
TEST(EnergyLedger, DampedBouncesDissipateWhatTheyLoseToFirstOrder) {
  double rel[2];
  for (int level = 0; level < 2; ++level) {
    const auto mats = test::two_materials(kSeed, kSteel, 0.4, 0.0);
    auto sim = test::make_sim(mats, (level ? 0.05 : 0.1) * rayleigh(kR, kSeed), Vec3(0, 0, -9.81),
                              0.1, 0.2 * kR);
    sim->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3(0, 0, 1)));
    sim->particles.add_sphere(0, 0, kR, kSeed.rho, Vec3(0, 0, 5 * kR));
    sim->setup();
    const double e0 = sim->kinetic_energy() + sim->potential_energy();
    sim->run(static_cast<long long>(0.3 / sim->config().dt));
    const EnergyBalance b = sim->energy_balance();
    const double lost = e0 - (b.kinetic + b.potential + b.elastic);
    std::printf(
        "[measured] damped bounces dt %s: lost %.5e J, dissipated %.5e J, error %.2e J "
        "(relative %.2e)\n",
        level ? "0.05 T_R" : "0.1 T_R", lost, b.dissipated, b.error, b.relative_error);
    EXPECT_LT(b.kinetic, 1e-3 * lost);                             // it came to rest
    EXPECT_NEAR(b.dissipated / lost, 1.0, level ? 2.5e-2 : 5e-2);  // measured 1.032, 1.016
    rel[level] = b.relative_error;
  }
  EXPECT_NEAR(rel[0] / rel[1], 2.0, 0.3);  // first order
}

// Seeds on a vibrating plate: the plate's work comes out as dissipation and
// bed energy, with a small balance error.
TEST(EnergyLedger, VibratingWallWorkIsAccountedFor) {
  const auto mats = test::two_materials(kSeed, kSteel, 0.5, 0.4);
  auto sim = test::make_sim(mats, 0.1 * rayleigh(kR, kSeed), Vec3(0, 0, -9.81), 0.1, 0.2 * kR);
  Wall plate = test::plane_wall(Vec3::Zero(), Vec3(0, 0, 1));
  plate.motion.translation = MotionLaw::Translation::sine;
  plate.motion.direction = Vec3::UnitZ();
  plate.motion.amplitude = 1e-3;
  plate.motion.frequency = 20.0;
  sim->walls.push_back(plate);
  int id = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 3; ++k)
        sim->particles.add_sphere(id++, 0, kR, kSeed.rho,
                                  Vec3(4.2e-3 * i + 1e-4 * k, 4.2e-3 * j, 2.5e-3 + 4.2e-3 * k));
  sim->setup();
  sim->run(static_cast<long long>(0.3 / sim->config().dt));
  const EnergyBalance b = sim->energy_balance();
  std::printf(
      "[measured] vibrated bed: wall work %.4e J, dissipated %.4e J, error %.2e J "
      "(relative %.2e)\n",
      b.wall_work, b.dissipated, b.error, b.relative_error);
  EXPECT_GT(b.wall_work, 0.0);
  EXPECT_GT(b.dissipated, 0.5 * b.wall_work);
  EXPECT_LT(b.relative_error, 5e-2);  // measured 3.1e-2 at 0.1 T_R (first order, see above)
}

}  // namespace
}  // namespace seeddem
