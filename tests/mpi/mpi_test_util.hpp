#pragma once
// Helpers shared by the MPI tests: gather per-particle state from all ranks
// of a communicator, keyed by global id (so runs on different rank counts
// can be compared particle by particle), and the pieces of the vibrated
// seed beds most of them run.
#include <mpi.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include "engine/simulation.hpp"

namespace seeddem::test {

// Every rank's `mine`, concatenated in rank order, on every rank of comm.
inline std::vector<double> allgather(const std::vector<double>& mine, MPI_Comm comm) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(size), disp(size);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  int tot = 0;
  for (int r = 0; r < size; ++r) disp[r] = tot, tot += counts[r];
  std::vector<double> all(tot);
  MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), disp.data(), MPI_DOUBLE,
                 comm);
  return all;
}

// Every owned particle's W doubles, from get(i, out) for local slot i, on
// every rank of comm, keyed by gid. A gid owned twice keeps one entry (the
// map size then shows the duplicate).
template <int W, class Get>
std::map<std::int64_t, std::array<double, W>> gather_owned(const Simulation& s, MPI_Comm comm,
                                                           Get get) {
  std::vector<double> mine;
  mine.reserve(s.particles.n_local * (W + 1));
  for (std::size_t i = 0; i < s.particles.n_local; ++i) {
    mine.push_back(static_cast<double>(s.particles.gid[i]));
    std::array<double, W> v{};
    get(i, v);
    mine.insert(mine.end(), v.begin(), v.end());
  }
  const std::vector<double> all = allgather(mine, comm);
  const int tot = static_cast<int>(all.size());
  std::map<std::int64_t, std::array<double, W>> out;
  for (int k = 0; k + W < tot + 1; k += W + 1) {
    std::array<double, W> v;
    for (int d = 0; d < W; ++d) v[d] = all[k + 1 + d];
    out[static_cast<std::int64_t>(all[k])] = v;
  }
  return out;
}

// Positions of all owned particles, keyed by gid.
inline std::map<std::int64_t, Vec3> gather_positions(const Simulation& s, MPI_Comm comm) {
  const auto raw = gather_owned<3>(s, comm, [&](std::size_t i, std::array<double, 3>& v) {
    for (int d = 0; d < 3; ++d) v[d] = s.particles.x[i][d];
  });
  std::map<std::int64_t, Vec3> out;
  for (const auto& [id, v] : raw) out[id] = Vec3(v[0], v[1], v[2]);
  return out;
}

// Vibrated seed beds: 1.8 mm seeds softened to E = 5 MPa on aluminium
// (paper 000's friction and restitution), 0.2 x the Rayleigh step, skin
// 0.5 R.
constexpr double kSeedRadius = 0.0018;

inline MaterialTable seed_bed_materials() {
  MaterialTable mats;
  mats.add_material({"seed", 1080, 5e6, 0.25});
  mats.add_material({"al", 2810, 7.17e10, 0.33});
  mats.set_interaction(0, 0, {0.48, 0.42, 0.0});
  mats.set_interaction(0, 1, {0.32, 0.48, 0.0});
  return mats;
}

inline SimulationConfig seed_bed_config(const Vec3& lo, const Vec3& hi) {
  SimulationConfig cfg;
  cfg.dt = 0.2 * rayleigh_time_step(kSeedRadius, 1080, 5e6, 0.25);
  cfg.skin = 0.5 * kSeedRadius;
  cfg.domain.lo = lo;
  cfg.domain.hi = hi;
  return cfg;
}

// The bottom: a rectangle at z = 0 vibrating at 11 Hz, 4 mm along `direction`.
inline Wall vibrating_bottom(double half_x, double half_y, const Vec3& direction) {
  Wall bottom;
  bottom.name = "bottom";
  bottom.material = 1;
  bottom.facets.push_back(
      make_rectangle(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), half_x, half_y));
  bottom.motion.translation = MotionLaw::Translation::sine;
  bottom.motion.amplitude = 0.004;
  bottom.motion.frequency = 11;
  bottom.motion.direction = direction.normalized();
  return bottom;
}

// Fixed side walls of a box (x and y faces, open top and bottom) of `al`
// (material 1), from lo to hi.
inline Wall box_sides(const Vec3& lo, const Vec3& hi) {
  Wall sides;
  sides.name = "sides";
  sides.material = 1;
  sides.facets = make_box_facets(lo, hi, kXmin | kXmax | kYmin | kYmax);
  return sides;
}

// d with each periodic component brought to its nearest image.
inline Vec3 min_image(Vec3 d, const DomainBox& box) {
  for (int k = 0; k < 3; ++k)
    if (box.periodic[k])
      d[k] -= (box.hi[k] - box.lo[k]) * std::round(d[k] / (box.hi[k] - box.lo[k]));
  return d;
}

// n seeds on rank 0 in an nx x ny lattice at 4 mm pitch from `first`,
// layer on layer, with a small x jitter by id (so the bed is not a crystal).
inline void fill_seed_lattice(Simulation& sim, MPI_Comm comm, int n, int nx, int ny,
                              const Vec3& first, const Vec3& velocity) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0) return;
  for (int id = 0, k = 0; id < n; ++k)
    for (int j = 0; j < ny && id < n; ++j)
      for (int i = 0; i < nx && id < n; ++i, ++id)
        sim.particles.add_sphere(id, 0, kSeedRadius, 1080,
                                 Vec3(first.x() + 0.004 * i + 1e-5 * (id % 7),
                                      first.y() + 0.004 * j, first.z() + 0.004 * k),
                                 velocity);
}

}  // namespace seeddem::test
