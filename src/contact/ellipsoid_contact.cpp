// Ellipsoid contact geometry: support-function (separating-axis) formulation,
// maximised by a safeguarded Newton iteration on the unit sphere (or on a
// great circle for the edge features of a triangle). See the header and
// docs/contact.md.
#include "contact/ellipsoid_contact.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace seeddem {
namespace {

constexpr int kMaxIter = 60;
// Newton steps (radians) below this end the iteration: the step just taken
// leaves an error of order kStepTol^2 in the normal, ~1e-14 rad, and ~1e-28
// (relative) in s: far below the 1e-12 relative target on s.
constexpr double kStepTol = 1e-7;
// Tracking (the step loop's warm-started searches of persistent contacts,
// whose normal drifts by ~omega dt ~ 1e-4 rad a step): one full Newton step
// shorter than this is accepted without a second iteration. Newton's
// quadratic convergence leaves the normal within ~kTrackStep^2 x O(1) rad
// of the converged one and the overlap within ~1e-15 relative (measured:
// EllipsoidContact.StepLoopFormIsTheExactSearch), and the next step's
// search starts from there, so the error does not accumulate.
constexpr double kTrackStep = 1e-3;
// Tangential gradient of s below kGradTol * scale: stationary; the normal is
// then within ~kGradTol rad of the maximiser and s within ~1e-20 relative.
constexpr double kGradTol = 1e-10;

Mat3 rotation(const Quat& q) { return q.normalized().toRotationMatrix(); }

Mat3 shape_matrix(const Ellipsoid& e) {
  const Mat3 R = rotation(e.q);
  return R * e.axes.cwiseProduct(e.axes).asDiagonal() * R.transpose();
}

Vec3 any_perpendicular(const Vec3& n) {
  const Vec3 a = n.cwiseAbs();
  Vec3 e = Vec3::UnitX();
  if (a.y() <= a.x() && a.y() <= a.z())
    e = Vec3::UnitY();
  else if (a.z() <= a.x() && a.z() <= a.y())
    e = Vec3::UnitZ();
  return n.cross(e).normalized();
}

// F(n) = h_a(n) [+ h_b(n)] - n.d, the negative separation -s(n). Mb == null:
// body b is a point or (with `axis`) a line along `axis` through the point;
// then n is kept normal to the axis.
struct Problem {
  const Mat3* Ma = nullptr;
  const Mat3* Mb = nullptr;
  Vec3 d = Vec3::Zero();
  const Vec3* axis = nullptr;
  double scale = 1;  // length scale of the tolerances (largest semi-axis)
  // Stop at the first iterate with F < 0 (s > 0: a separating direction
  // proves the bodies apart; the exact gap is then not needed).
  bool stop_apart = false;
  bool track = false;  // accept one full Newton step shorter than kTrackStep
};

double value(const Problem& p, const Vec3& n) {
  double F = std::sqrt(quadratic_form(*p.Ma, n)) - n.dot(p.d);
  if (p.Mb) F += std::sqrt(quadratic_form(*p.Mb, n));
  return F;
}

// One body's term sqrt(n^T M n) of F at n: M n, q = n^T M n and 1/f.
struct NormTerm {
  Vec3 Mn;
  double f, inv_f, inv_q;
};
inline NormTerm norm_term(const Mat3& M, const Vec3& n) {
  NormTerm t;
  t.Mn = M * n;
  t.f = std::sqrt(n.dot(t.Mn));
  t.inv_f = 1.0 / t.f;
  t.inv_q = t.inv_f * t.inv_f;
  return t;
}
inline NormTerm no_term() { return {Vec3::Zero(), 0.0, 0.0, 0.0}; }

struct Solve {
  Vec3 n;
  double F;
  int iters = 0;
  bool converged = false;
  NormTerm ta, tb;  // the terms at n (the support points and curvature reuse them)
};
// u^T Hess(sqrt(n^T M n)) v = (u^T M v - (u.Mn)(v.Mn) / q) / f, for the
// tangent vectors u, v (Mv given): no 3 x 3 Hessian is formed.
inline double hess_uv(const NormTerm& t, const Vec3& u, const Vec3& v, const Vec3& Mv) {
  return (u.dot(Mv) - u.dot(t.Mn) * v.dot(t.Mn) * t.inv_q) * t.inv_f;
}

// An orthonormal tangent basis of the unit vector n without a square root
// (Duff et al., "Building an orthonormal basis, revisited", JCGT 6(1), 2017).
inline void tangent_basis(const Vec3& n, Vec3& t1, Vec3& t2) {
  const double sign = std::copysign(1.0, n.z());
  const double a = -1.0 / (sign + n.z()), b = n.x() * n.y() * a;
  t1 = Vec3(1.0 + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
  t2 = Vec3(b, sign + n.y() * n.y() * a, -n.y());
}

// Minimises F over unit n (over n normal to p.axis if given) from n0.
// Tangent-plane Newton: with F 1-homogeneous, the tangential gradient is
// T^T grad F and the tangential Hessian T^T Hess F T - F I. Non-positive
// Hessians (possible when F > 0, i.e. overlap) are shifted; every step is
// length-limited and backtracked on F.
Solve minimise(const Problem& p, const Vec3& n0) {
  Solve r;
  Vec3 n = n0.normalized();
  if (p.axis) n = (n - n.dot(*p.axis) * *p.axis).normalized();
  // The terms at n serve F, the gradient and the Hessian of one iteration
  // (one M n and one square root per body and iterate).
  NormTerm ta = norm_term(*p.Ma, n), tb = p.Mb ? norm_term(*p.Mb, n) : no_term();
  double F = ta.f + tb.f - n.dot(p.d);
  const double gtol = kGradTol * p.scale;
  auto done = [&] {
    r.n = n, r.F = F, r.ta = ta, r.tb = tb;
    return r;
  };
  if (p.stop_apart && F < 0) {
    r.converged = true;
    return done();
  }
  for (int it = 0; it < kMaxIter; ++it) {
    const Vec3 g = ta.Mn * ta.inv_f + tb.Mn * tb.inv_f - p.d;
    const double Fh = F;
    Vec3 step;
    bool newton = true;
    if (p.axis) {
      const Vec3 t = p.axis->cross(n).normalized();
      const double gt = t.dot(g);
      if (std::abs(gt) <= gtol) {
        r.converged = true;
        break;
      }
      double ht = hess_uv(ta, t, t, *p.Ma * t) - Fh;
      if (p.Mb) ht += hess_uv(tb, t, t, *p.Mb * t);
      double u;
      if (ht > 1e-12 * p.scale) {
        u = -gt / ht;
      } else {
        newton = false;
        u = gt > 0 ? -0.25 : 0.25;
      }
      u = std::clamp(u, -0.5, 0.5);
      step = u * t;
    } else {
      Vec3 t1, t2;
      tangent_basis(n, t1, t2);
      const double g1 = t1.dot(g), g2 = t2.dot(g);
      if (g1 * g1 + g2 * g2 <= gtol * gtol) {
        r.converged = true;
        break;
      }
      // Tangential Hessian T^T (Hess F) T - F I.
      const Vec3 Mat1 = *p.Ma * t1, Mat2 = *p.Ma * t2;
      double a = hess_uv(ta, t1, t1, Mat1) - Fh, b = hess_uv(ta, t1, t2, Mat2),
             c = hess_uv(ta, t2, t2, Mat2) - Fh;
      if (p.Mb) {
        const Vec3 Mbt1 = *p.Mb * t1, Mbt2 = *p.Mb * t2;
        a += hess_uv(tb, t1, t1, Mbt1);
        b += hess_uv(tb, t1, t2, Mbt2);
        c += hess_uv(tb, t2, t2, Mbt2);
      }
      const double mean = 0.5 * (a + c), rad = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
      const double lmin = mean - rad;
      if (lmin <= 1e-12 * p.scale) {
        // Indefinite: shift to a positive definite model (a damped step).
        newton = false;
        const double shift = -lmin + 0.1 * p.scale;
        a += shift;
        c += shift;
      }
      const double inv_det = 1.0 / (a * c - b * b);
      double u1 = -(c * g1 - b * g2) * inv_det, u2 = -(a * g2 - b * g1) * inv_det;
      const double len2 = u1 * u1 + u2 * u2;
      if (len2 > 0.25) {
        const double scale = 0.5 / std::sqrt(len2);
        u1 *= scale;
        u2 *= scale;
      }
      step = u1 * t1 + u2 * t2;
    }
    // Backtracking: accept a step that does not increase F beyond rounding.
    Vec3 nn;
    double Fn = F;
    NormTerm tan = ta, tbn = tb;
    bool accepted = false;
    for (int k = 0; k < 40; ++k) {
      nn = n + step;
      nn *= 1.0 / nn.norm();
      if (p.axis) nn = (nn - nn.dot(*p.axis) * *p.axis).normalized();
      tan = norm_term(*p.Ma, nn);
      if (p.Mb) tbn = norm_term(*p.Mb, nn);
      Fn = tan.f + tbn.f - nn.dot(p.d);
      if (Fn <= F + 1e-15 * p.scale) {
        accepted = true;
        break;
      }
      step *= 0.5;
      newton = false;
    }
    ++r.iters;
    if (!accepted) {  // stationary to rounding
      r.converged = true;
      break;
    }
    n = nn;
    F = Fn;
    ta = tan;
    tb = tbn;
    if (p.stop_apart && F < 0) {
      r.converged = true;
      break;
    }
    if (newton && (step.squaredNorm() < kStepTol * kStepTol ||
                   (p.track && step.squaredNorm() < kTrackStep * kTrackStep))) {
      r.converged = true;
      break;
    }
  }
  return done();
}

// Starts the iteration from the best of the given directions, then, if the
// iteration did not converge, from a few more (the principal axes).
Solve solve(const Problem& p, const Vec3* starts, int nstarts, const Mat3* Ra, const Mat3* Rb) {
  Vec3 best = starts[0];
  double Fbest = value(p, best.normalized());
  for (int i = 1; i < nstarts && !(p.stop_apart && Fbest < 0); ++i) {
    const double F = value(p, starts[i].normalized());
    if (F < Fbest) {
      Fbest = F;
      best = starts[i];
    }
  }
  Solve r = minimise(p, best);
  if (r.converged) return r;
  int iters = r.iters;
  for (const Mat3* R : {Ra, Rb}) {
    if (!R || (p.stop_apart && r.F < 0)) continue;
    for (int k = 0; k < 3; ++k) {
      for (double sgn : {1.0, -1.0}) {
        Vec3 s = sgn * R->col(k);
        if (p.axis) {
          s -= s.dot(*p.axis) * *p.axis;
          if (s.norm() < 1e-6) continue;
        }
        Solve t = minimise(p, s);
        iters += t.iters;
        if ((t.converged && !r.converged) || (t.converged == r.converged && t.F < r.F)) r = t;
      }
    }
  }
  r.iters = iters;
  return r;
}

// Hertz' equivalent radius (R' R'')^(1/2) from the relative curvature tensor
// K on the tangent plane normal to n: 1/sqrt(det(T^T K T)). The curvature
// tensor of an ellipsoid at the point with outward normal m is h(m) M^{-1}
// restricted to the tangent plane (second fundamental form of x^T M^-1 x = 1).
// For K = fa M_a^-1 + fb M_b^-1 (the pair's two curvature tensors), on the
// square-root-free tangent basis, without forming K: with u = R^T t,
// t^T M^-1 t' = sum_k u_k u'_k / axes_k^2.
double equivalent_radius(const EllipsoidFrame& A, double fa, const EllipsoidFrame& B, double fb,
                         const Vec3& n) {
  Vec3 t1, t2;
  tangent_basis(n, t1, t2);
  const Vec3 ua1 = A.R.transpose() * t1, ua2 = A.R.transpose() * t2;
  const Vec3 ub1 = B.R.transpose() * t1, ub2 = B.R.transpose() * t2;
  const Vec3 wa = fa * A.inv_axes2, wb = fb * B.inv_axes2;
  const double a = ua1.cwiseProduct(ua1).dot(wa) + ub1.cwiseProduct(ub1).dot(wb),
               b = ua1.cwiseProduct(ua2).dot(wa) + ub1.cwiseProduct(ub2).dot(wb),
               c = ua2.cwiseProduct(ua2).dot(wa) + ub2.cwiseProduct(ub2).dot(wb);
  const double det = a * c - b * b;
  return det > 0 ? 1.0 / std::sqrt(det) : 0.0;
}

// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection,
// 5.1.5); *region (if given) is its Voronoi feature: vertex a, b, c -> 0, 1, 2,
// edge ab, bc, ca -> 3, 4, 5, face -> 6.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                         int* region = nullptr) {
  int dummy;
  int& reg = region ? *region : dummy;
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  reg = 0;
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  reg = 1;
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  reg = 3;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  reg = 2;
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  reg = 5;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  reg = 4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  reg = 6;
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

EllipsoidFrame ellipsoid_frame(const Ellipsoid& e) {
  EllipsoidFrame f;
  f.center = e.center;
  f.R = rotation(e.q);
  f.axes = e.axes;
  // M = sum_k a_k^2 r_k r_k^T (r_k: the columns of R): symmetric, 6 entries.
  const Vec3 a2 = e.axes.cwiseProduct(e.axes);
  f.inv_axes2 = a2.cwiseInverse();
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      const Vec3 rr = f.R.row(i).transpose().cwiseProduct(f.R.row(j).transpose());
      f.M(i, j) = f.M(j, i) = rr.dot(a2);
    }
  f.r_max = e.axes.maxCoeff();
  f.abc = e.axes.prod();
  return f;
}

EllipsoidFrame ellipsoid_frame_in(const EllipsoidFrame& f, const Mat3& Rt, const Vec3& origin) {
  EllipsoidFrame g = f;
  g.center = Rt * (f.center - origin);
  g.R = Rt * f.R;
  g.M = Rt * f.M * Rt.transpose();
  return g;
}

double ellipsoid_support(const Ellipsoid& e, const Vec3& n) {
  return std::sqrt(n.dot(shape_matrix(e) * n));
}

Vec3 ellipsoid_support_point(const Ellipsoid& e, const Vec3& n) {
  const Vec3 Mn = shape_matrix(e) * n;
  return e.center + Mn / std::sqrt(n.dot(Mn));
}

double ellipsoid_curvature_radius(const Ellipsoid& e, const Vec3& n) {
  const Vec3 u = n.normalized();
  return e.axes.prod() / u.dot(shape_matrix(e) * u);
}

EllipsoidContact ellipsoid_ellipsoid(const Ellipsoid& a, const Ellipsoid& b, Vec3* warm) {
  EllipsoidContact out;
  const Vec3 d = a.center - b.center;
  const double dist = d.norm();
  const double ra = a.axes.maxCoeff(), rb = b.axes.maxCoeff();
  if (dist > ra + rb) {  // bounding spheres apart: no iteration
    const Vec3 dhat = dist > 0 ? Vec3(d / dist) : Vec3(Vec3::UnitZ());
    out.normal = dhat;
    out.overlap = -(dist - ra - rb);
    out.point = 0.5 * ((a.center - ra * dhat) + (b.center + rb * dhat));
    return out;
  }
  return ellipsoid_ellipsoid(ellipsoid_frame(a), ellipsoid_frame(b), warm, true);
}

namespace {
constexpr int kL = kTrackBatch;
// S n for a compact symmetric S, lane l.
struct LaneSym {
  double xx[kL], yy[kL], zz[kL], xy[kL], xz[kL], yz[kL];
};
inline void sym_mul(const LaneSym& S, int l, double x, double y, double z, double& ox, double& oy,
                    double& oz) {
  ox = S.xx[l] * x + S.xy[l] * y + S.xz[l] * z;
  oy = S.xy[l] * x + S.yy[l] * y + S.yz[l] * z;
  oz = S.xz[l] * x + S.yz[l] * y + S.zz[l] * z;
}
}  // namespace

void ellipsoid_track_batch(const TrackPair* pairs, int count, EllipsoidContact* out,
                           bool* settled) {
  // Lane inputs; idle lanes repeat lane 0 (their results are dropped).
  LaneSym A, B;
  double dx[kL], dy[kL], dz[kL], wx[kL], wy[kL], wz[kL], scale[kL];
  for (int l = 0; l < kL; ++l) {
    const TrackPair& t = pairs[l < count ? l : 0];
    A.xx[l] = t.Ma->xx, A.yy[l] = t.Ma->yy, A.zz[l] = t.Ma->zz;
    A.xy[l] = t.Ma->xy, A.xz[l] = t.Ma->xz, A.yz[l] = t.Ma->yz;
    B.xx[l] = t.Mb->xx, B.yy[l] = t.Mb->yy, B.zz[l] = t.Mb->zz;
    B.xy[l] = t.Mb->xy, B.xz[l] = t.Mb->xz, B.yz[l] = t.Mb->yz;
    const Vec3 d = t.a->center - t.b->center;
    dx[l] = d.x(), dy[l] = d.y(), dz[l] = d.z();
    wx[l] = t.warm->x(), wy[l] = t.warm->y(), wz[l] = t.warm->z();
    scale[l] = std::max(t.a->r_max, t.b->r_max);
  }
  // Per lane: 0 apart at the start, 1 stationary at the start, 2 one step
  // accepted, -1 not settled.
  int verdict[kL];
  double nx[kL], ny[kL], nz[kL], F[kL];
  double max_[kL], may_[kL], maz_[kL], fa_[kL], mbx_[kL], mby_[kL], mbz_[kL], fb_[kL];
  for (int l = 0; l < kL; ++l) {
    const double inv_len = 1.0 / std::sqrt(wx[l] * wx[l] + wy[l] * wy[l] + wz[l] * wz[l]);
    double x = wx[l] * inv_len, y = wy[l] * inv_len, z = wz[l] * inv_len;
    double ax, ay, az, bx, by, bz;
    sym_mul(A, l, x, y, z, ax, ay, az);
    sym_mul(B, l, x, y, z, bx, by, bz);
    const double fa = std::sqrt(x * ax + y * ay + z * az), fb = std::sqrt(x * bx + y * by + z * bz);
    const double ifa = 1.0 / fa, ifb = 1.0 / fb, iqa = ifa * ifa, iqb = ifb * ifb;
    const double F0 = fa + fb - (x * dx[l] + y * dy[l] + z * dz[l]);
    // Gradient on the tangent plane (basis of Duff et al., as minimise()).
    const double gx = ax * ifa + bx * ifb - dx[l], gy = ay * ifa + by * ifb - dy[l],
                 gz = az * ifa + bz * ifb - dz[l];
    const double sign = std::copysign(1.0, z);
    const double aa = -1.0 / (sign + z), bb = x * y * aa;
    const double t1x = 1.0 + sign * x * x * aa, t1y = sign * bb, t1z = -sign * x;
    const double t2x = bb, t2y = sign + y * y * aa, t2z = -y;
    const double g1 = t1x * gx + t1y * gy + t1z * gz, g2 = t2x * gx + t2y * gy + t2z * gz;
    const double gtol = kGradTol * scale[l];
    // Tangential Hessian T^T (Hess F) T - F I (hess_uv of minimise()).
    double a1x, a1y, a1z, a2x, a2y, a2z, b1x, b1y, b1z, b2x, b2y, b2z;
    sym_mul(A, l, t1x, t1y, t1z, a1x, a1y, a1z);
    sym_mul(A, l, t2x, t2y, t2z, a2x, a2y, a2z);
    sym_mul(B, l, t1x, t1y, t1z, b1x, b1y, b1z);
    sym_mul(B, l, t2x, t2y, t2z, b2x, b2y, b2z);
    const double pa1 = t1x * ax + t1y * ay + t1z * az, pa2 = t2x * ax + t2y * ay + t2z * az;
    const double pb1 = t1x * bx + t1y * by + t1z * bz, pb2 = t2x * bx + t2y * by + t2z * bz;
    const double ha = ((t1x * a1x + t1y * a1y + t1z * a1z) - pa1 * pa1 * iqa) * ifa +
                      ((t1x * b1x + t1y * b1y + t1z * b1z) - pb1 * pb1 * iqb) * ifb - F0;
    const double hb = ((t1x * a2x + t1y * a2y + t1z * a2z) - pa1 * pa2 * iqa) * ifa +
                      ((t1x * b2x + t1y * b2y + t1z * b2z) - pb1 * pb2 * iqb) * ifb;
    const double hc = ((t2x * a2x + t2y * a2y + t2z * a2z) - pa2 * pa2 * iqa) * ifa +
                      ((t2x * b2x + t2y * b2y + t2z * b2z) - pb2 * pb2 * iqb) * ifb - F0;
    const double mean = 0.5 * (ha + hc), rad = std::sqrt(0.25 * (ha - hc) * (ha - hc) + hb * hb);
    const double inv_det = 1.0 / (ha * hc - hb * hb);
    const double u1 = -(hc * g1 - hb * g2) * inv_det, u2 = -(ha * g2 - hb * g1) * inv_det;
    const double sx = u1 * t1x + u2 * t2x, sy = u1 * t1y + u2 * t2y, sz = u1 * t1z + u2 * t2z;
    const double step2 = sx * sx + sy * sy + sz * sz;
    // The trial normal and its terms.
    double mx = x + sx, my = y + sy, mz = z + sz;
    const double inv_m = 1.0 / std::sqrt(mx * mx + my * my + mz * mz);
    mx *= inv_m, my *= inv_m, mz *= inv_m;
    double cx, cy, cz, ex, ey, ez;
    sym_mul(A, l, mx, my, mz, cx, cy, cz);
    sym_mul(B, l, mx, my, mz, ex, ey, ez);
    const double fa1 = std::sqrt(mx * cx + my * cy + mz * cz),
                 fb1 = std::sqrt(mx * ex + my * ey + mz * ez);
    const double F1 = fa1 + fb1 - (mx * dx[l] + my * dy[l] + mz * dz[l]);
    int v = -1;
    if (F0 < 0) {
      v = 0;  // the last normal separates: apart
    } else if (g1 * g1 + g2 * g2 <= gtol * gtol) {
      v = 1;  // stationary: the contact at the last normal
    } else if (mean - rad > 1e-12 * scale[l] && u1 * u1 + u2 * u2 <= 0.25 &&
               step2 < kTrackStep * kTrackStep && F1 <= F0 + 1e-15 * scale[l]) {
      v = 2;  // one full Newton step, accepted
    }
    verdict[l] = v;
    const bool stay = v < 2;
    nx[l] = stay ? x : mx, ny[l] = stay ? y : my, nz[l] = stay ? z : mz;
    F[l] = stay ? F0 : F1;
    max_[l] = stay ? ax : cx, may_[l] = stay ? ay : cy, maz_[l] = stay ? az : cz;
    mbx_[l] = stay ? bx : ex, mby_[l] = stay ? by : ey, mbz_[l] = stay ? bz : ez;
    fa_[l] = stay ? fa : fa1, fb_[l] = stay ? fb : fb1;
  }
  for (int l = 0; l < count; ++l) {
    settled[l] = verdict[l] >= 0;
    if (!settled[l]) continue;
    const TrackPair& t = pairs[l];
    EllipsoidContact& o = out[l];
    o = EllipsoidContact{};
    const Vec3 n(nx[l], ny[l], nz[l]);
    o.normal = n;
    o.overlap = F[l];
    o.touching = F[l] > 0;
    o.converged = true;
    o.iterations = verdict[l] == 2 ? 1 : 0;
    *t.warm = n;
    if (!o.touching) continue;  // apart: no geometry needed
    const Vec3 Man(max_[l], may_[l], maz_[l]), Mbn(mbx_[l], mby_[l], mbz_[l]);
    o.point = 0.5 * ((t.a->center - Man * (1.0 / fa_[l])) + (t.b->center + Mbn * (1.0 / fb_[l])));
    o.r_eff = equivalent_radius(*t.a, fa_[l], *t.b, fb_[l], n);
  }
}

EllipsoidContact ellipsoid_ellipsoid(const EllipsoidFrame& a, const EllipsoidFrame& b, Vec3* warm,
                                     bool exact_gap, bool try_track) {
  EllipsoidContact out;
  const Vec3 d = a.center - b.center;
  Problem p;
  p.Ma = &a.M;
  p.Mb = &b.M;
  p.d = d;
  p.scale = std::max(a.r_max, b.r_max);
  p.stop_apart = !exact_gap;
  const bool have_warm = warm && warm->allFinite() && warm->squaredNorm() > 0.25;
  if (have_warm && !exact_gap && try_track) {
    // The step loop's tracking step (the engine runs the same in batches).
    const Sym3 sa = sym3(a.M), sb = sym3(b.M);
    const TrackPair t{&a, &b, &sa, &sb, warm};
    bool settled = false;
    ellipsoid_track_batch(&t, 1, &out, &settled);
    if (settled) return out;
  }
  Solve r;
  r.converged = false;
  int iters = 0;
  if (have_warm) {
    // A persistent contact: Newton from last step's normal, nothing else.
    p.track = !exact_gap;
    r = minimise(p, *warm);
    p.track = false;
    iters = r.iters;
  }
  if (!r.converged) {
    // Cold start: the centre line and (Ma + Mb)^-1 d (exact for spheres,
    // good for near-parallel ellipsoids), then the principal axes.
    std::array<Vec3, 2> starts;
    int ns = 0;
    const double dist = d.norm();
    starts[ns++] = dist > 0 ? Vec3(d / dist) : Vec3(Vec3::UnitZ());
    const Vec3 pw = (a.M + b.M).ldlt().solve(d);
    if (pw.norm() > 0) starts[ns++] = pw;
    const Solve c = solve(p, starts.data(), ns, &a.R, &b.R);
    iters += c.iters;
    if (!have_warm || c.converged || c.F < r.F) r = c;
  }
  const Vec3& n = r.n;
  out.normal = n;
  out.overlap = r.F;
  out.touching = r.F > 0;
  out.converged = r.converged;
  out.iterations = iters;
  if (warm) *warm = n;
  if (!exact_gap && !out.touching) return out;  // apart: no geometry needed
  // The support points and curvatures from the solve's terms at n.
  const double fa = r.ta.f, fb = r.tb.f;
  out.point = 0.5 * ((a.center - r.ta.Mn * r.ta.inv_f) + (b.center + r.tb.Mn * r.tb.inv_f));
  out.r_eff = equivalent_radius(a, fa, b, fb, n);
  return out;
}

EllipsoidContact ellipsoid_plane(const Ellipsoid& a, const Vec3& p, const Vec3& nrm) {
  return ellipsoid_plane(ellipsoid_frame(a), p, nrm);
}

EllipsoidContact ellipsoid_plane(const EllipsoidFrame& a, const Vec3& p, const Vec3& nrm) {
  EllipsoidContact out;
  const Vec3 Mn = a.M * nrm;
  const double f = std::sqrt(nrm.dot(Mn));
  const double s = nrm.dot(a.center - p) - f;
  out.normal = nrm;
  out.overlap = -s;
  out.touching = s < 0;
  out.point = a.center - Mn / f - 0.5 * s * nrm;
  out.r_eff = a.abc / (f * f);
  return out;
}

EllipsoidContact ellipsoid_triangle(const Ellipsoid& a, const Vec3& v0, const Vec3& v1,
                                    const Vec3& v2, Vec3* warm) {
  return ellipsoid_triangle(ellipsoid_frame(a), v0, v1, v2, warm);
}

EllipsoidContact ellipsoid_triangle(const EllipsoidFrame& a, const Vec3& v0, const Vec3& v1,
                                    const Vec3& v2, Vec3* warm) {
  EllipsoidContact out;
  const Vec3& c = a.center;
  const double rmax = a.r_max;
  const std::array<Vec3, 3> v{v0, v1, v2};
  // Bounding sphere against the triangle: no iteration.
  const Vec3 cp = closest_on_triangle(c, v0, v1, v2);
  const double dc = (c - cp).norm();
  if (dc > rmax) {
    out.normal = (c - cp) / dc;
    out.overlap = -(dc - rmax);
    out.point = cp + 0.5 * (dc - rmax) * out.normal;
    return out;
  }
  const Mat3& M = a.M;
  Vec3 nf = (v1 - v0).cross(v2 - v0);
  const double area2 = nf.norm();
  const bool has_face = area2 > 1e-14 * rmax * rmax;
  auto s_tri = [&](const Vec3& n) {  // separation along n (triangle -> ellipsoid)
    const double hv = std::max({n.dot(v0), n.dot(v1), n.dot(v2)});
    return n.dot(c) - std::sqrt(n.dot(M * n)) - hv;
  };
  auto finish = [&](const Vec3& n, double s, int iters) {
    const Vec3 Mn = M * n;
    const double f = std::sqrt(n.dot(Mn));
    out.normal = n;
    out.overlap = -s;
    out.touching = s < 0;
    out.point = c - Mn / f - 0.5 * s * n;
    out.r_eff = a.abc / (f * f);
    out.iterations = iters;
    if (warm) *warm = n;
    return out;
  };
  Vec3 nface = Vec3::Zero();
  double sface = -1e300;
  if (has_face) {
    nf /= area2;
    nface = nf.dot(c - v0) >= 0 ? nf : Vec3(-nf);
    const Vec3 low = c - M * nface / std::sqrt(nface.dot(M * nface));
    bool inside = true;
    for (int i = 0; i < 3; ++i)
      inside = inside && (v[(i + 1) % 3] - v[i]).cross(low - v[i]).dot(nf) >= 0;
    sface = s_tri(nface);
    if (inside) return finish(nface, sface, 0);
  }
  // Edge and vertex features. Each feature's own separating-axis problem is
  // solved (edge: n normal to the edge, the ellipsoid against the edge's
  // line; vertex: point-ellipsoid) and checked for validity, i.e. that the
  // feature is what the whole triangle presents along n (edge: the contact
  // foot inside the segment and the third vertex not beyond the edge along
  // n; vertex: no other vertex beyond it along n). A valid feature optimum
  // is a stationary point of the triangle's separation; separated bodies
  // have one only (concavity), so it is the answer. The feature tried first
  // is the Voronoi region of the lowest point, then the one its failure
  // points to; if neither is valid, every feature is solved and the largest
  // separation (evaluated with the whole triangle) wins.
  const Mat3& R = a.R;
  const bool use_warm = warm && warm->allFinite() && warm->norm() > 0.5;
  const double tol = 1e-9 * rmax;
  int iters = 0;
  struct Candidate {
    Vec3 n;
    double s;
    bool valid;
    int next;  // feature to try if invalid (-1: none)
  };
  // Features: vertex i -> i, edge v[i]v[i+1] -> 3 + i.
  auto solve_feature = [&](int f) {
    Problem p;
    p.Ma = &M;
    p.scale = rmax;
    std::array<Vec3, 2> starts;
    int ns = 0;
    Candidate cand{Vec3::UnitZ(), -1e300, false, -1};
    if (f >= 3) {
      const int i = f - 3, j = (i + 1) % 3, k = (i + 2) % 3;
      const Vec3 e = v[j] - v[i];
      const double len = e.norm();
      if (len <= 1e-12 * rmax) {
        cand.next = i;
        return cand;
      }
      const Vec3 axis = e / len;
      p.axis = &axis;
      p.d = c - v[i];
      const Vec3 s0 = p.d - p.d.dot(axis) * axis;
      starts[ns++] = s0.norm() > 1e-12 * rmax ? Vec3(s0) : any_perpendicular(axis);
      if (use_warm) {
        const Vec3 w = *warm - warm->dot(axis) * axis;
        if (w.norm() > 1e-3) starts[ns++] = w;
      }
      const Solve r = solve(p, starts.data(), ns, &R, nullptr);
      iters += r.iters;
      const Vec3 foot = c - M * r.n / std::sqrt(r.n.dot(M * r.n)) + r.F * r.n;
      const double lambda = (foot - v[i]).dot(axis) / len;
      cand.n = r.n;
      cand.s = s_tri(r.n);
      const bool third_ok = r.n.dot(v[k] - v[i]) <= tol;
      cand.valid = lambda >= -1e-9 && lambda <= 1 + 1e-9 && third_ok;
      cand.next = lambda < 0 ? i : lambda > 1 ? j : -1;
      return cand;
    }
    const int i = f;
    p.d = c - v[i];
    starts[ns++] = p.d.norm() > 1e-12 * rmax ? Vec3(p.d) : Vec3(Vec3::UnitZ());
    if (use_warm) starts[ns++] = *warm;
    const Solve r = solve(p, starts.data(), ns, &R, nullptr);
    iters += r.iters;
    cand.n = r.n;
    cand.s = s_tri(r.n);
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    const bool j_ok = r.n.dot(v[j] - v[i]) <= tol, k_ok = r.n.dot(v[k] - v[i]) <= tol;
    cand.valid = j_ok && k_ok;
    // The vertex beyond it along n names the edge to try next.
    cand.next = !j_ok ? 3 + i : !k_ok ? 3 + k : -1;
    return cand;
  };
  int f = 0;
  if (has_face)
    closest_on_triangle(c - M * nface / std::sqrt(nface.dot(M * nface)), v0, v1, v2, &f);
  for (int attempt = 0; attempt < 2 && f >= 0 && f < 6; ++attempt) {
    const Candidate cand = solve_feature(f);
    if (cand.valid) {
      return cand.s >= sface ? finish(cand.n, cand.s, iters) : finish(nface, sface, iters);
    }
    f = cand.next;
  }
  Vec3 nbest = nface;
  double sbest = sface;
  for (int g = 0; g < 6; ++g) {
    const Candidate cand = solve_feature(g);
    if (cand.s > sbest) {
      sbest = cand.s;
      nbest = cand.n;
    }
  }
  return finish(nbest, sbest, iters);
}

}  // namespace seeddem
