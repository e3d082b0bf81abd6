// Clump fill: the axial chain of inscribed spheres approximating an
// ellipsoid. k = 1 for a sphere, convergence of the union towards the
// ellipsoid for the rice grain (2.85 x 1.55 x 1.35 mm), extents, argument
// checks, and the mass properties taken from the ellipsoid, not the union.
// Then the triaxial (double-row) fill: extents a, b, c, symmetry, the rice
// table, a resting position on c, argument checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

#include "core/clump_fill.hpp"
#include "core/rigid_body.hpp"

namespace seeddem {
namespace {

constexpr double kPi = std::numbers::pi;
const Vec3 kRice(2.85, 1.55, 1.35);  // semi-axes, mm

// Fibonacci points on the unit sphere (deterministic, near uniform).
std::vector<Vec3> fibonacci_sphere(int n) {
  std::vector<Vec3> pts;
  pts.reserve(n);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(1.0 - z * z);
    pts.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return pts;
}

// Distance from a point outside the ellipsoid to its surface: the closest
// point is x_i = a_i^2 y_i / (a_i^2 + t) with t > 0 the root of
// sum (a_i y_i / (a_i^2 + t))^2 = 1, found by bisection (y = |p|).
double distance_outside_ellipsoid(const Vec3& p, const Vec3& axes) {
  const Vec3 y = p.cwiseAbs();
  auto F = [&](double t) {
    double s = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double v = axes[i] * y[i] / (axes[i] * axes[i] + t);
      s += v * v;
    }
    return s - 1.0;
  };
  double lo = 0.0, hi = axes.maxCoeff() * y.norm();
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (F(mid) > 0.0 ? lo : hi) = mid;
  }
  const double t = 0.5 * (lo + hi);
  Vec3 x;
  for (int i = 0; i < 3; ++i) x[i] = axes[i] * axes[i] * y[i] / (axes[i] * axes[i] + t);
  return (y - x).norm();
}

// Largest gap: ellipsoid surface points outside the union, distance to it.
double max_gap(const ClumpTemplate& t) {
  double g = 0.0;
  for (const Vec3& n : fibonacci_sphere(40000)) {
    const Vec3 p = t.axes.cwiseProduct(n);
    double d = 1e300;
    for (const SubSphere& s : t.spheres) d = std::min(d, (p - s.offset).norm() - s.radius);
    g = std::max(g, d);
  }
  return g;
}

// Largest protrusion: union surface points outside the ellipsoid, distance to it.
double max_protrusion(const ClumpTemplate& t) {
  double g = 0.0;
  const std::vector<Vec3> dirs = fibonacci_sphere(6000);
  for (std::size_t i = 0; i < t.spheres.size(); ++i) {
    const SubSphere& s = t.spheres[i];
    for (const Vec3& n : dirs) {
      const Vec3 p = s.offset + s.radius * n;
      bool covered = false;
      for (std::size_t j = 0; j < t.spheres.size() && !covered; ++j)
        covered = j != i && (p - t.spheres[j].offset).norm() < t.spheres[j].radius - 1e-12;
      if (covered) continue;
      if (p.cwiseQuotient(t.axes).squaredNorm() > 1.0)
        g = std::max(g, distance_outside_ellipsoid(p, t.axes));
    }
  }
  return g;
}

TEST(ClumpFill, OneSphereForASphere) {
  const double r = 1.7;
  const ClumpTemplate t = fill_ellipsoid(Vec3::Constant(r), 1);
  ASSERT_EQ(t.spheres.size(), 1u);
  EXPECT_EQ(t.spheres[0].offset, Vec3::Zero());
  EXPECT_DOUBLE_EQ(t.spheres[0].radius, r);
  EXPECT_DOUBLE_EQ(t.bounding_radius, r);
  EXPECT_EQ(t.axes, Vec3::Constant(r));
  const double V = 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(t.volume_union / V, 1.0, 5e-3);  // Monte Carlo, 2^20 samples
  const Vec3 I = ellipsoid_principal_inertia(V, Vec3::Constant(r));
  EXPECT_LT((t.inertia_union_unit_density.cwiseQuotient(I) - Vec3::Ones()).cwiseAbs().maxCoeff(),
            1e-2);
}

