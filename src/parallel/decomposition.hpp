#pragma once
// How the engine talks to other ranks. The engine calls these at fixed
// points of the step (LAMMPS Comm vocabulary):
//   exchange()  at a rebuild: owned particles that left this subdomain move
//               to their new owner with their contact history;
//   borders()   at a rebuild: ghost copies of particles within `ghost_width`
//               of a neighbour's subdomain are sent and the send lists kept
//               (a plan, Cabana Halo style);
//   forward()   every step: the plan is replayed for positions/velocities.
// SerialDecomposition is the one-rank case; SlabDecomposition splits the
// domain along one axis over the ranks.
#include <mpi.h>

#include <memory>
#include <string>

#include "core/particles.hpp"
#include "neighbor/neighbor_list.hpp"

namespace seeddem {

struct DomainBox {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
};

class Decomposition {
 public:
  explicit Decomposition(MPI_Comm comm);
  virtual ~Decomposition() = default;
  int rank() const { return rank_; }
  int size() const { return size_; }
  MPI_Comm comm() const { return comm_; }

  // This rank's subdomain (particles with x inside it are owned here).
  virtual DomainBox subdomain() const = 0;
  // Places cuts by particle count (load balance); called before exchange().
  virtual void balance(const Particles& p) { (void)p; }
  virtual void exchange(Particles& p, HistoryStore& pair_history, HistoryStore& wall_history) = 0;
  virtual void borders(Particles& p, double ghost_width) = 0;
  virtual void forward(Particles& p) = 0;
  virtual std::string describe() const = 0;
  // Load imbalance max/mean of owned particles (1 on one rank).
  double imbalance(const Particles& p) const;

  // Contact-history keys are particle gids shifted left by this many bits
  // (rigid bodies key springs by sub-sphere: body gid << shift | k).
  void set_history_key_shift(int shift) { key_shift_ = shift; }

  bool any(bool local) const;
  double max(double local) const;
  double sum(double local) const;
  long long sum(long long local) const;

 protected:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  int key_shift_ = 0;
};

// One rank: no ghosts, no migration.
class SerialDecomposition final : public Decomposition {
 public:
  SerialDecomposition(MPI_Comm comm, const DomainBox& box) : Decomposition(comm), box_(box) {}
  DomainBox subdomain() const override { return box_; }
  void exchange(Particles&, HistoryStore&, HistoryStore&) override {}
  void borders(Particles& p, double) override { p.clear_ghosts(); }
  void forward(Particles&) override {}
  std::string describe() const override { return "serial (1 rank)"; }

 private:
  DomainBox box_;
};

// Factory: serial on one rank, slabs along the longest axis otherwise.
// Throws std::invalid_argument when the ranks cannot tile the domain with
// slabs at least `min_width` thick (the message names the largest count).
std::unique_ptr<Decomposition> make_decomposition(MPI_Comm comm, const DomainBox& box,
                                                  double min_width);

}  // namespace seeddem
