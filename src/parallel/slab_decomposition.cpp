#include "parallel/slab_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace seeddem {

namespace {
// Fields per particle, as doubles. Rigid bodies (Particles::shaped) add
// shape, q, L and the inverse principal moments to the border record and q
// to the forward record; sphere scenes send none of it.
constexpr int kBorderDoubles = 1 + 1 + 1 + 1 + 1 + 1 + 3 * 3;  // gid..inv_inertia, x, v, omega
constexpr int kShapedBorderDoubles = 1 + 4 + 3 + 3;            // shape, q, L, 1/I
constexpr int kForwardDoubles = 9;                             // x, v, omega
constexpr int kShapedForwardDoubles = 4;                       // q
constexpr int kRecordDoubles = 11;                             // key_a, key_b, xi, normal, roll

int border_doubles(const Particles& p) {
  return kBorderDoubles + (p.shaped ? kShapedBorderDoubles : 0);
}
int forward_doubles(const Particles& p) {
  return kForwardDoubles + (p.shaped ? kShapedForwardDoubles : 0);
}
// Migration: the border record followed by force and torque.
int exchange_doubles(const Particles& p) { return border_doubles(p) + 6; }

void pack_vec(std::vector<double>& b, const Vec3& v) {
  b.push_back(v.x()), b.push_back(v.y()), b.push_back(v.z());
}
Vec3 unpack_vec(const double* d) { return {d[0], d[1], d[2]}; }
void pack_quat(std::vector<double>& b, const Quat& q) {
  b.push_back(q.w()), b.push_back(q.x()), b.push_back(q.y()), b.push_back(q.z());
}
Quat unpack_quat(const double* d) { return Quat(d[0], d[1], d[2], d[3]); }

// The border fields (kBorderDoubles): identity, shape and motion. The
// exchange layout is these followed by force and torque.
void pack_border_fields(std::vector<double>& b, const Particles& p, std::size_t i,
                        const Vec3& shift = Vec3::Zero()) {
  b.push_back(static_cast<double>(p.gid[i]));
  b.push_back(p.material[i]);
  b.push_back(p.radius[i]);
  b.push_back(p.mass[i]);
  b.push_back(p.inv_mass[i]);
  b.push_back(p.inv_inertia[i]);
  pack_vec(b, p.x[i] + shift), pack_vec(b, p.v[i]), pack_vec(b, p.omega[i]);
  if (p.shaped) {
    b.push_back(p.shape[i]);
    pack_quat(b, p.q[i]);
    pack_vec(b, p.angmom[i]), pack_vec(b, p.inv_inertia_body[i]);
  }
}

void unpack_border_fields(const double* d, Particles& p, std::size_t i) {
  p.gid[i] = static_cast<std::int64_t>(d[0]);
  p.material[i] = static_cast<int>(d[1]);
  p.radius[i] = d[2];
  p.mass[i] = d[3];
  p.inv_mass[i] = d[4];
  p.inv_inertia[i] = d[5];
  p.x[i] = unpack_vec(d + 6);
  p.v[i] = unpack_vec(d + 9);
  p.omega[i] = unpack_vec(d + 12);
  if (p.shaped) {
    const double* e = d + kBorderDoubles;
    p.shape[i] = static_cast<int>(e[0]);
    p.q[i] = unpack_quat(e + 1);
    p.angmom[i] = unpack_vec(e + 5);
    p.inv_inertia_body[i] = unpack_vec(e + 8);
  }
}
}  // namespace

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
  // 1. Destination of every owned particle.
  std::vector<std::vector<double>> out(size_);
  std::vector<std::pair<std::int64_t, int>> moving;  // (gid, dest)
  std::size_t keep = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const int dest = owner_of(p.x[i][axis_]);
    if (dest == rank_) {
      if (keep != i) p.copy(i, keep);
      ++keep;
      continue;
    }
    auto& b = out[dest];
    pack_border_fields(b, p, i);
    pack_vec(b, p.f[i]), pack_vec(b, p.torque[i]);
    moving.emplace_back(p.gid[i], dest);
  }
  // 2. History records of the moving particles go with them (both particles
  // of a pair may need them: each rank owning one computes the pair).
  std::sort(moving.begin(), moving.end());
  // Sub-sphere springs of rigid bodies are keyed by sub-sphere ids
  // (body gid << key_shift_ | k): they travel with their body.
  auto dest_of = [&](std::int64_t key) {
    const std::int64_t g = key >> key_shift_;
    auto it = std::lower_bound(moving.begin(), moving.end(), std::make_pair(g, -1));
    return (it != moving.end() && it->first == g) ? it->second : -1;
  };
  std::vector<std::vector<double>> hout(size_);
  auto pack_records = [&](const HistoryStore& store, bool pair_keys, double tag) {
    for (const HistoryRecord& r : store.records()) {
      const int da = dest_of(r.key_a);
      const int db = pair_keys ? dest_of(r.key_b) : -1;
      auto send = [&](int d) {
        auto& b = hout[d];
        b.push_back(tag);
        b.push_back(static_cast<double>(r.key_a));
        b.push_back(static_cast<double>(r.key_b));
        pack_vec(b, r.xi);
        pack_vec(b, r.normal);
        pack_vec(b, r.roll);
      };
      if (da >= 0) send(da);
      if (db >= 0 && db != da) send(db);
    }
  };
  pack_records(ph, true, 0.0);
  pack_records(wh, false, 1.0);

  auto alltoallv = [&](const std::vector<std::vector<double>>& bufs) {
    std::vector<int> scount(size_), rcount(size_), sdisp(size_), rdisp(size_);
    std::vector<double> sflat;
    for (int r = 0; r < size_; ++r) {
      sdisp[r] = static_cast<int>(sflat.size());
      scount[r] = static_cast<int>(bufs[r].size());
      sflat.insert(sflat.end(), bufs[r].begin(), bufs[r].end());
    }
    MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm_);
    int tot = 0;
    for (int r = 0; r < size_; ++r) rdisp[r] = tot, tot += rcount[r];
    std::vector<double> rflat(tot);
    MPI_Alltoallv(sflat.data(), scount.data(), sdisp.data(), MPI_DOUBLE, rflat.data(),
                  rcount.data(), rdisp.data(), MPI_DOUBLE, comm_);
    return rflat;
  };
  const std::vector<double> in = alltoallv(out);
  const std::vector<double> hin = alltoallv(hout);

  // 3. Unpack particles.
  const int nex = exchange_doubles(p), nb = border_doubles(p);
  const std::size_t nin = in.size() / nex;
  p.n_local = keep;
  p.n_ghost = 0;
  p.resize(keep + nin);
  for (std::size_t k = 0; k < nin; ++k) {
    const double* d = &in[k * nex];
    const std::size_t i = keep + k;
    unpack_border_fields(d, p, i);
    p.f[i] = unpack_vec(d + nb);
    p.torque[i] = unpack_vec(d + nb + 3);
  }
  p.n_local = keep + nin;
  for (std::size_t k = 0; k + kRecordDoubles < hin.size() + 1; k += kRecordDoubles + 1) {
    const double* d = &hin[k];
    HistoryStore& s = d[0] == 0.0 ? ph : wh;
    s.add(static_cast<std::int64_t>(d[1]), static_cast<std::int64_t>(d[2]), unpack_vec(d + 3),
          unpack_vec(d + 6), unpack_vec(d + 9));
  }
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
    const int nb = border_doubles(p);
    s.reserve(list.size() * nb);
    Vec3 sh = Vec3::Zero();
    sh[axis_] = shift;
    for (int i : list) pack_border_fields(s, p, static_cast<std::size_t>(i), sh);
    int ns = static_cast<int>(s.size()), nr = 0;
    MPI_Sendrecv(&ns, 1, MPI_INT, to, 1, &nr, 1, MPI_INT, from, 1, comm_, MPI_STATUS_IGNORE);
    std::vector<double> r(nr);
    MPI_Sendrecv(s.data(), ns, MPI_DOUBLE, to, 2, r.data(), nr, MPI_DOUBLE, from, 2, comm_,
                 MPI_STATUS_IGNORE);
    nrecv = r.size() / nb;
    const std::size_t base = p.size();
    p.resize(base + nrecv);
    for (std::size_t k = 0; k < nrecv; ++k) {
      unpack_border_fields(&r[k * nb], p, base + k);
    }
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

