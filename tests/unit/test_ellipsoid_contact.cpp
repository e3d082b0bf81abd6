// Ellipsoid contact geometry (src/contact/ellipsoid_contact.*) against closed
// forms (sphere limit, principal-axis plane contacts, tip curvatures) and
// against brute force (dense sampling of directions or surface points, then a
// compass-search refinement that uses no derivatives and none of the code
// under test). The measured figures are printed; docs/contact.md quotes them.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "contact/ellipsoid_contact.hpp"
#include "core/shape.hpp"

namespace seeddem {
namespace {

// Rice seed semi-axes, mm.
constexpr double kA = 2.85, kB = 1.55, kC = 1.35;
const Vec3 kRice(kA, kB, kC);

Quat random_quat(std::mt19937& g) {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(g), n(g), n(g), n(g));
  return q.normalized();
}

Vec3 random_unit(std::mt19937& g) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec3(n(g), n(g), n(g)).normalized();
}

// Test-side shape matrix and support function (written out again here).
Mat3 shape(const Ellipsoid& e) {
  const Mat3 R = e.q.normalized().toRotationMatrix();
  Mat3 D = Mat3::Zero();
  for (int i = 0; i < 3; ++i) D(i, i) = e.axes[i] * e.axes[i];
  return R * D * R.transpose();
}
double h(const Mat3& M, const Vec3& n) { return std::sqrt(n.dot(M * n)); }

// Surface point for a (not necessarily unit) parameter vector u.
Vec3 surface(const Ellipsoid& e, const Vec3& u) {
  return e.center + e.q.normalized() * e.axes.cwiseProduct(u.normalized()).eval();
}
// Implicit function x^T M^-1 x - 1 (0 on the surface).
double implicit(const Ellipsoid& e, const Vec3& x) {
  const Vec3 xb = e.q.normalized().conjugate() * (x - e.center);
  return xb.cwiseQuotient(e.axes).squaredNorm() - 1.0;
}

std::vector<Vec3> fibonacci(int n) {
  std::vector<Vec3> v(n);
  const double ga = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1 - z * z);
    v[i] = Vec3(r * std::cos(ga * i), r * std::sin(ga * i), z);
  }
  return v;
}

double angle(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// Derivative-free compass search minimising f over R^m from x (in place):
// coordinate directions (and extra ones), step halved when none improves,
// down to hmin.
double compass(const std::function<double(const std::vector<double>&)>& f, std::vector<double>& x,
               double h0, double hmin, const std::vector<std::vector<double>>& extra = {}) {
  const size_t m = x.size();
  std::vector<std::vector<double>> dirs;
  for (size_t i = 0; i < m; ++i) {
    std::vector<double> d(m, 0.0);
    d[i] = 1;
    dirs.push_back(d);
    d[i] = -1;
    dirs.push_back(d);
  }
  for (const auto& d : extra) {
    dirs.push_back(d);
    std::vector<double> e = d;
    for (double& c : e) c = -c;
    dirs.push_back(e);
  }
  double fx = f(x), hs = h0;
  std::vector<double> y(m);
  for (int guard = 0; hs > hmin && guard < 200000; ++guard) {
    bool improved = false;
    for (const auto& d : dirs) {
      for (size_t i = 0; i < m; ++i) y[i] = x[i] + hs * d[i];
      const double fy = f(y);
      if (fy < fx) {
        x = y;
        fx = fy;
        improved = true;
      }
    }
    if (!improved) hs *= 0.5;
  }
  return fx;
}

// Brute-force maximum of a function of a unit vector: best of a Fibonacci
// grid of `ngrid` directions, refined by compass search on the unnormalised
// 3-vector (the objective normalises it).
double brute_max_sphere(const std::function<double(const Vec3&)>& s, int ngrid, Vec3& nbest) {
  double best = -std::numeric_limits<double>::infinity();
  for (const Vec3& n : fibonacci(ngrid)) {
    const double v = s(n);
    if (v > best) {
      best = v;
      nbest = n;
    }
  }
  std::vector<double> x{nbest.x(), nbest.y(), nbest.z()};
  const double neg =
      compass([&](const std::vector<double>& y) { return -s(Vec3(y[0], y[1], y[2]).normalized()); },
              x, 0.02, 1e-11);
  nbest = Vec3(x[0], x[1], x[2]).normalized();
  return -neg;
}

// Brute-force minimum distance between the surfaces of two ellipsoids: all
// pairs of `nsample` surface points each, then compass search over both
// surface parameters. Returns the distance and the two points.
double brute_surface_distance(const Ellipsoid& a, const Ellipsoid& b, int nsample, Vec3& pa,
                              Vec3& pb) {
  const std::vector<Vec3> u = fibonacci(nsample);
  std::vector<Vec3> xa(nsample), xb(nsample);
  for (int i = 0; i < nsample; ++i) {
    xa[i] = surface(a, u[i]);
    xb[i] = surface(b, u[i]);
  }
  double best = std::numeric_limits<double>::infinity();
  int ia = 0, ib = 0;
  for (int i = 0; i < nsample; ++i)
    for (int j = 0; j < nsample; ++j) {
      const double d2 = (xa[i] - xb[j]).squaredNorm();
      if (d2 < best) {
        best = d2;
        ia = i;
        ib = j;
      }
    }
  std::vector<double> x{u[ia].x(), u[ia].y(), u[ia].z(), u[ib].x(), u[ib].y(), u[ib].z()};
  auto dist = [&](const std::vector<double>& y) {
    return (surface(a, Vec3(y[0], y[1], y[2])) - surface(b, Vec3(y[3], y[4], y[5]))).norm();
  };
  const double d = compass(dist, x, 0.05, 1e-12);
  pa = surface(a, Vec3(x[0], x[1], x[2]));
  pb = surface(b, Vec3(x[3], x[4], x[5]));
  return d;
}

Ellipsoid rice(const Vec3& c, const Quat& q) { return Ellipsoid{c, q, kRice}; }

// ---------------------------------------------------------------------------

TEST(EllipsoidContact, SphereLimitIsExact) {
  // Equal semi-axes r: overlap 2r - d, normal along the centre line, R* = r/2,
  // point midway between the surfaces; plane: r - height. Tolerance 1e-12 mm.
  std::mt19937 g(1);
  const double r = 1.5;
  for (int k = 0; k < 50; ++k) {
    const Vec3 u = random_unit(g);
    const double dist = 2 * r - 0.4 + 0.9 * k / 49.0;  // overlap 0.4 .. gap 0.5
    const Ellipsoid a{Vec3(0.3, -0.2, 0.1) + dist * u, random_quat(g), Vec3(r, r, r)};
    const Ellipsoid b{Vec3(0.3, -0.2, 0.1), random_quat(g), Vec3(r, r, r)};
    const EllipsoidContact c = ellipsoid_ellipsoid(a, b);
    EXPECT_NEAR(c.overlap, 2 * r - dist, 1e-12);
    EXPECT_EQ(c.touching, dist < 2 * r);
    EXPECT_LT((c.normal - u).norm(), 1e-12);
    if (c.touching) {
      EXPECT_NEAR(c.r_eff, r / 2, 1e-12);  // (the fast path leaves it 0)
    }
    EXPECT_LT((c.point - (b.center + 0.5 * dist * u)).norm(), 1e-12);
    const Vec3 nrm = random_unit(g), p = a.center - (r - 0.3 + 0.01 * k) * nrm;
    const EllipsoidContact w = ellipsoid_plane(a, p, nrm);
    EXPECT_NEAR(w.overlap, 0.3 - 0.01 * k, 1e-12);
    EXPECT_NEAR(w.r_eff, r, 1e-12);
    EXPECT_LT((w.normal - nrm).norm(), 1e-15);
  }
  // Unequal spheres: R* = r1 r2 / (r1 + r2).
  const Ellipsoid a{Vec3(0, 0, 2.9), Quat::Identity(), Vec3(1, 1, 1)};
  const Ellipsoid b{Vec3(0, 0, 0), Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())),
                    Vec3(2, 2, 2)};
  const EllipsoidContact c = ellipsoid_ellipsoid(a, b);
  EXPECT_NEAR(c.overlap, 0.1, 1e-12);
  EXPECT_NEAR(c.r_eff, 2.0 / 3.0, 1e-12);
}