TEST(ClumpFill, IsDeterministicAndSymmetric) {
  const ClumpTemplate a = fill_ellipsoid(kRice, 9), b = fill_ellipsoid(kRice, 9);
  ASSERT_EQ(a.spheres.size(), 9u);
  EXPECT_EQ(a.volume_union, b.volume_union);
  EXPECT_EQ(a.inertia_union_unit_density, b.inertia_union_unit_density);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(a.spheres[i].offset, b.spheres[i].offset);
    const SubSphere& mirror = a.spheres[8 - i];
    EXPECT_NEAR((a.spheres[i].offset + mirror.offset).norm(), 0.0, 1e-15);
    EXPECT_DOUBLE_EQ(a.spheres[i].radius, mirror.radius);
    EXPECT_EQ(a.spheres[i].offset.y(), 0.0);
    EXPECT_EQ(a.spheres[i].offset.z(), 0.0);
  }
  // The chain follows the longest axis whichever slot it is in.
  const ClumpTemplate c = fill_ellipsoid(Vec3(1.55, 1.35, 2.85), 9);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_NEAR(c.spheres[i].offset.z(), a.spheres[i].offset.x(), 1e-15);
    EXPECT_DOUBLE_EQ(c.spheres[i].radius, a.spheres[i].radius);
  }
}

// The convergence table for the rice grain (printed as [measured] lines and
// copied to docs/shapes.md).
TEST(ClumpFill, RiceUnionConvergesTowardsTheEllipsoid) {
  const double Ve = ellipsoid_volume(kRice);
  const Vec3 Ie = ellipsoid_principal_inertia(Ve, kRice);  // density 1
  const double beta = std::sqrt(kRice.y() * kRice.z());
  std::printf(
      "[measured] rice 2.85x1.55x1.35 mm, V_ellipsoid %.4f mm^3, beta = sqrt(bc) = "
      "%.4f mm\n",
      Ve, beta);
  std::printf(
      "[measured]  k | V_union err %% | I1 err %% | I2 err %% | I3 err %% | "
      "max gap mm | max protrusion mm | sum of sphere volumes err %%\n");
  double prev_err = 1e300, prev_gap = 1e300;
  for (int k : {1, 3, 5, 9, 15, 21, 31, 51}) {
    const ClumpTemplate t = fill_ellipsoid(kRice, k);
    const double ev = 100.0 * (t.volume_union / Ve - 1.0);
    const Vec3 ei = 100.0 * (t.inertia_union_unit_density.cwiseQuotient(Ie) - Vec3::Ones());
    const double gap = max_gap(t), prot = max_protrusion(t);
    double sum = 0.0;
    for (const SubSphere& s : t.spheres) sum += 4.0 / 3.0 * kPi * std::pow(s.radius, 3);
    std::printf("[measured] %2d | %13.2f | %8.2f | %8.2f | %8.2f | %10.4f | %17.4f | %9.1f\n", k,
                ev, ei.x(), ei.y(), ei.z(), gap, prot, 100.0 * (sum / Ve - 1.0));
    // the union tends to the equal-volume spheroid (a, beta, beta) from inside
    EXPECT_LT(std::abs(ev), prev_err) << "k = " << k;
    EXPECT_LE(gap, prev_gap + 1e-9) << "k = " << k;
    prev_err = std::abs(ev);
    prev_gap = gap;
    // the only protrusion is across the smallest semi-axis: beta - c
    EXPECT_LE(prot, beta - kRice.z() + 1e-6) << "k = " << k;
  }
  EXPECT_LT(prev_err, 1.0);   // k = 51: within 1 %
  EXPECT_LT(prev_gap, 0.25);  // mm, dominated by the b - beta undershoot
}

