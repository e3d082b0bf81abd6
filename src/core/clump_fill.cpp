#include "core/clump_fill.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace seeddem {

namespace {

// splitmix64: a fixed, portable generator, so the Monte-Carlo figures are the
// same with every standard library (std:: distributions are not specified
// bit for bit).
struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

constexpr std::uint64_t kMonteCarloSeed = 0x5EEDDE3ull;
constexpr long kMonteCarloSamples = 1L << 20;

// Volume and principal second moments (density 1) of the union of spheres,
// sampled in the box [-h, h]. The chain is symmetric about the centre and lies
// on a body axis, so the body axes are principal and the centroid is 0.
void union_mass_properties(const std::vector<SubSphere>& spheres, const Vec3& h, double& volume,
                           Vec3& inertia) {
  SplitMix64 rng{kMonteCarloSeed};
  long inside = 0;
  Vec3 second(0, 0, 0);  // sum of x^2, y^2, z^2 over the points inside
  for (long n = 0; n < kMonteCarloSamples; ++n) {
    const Vec3 p((2.0 * rng.uniform() - 1.0) * h.x(), (2.0 * rng.uniform() - 1.0) * h.y(),
                 (2.0 * rng.uniform() - 1.0) * h.z());
    for (const SubSphere& s : spheres) {
      if ((p - s.offset).squaredNorm() <= s.radius * s.radius) {
        ++inside;
        second += p.cwiseProduct(p);
        break;
      }
    }
  }
  const double w = 8.0 * h.x() * h.y() * h.z() / static_cast<double>(kMonteCarloSamples);
  volume = w * static_cast<double>(inside);
  second *= w;
  inertia = Vec3(second.y() + second.z(), second.x() + second.z(), second.x() + second.y());
}

// Distance from a point (px, py) inside the ellipse x^2/A^2 + y^2/B^2 = 1
// to its outline: the minimum over theta of |(A cos t, B sin t) - p| by a
// fixed sampling of the first quadrant (p is taken to |p|; the nearest
// point of an interior point of the first quadrant lies there) refined by
// Newton on the stationarity condition. Deterministic.
double distance_inside_ellipse(double A, double B, double px, double py) {
  px = std::abs(px);
  py = std::abs(py);
  auto d2 = [&](double t) {
    const double dx = A * std::cos(t) - px, dy = B * std::sin(t) - py;
    return dx * dx + dy * dy;
  };
  constexpr int kSamples = 512;
  const double half_pi = 2.0 * std::atan(1.0);
  double best_t = 0.0, best = d2(0.0);
  for (int i = 1; i <= kSamples; ++i) {
    const double t = half_pi * i / kSamples;
    const double v = d2(t);
    if (v < best) best = v, best_t = t;
  }
  // Newton on f(t) = d/dt d2 / 2 = (B^2 - A^2) sin t cos t + A px sin t - B py cos t.
  double t = best_t;
  for (int it = 0; it < 20; ++it) {
    const double s = std::sin(t), c = std::cos(t);
    const double f = (B * B - A * A) * s * c + A * px * s - B * py * c;
    const double fp = (B * B - A * A) * (c * c - s * s) + A * px * c + B * py * s;
    if (fp == 0.0) break;
    const double tn = std::clamp(t - f / fp, 0.0, half_pi);
    if (std::abs(tn - t) < 1e-15) break;
    t = tn;
  }
  return std::sqrt(std::min(best, d2(t)));
}

void check_axes(const Vec3& axes) {
  if (!(axes.allFinite() && axes.minCoeff() > 0.0))
    throw std::invalid_argument("fill_ellipsoid: the semi-axes must be positive and finite");
}

ClumpTemplate fill_triaxial(const Vec3& axes, int k) {
  if (k < 6 || k > kMaxClumpSpheres - 1 || k % 4 != 2)
    throw std::invalid_argument(
        "fill_ellipsoid: k = " + std::to_string(k) +
        " cannot be honoured: the triaxial (double-row) fill takes k = 4 m + 2 spheres (an even "
        "number of stations, none at the centre), 6 <= k <= " +
        std::to_string(kMaxClumpSpheres - 1) + " (6, 10, 14, 18, 22, 26, 30, ...)");
  // Sorted semi-axes a >= b >= c and their body axes (ties: lower index first).
  int ia = 0;
  for (int d = 1; d < 3; ++d)
    if (axes[d] > axes[ia]) ia = d;
  int ib = (ia + 1) % 3, ic = (ia + 2) % 3;
  if (axes[ic] > axes[ib] || (axes[ic] == axes[ib] && ic < ib)) std::swap(ib, ic);
  const double a = axes[ia], b = axes[ib], c = axes[ic];
  if (!(b - c > 1e-6 * a))
    throw std::invalid_argument(
        "fill_ellipsoid: the triaxial fill needs three distinct semi-axes (middle - smallest > "
        "1e-6 x largest); for a spheroid the two rows coincide: use the chain");
  const double focal2 = a * a - c * c;  // > 0 since a >= b > c
  const double x_end = focal2 / a;
  const int n = (k + 2) / 2;  // stations, an even number

  ClumpTemplate t;
  t.axes = axes;
  t.method = ClumpMethod::triaxial;
  t.spheres.reserve(static_cast<std::size_t>(k));
  for (int i = 0; i < n; ++i) {
    // -1 .. 1, exactly antisymmetric (integer numerator), so the fill is
    // mirror-symmetric bit for bit
    const double u = static_cast<double>(2 * i - (n - 1)) / (n - 1);
    const double x = u * x_end;
    const double r = c * std::sqrt(std::max(0.0, 1.0 - x * x / focal2));
    Vec3 offset = Vec3::Zero();
    offset[ia] = x;
    if (i == 0 || i == n - 1) {  // the tips: one sphere on the axis
      t.spheres.push_back({offset, r});
      continue;
    }
    // Largest y with the circle (x, y; r) inside the ellipse (a, b): the
    // inside distance decreases along y on [0, y_max] (y_max: the outline).
    double lo = 0.0, hi = b * std::sqrt(std::max(0.0, 1.0 - x * x / (a * a)));
    if (distance_inside_ellipse(a, b, x, 0.0) < r) hi = 0.0;  // cannot happen for a >= b > c
    for (int it = 0; it < 80 && hi > lo; ++it) {
      const double mid = 0.5 * (lo + hi);
      (distance_inside_ellipse(a, b, x, mid) >= r ? lo : hi) = mid;
    }
    for (double sign : {-1.0, 1.0}) {
      Vec3 o = offset;
      o[ib] = sign * lo;
      t.spheres.push_back({o, r});
    }
  }
  t.bounding_radius = 0.0;
  Vec3 ext = Vec3::Zero();
  for (const SubSphere& s : t.spheres) {
    t.bounding_radius = std::max(t.bounding_radius, s.offset.norm() + s.radius);
    ext = ext.cwiseMax(s.offset.cwiseAbs() + Vec3::Constant(s.radius));
  }
  // The union is mirror-symmetric in all three body planes (principal axes,
  // centroid 0); the box covers the union (it protrudes a little) and the
  // ellipsoid.
  union_mass_properties(t.spheres, axes.cwiseMax(ext), t.volume_union,
                        t.inertia_union_unit_density);
  return t;
}

}  // namespace