TEST(EllipsoidContact, SupportFunctionMatchesSampledSurface) {
  // h(n) = max over the surface of n.(x - c): 20000 sampled surface points
  // refined by compass search; tolerance 1e-10 mm.
  std::mt19937 g(2);
  for (int k = 0; k < 20; ++k) {
    const Ellipsoid e = rice(Vec3(1, 2, 3), random_quat(g));
    const Vec3 n = random_unit(g);
    Vec3 u;
    const double hb =
        brute_max_sphere([&](const Vec3& v) { return n.dot(surface(e, v) - e.center); }, 20000, u);
    EXPECT_NEAR(ellipsoid_support(e, n), hb, 1e-10);
    EXPECT_NEAR(ellipsoid_support(e, 3.0 * n), 3.0 * hb, 3e-10);  // homogeneous
    EXPECT_LT((ellipsoid_support_point(e, n) - surface(e, u)).norm(), 1e-5);
    EXPECT_NEAR(implicit(e, ellipsoid_support_point(e, n)), 0.0, 1e-14);
  }
}

TEST(EllipsoidContact, RandomRicePairsAgreeWithBruteForce) {
  // 200 pairs of rice ellipsoids, random orientations, placed along a random
  // direction u so that the separation along u is in [-0.3, 0.5] mm (the
  // true overlap is then at most 0.3 mm). Brute force: max of s(n) over
  // 40000 Fibonacci directions refined by compass search (test-side s).
  // Tolerances: overlap 1e-6 * a (a = 2.85 mm), normal 1e-3 rad; the contact
  // point is the midpoint of the two support points, which lie on their
  // surfaces (1e-12) and differ by s n (1e-9 mm). For separated pairs the gap
  // also equals the minimum distance between the surfaces from 1500 x 1500
  // sampled points refined by compass search (tolerance 1e-7 mm).
  std::mt19937 g(3);
  std::uniform_real_distribution<double> target(-0.3, 0.5);
  double max_ds = 0, max_dn = 0, max_dgap = 0, max_pt = 0;
  int n_over = 0, n_sep = 0, n_fast = 0, iters = 0, max_iters = 0;
  for (int k = 0; k < 200; ++k) {
    Ellipsoid a = rice(Vec3(0.1, 0.2, -0.3), random_quat(g));
    Ellipsoid b = rice(Vec3::Zero(), random_quat(g));
    const Vec3 u = random_unit(g);
    const Mat3 Ma = shape(a), Mb = shape(b);
    // Placement along u: start where the separation along u is the target,
    // then move b along u until the computed separation is the target (the
    // brute force below checks the final configuration).
    const double tau = target(g);
    double t = h(Ma, u) + h(Mb, u) + tau;
    for (int it = 0; it < 4; ++it) {
      b.center = a.center - t * u;
      t += tau + ellipsoid_ellipsoid(a, b).overlap;
    }
    b.center = a.center - t * u;
    const Vec3 d = a.center - b.center;
    auto s = [&](const Vec3& n) { return n.dot(d) - h(Ma, n) - h(Mb, n); };
    Vec3 nb;
    const double sb = brute_max_sphere(s, 40000, nb);
    const EllipsoidContact c = ellipsoid_ellipsoid(a, b);
    EXPECT_EQ(c.touching, sb < 0);
    if (d.norm() > 2 * kA) {
      // Fast path: a lower bound of the gap, no iteration.
      ++n_fast;
      EXPECT_EQ(c.iterations, 0);
      EXPECT_LE(-c.overlap, sb + 1e-12);
      continue;
    }
    iters += c.iterations;
    max_iters = std::max(max_iters, c.iterations);
    EXPECT_NEAR(-c.overlap, sb, 1e-6 * kA) << "pair " << k;
    EXPECT_LT(angle(c.normal, nb), 1e-3) << "pair " << k;
    max_ds = std::max(max_ds, std::abs(-c.overlap - sb));
    max_dn = std::max(max_dn, angle(c.normal, nb));
    const Vec3 pa = ellipsoid_support_point(a, -c.normal),
               pb = ellipsoid_support_point(b, c.normal);
    EXPECT_NEAR(implicit(a, pa), 0.0, 1e-12);
    EXPECT_NEAR(implicit(b, pb), 0.0, 1e-12);
    EXPECT_LT((c.point - 0.5 * (pa + pb)).norm(), 1e-12);
    EXPECT_LT((pa - pb + c.overlap * c.normal).norm(), 1e-9) << "pair " << k;
    max_pt = std::max(max_pt, (pa - pb + c.overlap * c.normal).norm());
    if (c.touching) {
      ++n_over;
    } else {
      ++n_sep;
      Vec3 qa, qb;
      const double gap = brute_surface_distance(a, b, 1500, qa, qb);
      EXPECT_NEAR(-c.overlap, gap, 1e-7) << "pair " << k;
      max_dgap = std::max(max_dgap, std::abs(-c.overlap - gap));
    }
  }
  const int n_iter = n_over + n_sep;
  std::printf(
      "[ellipsoid pairs] %d overlapping, %d separated, %d on the fast path; max |s - brute| = "
      "%.3g mm, max normal angle = %.3g rad, max |gap - sampled distance| = %.3g mm, max |pa - pb "
      "- s n| = %.3g mm; Newton steps mean %.2f max %d (cold)\n",
      n_over, n_sep, n_fast, max_ds, max_dn, max_dgap, max_pt, double(iters) / n_iter, max_iters);
  EXPECT_GT(n_over, 50);
  EXPECT_GT(n_sep, 50);
}

