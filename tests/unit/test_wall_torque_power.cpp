// Wall torque and wall power (issue 25: the metering plate's drive torque
// and power, as a LIGGGHTS or EDEM user reads them): a sphere resting on a
// floor that rises at constant speed u, off the floor's centre. At rest on
// the floor the contact force is the weight m g exactly, so
//   torque about the floor's reference point (its centre, moving with it)
//     = (x0, y0, 0) x (0, 0, -m g) = (-y0 m g, x0 m g, 0),
//   power the floor delivers = m g u.
// And a turntable: a sphere held on a rotating plate by friction turns with
// it; the drive torque about the axis times the angular velocity is the
// drive power, which the plate's own power figure must equal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "dem_test_util.hpp"

namespace seeddem {
namespace {

TEST(WallTorquePower, RisingFloorCarriesTheWeightOffCentre) {
  const test::Mat seed{3.75e8, 0.25, 1080}, al{7.17e10, 0.33, 2810};
  const double R = 0.0018, g = 9.81, u = 0.01, x0 = 0.02, y0 = -0.01;
  MaterialTable mats = test::two_materials(seed, al, 0.3, 0.5);
  auto sim = test::make_sim(mats, 0.2 * test::rayleigh(R, seed), Vec3(0, 0, -g), 0.2, 0.5 * R);
  Wall floor;
  floor.name = "floor";
  floor.material = 1;
  floor.facets.push_back(make_rectangle(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 0.05, 0.05));
  floor.motion.translation = MotionLaw::Translation::linear;
  floor.motion.velocity = Vec3(0, 0, u);
  sim->walls.push_back(floor);
  sim->particles.add_sphere(0, 0, R, seed.rho, Vec3(x0, y0, R));
  sim->setup();
  sim->run(static_cast<long long>(0.2 / sim->config().dt));  // settled, riding up
  const double w = sim->particles.mass[0] * g;
  const Vec3 T = sim->wall_torques()[0];
  const double P = sim->wall_powers()[0];
  std::printf(
      "[measured] rising floor: torque (%.6e, %.6e, %.6e) N m (want %.6e, %.6e, 0), "
      "power %.6e W (want m g u = %.6e)\n",
      T.x(), T.y(), T.z(), -y0 * w, x0 * w, P, w * u);
  EXPECT_NEAR(T.x(), -y0 * w, 1e-6 * std::abs(y0 * w));
  EXPECT_NEAR(T.y(), x0 * w, 1e-6 * std::abs(x0 * w));
  EXPECT_NEAR(T.z(), 0.0, 1e-9 * std::abs(x0 * w));
  EXPECT_NEAR(P, w * u, 1e-6 * w * u);
}

TEST(WallTorquePower, TurntableDriveTorqueTimesOmegaIsTheDrivePower) {
  // A sphere at r0 on a plate spun up to Omega about z: while friction
  // accelerates it the plate delivers power; P = T_z Omega at every step
  // (contact point velocity = Omega x r), and once the sphere turns with
  // the plate (centripetal force from friction) T_z and P fall to ~0.
  const test::Mat seed{3.75e8, 0.25, 1080}, al{7.17e10, 0.33, 2810};
  const double R = 0.0018, g = 9.81, Omega = 2.0, r0 = 0.03;
  MaterialTable mats = test::two_materials(seed, al, 0.3, 0.8);
  auto sim = test::make_sim(mats, 0.2 * test::rayleigh(R, seed), Vec3(0, 0, -g), 0.2, 0.5 * R);
  Wall plate;
  plate.name = "plate";
  plate.material = 1;
  plate.facets.push_back(make_rectangle(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 0.06, 0.06));
  plate.motion.rotates = true;
  plate.motion.axis = Vec3::UnitZ();
  plate.motion.angular_velocity = Omega;
  plate.motion.rotation_start = 0.05;  // settle first
  sim->walls.push_back(plate);
  sim->particles.add_sphere(0, 0, R, seed.rho, Vec3(r0, 0, R));
  sim->setup();
  sim->run(static_cast<long long>(0.051 / sim->config().dt));
  double worst = 0, peak = 0;
  for (int k = 0; k < 2000; ++k) {
    sim->run(1);
    const double Tz = sim->wall_torques()[0].z(), P = sim->wall_powers()[0];
    // The particles' torque on the plate opposes its turning: the drive
    // supplies -T_z, so P = -T_z Omega.
    peak = std::max(peak, std::abs(P));
    worst = std::max(worst, std::abs(P + Tz * Omega));
  }
  std::printf("[measured] turntable: peak drive power %.3e W, worst |P + T_z Omega| %.3e W\n", peak,
              worst);
  EXPECT_GT(peak, 0.0);
  EXPECT_LT(worst, 1e-9 * peak);
}

}  // namespace
}  // namespace seeddem
