#include "core/rigid_body.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace seeddem {

double ellipsoid_volume(const Vec3& axes) {
  return 4.0 / 3.0 * std::numbers::pi * axes.x() * axes.y() * axes.z();
}

Vec3 ellipsoid_principal_inertia(double mass, const Vec3& axes) {
  const Vec3 s = axes.cwiseProduct(axes);
  return mass / 5.0 * Vec3(s.y() + s.z(), s.x() + s.z(), s.x() + s.y());
}

namespace {

// sin and cos of a DEM step's rotation angle. The half-angles of a step are
// small (|x| ~ omega dt / 2 ~ 1e-4-1e-3 rad in a vibrated bed), where a
// short Taylor series is exact to rounding and costs a fraction of libm's
// sincos (five calls per body and step): to x^5 / x^6 for |x| <= 1e-3 (the
// first omitted terms below 2e-22 relative), to x^9 / x^10 for |x| <= 0.1
// (below 1e-18); larger angles take libm.
inline void sin_cos(double x, double& s, double& c) {
  const double ax = std::abs(x);
  if (ax <= 1e-3) {  // omitted terms x^7/7!, x^8/8! < 2e-25: exact to rounding
    const double x2 = x * x;
    s = x + x * x2 * (-1.0 / 6 + x2 * (1.0 / 120));
    c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24 + x2 * (-1.0 / 720)));
    return;
  }
  if (ax > 0.1) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  constexpr double s3 = -1.0 / 6, s5 = 1.0 / 120, s7 = -1.0 / 5040, s9 = 1.0 / 362880;
  constexpr double c2 = -0.5, c4 = 1.0 / 24, c6 = -1.0 / 720, c8 = 1.0 / 40320,
                   c10 = -1.0 / 3628800;
  const double x2 = x * x;
  s = x + x * x2 * (s3 + x2 * (s5 + x2 * (s7 + x2 * s9)));
  c = 1.0 + x2 * (c2 + x2 * (c4 + x2 * (c6 + x2 * (c8 + x2 * c10))));
}

// One exact sub-flow of T_k = Lb_k^2 inv_I_k / 2 over h: the body turns by
// theta = h Lb_k inv_I_k about its own axis k, i.e. q <- q * (cos(theta/2),
// sin(theta/2) e_k), and the body components of the fixed world vector L turn
// by -theta about e_k (Lb_k itself is invariant, so theta is exact).
inline void axis_flow(int k, double h, const Vec3& inv_I, Quat& q, Vec3& Lb) {
  const double half = 0.5 * h * Lb[k] * inv_I[k];
  double c, s;
  sin_cos(half, s, c);
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  // q * p with p = (c, s e_k): (w c - s v_k, c v + w s e_k + s v x e_k), where
  // (v x e_k)_i = v_j and (v x e_k)_j = -v_i.
  const double w = q.w();
  const Vec3 v = q.vec();
  q.w() = w * c - s * v[k];
  q.vec()[k] = c * v[k] + w * s;
  q.vec()[i] = c * v[i] + s * v[j];
  q.vec()[j] = c * v[j] - s * v[i];
  // Lb <- R_k(theta)^T Lb with cos(theta) = c^2 - s^2, sin(theta) = 2 s c.
  const double C = c * c - s * s, S = 2.0 * s * c;
  const double li = Lb[i], lj = Lb[j];
  Lb[i] = C * li + S * lj;
  Lb[j] = -S * li + C * lj;
}

}  // namespace

void free_rotate(Quat& q, const Vec3& L_world, const Vec3& inv_I, double dt) {
  Vec3 Lb = q.conjugate() * L_world;  // body components of L
  const double h = 0.5 * dt;
  axis_flow(0, h, inv_I, q, Lb);
  axis_flow(1, h, inv_I, q, Lb);
  axis_flow(2, dt, inv_I, q, Lb);
  axis_flow(1, h, inv_I, q, Lb);
  axis_flow(0, h, inv_I, q, Lb);
  q.normalize();
}

namespace {
// Lane arrays of a batch: w, the vector part and the body momentum.
struct RotLanes {
  double w[kRotateBatch], v[3][kRotateBatch], lb[3][kRotateBatch], ii[3][kRotateBatch];
};

// v + 2 w (u x v) + 2 u x (u x v) for unit (w, u), lane by lane; sign = -1
// rotates by the conjugate.
inline void rotate_lanes(const RotLanes& r, double sign, const double (&in)[3][kRotateBatch],
                         double (&out)[3][kRotateBatch]) {
  for (int l = 0; l < kRotateBatch; ++l) {
    const double ux = sign * r.v[0][l], uy = sign * r.v[1][l], uz = sign * r.v[2][l];
    const double x = in[0][l], y = in[1][l], z = in[2][l], w = r.w[l];
    const double tx = 2.0 * (uy * z - uz * y), ty = 2.0 * (uz * x - ux * z),
                 tz = 2.0 * (ux * y - uy * x);
    out[0][l] = x + w * tx + (uy * tz - uz * ty);
    out[1][l] = y + w * ty + (uz * tx - ux * tz);
    out[2][l] = z + w * tz + (ux * ty - uy * tx);
  }
}

// axis_flow on every lane (|half-angle| <= 0.1: the degree-9/10 series).
template <int k>
inline void axis_flow_lanes(double h, RotLanes& r) {
  constexpr int i = (k + 1) % 3, j = (k + 2) % 3;
  constexpr double s3 = -1.0 / 6, s5 = 1.0 / 120, s7 = -1.0 / 5040, s9 = 1.0 / 362880;
  constexpr double c2 = -0.5, c4 = 1.0 / 24, c6 = -1.0 / 720, c8 = 1.0 / 40320,
                   c10 = -1.0 / 3628800;
  for (int l = 0; l < kRotateBatch; ++l) {
    const double x = 0.5 * h * r.lb[k][l] * r.ii[k][l], x2 = x * x;
    const double s = x + x * x2 * (s3 + x2 * (s5 + x2 * (s7 + x2 * s9)));
    const double c = 1.0 + x2 * (c2 + x2 * (c4 + x2 * (c6 + x2 * (c8 + x2 * c10))));
    const double w = r.w[l], vk = r.v[k][l], vi = r.v[i][l], vj = r.v[j][l];
    r.w[l] = w * c - s * vk;
    r.v[k][l] = c * vk + w * s;
    r.v[i][l] = c * vi + s * vj;
    r.v[j][l] = c * vj - s * vi;
    const double C = c * c - s * s, S = 2.0 * s * c;
    const double li = r.lb[i][l], lj = r.lb[j][l];
    r.lb[i][l] = C * li + S * lj;
    r.lb[j][l] = -S * li + C * lj;
  }
}
}  // namespace