TEST(ClumpFill, UnionStaysInTheEllipsoidBoundingBox) {
  const double beta = std::sqrt(kRice.y() * kRice.z());
  for (int k : {1, 3, 5, 9, 15, 21}) {
    const ClumpTemplate t = fill_ellipsoid(kRice, k);
    Vec3 ext = Vec3::Zero();
    for (const SubSphere& s : t.spheres)
      ext = ext.cwiseMax(s.offset.cwiseAbs() + Vec3::Constant(s.radius));
    // Along the chain: exactly the tip. Across: beta = sqrt(b c), which is
    // inside b and 7.2 % beyond c (the documented triaxial compromise).
    EXPECT_LE(ext.x(), kRice.x() + 1e-12) << "k = " << k;
    EXPECT_LE(ext.y(), kRice.y()) << "k = " << k;
    EXPECT_LE(ext.z(), beta + 1e-12) << "k = " << k;
    EXPECT_LE(ext.z(), 1.08 * kRice.z()) << "k = " << k;
    // bounding radius: the chain reaches the tips (k >= 3), k = 1 is the
    // central sphere of radius beta
    if (k >= 3)
      EXPECT_NEAR(t.bounding_radius, kRice.x(), 1e-12) << "k = " << k;
    else
      EXPECT_NEAR(t.bounding_radius, beta, 1e-12);
    double br = 0.0;
    for (const SubSphere& s : t.spheres) br = std::max(br, s.offset.norm() + s.radius);
    EXPECT_DOUBLE_EQ(t.bounding_radius, br);
  }
}

TEST(ClumpFill, RejectsKThatTheChainCannotHonour) {
  for (int k : {0, -1, -3, 2, 4, 10, kMaxClumpSpheres + 1, kMaxClumpSpheres + 2, 1001}) {
    try {
      (void)fill_ellipsoid(kRice, k);
      ADD_FAILURE() << "k = " << k << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("odd"), std::string::npos) << msg;
      EXPECT_NE(msg.find("k = " + std::to_string(k)), std::string::npos) << msg;
    }
  }
  EXPECT_NO_THROW((void)fill_ellipsoid(kRice, kMaxClumpSpheres));
  EXPECT_THROW((void)fill_ellipsoid(Vec3(2.85, 0.0, 1.35), 3), std::invalid_argument);
  EXPECT_THROW((void)fill_ellipsoid(Vec3(2.85, -1.0, 1.35), 3), std::invalid_argument);
  EXPECT_THROW((void)fill_ellipsoid(Vec3(2.85, NAN, 1.35), 3), std::invalid_argument);
}

