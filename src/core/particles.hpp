#pragma once
// Particle storage in structure-of-arrays form.
//
// Layout: indices [0, n_local) are the particles this rank owns, [n_local,
// n_local + n_ghost) are ghost copies of particles owned by other ranks (or
// periodic images). Every particle carries a stable global id (`gid`) that
// never changes: contact history, output ordering and migration are keyed by
// it, never by the local index (which changes at every sort and migration).
//
// Which fields travel in which communication phase (LAMMPS AtomVec style):
//   border/forward (every step, to ghosts): x, v, omega      (+ q when shaped)
//   border only (once per rebuild):        gid, material, radius, mass
//                                          (+ shape, L, inverse inertia)
//   exchange (migration at rebuild):       everything owned, plus the
//                                          per-particle contact history
//
// Non-spherical particles (rigid bodies: multi-sphere clumps, ellipsoids)
// add an orientation, a world-frame angular momentum and the inverse
// principal moments of inertia. Those arrays exist only when `shaped` is
// set (on every rank alike), so a scene of spheres carries and sends
// nothing for them. For a shaped particle `radius` is its bounding radius
// (neighbour search and ghost width) and `inv_inertia` is unused.
#include <cstdint>
#include <vector>

#include "core/vec.hpp"

namespace seeddem {

struct Particles {
  std::size_t n_local = 0;
  std::size_t n_ghost = 0;

  std::vector<std::int64_t> gid;
  std::vector<int> material;
  std::vector<double> radius;
  std::vector<double> mass;
  std::vector<double> inv_mass;
  std::vector<double> inv_inertia;  // sphere: 1 / (2/5 m r^2)
  std::vector<Vec3> x;
  std::vector<Vec3> v;
  std::vector<Vec3> omega;
  std::vector<Vec3> f;
  std::vector<Vec3> torque;

  // Rigid bodies (only sized when `shaped`).
  bool shaped = false;
  std::vector<int> shape;              // index into the ShapeTable, -1: sphere
  std::vector<Quat> q;                 // body -> world rotation
  std::vector<Vec3> angmom;            // world-frame angular momentum
  std::vector<Vec3> inv_inertia_body;  // inverse principal moments

  std::size_t size() const { return n_local + n_ghost; }

  // Reserves capacity so the step loop never reallocates.
  void reserve(std::size_t n);
  // Resizes every per-particle array to n entries (new entries zeroed).
  void resize(std::size_t n);
  // Appends one owned particle (only valid while n_ghost == 0).
  std::size_t add_sphere(std::int64_t id, int mat, double r, double density, const Vec3& pos,
                         const Vec3& vel = Vec3::Zero());
  // Appends one owned rigid body of shape `shape` (sets `shaped`): mass and
  // principal inertia are the body's (not the sum of its sub-spheres').
  std::size_t add_body(std::int64_t id, int mat, int shape_index, double bounding_radius,
                       double mass, const Vec3& principal_inertia, const Vec3& pos,
                       const Quat& orientation, const Vec3& vel = Vec3::Zero());
  // Switches the rigid-body arrays on (existing particles become spheres).
  void enable_shapes();
  // Copies particle src into slot dst (all fields).
  void copy(std::size_t src, std::size_t dst);
  // Reorders the owned particles: new slot k holds old particle order[k]
  // (order is a permutation of [0, n_local); only valid without ghosts).
  void permute(const std::vector<int>& order);
  // Drops all ghosts.
  void clear_ghosts() {
    n_ghost = 0;
    resize(n_local);
  }
};

}  // namespace seeddem
