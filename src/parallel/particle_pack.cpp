#include "parallel/particle_pack.hpp"

#include <algorithm>

namespace seeddem::pack {

namespace {
constexpr int kBorderDoubles = 1 + 1 + 1 + 1 + 1 + 1 + 3 * 3;  // gid..inv_inertia, x, v, omega
constexpr int kShapedBorderDoubles = 1 + 4 + 3 + 3;            // shape, q, L, 1/I
constexpr int kForwardDoubles = 9;                             // x, v, omega
constexpr int kShapedForwardDoubles = 4;                       // q
constexpr int kRecordDoubles = 11;                             // key_a, key_b, xi, normal, roll

void put(std::vector<double>& b, const Vec3& v) {
  b.push_back(v.x()), b.push_back(v.y()), b.push_back(v.z());
}
Vec3 get(const double* d) { return {d[0], d[1], d[2]}; }
void put(std::vector<double>& b, const Quat& q) {
  b.push_back(q.w()), b.push_back(q.x()), b.push_back(q.y()), b.push_back(q.z());
}
Quat get_quat(const double* d) { return Quat(d[0], d[1], d[2], d[3]); }

// One Alltoallv of per-rank buffers of doubles.
std::vector<double> alltoallv(MPI_Comm comm, const std::vector<std::vector<double>>& bufs) {
  const int size = static_cast<int>(bufs.size());
  std::vector<int> scount(size), rcount(size), sdisp(size), rdisp(size);
  std::vector<double> sflat;
  for (int r = 0; r < size; ++r) {
    sdisp[r] = static_cast<int>(sflat.size());
    scount[r] = static_cast<int>(bufs[r].size());
    sflat.insert(sflat.end(), bufs[r].begin(), bufs[r].end());
  }
  MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm);
  int tot = 0;
  for (int r = 0; r < size; ++r) rdisp[r] = tot, tot += rcount[r];
  std::vector<double> rflat(tot);
  MPI_Alltoallv(sflat.data(), scount.data(), sdisp.data(), MPI_DOUBLE, rflat.data(), rcount.data(),
                rdisp.data(), MPI_DOUBLE, comm);
  return rflat;
}
}  // namespace

int border_doubles(const Particles& p) {
  return kBorderDoubles + (p.shaped ? kShapedBorderDoubles : 0);
}
int forward_doubles(const Particles& p) {
  return kForwardDoubles + (p.shaped ? kShapedForwardDoubles : 0);
}

void border(std::vector<double>& b, const Particles& p, std::size_t i, const Vec3& shift) {
  b.push_back(static_cast<double>(p.gid[i]));
  b.push_back(p.material[i]);
  b.push_back(p.radius[i]);
  b.push_back(p.mass[i]);
  b.push_back(p.inv_mass[i]);
  b.push_back(p.inv_inertia[i]);
  put(b, p.x[i] + shift), put(b, p.v[i]), put(b, p.omega[i]);
  if (p.shaped) {
    b.push_back(p.shape[i]);
    put(b, p.q[i]);
    put(b, p.angmom[i]), put(b, p.inv_inertia_body[i]);
  }
}

void unpack_border(const double* d, Particles& p, std::size_t i) {
  p.gid[i] = static_cast<std::int64_t>(d[0]);
  p.material[i] = static_cast<int>(d[1]);
  p.radius[i] = d[2];
  p.mass[i] = d[3];
  p.inv_mass[i] = d[4];
  p.inv_inertia[i] = d[5];
  p.x[i] = get(d + 6);
  p.v[i] = get(d + 9);
  p.omega[i] = get(d + 12);
  if (p.shaped) {
    const double* e = d + kBorderDoubles;
    p.shape[i] = static_cast<int>(e[0]);
    p.q[i] = get_quat(e + 1);
    p.angmom[i] = get(e + 5);
    p.inv_inertia_body[i] = get(e + 8);
  }
}