// Mass and inertia come from the ellipsoid: checked here against an
// independent Monte-Carlo integration of the ellipsoid itself; the union
// would be off by the printed amounts.
TEST(ClumpFill, MassPropertiesComeFromTheEllipsoid) {
  const Vec3 axes = kRice * 1e-3;  // m
  const double rho = 1400.0;       // kg/m^3
  const double m = rho * ellipsoid_volume(axes);
  const Vec3 I = ellipsoid_principal_inertia(m, axes);
  // independent check: sample the ellipsoid's bounding box (LCG, fixed seed)
  std::uint64_t s = 12345;
  auto u = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  const long N = 1L << 20;
  long in = 0;
  Vec3 sec = Vec3::Zero();
  for (long n = 0; n < N; ++n) {
    const Vec3 p((2 * u() - 1) * axes.x(), (2 * u() - 1) * axes.y(), (2 * u() - 1) * axes.z());
    if (p.cwiseQuotient(axes).squaredNorm() <= 1.0) {
      ++in;
      sec += p.cwiseProduct(p);
    }
  }
  const double w = rho * 8.0 * axes.prod() / N;
  const double m_mc = w * in;
  const Vec3 I_mc = w * Vec3(sec.y() + sec.z(), sec.x() + sec.z(), sec.x() + sec.y());
  EXPECT_NEAR(m / m_mc, 1.0, 1e-2);
  EXPECT_LT((I.cwiseQuotient(I_mc) - Vec3::Ones()).cwiseAbs().maxCoeff(), 1e-2);
  // analytic values for the rice grain at 1400 kg/m^3
  EXPECT_NEAR(m, 1400.0 * 4.0 / 3.0 * kPi * 2.85e-3 * 1.55e-3 * 1.35e-3, 1e-15);
  EXPECT_NEAR(I.x() / (m / 5 * (std::pow(1.55e-3, 2) + std::pow(1.35e-3, 2))), 1.0, 1e-14);
  std::printf(
      "[measured] rice at 1400 kg/m^3: m = %.4e kg, I = (%.4e, %.4e, %.4e) kg m^2 "
      "(Monte-Carlo check %.3f %%, %.3f %%)\n",
      m, I.x(), I.y(), I.z(), 100 * (m / m_mc - 1),
      100 * (I.cwiseQuotient(I_mc) - Vec3::Ones()).cwiseAbs().maxCoeff());
  for (int k : {1, 3, 5, 9, 15, 21}) {
    const ClumpTemplate t = fill_ellipsoid(axes, k);
    const double mu = rho * t.volume_union;
    const Vec3 Iu = rho * t.inertia_union_unit_density;
    std::printf(
        "[measured] k = %2d: union mass would be off by %+.1f %%, inertia by "
        "(%+.1f, %+.1f, %+.1f) %%\n",
        k, 100 * (mu / m - 1), 100 * (Iu.x() / I.x() - 1), 100 * (Iu.y() / I.y() - 1),
        100 * (Iu.z() / I.z() - 1));
  }
}

// ---------------------------------------------------------------------------
// Triaxial (double-row) fill.

Vec3 union_extent(const ClumpTemplate& t) {
  Vec3 ext = Vec3::Zero();
  for (const SubSphere& s : t.spheres)
    ext = ext.cwiseMax(s.offset.cwiseAbs() + Vec3::Constant(s.radius));
  return ext;
}

TEST(ClumpFillTriaxial, ExtentsSymmetryAndDeterminism) {
  double prev_b = 0, prev_c = 0;
  for (int k : {6, 10, 14, 18, 22, 30, 50}) {
    const ClumpTemplate t = fill_ellipsoid(kRice, k, ClumpMethod::triaxial);
    const ClumpTemplate u = fill_ellipsoid(kRice, k, ClumpMethod::triaxial);
    ASSERT_EQ(t.spheres.size(), static_cast<std::size_t>(k));
    EXPECT_EQ(t.method, ClumpMethod::triaxial);
    EXPECT_EQ(t.volume_union, u.volume_union);
    EXPECT_EQ(t.inertia_union_unit_density, u.inertia_union_unit_density);
    for (std::size_t i = 0; i < t.spheres.size(); ++i) {
      const SubSphere& s = t.spheres[i];
      EXPECT_EQ(s.offset, u.spheres[i].offset);
      EXPECT_EQ(s.offset.z(), 0.0);  // the a-b plane (the medial plane)
      EXPECT_NE(s.offset.x(), 0.0);  // no station at the centre
      // every sphere has its mirror images in x and in y, bit for bit
      for (const Vec3& m :
           {Vec3(-s.offset.x(), s.offset.y(), 0), Vec3(s.offset.x(), -s.offset.y(), 0)}) {
        bool found = false;
        for (const SubSphere& o : t.spheres) found |= o.offset == m && o.radius == s.radius;
        EXPECT_TRUE(found) << "k = " << k << " sphere " << i;
      }
    }
    // the tips: one sphere each, on the axis, reaching a exactly
    EXPECT_EQ(t.spheres.front().offset.y(), 0.0);
    EXPECT_EQ(t.spheres.back().offset.y(), 0.0);
    const Vec3 ext = union_extent(t);
    EXPECT_NEAR(ext.x(), kRice.x(), 1e-12) << "k = " << k;
    EXPECT_NEAR(t.bounding_radius, kRice.x(), 1e-12) << "k = " << k;
    // b and c: never exceeded, approached as the central stations close in
    EXPECT_LE(ext.z(), kRice.z()) << "k = " << k;
    EXPECT_LE(ext.y(), kRice.y() + 1e-9) << "k = " << k;
    EXPECT_GT(ext.z(), prev_c) << "k = " << k;
    EXPECT_GT(ext.y(), prev_b) << "k = " << k;
    prev_b = ext.y(), prev_c = ext.z();
    EXPECT_GT(ext.z(), 0.95 * kRice.z()) << "k = " << k;  // k = 6: -4.4 %
    EXPECT_GT(ext.y(), 0.95 * kRice.y()) << "k = " << k;
    if (k >= 18) {
      EXPECT_GT(ext.z(), 0.99 * kRice.z()) << "k = " << k;
      EXPECT_GT(ext.y(), 0.99 * kRice.y()) << "k = " << k;
    }
  }
  // The rows follow the sorted axes whichever slots they are in.
  const ClumpTemplate a = fill_ellipsoid(kRice, 18, ClumpMethod::triaxial);
  const ClumpTemplate c = fill_ellipsoid(Vec3(1.35, 2.85, 1.55), 18, ClumpMethod::triaxial);
  for (std::size_t i = 0; i < 18; ++i) {
    EXPECT_NEAR(c.spheres[i].offset.y(), a.spheres[i].offset.x(), 1e-15);
    EXPECT_NEAR(c.spheres[i].offset.z(), a.spheres[i].offset.y(), 1e-15);
    EXPECT_EQ(c.spheres[i].offset.x(), 0.0);
    EXPECT_DOUBLE_EQ(c.spheres[i].radius, a.spheres[i].radius);
  }
}

