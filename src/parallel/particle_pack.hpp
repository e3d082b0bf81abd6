#pragma once
// The records particles travel in between ranks, shared by every
// decomposition: the border record (what a ghost needs), the forward record
// (what changes every step) and migration (an owned particle and the
// contact-history records that go with it). Rigid bodies (Particles::shaped)
// add shape, q, L and the inverse principal moments to the border record and
// q to the forward record; sphere scenes send none of it.
#include <mpi.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "core/particles.hpp"
#include "neighbor/neighbor_list.hpp"

namespace seeddem::pack {

int border_doubles(const Particles& p);
int forward_doubles(const Particles& p);

// Appends particle i's border record, its position shifted by `shift`.
void border(std::vector<double>& b, const Particles& p, std::size_t i,
            const Vec3& shift = Vec3::Zero());
void unpack_border(const double* d, Particles& p, std::size_t i);
// Appends the forward records (x + shift, v, omega, and q when shaped) of
// the particles list[0 .. n) to b: one resize, then plain stores (this runs
// every step for every ghost).
void forward(std::vector<double>& b, const Particles& p, const int* list, std::size_t n,
             const Vec3& shift);
// Fills slots base .. base + n from n forward records.
void unpack_forward(const double* d, Particles& p, std::size_t base, std::size_t n);

// Moves every owned particle whose owner_of(x) is another rank to that rank
// (Alltoallv), with force, torque and the contact-history records keyed by
// it (pair records go to the owners of both particles; rigid-body
// sub-sphere keys are body gid << key_shift | k). Keeps the relative order
// of the particles that stay and appends the arrivals in rank order; drops
// the ghosts.
void migrate(MPI_Comm comm, Particles& p, HistoryStore& pair_history, HistoryStore& wall_history,
             int key_shift, const std::function<int(const Vec3&)>& owner_of);

}  // namespace seeddem::pack
