// True ellipsoids through the engine: the sphere limit, Hertz impacts along
// principal axes, resting on the smallest axis at the analytic height, and
// conservation in ellipsoid-ellipsoid collisions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "contact/ellipsoid_contact.hpp"
#include "core/rigid_body.hpp"
#include "dem_test_util.hpp"

namespace seeddem {
namespace {

using test::Mat;

const Mat kSeed{5e6, 0.3, 1200.0};
const Mat kSteel{2e11, 0.3, 7800.0};
const Vec3 kRice{2.85e-3, 1.55e-3, 1.35e-3};

using test::add_ellipsoid_shape;
using test::rayleigh;

std::size_t add_ellipsoid(Simulation& sim, std::int64_t gid, const Vec3& x, const Quat& q,
                          const Vec3& v, const Vec3& omega = Vec3::Zero()) {
  return test::add_body(sim, gid, kSeed.rho, x, q, v, omega);
}

// Equal semi-axes: the ellipsoid path reproduces the sphere's oblique bounce
// (normal force, friction, spin) to round-off.
TEST(EllipsoidEngine, EqualAxesBounceLikeTheSphere) {
  const double r = 2e-3;
  const auto mats = test::two_materials(kSeed, kSteel, 0.5, 0.3);
  const double dt = 0.1 * rayleigh(r, kSeed);
  auto sphere = test::make_sim(mats, dt, Vec3(0, 0, -9.81), 0.1, 0.2 * r);
  auto ell = test::make_sim(mats, dt, Vec3(0, 0, -9.81), 0.1, 0.2 * r);
  for (auto* s : {sphere.get(), ell.get()})
    s->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3(0, 0, 1)));
  sphere->particles.add_sphere(0, 0, r, kSeed.rho, Vec3(0, 0, 1.5 * r), Vec3(0.1, 0, -0.5));
  add_ellipsoid_shape(*ell, Vec3::Constant(r));
  add_ellipsoid(*ell, 0, Vec3(0, 0, 1.5 * r),
                Quat(Eigen::AngleAxisd(0.3, Vec3(1, 1, 0).normalized())), Vec3(0.1, 0, -0.5));
  sphere->setup();
  ell->setup();
  double max_dx = 0, max_dw = 0, min_z = 1;
  for (int s = 0; s < 4000; ++s) {
    sphere->step();
    ell->step();
    max_dx = std::max(max_dx, (sphere->particles.x[0] - ell->particles.x[0]).norm());
    max_dw = std::max(max_dw, (sphere->particles.omega[0] - ell->particles.omega[0]).norm());
    min_z = std::min(min_z, sphere->particles.x[0].z());
  }
  std::printf(
      "[measured] equal-axes ellipsoid vs sphere: max |dx| %.3e m, max |dw| %.3e rad/s, "
      "spin %.2f rad/s\n",
      max_dx, max_dw, sphere->particles.omega[0].norm());
  EXPECT_LT(min_z, r);
  EXPECT_GT(sphere->particles.omega[0].norm(), 1.0);  // friction spun it
  EXPECT_LT(max_dx, 1e-12);
  EXPECT_LT(max_dw, 1e-7 * sphere->particles.omega[0].norm() + 1e-9);
}