// Every sphere is tangent to (inside) the ellipsoid's outline in the a-b
// plane: the in-plane distance from its centre to the ellipse equals r.
TEST(ClumpFillTriaxial, SpheresTouchTheOutlineInTheABPlane) {
  const ClumpTemplate t = fill_ellipsoid(kRice, 22, ClumpMethod::triaxial);
  for (const SubSphere& s : t.spheres) {
    double dmin = 1e300;
    for (int i = 0; i < 200000; ++i) {
      const double th = 2 * kPi * i / 200000;
      dmin = std::min(dmin, std::hypot(kRice.x() * std::cos(th) - s.offset.x(),
                                       kRice.y() * std::sin(th) - s.offset.y()));
    }
    EXPECT_NEAR(dmin, s.radius, 2e-6) << s.offset.transpose();
  }
}

// The rice table for docs/shapes.md, next to the chain's at neighbouring k.
TEST(ClumpFillTriaxial, RiceTable) {
  const double Ve = ellipsoid_volume(kRice);
  const Vec3 Ie = ellipsoid_principal_inertia(Ve, kRice);
  std::printf(
      "[measured] triaxial fill, rice 2.85x1.55x1.35 mm\n"
      "[measured]  k | V_union err %% | I1 err %% | I2 err %% | I3 err %% | max gap mm | max "
      "protrusion mm | a, b, c extents mm | sum of sphere volumes err %%\n");
  double prev_ev = -1e300, prev_gap = 1e300;
  for (int k : {6, 10, 14, 18, 22, 30, 38, 50}) {
    const ClumpTemplate t = fill_ellipsoid(kRice, k, ClumpMethod::triaxial);
    const double ev = 100.0 * (t.volume_union / Ve - 1.0);
    const Vec3 ei = 100.0 * (t.inertia_union_unit_density.cwiseQuotient(Ie) - Vec3::Ones());
    const double gap = max_gap(t), prot = max_protrusion(t);
    const Vec3 ext = union_extent(t);
    double sum = 0.0;
    for (const SubSphere& s : t.spheres) sum += 4.0 / 3.0 * kPi * std::pow(s.radius, 3);
    std::printf(
        "[measured] %2d | %13.2f | %8.2f | %8.2f | %8.2f | %10.4f | %17.4f | %.4f %.4f %.4f | "
        "%9.1f\n",
        k, ev, ei.x(), ei.y(), ei.z(), gap, prot, ext.x(), ext.y(), ext.z(),
        100.0 * (sum / Ve - 1.0));
    // The union grows towards the swept stadium (+3.2 % at k = 50: it
    // bulges out at oblique angles) and the gap closes.
    EXPECT_GT(ev, prev_ev) << "k = " << k;
    EXPECT_LT(gap, prev_gap) << "k = " << k;
    EXPECT_LT(ev, 3.5) << "k = " << k;
    prev_ev = ev;
    prev_gap = gap;
    // the stadium bulge is the only protrusion, half the chain's 0.096 mm
    EXPECT_LT(prot, 0.05) << "k = " << k;
    if (k >= 18) {
      EXPECT_LT(gap, 0.08) << "k = " << k;  // chain: >= 0.104 mm at any k
      EXPECT_LT(std::abs(ev), 3.5) << "k = " << k;
      EXPECT_LT(ei.cwiseAbs().maxCoeff(), 7.0) << "k = " << k;
    }
  }
}