namespace {
// A batch's lanes from its bodies (idle lanes: identity, no momentum), with
// L_world in L and its body components in r.lb.
void load_lanes(const Quat* const q[], const Vec3* const L_world[], const Vec3* const inv_I[],
                int count, RotLanes& r, double (&L)[3][kRotateBatch]) {
  for (int l = 0; l < kRotateBatch; ++l) {
    const bool on = l < count;
    r.w[l] = on ? q[l]->w() : 1.0;
    for (int d = 0; d < 3; ++d) {
      r.v[d][l] = on ? q[l]->vec()[d] : 0.0;
      L[d][l] = on ? (*L_world[l])[d] : 0.0;
      r.ii[d][l] = on ? (*inv_I[l])[d] : 0.0;
    }
  }
  rotate_lanes(r, -1.0, L, r.lb);
}

// omega = q diag(inv_I) L_body of every lane, stored for the first count.
void store_omega(const RotLanes& r, Vec3* const omega[], int count) {
  double wb[3][kRotateBatch], ww[3][kRotateBatch];
  for (int d = 0; d < 3; ++d)
    for (int l = 0; l < kRotateBatch; ++l) wb[d][l] = r.ii[d][l] * r.lb[d][l];
  rotate_lanes(r, 1.0, wb, ww);
  for (int l = 0; l < count; ++l) *omega[l] = Vec3(ww[0][l], ww[1][l], ww[2][l]);
}
}  // namespace

void free_rotate_batch(Quat* const q[], const Vec3* const L_world[], const Vec3* const inv_I[],
                       Vec3* const omega[], int count, double dt) {
  RotLanes r;
  double L[3][kRotateBatch];
  load_lanes(q, L_world, inv_I, count, r, L);
  // The series covers half-angles up to 0.1 rad (every half-flow turns by
  // at most |Lb_k| inv_I_k dt / 2, and Lb_k is the one component a flow
  // about k keeps); a faster body sends the batch to the scalar path.
  double big = 0.0;
  for (int l = 0; l < kRotateBatch; ++l) {
    const double lmax = std::sqrt(L[0][l] * L[0][l] + L[1][l] * L[1][l] + L[2][l] * L[2][l]);
    big = std::max(big, 0.5 * dt * lmax * std::max({r.ii[0][l], r.ii[1][l], r.ii[2][l]}));
  }
  if (big > 0.1) {
    for (int l = 0; l < count; ++l) {
      free_rotate(*q[l], *L_world[l], *inv_I[l], dt);
      *omega[l] = angular_velocity(*q[l], *L_world[l], *inv_I[l]);
    }
    return;
  }
  const double h = 0.5 * dt;
  axis_flow_lanes<0>(h, r);
  axis_flow_lanes<1>(h, r);
  axis_flow_lanes<2>(dt, r);
  axis_flow_lanes<1>(h, r);
  axis_flow_lanes<0>(h, r);
  for (int l = 0; l < kRotateBatch; ++l) {
    const double inv = 1.0 / std::sqrt(r.w[l] * r.w[l] + r.v[0][l] * r.v[0][l] +
                                       r.v[1][l] * r.v[1][l] + r.v[2][l] * r.v[2][l]);
    r.w[l] *= inv;
    for (int d = 0; d < 3; ++d) r.v[d][l] *= inv;
  }
  store_omega(r, omega, count);
  for (int l = 0; l < count; ++l) {
    q[l]->w() = r.w[l];
    q[l]->vec() = Vec3(r.v[0][l], r.v[1][l], r.v[2][l]);
  }
}

void angular_velocity_batch(const Quat* const q[], const Vec3* const L_world[],
                            const Vec3* const inv_I[], Vec3* const omega[], int count) {
  RotLanes r;
  double L[3][kRotateBatch];
  load_lanes(q, L_world, inv_I, count, r, L);
  store_omega(r, omega, count);
}

Vec3 angular_velocity(const Quat& q, const Vec3& L_world, const Vec3& inv_I) {
  const Vec3 Lb = q.conjugate() * L_world;
  return q * inv_I.cwiseProduct(Lb);
}

Vec3 angular_momentum(const Quat& q, const Vec3& omega_world, const Vec3& inv_I) {
  const Vec3 wb = q.conjugate() * omega_world;
  return q * wb.cwiseQuotient(inv_I);
}

}  // namespace seeddem