// Normal impact on a rigid-ish plane along each principal axis, elastic:
// maximum overlap and contact time are Hertz's with R = the Gaussian
// curvature radius at that tip (abc / a_i^2 ... = product of the other two
// axes over this one), the model documented in docs/contact.md.
TEST(EllipsoidEngine, PrincipalAxisImpactIsHertzWithTheTipCurvature) {
  const auto mats = test::two_materials(kSeed, kSteel, 1.0, 0.0);
  const double estar = test::e_star(kSeed, kSteel);
  for (int axis = 0; axis < 3; ++axis) {
    auto sim =
        test::make_sim(mats, 0.02 * rayleigh(kRice.minCoeff(), kSeed), Vec3::Zero(), 0.1, 0.2e-3);
    sim->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3(0, 0, 1)));
    add_ellipsoid_shape(*sim, kRice);
    // Rotate so that body axis `axis` points along world z.
    Quat q = Quat::Identity();
    if (axis == 0) q = Quat(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitY()));
    if (axis == 1) q = Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
    const double semi = kRice[axis];
    const double v0 = 0.5;
    add_ellipsoid(*sim, 0, Vec3(0, 0, semi + 1e-5), q, Vec3(0, 0, -v0));
    sim->setup();
    const double m = sim->particles.mass[0];
    double R = 1;
    for (int k = 0; k < 3; ++k)
      if (k != axis) R *= kRice[k];
    R /= semi;  // Gaussian radius at the tip: sqrt(R1 R2) = (b^2/a c^2/a)^(1/2)
    const double dmax = std::pow(15.0 * m * v0 * v0 / (16.0 * estar * std::sqrt(R)), 0.4);
    const double tc = 2.868 * std::pow(m * m / (R * estar * estar * v0), 0.2);
    double max_ov = 0, t_in = -1, t_out = -1, tilt = 0;
    for (int s = 0; s < 200000 && t_out < 0; ++s) {
      sim->step();
      const double ov = semi - sim->particles.x[0].z();
      if (ov > 0 && t_in < 0) t_in = sim->time();
      if (ov <= 0 && t_in >= 0) t_out = sim->time();
      max_ov = std::max(max_ov, ov);
      tilt = std::max(tilt, sim->particles.omega[0].norm());
    }
    const double v_out = sim->particles.v[0].z();
    std::printf(
        "[measured] impact along axis %d (R = %.4e m): delta_max %.5e vs Hertz %.5e (%.2e), "
        "t_c %.5e vs %.5e (%.2e), e = %.5f\n",
        axis, R, max_ov, dmax, max_ov / dmax - 1, t_out - t_in, tc, (t_out - t_in) / tc - 1,
        v_out / v0);
    EXPECT_NEAR(max_ov / dmax, 1.0, 2e-3);
    EXPECT_NEAR((t_out - t_in) / tc, 1.0, 5e-3);
    EXPECT_NEAR(v_out / v0, 1.0, 1e-3);
    EXPECT_LT(tilt, 1e-9);  // a principal-axis impact exerts no torque
  }
}

