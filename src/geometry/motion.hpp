#pragma once
// Rigid motion of a wall: its pose (rotation R and translation c, so that a
// body-frame point p sits at R p + c in the world) and its velocity field.
#include <vector>

#include "core/vec.hpp"

namespace seeddem {

struct Pose {
  Mat3 R = Mat3::Identity();
  Vec3 c = Vec3::Zero();
  Vec3 ref = Vec3::Zero();    // a world point moving with the wall ...
  Vec3 v_ref = Vec3::Zero();  // ... its velocity
  Vec3 omega = Vec3::Zero();  // angular velocity (world frame)
  Vec3 to_world(const Vec3& p) const { return R * p + c; }
  Vec3 to_body(const Vec3& x) const { return R.transpose() * (x - c); }
  Vec3 velocity_at(const Vec3& x) const { return v_ref + omega.cross(x - ref); }
};

// Prescribed motion: an optional sinusoidal, constant-velocity or tabulated
// translation and an optional constant rotation about a fixed axis, each
// starting at its own time. Body frame == world frame at t = 0.
struct MotionLaw {
  enum class Translation { none, sine, linear, table } translation = Translation::none;
  Vec3 direction = Vec3::UnitZ();  // unit vector (sine)
  double amplitude = 0.0;          // m (sine): d(t) = A sin(2 pi f (t - t0) + phase) n
  double frequency = 0.0;          // Hz
  double phase = 0.0;              // rad
  Vec3 velocity = Vec3::Zero();    // m/s (linear)
  double translation_start = 0.0;  // s
  // Tabulated (table): displacement table_d[i] from the input position at
  // time table_t[i] (strictly increasing), linear in between (the velocity
  // is the segment's slope); before the first time the first row's
  // displacement, after the last the last row's, both at rest.
  std::vector<double> table_t;
  std::vector<Vec3> table_d;

  bool rotates = false;
  Vec3 axis = Vec3::UnitZ();  // unit
  Vec3 center = Vec3::Zero();
  double angular_velocity = 0.0;  // rad/s
  double rotation_start = 0.0;    // s

  bool is_static() const { return translation == Translation::none && !rotates; }
  Pose pose(double t) const;
};

}  // namespace seeddem
