#include "engine/particle_factory.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include "core/rigid_body.hpp"
#include "engine/simulation.hpp"

namespace seeddem {

namespace {
double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }
// Sites tried per particle of a batch (a source a tenth full places its
// batch; scene_common.cpp refuses batches of more than a fifth).
constexpr long long kAttempts = 32;
constexpr long long kPoolMax = 1LL << 22;  // candidates per batch
// Time slack of the due test: a batch time is met by the step that reaches it.
constexpr double kTimeSlack = 1e-9;
}  // namespace

Vec3 FactorySpec::face_normal() const {
  Vec3 n = edge_a.cross(edge_b).normalized();
  return n.dot(kind.velocity) < 0 ? Vec3(-n) : n;
}

double FactorySpec::face_depth() const {
  return std::max(2.0 * max_radius(), kind.velocity.dot(face_normal()) * interval);
}

double FactorySpec::max_radius() const {
  if (shape >= 0) return bounding_radius;
  return kind.radius_std > 0 || !kind.table_radius.empty() ? kind.radius_max : kind.radius_mean;
}

double FactorySpec::last_time() const {
  double t = end;
  if (count_rate > 0 && kind.count > 0)
    t = std::min(t, start + static_cast<double>(kind.count) / count_rate);
  if (mass_rate > 0 && kind.total_mass > 0) t = std::min(t, start + kind.total_mass / mass_rate);
  return t;
}

long long FactorySpec::capacity() const {
  const double span = last_time() - start;
  double n = 0;
  if (count_rate > 0) {
    n = std::ceil(count_rate * span) + 1;
  } else {
    // Every particle at least the smallest one's mass; one more per batch
    // (a batch stops at the first particle that reaches its mass).
    const double r0 = shape >= 0                                          ? 0
                      : kind.radius_std > 0 || !kind.table_radius.empty() ? kind.radius_min
                                                                          : kind.radius_mean;
    const double m0 = shape >= 0 ? body_mass : sphere_mass(r0, kind.density);
    n = std::ceil(mass_rate * span / m0) + std::ceil(span / interval) + 2;
  }
  if (kind.count > 0) n = std::min(n, static_cast<double>(kind.count));
  return n < 1e17 ? static_cast<long long>(n) : 100'000'000'000'000'000LL;
}

ParticleFactories::ParticleFactories(std::vector<FactorySpec> specs, std::int64_t gid_base)
    : specs_(std::move(specs)), totals_(specs_.size()), gid_base_(gid_base), next_gid_(gid_base) {}

long long ParticleFactories::capacity() const {
  long long c = 0;
  for (const FactorySpec& s : specs_) c += s.capacity();
  return c;
}

double ParticleFactories::batch_time(std::size_t k, long long b) const {
  return specs_[k].start + static_cast<double>(b) * specs_[k].interval;
}

bool ParticleFactories::due(std::size_t k, double t) const {
  const FactorySpec& s = specs_[k];
  const Totals& tot = totals_[k];
  const double tb = batch_time(k, tot.batches);
  if (tb > t + kTimeSlack || tb >= s.last_time() - kTimeSlack) return false;
  if (s.kind.count > 0 && tot.inserted >= s.kind.count) return false;
  if (s.kind.total_mass > 0 && tot.mass >= s.kind.total_mass) return false;
  return true;
}

bool ParticleFactories::insertion_due(const Simulation& sim) const {
  for (std::size_t k = 0; k < specs_.size(); ++k)
    if (due(k, sim.time())) return true;
  return false;
}

void ParticleFactories::insert(Simulation& sim) {
  for (std::size_t k = 0; k < specs_.size(); ++k)
    while (due(k, sim.time())) insert_batch(sim, k);
}

