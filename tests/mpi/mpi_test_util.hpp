#pragma once
// Helpers shared by the MPI tests: gather per-particle state from all ranks
// of a communicator, keyed by global id (so runs on different rank counts
// can be compared particle by particle).
#include <mpi.h>

#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "engine/simulation.hpp"

namespace seeddem::test {

// Every owned particle's W doubles, from get(i, out) for local slot i, on
// every rank of comm, keyed by gid. A gid owned twice keeps one entry (the
// map size then shows the duplicate).
template <int W, class Get>
std::map<std::int64_t, std::array<double, W>> gather_owned(const Simulation& s, MPI_Comm comm,
                                                           Get get) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  std::vector<double> mine;
  mine.reserve(s.particles.n_local * (W + 1));
  for (std::size_t i = 0; i < s.particles.n_local; ++i) {
    mine.push_back(static_cast<double>(s.particles.gid[i]));
    std::array<double, W> v{};
    get(i, v);
    mine.insert(mine.end(), v.begin(), v.end());
  }
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(size), disp(size);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  int tot = 0;
  for (int r = 0; r < size; ++r) disp[r] = tot, tot += counts[r];
  std::vector<double> all(tot);
  MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), disp.data(), MPI_DOUBLE,
                 comm);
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

}  // namespace seeddem::test
