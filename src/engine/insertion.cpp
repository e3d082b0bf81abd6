#include "engine/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace seeddem {

namespace {
double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// Rejection sampling of the truncated normal. insertion_refusal() keeps the
// acceptance >= kMinAcceptance, so 10^7 rejections in a row (p < 1e-400)
// mean a bug, not bad luck.
constexpr double kMinAcceptance = 1e-3;
}  // namespace

double draw_radius(const InsertionSpec& s, std::mt19937_64& rng) {
  if (!s.table_radius.empty()) {
    // Number probabilities of the table: w_i / r_i^3, normalised.
    double total = 0;
    for (std::size_t i = 0; i < s.table_radius.size(); ++i)
      total += s.table_mass_fraction[i] / std::pow(s.table_radius[i], 3);
    const double u = std::uniform_real_distribution<double>(0.0, total)(rng);
    double c = 0;
    for (std::size_t i = 0; i < s.table_radius.size(); ++i) {
      c += s.table_mass_fraction[i] / std::pow(s.table_radius[i], 3);
      if (u < c) return s.table_radius[i];
    }
    return s.table_radius.back();
  }
  if (s.radius_std <= 0) return s.radius_mean;
  std::normal_distribution<double> nd(s.radius_mean, s.radius_std);
  for (long tries = 0; tries < 10000000; ++tries) {
    const double r = nd(rng);
    if (r >= s.radius_min && r <= s.radius_max) return r;
  }
  throw std::runtime_error("no radius drawn inside [min, max] in 10^7 tries");
}

namespace {

// Random sequential addition of equal spheres jams at a volume fraction of
// about 0.384 (Feder 1980; Torquato et al. 2006); near it the attempts grow
// without bound.
constexpr double kRsaJamming = 0.38;
// Above this many sites a lattice layer is sampled without listing it (a
// 10-particle lattice in a 2 km region listed 2 TB of sites).
constexpr long long kMaxListedSites = 1LL << 24;

double max_radius(const InsertionSpec& s) {
  return s.radius_std > 0 ? s.radius_max : s.radius_mean;
}

// The number mean of r^3 of a table (a particle's mean volume / (4/3 pi)):
// with sum w_i = 1, E[r^3] = 1 / sum (w_i / r_i^3).
double mean_r3(const InsertionSpec& s) {
  double inv = 0;
  for (std::size_t i = 0; i < s.table_radius.size(); ++i)
    inv += s.table_mass_fraction[i] / std::pow(s.table_radius[i], 3);
  return 1.0 / inv;
}

bool enough(const InsertionSpec& s, long long n, double mass) {
  return s.count > 0 ? n >= s.count : mass >= s.total_mass;
}
}  // namespace

double radius_acceptance(const InsertionSpec& s) {
  if (s.radius_std <= 0 || !s.table_radius.empty()) return 1.0;
  const auto cdf = [&](double x) {
    return 0.5 * std::erfc(-(x - s.radius_mean) / (s.radius_std * std::numbers::sqrt2));
  };
  return cdf(s.radius_max) - cdf(s.radius_min);
}

std::string insertion_refusal(const InsertionSpec& s) {
  std::ostringstream o;
  o.precision(3);
  const double acc = radius_acceptance(s);
  if (!(acc >= kMinAcceptance)) {
    o << "radius: only " << acc * 100 << " % of the normal distribution (mean " << s.radius_mean
      << " m, std " << s.radius_std << " m) lies in [min, max] = [" << s.radius_min << ", "
      << s.radius_max << "] m (at least " << kMinAcceptance * 100
      << " % is needed); reduce std or widen [min, max]";
    return o.str();
  }
  const double rmax = max_radius(s);
  const Vec3 span = s.hi - s.lo - Vec3::Constant(2 * rmax);
  if ((span.array() < 0).any()) return "";  // insert_particles says so
  if (s.method == InsertionSpec::Method::lattice) {
    const double a = s.spacing > 0 ? s.spacing : 2.2 * rmax;
    double sites = 1;
    for (int d = 0; d < 3; ++d) sites *= std::floor(span[d] / a) + 1;
    if (!(sites < 1e18)) {
      o << "region: a lattice of " << sites << " sites (spacing " << a
        << " m); shrink the region to what the particles need";
      return o.str();
    }
  } else {
    const double v_mean = !s.table_radius.empty()
                              ? 4.0 / 3.0 * std::numbers::pi * mean_r3(s)
                              : 4.0 / 3.0 * std::numbers::pi *
                                    (s.radius_mean * s.radius_mean * s.radius_mean) *
                                    (1.0 + 3.0 * std::pow(s.radius_std / s.radius_mean, 2));
    const double v_region = (s.hi - s.lo).prod();
    const double fraction = static_cast<double>(estimate_count(s)) * v_mean / v_region;
    if (!(fraction <= kRsaJamming)) {
      o << "region: random insertion of about " << static_cast<double>(estimate_count(s))
        << " particles would fill " << fraction * 100 << " % of the region's volume; random "
        << "sequential addition packs at most about " << kRsaJamming * 100
        << " %: enlarge the region, insert fewer or use method: lattice";
      return o.str();
    }
  }
  return "";
}