void ParticleFactories::insert_batch(Simulation& sim, std::size_t k) {
  const FactorySpec& s = specs_[k];
  Totals& tot = totals_[k];
  const long long b = tot.batches++;
  const double window_end = std::min(batch_time(k, b) + s.interval, s.last_time());
  const double elapsed = window_end - s.start;
  // What the rate asks for by the end of this batch's interval, less what
  // is in: a batch that could not place everything passes it on.
  long long want = 0;
  double want_mass = 0;
  const double m_body = s.body_mass;
  if (s.count_rate > 0) {
    want = std::llround(s.count_rate * elapsed) - tot.inserted;
  } else {
    want_mass = s.mass_rate * elapsed - tot.mass;
    if (s.kind.total_mass > 0) want_mass = std::min(want_mass, s.kind.total_mass - tot.mass);
    want = kPoolMax;  // until the sizes drawn below reach want_mass
  }
  if (s.kind.count > 0) want = std::min(want, s.kind.count - tot.inserted);
  // The batch's generator: the same on every rank and after a restart.
  std::mt19937_64 rng(s.kind.seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(b + 1));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  // The batch's particles, sizes first (a mass batch: until they reach its
  // mass); then kAttempts sites for each. A particle takes its first free
  // site, so a crowded source does not favour the small sizes.
  radii_.clear();
  double drawn_mass = 0;
  while (static_cast<long long>(radii_.size()) < want &&
         (s.count_rate > 0 || drawn_mass < want_mass)) {
    const double r = s.shape >= 0 ? s.bounding_radius : draw_radius(s.kind, rng);
    radii_.push_back(r);
    drawn_mass += s.shape >= 0 ? m_body : sphere_mass(r, s.kind.density);
  }
  if (radii_.empty()) {
    tot.missed = 0;
    return;
  }
  const long long n_want = static_cast<long long>(radii_.size());
  const long long attempts = std::max(1LL, std::min(kAttempts, kPoolMax / n_want));
  pool_.resize(static_cast<std::size_t>(n_want * attempts));
  const Vec3 n = s.source == FactorySpec::Source::face ? s.face_normal() : Vec3::Zero();
  const double depth = s.source == FactorySpec::Source::face ? s.face_depth() : 0.0;
  const double la = s.edge_a.norm(), lb = s.edge_b.norm();
  double r_pool = 0;
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (std::size_t c = 0; c < pool_.size(); ++c) {
    Candidate& cand = pool_[c];
    cand.r = radii_[c / static_cast<std::size_t>(attempts)];
    if (s.source == FactorySpec::Source::box) {
      for (int d = 0; d < 3; ++d) {
        const double a = s.lo[d] + cand.r, z = s.hi[d] - cand.r;
        cand.x[d] = a < z ? a + (z - a) * u01(rng) : 0.5 * (s.lo[d] + s.hi[d]);
      }
    } else {
      const double ea = std::min(0.5, cand.r / la), eb = std::min(0.5, cand.r / lb);
      const double sa = ea + (1 - 2 * ea) * u01(rng), sb = eb + (1 - 2 * eb) * u01(rng);
      const double d = cand.r + depth * u01(rng);
      cand.x = s.origin + sa * s.edge_a + sb * s.edge_b + d * n;
    }
    r_pool = std::max(r_pool, cand.r);
    lo = lo.cwiseMin(cand.x);
    hi = hi.cwiseMax(cand.x);
  }
  // Sites taken by particles this rank owns (only owned ones exist here).
  const double cell = 2.0 * r_pool;
  auto cell_of = [&](const Vec3& x, int d) {
    return static_cast<long long>(std::floor((x[d] - lo[d]) / cell));
  };
  auto key = [](long long i, long long j, long long l) {
    return (i * 73856093LL) ^ (j * 19349663LL) ^ (l * 83492791LL);
  };
  std::unordered_multimap<long long, int> grid;
  grid.reserve(pool_.size());
  for (std::size_t c = 0; c < pool_.size(); ++c)
    grid.emplace(key(cell_of(pool_[c].x, 0), cell_of(pool_[c].x, 1), cell_of(pool_[c].x, 2)),
                 static_cast<int>(c));
  taken_.assign(pool_.size(), 0);
  const Particles& p = sim.particles;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const Vec3& x = p.x[i];
    const double reach = p.radius[i] + r_pool;
    if (((x.array() + reach) < lo.array()).any() || ((x.array() - reach) > hi.array()).any())
      continue;
    const Vec3 a = x - Vec3::Constant(reach), z = x + Vec3::Constant(reach);
    for (long long ci = cell_of(a, 0); ci <= cell_of(z, 0); ++ci)
      for (long long cj = cell_of(a, 1); cj <= cell_of(z, 1); ++cj)
        for (long long cl = cell_of(a, 2); cl <= cell_of(z, 2); ++cl) {
          const auto range = grid.equal_range(key(ci, cj, cl));
          for (auto it = range.first; it != range.second; ++it) {
            const Candidate& c = pool_[it->second];
            const double need = c.r + p.radius[i];
            if ((c.x - x).squaredNorm() < need * need) taken_[it->second] = 1;
          }
        }
  }
  taken_all_.resize(taken_.size());
  MPI_Allreduce(taken_.data(), taken_all_.data(), static_cast<int>(taken_.size()), MPI_INT, MPI_MAX,
                sim.decomposition().comm());
  // Accept in pool order: free, and apart from the batch's accepted ones.
  std::unordered_multimap<long long, int> accepted;
  const Vec3 g = sim.config().gravity;
  // A new particle is free of contacts, so gravity is its only force (a
  // scene's body force aside): inserted with v - g dt/2, the step's closing
  // half kick gives it exactly `velocity` at this step's time, the state
  // the ledger books.
  const Vec3 v_insert = s.kind.velocity - 0.5 * sim.config().dt * g;
  const bool root = sim.decomposition().rank() == 0;
  long long placed = 0;
  double placed_mass = 0, energy = 0;
  for (long long j = 0; j < n_want; ++j) {
    for (long long at = 0; at < attempts; ++at) {
      const std::size_t c = static_cast<std::size_t>(j * attempts + at);
      if (taken_all_[c]) continue;
      const Candidate& cand = pool_[c];
      const long long ci = cell_of(cand.x, 0), cj = cell_of(cand.x, 1), cl = cell_of(cand.x, 2);
      bool free = true;
      for (long long di = -1; di <= 1 && free; ++di)
        for (long long dj = -1; dj <= 1 && free; ++dj)
          for (long long dl = -1; dl <= 1 && free; ++dl) {
            const auto range = accepted.equal_range(key(ci + di, cj + dj, cl + dl));
            for (auto it = range.first; it != range.second && free; ++it) {
              const Candidate& o = pool_[it->second];
              const double need = o.r + cand.r;
              free = (o.x - cand.x).squaredNorm() >= need * need;
            }
          }
      if (!free) continue;
      accepted.emplace(key(ci, cj, cl), static_cast<int>(c));
      const std::int64_t gid = next_gid_++;
      Quat q = Quat::Identity();
      if (s.shape >= 0 && s.random_orientation) {
        // Shoemake's uniform rotation, drawn on every rank (same stream).
        const double u1 = u01(rng), u2 = 2 * std::numbers::pi * u01(rng),
                     u3 = 2 * std::numbers::pi * u01(rng);
        q = Quat(std::sqrt(u1) * std::cos(u3), std::sqrt(1 - u1) * std::sin(u2),
                 std::sqrt(1 - u1) * std::cos(u2), std::sqrt(u1) * std::sin(u3));
      }
      const double m = s.shape >= 0 ? m_body : sphere_mass(cand.r, s.kind.density);
      if (root) {
        if (s.shape >= 0)
          sim.particles.add_body(gid, s.kind.material, s.shape, s.bounding_radius, m,
                                 s.body_inertia, cand.x, q, v_insert);
        else
          sim.particles.add_sphere(gid, s.kind.material, cand.r, s.kind.density, cand.x, v_insert);
        energy += 0.5 * m * s.kind.velocity.squaredNorm() - m * g.dot(cand.x);
      }
      ++placed;
      placed_mass += m;
      break;
    }
  }
  tot.inserted += placed;
  tot.mass += placed_mass;
  // The particles this batch could not place (a later batch may catch up:
  // the rate's target is cumulative).
  tot.missed = n_want - placed;
  sim.note_inserted(placed, root ? energy : 0.0);
}

