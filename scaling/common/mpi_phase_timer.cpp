#include "mpi_phase_timer.hpp"

#include <mpi.h>

// PMPI interposition: these definitions take precedence over the weak
// MPI_* symbols of libmpi for every caller in the executable (the engine's
// static libraries included). Signatures are those of Open MPI's mpi.h.

namespace seeddem::bench {
namespace {
MpiPhaseTotals g_totals;

// Tag of SlabDecomposition::forward()'s MPI_Sendrecv (see the header).
constexpr int kForwardTag = 3;

struct Scope {
  MpiPhase phase;
  double t0 = PMPI_Wtime();
  explicit Scope(MpiPhase p) : phase(p) {}
  ~Scope() {
    const auto k = static_cast<std::size_t>(phase);
    g_totals.seconds[k] += PMPI_Wtime() - t0;
    ++g_totals.calls[k];
  }
};
}  // namespace

MpiPhaseTotals mpi_phase_totals() { return g_totals; }
void reset_mpi_phase_totals() { g_totals = MpiPhaseTotals{}; }

}  // namespace seeddem::bench

using seeddem::bench::MpiPhase;
using seeddem::bench::Scope;

extern "C" {

int MPI_Sendrecv(const void* sendbuf, int sendcount, MPI_Datatype sendtype, int dest, int sendtag,
                 void* recvbuf, int recvcount, MPI_Datatype recvtype, int source, int recvtag,
                 MPI_Comm comm, MPI_Status* status) {
  Scope s(sendtag == seeddem::bench::kForwardTag ? MpiPhase::halo_forward : MpiPhase::halo_borders);
  return PMPI_Sendrecv(sendbuf, sendcount, sendtype, dest, sendtag, recvbuf, recvcount, recvtype,
                       source, recvtag, comm, status);
}

int MPI_Allreduce(const void* sendbuf, void* recvbuf, int count, MPI_Datatype datatype, MPI_Op op,
                  MPI_Comm comm) {
  Scope s(MpiPhase::allreduce);
  return PMPI_Allreduce(sendbuf, recvbuf, count, datatype, op, comm);
}

int MPI_Alltoall(const void* sendbuf, int sendcount, MPI_Datatype sendtype, void* recvbuf,
                 int recvcount, MPI_Datatype recvtype, MPI_Comm comm) {
  Scope s(MpiPhase::migrate);
  return PMPI_Alltoall(sendbuf, sendcount, sendtype, recvbuf, recvcount, recvtype, comm);
}

int MPI_Alltoallv(const void* sendbuf, const int sendcounts[], const int sdispls[],
                  MPI_Datatype sendtype, void* recvbuf, const int recvcounts[], const int rdispls[],
                  MPI_Datatype recvtype, MPI_Comm comm) {
  Scope s(MpiPhase::migrate);
  return PMPI_Alltoallv(sendbuf, sendcounts, sdispls, sendtype, recvbuf, recvcounts, rdispls,
                        recvtype, comm);
}

// The overlapped forward (forward_begin/end) and the rcb plans use
// non-blocking point-to-point: the wait is where their time goes, booked
// to the per-step forward (rcb's borders() at rebuilds land here too).
int MPI_Waitall(int count, MPI_Request requests[], MPI_Status statuses[]) {
  Scope s(MpiPhase::halo_forward);
  return PMPI_Waitall(count, requests, statuses);
}

}  // extern "C"
