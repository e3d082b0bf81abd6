#pragma once
// Recursive coordinate bisection (simulation.decomposition: rcb): the ranks
// are split in two halves, the domain is cut across the axis along which
// the particles spread widest at the particle-count quantile of the halves,
// and each half recurses, so any rank count tiles any domain with boxes of
// about equal particle count (LAMMPS's comm_style tiled + balance rcb). It
// serves the rank counts slabs cannot: slabs stop at about one ghost layer
// per rank along the longest side (190 ranks for the 700 mm tray).
//
// Communication plans (Cabana Halo style), built at borders():
//   - every rank holds every box (the tree is computed identically on all
//     ranks from globally reduced histograms);
//   - a link (rank r, shift s) exists when this rank's box shifted by s
//     comes within the ghost width of r's box; s is 0 or +-L on periodic
//     axes, so periodic images (also of one's own particles) are links
//     like any other, corners included;
//   - an owned particle is sent on a link when x + s lies within the ghost
//     width of r's box; the messages go by point-to-point to the linked
//     ranks only (Isend/Irecv), ghost slots in source-rank order;
//   - forward() replays the plan for x, v, omega (+ q).
// Boxes at a non-periodic domain face extend to infinity for ownership and
// ghosts, so a particle just outside the domain still has one owner.
// Migration is pack::migrate with the tree as owner lookup.
#include <vector>

#include "parallel/decomposition.hpp"

namespace seeddem {

class RcbDecomposition final : public Decomposition {
 public:
  RcbDecomposition(MPI_Comm comm, const DomainBox& box);
  DomainBox subdomain() const override { return boxes_[rank_]; }
  void balance(const Particles& p) override;
  void exchange(Particles& p, HistoryStore& pair_history, HistoryStore& wall_history) override;
  void borders(Particles& p, double ghost_width) override;
  void forward(Particles& p) override;
  void forward_begin(Particles& p) override;
  void forward_end(Particles& p) override;
  std::string describe() const override;

  int owner_of(const Vec3& x) const;
  // Every rank's box (clipped to the domain), by rank.
  const std::vector<DomainBox>& boxes() const { return boxes_; }
  // Ranks this rank sends ghosts to / receives ghosts from (itself when it
  // makes periodic images of its own particles).
  std::size_t send_peers() const { return out_.size(); }
  std::size_t recv_peers() const { return in_.size(); }

 private:
  // A tree node: a leaf holds a rank; an inner node cuts `axis` at `cut`
  // (x < cut: child lo).
  struct Node {
    int axis = -1;
    double cut = 0;
    int lo = -1, hi = -1;
    int rank = -1;
  };
  std::vector<Node> tree_;
  std::vector<DomainBox> boxes_;
  // Splits ranks [r0, r1) geometrically (before any particle is known).
  int build_uniform(int r0, int r1, const DomainBox& b);
  void collect_boxes();

  // Ghost plan. A link sends owned particles within `region` (in this
  // rank's coordinates) to `rank`, shifted by `shift`.
  struct Link {
    int rank;
    Vec3 shift, lo, hi;
    std::vector<int> idx;
  };
  std::vector<Link> links_;  // by destination rank, then shift
  struct Peer {
    int rank;
    std::size_t first, end;  // links_ range (send side) or ghost slots (receive side)
  };
  std::vector<Peer> out_, in_;
  std::vector<std::vector<double>> sbuf_, rbuf_;
  std::vector<MPI_Request> requests_;
  bool forward_pending_ = false;
  // The shifts s for which box a shifted by s comes within w of box b.
  std::vector<Vec3> shifts_between(int a, int b, double w) const;
  DomainBox extended(int r) const;
  void post_forward(Particles& p);
  void finish_forward(Particles& p);
};

}  // namespace seeddem
