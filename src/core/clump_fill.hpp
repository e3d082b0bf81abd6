#pragma once
// Multi-sphere (clump) approximation of an ellipsoid for contact detection.
// Two methods (docs/shapes.md has the figures): ClumpMethod::chain (the
// default) and ClumpMethod::triaxial (below the chain's description).
//
// Method chain: axial chain of inscribed spheres.
//  * The chain lies on the longest semi-axis a (body axis argmax(axes)); the
//    cross-section is represented by the geometric mean of the two other
//    semi-axes, beta = sqrt(b c), i.e. the chain approximates the spheroid
//    (a, beta, beta), which has the same volume as the ellipsoid (a, b, c).
//    For a triaxial ellipsoid the union therefore overshoots the smallest
//    semi-axis c and undershoots b by |beta - b|, |beta - c|.
//  * Every sphere is the largest sphere inside that spheroid at its centre
//    x_i (tangent to the surface along a circle): r(x) = beta sqrt(1 - x^2 /
//    (a^2 - beta^2)), for |x| <= x_e = (a^2 - beta^2)/a. The end spheres sit at
//    +-x_e with r = beta^2/a, the osculating spheres of the tips, so the chain
//    reaches the tips exactly (bounding_radius = a) and the union lies inside
//    the spheroid. k is odd (a sphere at the centre, symmetric chain) and the
//    centres are equally spaced on [-x_e, x_e]. As k grows the union tends
//    to the spheroid from inside.
//  * Off-axis spheres are not produced by this method (every k gives a chain).
//  * Deterministic: the geometry is closed-form and the Monte-Carlo union
//    figures use a fixed-seed generator of our own (same numbers everywhere).
//
// Method triaxial: a double row that represents all three semi-axes. Sort
// the semi-axes a >= b >= c (body axes i_a, i_b, i_c). n = (k + 2)/2
// stations x_j equally spaced on [-x_e, x_e], x_e = (a^2 - c^2)/a; n is
// even (no station at the centre), so k = 4m + 2, 6 <= k <= 50.
//  * Radius r_j = c sqrt(1 - x_j^2 / (a^2 - c^2)): the chain's inscribed
//    radius in the spheroid (a, c, c), so the row reaches (nearly) the c
//    extent and the tips (end radius c^2/a, the tip curvature).
//  * Offset along b: y_j = the largest y >= 0 such that the circle of radius
//    r_j centred (x_j, y_j) lies inside the ellipse (a, b) of the a-b plane
//    (tangent to the outline there; bisection on y, distance to the ellipse
//    by sampling + Newton, deterministic). Two spheres at (x_j, +-y_j, 0) at
//    interior stations, one on the axis at the two end stations (y = 0
//    there analytically: the tip sphere touches the tip).
//  * Extents: a exactly; b and c short by the half station spacing's
//    effect (rice k = 18: -0.50 %, -0.48 %). Near the centre the cross-section
//    is nearly a stadium (two circles of radius ~c at ~+-(b - c)), which
//    bulges out of the ellipse (b, c) at oblique angles: the method's only
//    protrusion (rice: see docs/shapes.md).
//  * Resting on c, the body stands on four spheres (the two central
//    stations at +-x, each a pair at +-y): rolled about a or pitched about b,
//    its centre rises (a kink, linear in the angle), so it has a true resting
//    position. (A station at x = 0, with spheres centred at the centre of
//    mass, would make small pitches neutral: hence n even.)
//  * Needs b > c (b - c > 1e-6 a), otherwise the pairs coincide: throws,
//    use chain.
//
// The union is for contact only: a body's mass and inertia must come from the
// ellipsoid, m = rho ellipsoid_volume(axes) and I = ellipsoid_principal_inertia
// (m, axes) (core/rigid_body.hpp), never from the overlapping spheres. The
// template reports the union's volume and inertia so the difference is known.
#include <string>
#include <vector>

#include "core/vec.hpp"

namespace seeddem {

enum class ClumpMethod { chain, triaxial };

struct SubSphere {
  Vec3 offset;  // body frame
  double radius;
};

struct ClumpTemplate {
  std::vector<SubSphere> spheres;
  double bounding_radius;  // max |offset| + radius
  Vec3 axes;               // the ellipsoid approximated
  double volume_union;     // Monte-Carlo volume of the sphere union (reported, not used for mass)
  Vec3 inertia_union_unit_density;  // principal moments of the union at density 1 (reported)
  ClumpMethod method = ClumpMethod::chain;
};

// Largest k accepted by fill_ellipsoid (chain; the triaxial fill takes
// k = 4m + 2 up to kMaxClumpSpheres - 1).
inline constexpr int kMaxClumpSpheres = 51;

// Fills the ellipsoid with k spheres by the axial chain above. k must be odd,
// 1 <= k <= kMaxClumpSpheres (1, 3, 5, 9, 15, 21, ...); otherwise, or for
// non-positive or non-finite axes, throws std::invalid_argument saying so.
// For a sphere (a = b = c) every k gives k coincident spheres: use k = 1.
// With ClumpMethod::triaxial: the double row above; k = 4m + 2, 6 <= k <= 50,
// b - c > 1e-6 a (throws std::invalid_argument otherwise).
ClumpTemplate fill_ellipsoid(const Vec3& axes, int k, ClumpMethod method = ClumpMethod::chain);

// "chain" / "triaxial" (for messages and input files).
const char* to_string(ClumpMethod method);

// Smallest share of the ellipsoid's volume the sub-sphere union must fill
// (volume_union / (4/3 pi a b c)). A floor against fits that are not the
// seed at all, not a mark of quality: rice fills 50.7 % at k = 1, 64 % at
// k = 3 (already 26 % too dense a packing, scaling/shapes/README.md) and
// 91 % at k = 5; a 10:1:1 needle fills 10 % as one sphere (and needs a
// chain of 51 to fit at all).
inline constexpr double kMinClumpVolumeFill = 0.5;

// Why the clump cannot stand for its ellipsoid in contacts, or "" if it can:
//  * two sub-spheres coincide (within 1e-6 x the bounding radius): every
//    contact of theirs would count twice (a chain of k > 1 for equal
//    semi-axes: k times);
//  * the union falls apart into pieces that do not touch: other bodies
//    would pass between the sub-spheres (a short chain of a long body);
//  * the union fills less than kMinClumpVolumeFill of the ellipsoid.
std::string clump_fit_problem(const ClumpTemplate& t);

}  // namespace seeddem
