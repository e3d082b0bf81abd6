#pragma once
// The sphere-sphere pair contact of the force loop, shared by the sphere
// loop and the mixed loop of ellipsoid scenes (always inlined: it is the
// innermost code of the step).
//
// The loop works on a SpherePairView: the raw array pointers, copied into
// locals once per loop. Through the vectors themselves the compiler had to
// reload every data pointer after each store of a `touching` flag (a char
// store may alias anything), and kept the contact counter and the
// dissipation sum in memory; with the view they stay in registers. The
// arithmetic is the same, operation for operation.
#include <cmath>
#include <cstddef>

#include "contact/hertz_mindlin.hpp"
#include "core/material.hpp"
#include "core/particles.hpp"
#include "neighbor/neighbor_list.hpp"

namespace seeddem {

struct SpherePairView {
  std::size_t nlocal;
  const int* first;
  const int* second;
  Vec3* xi;
  Vec3* roll;
  char* touching;
  const double* r_eff;
  const double* m_eff;
  const Vec3* x;
  const Vec3* v;
  const Vec3* omega;
  const double* radius;
  const double* mass;
  const int* material;
  Vec3* f;
  Vec3* torque;
  Vec3* record = nullptr;  // per pair: the force on first (contact output only)

  SpherePairView(Particles& p, NeighborList& pairs)
      : nlocal(p.n_local),
        first(pairs.first.data()),
        second(pairs.second.data()),
        xi(pairs.xi.data()),
        roll(pairs.roll.data()),
        touching(pairs.touching.data()),
        r_eff(pairs.r_eff.data()),
        m_eff(pairs.m_eff.data()),
        x(p.x.data()),
        v(p.v.data()),
        omega(p.omega.data()),
        radius(p.radius.data()),
        mass(p.mass.data()),
        material(p.material.data()),
        f(p.f.data()),
        torque(p.torque.data()) {}
};

// kRolling false: the scene has no rolling resistance (RollingModel::none),
// so the kernel's rolling branch and the zero rolling torque it would add
// are compiled out. Adding that +0 never changes a torque (the sums start
// at +0 and so can never be -0), so both forms give the same bits.
template <bool kRolling>
[[gnu::always_inline]] inline void sphere_pair_force(const SpherePairView& p, std::size_t k,
                                                     const MaterialTable& mats, double dt,
                                                     RollingModel rolling, long long& started,
                                                     ContactPower& power) {
  // The list holds each pair oriented low gid -> high gid, so both ranks
  // of an owned-ghost pair compute the same numbers and the spring has
  // one sign convention.
  const int a = p.first[k], b = p.second[k];
  const Vec3 d = p.x[a] - p.x[b];
  const double rsum = p.radius[a] + p.radius[b];
  const double dist2 = d.squaredNorm();
  if (dist2 >= rsum * rsum) {
    if (p.touching[k]) {  // the contact just ended: forget its spring
      p.touching[k] = 0;
      p.xi[k].setZero();
      if constexpr (kRolling) p.roll[k].setZero();
    }
    return;
  }
  started += p.touching[k] == 0;
  p.touching[k] = 1;
  const double dist = std::sqrt(dist2);
  ContactGeometry g;
  g.normal = d / dist;
  g.overlap = rsum - dist;
  g.r_eff = p.r_eff[k];  // = radius[a] radius[b] / rsum, from the list build
  g.m_eff = p.m_eff[k];  // = mass[a] mass[b] / (mass[a] + mass[b])
  const double arm_a = p.radius[a] - 0.5 * g.overlap, arm_b = p.radius[b] - 0.5 * g.overlap;
  g.v_contact = p.v[a] - p.v[b] - (arm_a * p.omega[a] + arm_b * p.omega[b]).cross(g.normal);
  if constexpr (kRolling) {
    g.omega_a = p.omega[a];
    g.omega_b = p.omega[b];
    g.arm_a = arm_a;  // EDEM's lever: the contact point's distance from the centre
    g.arm_b = arm_b;
    g.mass_a = p.mass[a];
    g.mass_b = p.mass[b];
  }
  const PairCoefficients& c = mats.coeff(p.material[a], p.material[b]);
  const ContactResult r = hertz_mindlin(c, g, dt, p.xi[k], kRolling ? rolling : RollingModel::none,
                                        kRolling ? p.roll + k : nullptr);
  const Vec3 nt = g.normal.cross(r.tangential);  // n x F_t
  if (p.record) p.record[k] = r.force;  // null except on recorded steps
  if (static_cast<std::size_t>(a) < p.nlocal) {
    power.add(r);  // a: the lower gid, so an owned-ghost pair counts once
    p.f[a] += r.force;
    if constexpr (kRolling)
      p.torque[a] += -arm_a * nt + r.rolling_torque;
    else
      p.torque[a] += -arm_a * nt;
  }
  if (static_cast<std::size_t>(b) < p.nlocal) {
    p.f[b] -= r.force;
    if constexpr (kRolling)
      p.torque[b] += -arm_b * nt + r.rolling_torque_b;
    else
      p.torque[b] += -arm_b * nt;
  }
}

// The sphere loop over pairs [k0, k1).
template <bool kRolling>
void sphere_pair_loop(Particles& particles, NeighborList& pairs, std::size_t k0, std::size_t k1,
                      const MaterialTable& mats, double dt, RollingModel rolling,
                      long long& started, ContactPower& power, Vec3* record = nullptr) {
  SpherePairView view(particles, pairs);
  view.record = record;
  long long s = started;
  ContactPower sum = power;
  for (std::size_t k = k0; k < k1; ++k)
    sphere_pair_force<kRolling>(view, k, mats, dt, rolling, s, sum);
  started = s;
  power = sum;
}

}  // namespace seeddem
