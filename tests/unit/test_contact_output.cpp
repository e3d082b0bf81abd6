// Contact output (output.contacts, Simulation::owned_contacts): a recorded
// step lists every touching pair once, lower id first, with the force the
// kernel applied (Hertz for a static overlap), the overlap and the two
// centres; a step that was not recorded gives nothing. Spheres, clumps
// (body ids, not sub-sphere keys) and true ellipsoids.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"

namespace seeddem {
namespace {

const test::Mat kSeed{5e6, 0.25, 1080};
const test::Mat kSteel{2e11, 0.3, 7800};

// Particles at rest, no gravity, elastic (e = 1, mu = 0): the first
// step's contact force is the Hertz force of the overlap (no damping).
std::unique_ptr<Simulation> still_sim() {
  const MaterialTable m = test::two_materials(kSeed, kSteel, 1.0, 0.0);
  return test::make_sim(m, 1e-7, Vec3::Zero(), 0.1, 1e-4);
}

TEST(ContactOutput, AStaticSpherePairGivesItsHertzForceOnce) {
  auto sim = still_sim();
  const double r = 1e-3, delta = 2e-5;
  // Ids 7 and 3: the output names the lower first (3), with the force on it.
  sim->particles.add_sphere(7, 0, r, kSeed.rho, Vec3(0, 0, 0));
  sim->particles.add_sphere(3, 0, r, kSeed.rho, Vec3(2 * r - delta, 0, 0));
  sim->particles.add_sphere(9, 0, r, kSeed.rho, Vec3(0, 0.01, 0));  // alone
  sim->set_record_contacts(true);
  sim->setup();
  Simulation::ContactTable c;
  ASSERT_TRUE(sim->owned_contacts(c));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.id[0], 3);
  EXPECT_EQ(c.id[1], 7);
  const double es = test::e_star(kSeed, kSeed);
  const double hertz = 4.0 / 3.0 * es * std::sqrt(0.5 * r) * std::pow(delta, 1.5);
  EXPECT_NEAR(c.normal_force[0], hertz, 1e-12 * hertz);
  EXPECT_NEAR(c.force[0], hertz, 1e-12 * hertz);  // on 3 (at +x) by 7: along +x
  EXPECT_NEAR(c.force[1], 0, 1e-15);
  EXPECT_NEAR(c.overlap[0], delta, 1e-15);
  EXPECT_NEAR(c.points[0], 2 * r - delta, 1e-15);  // 3's centre first
  EXPECT_NEAR(c.points[3], 0, 1e-15);
  // The next step, not recorded: nothing.
  sim->set_record_contacts(false);
  sim->step();
  EXPECT_FALSE(sim->owned_contacts(c));
  EXPECT_EQ(c.size(), 0u);
  // Recorded again: the step's force, still about Hertz (they barely moved).
  sim->set_record_contacts(true);
  sim->step();
  ASSERT_TRUE(sim->owned_contacts(c));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c.normal_force[0], hertz, 1e-3 * hertz);
}

TEST(ContactOutput, ClumpContactsNameTheBodies) {
  auto sim = still_sim();
  const Vec3 axes(2.85e-3, 1.55e-3, 1.35e-3);
  sim->shapes.shapes.push_back(test::clump_shape(axes, 5));
  const Shape& s = sim->shapes.shapes[0];
  const double mass = kSeed.rho * s.volume;
  const Vec3 inertia = ellipsoid_principal_inertia(mass, axes);
  // End to end along x: the two end sub-spheres overlap by 20 um.
  double reach = 0;  // the farthest sub-sphere surface along +x
  for (const SubSphere& ss : s.spheres) reach = std::max(reach, ss.offset.x() + ss.radius);
  sim->particles.add_body(12, 0, 0, s.bounding_radius, mass, inertia, Vec3(0, 0, 0),
                          Quat::Identity());
  sim->particles.add_body(5, 0, 0, s.bounding_radius, mass, inertia,
                          Vec3(2 * reach - 2e-5, 0, 0), Quat::Identity());
  sim->set_record_contacts(true);
  sim->setup();
  Simulation::ContactTable c;
  ASSERT_TRUE(sim->owned_contacts(c));
  ASSERT_EQ(c.size(), 1u);  // one sub-sphere pair touches
  EXPECT_EQ(c.id[0], 5);
  EXPECT_EQ(c.id[1], 12);
  EXPECT_NEAR(c.overlap[0], 2e-5, 1e-12);
  EXPECT_GT(c.normal_force[0], 0);
  EXPECT_NEAR(c.points[0], 2 * reach - 2e-5, 1e-15);  // body 5's centre, not a sub-sphere's
}

TEST(ContactOutput, EllipsoidPairGivesTheForceAlongItsCommonNormal) {
  auto sim = still_sim();
  const Vec3 axes(2.85e-3, 1.55e-3, 1.35e-3);
  test::add_ellipsoid_shape(*sim, axes);
  const double mass = kSeed.rho * ellipsoid_volume(axes);
  const Vec3 inertia = ellipsoid_principal_inertia(mass, axes);
  // Side by side along y (semi-axis b), 20 um overlap: the normal is y, and
  // the force the Hertz force of R* = the curvature radii there.
  sim->particles.add_body(0, 0, 0, axes.maxCoeff(), mass, inertia, Vec3(0, 0, 0),
                          Quat::Identity());
  sim->particles.add_body(1, 0, 0, axes.maxCoeff(), mass, inertia,
                          Vec3(0, 2 * axes.y() - 2e-5, 0), Quat::Identity());
  sim->set_record_contacts(true);
  sim->setup();
  Simulation::ContactTable c;
  ASSERT_TRUE(sim->owned_contacts(c));
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.id[0], 0);
  EXPECT_NEAR(c.overlap[0], 2e-5, 1e-9);
  // On body 0 (at y = 0) by body 1 (at +y): along -y, all of it normal.
  EXPECT_LT(c.force[1], 0);
  EXPECT_NEAR(c.normal_force[0], std::abs(c.force[1]), 1e-9 * std::abs(c.force[1]));
  EXPECT_NEAR(c.force[0], 0, 1e-9 * std::abs(c.force[1]));
}

}  // namespace
}  // namespace seeddem
