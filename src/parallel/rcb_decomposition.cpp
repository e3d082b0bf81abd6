#include "parallel/rcb_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "parallel/particle_pack.hpp"

namespace seeddem {

namespace {
constexpr double kHuge = 1e300;
// Histogram bins of one cut search; two passes (the second inside the bin
// that holds the quantile) place a cut to 1 / kBins^2 of the spread.
constexpr int kBins = 256;
// Message tags of the ghost plan.
constexpr int kTagCount = 21, kTagBorder = 22, kTagForward = 23;

int bin_of(double c, double a, double len) {
  if (!(len > 0)) return 0;
  return std::clamp(static_cast<int>((c - a) / len * kBins), 0, kBins - 1);
}
}  // namespace

RcbDecomposition::RcbDecomposition(MPI_Comm comm, const DomainBox& box) : Decomposition(comm, box) {
  build_uniform(0, size_, box_);
  collect_boxes();
}

int RcbDecomposition::build_uniform(int r0, int r1, const DomainBox& b) {
  const int id = static_cast<int>(tree_.size());
  tree_.emplace_back();
  if (r1 - r0 == 1) {
    tree_[id].rank = r0;
    return id;
  }
  int axis = 0;
  (b.hi - b.lo).maxCoeff(&axis);
  const int mid = r0 + (r1 - r0) / 2;
  const double cut = b.lo[axis] + (b.hi[axis] - b.lo[axis]) * (mid - r0) / (r1 - r0);
  DomainBox lo = b, hi = b;
  lo.hi[axis] = cut;
  hi.lo[axis] = cut;
  const int l = build_uniform(r0, mid, lo);
  const int h = build_uniform(mid, r1, hi);
  tree_[id].axis = axis, tree_[id].cut = cut, tree_[id].lo = l, tree_[id].hi = h;
  return id;
}

void RcbDecomposition::collect_boxes() {
  boxes_.assign(size_, box_);
  struct Item {
    int node;
    DomainBox b;
  };
  std::vector<Item> stack{{0, box_}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const Node& n = tree_[it.node];
    if (n.rank >= 0) {
      boxes_[n.rank] = it.b;
      continue;
    }
    DomainBox lo = it.b, hi = it.b;
    lo.hi[n.axis] = n.cut;
    hi.lo[n.axis] = n.cut;
    stack.push_back({n.lo, lo});
    stack.push_back({n.hi, hi});
  }
}

int RcbDecomposition::owner_of(const Vec3& x) const {
  int k = 0;
  while (tree_[k].rank < 0) k = x[tree_[k].axis] < tree_[k].cut ? tree_[k].lo : tree_[k].hi;
  return tree_[k].rank;
}

void RcbDecomposition::balance(const Particles& p) {
  if (balance_calls_++ % balance_interval_ != 0) return;
  if (imbalance(p) <= balance_threshold_) return;
  // Level by level: every node still holding more than one rank is cut in
  // the same round of reductions (one for the particle bounds, two for the
  // histograms), so a rebalance costs 3 log2(ranks) Allreduces.
  struct Open {
    int node, r0, r1;
    DomainBox b;
  };
  std::vector<Node> tree(1);
  std::vector<Open> open{{0, 0, size_, box_}};
  std::vector<int> where(p.n_local, 0);  // index into `open`, -1: in a leaf
  while (!open.empty()) {
    const int J = static_cast<int>(open.size());
    // 1. Particle bounds per open node: min of lo and of -hi in one reduction.
    std::vector<double> ext(6 * J, kHuge), gext(6 * J);
    for (std::size_t i = 0; i < p.n_local; ++i) {
      const int j = where[i];
      if (j < 0) continue;
      for (int d = 0; d < 3; ++d) {
        ext[6 * j + d] = std::min(ext[6 * j + d], p.x[i][d]);
        ext[6 * j + 3 + d] = std::min(ext[6 * j + 3 + d], -p.x[i][d]);
      }
    }
    MPI_Allreduce(ext.data(), gext.data(), 6 * J, MPI_DOUBLE, MPI_MIN, comm_);
    // 2. The cut axis: the widest particle spread in the node
    // (a shallow bed is cut sideways, not through its depth); the node's
    // longest side when it holds no particle.
    std::vector<int> axis(J, 0);
    std::vector<double> a(J), len(J);
    for (int j = 0; j < J; ++j) {
      double best = -1;
      for (int d = 0; d < 3; ++d) {
        const double lo = gext[6 * j + d], hi = -gext[6 * j + 3 + d];
        if (hi - lo > best) best = hi - lo, axis[j] = d, a[j] = lo, len[j] = hi - lo;
      }
      if (best < 0) {  // empty node
        const DomainBox& b = open[j].b;
        (b.hi - b.lo).maxCoeff(&axis[j]);
        a[j] = b.lo[axis[j]], len[j] = 0;
      }
    }
    // 3. Two histogram passes along the axis: coarse over the spread, then
    // fine inside the coarse bin that holds the quantile.
    std::vector<long long> hist(static_cast<std::size_t>(J) * kBins), ghist(hist.size());
    // The coarse pass counts the largest coordinate in its last bin.
    auto histogram = [&](const std::vector<double>& from, const std::vector<double>& width,
                         bool coarse) {
      std::fill(hist.begin(), hist.end(), 0);
      for (std::size_t i = 0; i < p.n_local; ++i) {
        const int j = where[i];
        if (j < 0) continue;
        const double c = p.x[i][axis[j]];
        const bool inside = c >= from[j] && (c < from[j] + width[j] || coarse);
        if (inside) ++hist[static_cast<std::size_t>(j) * kBins + bin_of(c, from[j], width[j])];
      }
      MPI_Allreduce(hist.data(), ghist.data(), static_cast<int>(hist.size()), MPI_LONG_LONG,
                    MPI_SUM, comm_);
    };
    std::vector<double> target(J), below(J, 0), fine_a(J), fine_w(J);
    histogram(a, len, true);
    for (int j = 0; j < J; ++j) {
      const long long* h = &ghist[static_cast<std::size_t>(j) * kBins];
      long long total = 0;
      for (int k = 0; k < kBins; ++k) total += h[k];
      const Open& o = open[j];
      target[j] = static_cast<double>(total) * ((o.r1 - o.r0) / 2) / (o.r1 - o.r0);
      int k = 0;
      double acc = 0;
      while (k < kBins - 1 && acc + h[k] < target[j]) acc += h[k++];
      below[j] = acc;
      fine_w[j] = len[j] / kBins;
      fine_a[j] = a[j] + k * fine_w[j];
    }
    histogram(fine_a, fine_w, false);
    std::vector<double> cut(J);
    for (int j = 0; j < J; ++j) {
      const DomainBox& b = open[j].b;
      const Open& o = open[j];
      if (len[j] <= 0) {  // no spread: a geometric cut
        const int d = axis[j];
        cut[j] = b.lo[d] + (b.hi[d] - b.lo[d]) * ((o.r1 - o.r0) / 2) / (o.r1 - o.r0);
        continue;
      }
      const long long* h = &ghist[static_cast<std::size_t>(j) * kBins];
      double acc = below[j];
      int k = 0;
      while (k < kBins - 1 && acc + h[k] < target[j]) acc += h[k++];
      // The edge below or above the bin holding the quantile, whichever
      // count is nearer the target.
      const bool upper = (acc + h[k] - target[j]) < (target[j] - acc);
      cut[j] = fine_a[j] + (k + (upper ? 1 : 0)) * fine_w[j] / kBins;
      cut[j] = std::clamp(cut[j], b.lo[axis[j]], b.hi[axis[j]]);
    }
    // 4. Children; the particles follow the cuts.
    std::vector<Open> next;
    std::vector<int> remap(2 * J, -1);
    for (int j = 0; j < J; ++j) {
      const Open& o = open[j];
      const int mid = o.r0 + (o.r1 - o.r0) / 2;
      DomainBox lo = o.b, hi = o.b;
      lo.hi[axis[j]] = cut[j];
      hi.lo[axis[j]] = cut[j];
      const int nl = static_cast<int>(tree.size());
      tree.resize(tree.size() + 2);
      tree[o.node].axis = axis[j], tree[o.node].cut = cut[j];
      tree[o.node].lo = nl, tree[o.node].hi = nl + 1;
      const int ranges[2][2] = {{o.r0, mid}, {mid, o.r1}};
      const DomainBox* boxes[2] = {&lo, &hi};
      for (int c = 0; c < 2; ++c) {
        if (ranges[c][1] - ranges[c][0] == 1) {
          tree[nl + c].rank = ranges[c][0];
        } else {
          remap[2 * j + c] = static_cast<int>(next.size());
          next.push_back({nl + c, ranges[c][0], ranges[c][1], *boxes[c]});
        }
      }
    }
    for (std::size_t i = 0; i < p.n_local; ++i) {
      const int j = where[i];
      if (j < 0) continue;
      where[i] = remap[2 * j + (p.x[i][axis[j]] < cut[j] ? 0 : 1)];
    }
    open.swap(next);
  }
  tree_.swap(tree);
  collect_boxes();
}

void RcbDecomposition::exchange(Particles& p, HistoryStore& ph, HistoryStore& wh) {
  pack::migrate(comm_, p, ph, wh, key_shift_, [this](const Vec3& x) { return owner_of(x); });
}

DomainBox RcbDecomposition::extended(int r) const {
  DomainBox e = boxes_[r];
  for (int d = 0; d < 3; ++d) {
    if (box_.periodic[d]) continue;
    if (e.lo[d] <= box_.lo[d]) e.lo[d] = -kHuge;
    if (e.hi[d] >= box_.hi[d]) e.hi[d] = kHuge;
  }
  return e;
}

std::vector<Vec3> RcbDecomposition::shifts_between(int a, int b, double w) const {
  const DomainBox ea = extended(a), eb = extended(b);
  std::vector<Vec3> out;
  int range[3][2];
  for (int d = 0; d < 3; ++d) range[d][0] = box_.periodic[d] ? -1 : 0, range[d][1] = -range[d][0];
  for (int sx = range[0][0]; sx <= range[0][1]; ++sx)
    for (int sy = range[1][0]; sy <= range[1][1]; ++sy)
      for (int sz = range[2][0]; sz <= range[2][1]; ++sz) {
        if (a == b && sx == 0 && sy == 0 && sz == 0) continue;
        const Vec3 s = Vec3(sx, sy, sz).cwiseProduct(box_.hi - box_.lo);
        bool near = true;
        for (int d = 0; d < 3 && near; ++d)
          near = ea.lo[d] + s[d] <= eb.hi[d] + w && ea.hi[d] + s[d] >= eb.lo[d] - w;
        if (near) out.push_back(s);
      }
  return out;
}

void RcbDecomposition::borders(Particles& p, double w) {
  if (forward_pending_) throw std::logic_error("borders: a forward is not ended");
  p.clear_ghosts();
  links_.clear(), out_.clear(), in_.clear();
  for (int r = 0; r < size_; ++r) {
    const DomainBox er = extended(r);
    const std::size_t first = links_.size();
    for (const Vec3& s : shifts_between(rank_, r, w))
      links_.push_back({r, s, er.lo - Vec3::Constant(w) - s, er.hi + Vec3::Constant(w) - s, {}});
    if (links_.size() > first) out_.push_back({r, first, links_.size()});
    if (!shifts_between(r, rank_, w).empty()) in_.push_back({r, 0, 0});
  }
  // A particle farther than w inside its own box from every finite face is
  // no other box's ghost (the boxes and their periodic images tile space).
  const DomainBox own = extended(rank_);
  const Vec3 inner_lo = own.lo + Vec3::Constant(w), inner_hi = own.hi - Vec3::Constant(w);
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const Vec3& x = p.x[i];
    if ((x.array() > inner_lo.array()).all() && (x.array() < inner_hi.array()).all()) continue;
    for (Link& l : links_)
      if ((x.array() >= l.lo.array()).all() && (x.array() <= l.hi.array()).all())
        l.idx.push_back(static_cast<int>(i));
  }
  // Counts, then border records, point to point.
  const std::size_t nout = out_.size(), nin = in_.size();
  std::vector<long long> scount(nout, 0), rcount(nin, 0);
  requests_.assign(nout + nin, MPI_REQUEST_NULL);
  for (std::size_t k = 0; k < nin; ++k)
    MPI_Irecv(&rcount[k], 1, MPI_LONG_LONG, in_[k].rank, kTagCount, comm_, &requests_[k]);
  for (std::size_t k = 0; k < nout; ++k) {
    for (std::size_t l = out_[k].first; l < out_[k].end; ++l) scount[k] += links_[l].idx.size();
    MPI_Isend(&scount[k], 1, MPI_LONG_LONG, out_[k].rank, kTagCount, comm_, &requests_[nin + k]);
  }
  MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  const int nb = pack::border_doubles(p);
  sbuf_.resize(nout), rbuf_.resize(nin);
  for (std::size_t k = 0; k < nin; ++k) {
    rbuf_[k].resize(static_cast<std::size_t>(rcount[k]) * nb);
    MPI_Irecv(rbuf_[k].data(), static_cast<int>(rbuf_[k].size()), MPI_DOUBLE, in_[k].rank,
              kTagBorder, comm_, &requests_[k]);
  }
  for (std::size_t k = 0; k < nout; ++k) {
    sbuf_[k].clear();
    for (std::size_t l = out_[k].first; l < out_[k].end; ++l)
      for (int i : links_[l].idx)
        pack::border(sbuf_[k], p, static_cast<std::size_t>(i), links_[l].shift);
    MPI_Isend(sbuf_[k].data(), static_cast<int>(sbuf_[k].size()), MPI_DOUBLE, out_[k].rank,
              kTagBorder, comm_, &requests_[nin + k]);
  }
  MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  // Ghost slots in source-rank order.
  std::size_t base = p.size();
  for (std::size_t k = 0; k < nin; ++k) {
    const std::size_t n = static_cast<std::size_t>(rcount[k]);
    p.resize(base + n);
    for (std::size_t g = 0; g < n; ++g) pack::unpack_border(&rbuf_[k][g * nb], p, base + g);
    p.n_ghost += n;
    in_[k].first = base, in_[k].end = base + n;
    base += n;
  }
}