TEST(EllipsoidContact, PairsAgreeWithBruteForceUpToTheAspectBound) {
  // The input refuses `type: ellipsoid` with largest / smallest semi-axis
  // above kMaxEllipsoidAspect (core/shape.hpp); this test is what that bound
  // rests on. Shapes at exactly the bound (smallest semi-axis 1 mm): a prolate
  // needle, an oblate disc, a triaxial body, and rice; 300 random pairs of
  // them, placed as in RandomRicePairsAgreeWithBruteForce (separation along u
  // in [-0.3, 0.5] mm, i.e. overlaps up to 30 % of the smallest semi-axis).
  // Brute force: max of s(n) over 40000 Fibonacci directions refined by
  // compass search. Tolerances: overlap 1e-6 x the largest semi-axis, normal
  // 1e-3 rad, and the solve must converge from its own starts (no restart
  // from the principal axes: fewer than 60 Newton steps).
  const double k = kMaxEllipsoidAspect;
  const std::vector<Vec3> bodies = {Vec3(k, 1, 1), Vec3(k, k, 1), Vec3(k, 0.5 * (k + 1), 1), kRice};
  std::mt19937 g(11);
  std::uniform_real_distribution<double> target(-0.3, 0.5);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(bodies.size()) - 1);
  double max_ds = 0, max_dn = 0;
  int n_over = 0, n_sep = 0, max_iters = 0, iters = 0;
  for (int p = 0; p < 300; ++p) {
    const int ia = p % 3, ib = pick(g);  // every pair has an aspect-bound body
    Ellipsoid a{Vec3(0.1, 0.2, -0.3), random_quat(g), bodies[ia]};
    Ellipsoid b{Vec3::Zero(), random_quat(g), bodies[ib]};
    const Vec3 u = random_unit(g);
    const Mat3 Ma = shape(a), Mb = shape(b);
    const double tau = target(g);
    double t = h(Ma, u) + h(Mb, u) + tau;
    for (int it = 0; it < 4; ++it) {
      b.center = a.center - t * u;
      t += tau + ellipsoid_ellipsoid(a, b).overlap;
    }
    b.center = a.center - t * u;
    const Vec3 d = a.center - b.center;
    if (d.norm() > a.axes.maxCoeff() + b.axes.maxCoeff()) continue;  // fast path
    auto s = [&](const Vec3& n) { return n.dot(d) - h(Ma, n) - h(Mb, n); };
    Vec3 nb;
    const double sb = brute_max_sphere(s, 40000, nb);
    const EllipsoidContact c = ellipsoid_ellipsoid(a, b);
    const double scale = std::max(a.axes.maxCoeff(), b.axes.maxCoeff());
    EXPECT_EQ(c.touching, sb < 0) << "pair " << p;
    EXPECT_NEAR(-c.overlap, sb, 1e-6 * scale) << "pair " << p << " (" << ia << ", " << ib << ")";
    EXPECT_LT(angle(c.normal, nb), 1e-3) << "pair " << p << " (" << ia << ", " << ib << ")";
    EXPECT_LT(c.iterations, 60) << "pair " << p;
    max_ds = std::max(max_ds, std::abs(-c.overlap - sb));
    max_dn = std::max(max_dn, angle(c.normal, nb));
    max_iters = std::max(max_iters, c.iterations);
    iters += c.iterations;
    (c.touching ? n_over : n_sep)++;
  }
  std::printf(
      "[ellipsoid pairs at aspect %.0f] %d overlapping, %d separated; max |s - brute| = %.3g mm, "
      "max normal angle = %.3g rad; Newton steps mean %.2f max %d (cold)\n",
      k, n_over, n_sep, max_ds, max_dn, double(iters) / (n_over + n_sep), max_iters);
  EXPECT_GT(n_over, 50);
  EXPECT_GT(n_sep, 50);
}

