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
// domain along one axis over the ranks; RcbDecomposition cuts it
// recursively into boxes (any rank count).
//
// Periodic axes (DomainBox::periodic): an owned particle is wrapped back
// into the box at every rebuild (wrap()), and the ghost layer includes
// images shifted by the box length. Along the slab axis the slabs form a
// ring (the first and last slab are neighbours, the ghosts they send are
// shifted); along an axis a rank holds whole, it makes the images of its
// own particles and ghosts itself (PeriodicImages), after the ring, so
// edge and corner images exist. Forces on images are computed on the side
// of the owned particle, as for any ghost ("newton off").
#include <mpi.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "neighbor/neighbor_list.hpp"

namespace seeddem {

struct DomainBox {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  std::array<bool, 3> periodic{false, false, false};
  bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }
};

// Ghost images of particles across the periodic faces of axes a rank holds
// whole: a plan (source slot, shift) built at borders(), replayed by
// forward(). Images are made axis by axis from every particle present so
// far (owned, ghosts, earlier images), so a corner gets its image too.
class PeriodicImages {
 public:
  void clear() { src_.clear(), shift_.clear(); }
  // Appends images (as ghosts) for the axes with axes[d] set.
  void build(Particles& p, const DomainBox& box, const std::array<bool, 3>& axes, double width);
  // Copies the state of each image's source, shifted, in build order.
  void forward(Particles& p) const;
  std::size_t size() const { return src_.size(); }

 private:
  std::size_t first_ = 0;  // slot of the first image
  std::vector<int> src_;
  std::vector<Vec3> shift_;
};

class Decomposition {
 public:
  Decomposition(MPI_Comm comm, const DomainBox& box);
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
  // forward() in two halves, so that work on owned particles only (pairs
  // between owned particles) can run while the ghost states travel:
  // forward_begin() posts the messages, forward_end() waits and fills the
  // ghosts; in between, ghost states are stale and p must not be resized.
  // The ghosts end up bitwise as forward() leaves them. Default: all in
  // forward_end().
  virtual void forward_begin(Particles& p) { (void)p; }
  virtual void forward_end(Particles& p) { forward(p); }
  virtual std::string describe() const = 0;
  // Wraps owned positions on periodic axes back into the box (at a
  // rebuild, before exchange(): the neighbour-list skin check uses the
  // positions since the last rebuild, so they must not jump in between).
  // Returns the sum of mass x shift over the wrapped particles (the energy
  // ledger takes the potential-energy jump of a wrap along gravity out).
  Vec3 wrap(Particles& p) const;
  const DomainBox& box() const { return box_; }
  // Load imbalance max/mean of owned particles (1 on one rank).
  double imbalance(const Particles& p) const;

  // Contact-history keys are particle gids shifted left by this many bits
  // (rigid bodies key springs by sub-sphere: body gid << shift | k).
  void set_history_key_shift(int shift) { key_shift_ = shift; }
  // Load balance (simulation.balance): rebalance when max/mean owned
  // particles exceeds `threshold`, looked at every `interval`-th rebuild
  // (the first, at setup, always).
  void set_balance(double threshold, int interval) {
    balance_threshold_ = threshold;
    balance_interval_ = interval < 1 ? 1 : interval;
  }

  bool any(bool local) const;
  double max(double local) const;
  double sum(double local) const;
  long long sum(long long local) const;

 protected:
  MPI_Comm comm_;
  DomainBox box_;
  int rank_ = 0, size_ = 1;
  int key_shift_ = 0;
  double balance_threshold_ = 1.05;
  int balance_interval_ = 1;
  long long balance_calls_ = 0;
  PeriodicImages images_;
};

// One rank: no migration; ghosts only as periodic images.
class SerialDecomposition final : public Decomposition {
 public:
  SerialDecomposition(MPI_Comm comm, const DomainBox& box) : Decomposition(comm, box) {}
  DomainBox subdomain() const override { return box_; }
  void exchange(Particles&, HistoryStore&, HistoryStore&) override {}
  void borders(Particles& p, double width) override;
  void forward(Particles& p) override { images_.forward(p); }
  std::string describe() const override;
};

// Factory: serial on one rank; otherwise `kind` "slab" (slabs along the
// longest axis, SlabDecomposition) or "rcb" (recursive coordinate
// bisection, RcbDecomposition). Throws std::invalid_argument when slabs
// cannot tile the domain at least `min_width` thick (the message names the
// largest count), when a periodic axis is shorter than two ghost layers (a
// particle would meet its own image), or for an unknown kind.
std::unique_ptr<Decomposition> make_decomposition(MPI_Comm comm, const DomainBox& box,
                                                  double min_width,
                                                  const std::string& kind = "slab");

}  // namespace seeddem
