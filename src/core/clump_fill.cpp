#include "core/clump_fill.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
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

}  // namespace

ClumpTemplate fill_ellipsoid(const Vec3& axes, int k) {
  if (!(axes.allFinite() && axes.minCoeff() > 0.0))
    throw std::invalid_argument("fill_ellipsoid: the semi-axes must be positive and finite");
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