std::string clump_fit_problem(const ClumpTemplate& t) {
  const auto& sp = t.spheres;
  const std::size_t n = sp.size();
  const double tol = 1e-6 * t.bounding_radius;
  char buf[256];
  std::size_t most_at_one_place = 1;
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t same = 1;
    for (std::size_t j = i + 1; j < n; ++j)
      same += (sp[i].offset - sp[j].offset).norm() <= tol &&
              std::abs(sp[i].radius - sp[j].radius) <= tol;
    most_at_one_place = std::max(most_at_one_place, same);
  }
  if (most_at_one_place > 1) {
    std::snprintf(buf, sizeof buf,
                  "%zu of the %zu sub-spheres coincide (the %s fill of nearly equal semi-axes): a "
                  "contact with them would count %zu times",
                  most_at_one_place, n, to_string(t.method), most_at_one_place);
    return buf;
  }
  // Pieces of the union: sub-spheres joined when they overlap or touch
  // (union-find; the tip sphere of a 10:1:1 chain of 51 touches its
  // neighbour exactly, analytically).
  std::vector<std::size_t> root(n);
  for (std::size_t i = 0; i < n; ++i) root[i] = i;
  auto find = [&](std::size_t i) {
    while (root[i] != i) i = root[i] = root[root[i]];
    return i;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if ((sp[i].offset - sp[j].offset).norm() <= sp[i].radius + sp[j].radius + tol)
        root[find(i)] = find(j);
  std::size_t pieces = 0;
  for (std::size_t i = 0; i < n; ++i) pieces += find(i) == i;
  if (pieces > 1) {
    std::snprintf(buf, sizeof buf,
                  "the %zu sub-spheres fall apart into %zu pieces that do not touch: other bodies "
                  "would pass between them",
                  n, pieces);
    return buf;
  }
  const double volume = 4.0 / 3.0 * std::acos(-1.0) * t.axes.prod();
  const double fill = t.volume_union / volume;
  if (fill < kMinClumpVolumeFill) {
    std::snprintf(buf, sizeof buf,
                  "%s%zu sub-sphere%s fill%s only %.1f %% of the ellipsoid's volume (at least "
                  "%.0f %% needed)",
                  n == 1 ? "" : "the ", n, n == 1 ? "" : "s", n == 1 ? "s" : "", 100.0 * fill,
                  100.0 * kMinClumpVolumeFill);
    return buf;
  }
  return "";
}