TEST(EllipsoidContact, RestingOnPlane) {
  // A principal axis along the plane normal: overlap = that semi-axis minus
  // the height of the centre (1e-12 mm), the lowest point straight below the
  // centre, and R* = the tip's Gaussian radius (product of the other two
  // semi-axes / this one). Random orientations: the lowest point's height
  // equals brute force over 20000 surface points refined (1e-10 mm).
  std::mt19937 g(4);
  for (int k = 0; k < 3; ++k) {
    for (double sgn : {1.0, -1.0}) {
      const Quat q0 = random_quat(g);
      const Vec3 nrm = sgn * (q0.toRotationMatrix().col(k));
      const Vec3 c(0.5, -1, 2);
      const double height = kRice[k] - 0.05 * (k + 1);
      const Vec3 p = c - height * nrm + 0.7 * nrm.unitOrthogonal();
      const EllipsoidContact w = ellipsoid_plane(rice(c, q0), p, nrm);
      EXPECT_NEAR(w.overlap, kRice[k] - height, 1e-12);
      EXPECT_TRUE(w.touching);
      EXPECT_LT((w.point - (c - (kRice[k] - 0.5 * w.overlap) * nrm)).norm(), 1e-12);
      EXPECT_NEAR(w.r_eff, kRice.prod() / (kRice[k] * kRice[k]), 1e-12);
    }
  }
  double max_d = 0;
  for (int k = 0; k < 30; ++k) {
    const Ellipsoid e = rice(Vec3(0, 0, 1.5), random_quat(g));
    const Vec3 nrm = random_unit(g), p(0.2, 0.1, -0.1);
    Vec3 u;
    const double lowest =
        -brute_max_sphere([&](const Vec3& v) { return -nrm.dot(surface(e, v) - p); }, 20000, u);
    const EllipsoidContact w = ellipsoid_plane(e, p, nrm);
    EXPECT_NEAR(-w.overlap, lowest, 1e-10);
    max_d = std::max(max_d, std::abs(-w.overlap - lowest));
    // The contact point is midway between the lowest point and the plane.
    const Vec3 low = surface(e, u);
    EXPECT_LT((w.point - (low - 0.5 * nrm.dot(low - p) * nrm)).norm(), 1e-5);
  }
  std::printf("[ellipsoid plane] random orientations: max |height - brute| = %.3g mm\n", max_d);
}

// Brute-force minimum distance between triangle points (barycentric grid of
// `nside` per side) and ellipsoid surface points (`nsample`), then compass
// search over (alpha, beta, surface parameter).
double brute_triangle_distance(const Ellipsoid& e, const Vec3& v0, const Vec3& v1, const Vec3& v2,
                               int nside, int nsample) {
  const std::vector<Vec3> u = fibonacci(nsample);
  std::vector<Vec3> xs(nsample);
  for (int i = 0; i < nsample; ++i) xs[i] = surface(e, u[i]);
  double best = std::numeric_limits<double>::infinity();
  double ba = 0, bb = 0;
  int bu = 0;
  for (int i = 0; i <= nside; ++i)
    for (int j = 0; i + j <= nside; ++j) {
      const double al = double(i) / nside, be = double(j) / nside;
      const Vec3 t = v0 + al * (v1 - v0) + be * (v2 - v0);
      for (int k = 0; k < nsample; ++k) {
        const double d2 = (t - xs[k]).squaredNorm();
        if (d2 < best) {
          best = d2;
          ba = al;
          bb = be;
          bu = k;
        }
      }
    }
  std::vector<double> x{ba, bb, u[bu].x(), u[bu].y(), u[bu].z()};
  auto dist = [&](const std::vector<double>& y) {
    if (y[0] < 0 || y[1] < 0 || y[0] + y[1] > 1) return std::numeric_limits<double>::infinity();
    const Vec3 t = v0 + y[0] * (v1 - v0) + y[1] * (v2 - v0);
    return (t - surface(e, Vec3(y[2], y[3], y[4]))).norm();
  };
  return compass(dist, x, 0.02, 1e-12, {{1, -1, 0, 0, 0}});
}

struct TriangleCase {
  Ellipsoid e;
  Vec3 v0, v1, v2;
};

