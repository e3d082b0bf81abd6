#pragma once
// Time spent inside MPI, by phase of the SeedDEM step, measured through the
// MPI profiling interface (PMPI): the benchmark executables define
// MPI_Sendrecv, MPI_Allreduce, MPI_Alltoall(v) and MPI_Waitall, which time the
// call and forward it to PMPI_*. The engine is not touched, so the figures
// are those of the production code path.
//
// Phases, told apart by the call and, for MPI_Sendrecv, by the tag the slab
// decomposition uses (src/parallel/slab_decomposition.cpp: tag 3 = forward(),
// the per-step halo replay; tags 1, 2 = borders() at a rebuild):
//   halo_forward   every step: ghost x, v, omega to the two neighbours
//                  (and every MPI_Waitall: the overlapped forward, the rcb
//                  plans; rcb's borders() at rebuilds too)
//   halo_borders   at rebuilds: new ghost lists
//   migrate        at rebuilds: MPI_Alltoall(v) of exchange()
//   allreduce      every step: the rebuild vote (Decomposition::any), plus
//                  load-balance histograms and global sums
// A blocking call's time includes waiting for the partner: on 2 ranks most
// of `allreduce` is the faster rank waiting for the slower one (load
// imbalance), not data transfer.
#include <array>

namespace seeddem::bench {

enum class MpiPhase { halo_forward, halo_borders, migrate, allreduce, count };
constexpr std::array<const char*, 4> kMpiPhaseNames = {"halo_forward", "halo_borders", "migrate",
                                                       "allreduce"};

struct MpiPhaseTotals {
  std::array<double, 4> seconds{};
  std::array<long long, 4> calls{};
  double total_seconds() const { return seconds[0] + seconds[1] + seconds[2] + seconds[3]; }
};

// Totals accumulated since the last reset (this rank).
MpiPhaseTotals mpi_phase_totals();
void reset_mpi_phase_totals();

}  // namespace seeddem::bench
