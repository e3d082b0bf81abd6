#include "analysis/force_to_sma.hpp"

#include <cmath>
#include <stdexcept>

namespace seeddem::analysis::tray {

double sma_from_normal_force(double force_n, double area_cm2, double gravity,
                             double bottom_tilt_rad) {
  if (!(area_cm2 > 0.0) || !(gravity > 0.0)) {
    throw std::invalid_argument("sma_from_normal_force: area and gravity must be positive");
  }
  // Mean normal force = column weight m g cos(theta); kappa = m / S, with
  // 1000 g/kg turning N / (m/s2) into g.
  return 1000.0 * force_n / (gravity * std::cos(bottom_tilt_rad) * area_cm2);
}

}  // namespace seeddem::analysis::tray