// Lying on c, the double row has a resting position: rolled by phi about the
// long axis or pitched about the middle axis, the centre must rise (the
// chain's round cross-section keeps it at beta when rolled). Pure geometry:
// the height of the centre above the lowest point of the union.
TEST(ClumpFillTriaxial, RestingOnTheSmallestAxisIsAMinimum) {
  auto height = [](const ClumpTemplate& t, const Vec3& axis, double phi) {
    const Mat3 R = Eigen::AngleAxisd(phi, axis).toRotationMatrix();
    double h = 0;
    for (const SubSphere& s : t.spheres) h = std::max(h, s.radius - (R * s.offset).z());
    return h;
  };
  for (int k : {10, 14, 18, 22, 30}) {
    const ClumpTemplate t = fill_ellipsoid(kRice, k, ClumpMethod::triaxial);
    const ClumpTemplate ch = fill_ellipsoid(kRice, k + 1);
    const double h0 = height(t, Vec3::UnitX(), 0.0);
    double y_min = 1e300, x_min = 1e300;  // the supporting rows' offsets
    for (const SubSphere& s : t.spheres)
      if (s.radius - h0 > -1e-12) {
        y_min = std::min(y_min, std::abs(s.offset.y()));
        x_min = std::min(x_min, std::abs(s.offset.x()));
      }
    EXPECT_GT(y_min, 0.15) << "k = " << k;  // mm: four supports, not one
    EXPECT_GT(x_min, 0.0) << "k = " << k;
    for (double phi : {-0.3, -0.1, -0.02, 0.02, 0.1, 0.3}) {
      // a kink: the centre rises at least like y_min |sin phi| (roll) and
      // x_min |sin phi| (pitch), until other spheres take over (higher still)
      EXPECT_GE(height(t, Vec3::UnitX(), phi), h0 + y_min * std::abs(std::sin(phi)) - 1e-12)
          << "k = " << k << " phi = " << phi;
      EXPECT_GE(height(t, Vec3::UnitY(), phi), h0 + x_min * std::abs(std::sin(phi)) - 1e-12)
          << "k = " << k << " phi = " << phi;
      EXPECT_NEAR(height(ch, Vec3::UnitX(), phi), height(ch, Vec3::UnitX(), 0.0), 1e-12);
    }
  }
  const ClumpTemplate t = fill_ellipsoid(kRice, 18, ClumpMethod::triaxial);
  std::printf(
      "[measured] triaxial k=18 on c: h(0) %.4f mm; rolled 0.1, 0.3 rad: %.4f, %.4f; pitched "
      "0.1, 0.3 rad: %.4f, %.4f mm\n",
      height(t, Vec3::UnitX(), 0), height(t, Vec3::UnitX(), 0.1), height(t, Vec3::UnitX(), 0.3),
      height(t, Vec3::UnitY(), 0.1), height(t, Vec3::UnitY(), 0.3));
}