void ParticleFactories::save_state(std::map<std::string, std::vector<double>>& state) const {
  for (std::size_t k = 0; k < specs_.size(); ++k) {
    const Totals& t = totals_[k];
    state["factory." + std::to_string(k)] = {static_cast<double>(t.batches),
                                             static_cast<double>(t.inserted), t.mass,
                                             static_cast<double>(t.missed)};
  }
  state["factory.next_gid"] = {static_cast<double>(next_gid_)};
}

void ParticleFactories::load_state(const std::map<std::string, std::vector<double>>& state) {
  for (std::size_t k = 0; k < specs_.size(); ++k) {
    const auto it = state.find("factory." + std::to_string(k));
    if (it == state.end() || it->second.size() != 4)
      throw std::runtime_error("the checkpoint has no state of the factory " + specs_[k].name +
                               " (it was written without that factory)");
    totals_[k] = {std::llround(it->second[0]), std::llround(it->second[1]), it->second[2],
                  std::llround(it->second[3])};
  }
  const auto g = state.find("factory.next_gid");
  if (g == state.end() || g->second.size() != 1)
    throw std::runtime_error("the checkpoint has no factory.next_gid");
  next_gid_ = std::llround(g->second[0]);
}

void ParticleFactories::add_metrics(std::map<std::string, double>& m) const {
  for (std::size_t k = 0; k < specs_.size(); ++k) {
    const std::string p = "factory_" + std::to_string(k) + "_";
    m[p + "inserted"] = static_cast<double>(totals_[k].inserted);
    m[p + "mass_kg"] = totals_[k].mass;
    m[p + "missed"] = static_cast<double>(totals_[k].missed);
    m[p + "batches"] = static_cast<double>(totals_[k].batches);
  }
}

}  // namespace seeddem
