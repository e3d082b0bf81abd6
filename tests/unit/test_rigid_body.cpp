// Rigid body: ellipsoid mass properties and the free-rotation splitting
// (1(dt/2) 2(dt/2) 3(dt) 2(dt/2) 1(dt/2)): sign conventions, energy and
// momentum behaviour over 1e5 steps, the symmetric-top analytic solution,
// second-order convergence and the omega <-> L conversions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/rigid_body.hpp"

namespace seeddem {
namespace {

constexpr double kPi = std::numbers::pi;

double kinetic_energy(const Quat& q, const Vec3& L, const Vec3& inv_I) {
  const Vec3 Lb = q.conjugate() * L;
  return 0.5 * Lb.dot(inv_I.cwiseProduct(Lb));
}

// Rotation angle between two orientations (radians, in [0, pi]).
double angle_between(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

// A generic (non-axis-aligned) initial orientation.
Quat generic_orientation() {
  return Quat(Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized()));
}

Quat integrate(Quat q, const Vec3& L, const Vec3& inv_I, double dt, long steps) {
  for (long n = 0; n < steps; ++n) free_rotate(q, L, inv_I, dt);
  return q;
}

TEST(RigidBody, EllipsoidMassProperties) {
  const Vec3 axes(2.85e-3, 1.55e-3, 1.35e-3);
  EXPECT_NEAR(ellipsoid_volume(axes), 4.0 / 3.0 * kPi * 2.85e-3 * 1.55e-3 * 1.35e-3, 1e-22);
  EXPECT_NEAR(ellipsoid_volume(Vec3(1, 1, 1)), 4.0 / 3.0 * kPi, 1e-15);
  const Vec3 I = ellipsoid_principal_inertia(2.0, Vec3(3, 2, 1));
  EXPECT_NEAR(I.x(), 2.0 / 5.0 * (4 + 1), 1e-15);
  EXPECT_NEAR(I.y(), 2.0 / 5.0 * (9 + 1), 1e-15);
  EXPECT_NEAR(I.z(), 2.0 / 5.0 * (9 + 4), 1e-15);
  const Vec3 Is = ellipsoid_principal_inertia(1.0, Vec3(1, 1, 1));  // sphere: 2/5 m r^2
  EXPECT_NEAR((Is - Vec3::Constant(0.4)).norm(), 0.0, 1e-15);
}

// Sign convention: spinning about one principal axis is an exact rotation of
// the body, right-handed about the world direction of omega, by |omega| dt.
TEST(RigidBody, SpinAboutAPrincipalAxisIsExactAndRightHanded) {
  const Vec3 I(1.0, 2.0, 3.0);
  const Vec3 inv_I = I.cwiseInverse();
  const Quat q0 = generic_orientation();
  for (int k = 0; k < 3; ++k) {
    const Vec3 axis_world = q0 * Vec3::Unit(k);
    const double w = 1.3;
    const Vec3 L = I[k] * w * axis_world;
    EXPECT_NEAR((angular_velocity(q0, L, inv_I) - w * axis_world).norm(), 0.0, 1e-15);
    const double dt = 0.05;
    Quat q = q0;
    free_rotate(q, L, inv_I, dt);
    const Quat expected = Quat(Eigen::AngleAxisd(w * dt, axis_world)) * q0;
    EXPECT_LT(angle_between(q, expected), 1e-14) << "axis " << k;
    // a body point off the axis moves at omega x r (short step, first order)
    const double dt_small = 1e-7;
    Quat qs = q0;
    free_rotate(qs, L, inv_I, dt_small);
    const Vec3 rb(0.2, -0.4, 0.9);
    const Vec3 r0 = q0 * rb, r1 = qs * rb;
    EXPECT_NEAR(((r1 - r0) / dt_small - (w * axis_world).cross(r0)).norm(), 0.0, 1e-6);
  }
}

struct DriftResult {
  double max_first = 0.0, max_second = 0.0, max_norm_err = 0.0;
};

DriftResult run_energy_drift(const Vec3& I, const Vec3& omega_body0, long steps,
                             int steps_per_period) {
  const Vec3 inv_I = I.cwiseInverse();
  Quat q = generic_orientation();
  const Vec3 L = q * I.cwiseProduct(omega_body0);
  const Vec3 L_copy = L;
  const double T = 2.0 * kPi / omega_body0.norm();
  const double dt = T / steps_per_period;
  const double E0 = kinetic_energy(q, L, inv_I);
  DriftResult r;
  for (long n = 1; n <= steps; ++n) {
    free_rotate(q, L, inv_I, dt);
    const double e = std::abs(kinetic_energy(q, L, inv_I) - E0) / E0;
    if (n <= steps / 2)
      r.max_first = std::max(r.max_first, e);
    else
      r.max_second = std::max(r.max_second, e);
    r.max_norm_err = std::max(r.max_norm_err, std::abs(q.norm() - 1.0));
  }
  // World L is held fixed by the scheme (const input); the state (q, L)
  // reproduces it through omega to round-off.
  EXPECT_EQ(L, L_copy);
  const Vec3 L_back = angular_momentum(q, angular_velocity(q, L, inv_I), inv_I);
  EXPECT_LT((L_back - L).norm() / L.norm(), 1e-12);
  return r;
}

// Torque-free asymmetric top with inertia ratio 1:2:3 (the rice ellipsoid
// 2.85 x 1.55 x 1.35 mm has 1 : 2.35 : 2.49), 1e5 steps of T/200.
TEST(RigidBody, AsymmetricTopEnergyBoundedOver1e5Steps) {
  const Vec3 I(1.0, 2.0, 3.0);
  struct Case {
    const char* name;
    Vec3 omega;
  };
  const Case cases[] = {
      {"near the intermediate axis (tumbling)", Vec3(0.02, 1.0, 0.02)},
      {"near the major-inertia axis", Vec3(0.1, 0.1, 1.0)},
      {"near the minor-inertia (long) axis", Vec3(1.0, 0.1, 0.1)},
      {"generic", Vec3(0.6, 0.5, 0.7)},
  };
  for (const Case& c : cases) {
    // The energy error of a second-order splitting oscillates with amplitude
    // O((omega dt)^2): at T/200 it is up to 7e-6 (tumbling case), at T/600 it
    // is below 1e-6 in all four cases. What matters is that it is bounded.
    for (int spp : {200, 600}) {
      const DriftResult r = run_energy_drift(I, c.omega, 100000, spp);
      std::printf(
          "[measured] free_rotate I=1:2:3 %s: dt=T/%d, 1e5 steps, max |dE|/E "
          "first half %.3e, second half %.3e, max ||q|-1| %.1e\n",
          c.name, spp, r.max_first, r.max_second, r.max_norm_err);
      EXPECT_LT(std::max(r.max_first, r.max_second), spp == 200 ? 1e-5 : 1e-6) << c.name;
      EXPECT_LE(r.max_second, 2.0 * r.max_first) << c.name << ": secular growth";
      EXPECT_LT(r.max_norm_err, 1e-14) << c.name;
    }
  }
}

// Symmetric top I1 = I2: the exact motion is q(t) = Rl(|L| t / I1) q0 R3(w3' t)
// with Rl the rotation about the fixed L and R3 the body spin about the
// symmetry axis at (1/I3 - 1/I1) L3 (the two flows commute). The symmetry axis
// precesses about L at |L|/I1.
Quat symmetric_top_exact(const Quat& q0, const Vec3& L, const Vec3& I, double t) {
  const double L3 = (q0.conjugate() * L).z();
  const Quat qL(Eigen::AngleAxisd(L.norm() / I.x() * t, L.normalized()));
  const Quat q3(Eigen::AngleAxisd((1.0 / I.z() - 1.0 / I.x()) * L3 * t, Vec3::UnitZ()));
  return qL * q0 * q3;
}

TEST(RigidBody, SymmetricTopMatchesTheAnalyticPrecession) {
  const Vec3 I(2.0, 2.0, 1.0);  // prolate: long axis = axis 3
  const Vec3 inv_I = I.cwiseInverse();
  const Quat q0 = generic_orientation();
  const Vec3 omega_b(0.4, 0.3, 1.0);
  const Vec3 L = q0 * I.cwiseProduct(omega_b);
  const double T = 2.0 * kPi / omega_b.norm();
  const double dt = T / 200;
  const long steps = 2000;  // 10 periods
  const double t = steps * dt;
  const Quat q = integrate(q0, L, inv_I, dt, steps);
  const double err = angle_between(q, symmetric_top_exact(q0, L, I, t));
  // Precession angle of the symmetry axis about L, measured from the state.
  const Vec3 n = L.normalized();
  auto perp = [&](const Vec3& v) { return (v - v.dot(n) * n).normalized(); };
  const Vec3 a0 = perp(q0 * Vec3::UnitZ()), a1 = perp(q * Vec3::UnitZ());
  double phi = std::atan2(n.dot(a0.cross(a1)), a0.dot(a1));
  const double phi_exact = std::remainder(L.norm() / I.x() * t, 2.0 * kPi);
  std::printf(
      "[measured] symmetric top I=(2,2,1), dt=T/200, t=10T: orientation error "
      "%.3e rad, precession angle %.9f vs exact %.9f rad (mod 2pi)\n",
      err, phi, phi_exact);
  EXPECT_LT(err, 1.5e-3);  // O(dt^2 t): 5.1e-4 rad measured, see docs/shapes.md
  EXPECT_NEAR(std::remainder(phi - phi_exact, 2.0 * kPi), 0.0, 1e-3);
  // The cone angle between the symmetry axis and L is constant in the exact
  // motion; the splitting keeps it to O(dt^2) (measured 9e-6 in the cosine).
  const double dcos = (q * Vec3::UnitZ()).dot(n) - (q0 * Vec3::UnitZ()).dot(n);
  std::printf("[measured] symmetric top: cone-angle cosine error %.2e\n", dcos);
  EXPECT_NEAR(dcos, 0.0, 5e-5);
}

// Second order: halving dt divides the orientation error at fixed t by ~4.
TEST(RigidBody, FreeRotationIsSecondOrder) {
  const Quat q0 = generic_orientation();
  // (1) symmetric top against the analytic solution
  {
    const Vec3 I(2.0, 2.0, 1.0), inv_I = I.cwiseInverse();
    const Vec3 L = q0 * I.cwiseProduct(Vec3(0.4, 0.3, 1.0));
    const double t = 20.0;
    const Quat exact = symmetric_top_exact(q0, L, I, t);
    double prev = 0.0;
    for (int n = 100; n <= 1600; n *= 2) {
      const double e = angle_between(integrate(q0, L, inv_I, t / n, n), exact);
      if (prev > 0.0) {
        std::printf("[measured] symmetric top t=20, %4d steps: error %.3e, ratio %.3f\n", n, e,
                    prev / e);
        EXPECT_GT(prev / e, 3.0);
        EXPECT_LT(prev / e, 5.0);
      }
      prev = e;
    }
  }
  // (2) asymmetric 1:2:3 top against a reference with dt/64 of the finest
  {
    const Vec3 I(1.0, 2.0, 3.0), inv_I = I.cwiseInverse();
    const Vec3 L = q0 * I.cwiseProduct(Vec3(0.6, 0.5, 0.7));
    const double t = 20.0;
    const Quat ref = integrate(q0, L, inv_I, t / 51200, 51200);
    double prev = 0.0;
    for (int n = 100; n <= 800; n *= 2) {
      const double e = angle_between(integrate(q0, L, inv_I, t / n, n), ref);
      if (prev > 0.0) {
        std::printf("[measured] asymmetric top t=20, %4d steps: error %.3e, ratio %.3f\n", n, e,
                    prev / e);
        EXPECT_GT(prev / e, 3.0);
        EXPECT_LT(prev / e, 5.0);
      }
      prev = e;
    }
  }
}

TEST(RigidBody, AngularVelocityAndMomentumRoundTrip) {
  const Vec3 inv_I = Vec3(4.225, 9.945, 10.525).cwiseInverse();  // rice, arbitrary units
  const Quat q = generic_orientation();
  const Mat3 R = q.toRotationMatrix();
  for (const Vec3& w : {Vec3(1, 0, 0), Vec3(0.3, -2.0, 0.7), Vec3(-5, 4, 3)}) {
    const Vec3 L = angular_momentum(q, w, inv_I);
    const Vec3 L_mat = R * inv_I.cwiseInverse().asDiagonal() * R.transpose() * w;
    EXPECT_LT((L - L_mat).norm(), 1e-13 * L.norm());
    const Vec3 w_back = angular_velocity(q, L, inv_I);
    EXPECT_LT((w_back - w).norm(), 1e-14 * w.norm());
    const Vec3 w_mat = R * inv_I.asDiagonal() * R.transpose() * L;
    EXPECT_LT((w_back - w_mat).norm(), 1e-14 * w.norm());
    // kinetic energy is the same from either side: L.w / 2
    EXPECT_NEAR(kinetic_energy(q, L, inv_I), 0.5 * L.dot(w), 1e-13 * L.dot(w));
  }
}

// The step loop's batched rotation is free_rotate + angular_velocity to
// rounding, for full and partial batches, slow and fast bodies (a
// half-angle above 0.1 rad takes the scalar path), over 1000 steps.
TEST(RigidBody, BatchedRotationIsTheScalarOneToRounding) {
  const Vec3 inv_I = Vec3(4.225e-11, 9.945e-11, 10.525e-11).cwiseInverse();  // rice, kg m^2
  const double dt = 2.45e-5;
  for (int count : {1, 3, 4}) {
    for (double spin : {5.0, 300.0, 9000.0}) {  // rad/s: half-angles 6e-5 .. 0.11 rad
      Quat q[4], qs[4];
      Vec3 L[4], w[4];
      for (int l = 0; l < 4; ++l) {
        q[l] = qs[l] = Quat(0.3 + l, -0.5, 0.2 * l, 0.9).normalized();
        L[l] = angular_momentum(q[l], spin * Vec3(1.0, -0.4 + 0.3 * l, 0.7).normalized(), inv_I);
      }
      double worst_q = 0, worst_w = 0;
      for (int s = 0; s < 1000; ++s) {
        Quat* qp[4];
        const Vec3 *Lp[4], *Ip[4];
        Vec3* wp[4];
        for (int l = 0; l < count; ++l) qp[l] = &q[l], Lp[l] = &L[l], Ip[l] = &inv_I, wp[l] = &w[l];
        free_rotate_batch(qp, Lp, Ip, wp, count, dt);
        for (int l = 0; l < count; ++l) {
          free_rotate(qs[l], L[l], inv_I, dt);
          worst_q = std::max(worst_q, angle_between(q[l], qs[l]));
          const Vec3 ws = angular_velocity(qs[l], L[l], inv_I);
          worst_w = std::max(worst_w, (w[l] - ws).norm() / ws.norm());
        }
        const Quat* cq[4] = {&q[0], &q[1], &q[2], &q[3]};
        angular_velocity_batch(cq, Lp, Ip, wp, count);  // the end-of-step form
        for (int l = 0; l < count; ++l) {
          const Vec3 ws = angular_velocity(q[l], L[l], inv_I);
          worst_w = std::max(worst_w, (w[l] - ws).norm() / ws.norm());
        }
      }
      std::printf(
          "[measured] batch of %d, %.0f rad/s: max angle to free_rotate %.2e rad, omega %.2e\n",
          count, spin, worst_q, worst_w);
      EXPECT_LT(worst_q, 1e-12);  // rounding over 1000 steps
      EXPECT_LT(worst_w, 1e-12);
    }
  }
}

}  // namespace
}  // namespace seeddem
