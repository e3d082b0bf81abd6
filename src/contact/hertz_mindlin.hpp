#pragma once
// Hertz-Mindlin with damping, exactly paper 000 eq. (1)-(2) (the EDEM /
// LIGGGHTS "hertz tangential history" form):
//   S_n = 2 E* sqrt(R* delta_n),  S_t = 8 G* sqrt(R* delta_n)
//   F_n = 4/3 E* sqrt(R*) delta_n^(3/2) - 2 sqrt(5/6) beta sqrt(S_n m*) v_n
//   F_t = -S_t xi                      - 2 sqrt(5/6) beta sqrt(S_t m*) v_t
// with beta = ln e / sqrt(ln^2 e + pi^2), xi the tangential spring (history),
// |F_t| capped at mu |F_n| by rescaling xi (LAMMPS/LIGGGHTS convention).
// The damping force may make the total normal force tensile at the end of a
// contact (LIGGGHTS' default); that is what keeps the achieved restitution
// equal to the input (docs/contact.md).
//
// The kernel is a pure function of the contact geometry, so the unit tests
// call it directly (LAMMPS GRANULAR style).
#include <cmath>

#include "core/material.hpp"
#include "core/vec.hpp"

namespace seeddem {

enum class RollingModel { none, constant_directional_torque };

struct ContactGeometry {
  Vec3 normal;     // unit, from partner towards particle a
  double overlap;  // delta_n > 0
  double r_eff;    // R*
  double m_eff;    // m*
  Vec3 v_contact;  // velocity of a's contact point relative to the partner's
  Vec3 omega_rel;  // omega_a - omega_b (rolling resistance)
  double arm_a;    // distance from a's centre to the contact point
};

struct ContactResult {
  Vec3 force;           // on a (the partner gets -force)
  Vec3 tangential;      // tangential part of force
  Vec3 rolling_torque;  // extra torque on a from rolling resistance (b gets -)
  double normal_force;  // signed scalar normal force (> 0 repulsive)
  // Power dissipated by this contact (W, >= 0): normal and tangential
  // damping, Coulomb sliding (the whole tangential power while sliding) and
  // rolling friction. Summed over contacts and time: the energy ledger.
  double dissipation;
};

// Computes the contact force on particle a and advances the tangential
// spring `xi` by dt. Inline: it is the innermost call of the force loop.
[[gnu::always_inline]] inline ContactResult hertz_mindlin(
    const PairCoefficients& c, const ContactGeometry& g, double dt, Vec3& xi,
    RollingModel rolling = RollingModel::none) {
  ContactResult out;
  const Vec3& n = g.normal;
  const double sqrt_rd = std::sqrt(g.r_eff * g.overlap);
  const double S_n = 2.0 * c.E_star * sqrt_rd;  // paper 000 eq. (1)
  const double v_n = g.v_contact.dot(n);
  const double sqrt_snm = std::sqrt(S_n * g.m_eff);
  // 4/3 E* sqrt(R*) delta^(3/2) = (2/3) S_n delta
  const double damp_n = c.damping_factor * sqrt_snm * v_n;  // normal damping force (along -n)
  const double f_n = (2.0 / 3.0) * S_n * g.overlap - damp_n;
  out.normal_force = f_n;
  out.force = f_n * n;
  out.dissipation = damp_n * v_n;
  out.tangential.setZero();
  out.rolling_torque.setZero();

  if (c.friction > 0.0) {
    const Vec3 v_t = g.v_contact - v_n * n;
    // Keep the spring in the current tangent plane, with its length (the
    // contact frame rotates as the pair rolls; LIGGGHTS does the same).
    const double xi_n = xi.dot(n);
    if (xi_n != 0.0) {
      const double xi_len2 = xi.squaredNorm();
      xi -= xi_n * n;
      const double proj2 = xi.squaredNorm();
      if (proj2 > 0.0) xi *= std::sqrt(xi_len2 / proj2);
    }
    xi += v_t * dt;
    const double S_t = 8.0 * c.G_star * sqrt_rd;  // paper 000 eq. (2)
    // sqrt(S_t m*) = sqrt(S_n m*) sqrt(4 G*/E*): one square root saved.
    const double gamma_t = c.damping_factor * sqrt_snm * c.sqrt_st_over_sn;
    Vec3 f_t = -S_t * xi - gamma_t * v_t;
    const double f_t_max = c.friction * std::abs(f_n);
    const double f_t_len2 = f_t.squaredNorm();
    if (f_t_len2 > f_t_max * f_t_max) {
      // Sliding: scale F_t to the Coulomb limit and set xi consistent with it.
      f_t *= f_t_max / std::sqrt(f_t_len2);
      xi = -(f_t + gamma_t * v_t) / S_t;
      out.dissipation -= f_t.dot(v_t);
    } else {
      out.dissipation += gamma_t * v_t.squaredNorm();
    }
    out.tangential = f_t;
    out.force += f_t;
  }

  if (rolling == RollingModel::constant_directional_torque && c.rolling_friction > 0.0) {
    // EDEM's standard rolling friction (CDT): |T_r| = mu_r |F_n| R, opposing
    // the relative rotation.
    const double w = g.omega_rel.norm();
    if (w > 1e-12) {
      out.rolling_torque = -(c.rolling_friction * std::abs(f_n) * g.arm_a / w) * g.omega_rel;
      out.dissipation -= out.rolling_torque.dot(g.omega_rel);
    }
  }
  return out;
}

}  // namespace seeddem