TEST(EllipsoidContact, TriangleFaceEdgeVertexAgreeWithBruteForce) {
  // A 12 mm right triangle (legs along x and y, normal +z in its own frame)
  // and a rice ellipsoid in random orientation above its interior (face),
  // beside the edge v0-v1 (mostly edge contacts) or beyond the corner v0
  // (mostly vertex contacts; each kind must occur at least 8 times), the whole
  // scene then rotated and shifted at random. Brute force, feature by
  // feature: the face value is the plane contact; an edge's is the maximum of
  // s over directions normal to the edge (20000 samples on the circle +
  // compass search); a vertex's the maximum over 40000 directions + compass
  // (point-ellipsoid); each evaluated with the whole triangle's support
  // function, the largest wins. Tolerances: 1e-6 * a on the overlap, 1e-3
  // rad on the normal. Also: no direction on a 100000-point grid gives a
  // larger separation than the result (1e-12), and for separated cases the
  // gap equals the sampled triangle-surface distance (1e-7 mm).
  std::mt19937 g(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const std::vector<Vec3> grid = fibonacci(100000);
  int counts[3] = {0, 0, 0}, n_over = 0, n_sep = 0, n_fast = 0;
  double max_ds = 0, max_dn = 0, max_dgap = 0, max_grid = 0;
  for (int k = 0; k < 60; ++k) {
    const int kind = k % 3;  // 0 face, 1 edge, 2 vertex
    const Quat qe = random_quat(g);
    const Mat3 M0 = shape(rice(Vec3::Zero(), qe));
    Vec3 c;
    if (kind == 0) {
      c = Vec3(4, 4, h(M0, Vec3::UnitZ()) + 0.8 * U(g) - 0.3);
    } else if (kind == 1) {
      c = Vec3(6, -0.3 - 1.2 * U(g), 0.2 + 1.3 * U(g));
    } else {
      c = Vec3(-0.3 - 1.0 * U(g), -0.3 - 1.0 * U(g), 0.2 + 1.3 * U(g));
    }
    // At most 0.3 mm below the facet plane (the face-region rule and the
    // separating-axis maximum agree for overlaps below the smallest
    // curvature radius c^2/a = 0.64 mm; deeper, the face normal is kept).
    c.z() = std::max(c.z(), h(M0, Vec3::UnitZ()) - 0.3);
    // Rigid motion of the whole scene.
    const Quat Q = random_quat(g);
    const Vec3 t(U(g), U(g), U(g));
    auto X = [&](const Vec3& x) { return Vec3(Q * x + t); };
    const Ellipsoid e = rice(X(c), Q * qe);
    const Vec3 v0 = X(Vec3(0, 0, 0)), v1 = X(Vec3(12, 0, 0)), v2 = X(Vec3(0, 12, 0));
    const Vec3 nf = Q * Vec3::UnitZ();
    const Mat3 M = shape(e);
    const std::vector<Vec3> v{v0, v1, v2};
    auto s_tri = [&](const Vec3& n) {
      return n.dot(e.center) - h(M, n) - std::max({n.dot(v0), n.dot(v1), n.dot(v2)});
    };
    const EllipsoidContact r = ellipsoid_triangle(e, v0, v1, v2);
    // Centre farther from the triangle than the largest semi-axis: the fast
    // path, a lower bound of the gap without iteration.
    std::vector<double> ab{1.0 / 3, 1.0 / 3};
    const double dc = compass(
        [&](const std::vector<double>& y) {
          if (y[0] < 0 || y[1] < 0 || y[0] + y[1] > 1)
            return std::numeric_limits<double>::infinity();
          return (v0 + y[0] * (v1 - v0) + y[1] * (v2 - v0) - e.center).norm();
        },
        ab, 0.1, 1e-13, {{1, -1}});
    const double gap_lb = -brute_triangle_distance(e, v0, v1, v2, 60, 1500);
    if (dc > kA + 1e-9) {
      ++n_fast;
      EXPECT_EQ(r.iterations, 0);
      EXPECT_FALSE(r.touching);
      EXPECT_LE(-r.overlap, -gap_lb + 1e-12);
      continue;
    }
    // Brute force, feature by feature.
    double sb;
    Vec3 nb;
    const Vec3 low = e.center - M * nf / h(M, nf);
    const Vec3 lt = Q.conjugate() * (low - t);
    if (lt.x() >= 0 && lt.y() >= 0 && lt.x() + lt.y() <= 12) {
      sb = s_tri(nf);
      nb = nf;
    } else {
      nb = nf.dot(e.center - v0) >= 0 ? nf : Vec3(-nf);
      sb = s_tri(nb);
      for (int i = 0; i < 3; ++i) {
        const Vec3 ax = (v[(i + 1) % 3] - v[i]).normalized();
        const Vec3 e1 = ax.unitOrthogonal(), e2 = ax.cross(e1);
        const Vec3 dv = e.center - v[i];
        auto se = [&](double th) {
          const Vec3 n = std::cos(th) * e1 + std::sin(th) * e2;
          return n.dot(dv) - h(M, n);
        };
        double bt = 0, bv = -1e300;
        for (int j = 0; j < 20000; ++j) {
          const double th = 2 * std::numbers::pi * j / 20000;
          if (se(th) > bv) {
            bv = se(th);
            bt = th;
          }
        }
        std::vector<double> x{bt};
        compass([&](const std::vector<double>& y) { return -se(y[0]); }, x, 1e-3, 1e-13);
        const Vec3 ne = std::cos(x[0]) * e1 + std::sin(x[0]) * e2;
        if (s_tri(ne) > sb) {
          sb = s_tri(ne);
          nb = ne;
        }
        Vec3 nv;
        brute_max_sphere([&](const Vec3& n) { return n.dot(dv) - h(M, n); }, 40000, nv);
        if (s_tri(nv) > sb) {
          sb = s_tri(nv);
          nb = nv;
        }
      }
    }
    EXPECT_NEAR(-r.overlap, sb, 1e-6 * kA) << "case " << k;
    EXPECT_LT(angle(r.normal, nb), 1e-3) << "case " << k;
    max_ds = std::max(max_ds, std::abs(-r.overlap - sb));
    max_dn = std::max(max_dn, angle(r.normal, nb));
    // Feature of the result.
    int feature = 2;
    if (std::abs(r.normal.dot(nf)) > 1 - 1e-12) {
      feature = 0;
    } else {
      for (int i = 0; i < 3; ++i)
        if (std::abs(r.normal.dot((v[(i + 1) % 3] - v[i]).normalized())) < 1e-9) feature = 1;
    }
    ++counts[feature];
    // Contact point: midway between the ellipsoid's support point and the
    // triangle (s n apart).
    const Vec3 pa = ellipsoid_support_point(e, -r.normal);
    EXPECT_LT((r.point - (pa + 0.5 * r.overlap * r.normal)).norm(), 1e-12);
    // Global check: no grid direction separates better.
    double gmax = -1e300;
    for (const Vec3& n : grid) gmax = std::max(gmax, s_tri(n));
    EXPECT_LE(gmax, -r.overlap + 1e-12) << "case " << k;
    max_grid = std::max(max_grid, -r.overlap - gmax);
    if (r.touching) {
      ++n_over;
    } else {
      ++n_sep;
      const double gap = -gap_lb;
      EXPECT_NEAR(-r.overlap, gap, 1e-7) << "case " << k;
      max_dgap = std::max(max_dgap, std::abs(-r.overlap - gap));
    }
  }
  std::printf(
      "[ellipsoid triangle] face %d, edge %d, vertex %d; %d overlapping, %d separated, %d fast "
      "path; max |s - "
      "brute| = %.3g mm, max normal angle = %.3g rad, max |gap - sampled distance| = %.3g mm, "
      "100000-direction grid below the result by at most %.3g mm\n",
      counts[0], counts[1], counts[2], n_over, n_sep, n_fast, max_ds, max_dn, max_dgap, max_grid);
  EXPECT_GT(n_over, 10);
  EXPECT_GT(n_sep, 10);
  for (int f = 0; f < 3; ++f) EXPECT_GE(counts[f], 8) << "feature " << f;
}

TEST(EllipsoidContact, WarmStartAgreesAndConvergesInFewSteps) {
  // 200 overlapping rice pairs: solve, then rotate b by 1e-3 rad and move a
  // by 1e-4 mm (a large DEM step), solve again with and without the previous
  // normal as warm start. Same result (overlap 1e-12 mm, normal 1e-8 rad);
  // the warm-started solve takes at most 3 Newton steps.
  std::mt19937 g(6);
  std::uniform_real_distribution<double> target(-0.3, 0.0);
  int warm_total = 0, cold_total = 0, warm_max = 0;
  for (int k = 0; k < 200; ++k) {
    Ellipsoid a = rice(Vec3::Zero(), random_quat(g));
    Ellipsoid b = rice(Vec3::Zero(), random_quat(g));
    const Vec3 u = random_unit(g);
    b.center = -(h(shape(a), u) + h(shape(b), u) + target(g)) * u;
    Vec3 w = Vec3::Zero();  // no warm normal yet: ignored
    ellipsoid_ellipsoid(a, b, &w);
    ASSERT_NEAR(w.norm(), 1.0, 1e-12);
    b.q = Quat(Eigen::AngleAxisd(1e-3, random_unit(g))) * b.q;
    a.center += 1e-4 * random_unit(g);
    const EllipsoidContact cw = ellipsoid_ellipsoid(a, b, &w);
    const EllipsoidContact cc = ellipsoid_ellipsoid(a, b);
    EXPECT_NEAR(cw.overlap, cc.overlap, 1e-12);
    EXPECT_LT(angle(cw.normal, cc.normal), 1e-8);
    EXPECT_LE(cw.iterations, 3) << "pair " << k;
    EXPECT_LT((w - cw.normal).norm(), 1e-15);
    warm_total += cw.iterations;
    cold_total += cc.iterations;
    warm_max = std::max(warm_max, cw.iterations);
  }
  // Triangle edge and vertex contacts: same with and without warm start.
  int tri_warm = 0, tri_cold = 0;
  for (int k = 0; k < 100; ++k) {
    const Vec3 v0(0, 0, 0), v1(12, 0, 0), v2(0, 12, 0);
    Ellipsoid e = rice(Vec3(k % 2 ? 6.0 : -0.8, -0.3 - 0.01 * k, 0), random_quat(g));
    e.center.z() = h(shape(e), Vec3::UnitZ()) - 0.1;
    Vec3 w = Vec3::Zero();
    ellipsoid_triangle(e, v0, v1, v2, &w);
    e.q = Quat(Eigen::AngleAxisd(1e-3, random_unit(g))) * e.q;
    e.center += 1e-4 * random_unit(g);
    const EllipsoidContact cw = ellipsoid_triangle(e, v0, v1, v2, &w);
    const EllipsoidContact cc = ellipsoid_triangle(e, v0, v1, v2);
    EXPECT_NEAR(cw.overlap, cc.overlap, 1e-12);
    EXPECT_LT(angle(cw.normal, cc.normal), 1e-8);
    tri_warm += cw.iterations;
    tri_cold += cc.iterations;
  }
  std::printf(
      "[ellipsoid warm start] Newton steps after a 1e-3 rad / 1e-4 mm step: warm mean %.2f max "
      "%d, cold mean %.2f; triangle edge/vertex contacts: warm mean %.2f, cold mean %.2f\n",
      warm_total / 200.0, warm_max, cold_total / 200.0, tri_warm / 100.0, tri_cold / 100.0);
}

TEST(EllipsoidContact, StepLoopFormIsTheExactSearch) {
  // The step loop's form (cached frames, warm normal as the only start,
  // stop at the first separating direction) against the exact form on 2000
  // random rice pairs inside their bounding spheres, overlapping and apart:
  // the same touching verdict for every pair; for touching pairs the same
  // overlap (1e-12 mm), normal (1e-8 rad), contact point (1e-10 mm) and R*
  // (1e-10 relative). Then 400 touching pairs followed over 30 DEM-like
  // steps (each 1e-4 mm and 2e-4 rad per step, the per-step motion of a
  // vibrated bed at dt = 25 us), warm-started from the last normal: one
  // Newton step a search (tracking: the step is accepted when shorter than
  // 1e-3 rad), within 1e-7 rad (normal) and 1e-12 mm (overlap) of a cold,
  // fully converged search of the same configuration, the error not
  // growing over the 30 steps.
  std::mt19937 g(11);
  std::uniform_real_distribution<double> target(-0.4, 0.4);
  int touching = 0, apart = 0;
  for (int k = 0; k < 2000; ++k) {
    const Ellipsoid a = rice(Vec3::Zero(), random_quat(g));
    Ellipsoid b = rice(Vec3::Zero(), random_quat(g));
    const Vec3 u = random_unit(g);
    b.center = -(h(shape(a), u) + h(shape(b), u) + target(g)) * u;
    if (b.center.norm() >= 2 * kA) continue;  // the caller's bounding-sphere test
    const EllipsoidContact exact = ellipsoid_ellipsoid(a, b);
    Vec3 w = Vec3::Zero();
    const EllipsoidContact fast =
        ellipsoid_ellipsoid(ellipsoid_frame(a), ellipsoid_frame(b), &w, false);
    ASSERT_EQ(fast.touching, exact.touching) << "pair " << k;
    EXPECT_TRUE(fast.converged);
    if (!exact.touching) {
      ++apart;
      EXPECT_LE(fast.overlap, 0.0);  // a lower bound of -(gap) that proves it
      continue;
    }
    ++touching;
    EXPECT_NEAR(fast.overlap, exact.overlap, 1e-12);
    EXPECT_LT(angle(fast.normal, exact.normal), 1e-8);
    EXPECT_LT((fast.point - exact.point).norm(), 1e-10);
    EXPECT_NEAR(fast.r_eff, exact.r_eff, 1e-10 * exact.r_eff);
  }
  EXPECT_GT(touching, 300);
  EXPECT_GT(apart, 300);
  int warm_steps = 0, warm_max = 0, searches = 0;
  double max_angle = 0, max_dov = 0, last_angle = 0;
  for (int k = 0; k < 400; ++k) {
    Ellipsoid a = rice(Vec3::Zero(), random_quat(g));
    Ellipsoid b = rice(Vec3::Zero(), random_quat(g));
    const Vec3 u = random_unit(g);
    b.center = -(h(shape(a), u) + h(shape(b), u) - 0.05) * u;
    const Vec3 va = random_unit(g), wa = random_unit(g), wb = random_unit(g);
    Vec3 w = Vec3::Zero();
    ellipsoid_ellipsoid(ellipsoid_frame(a), ellipsoid_frame(b), &w, false);
    for (int step = 0; step < 30; ++step) {
      a.center += 1e-4 * va;
      a.q = Quat(Eigen::AngleAxisd(2e-4, wa)) * a.q;
      b.q = Quat(Eigen::AngleAxisd(2e-4, wb)) * b.q;
      const EllipsoidContact c =
          ellipsoid_ellipsoid(ellipsoid_frame(a), ellipsoid_frame(b), &w, false);
      const EllipsoidContact cold = ellipsoid_ellipsoid(a, b);
      ASSERT_EQ(c.touching, cold.touching);
      if (!c.touching) break;
      EXPECT_NEAR(c.overlap, cold.overlap, 1e-12);
      EXPECT_LT(angle(c.normal, cold.normal), 1e-7);
      max_angle = std::max(max_angle, angle(c.normal, cold.normal));
      max_dov = std::max(max_dov, std::abs(c.overlap - cold.overlap));
      if (step == 29) last_angle = std::max(last_angle, angle(c.normal, cold.normal));
      warm_steps += c.iterations;
      warm_max = std::max(warm_max, c.iterations);
      ++searches;
    }
  }
  EXPECT_LE(warm_max, 2);
  EXPECT_LT(static_cast<double>(warm_steps) / searches, 1.05);
  std::printf(
      "[ellipsoid step-loop search] %d touching, %d apart pairs agree with the exact search; "
      "persistent contacts: %.3f Newton steps per warm search (max %d, %d searches), normal "
      "within %.2e rad (%.2e at the 30th step), overlap within %.2e mm of the converged search\n",
      touching, apart, static_cast<double>(warm_steps) / searches, warm_max, searches, max_angle,
      last_angle, max_dov);
}

// The engine tracks persistent contacts four pairs at a time
// (ellipsoid_track_batch); every lane must give the bits of a single call
// of the step loop's form, whatever its batch-mates, and a pair the
// tracking step does not settle (a last normal far off) is left to the full
// search, which then agrees with the exact one.
TEST(EllipsoidContact, TrackingBatchIsTheSingleCallBitForBit) {
  std::mt19937 g(23);
  int settled_n = 0, unsettled_n = 0, touching_n = 0;
  for (int round = 0; round < 200; ++round) {
    EllipsoidFrame fa[kTrackBatch], fb[kTrackBatch];
    Sym3 sa[kTrackBatch], sb[kTrackBatch];
    Vec3 w_batch[kTrackBatch], w_single[kTrackBatch], w_given[kTrackBatch];
    TrackPair pairs[kTrackBatch];
    const int count = 1 + round % kTrackBatch;
    for (int l = 0; l < count; ++l) {
      const Ellipsoid a = rice(Vec3::Zero(), random_quat(g));
      Ellipsoid b = rice(Vec3::Zero(), random_quat(g));
      const Vec3 u = random_unit(g);
      b.center = -(h(shape(a), u) + h(shape(b), u) + (l % 2 ? 0.05 : -0.3)) * u;
      fa[l] = ellipsoid_frame(a), fb[l] = ellipsoid_frame(b);
      sa[l] = sym3(fa[l].M), sb[l] = sym3(fb[l].M);
      // The exact normal moved a little (a persistent contact) or, every
      // seventh pair, far (1 rad: not a tracking step).
      Vec3 w = Vec3::Zero();
      ellipsoid_ellipsoid(fa[l], fb[l], &w, true);
      const double tilt = (round * kTrackBatch + l) % 7 == 0 ? 1.0 : 3e-4;
      w = Quat(Eigen::AngleAxisd(tilt, random_unit(g))) * w;
      w_batch[l] = w_single[l] = w_given[l] = w;
      pairs[l] = TrackPair{&fa[l], &fb[l], &sa[l], &sb[l], &w_batch[l]};
    }
    EllipsoidContact out[kTrackBatch];
    bool settled[kTrackBatch];
    ellipsoid_track_batch(pairs, count, out, settled);
    for (int l = 0; l < count; ++l) {
      const EllipsoidContact single = ellipsoid_ellipsoid(fa[l], fb[l], &w_single[l], false);
      if (!settled[l]) {
        ++unsettled_n;
        EXPECT_EQ(w_batch[l], w_given[l]);  // left untouched for the full search
        const EllipsoidContact full =
            ellipsoid_ellipsoid(fa[l], fb[l], &w_batch[l], false, false);
        EXPECT_EQ(full.overlap, single.overlap);
        EXPECT_EQ(full.normal, single.normal);
        continue;
      }
      ++settled_n;
      touching_n += out[l].touching;
      EXPECT_EQ(out[l].touching, single.touching);
      EXPECT_EQ(out[l].overlap, single.overlap);
      EXPECT_EQ(out[l].normal, single.normal);
      EXPECT_EQ(out[l].point, single.point);
      EXPECT_EQ(out[l].r_eff, single.r_eff);
      EXPECT_EQ(out[l].iterations, single.iterations);
      EXPECT_EQ(w_batch[l], w_single[l]);
    }
  }
  std::printf("[tracking batch] %d settled (%d touching), %d left to the full search\n", settled_n,
              touching_n, unsettled_n);
  EXPECT_GT(settled_n, 300);
  EXPECT_GT(unsettled_n, 30);
  EXPECT_GT(touching_n, 150);
}

TEST(EllipsoidContact, CurvatureRadii) {
  // Tip of semi-axis a: principal radii b^2/a and c^2/a, Gaussian radius
  // b c / a (1e-12). Elsewhere K = 1 / (a^2 b^2 c^2 (x^2/a^4 + y^2/b^4 +
  // z^2/c^4)^2) at the body-frame point (x, y, z) (1e-12 relative).
  std::mt19937 g(7);
  const Quat q = random_quat(g);
  const Ellipsoid e = rice(Vec3(1, 1, 1), q);
  const Mat3 R = q.toRotationMatrix();
  EXPECT_NEAR(ellipsoid_curvature_radius(e, R.col(0)), kB * kC / kA, 1e-12);
  EXPECT_NEAR(ellipsoid_curvature_radius(e, -R.col(1)), kA * kC / kB, 1e-12);
  EXPECT_NEAR(ellipsoid_curvature_radius(e, 2.0 * R.col(2)), kA * kB / kC, 1e-12);
  for (int k = 0; k < 50; ++k) {
    const Vec3 n = random_unit(g);
    const Vec3 x = q.conjugate() * (ellipsoid_support_point(e, n) - e.center);
    const Vec3 a2 = kRice.cwiseProduct(kRice);
    const double L = x.cwiseQuotient(a2.cwiseProduct(a2)).dot(x);
    const double K = 1.0 / (a2.prod() * L * L);
    EXPECT_NEAR(ellipsoid_curvature_radius(e, n), 1.0 / std::sqrt(K), 1e-12 / std::sqrt(K));
  }
  // Hertz R* of the pair from the relative curvature tensor. Two rice seeds
  // touching at the tips of their b axes: parallel, the relative curvatures
  // are 2b/a^2 and 2b/c^2, R* = a c / (2 b) (= half the Gaussian radius);
  // crossed at 90 degrees about the normal, both are b/a^2 + b/c^2, R* =
  // 1 / (b/a^2 + b/c^2), which r_a r_b / (r_a + r_b) of the Gaussian radii
  // would get wrong by 29 %. Plane at the tip: R* = b c / a.
  const Ellipsoid a = rice(Vec3::Zero(), Quat::Identity());
  const Ellipsoid par = rice(Vec3(0, 2 * kB - 0.01, 0), Quat::Identity());
  const Ellipsoid crossed =
      rice(Vec3(0, 2 * kB - 0.01, 0), Quat(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitY())));
  const EllipsoidContact cp = ellipsoid_ellipsoid(a, par), cx = ellipsoid_ellipsoid(a, crossed);
  EXPECT_NEAR(cp.overlap, 0.01, 1e-12);
  EXPECT_NEAR(cx.overlap, 0.01, 1e-12);
  EXPECT_LT((cp.normal + Vec3::UnitY()).norm(), 1e-12);
  EXPECT_NEAR(cp.r_eff, kA * kC / (2 * kB), 1e-12);
  EXPECT_NEAR(cx.r_eff, 1.0 / (kB / (kA * kA) + kB / (kC * kC)), 1e-12);
  const EllipsoidContact w = ellipsoid_plane(a, Vec3(0, 0, -kA + 0.02), Vec3::UnitZ() * 1.0);
  EXPECT_NEAR(w.r_eff, kA * kB / kC, 1e-12);
  const EllipsoidContact wx = ellipsoid_plane(a, Vec3(-kA + 0.02, 0, 0), Vec3::UnitX());
  EXPECT_NEAR(wx.r_eff, kB * kC / kA, 1e-12);
}

