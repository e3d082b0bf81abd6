#pragma once
// Small builders for the verification tests: one or two spheres, a wall,
// no gravity unless asked, a large domain.
#include <mpi.h>

#include <memory>

#include "core/clump_fill.hpp"
#include "core/rigid_body.hpp"
#include "engine/simulation.hpp"

namespace seeddem::test {

struct Mat {
  double E, nu, rho;
};

inline MaterialTable two_materials(const Mat& particle, const Mat& wall, double e, double mu,
                                   double mu_wall = -1, double e_wall = -1) {
  MaterialTable t;
  t.add_material({"p", particle.rho, particle.E, particle.nu});
  t.add_material({"w", wall.rho, wall.E, wall.nu});
  t.set_interaction(0, 0, {mu, e, 0.0});
  t.set_interaction(0, 1, {mu_wall < 0 ? mu : mu_wall, e_wall < 0 ? e : e_wall, 0.0});
  return t;
}

inline std::unique_ptr<Simulation> make_sim(const MaterialTable& mats, double dt,
                                            const Vec3& gravity = Vec3::Zero(),
                                            double half_size = 1.0, double skin = -1) {
  SimulationConfig cfg;
  cfg.dt = dt;
  cfg.gravity = gravity;
  cfg.domain.lo = Vec3::Constant(-half_size);
  cfg.domain.hi = Vec3::Constant(half_size);
  cfg.skin = skin;
  auto sim = std::make_unique<Simulation>(MPI_COMM_WORLD, cfg, mats);
  return sim;
}

// A static infinite plane wall through `point` with normal `n`.
inline Wall plane_wall(const Vec3& point, const Vec3& n, int material = 1) {
  Wall w;
  w.name = "plane";
  w.material = material;
  w.facets.push_back(make_plane(point, n));
  return w;
}

// Hertz effective modulus of two materials.
inline double e_star(const Mat& a, const Mat& b) {
  return 1.0 / ((1 - a.nu * a.nu) / a.E + (1 - b.nu * b.nu) / b.E);
}

// The Rayleigh time step of a sphere of radius r of material m.
inline double rayleigh(double r, const Mat& m) { return rayleigh_time_step(r, m.rho, m.E, m.nu); }

// Shapes for the rigid-body tests: a clump fitted to `axes`, or the true
// ellipsoid (appended to sim.shapes; index = its position).
inline Shape clump_shape(const Vec3& axes, int k, ClumpMethod method = ClumpMethod::chain) {
  const ClumpTemplate t = fill_ellipsoid(axes, k, method);
  Shape s;
  s.kind = ShapeKind::multisphere;
  s.axes = axes;
  s.spheres = t.spheres;
  s.bounding_radius = t.bounding_radius;
  s.volume = ellipsoid_volume(axes);
  return s;
}
inline void add_ellipsoid_shape(Simulation& sim, const Vec3& axes) {
  Shape s;
  s.kind = ShapeKind::ellipsoid;
  s.axes = axes;
  s.bounding_radius = axes.maxCoeff();
  s.volume = ellipsoid_volume(axes);
  sim.shapes.shapes.push_back(s);
}

// One rigid body of shape `shape` and density rho (material 0), the
// ellipsoid's mass and inertia, initial spin omega (world frame).
inline std::size_t add_body(Simulation& sim, std::int64_t gid, double rho, const Vec3& x,
                            const Quat& q, const Vec3& v, const Vec3& omega = Vec3::Zero(),
                            int shape = 0) {
  const Shape& s = sim.shapes.shapes[shape];
  const double m = rho * s.volume;
  const std::size_t i = sim.particles.add_body(gid, 0, shape, s.bounding_radius, m,
                                               ellipsoid_principal_inertia(m, s.axes), x, q, v);
  sim.particles.angmom[i] = angular_momentum(q, omega, sim.particles.inv_inertia_body[i]);
  return i;
}

// Total linear momentum P and angular momentum about the origin L (orbital
// + the bodies' own) of the owned rigid bodies.
inline void body_momenta(const Particles& p, Vec3& P, Vec3& L) {
  P.setZero();
  L.setZero();
  for (std::size_t i = 0; i < p.n_local; ++i) {
    P += p.mass[i] * p.v[i];
    L += p.x[i].cross(p.mass[i] * p.v[i]) + p.angmom[i];
  }
}

}  // namespace seeddem::test
