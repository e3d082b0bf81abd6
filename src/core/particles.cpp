#include "core/particles.hpp"

#include <algorithm>
#include <numbers>

namespace seeddem {

void Particles::reserve(std::size_t n) {
  gid.reserve(n);
  material.reserve(n);
  radius.reserve(n);
  mass.reserve(n);
  inv_mass.reserve(n);
  inv_inertia.reserve(n);
  x.reserve(n);
  v.reserve(n);
  omega.reserve(n);
  f.reserve(n);
  torque.reserve(n);
  if (shaped) {
    shape.reserve(n);
    q.reserve(n);
    angmom.reserve(n);
    inv_inertia_body.reserve(n);
  }
}

void Particles::resize(std::size_t n) {
  gid.resize(n, -1);
  material.resize(n, 0);
  radius.resize(n, 0.0);
  mass.resize(n, 0.0);
  inv_mass.resize(n, 0.0);
  inv_inertia.resize(n, 0.0);
  x.resize(n, Vec3::Zero());
  v.resize(n, Vec3::Zero());
  omega.resize(n, Vec3::Zero());
  f.resize(n, Vec3::Zero());
  torque.resize(n, Vec3::Zero());
  if (shaped) {
    shape.resize(n, -1);
    q.resize(n, Quat::Identity());
    angmom.resize(n, Vec3::Zero());
    inv_inertia_body.resize(n, Vec3::Zero());
  }
}

void Particles::enable_shapes() {
  if (shaped) return;
  shaped = true;
  resize(size());
}

std::size_t Particles::add_body(std::int64_t id, int mat, int shape_index, double bounding_radius,
                                double m, const Vec3& principal_inertia, const Vec3& pos,
                                const Quat& orientation, const Vec3& vel) {
  enable_shapes();
  const std::size_t i = n_local++;
  resize(n_local);
  gid[i] = id;
  material[i] = mat;
  radius[i] = bounding_radius;
  mass[i] = m;
  inv_mass[i] = 1.0 / m;
  inv_inertia[i] = 0.0;  // bodies use inv_inertia_body
  x[i] = pos;
  v[i] = vel;
  shape[i] = shape_index;
  q[i] = orientation.normalized();
  angmom[i].setZero();
  inv_inertia_body[i] = principal_inertia.cwiseInverse();
  return i;
}

std::size_t Particles::add_sphere(std::int64_t id, int mat, double r, double density,
                                  const Vec3& pos, const Vec3& vel) {
  const std::size_t i = n_local++;
  resize(n_local);
  gid[i] = id;
  material[i] = mat;
  radius[i] = r;
  mass[i] = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  inv_mass[i] = 1.0 / mass[i];
  inv_inertia[i] = 1.0 / (0.4 * mass[i] * r * r);
  x[i] = pos;
  v[i] = vel;
  return i;
}

void Particles::copy(std::size_t s, std::size_t d) {
  gid[d] = gid[s];
  material[d] = material[s];
  radius[d] = radius[s];
  mass[d] = mass[s];
  inv_mass[d] = inv_mass[s];
  inv_inertia[d] = inv_inertia[s];
  x[d] = x[s];
  v[d] = v[s];
  omega[d] = omega[s];
  f[d] = f[s];
  torque[d] = torque[s];
  if (shaped) {
    shape[d] = shape[s];
    q[d] = q[s];
    angmom[d] = angmom[s];
    inv_inertia_body[d] = inv_inertia_body[s];
  }
}

namespace {
template <class T>
void apply(std::vector<T>& a, const std::vector<int>& order, std::vector<T>& scratch) {
  scratch.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = a[order[k]];
  std::copy(scratch.begin(), scratch.end(), a.begin());
}
}  // namespace

void Particles::permute(const std::vector<int>& order) {
  std::vector<double> sd;
  std::vector<Vec3> sv;
  std::vector<std::int64_t> sg;
  std::vector<int> si;
  apply(gid, order, sg);
  apply(material, order, si);
  apply(radius, order, sd);
  apply(mass, order, sd);
  apply(inv_mass, order, sd);
  apply(inv_inertia, order, sd);
  apply(x, order, sv);
  apply(v, order, sv);
  apply(omega, order, sv);
  apply(f, order, sv);
  apply(torque, order, sv);
  if (shaped) {
    std::vector<Quat> sq;
    apply(shape, order, si);
    apply(q, order, sq);
    apply(angmom, order, sv);
    apply(inv_inertia_body, order, sv);
  }
}

}  // namespace seeddem
