#include "parallel/slab_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "parallel/particle_pack.hpp"

namespace seeddem {

SlabDecomposition::SlabDecomposition(MPI_Comm comm, const DomainBox& box, double min_width)
    : Decomposition(comm, box), min_width_(min_width) {
  const Vec3 ext = box.hi - box.lo;
  ext.maxCoeff(&axis_);
  cuts_.resize(size_ + 1);
  for (int r = 0; r <= size_; ++r) cuts_[r] = box.lo[axis_] + ext[axis_] * r / size_;
}

DomainBox SlabDecomposition::subdomain() const {
  DomainBox s = box_;
  s.lo[axis_] = cuts_[rank_];
  s.hi[axis_] = cuts_[rank_ + 1];
  return s;
}

std::string SlabDecomposition::describe() const {
  std::ostringstream o;
  o << size_ << " slabs along "
    << "xyz"[axis_] << ", cuts";
  for (double c : cuts_) o << ' ' << c;
  if (box_.any_periodic()) {
    o << ", periodic in";
    for (int d = 0; d < 3; ++d)
      if (box_.periodic[d]) o << ' ' << "xyz"[d];
  }
  return o.str();
}

int SlabDecomposition::left() const {
  if (rank_ > 0) return rank_ - 1;
  return box_.periodic[axis_] ? size_ - 1 : MPI_PROC_NULL;
}
int SlabDecomposition::right() const {
  if (rank_ + 1 < size_) return rank_ + 1;
  return box_.periodic[axis_] ? 0 : MPI_PROC_NULL;
}
// Ghosts sent across the seam land beyond the far face of the other end.
double SlabDecomposition::left_shift() const {
  return rank_ == 0 ? box_.hi[axis_] - box_.lo[axis_] : 0.0;
}
double SlabDecomposition::right_shift() const {
  return rank_ + 1 == size_ ? box_.lo[axis_] - box_.hi[axis_] : 0.0;
}

int SlabDecomposition::owner_of(double c) const {
  auto it = std::upper_bound(cuts_.begin() + 1, cuts_.end() - 1, c);
  return static_cast<int>(it - (cuts_.begin() + 1));
}

void SlabDecomposition::balance(const Particles& p) {
  // The first call (setup: rank 0 holds every particle) always looks; then
  // every balance_interval_-th (imbalance() is an Allreduce).
  if (balance_calls_++ % balance_interval_ != 0) return;
  if (imbalance(p) <= balance_threshold_) return;
  // Cut across the axis along which the particles spread furthest (a
  // shallow bed is cut sideways, not through its thin depth), among the
  // axes long enough for slabs at least one ghost layer thick.
  double lo3[3], hi3[3], glo[3], ghi[3];
  for (int d = 0; d < 3; ++d) lo3[d] = 1e300, hi3[d] = -1e300;
  for (std::size_t i = 0; i < p.n_local; ++i)
    for (int d = 0; d < 3; ++d) {
      lo3[d] = std::min(lo3[d], p.x[i][d]);
      hi3[d] = std::max(hi3[d], p.x[i][d]);
    }
  MPI_Allreduce(lo3, glo, 3, MPI_DOUBLE, MPI_MIN, comm_);
  MPI_Allreduce(hi3, ghi, 3, MPI_DOUBLE, MPI_MAX, comm_);
  double best = -1;
  for (int d = 0; d < 3; ++d) {
    const double spread = ghi[d] - glo[d];
    if (box_.hi[d] - box_.lo[d] >= size_ * min_width_ && spread > best) best = spread, axis_ = d;
  }
  // A fine histogram of owned particles along the axis, summed over ranks;
  // cuts at its quantiles, then pushed apart to the minimum width.
  constexpr int nbins = 4096;
  std::vector<long long> hist(nbins, 0), ghist(nbins, 0);
  const double lo = box_.lo[axis_], len = box_.hi[axis_] - box_.lo[axis_];
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const int b = std::clamp(static_cast<int>((p.x[i][axis_] - lo) / len * nbins), 0, nbins - 1);
    ++hist[b];
  }
  MPI_Allreduce(hist.data(), ghist.data(), nbins, MPI_LONG_LONG, MPI_SUM, comm_);
  long long total = 0;
  for (long long h : ghist) total += h;
  if (total == 0) return;
  std::vector<double> cuts(size_ + 1);
  cuts[0] = lo;
  cuts[size_] = lo + len;
  long long acc = 0;
  int r = 1;
  for (int b = 0; b < nbins && r < size_; ++b) {
    acc += ghist[b];
    while (r < size_ && acc >= total * r / size_) cuts[r++] = lo + len * (b + 1) / nbins;
  }
  for (; r < size_; ++r) cuts[r] = lo + len * r / size_;
  // Guard: no slab thinner than the ghost layer (a known way to lose particles).
  for (int k = 1; k < size_; ++k) cuts[k] = std::max(cuts[k], cuts[k - 1] + min_width_);
  for (int k = size_ - 1; k >= 1; --k) cuts[k] = std::min(cuts[k], cuts[k + 1] - min_width_);
  cuts_ = cuts;
}

