#include "parallel/decomposition.hpp"

#include <cmath>
#include <sstream>

namespace seeddem {

Decomposition::Decomposition(MPI_Comm comm, const DomainBox& box) : comm_(comm), box_(box) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

Vec3 Decomposition::wrap(Particles& p) const {
  Vec3 moved = Vec3::Zero();
  for (int d = 0; d < 3; ++d) {
    if (!box_.periodic[d]) continue;
    const double lo = box_.lo[d], len = box_.hi[d] - box_.lo[d];
    for (std::size_t i = 0; i < p.n_local; ++i) {
      double& c = p.x[i][d];
      if (!std::isfinite(c) || (c >= lo && c < lo + len)) continue;
      const double before = c;
      c -= len * std::floor((c - lo) / len);
      // Round-off can land a coordinate just below lo on exactly lo + len.
      if (c >= lo + len) c = lo;
      moved[d] += p.mass[i] * (c - before);
    }
  }
  return moved;
}

void PeriodicImages::build(Particles& p, const DomainBox& box, const std::array<bool, 3>& axes,
                           double width) {
  clear();
  first_ = p.size();
  for (int d = 0; d < 3; ++d) {
    if (!axes[d]) continue;
    const double lo = box.lo[d], hi = box.hi[d], len = hi - lo;
    const std::size_t n = p.size();  // owned, ghosts, images of earlier axes
    for (std::size_t i = 0; i < n; ++i) {
      const double c = p.x[i][d];
      for (int side : {1, -1}) {
        // Near the low face: an image beyond the high face, and vice versa.
        if (side > 0 ? c >= lo + width : c < hi - width) continue;
        Vec3 s = Vec3::Zero();
        s[d] = side * len;
        const std::size_t k = p.size();
        p.resize(k + 1);
        p.copy(i, k);
        p.x[k] += s;
        ++p.n_ghost;
        src_.push_back(static_cast<int>(i));
        shift_.push_back(s);
      }
    }
  }
}

void PeriodicImages::forward(Particles& p) const {
  for (std::size_t k = 0; k < src_.size(); ++k) {
    const std::size_t i = static_cast<std::size_t>(src_[k]), j = first_ + k;
    p.x[j] = p.x[i] + shift_[k];
    p.v[j] = p.v[i];
    p.omega[j] = p.omega[i];
    if (p.shaped) p.q[j] = p.q[i];
  }
}

void SerialDecomposition::borders(Particles& p, double width) {
  p.clear_ghosts();
  images_.build(p, box_, box_.periodic, width);
}

std::string SerialDecomposition::describe() const {
  std::ostringstream o;
  o << "serial (1 rank)";
  if (box_.any_periodic()) {
    o << ", periodic in";
    for (int d = 0; d < 3; ++d)
      if (box_.periodic[d]) o << ' ' << "xyz"[d];
  }
  return o.str();
}

double Decomposition::imbalance(const Particles& p) const {
  const double n = static_cast<double>(p.n_local);
  const double mx = max(n), total = sum(n);
  return total > 0 ? mx / (total / size_) : 1.0;
}

bool Decomposition::any(bool local) const {
  int l = local ? 1 : 0, g = 0;
  MPI_Allreduce(&l, &g, 1, MPI_INT, MPI_LOR, comm_);
  return g != 0;
}

double Decomposition::max(double local) const {
  double g = local;
  MPI_Allreduce(&local, &g, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return g;
}

double Decomposition::sum(double local) const {
  double g = local;
  MPI_Allreduce(&local, &g, 1, MPI_DOUBLE, MPI_SUM, comm_);
  return g;
}

long long Decomposition::sum(long long local) const {
  long long g = local;
  MPI_Allreduce(&local, &g, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  return g;
}

}  // namespace seeddem