// Dropped from a tilted orientation with friction, damping and rolling
// resistance, a rice ellipsoid comes to rest on its smallest axis: centre
// height = c - delta, with delta the Hertz static overlap under its weight
// (R = ab/c). (Without rolling resistance a rocking ellipsoid that rolls
// without slip loses no energy: the contact point does not move. Seen and
// kept out of the test.)
TEST(EllipsoidEngine, RestsOnItsSmallestAxisAtTheAnalyticHeight) {
  MaterialTable mats;
  mats.add_material({"p", kSeed.rho, kSeed.E, kSeed.nu});
  mats.add_material({"w", kSteel.rho, kSteel.E, kSteel.nu});
  mats.set_interaction(0, 0, {0.5, 0.3, 0.05});
  mats.set_interaction(0, 1, {0.5, 0.3, 0.05});
  SimulationConfig cfg;
  cfg.dt = 0.1 * rayleigh(kRice.minCoeff(), kSeed);
  cfg.gravity = Vec3(0, 0, -9.81);
  cfg.domain.lo = Vec3::Constant(-0.1);
  cfg.domain.hi = Vec3::Constant(0.1);
  cfg.skin = 0.3e-3;
  cfg.rolling = RollingModel::constant_directional_torque;
  auto sim = std::make_unique<Simulation>(MPI_COMM_WORLD, cfg, mats);
  sim->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3(0, 0, 1)));
  add_ellipsoid_shape(*sim, kRice);
  add_ellipsoid(*sim, 0, Vec3(0, 0, 3.5e-3),
                Quat(Eigen::AngleAxisd(1.0, Vec3(1, 2, 0.5).normalized())), Vec3::Zero());
  sim->setup();
  sim->run(static_cast<long long>(1.0 / sim->config().dt));
  const Particles& p = sim->particles;
  const double m = p.mass[0];
  // The rolling resistance holds it a hair off level: use its lowest point
  // and the curvature there (about ab/c) instead of c itself.
  const Ellipsoid e{p.x[0], p.q[0], kRice};
  const double h = ellipsoid_support(e, Vec3(0, 0, -1));
  const double R = ellipsoid_curvature_radius(e, Vec3(0, 0, -1));
  const double estar = test::e_star(kSeed, kSteel);
  const double delta = std::pow(3.0 * m * 9.81 / (4.0 * estar * std::sqrt(R)), 2.0 / 3.0);
  const double expect = h - delta;
  const Vec3 c_axis = p.q[0].toRotationMatrix().col(2);
  std::printf(
      "[measured] resting ellipsoid: centre %.7e m vs h - delta %.7e m (delta %.3e m, "
      "error %.2e of delta), |c . z| %.6f, speed %.1e m/s\n",
      p.x[0].z(), expect, delta, (p.x[0].z() - expect) / delta, std::abs(c_axis.z()),
      p.v[0].norm());
  EXPECT_GT(std::abs(c_axis.z()), 0.9999);  // smallest axis vertical
  EXPECT_LT(p.v[0].norm(), 1e-5);
  EXPECT_NEAR(p.x[0].z(), expect, 0.01 * delta);
}

// Ellipsoid-ellipsoid collisions with friction, no damping, no gravity:
// linear and angular momentum conserved to round-off (equal and opposite
// forces at one contact point); frictionless: energy within the model's bound.
TEST(EllipsoidEngine, CollisionsConserveMomentumAndEnergy) {
  for (double mu : {0.4, 0.0}) {
    const auto mats = test::two_materials(kSeed, kSteel, 1.0, mu);
    auto sim =
        test::make_sim(mats, 0.05 * rayleigh(kRice.minCoeff(), kSeed), Vec3::Zero(), 1.0, 0.3e-3);
    add_ellipsoid_shape(*sim, kRice);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    int gid = 0;
    for (int ix = 0; ix < 3; ++ix)
      for (int iy = 0; iy < 3; ++iy) {
        const Vec3 x(ix * 7e-3, iy * 7e-3, 0.0);
        const Vec3 v =
            -0.3 * (x - Vec3(7e-3, 7e-3, 0)) / 7e-3 + 0.05 * Vec3(u(rng), u(rng), u(rng));
        add_ellipsoid(*sim, gid++, x, Quat(u(rng), u(rng), u(rng), u(rng)).normalized(), v,
                      50 * Vec3(u(rng), u(rng), u(rng)));
      }
    sim->setup();
    auto momenta = [&](Vec3& P, Vec3& L) { test::body_momenta(sim->particles, P, L); };
    Vec3 P0, L0, P, L;
    momenta(P0, L0);
    const double E0 = sim->kinetic_energy();
    double worst = 0;
    for (int s = 0; s < 40000; ++s) {
      sim->step();
      if (mu == 0.0 && s % 10 == 0)
        worst = std::max(worst, std::abs(sim->kinetic_energy() + sim->elastic_energy() - E0) / E0);
    }
    momenta(P, L);
    const long long contacts = sim->counters().contacts_started;
    const double ps = 9 * sim->particles.mass[0] * 0.3, ls = ps * 7e-3;
    std::printf(
        "[measured] 9 ellipsoids mu %.1f: |dP|/P %.2e, |dL|/L %.2e, contacts %lld, "
        "max |dE|/E %.2e\n",
        mu, (P - P0).norm() / ps, (L - L0).norm() / ls, contacts, worst);
    EXPECT_GT(contacts, 3);
    EXPECT_LT((P - P0).norm() / ps, 1e-12);
    EXPECT_LT((L - L0).norm() / ls, 1e-10);
    // Frictionless: 2.34e-3 at dt = 0.05 and 2.36e-3 at 0.0125 Rayleigh
    // steps (measured): not integration error but the model. Hertz with the
    // local R* is not the gradient of a potential when R* changes while the
    // bodies turn in contact (docs/shapes.md); the bound is the model's.
    if (mu == 0.0) {
      EXPECT_LT(worst, 5e-3);
    }
  }
}

