#include "geometry/motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace seeddem {

Pose MotionLaw::pose(double t) const {
  Pose p;
  Vec3 d = Vec3::Zero(), v = Vec3::Zero();
  if (translation == Translation::sine) {
    const double w = 2.0 * std::numbers::pi * frequency;
    const double tau = std::max(0.0, t - translation_start);
    d = amplitude * std::sin(w * tau + phase) * direction;
    if (t >= translation_start) v = amplitude * w * std::cos(w * tau + phase) * direction;
  } else if (translation == Translation::linear) {
    const double tau = std::max(0.0, t - translation_start);
    d = tau * velocity;
    if (t >= translation_start) v = velocity;
  } else if (translation == Translation::table) {
    if (t <= table_t.front()) {
      d = table_d.front();
    } else if (t >= table_t.back()) {
      d = table_d.back();
    } else {
      // The segment [t_i, t_i+1) holding t.
      const std::size_t i =
          static_cast<std::size_t>(std::upper_bound(table_t.begin(), table_t.end(), t) -
                                   table_t.begin()) -
          1;
      const double h = table_t[i + 1] - table_t[i];
      v = (table_d[i + 1] - table_d[i]) / h;
      d = table_d[i] + (t - table_t[i]) * v;
    }
  }
  if (rotates) {
    const double tau = std::max(0.0, t - rotation_start);
    p.R = Eigen::AngleAxisd(angular_velocity * tau, axis).toRotationMatrix();
    if (t >= rotation_start) p.omega = angular_velocity * axis;
  }
  // world = center + R (body - center) + d
  p.c = center - p.R * center + d;
  p.ref = center + d;
  p.v_ref = v;
  return p;
}

}  // namespace seeddem