const char* to_string(ClumpMethod method) {
  return method == ClumpMethod::triaxial ? "triaxial" : "chain";
}

ClumpTemplate fill_ellipsoid(const Vec3& axes, int k, ClumpMethod method) {
  check_axes(axes);
  if (method == ClumpMethod::triaxial) return fill_triaxial(axes, k);
  if (k < 1 || k > kMaxClumpSpheres || k % 2 == 0)
    throw std::invalid_argument(
        "fill_ellipsoid: k = " + std::to_string(k) +
        " cannot be honoured: the axial-chain fill takes an odd number of spheres, 1 <= k <= " +
        std::to_string(kMaxClumpSpheres) + " (e.g. 1, 3, 5, 9, 15, 21)");

  int m = 0;  // the longest semi-axis carries the chain
  for (int d = 1; d < 3; ++d)
    if (axes[d] > axes[m]) m = d;
  const double a = axes[m];
  const double beta = std::sqrt(axes[(m + 1) % 3] * axes[(m + 2) % 3]);
  const double focal2 = a * a - beta * beta;  // >= 0 since a >= beta
  const double x_end = focal2 / a;

  ClumpTemplate t;
  t.axes = axes;
  t.spheres.reserve(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    const double u = k == 1 ? 0.0 : 2.0 * i / (k - 1) - 1.0;  // -1 .. 1
    const double x = u * x_end;
    // Inscribed radius at x; at |x| = x_end it is beta^2/a (tip curvature).
    const double r = focal2 > 0.0 ? beta * std::sqrt(std::max(0.0, 1.0 - x * x / focal2)) : beta;
    Vec3 offset = Vec3::Zero();
    offset[m] = x;
    t.spheres.push_back({offset, r});
  }
  t.bounding_radius = 0.0;
  for (const SubSphere& s : t.spheres)
    t.bounding_radius = std::max(t.bounding_radius, s.offset.norm() + s.radius);

  // Sampling box: covers both the union (a along m, beta across) and the
  // ellipsoid.
  Vec3 h = axes.cwiseMax(Vec3::Constant(beta));
  h[m] = a;
  union_mass_properties(t.spheres, h, t.volume_union, t.inertia_union_unit_density);
  return t;
}

}  // namespace seeddem