// The motion-bounded certificate skip (simulation.hpp, pair_clear_) is an
// exact shortcut: a pile of rice ellipsoids poured into a walled box runs to
// the same bits with it and without it, and the skip is taken for most of
// the certificates (measured: see the printout).
TEST(EllipsoidEngine, CertificateSkipGivesTheSameBits) {
  auto run = [](bool skip, long long* skipped, long long* certified) {
    const auto mats = test::two_materials(kSeed, kSteel, 0.5, 0.5);
    auto sim = test::make_sim(mats, 0.2 * rayleigh(kRice.minCoeff(), kSeed), Vec3(0, 0, -9.81), 0.1,
                              0.5e-3);
    add_ellipsoid_shape(*sim, kRice);
    sim->walls.push_back(test::plane_wall(Vec3::Zero(), Vec3::UnitZ()));
    for (int d = 0; d < 2; ++d)
      for (double sgn : {1.0, -1.0}) {
        Vec3 n = Vec3::Zero();
        n[d] = -sgn;
        sim->walls.push_back(test::plane_wall(sgn * 13e-3 * Vec3::Unit(d), n));
      }
    sim->set_ellipsoid_certificate_skip(skip);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    int gid = 0;
    for (int iz = 0; iz < 4; ++iz)
      for (int iy = 0; iy < 4; ++iy)
        for (int ix = 0; ix < 4; ++ix)
          add_ellipsoid(*sim, gid++, Vec3((ix - 1.5) * 6e-3, (iy - 1.5) * 6e-3, 4e-3 + iz * 6e-3),
                        Quat(u(rng), u(rng), u(rng), u(rng)).normalized(),
                        0.05 * Vec3(u(rng), u(rng), u(rng)), 20 * Vec3(u(rng), u(rng), u(rng)));
    sim->setup();
    for (int s = 0; s < 6000; ++s) sim->step();
    *skipped = sim->counters().ellipsoid_certificates_skipped;
    *certified = sim->counters().ellipsoid_certificates;
    std::vector<double> state;
    const Particles& p = sim->particles;
    for (std::size_t i = 0; i < p.n_local; ++i) {
      for (int d = 0; d < 3; ++d) state.push_back(p.x[i][d]), state.push_back(p.v[i][d]);
      for (int d = 0; d < 4; ++d) state.push_back(p.q[i].coeffs()[d]);
    }
    state.push_back(sim->elastic_energy());
    return state;
  };
  long long skipped_on = 0, cert_on = 0, skipped_off = 0, cert_off = 0;
  const std::vector<double> with = run(true, &skipped_on, &cert_on);
  const std::vector<double> without = run(false, &skipped_off, &cert_off);
  std::printf("[measured] certificates %lld, of them skipped by the motion bound %lld (%.1f %%)\n",
              cert_on, skipped_on, 100.0 * skipped_on / std::max(1LL, cert_on));
  EXPECT_EQ(skipped_off, 0);
  EXPECT_EQ(cert_on, cert_off);  // the same pairs proved apart, with or without the skip
  EXPECT_GT(skipped_on, cert_on / 2);
  ASSERT_EQ(with.size(), without.size());
  for (std::size_t k = 0; k < with.size(); ++k) ASSERT_EQ(with[k], without[k]) << "entry " << k;
}

}  // namespace
}  // namespace seeddem