void SlabDecomposition::pack_forward(const Particles& p, const std::vector<int>& list,
                                     double shift) {
  sbuf_.clear();
  Vec3 sh = Vec3::Zero();
  sh[axis_] = shift;
  for (int i : list) {
    pack_vec(sbuf_, p.x[i] + sh), pack_vec(sbuf_, p.v[i]), pack_vec(sbuf_, p.omega[i]);
    if (p.shaped) pack_quat(sbuf_, p.q[i]);
  }
}

void SlabDecomposition::unpack_forward(Particles& p, const std::vector<double>& buf,
                                       std::size_t base, std::size_t nrecv) const {
  const int nf = forward_doubles(p);
  for (std::size_t k = 0; k < nrecv; ++k) {
    const double* d = &buf[k * nf];
    p.x[base + k] = unpack_vec(d);
    p.v[base + k] = unpack_vec(d + 3);
    p.omega[base + k] = unpack_vec(d + 6);
    if (p.shaped) p.q[base + k] = unpack_quat(d + 9);
  }
}

void SlabDecomposition::forward_begin(Particles& p) {
  if (forward_pending_) throw std::logic_error("forward_begin: the last forward is not ended");
  const int nf = forward_doubles(p);
  const int left_rank = left(), right_rank = right();
  // Sweep 0: owned send_left_ to the left, ghosts from the right (tag 3);
  // sweep 1: the reverse (tag 4). Both lists hold owned particles only, so
  // the sweeps are independent (forward() runs them one after the other).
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
    pack_forward(p, *lists[s], shift[s]);
    sbuf_dir_[s].swap(sbuf_);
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
  unpack_forward(p, rbuf_dir_[0], p.n_local, recv_right_);
  unpack_forward(p, rbuf_dir_[1], p.n_local + recv_right_, recv_left_);
  images_.forward(p);
}

