#pragma once
// Multi-sphere (clump) approximation of an ellipsoid for contact detection.
//
// Method: axial chain of inscribed spheres (docs/shapes.md has the figures).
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
// The union is for contact only: a body's mass and inertia must come from the
// ellipsoid, m = rho ellipsoid_volume(axes) and I = ellipsoid_principal_inertia
// (m, axes) (core/rigid_body.hpp), never from the overlapping spheres. The
// template reports the union's volume and inertia so the difference is known.
#include <vector>

#include "core/vec.hpp"

namespace seeddem {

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
};

// Largest k accepted by fill_ellipsoid.
inline constexpr int kMaxClumpSpheres = 51;

// Fills the ellipsoid with k spheres by the axial chain above. k must be odd,
// 1 <= k <= kMaxClumpSpheres (1, 3, 5, 9, 15, 21, ...); otherwise, or for
// non-positive or non-finite axes, throws std::invalid_argument saying so.
// For a sphere (a = b = c) every k gives k coincident spheres: use k = 1.
ClumpTemplate fill_ellipsoid(const Vec3& axes, int k);

}  // namespace seeddem