TEST(ClumpFillTriaxial, RejectsWhatItCannotHonour) {
  for (int k : {-2, 0, 1, 2, 3, 4, 5, 8, 9, 16, 51, 54, 100}) {
    try {
      (void)fill_ellipsoid(kRice, k, ClumpMethod::triaxial);
      ADD_FAILURE() << "k = " << k << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("4 m + 2"), std::string::npos) << msg;
      EXPECT_NE(msg.find("k = " + std::to_string(k)), std::string::npos) << msg;
    }
  }
  EXPECT_NO_THROW((void)fill_ellipsoid(kRice, 50, ClumpMethod::triaxial));
  // a spheroid: the rows would coincide
  EXPECT_THROW((void)fill_ellipsoid(Vec3(2.85, 1.4, 1.4), 10, ClumpMethod::triaxial),
               std::invalid_argument);
  EXPECT_THROW((void)fill_ellipsoid(Vec3(2.85, NAN, 1.35), 10, ClumpMethod::triaxial),
               std::invalid_argument);
  EXPECT_STREQ(to_string(ClumpMethod::triaxial), "triaxial");
  EXPECT_STREQ(to_string(ClumpMethod::chain), "chain");
}

TEST(ClumpFitProblem, RefusesCoincidentDisconnectedAndUnfilledClumps) {
  // Every clump the rice table above lists fits, down to k = 1 (50.7 % of the
  // volume, just above kMinClumpVolumeFill); the three ways a fill can fail
  // the ellipsoid are named.
  for (int k : {1, 3, 5, 9, 15, 21, 31, 51})
    EXPECT_EQ(clump_fit_problem(fill_ellipsoid(kRice, k)), "") << "chain k = " << k;
  for (int k : {6, 10, 18, 50})
    EXPECT_EQ(clump_fit_problem(fill_ellipsoid(kRice, k, ClumpMethod::triaxial)), "")
        << "triaxial k = " << k;
  // Equal semi-axes: a chain of 5 is 5 spheres in one place.
  EXPECT_EQ(clump_fit_problem(fill_ellipsoid(Vec3(1.5, 1.5, 1.5), 1)), "");
  const std::string same = clump_fit_problem(fill_ellipsoid(Vec3(1.5, 1.5, 1.5), 5));
  EXPECT_NE(same.find("5 of the 5 sub-spheres coincide"), std::string::npos) << same;
  EXPECT_NE(same.find("count 5 times"), std::string::npos) << same;
  // 3:1:1 with 3 spheres: tips r = 1/3 at +-8/3 from the centre sphere r = 1.
  const std::string apart = clump_fit_problem(fill_ellipsoid(Vec3(3, 1, 1), 3));
  EXPECT_NE(apart.find("fall apart into 3 pieces"), std::string::npos) << apart;
  // A 10:1:1 needle as one sphere (radius 1): 10 % of the volume (9.9 % by
  // the Monte-Carlo count); as a chain of 51 it fits, its tip spheres just
  // touching their neighbours (analytically).
  const std::string empty = clump_fit_problem(fill_ellipsoid(Vec3(10, 1, 1), 1));
  EXPECT_NE(empty.find("1 sub-sphere fills only 9.9 % of the ellipsoid's volume"),
            std::string::npos)
      << empty;
  EXPECT_EQ(clump_fit_problem(fill_ellipsoid(Vec3(10, 1, 1), 51)), "");
  EXPECT_NE(clump_fit_problem(fill_ellipsoid(Vec3(10, 1, 1), 49)).find("fall apart"),
            std::string::npos);
  // A flat triaxial body: the two rows of the double row never touch.
  const std::string rows =
      clump_fit_problem(fill_ellipsoid(Vec3(3, 2, 0.5), 18, ClumpMethod::triaxial));
  EXPECT_NE(rows.find("fall apart"), std::string::npos) << rows;
}

}  // namespace
}  // namespace seeddem