void forward(std::vector<double>& b, const Particles& p, const int* list, std::size_t n,
             const Vec3& shift) {
  const int nf = forward_doubles(p);
  const std::size_t first = b.size();
  b.resize(first + n * nf);
  double* d = b.data() + first;
  const Vec3 *x = p.x.data(), *v = p.v.data(), *omega = p.omega.data();
  for (std::size_t k = 0; k < n; ++k, d += nf) {
    const std::size_t i = static_cast<std::size_t>(list[k]);
    const Vec3 xs = x[i] + shift;
    d[0] = xs.x(), d[1] = xs.y(), d[2] = xs.z();
    d[3] = v[i].x(), d[4] = v[i].y(), d[5] = v[i].z();
    d[6] = omega[i].x(), d[7] = omega[i].y(), d[8] = omega[i].z();
    if (p.shaped) {
      const Quat& q = p.q[i];
      d[9] = q.w(), d[10] = q.x(), d[11] = q.y(), d[12] = q.z();
    }
  }
}

void unpack_forward(const double* d, Particles& p, std::size_t base, std::size_t n) {
  const int nf = forward_doubles(p);
  for (std::size_t k = 0; k < n; ++k, d += nf) {
    p.x[base + k] = get(d);
    p.v[base + k] = get(d + 3);
    p.omega[base + k] = get(d + 6);
    if (p.shaped) p.q[base + k] = get_quat(d + 9);
  }
}

void migrate(MPI_Comm comm, Particles& p, HistoryStore& ph, HistoryStore& wh, int key_shift,
             const std::function<int(const Vec3&)>& owner_of) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  // 1. Destination of every owned particle.
  std::vector<std::vector<double>> out(size);
  std::vector<std::pair<std::int64_t, int>> moving;  // (gid, dest)
  std::size_t keep = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const int dest = owner_of(p.x[i]);
    if (dest == rank) {
      if (keep != i) p.copy(i, keep);
      ++keep;
      continue;
    }
    auto& b = out[dest];
    border(b, p, i);
    put(b, p.f[i]), put(b, p.torque[i]);
    moving.emplace_back(p.gid[i], dest);
  }
  // 2. History records of the moving particles go with them (both particles
  // of a pair may need them: each rank owning one computes the pair).
  std::sort(moving.begin(), moving.end());
  auto dest_of = [&](std::int64_t key) {
    const std::int64_t g = key >> key_shift;
    auto it = std::lower_bound(moving.begin(), moving.end(), std::make_pair(g, -1));
    return (it != moving.end() && it->first == g) ? it->second : -1;
  };
  std::vector<std::vector<double>> hout(size);
  auto pack_records = [&](const HistoryStore& store, bool pair_keys, double tag) {
    for (const HistoryRecord& r : store.records()) {
      const int da = dest_of(r.key_a);
      const int db = pair_keys ? dest_of(r.key_b) : -1;
      auto send = [&](int d) {
        auto& b = hout[d];
        b.push_back(tag);
        b.push_back(static_cast<double>(r.key_a));
        b.push_back(static_cast<double>(r.key_b));
        put(b, r.xi), put(b, r.normal), put(b, r.roll);
      };
      if (da >= 0) send(da);
      if (db >= 0 && db != da) send(db);
    }
  };
  pack_records(ph, true, 0.0);
  pack_records(wh, false, 1.0);
  const std::vector<double> in = alltoallv(comm, out);
  const std::vector<double> hin = alltoallv(comm, hout);

  // 3. Unpack particles, then records.
  const int nb = border_doubles(p), nex = nb + 6;
  const std::size_t nin = in.size() / nex;
  p.n_local = keep;
  p.n_ghost = 0;
  p.resize(keep + nin);
  for (std::size_t k = 0; k < nin; ++k) {
    const double* d = &in[k * nex];
    const std::size_t i = keep + k;
    unpack_border(d, p, i);
    p.f[i] = get(d + nb);
    p.torque[i] = get(d + nb + 3);
  }
  p.n_local = keep + nin;
  for (std::size_t k = 0; k + kRecordDoubles < hin.size() + 1; k += kRecordDoubles + 1) {
    const double* d = &hin[k];
    HistoryStore& s = d[0] == 0.0 ? ph : wh;
    s.add(static_cast<std::int64_t>(d[1]), static_cast<std::int64_t>(d[2]), get(d + 3), get(d + 6),
          get(d + 9));
  }
}

}  // namespace seeddem::pack