TEST(EllipsoidContact, FastPathAndCostPerCall) {
  // Bounding spheres apart: no iteration, overlap = -(d - a_max - b_max).
  // Just inside the bounding spheres but apart: iterates, exact gap.
  const Ellipsoid a = rice(Vec3::Zero(), Quat::Identity());
  const Ellipsoid far = rice(Vec3(6, 7, 8), Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ())));
  const EllipsoidContact c = ellipsoid_ellipsoid(a, far);
  EXPECT_EQ(c.iterations, 0);
  EXPECT_FALSE(c.touching);
  EXPECT_NEAR(c.overlap, -(std::sqrt(149.0) - 2 * kA), 1e-12);
  const Ellipsoid side = rice(Vec3(0, 0, 2 * kC + 0.2), Quat::Identity());
  const EllipsoidContact cs = ellipsoid_ellipsoid(side, a);
  EXPECT_NEAR(cs.overlap, -0.2, 1e-12);
  const EllipsoidContact tf = ellipsoid_triangle(a, Vec3(0, 0, 4), Vec3(10, 0, 4), Vec3(0, 10, 4));
  EXPECT_EQ(tf.iterations, 0);
  EXPECT_NEAR(tf.overlap, -(4 - kA), 1e-12);

  // Rough cost per call (printed, not asserted): 200 random overlapping pairs.
  std::mt19937 g(8);
  std::uniform_real_distribution<double> target(-0.3, 0.0);
  std::vector<Ellipsoid> A, B, Bm;
  for (int k = 0; k < 200; ++k) {
    Ellipsoid x = rice(Vec3::Zero(), random_quat(g)), y = rice(Vec3::Zero(), random_quat(g));
    const Vec3 u = random_unit(g);
    y.center = -(h(shape(x), u) + h(shape(y), u) + target(g)) * u;
    A.push_back(x);
    B.push_back(y);
    y.q = Quat(Eigen::AngleAxisd(1e-4, random_unit(g))) * y.q;  // one small DEM step later
    Bm.push_back(y);
  }
  std::vector<Vec3> warm(200);
  for (int k = 0; k < 200; ++k) ellipsoid_ellipsoid(A[k], B[k], &warm[k]);
  volatile double sink = 0;
  auto time_ns = [&](const std::function<double(int)>& f) {
    const int reps = 20000;
    double best = 1e300;  // best of 5 (the machine is shared)
    for (int run = 0; run < 5; ++run) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < reps; ++i) sink = sink + f(i % 200);
      const auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / reps);
    }
    return best;
  };
  const double t_far = time_ns([&](int) { return ellipsoid_ellipsoid(a, far).overlap; });
  const double t_cold = time_ns([&](int k) { return ellipsoid_ellipsoid(A[k], B[k]).overlap; });
  const double t_warm = time_ns([&](int k) {
    Vec3 w = warm[k];
    return ellipsoid_ellipsoid(A[k], Bm[k], &w).overlap;
  });
  const double t_plane =
      time_ns([&](int k) { return ellipsoid_plane(A[k], Vec3(0, 0, -2), Vec3::UnitZ()).overlap; });
  const double t_face = time_ns([&](int k) {
    return ellipsoid_triangle(A[k], Vec3(-5, -5, -2), Vec3(10, -5, -2), Vec3(-5, 10, -2)).overlap;
  });
  const double t_edge = time_ns([&](int k) {
    return ellipsoid_triangle(A[k], Vec3(-5, 1, -1), Vec3(5, 1, -1), Vec3(0, 10, -1)).overlap;
  });
  std::printf(
      "[ellipsoid cost] ns/call: far pair %.0f, pair cold %.0f, pair warm (1e-4 rad step) %.0f, "
      "plane %.0f, triangle face %.0f, triangle edge/vertex %.0f\n",
      t_far, t_cold, t_warm, t_plane, t_face, t_edge);
}

}  // namespace
}  // namespace seeddem
