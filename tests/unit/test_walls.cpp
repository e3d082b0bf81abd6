// Walls: closest points on facets, motion laws, the mesh edge filter, and a
// moving triangle mesh carrying a sphere by friction.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem_test_util.hpp"
#include "geometry/wall.hpp"

namespace seeddem {
namespace {

TEST(Walls, ClosestPointOnTriangleReportsTheFeature) {
  const Facet t = make_triangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0));
  auto cp = closest_point(t, Vec3(0.2, 0.2, 0.5));
  EXPECT_EQ(cp.feature, Feature::face);
  EXPECT_NEAR((cp.point - Vec3(0.2, 0.2, 0)).norm(), 0, 1e-15);
  cp = closest_point(t, Vec3(0.5, -0.3, 0.1));
  EXPECT_EQ(cp.feature, Feature::edge);
  EXPECT_NEAR((cp.point - Vec3(0.5, 0, 0)).norm(), 0, 1e-15);
  cp = closest_point(t, Vec3(-1, -1, 0));
  EXPECT_EQ(cp.feature, Feature::vertex);
  EXPECT_NEAR(cp.point.norm(), 0, 1e-15);
  cp = closest_point(t, Vec3(1, 1, 0));  // beyond the hypotenuse
  EXPECT_EQ(cp.feature, Feature::edge);
  EXPECT_NEAR((cp.point - Vec3(0.5, 0.5, 0)).norm(), 0, 1e-15);
}

TEST(Walls, RectangleClampsToItsEdges) {
  const Facet r = make_rectangle(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 0.5, 0.25);
  EXPECT_EQ(closest_point(r, Vec3(0.1, 0.1, 1)).feature, Feature::face);
  const auto cp = closest_point(r, Vec3(0.9, 0.1, 0.2));
  EXPECT_EQ(cp.feature, Feature::edge);
  EXPECT_NEAR((cp.point - Vec3(0.5, 0.1, 0)).norm(), 0, 1e-15);
  EXPECT_EQ(closest_point(r, Vec3(0.9, 0.9, 0.2)).feature, Feature::vertex);
  EXPECT_NEAR(r.n.z(), 1.0, 1e-15);
}

TEST(Walls, MotionVelocityIsTheTimeDerivativeOfThePose) {
  MotionLaw m;
  m.translation = MotionLaw::Translation::sine;
  m.direction = Vec3(0.1, 0, 1).normalized();
  m.amplitude = 0.004;
  m.frequency = 11;
  m.rotates = true;
  m.axis = Vec3(1, 0, 0);
  m.center = Vec3(0, 0.1, 0);
  m.angular_velocity = 2.5;
  const Vec3 body(0.07, 0.03, -0.02);
  for (double t : {0.01, 0.137, 0.5}) {
    const double h = 1e-6;
    const Vec3 xp = m.pose(t + h).to_world(body), xm = m.pose(t - h).to_world(body);
    const Vec3 numeric = (xp - xm) / (2 * h);
    const Pose p = m.pose(t);
    EXPECT_NEAR((p.velocity_at(p.to_world(body)) - numeric).norm(), 0, 1e-7 * numeric.norm());
  }
}

// A sphere resting exactly over the shared edge of a two-triangle floor
// must feel one contact: the Hertz overlap of its weight, not of half of it.
TEST(Walls, MeshEdgeGivesOneContact) {
  const test::Mat seed{3.75e8, 0.25, 1080}, al{7.17e10, 0.33, 2810};
  const double R = 0.0018;
  MaterialTable mats = test::two_materials(seed, al, 0.48, 0.32);
  auto sim = test::make_sim(mats, 0.2 * rayleigh_time_step(R, 1080, 3.75e8, 0.25),
                            Vec3(0, 0, -9.81), 0.1, 0.5 * R);
  Wall floor;
  floor.name = "floor";
  floor.material = 1;
  const double L = 0.02;
  floor.facets.push_back(make_triangle(Vec3(-L, -L, 0), Vec3(L, -L, 0), Vec3(L, L, 0)));
  floor.facets.push_back(make_triangle(Vec3(-L, -L, 0), Vec3(L, L, 0), Vec3(-L, L, 0)));
  sim->walls.push_back(floor);
  sim->particles.add_sphere(0, 0, R, 1080, Vec3(0.003, 0.003, R));  // on the diagonal
  sim->particles.add_sphere(1, 0, R, 1080, Vec3(-L, -L, R));        // on a shared vertex
  sim->setup();
  sim->run(100000);
  const double m = sim->particles.mass[0];
  const double expected =
      std::pow(3 * m * 9.81 / (4 * test::e_star(seed, al) * std::sqrt(R)), 2.0 / 3.0);
  for (int i = 0; i < 2; ++i) {
    const double overlap = R - sim->particles.x[i].z();
    EXPECT_NEAR(overlap / expected, 1.0, 1e-3) << "particle " << i;
  }
  EXPECT_NEAR(sim->wall_forces()[0].z(), -2 * m * 9.81, 1e-6 * m * 9.81);
}

