#pragma once
// Particle shapes other than the sphere, shared by all ranks (a particle
// stores only its shape's index). A multi-sphere shape is a rigid clump of
// sub-spheres fitted to an ellipsoid (core/clump_fill.hpp); its mass and
// principal moments are the ellipsoid's, not the overlapped spheres' sum.
// The true ellipsoid is contacted through contact/ellipsoid_contact.hpp.
#include <string>
#include <vector>

#include "core/clump_fill.hpp"
#include "core/vec.hpp"

namespace seeddem {

enum class ShapeKind { multisphere, ellipsoid };

struct Shape {
  std::string name;
  ShapeKind kind = ShapeKind::multisphere;
  Vec3 axes = Vec3::Zero();        // ellipsoid semi-axes along body x, y, z (m)
  std::vector<SubSphere> spheres;  // multisphere: body-frame sub-spheres
  double bounding_radius = 0.0;    // centre to the farthest surface point
  double volume = 0.0;             // of the ellipsoid (mass = density x volume)
};

// Largest ratio of the largest to the smallest semi-axis the input accepts
// for `type: ellipsoid`. The common-normal Newton search of the pair contact
// (contact/ellipsoid_contact.hpp) is verified against brute force up to this
// ratio by the contact tests (EllipsoidContact.PairsAgreeWithBruteForceUpTo-
// TheAspectBound in tests/unit/test_ellipsoid_contact.cpp: needles, discs and
// triaxial bodies at exactly this ratio); beyond it nothing says it converges.
inline constexpr double kMaxEllipsoidAspect = 10.0;

// Largest / smallest semi-axis.
inline double aspect_ratio(const Vec3& axes) { return axes.maxCoeff() / axes.minCoeff(); }
// Within kMaxEllipsoidAspect up to the rounding of decimal input
// ([0.003, 0.0003, 0.0003] gives 10.000000000000002).
inline bool within_ellipsoid_aspect(const Vec3& axes) {
  return aspect_ratio(axes) <= kMaxEllipsoidAspect * (1 + 1e-9);
}

// Index = Particles::shape value. Sub-sphere global ids are
// (body gid << kSubShift) | k, so at most 2^kSubShift sub-spheres a body.
constexpr int kSubShift = 6;
constexpr int kMaxSubSpheres = 1 << kSubShift;

struct ShapeTable {
  std::vector<Shape> shapes;
  bool empty() const { return shapes.empty(); }
  bool has_multisphere() const {
    for (const Shape& s : shapes)
      if (s.kind == ShapeKind::multisphere) return true;
    return false;
  }
  bool has_ellipsoid() const {
    for (const Shape& s : shapes)
      if (s.kind == ShapeKind::ellipsoid) return true;
    return false;
  }
};

}  // namespace seeddem
