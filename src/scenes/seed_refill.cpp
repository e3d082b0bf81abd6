#include "scenes/seed_refill.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace seeddem {

RefillSites refill_sites(double x_min, double x_max, double box_top, double y_centre, double r_seed,
                         double spacing, int count) {
  // 4 mm from the x_min wall: a seed group spans ~ +-2 mm around its site.
  constexpr double kInset = 4e-3;
  RefillSites s;
  for (int k = 0; k < count; ++k) {
    const double x = x_min + kInset + spacing * k;
    if (x > x_max - kInset) break;
    s.release.emplace_back(x, y_centre - r_seed, box_top + 4e-3);
    s.spill.emplace_back(x, y_centre, box_top + 8e-3);
  }
  if (s.release.empty())
    throw std::invalid_argument("the seed box is too narrow for a refill site");
  return s;
}

long long crossing_index(double angle, int holes, int hole) {
  // Hole h crosses on revolution n when its angle (minus the cut-off) passes
  // 2 pi n; hole h - 1 follows a pitch later, and hole 0 is followed by hole
  // holes - 1 on the next revolution: n holes - h counts them in order.
  const long long n = static_cast<long long>(std::floor(angle / (2.0 * std::numbers::pi)));
  return n * holes - hole;
}

bool sphere_free(const Particles& p, const Vec3& x, double r, std::size_t skip, double margin) {
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == skip) continue;
    const double need = r + p.radius[j] + margin;
    if ((p.x[j] - x).squaredNorm() < need * need) return false;
  }
  return true;
}

}  // namespace seeddem