void SlabDecomposition::forward(Particles& p) {
  std::size_t base = p.n_local;
  auto swap = [&](const std::vector<int>& list, int to, int from, double shift, std::size_t nrecv) {
    pack_forward(p, list, shift);
    const int nf = forward_doubles(p);
    rbuf_.resize(nrecv * nf);
    MPI_Sendrecv(sbuf_.data(), static_cast<int>(sbuf_.size()), MPI_DOUBLE, to, 3, rbuf_.data(),
                 static_cast<int>(rbuf_.size()), MPI_DOUBLE, from, 3, comm_, MPI_STATUS_IGNORE);
    for (std::size_t k = 0; k < nrecv; ++k) {
      const double* d = &rbuf_[k * nf];
      p.x[base + k] = unpack_vec(d);
      p.v[base + k] = unpack_vec(d + 3);
      p.omega[base + k] = unpack_vec(d + 6);
      if (p.shaped) p.q[base + k] = unpack_quat(d + 9);
    }
    base += nrecv;
  };
  const int left_rank = left(), right_rank = right();
  swap(send_left_, left_rank, right_rank, left_shift(), recv_right_);
  swap(send_right_, right_rank, left_rank, right_shift(), recv_left_);
  images_.forward(p);
}

std::unique_ptr<Decomposition> make_decomposition(MPI_Comm comm, const DomainBox& box,
                                                  double min_width) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  for (int d = 0; d < 3; ++d)
    if (box.periodic[d] && box.hi[d] - box.lo[d] < 2.0 * min_width) {
      std::ostringstream o;
      o << "periodic axis "
        << "xyz"[d] << " is " << box.hi[d] - box.lo[d]
        << " m long, shorter than two ghost layers (2 x " << min_width
        << " m): a particle would meet its own image";
      throw std::invalid_argument(o.str());
    }
  if (size == 1) return std::make_unique<SerialDecomposition>(comm, box);
  const double len = (box.hi - box.lo).maxCoeff();
  const int usable = std::max(1, static_cast<int>(len / min_width));
  if (size > usable) {
    std::ostringstream o;
    o << size << " ranks cannot tile the domain (longest side " << len
      << " m) with slabs at least one ghost layer (" << min_width
      << " m) thick; the largest usable rank count is " << usable;
    throw std::invalid_argument(o.str());
  }
  return std::make_unique<SlabDecomposition>(comm, box, min_width);
}

}  // namespace seeddem
