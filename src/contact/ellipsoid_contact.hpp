#pragma once
// Contact geometry of triaxial ellipsoids (rice seeds), pure functions: no
// engine state. docs/contact.md "Ellipsoids: contact geometry" gives the
// algorithm, the choice of the Hertz radius and the measured accuracy.
//
// Formulation (separating axis / support functions). For a unit direction n
// pointing from body b towards body a, the signed separation of two convex
// bodies along n is
//     s(n) = n.(c_a - c_b) - h_a(n) - h_b(n),   h(n) = sqrt(n^T M n),
// with M = R diag(axes^2) R^T (an ellipsoid is centrally symmetric, so
// h_a(-n) = h_a(n)). max over unit n of s(n) is the distance between the
// bodies when they are apart and minus the penetration depth (the minimum
// translation distance) when they overlap; the maximiser is the common
// normal. It is found by a safeguarded Newton iteration on the sphere.
#include "core/vec.hpp"

namespace seeddem {

struct Ellipsoid {
  Vec3 center;
  Quat q;     // body -> world rotation (normalised internally)
  Vec3 axes;  // semi-axes along body x, y, z (all > 0)
};

// An ellipsoid with its per-step matrices, computed once per body and step
// so that every pair and wall contact of the body reuses them (the pair loop
// needs M, and R for the curvature of a contact, never the quaternion).
// ellipsoid_frame() builds it.
struct EllipsoidFrame {
  Vec3 center = Vec3::Zero();
  Mat3 R = Mat3::Identity();  // body -> world rotation
  Mat3 M = Mat3::Identity();  // R diag(axes^2) R^T: support function sqrt(n^T M n)
  // The curvature tensor at the surface, M^-1 = R diag(axes^-2) R^T, is
  // not formed: only touching pairs need it, from R and axes^-2.
  Vec3 inv_axes2 = Vec3::Ones();
  Vec3 axes = Vec3::Ones();
  double r_max = 1;  // largest semi-axis (bounding radius)
  double abc = 1;    // axes product (Gaussian curvature radius a b c / n^T M n)
};
EllipsoidFrame ellipsoid_frame(const Ellipsoid& e);
// The six entries of a symmetric M (xx, yy, zz, xy, xz, yz): the step loop's
// compact copy of each body's M for the separating-axis certificate.
struct Sym3 {
  double xx, yy, zz, xy, xz, yz;
};
inline Sym3 sym3(const Mat3& M) { return {M(0, 0), M(1, 1), M(2, 2), M(0, 1), M(0, 2), M(1, 2)}; }
inline double quadratic_form(const Sym3& M, const Vec3& n) {
  const double x = n.x(), y = n.y(), z = n.z();
  return M.xx * x * x + M.yy * y * y + M.zz * z * z +
         2.0 * (M.xy * x * y + M.xz * x * z + M.yz * y * z);
}
// n^T M n of a symmetric M (the squared support function), 9 products.
inline double quadratic_form(const Mat3& M, const Vec3& n) {
  const double x = n.x(), y = n.y(), z = n.z();
  return M(0, 0) * x * x + M(1, 1) * y * y + M(2, 2) * z * z +
         2.0 * (M(0, 1) * x * y + M(0, 2) * x * z + M(1, 2) * y * z);
}
// The same body seen from a frame rotated by Rt (x' = Rt (x - origin)), e.g. a
// wall's body frame: M' = Rt M Rt^T, without a new quaternion.
EllipsoidFrame ellipsoid_frame_in(const EllipsoidFrame& f, const Mat3& Rt, const Vec3& origin);

struct EllipsoidContact {
  bool touching = false;
  bool converged = true;  // false: the Newton search hit its iteration limit (result: best found)
  Vec3 normal = Vec3::Zero();  // unit, from body b (or the wall) towards body a
  double overlap = 0;          // > 0 when touching (penetration depth), else -(gap)
  Vec3 point = Vec3::Zero();   // contact point (world): midpoint of the two support points
  double r_eff = 0;            // Hertz R* (see ellipsoid_ellipsoid / docs/contact.md)
  int iterations = 0;          // diagnostics: Newton steps taken (0 on the fast paths)
};

// Support function h(n) = max_{x in E} n.x - n.center = sqrt(n^T M n). n need
// not be unit (h is positively homogeneous of degree 1).
double ellipsoid_support(const Ellipsoid& e, const Vec3& n);
// The surface point where the outward normal is n: center + M n / h(n).
Vec3 ellipsoid_support_point(const Ellipsoid& e, const Vec3& n);
// Gaussian-curvature radius 1/sqrt(K) of the surface at the support point in
// direction n: K = h(n)^4 / (a b c)^2, so the radius is a b c / (n^T M n) for
// unit n. At the tip of axis a it is b c / a.
double ellipsoid_curvature_radius(const Ellipsoid& e, const Vec3& n);

// Pair contact. `warm` (in/out, may be null) is the last step's normal: it is
// used as a starting direction and overwritten with the new normal whenever
// the iteration ran. Pairs whose bounding spheres (radius = largest semi-axis)
// are apart return at once with touching = false and overlap = -(|c_a - c_b|
// - max_a - max_b), a lower bound of the gap; otherwise the overlap or gap is
// exact to the solver tolerance (r_eff is 0 on the fast path). r_eff is Hertz'
// equivalent radius
// (R' R'')^(1/2) of the relative principal curvatures 1/R', 1/R'' (the
// eigenvalues of the sum of the two curvature tensors on the common tangent
// plane); r_a r_b / (r_a + r_b) for spheres.
EllipsoidContact ellipsoid_ellipsoid(const Ellipsoid& a, const Ellipsoid& b, Vec3* warm = nullptr);
// The step loop's form, on cached frames. A valid warm normal (|warm| > 0.5)
// is the only start (the pair's previous common normal: a persistent contact
// converges in one to three Newton steps); the cold starts of the form above
// are used only when it is absent or its iteration fails. exact_gap = false
// (the step loop): the search stops at the first direction that proves the
// bodies apart (s(n) > 0), so `overlap` of a separated pair is only a lower
// bound of -(gap) and r_eff, point are not computed. The bounding-sphere
// fast path is the caller's (the step loop tests it before the call).
// try_track = false: skip the tracking step (the caller ran it already,
// ellipsoid_track_batch, and it did not settle the pair).
EllipsoidContact ellipsoid_ellipsoid(const EllipsoidFrame& a, const EllipsoidFrame& b, Vec3* warm,
                                     bool exact_gap, bool try_track = true);

// The step loop's tracking of persistent contacts, up to kTrackBatch pairs
// at a time (lane by lane, vectorised across the pairs): from each pair's
// last normal (|warm| > 0.5), the first Newton step of the warm-started
// search in the step loop's form. A pair is settled when that step decides
// it: the last normal already separates (apart), the gradient there is
// below the tolerance, or one full Newton step shorter than the tracking
// bound is accepted (touching or apart); then out[l] is the result and
// *warm the new normal. A pair not settled (an indefinite Hessian, a long,
// clamped or rejected step) is left untouched for the full search. The frame
// form of ellipsoid_ellipsoid (warm, exact_gap = false) runs this first,
// with one pair, so the engine's batches and a single call agree bit for bit.
inline constexpr int kTrackBatch = 4;
struct TrackPair {
  const EllipsoidFrame* a;
  const EllipsoidFrame* b;
  const Sym3* Ma;  // sym3(a->M), sym3(b->M): the step loop's compact copies
  const Sym3* Mb;
  Vec3* warm;
};
void ellipsoid_track_batch(const TrackPair* pairs, int count, EllipsoidContact* out,
                           bool* settled);

// Half-space wall: plane through p with unit normal nrm pointing into the
// free side. normal = nrm, r_eff = the ellipsoid's Gaussian radius at its
// lowest point.
EllipsoidContact ellipsoid_plane(const Ellipsoid& a, const Vec3& p, const Vec3& nrm);
EllipsoidContact ellipsoid_plane(const EllipsoidFrame& a, const Vec3& p, const Vec3& nrm);

// Triangle (mesh facet) v0, v1, v2, treated as a thin two-sided convex body:
// the normal points from the triangle towards the ellipsoid, on the side of
// the facet plane where the ellipsoid's centre is (an engine that wants a
// one-sided wall drops contacts whose normal has a negative component along
// the facet normal). Face region (the ellipsoid's lowest point relative to the
// facet plane projects inside the triangle): the plane contact with the facet
// normal. Otherwise the separating-axis maximum over the edge (n normal to
// the edge) and vertex (point-ellipsoid) features. r_eff is the ellipsoid's
// Gaussian radius at its contact point for all three features (the facet is
// taken as locally flat, as LIGGGHTS does for spheres on mesh edges/corners).
// Fast path: the centre farther from the triangle than the largest semi-axis
// -> touching = false, overlap = -(that distance - largest semi-axis), r_eff 0.
EllipsoidContact ellipsoid_triangle(const Ellipsoid& a, const Vec3& v0, const Vec3& v1,
                                    const Vec3& v2, Vec3* warm = nullptr);
EllipsoidContact ellipsoid_triangle(const EllipsoidFrame& a, const Vec3& v0, const Vec3& v1,
                                    const Vec3& v2, Vec3* warm = nullptr);

}  // namespace seeddem
