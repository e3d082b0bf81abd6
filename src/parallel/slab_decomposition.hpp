#pragma once
// Domain decomposition into slabs along one axis (the domain's longest), with
// cuts placed by particle count (load balance) and ghost layers exchanged
// with the two neighbouring slabs. A slab is never thinner than the ghost
// layer, so ghosts only ever come from the immediate neighbours.
//
// Communication is a plan (Cabana Halo style): borders() records which
// owned particles are copied to which neighbour; forward() replays it every
// step for positions and velocities, both directions' messages in flight
// at once. exchange() migrates by Alltoallv to
// the rank owning each particle's position, with the contact-history
// records of the particles that move. A periodic slab axis makes the slabs
// a ring; other periodic axes get images on each rank (PeriodicImages).
#include <vector>

#include "parallel/decomposition.hpp"

namespace seeddem {

class SlabDecomposition final : public Decomposition {
 public:
  SlabDecomposition(MPI_Comm comm, const DomainBox& box, double min_width);
  DomainBox subdomain() const override;
  void balance(const Particles& p) override;
  void exchange(Particles& p, HistoryStore& pair_history, HistoryStore& wall_history) override;
  void borders(Particles& p, double ghost_width) override;
  void forward(Particles& p) override;
  void forward_begin(Particles& p) override;
  void forward_end(Particles& p) override;
  std::string describe() const override;
  int axis() const { return axis_; }
  const std::vector<double>& cuts() const { return cuts_; }

 private:
  int axis_ = 0;
  double min_width_ = 0;
  std::vector<double> cuts_;  // size + 1 values
  int owner_of(double coord) const;
  // Forward plan: owned indices sent left/right, ghost counts received.
  std::vector<int> send_left_, send_right_;
  std::size_t recv_left_ = 0, recv_right_ = 0;
  void pack_forward(std::vector<double>& out, const Particles& p, const std::vector<int>& list,
                    double shift) const;
  // forward_begin/end: one buffer per direction, both sweeps in flight at
  // once (distinct tags: on a 2-rank ring left and right are one rank).
  std::vector<double> sbuf_dir_[2], rbuf_dir_[2];
  MPI_Request requests_[4];
  bool forward_pending_ = false;
  // Neighbour ranks (MPI_PROC_NULL at a non-periodic end) and the shift
  // along the axis of the ghosts sent to them (+-length across the
  // periodic seam, else 0).
  int left() const;
  int right() const;
  double left_shift() const;
  double right_shift() const;
};

}  // namespace seeddem
