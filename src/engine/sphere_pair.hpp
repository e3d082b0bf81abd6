#pragma once
// The sphere-sphere pair contact of the force loop, shared by the sphere
// loop and the mixed loop of ellipsoid scenes (always inlined: it is the
// innermost code of the step).
#include <cmath>
#include <cstddef>

#include "contact/hertz_mindlin.hpp"
#include "core/material.hpp"
#include "core/particles.hpp"
#include "neighbor/neighbor_list.hpp"

namespace seeddem {

[[gnu::always_inline]] inline void sphere_pair_force(Particles& p, NeighborList& pairs,
                                                     std::size_t k, const MaterialTable& mats,
                                                     double dt, RollingModel rolling,
                                                     long long& started, double& dissipation) {
  const std::size_t nlocal = p.n_local;
  // The list holds each pair oriented low gid -> high gid, so both ranks
  // of an owned-ghost pair compute the same numbers and the spring has
  // one sign convention.
  const int a = pairs.first[k], b = pairs.second[k];
  const Vec3 d = p.x[a] - p.x[b];
  const double rsum = p.radius[a] + p.radius[b];
  const double dist2 = d.squaredNorm();
  if (dist2 >= rsum * rsum) {
    if (pairs.touching[k]) {  // the contact just ended: forget its spring
      pairs.touching[k] = 0;
      pairs.xi[k].setZero();
    }
    return;
  }
  started += pairs.touching[k] == 0;
  pairs.touching[k] = 1;
  const double dist = std::sqrt(dist2);
  ContactGeometry g;
  g.normal = d / dist;
  g.overlap = rsum - dist;
  g.r_eff = p.radius[a] * p.radius[b] / rsum;
  g.m_eff = p.mass[a] * p.mass[b] / (p.mass[a] + p.mass[b]);
  const double arm_a = p.radius[a] - 0.5 * g.overlap, arm_b = p.radius[b] - 0.5 * g.overlap;
  g.v_contact = p.v[a] - p.v[b] - (arm_a * p.omega[a] + arm_b * p.omega[b]).cross(g.normal);
  g.omega_rel = p.omega[a] - p.omega[b];
  g.arm_a = g.r_eff;
  const PairCoefficients& c = mats.coeff(p.material[a], p.material[b]);
  const ContactResult r = hertz_mindlin(c, g, dt, pairs.xi[k], rolling);
  const Vec3 nt = g.normal.cross(r.tangential);  // n x F_t
  if (static_cast<std::size_t>(a) < nlocal) {
    dissipation += r.dissipation;  // a: the lower gid, so an owned-ghost pair counts once
    p.f[a] += r.force;
    p.torque[a] += -arm_a * nt + r.rolling_torque;
  }
  if (static_cast<std::size_t>(b) < nlocal) {
    p.f[b] -= r.force;
    p.torque[b] += -arm_b * nt - r.rolling_torque;
  }
}

}  // namespace seeddem