long long estimate_count(const InsertionSpec& s) {
  if (s.count > 0) return s.count;
  const double m = !s.table_radius.empty()
                       ? s.density * 4.0 / 3.0 * std::numbers::pi * mean_r3(s)
                       : sphere_mass(s.radius_mean, s.density) *
                             (1.0 + 3.0 * std::pow(s.radius_std / s.radius_mean, 2));
  const double n = std::ceil(s.total_mass / m);
  return n < 4e18 ? static_cast<long long>(n) : 4'000'000'000'000'000'000LL;  // saturated
}

InsertionResult insert_particles(Particles& p, const InsertionSpec& s, std::int64_t first_gid) {
  std::mt19937_64 rng(s.seed);
  InsertionResult res;
  const double rmax = max_radius(s);
  const Vec3 lo = s.lo + Vec3::Constant(rmax), hi = s.hi - Vec3::Constant(rmax);
  if ((hi.array() < lo.array()).any())
    throw std::runtime_error("insertion region is smaller than one particle");
  if (const std::string why = insertion_refusal(s); !why.empty()) throw std::runtime_error(why);
  std::int64_t gid = first_gid;
  if (s.method == InsertionSpec::Method::lattice) {
    const double a = s.spacing > 0 ? s.spacing : 2.2 * rmax;
    std::array<long long, 3> n;
    for (int d = 0; d < 3; ++d) n[d] = static_cast<long long>(std::floor((hi[d] - lo[d]) / a)) + 1;
    res.capacity = n[0] * n[1] * n[2];
    const long long layer = n[0] * n[1];
    std::uniform_real_distribution<double> jit(-s.jitter, s.jitter);
    // Fill layer by layer from the bottom; the top layer takes random sites
    // so a partial layer is spread evenly.
    for (long long k = 0; k < n[2] && !enough(s, res.inserted, res.mass); ++k) {
      std::vector<long long> sites;
      if (layer <= kMaxListedSites) {
        sites.resize(layer);
        for (long long q = 0; q < layer; ++q) sites[q] = q;
        std::shuffle(sites.begin(), sites.end(), rng);
      } else {
        // A huge layer: distinct random sites without listing them (Floyd's
        // algorithm), as many as a count target still needs or as the
        // listed limit allows (a mass target of that many is refused by the
        // memory check before insertion).
        const long long want =
            std::min(kMaxListedSites, s.count > 0 ? s.count - res.inserted : kMaxListedSites);
        std::unordered_map<long long, char> taken;
        for (long long j = layer - want; j < layer; ++j) {
          const long long t = std::uniform_int_distribution<long long>(0, j)(rng);
          const long long pick = taken.count(t) ? j : t;
          taken.emplace(pick, 1);
          sites.push_back(pick);
        }
      }
      for (long long q : sites) {
        if (enough(s, res.inserted, res.mass)) break;
        const long long ix = q % n[0], iy = q / n[0];
        Vec3 x(lo.x() + ix * a, lo.y() + iy * a, lo.z() + k * a);
        if (s.jitter > 0) x += Vec3(jit(rng), jit(rng), jit(rng));
        const double r = draw_radius(s, rng);
        p.add_sphere(gid++, s.material, r, s.density, x, s.velocity);
        ++res.inserted;
        res.mass += sphere_mass(r, s.density);
      }
    }
  } else {
    // Random sequential addition with a hash grid for the overlap test.
    const double cell = 2.0 * rmax;
    auto key = [&](const Vec3& x) {
      const auto c = [&](int d) { return static_cast<long long>(std::floor(x[d] / cell)); };
      return (c(0) * 73856093LL) ^ (c(1) * 19349663LL) ^ (c(2) * 83492791LL);
    };
    std::unordered_multimap<long long, std::pair<Vec3, double>> grid;
    std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()),
        uz(lo.z(), hi.z());
    const long long target = estimate_count(s);
    const long long max_attempts = 200 * std::max<long long>(target, 100);
    res.capacity = max_attempts;
    long long attempts = 0;
    while (!enough(s, res.inserted, res.mass) && attempts < max_attempts) {
      ++attempts;
      const Vec3 x(ux(rng), uy(rng), uz(rng));
      const double r = draw_radius(s, rng);
      bool free = true;
      for (int dx = -1; dx <= 1 && free; ++dx)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dz = -1; dz <= 1 && free; ++dz) {
            const Vec3 q = x + cell * Vec3(dx, dy, dz);
            auto range = grid.equal_range(key(q));
            for (auto it = range.first; it != range.second; ++it) {
              const double rs = r + it->second.second;
              if ((it->second.first - x).squaredNorm() < rs * rs) {
                free = false;
                break;
              }
            }
          }
      if (!free) continue;
      grid.emplace(key(x), std::make_pair(x, r));
      p.add_sphere(gid++, s.material, r, s.density, x, s.velocity);
      ++res.inserted;
      res.mass += sphere_mass(r, s.density);
    }
  }
  if (!enough(s, res.inserted, res.mass)) {
    std::ostringstream o;
    o << "the insertion region holds only " << res.inserted << " particles (" << res.mass
      << " kg) of the "
      << (s.count > 0 ? std::to_string(s.count) + " asked"
                      : std::to_string(s.total_mass) + " kg asked")
      << "; enlarge the region or reduce the spacing";
    throw std::runtime_error(o.str());
  }
  return res;
}

}  // namespace seeddem