void RcbDecomposition::post_forward(Particles& p) {
  const int nf = pack::forward_doubles(p);
  const std::size_t nout = out_.size(), nin = in_.size();
  requests_.assign(nout + nin, MPI_REQUEST_NULL);
  for (std::size_t k = 0; k < nin; ++k) {
    rbuf_[k].resize((in_[k].end - in_[k].first) * nf);
    MPI_Irecv(rbuf_[k].data(), static_cast<int>(rbuf_[k].size()), MPI_DOUBLE, in_[k].rank,
              kTagForward, comm_, &requests_[k]);
  }
  for (std::size_t k = 0; k < nout; ++k) {
    sbuf_[k].clear();
    for (std::size_t l = out_[k].first; l < out_[k].end; ++l)
      pack::forward(sbuf_[k], p, links_[l].idx.data(), links_[l].idx.size(), links_[l].shift);
    MPI_Isend(sbuf_[k].data(), static_cast<int>(sbuf_[k].size()), MPI_DOUBLE, out_[k].rank,
              kTagForward, comm_, &requests_[nin + k]);
  }
}

void RcbDecomposition::finish_forward(Particles& p) {
  MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  for (std::size_t k = 0; k < in_.size(); ++k)
    pack::unpack_forward(rbuf_[k].data(), p, in_[k].first, in_[k].end - in_[k].first);
}

void RcbDecomposition::forward(Particles& p) {
  post_forward(p);
  finish_forward(p);
}

void RcbDecomposition::forward_begin(Particles& p) {
  if (forward_pending_) throw std::logic_error("forward_begin: the last forward is not ended");
  post_forward(p);
  forward_pending_ = true;
}

void RcbDecomposition::forward_end(Particles& p) {
  if (!forward_pending_) throw std::logic_error("forward_end without forward_begin");
  forward_pending_ = false;
  finish_forward(p);
}

std::string RcbDecomposition::describe() const {
  std::ostringstream o;
  o << "rcb over " << size_ << " ranks";
  const DomainBox& b = boxes_[rank_];
  o << ", rank " << rank_ << " box [" << b.lo.x() << ", " << b.hi.x() << "] x [" << b.lo.y() << ", "
    << b.hi.y() << "] x [" << b.lo.z() << ", " << b.hi.z() << "]";
  if (box_.any_periodic()) {
    o << ", periodic in";
    for (int d = 0; d < 3; ++d)
      if (box_.periodic[d]) o << ' ' << "xyz"[d];
  }
  return o.str();
}

}  // namespace seeddem