void SlabDecomposition::exchange(Particles& p, HistoryStore& ph, HistoryStore& wh) {
  pack::migrate(comm_, p, ph, wh, key_shift_, [this](const Vec3& x) { return owner_of(x[axis_]); });
}

void SlabDecomposition::borders(Particles& p, double width) {
  p.clear_ghosts();
  send_left_.clear();
  send_right_.clear();
  const double lo = cuts_[rank_], hi = cuts_[rank_ + 1];
  const int left_rank = left(), right_rank = right();
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const double c = p.x[i][axis_];
    if (left_rank != MPI_PROC_NULL && c < lo + width) send_left_.push_back(static_cast<int>(i));
    if (right_rank != MPI_PROC_NULL && c >= hi - width) send_right_.push_back(static_cast<int>(i));
  }
  auto send_border = [&](const std::vector<int>& list, int to, int from, double shift,
                         std::size_t& nrecv) {
    std::vector<double> s;
    const int nb = pack::border_doubles(p);
    s.reserve(list.size() * nb);
    Vec3 sh = Vec3::Zero();
    sh[axis_] = shift;
    for (int i : list) pack::border(s, p, static_cast<std::size_t>(i), sh);
    int ns = static_cast<int>(s.size()), nr = 0;
    MPI_Sendrecv(&ns, 1, MPI_INT, to, 1, &nr, 1, MPI_INT, from, 1, comm_, MPI_STATUS_IGNORE);
    std::vector<double> r(nr);
    MPI_Sendrecv(s.data(), ns, MPI_DOUBLE, to, 2, r.data(), nr, MPI_DOUBLE, from, 2, comm_,
                 MPI_STATUS_IGNORE);
    nrecv = r.size() / nb;
    const std::size_t base = p.size();
    p.resize(base + nrecv);
    for (std::size_t k = 0; k < nrecv; ++k) pack::unpack_border(&r[k * nb], p, base + k);
    p.n_ghost += nrecv;
  };
  // Sweep 1: to the left, receive from the right. Sweep 2: the reverse.
  // Ghost slots are filled in this order, which forward() replays.
  send_border(send_left_, left_rank, right_rank, left_shift(), recv_right_);
  send_border(send_right_, right_rank, left_rank, right_shift(), recv_left_);
  // Periodic axes across the slabs: each rank images what it holds.
  std::array<bool, 3> own = box_.periodic;
  own[axis_] = false;
  images_.build(p, box_, own, width);
}

void SlabDecomposition::pack_forward(std::vector<double>& out, const Particles& p,
                                     const std::vector<int>& list, double shift) const {
  out.clear();
  Vec3 sh = Vec3::Zero();
  sh[axis_] = shift;
  pack::forward(out, p, list.data(), list.size(), sh);
}

void SlabDecomposition::forward_begin(Particles& p) {
  if (forward_pending_) throw std::logic_error("forward_begin: the last forward is not ended");
  const int nf = pack::forward_doubles(p);
  const int left_rank = left(), right_rank = right();
  // Sweep 0: owned send_left_ to the left, ghosts from the right (tag 3);
  // sweep 1: the reverse (tag 4). Both lists hold owned particles only, so
  // the sweeps are independent and travel together.
  const std::vector<int>* lists[2] = {&send_left_, &send_right_};
  const int to[2] = {left_rank, right_rank}, from[2] = {right_rank, left_rank};
  const double shift[2] = {left_shift(), right_shift()};
  const std::size_t nrecv[2] = {recv_right_, recv_left_};
  for (int s = 0; s < 2; ++s) {
    rbuf_dir_[s].resize(nrecv[s] * nf);
    MPI_Irecv(rbuf_dir_[s].data(), static_cast<int>(rbuf_dir_[s].size()), MPI_DOUBLE, from[s],
              3 + s, comm_, &requests_[s]);
  }
  for (int s = 0; s < 2; ++s) {
    pack_forward(sbuf_dir_[s], p, *lists[s], shift[s]);
    MPI_Isend(sbuf_dir_[s].data(), static_cast<int>(sbuf_dir_[s].size()), MPI_DOUBLE, to[s], 3 + s,
              comm_, &requests_[2 + s]);
  }
  forward_pending_ = true;
}

void SlabDecomposition::forward_end(Particles& p) {
  if (!forward_pending_) throw std::logic_error("forward_end without forward_begin");
  MPI_Waitall(4, requests_, MPI_STATUSES_IGNORE);
  forward_pending_ = false;
  // Ghost slots: those from the right first, then those from the left
  // (the order of borders(), which forward() replays).
  pack::unpack_forward(rbuf_dir_[0].data(), p, p.n_local, recv_right_);
  pack::unpack_forward(rbuf_dir_[1].data(), p, p.n_local + recv_right_, recv_left_);
  images_.forward(p);
}

// Both sweeps' messages in flight at once (issue 24 item 1: two blocking
// Sendrecv sweeps, one after the other, made the slab forward 25.7 us a
// step on 2 ranks at 5k seeds against 13.2 us for rcb's one round).
void SlabDecomposition::forward(Particles& p) {
  forward_begin(p);
  forward_end(p);
}

}  // namespace seeddem