// A sphere placed at rest on a belt (a mesh moving at V) ends up rolling
// without slipping at 2 V / 7 (angular momentum about the contact point).
TEST(Walls, MovingMeshCarriesSphereToRollingSpeed) {
  const test::Mat seed{3.75e8, 0.25, 1080}, al{7.17e10, 0.33, 2810};
  const double R = 0.0018, V = 0.1;
  MaterialTable mats = test::two_materials(seed, al, 0.48, 0.32);
  auto sim = test::make_sim(mats, 0.2 * rayleigh_time_step(R, 1080, 3.75e8, 0.25),
                            Vec3(0, 0, -9.81), 0.2, 0.5 * R);
  Wall belt;
  belt.name = "belt";
  belt.material = 1;
  const double L = 0.1;
  belt.facets.push_back(make_triangle(Vec3(-L, -L, 0), Vec3(L, -L, 0), Vec3(L, L, 0)));
  belt.facets.push_back(make_triangle(Vec3(-L, -L, 0), Vec3(L, L, 0), Vec3(-L, L, 0)));
  belt.motion.translation = MotionLaw::Translation::linear;
  belt.motion.velocity = Vec3(V, 0, 0);
  sim->walls.push_back(belt);
  sim->particles.add_sphere(0, 0, R, 1080, Vec3(0, 0, R));
  sim->setup();
  sim->run(static_cast<long long>(0.1 / sim->config().dt));
  const double v = sim->particles.v[0].x(), w = sim->particles.omega[0].y();
  std::printf("[measured] belt: v %.6f m/s (2V/7 = %.6f), omega R %.6f\n", v, 2 * V / 7, -w * R);
  EXPECT_NEAR(v / (2 * V / 7), 1.0, 0.01);
  EXPECT_NEAR(v - w * R, V, 0.01 * V);  // contact point moves with the belt
}

// A tabulated translation (walls.N.motion.table): the rows' displacements
// at their times, linear in between with the segment's slope as the
// velocity, held (at rest) before the first and after the last row; a
// table sampled from a sine reproduces the sine's pose to the interpolation
// error h^2 A w^2 / 8.
TEST(Walls, TabulatedMotionInterpolatesItsRows) {
  MotionLaw m;
  m.translation = MotionLaw::Translation::table;
  m.table_t = {0.1, 0.2, 0.4};
  m.table_d = {Vec3(0, 0, 0.001), Vec3(0, 0, 0.003), Vec3(0.002, 0, 0.003)};
  EXPECT_EQ(m.pose(0.0).c, Vec3(0, 0, 0.001));  // before: the first row, at rest
  EXPECT_EQ(m.pose(0.0).v_ref, Vec3::Zero());
  EXPECT_NEAR((m.pose(0.15).c - Vec3(0, 0, 0.002)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((m.pose(0.15).v_ref - Vec3(0, 0, 0.02)).norm(), 0.0, 1e-13);
  EXPECT_NEAR((m.pose(0.3).c - Vec3(0.001, 0, 0.003)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((m.pose(0.3).v_ref - Vec3(0.01, 0, 0)).norm(), 0.0, 1e-13);
  EXPECT_EQ(m.pose(0.2).c, Vec3(0, 0, 0.003));      // a row's own time: its displacement
  EXPECT_EQ(m.pose(1.0).c, Vec3(0.002, 0, 0.003));  // after: the last row, at rest
  EXPECT_EQ(m.pose(1.0).v_ref, Vec3::Zero());
  // The tray's shake (2 mm, 11 Hz) tabulated every 0.1 ms.
  MotionLaw sine, tab;
  sine.translation = MotionLaw::Translation::sine;
  sine.direction = Vec3::UnitZ();
  sine.amplitude = 0.002;
  sine.frequency = 11;
  tab.translation = MotionLaw::Translation::table;
  const double h = 1e-4;
  for (int i = 0; i <= 2000; ++i) {
    tab.table_t.push_back(i * h);
    tab.table_d.push_back(sine.pose(i * h).c);
  }
  const double w = 2 * std::numbers::pi * 11, bound = h * h * 0.002 * w * w / 8;
  double worst = 0;
  for (double t = 0.0; t < 0.2; t += 0.37e-5)
    worst = std::max(worst, (tab.pose(t).c - sine.pose(t).c).norm());
  EXPECT_LT(worst, 1.01 * bound);
  EXPECT_GT(worst, 0.5 * bound);  // the bound is tight: the interpolation is really linear
}

}  // namespace
}  // namespace seeddem
