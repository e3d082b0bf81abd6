#include "engine/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "core/rigid_body.hpp"
#include "engine/sphere_pair.hpp"

namespace seeddem {

namespace {
// The turning bodies `idx` of p, kRotateBatch at a time: fn(q, L, inv_I,
// omega, count) with their pointers (core/rigid_body.hpp's batch forms).
template <class Fn>
void rotation_batches(Particles& p, const std::vector<int>& idx, Fn fn) {
  for (std::size_t b = 0; b < idx.size(); b += kRotateBatch) {
    const int count = static_cast<int>(std::min<std::size_t>(kRotateBatch, idx.size() - b));
    Quat* q[kRotateBatch];
    const Vec3 *L[kRotateBatch], *inv_I[kRotateBatch];
    Vec3* omega[kRotateBatch];
    for (int l = 0; l < count; ++l) {
      const int i = idx[b + l];
      q[l] = &p.q[i], L[l] = &p.angmom[i], inv_I[l] = &p.inv_inertia_body[i];
      omega[l] = &p.omega[i];
    }
    fn(q, L, inv_I, omega, count);
  }
}
}  // namespace

namespace {
constexpr std::int64_t wall_key(int wall, int facet) {
  return (static_cast<std::int64_t>(wall) << 32) | static_cast<std::uint32_t>(facet);
}
}  // namespace

Simulation::Simulation(MPI_Comm comm, SimulationConfig cfg, MaterialTable materials)
    : cfg_(std::move(cfg)), materials_(std::move(materials)) {
  materials_.finalize();
  decomp_ = std::make_unique<SerialDecomposition>(comm, cfg_.domain);
}

void Simulation::setup() {
  for (Wall& w : walls) {
    w.update_bounds();
    if (!w.driven) w.pose = w.motion.pose(time_);
  }
  // Rotation matters only when something can produce a torque.
  rotation_ = false;
  for (int a = 0; a < materials_.size(); ++a)
    for (int b = 0; b < materials_.size(); ++b)
      if (materials_.has_interaction(a, b)) {
        const auto& c = materials_.coeff(a, b);
        if (c.friction > 0 || (c.rolling_friction > 0 && cfg_.rolling != RollingModel::none))
          rotation_ = true;
      }
  // Rigid bodies: every rank has the same shape table, so all agree.
  shaped_ = !shapes.empty();
  multisphere_ = shapes.has_multisphere();
  ellipsoids_ = shapes.has_ellipsoid();
  if (shaped_) {
    particles.enable_shapes();
    rotation_ = true;  // off-centre contacts turn a body even without friction
  }
  if (ellipsoids_ && multisphere_) sub_.enable_shapes();  // entries carry shape and q
  double rmax = 0.0, rcontact = 0.0;
  for (std::size_t i = 0; i < particles.n_local; ++i) {
    rmax = std::max(rmax, particles.radius[i]);
    if (!shaped_ || particles.shape[i] < 0 ||
        shapes.shapes[particles.shape[i]].kind == ShapeKind::ellipsoid)
      rcontact = std::max(rcontact, particles.radius[i]);
  }
  for (const Shape& sh : shapes.shapes)
    for (const SubSphere& ss : sh.spheres) rcontact = std::max(rcontact, ss.radius);
  rmax = std::max(rmax, insert_bounding_radius_);
  rcontact = std::max(rcontact, insert_contact_radius_);
  MPI_Comm comm = decomp_->comm();
  double grmax = rmax, grc = rcontact;
  MPI_Allreduce(&rmax, &grmax, 1, MPI_DOUBLE, MPI_MAX, comm);
  MPI_Allreduce(&rcontact, &grc, 1, MPI_DOUBLE, MPI_MAX, comm);
  max_radius_ = grmax;
  max_contact_radius_ = multisphere_ ? grc : grmax;
  decomp_ =
      make_decomposition(comm, cfg_.domain, 2.0 * max_radius_ + cfg_.skin, cfg_.decomposition);
  decomp_->set_history_key_shift(multisphere_ ? kSubShift : 0);
  decomp_->set_balance(cfg_.balance_threshold, cfg_.balance_interval);
  // The overlapped halo is for sphere scenes on several ranks (rigid
  // bodies need the ghosts before any contact: their contact view).
  overlap_halo_ = cfg_.overlap_halo && !shaped_ && decomp_->size() > 1;
  if (shaped_)
    for (std::size_t i = 0; i < particles.n_local; ++i)
      if (particles.shape[i] >= 0)
        particles.omega[i] =
            angular_velocity(particles.q[i], particles.angmom[i], particles.inv_inertia_body[i]);

  region_offset_.clear();
  region_force_.assign(walls.size(), {});
  for (std::size_t w = 0; w < walls.size(); ++w)
    region_force_[w].assign(walls[w].regions.size(), Vec3::Zero());
  wall_force_.assign(walls.size(), Vec3::Zero());
  wall_torque_.assign(walls.size(), Vec3::Zero());
  wall_power_each_.assign(walls.size(), 0.0);

  const bool resumed = restored_;
  rebuild();
  auto start_ledger = [&] {
    dissipated_ = wall_work_ = fix_work_ = spring_work_ = removed_energy_ = wrap_energy_ = 0.0;
    // Particles inserted at setup are part of the initial state.
    inserted_energy_ = 0.0;
    ledger_ke0_ = kinetic_energy();
    ledger_pe0_ = potential_energy();
    ledger_initial_ = ledger_ke0_ + ledger_pe0_ + elastic_energy();
  };
  if (!resumed) {
    compute_forces();
    start_ledger();
    return;
  }
  // A run continued from a checkpoint: the particles carry the forces of
  // the checkpoint's step, and the restored springs were already advanced
  // by them. Evaluating the contacts once more (with the full-step
  // velocities) would advance the springs twice and change the damping
  // forces, so the evaluation only sets the touching flags and the wall
  // sums; the checkpoint's forces and springs are put back afterwards.
  const std::size_t n = particles.n_local;
  const std::vector<Vec3> f(particles.f.begin(), particles.f.begin() + n);
  const std::vector<Vec3> torque(particles.torque.begin(), particles.torque.begin() + n);
  const std::vector<Vec3> pair_xi = pairs_.xi, pair_roll = pairs_.roll;
  const std::vector<Vec3> pair_warm = pair_warm_;  // the searches' warm starts too
  std::vector<Vec3> wall_xi(wall_candidates_.size()), wall_roll(wall_candidates_.size());
  for (std::size_t k = 0; k < wall_candidates_.size(); ++k)
    wall_xi[k] = wall_candidates_[k].xi, wall_roll[k] = wall_candidates_[k].roll;
  const StepCounters counters = counters_;
  compute_forces();
  std::copy(f.begin(), f.end(), particles.f.begin());
  std::copy(torque.begin(), torque.end(), particles.torque.begin());
  pairs_.xi = pair_xi;
  pairs_.roll = pair_roll;
  pair_warm_ = pair_warm;
  for (std::size_t k = 0; k < wall_candidates_.size(); ++k)
    wall_candidates_[k].xi = wall_xi[k], wall_candidates_[k].roll = wall_roll[k];
  counters_ = counters;
  // The ledger continues the checkpoint's when it has one (continue_ledger),
  // else it starts at the restart.
  if (!ledger_continued_) start_ledger();
}

std::vector<double> Simulation::ledger_state() const {
  return {decomp_->sum(dissipated_),
          decomp_->sum(wall_work_),
          decomp_->sum(fix_work_),
          decomp_->sum(spring_work_),
          decomp_->sum(removed_energy_),
          decomp_->sum(wrap_energy_),
          ledger_initial_,
          ledger_ke0_,
          ledger_pe0_,
          decomp_->sum(inserted_energy_)};
}

void Simulation::continue_ledger(const std::vector<double>& s) {
  // 9: written before the factories (no inserted energy).
  if (s.size() != 9 && s.size() != 10) return;  // another layout: the ledger starts afresh
  // The running integrals are summed over ranks when read: rank 0 carries
  // the totals so far.
  const bool root = decomp_->rank() == 0;
  dissipated_ = root ? s[0] : 0.0;
  wall_work_ = root ? s[1] : 0.0;
  fix_work_ = root ? s[2] : 0.0;
  spring_work_ = root ? s[3] : 0.0;
  removed_energy_ = root ? s[4] : 0.0;
  wrap_energy_ = root ? s[5] : 0.0;
  ledger_initial_ = s[6];
  ledger_ke0_ = s[7];
  ledger_pe0_ = s[8];
  inserted_energy_ = root && s.size() > 9 ? s[9] : 0.0;
  ledger_continued_ = true;
}

void Simulation::export_history(HistoryStore& pair, HistoryStore& wall) const {
  pair.clear();
  wall.clear();
  const Particles& cp = contact_view();
  pairs_.save_history(cp, pair, ellipsoids_ ? &pair_warm_ : nullptr);
  for (const WallCandidate& c : wall_candidates_)
    if (c.touching)
      wall.add(cp.gid[c.particle], wall_key(c.wall, c.facet), c.xi, Vec3::Zero(), c.roll);
}

void Simulation::restore_state(double time, long long step, HistoryStore pair, HistoryStore wall,
                               long long lost) {
  time_ = time;
  step_ = step;
  counters_.lost_particles = lost;
  restored_pair_history_ = std::move(pair);
  restored_wall_history_ = std::move(wall);
  restored_ = true;
}

void Simulation::set_materials(MaterialTable materials) {
  if (materials.size() != materials_.size())
    throw std::invalid_argument("set_materials: the material count must not change");
  materials_ = std::move(materials);
  materials_.finalize();
}

void Simulation::set_wall_pose(int wall, const Pose& pose) {
  walls[wall].driven = true;
  walls[wall].pose = pose;
}

void Simulation::reserve_insertion_radius(double bounding, double contact) {
  insert_bounding_radius_ = std::max(insert_bounding_radius_, bounding);
  insert_contact_radius_ = std::max(insert_contact_radius_, contact);
}

void Simulation::note_inserted(long long count, double energy) {
  inserted_count_ += count;
  inserted_energy_ += energy;
}

void Simulation::update_walls() {
  for (Wall& w : walls)
    if (!w.driven && !w.motion.is_static()) w.pose = w.motion.pose(time_);
}

bool Simulation::needs_rebuild(double max_disp2) {
  // NaN compares false and would slip through the max: a non-finite
  // particle must stop the run, never be dropped silently later.
  std::string bad;
  if (!(max_disp2 < std::numeric_limits<double>::infinity()))
    for (std::size_t i = 0; i < particles.n_local && bad.empty(); ++i)
      if (!particles.x[i].allFinite() || !particles.v[i].allFinite() ||
          (shaped_ && !particles.q[i].coeffs().allFinite()))
        bad = non_finite_message(i);
  const double dp = bad.empty() ? std::sqrt(max_disp2) : 0.0;
  double dw = 0.0;
  for (std::size_t w = 0; w < walls.size(); ++w)
    dw = std::max(dw, walls[w].max_displacement(wall_pose_at_build_[w], walls[w].pose));
  // Pair lists stay valid while 2 dp < skin; wall lists while dp + dw < skin.
  const bool local = 2.0 * dp > cfg_.skin || dp + dw > cfg_.skin;
  // One reduction decides both: 2 = a non-finite particle somewhere (all
  // ranks stop together), 1 = rebuild, 0 = keep the lists.
  const double verdict = decomp_->max(!bad.empty() ? 2.0 : local ? 1.0 : 0.0);
  if (verdict >= 2.0)
    throw NonFiniteState(
        bad.empty() ? "non-finite particle state on another rank at step " + std::to_string(step_)
                    : bad,
        !bad.empty());
  return verdict >= 1.0;
}

std::string Simulation::non_finite_message(std::size_t i) const {
  std::ostringstream o;
  o << "non-finite state of particle " << particles.gid[i] << " at step " << step_
    << ", t = " << time_ << " s: x = (" << particles.x[i].transpose() << "), v = ("
    << particles.v[i].transpose() << "); the time step is probably too large for the stiffness";
  return o.str();
}

void Simulation::remove_lost_particles() {
  const Vec3 lo = cfg_.domain.lo, hi = cfg_.domain.hi;
  std::size_t i = 0;
  while (i < particles.n_local) {
    const Vec3& x = particles.x[i];
    const bool inside =
        (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all() && x.allFinite();
    if (inside) {
      ++i;
      continue;
    }
    ++counters_.lost_particles;
    if (x.allFinite())
      removed_energy_ += 0.5 * particles.mass[i] * particles.v[i].squaredNorm() -
                         particles.mass[i] * cfg_.gravity.dot(x);
    particles.copy(particles.n_local - 1, i);
    --particles.n_local;
  }
  particles.resize(particles.n_local);
}

void Simulation::rebuild() {
  ++counters_.rebuilds;
  // 1. Keep the springs of touching contacts, keyed by global ids.
  pair_history_.clear();
  wall_history_.clear();
  if (restored_) {
    // First rebuild of a restarted run: the checkpoint's springs.
    pair_history_ = std::move(restored_pair_history_);
    wall_history_ = std::move(restored_wall_history_);
    restored_ = false;
  } else {
    const Particles& cp = contact_view();
    pairs_.save_history(cp, pair_history_, ellipsoids_ ? &pair_warm_ : nullptr);
    for (const WallCandidate& c : wall_candidates_)
      if (c.touching)
        wall_history_.add(cp.gid[c.particle], wall_key(c.wall, c.facet), c.xi, Vec3::Zero(),
                          c.roll);
  }
  // 2. Drop ghosts and particles that left the domain (periodic axes wrap
  // them back first); migrate the rest.
  particles.clear_ghosts();
  // A wrap along gravity changes -m g.x by -g.(m shift) without any work
  // done: kept apart so the ledger's potential stays continuous.
  wrap_energy_ -= cfg_.gravity.dot(decomp_->wrap(particles));
  remove_lost_particles();
  // Insertion (factories): only owned particles exist now, and the
  // migration below sends the new ones to their owners.
  for (Fix* fix : fixes)
    if (fix->insertion_due(*this)) fix->insert(*this);
#ifndef NDEBUG
  // Debug builds check at every rebuild that migration neither loses nor
  // duplicates a particle.
  const long long before = global_count();
#endif
  decomp_->balance(particles);
  decomp_->exchange(particles, pair_history_, wall_history_);
#ifndef NDEBUG
  if (global_count() != before)
    throw std::logic_error("migration changed the particle count from " + std::to_string(before) +
                           " to " + std::to_string(global_count()));
#endif
  // Every sort_interval-th rebuild from the first (1: every rebuild; the
  // test was rebuilds % N == 1, never true for N = 1).
  if (cfg_.sort_interval > 0 && (counters_.rebuilds - 1) % cfg_.sort_interval == 0)
    sort_particles();
  decomp_->borders(particles, 2.0 * max_radius_ + cfg_.skin);
  pair_history_.finalize();
  wall_history_.finalize();
  // 3. Bin and rebuild the lists (on the sub-spheres for clumps).
  if (multisphere_) build_contact_view();
  const Particles& cp = contact_view();
  const DomainBox sub = decomp_->subdomain();
  // Ghost bodies' sub-spheres reach one bounding radius past the ghost layer.
  const double margin = (multisphere_ ? 3.0 : 2.0) * max_radius_ + cfg_.skin;
  grid_.build(cp.x, cp.size(), sub.lo - Vec3::Constant(margin), sub.hi + Vec3::Constant(margin),
              2.0 * max_contact_radius_ + cfg_.skin);
  pairs_.build(cp, grid_, cfg_.skin, pair_history_, multisphere_ ? kSubShift : 0);
  if (ellipsoids_) {
    // The ellipsoid pairs' last normals (warm starts) come back by gid pair.
    pair_warm_.assign(pairs_.size(), Vec3::Zero());
    const HistoryStore& store = pair_history_;
    if (!store.records().empty())
      for (std::size_t k = 0; k < pairs_.size(); ++k)
        if (const HistoryRecord* r =
                store.find_record(cp.gid[pairs_.first[k]], cp.gid[pairs_.second[k]]))
          pair_warm_[k] = r->normal;
    // Motion bounds restart from this pose; no pair is proved apart yet.
    ell_xref_.assign(cp.x.begin(), cp.x.end());
    ell_qref_.assign(cp.q.begin(), cp.q.end());
    ell_motion_.assign(cp.size(), 0.0);
    pair_clear_.assign(pairs_.size(), -1.0);
    ell_overlap_.assign(pairs_.size(), 0.0);
    ell_reff_.assign(pairs_.size(), 0.0);
    ell_cache_valid_ = false;
  }
  build_wall_candidates();
  x_at_build_.assign(cp.x.begin(), cp.x.begin() + cp.n_local);
  wall_pose_at_build_.resize(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) wall_pose_at_build_[w] = walls[w].pose;
}

void Simulation::sort_particles() {
  // Owned particles in cell order, so neighbours sit close in memory (the
  // pair loop then streams through cache instead of jumping). Safe at any
  // rebuild: contact history is keyed by global ids, not by slots.
  const DomainBox sub = decomp_->subdomain();
  const double cell = 2.0 * max_radius_ + cfg_.skin;
  sort_grid_.build(particles.x, particles.n_local, sub.lo - Vec3::Constant(cell),
                   sub.hi + Vec3::Constant(cell), cell);
  particles.permute(sort_grid_.order());
}

void Simulation::build_wall_candidates() {
  wall_candidates_.clear();
  const auto& dims = grid_.dims();
  const auto& order = grid_.order();
  const auto& start = grid_.start();
  const Particles& p = contact_view();
  const int nlocal = static_cast<int>(p.n_local);
  const double reach = max_contact_radius_ + cfg_.skin;
  for (int w = 0; w < static_cast<int>(walls.size()); ++w) {
    const Wall& wall = walls[w];
    for (int f = 0; f < static_cast<int>(wall.facets.size()); ++f) {
      const Facet& facet = wall.facets[f];
      auto near = [&](int i) {
        const Vec3 pb = wall.pose.to_body(p.x[i]);
        const double cut = p.radius[i] + cfg_.skin;
        if (facet.kind == FacetKind::plane) return (pb - facet.a).dot(facet.n) < cut;
        return distance_to_facet(facet, pb) < cut;
      };
      if (facet.kind == FacetKind::plane) {
        for (int i = 0; i < nlocal; ++i)
          if (near(i)) wall_candidates_.push_back({i, w, f});
        continue;
      }
      // World bounding box of the facet, grown by the reach; visit its cells.
      Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
      auto grow = [&](const Vec3& pb) {
        const Vec3 q = wall.pose.to_world(pb);
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      };
      if (facet.kind == FacetKind::rectangle) {
        for (int s : {-1, 1})
          for (int q : {-1, 1}) grow(facet.a + s * facet.hu * facet.u + q * facet.hw * facet.w);
      } else {
        grow(facet.a), grow(facet.b), grow(facet.c);
      }
      lo -= Vec3::Constant(reach);
      hi += Vec3::Constant(reach);
      const DomainBox sub = decomp_->subdomain();
      if ((hi.array() < sub.lo.array() - reach).any() ||
          (lo.array() > sub.hi.array() + reach).any())
        continue;
      const auto c0 = grid_.coords_of(lo), c1 = grid_.coords_of(hi);
      for (int z = c0[2]; z <= c1[2] && z < dims[2]; ++z)
        for (int y = c0[1]; y <= c1[1] && y < dims[1]; ++y)
          for (int x = c0[0]; x <= c1[0] && x < dims[0]; ++x) {
            const int cell = grid_.index(x, y, z);
            for (int k = start[cell]; k < start[cell + 1]; ++k) {
              const int i = order[k];
              if (i < nlocal && near(i)) wall_candidates_.push_back({i, w, f});
            }
          }
    }
  }
  // Group by particle, then wall (the mesh edge filter works per group).
  std::sort(wall_candidates_.begin(), wall_candidates_.end(),
            [](const WallCandidate& a, const WallCandidate& b) {
              if (a.particle != b.particle) return a.particle < b.particle;
              if (a.wall != b.wall) return a.wall < b.wall;
              return a.facet < b.facet;
            });
  if (!wall_history_.records().empty())
    for (WallCandidate& c : wall_candidates_) {
      const HistoryRecord* r =
          wall_history_.find_record(p.gid[c.particle], wall_key(c.wall, c.facet));
      c.xi = r ? r->xi : Vec3::Zero();
      c.roll = r ? r->roll : Vec3::Zero();
    }
}

void Simulation::step() {
  const double dt = cfg_.dt, half = 0.5 * dt;
  Particles& p = particles;
  profile_.start();
  const std::size_t n = p.n_local;
  // Half kick and drift, fused with the displacement watch of the lists.
  double dp2 = 0.0;
  auto watch = [&](double d2) { dp2 = d2 > dp2 || d2 != d2 ? d2 : dp2; };  // keeps a NaN
  // The sphere loops work on raw pointers held in locals: Eigen's vector
  // stores go through SSE types that may alias anything, so through the
  // std::vectors every data pointer was reloaded for every particle.
  auto kick_drift = [&](auto with_rotation) {
    Vec3 *x = p.x.data(), *v = p.v.data(), *omega = p.omega.data();
    const Vec3 *f = p.f.data(), *torque = p.torque.data(), *x0 = x_at_build_.data();
    const double *inv_mass = p.inv_mass.data(), *inv_inertia = p.inv_inertia.data();
    for (std::size_t i = 0; i < n; ++i) {
      v[i] += (half * inv_mass[i]) * f[i];
      if constexpr (with_rotation) omega[i] += (half * inv_inertia[i]) * torque[i];
      x[i] += dt * v[i];
      watch((x[i] - x0[i]).squaredNorm());
    }
  };
  if (shaped_) {
    // Rigid bodies: L += dt/2 T, free rotation over dt by the symplectic
    // splitting of core/rigid_body.hpp (NO_SQUISH family), L += dt/2 T at
    // the end of the step. Spheres among them keep the scalar path.
    rot_idx_.clear();  // capacity kept: no allocation in the step
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += (half * p.inv_mass[i]) * p.f[i];
      p.x[i] += dt * p.v[i];
      if (p.shape[i] < 0) {
        p.omega[i] += (half * p.inv_inertia[i]) * p.torque[i];
      } else {
        p.angmom[i] += half * p.torque[i];
        rot_idx_.push_back(static_cast<int>(i));
      }
      if (!multisphere_) watch((p.x[i] - x_at_build_[i]).squaredNorm());
    }
    // The free rotations, kRotateBatch bodies at a time (vectorised across
    // bodies), with omega at the new orientation.
    rotation_batches(
        p, rot_idx_,
        [dt](Quat* const* q, const Vec3* const* L, const Vec3* const* inv_I, Vec3* const* omega,
             int count) { free_rotate_batch(q, L, inv_I, omega, count, dt); });
    if (multisphere_) {
      // The lists are on sub-spheres: watch their displacement (rotation
      // moves them too).
      update_contact_view(0, n);
      for (std::size_t k = 0; k < sub_.n_local; ++k)
        watch((sub_.x[k] - x_at_build_[k]).squaredNorm());
      // A non-finite body shows in its sub-spheres: needs_rebuild names it.
    }
  } else if (rotation_) {
    kick_drift(std::true_type{});
  } else {
    kick_drift(std::false_type{});
  }
  ++step_;
  time_ += dt;
  ell_cache_valid_ = false;  // the bodies have moved
  update_walls();
  profile_.lap(StepPhase::kick_drift);
  bool insert = false;
  for (const Fix* fix : fixes) insert = insert || fix->insertion_due(*this);
  // On several ranks the ghost forward is posted before the rebuild vote:
  // its messages travel while the ranks wait for each other in the vote's
  // reduction (issue 24 item 2: one wait a step instead of two). A rebuild
  // step completes it and drops it (the rebuild sends new ghosts). The
  // ghosts get the same bits either way.
  const bool post_early = !insert && decomp_->size() > 1;
  if (post_early) decomp_->forward_begin(p);
  profile_.lap(StepPhase::forward);
  bool rebuild_now = insert;
  try {
    rebuild_now = needs_rebuild(dp2) || insert;
  } catch (...) {
    if (post_early) decomp_->forward_end(p);  // no request left in flight
    throw;
  }
  profile_.lap(StepPhase::vote);
  if (rebuild_now) {
    if (post_early) decomp_->forward_end(p);
    rebuild();
    profile_.lap(StepPhase::rebuild);
  } else {
    if (!post_early) decomp_->forward_begin(p);
    if (overlap_halo_) {
      halo_pending_ = true;  // ended in pair_forces(), after the owned pairs
    } else {
      decomp_->forward_end(p);
      if (multisphere_) update_contact_view(p.n_local, p.size());
    }
    profile_.lap(StepPhase::forward);
  }
  integrate_ledger(0.5);
  compute_forces();
  integrate_ledger(0.5);
  // A rebuild may have migrated particles: n_local can differ from n.
  const std::size_t m = p.n_local;
  if (shaped_) {
    rot_idx_.clear();
    for (std::size_t i = 0; i < m; ++i) {
      p.v[i] += (half * p.inv_mass[i]) * p.f[i];
      if (p.shape[i] < 0) {
        p.omega[i] += (half * p.inv_inertia[i]) * p.torque[i];
      } else {
        p.angmom[i] += half * p.torque[i];
        rot_idx_.push_back(static_cast<int>(i));
      }
    }
    rotation_batches(
        p, rot_idx_,
        [](Quat* const* q, const Vec3* const* L, const Vec3* const* inv_I, Vec3* const* omega,
           int count) { angular_velocity_batch(q, L, inv_I, omega, count); });
  } else {
    Vec3 *v = p.v.data(), *omega = p.omega.data();
    const Vec3 *f = p.f.data(), *torque = p.torque.data();
    const double *inv_mass = p.inv_mass.data(), *inv_inertia = p.inv_inertia.data();
    if (rotation_) {
      for (std::size_t i = 0; i < m; ++i) {
        v[i] += (half * inv_mass[i]) * f[i];
        omega[i] += (half * inv_inertia[i]) * torque[i];
      }
    } else {
      for (std::size_t i = 0; i < m; ++i) v[i] += (half * inv_mass[i]) * f[i];
    }
  }
  for (Fix* fix : fixes) fix->end_of_step(*this);
  profile_.lap(StepPhase::final_kick);
}

void Simulation::build_contact_view() {
  // One entry per sub-sphere of every owned body, then of every ghost body
  // (so entries [0, n_local) belong to owned bodies, as the lists expect).
  const Particles& p = particles;
  sub_.n_local = sub_.n_ghost = 0;
  std::size_t count = 0, owned = 0;
  auto entries = [&](std::size_t i) -> std::size_t {
    if (p.shape[i] < 0 || shapes.shapes[p.shape[i]].kind == ShapeKind::ellipsoid) return 1;
    return shapes.shapes[p.shape[i]].spheres.size();
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    count += entries(i);
    if (i + 1 == p.n_local) owned = count;
  }
  if (p.n_local == 0) owned = 0;
  sub_.resize(count);
  sub_body_.resize(count);
  sub_offset_.resize(count);
  sub_arm_.resize(count);
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    auto add = [&](int s, double r, const Vec3& off) {
      sub_.gid[k] = (p.gid[i] << kSubShift) | s;
      sub_.material[k] = p.material[i];
      sub_.radius[k] = r;
      sub_.mass[k] = p.mass[i];  // the body's: contact damping sees the body
      sub_.inv_mass[k] = p.inv_mass[i];
      sub_body_[k] = static_cast<int>(i);
      sub_offset_[k] = off;
      if (sub_.shaped) sub_.shape[k] = -1;
      ++k;
    };
    if (p.shape[i] < 0) {
      add(0, p.radius[i], Vec3::Zero());
    } else if (shapes.shapes[p.shape[i]].kind == ShapeKind::ellipsoid) {
      add(0, p.radius[i], Vec3::Zero());
      sub_.shape[k - 1] = p.shape[i];
    } else {
      const auto& sph = shapes.shapes[p.shape[i]].spheres;
      for (std::size_t s = 0; s < sph.size(); ++s)
        add(static_cast<int>(s), sph[s].radius, sph[s].offset);
    }
  }
  sub_.n_local = owned;
  sub_.n_ghost = count - owned;
  update_contact_view(0, p.size());
}

void Simulation::update_contact_view(std::size_t begin, std::size_t end) {
  // Entries of bodies [begin, end): position, velocity and spin of each
  // sub-sphere from its body (entries are stored in body order).
  const Particles& p = particles;
  std::size_t k = 0;
  if (begin > 0) {
    // First entry of body `begin`: entries are contiguous per body.
    k = begin >= p.n_local ? sub_.n_local : 0;
    while (k < sub_body_.size() && static_cast<std::size_t>(sub_body_[k]) < begin) ++k;
  }
  const std::size_t nk = sub_body_.size();
  for (std::size_t i = begin; i < end; ++i) {
    if (p.shape[i] < 0 || (sub_.shaped && sub_.shape[k] >= 0)) {  // sphere or ellipsoid
      sub_.x[k] = p.x[i];
      sub_.v[k] = p.v[i];
      sub_.omega[k] = p.omega[i];
      if (sub_.shaped) sub_.q[k] = p.q[i];
      sub_arm_[k].setZero();
      ++k;
      continue;
    }
    const Mat3 R = p.q[i].toRotationMatrix();
    for (; k < nk && static_cast<std::size_t>(sub_body_[k]) == i; ++k) {
      const Vec3 arm = R * sub_offset_[k];
      sub_arm_[k] = arm;
      sub_.x[k] = p.x[i] + arm;
      sub_.v[k] = p.v[i] + p.omega[i].cross(arm);
      sub_.omega[k] = p.omega[i];
    }
  }
}

void Simulation::sum_contact_forces() {
  // Body force = sum of its sub-spheres' forces; torque about the centre =
  // sum of arm x F plus the sub-spheres' own (tangential, rolling) torques.
  Particles& p = particles;
  for (std::size_t k = 0; k < sub_.n_local; ++k) {
    const int b = sub_body_[k];
    p.f[b] += sub_.f[k];
    p.torque[b] += sub_arm_[k].cross(sub_.f[k]) + sub_.torque[k];
  }
}

void Simulation::run(long long nsteps) {
  for (long long s = 0; s < nsteps; ++s) step();
}

void Simulation::compute_forces() {
  const std::size_t n = particles.n_local;
  {
    Vec3 *f = particles.f.data(), *torque = particles.torque.data();
    const double* mass = particles.mass.data();
    const Vec3 gravity = cfg_.gravity;
    for (std::size_t i = 0; i < n; ++i) {
      f[i] = mass[i] * gravity;
      torque[i].setZero();
    }
  }
  if (multisphere_)
    for (std::size_t k = 0; k < sub_.n_local; ++k) {
      sub_.f[k].setZero();
      sub_.torque[k].setZero();
    }
  contact_power_ = ContactPower{};
  wall_power_ = fix_power_ = 0.0;
  profile_.lap(StepPhase::other_forces);
  pair_forces();
  wall_forces_compute();
  profile_.lap(StepPhase::walls);
  if (multisphere_) sum_contact_forces();
  if (!fixes.empty()) {
    // The scene's forces (suction) do work too: their power for the ledger.
    f_before_fix_.assign(particles.f.begin(), particles.f.begin() + n);
    for (Fix* fix : fixes) fix->post_force(*this);
    for (std::size_t i = 0; i < n; ++i)
      fix_power_ += (particles.f[i] - f_before_fix_[i]).dot(particles.v[i]);
  }
  profile_.lap(StepPhase::other_forces);
}

void Simulation::integrate_ledger(double weight) {
  // Trapezoid in time: half of the last evaluation's power, half of this one's.
  const double h = weight * cfg_.dt;
  dissipated_ += h * contact_power_.dissipation;
  spring_work_ += h * contact_power_.spring;
  wall_work_ += h * wall_power_;
  fix_work_ += h * fix_power_;
}

void Simulation::pair_forces() {
  Vec3* record = nullptr;
  if (record_contacts_) {
    pair_force_.assign(pairs_.size(), Vec3::Zero());
    record = pair_force_.data();
    recorded_step_ = step_;
  }
  if (ellipsoids_) {
    pair_forces_ellipsoids();
    profile_.lap(StepPhase::pairs_interior);
    return;
  }
  Particles& p = contact_view();
  // Owned-owned pairs, then the pairs with a ghost: with the overlapped
  // halo the ghosts' states arrive in between (the same order either way,
  // so overlap on and off give the same bits).
  auto loop = [&](std::size_t k0, std::size_t k1) {
    if (cfg_.rolling == RollingModel::none)
      sphere_pair_loop<false>(p, pairs_, k0, k1, materials_, cfg_.dt, cfg_.rolling,
                              counters_.contacts_started, contact_power_, record);
    else
      sphere_pair_loop<true>(p, pairs_, k0, k1, materials_, cfg_.dt, cfg_.rolling,
                             counters_.contacts_started, contact_power_, record);
  };
  loop(0, pairs_.n_interior);
  profile_.lap(StepPhase::pairs_interior);
  if (halo_pending_) {
    decomp_->forward_end(p);
    halo_pending_ = false;
    profile_.lap(StepPhase::forward);
  }
  loop(pairs_.n_interior, pairs_.size());
  profile_.lap(StepPhase::pairs_ghost);
}

void Simulation::wall_forces_compute() {
  for (auto& f : wall_force_) f.setZero();
  for (auto& t : wall_torque_) t.setZero();
  std::fill(wall_power_each_.begin(), wall_power_each_.end(), 0.0);
  translating_.resize(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w)
    translating_[w] = walls[w].pose.R == Mat3::Identity() && walls[w].pose.omega.isZero(0.0);
  for (auto& rf : region_force_)
    for (auto& f : rf) f.setZero();
  Particles& p = contact_view();
  const double dt = cfg_.dt;
  const RollingModel rolling = cfg_.rolling;
  const std::size_t nc = wall_candidates_.size();
  std::size_t g0 = 0;
  while (g0 < nc) {
    // One group: the candidates of one particle against one wall.
    const int i = wall_candidates_[g0].particle, w = wall_candidates_[g0].wall;
    std::size_t g1 = g0;
    while (g1 < nc && wall_candidates_[g1].particle == i && wall_candidates_[g1].wall == w) ++g1;
    const Wall& wall = walls[w];
    // A wall that only translates (R exactly I, no spin: the box, a
    // vibrating bottom) skips the rotations: R^T d is d, R n is n and the
    // wall's velocity is v_ref, to the bit (a product with an exact 0 or 1
    // can change only the sign of a zero, which no later sum sees).
    const bool translating = translating_[w];
    const Vec3 xb = translating ? Vec3(p.x[i] - wall.pose.c) : wall.pose.to_body(p.x[i]);
    const double r = p.radius[i];
    const bool ell = is_ellipsoid(p, i);
    // The force of a sphere's contact with facet f (the last part of both
    // paths below).
    auto sphere_hit = [&](WallCandidate & c, const Facet& f, const Vec3& point_body, double overlap)
        __attribute__((always_inline)) {
      Vec3 n_body;
      if (f.kind == FacetKind::plane) {
        n_body = f.n;
      } else {
        const Vec3 d = xb - point_body;
        const double len = d.norm();
        n_body = len > 1e-12 * r ? Vec3(d / len) : f.n;
      }
      ContactGeometry g;
      g.normal = translating ? n_body : Vec3(wall.pose.R * n_body);
      g.overlap = overlap;
      g.r_eff = r;
      g.m_eff = p.mass[i];
      const double arm = r - 0.5 * overlap;
      const Vec3 point = p.x[i] - arm * g.normal;
      const Vec3 v_wall = translating ? wall.pose.v_ref : wall.pose.velocity_at(point);
      g.v_contact = p.v[i] - arm * p.omega[i].cross(g.normal) - v_wall;
      g.omega_a = p.omega[i];
      g.omega_b = wall.pose.omega;
      g.arm_a = arm;  // EDEM's lever: the contact point's distance from the centre
      g.arm_b = 0.0;  // a wall takes no rolling torque
      g.mass_a = p.mass[i];
      g.mass_b = 0.0;
      const PairCoefficients& coef = materials_.coeff(p.material[i], wall.material);
      const ContactResult res = hertz_mindlin(coef, g, dt, c.xi, rolling, &c.roll);
      contact_power_.add(res);
      // (the ledger's sum in the same order as before the per-wall powers)
      const double push = res.force.dot(v_wall);
      wall_power_ += push;
      wall_power_each_[w] += push;
      // A turning wall's work through the relative rolling models' torque.
      if (rolling != RollingModel::none) {
        const double turn = res.rolling_torque_b.dot(wall.pose.omega);
        wall_power_ -= turn;
        wall_power_each_[w] -= turn;
      }
      p.f[i] += res.force;
      // Without rolling resistance its torque is +0, which never changes a
      // torque sum (they start at +0): not added (sphere_pair.hpp).
      if (rolling == RollingModel::none)
        p.torque[i] += -arm * g.normal.cross(res.tangential);
      else
        p.torque[i] += -arm * g.normal.cross(res.tangential) + res.rolling_torque;
      wall_force_[w] -= res.force;
      wall_torque_[w] -= (point - wall.pose.ref).cross(res.force);
      if (rolling != RollingModel::none) wall_torque_[w] += res.rolling_torque_b;
      if (!wall.regions.empty()) {
        const Vec3 pb = translating ? Vec3(point - wall.pose.c) : wall.pose.to_body(point);
        for (std::size_t q = 0; q < wall.regions.size(); ++q) {
          const WallRegion& reg = wall.regions[q];
          if ((pb.array() >= reg.lo.array()).all() && (pb.array() <= reg.hi.array()).all())
            region_force_[w][q] -= res.force;
        }
      }
    };
    if (!ell && g1 == g0 + 1) {
      // One candidate (most groups): no other hit to filter against, so
      // straight to the force, as the general path would do.
      WallCandidate& c = wall_candidates_[g0];
      const Facet& f = wall.facets[c.facet];
      const ClosestPoint cp = closest_point(f, xb);
      const double overlap =
          f.kind == FacetKind::plane ? r - cp.signed_distance : r - (xb - cp.point).norm();
      if (overlap > 0.0) {
        c.touching = 1;
        sphere_hit(c, f, cp.point, overlap);
      } else {
        c.touching = 0;
        c.xi.setZero();
        c.roll.setZero();
      }
      g0 = g1;
      continue;
    }
    hits_.clear();
    for (std::size_t k = g0; k < g1; ++k) {
      WallCandidate& c = wall_candidates_[k];
      const Facet& f = wall.facets[c.facet];
      if (ell) {
        WallHit hit{k, Vec3::Zero(), Feature::face, 0.0};
        if (ellipsoid_facet_hit(ell_frame_[i], p, i, wall, f, hit)) hits_.push_back(hit);
        continue;
      }
      const ClosestPoint cp = closest_point(f, xb);
      const double overlap =
          f.kind == FacetKind::plane ? r - cp.signed_distance : r - (xb - cp.point).norm();
      if (overlap > 0.0) hits_.push_back({k, cp.point, cp.feature, overlap});
    }
    // Mesh edge filter: an edge or vertex hit that lies on a facet with a
    // face hit, or repeats another edge/vertex hit, is the same contact.
    const double tol = 1e-6 * r;
    for (std::size_t h = 0; h < hits_.size(); ++h) {
      WallHit& hit = hits_[h];
      if (hit.feature == Feature::face) continue;
      for (std::size_t o = 0; o < hits_.size() && hit.overlap > 0; ++o) {
        if (o == h) continue;
        const WallHit& other = hits_[o];
        if (other.feature == Feature::face) {
          const Facet& of = wall.facets[wall_candidates_[other.cand].facet];
          if (distance_to_facet(of, hit.point_body) < tol) hit.overlap = -1.0;
        } else if (o < h && other.overlap > 0 && (other.point_body - hit.point_body).norm() < tol) {
          hit.overlap = -1.0;
        }
      }
    }
    for (std::size_t k = g0; k < g1; ++k) wall_candidates_[k].touching = 0;
    for (const WallHit& hit : hits_) {
      if (hit.overlap <= 0.0) continue;
      WallCandidate& c = wall_candidates_[hit.cand];
      c.touching = 1;
      const Facet& f = wall.facets[c.facet];
      if (ell) {
        // Ellipsoid: normal, point and R* from the contact geometry; the
        // lever arm is the contact point's offset from the centre.
        ContactGeometry g;
        g.normal = wall.pose.R * hit.normal_body;
        g.overlap = hit.overlap;
        g.r_eff = hit.r_eff;
        g.m_eff = p.mass[i];
        const Vec3 point = wall.pose.to_world(hit.contact_body);
        const Vec3 arm = point - p.x[i];
        g.v_contact = p.v[i] + p.omega[i].cross(arm) - wall.pose.velocity_at(point);
        g.omega_a = p.omega[i];
        g.omega_b = wall.pose.omega;
        g.arm_a = arm.norm();
        g.arm_b = 0.0;
        g.mass_a = p.mass[i];
        g.mass_b = 0.0;
        const PairCoefficients& coef = materials_.coeff(p.material[i], wall.material);
        const ContactResult res = hertz_mindlin(coef, g, dt, c.xi, cfg_.rolling, &c.roll);
        p.f[i] += res.force;
        p.torque[i] += arm.cross(res.force) + res.rolling_torque;
        contact_power_.add(res);
        const double push = res.force.dot(wall.pose.velocity_at(point)),
                     turn = res.rolling_torque_b.dot(wall.pose.omega);
        wall_power_ += push;
        wall_power_ -= turn;
        wall_power_each_[w] += push - turn;
        wall_force_[w] -= res.force;
        wall_torque_[w] -= (point - wall.pose.ref).cross(res.force);
        wall_torque_[w] += res.rolling_torque_b;
        for (std::size_t q = 0; q < wall.regions.size(); ++q) {
          const WallRegion& reg = wall.regions[q];
          if ((hit.contact_body.array() >= reg.lo.array()).all() &&
              (hit.contact_body.array() <= reg.hi.array()).all())
            region_force_[w][q] -= res.force;
        }
        continue;
      }
      sphere_hit(c, f, hit.point_body, hit.overlap);
    }
    for (std::size_t k = g0; k < g1; ++k)
      if (!wall_candidates_[k].touching)
        wall_candidates_[k].xi.setZero(), wall_candidates_[k].roll.setZero();
    g0 = g1;
  }
}

long long Simulation::global_count() const {
  return decomp_->sum(static_cast<long long>(particles.n_local));
}

double Simulation::global_mass() const {
  double m = 0.0;
  for (std::size_t i = 0; i < particles.n_local; ++i) m += particles.mass[i];
  return decomp_->sum(m);
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  const Particles& p = particles;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    e += 0.5 * p.mass[i] * p.v[i].squaredNorm();
    if (shaped_ && p.shape[i] >= 0)
      e += 0.5 * p.omega[i].dot(p.angmom[i]);  // omega = I^-1 L, current at step end
    else
      e += 0.5 / p.inv_inertia[i] * p.omega[i].squaredNorm();
  }
  return decomp_->sum(e);
}

double Simulation::max_overlap_ratio() const {
  const Particles& p = contact_view();
  double m = 0.0;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    if (!pairs_.touching[k]) continue;
    const int a = pairs_.first[k], b = pairs_.second[k];
    const double ov = pair_overlap(p, k, nullptr);
    // Relative to the smaller body's smallest semi-axis (sphere: radius).
    auto size = [&](int i) {
      return is_ellipsoid(p, i) ? shapes.shapes[p.shape[i]].axes.minCoeff() : p.radius[i];
    };
    m = std::max(m, ov / std::min(size(a), size(b)));
  }
  for (const WallCandidate& c : wall_candidates_) {
    if (!c.touching) continue;
    const int i = c.particle;
    const double size =
        is_ellipsoid(p, i) ? shapes.shapes[p.shape[i]].axes.minCoeff() : p.radius[i];
    m = std::max(m, wall_overlap(c) / size);
  }
  return decomp_->max(m);
}

double Simulation::pair_overlap(const Particles& p, std::size_t k, double* r_eff) const {
  const int a = pairs_.first[k], b = pairs_.second[k];
  if (is_ellipsoid(p, a) || is_ellipsoid(p, b)) {
    if (ell_cache_valid_) {  // this pose's force evaluation found it (touching pairs only)
      if (r_eff) *r_eff = ell_reff_[k];
      return ell_overlap_[k];
    }
    // Otherwise the exact search, from the pair's last normal.
    Vec3 warm = pair_warm_[k];
    const EllipsoidContact c =
        ellipsoid_ellipsoid(ellipsoid_frame(entry_ellipsoid(p, a)),
                            ellipsoid_frame(entry_ellipsoid(p, b)), &warm, true);
    if (r_eff) *r_eff = c.r_eff;
    return c.overlap;
  }
  const double rs = p.radius[a] + p.radius[b];
  if (r_eff) *r_eff = p.radius[a] * p.radius[b] / rs;
  return rs - (p.x[a] - p.x[b]).norm();
}

double Simulation::wall_overlap(const WallCandidate& c) const {
  const Particles& p = contact_view();
  const Wall& wall = walls[c.wall];
  const Facet& f = wall.facets[c.facet];
  if (is_ellipsoid(p, c.particle)) {
    WallHit hit{0, Vec3::Zero(), Feature::face, 0.0};
    return ellipsoid_facet_hit(ellipsoid_frame(entry_ellipsoid(p, c.particle)), p, c.particle, wall,
                               f, hit)
               ? hit.overlap
               : 0.0;
  }
  const Vec3 xb = wall.pose.to_body(p.x[c.particle]);
  const ClosestPoint cp = closest_point(f, xb);
  const double r = p.radius[c.particle];
  return f.kind == FacetKind::plane ? r - cp.signed_distance : r - (xb - cp.point).norm();
}

double Simulation::elastic_energy() const {
  const Particles& p = contact_view();
  double e = 0.0;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    if (!pairs_.touching[k]) continue;
    const int a = pairs_.first[k], b = pairs_.second[k];
    const int low = p.gid[a] < p.gid[b] ? a : b;
    if (static_cast<std::size_t>(low) >= p.n_local) continue;  // counted by its owner
    double R = 0.0;
    const double ov = pair_overlap(p, k, &R);
    if (ov <= 0) continue;
    const auto& c = materials_.coeff(p.material[a], p.material[b]);
    // Normal Hertz potential + the tangential spring's 1/2 S_t |xi|^2.
    e += 8.0 / 15.0 * c.E_star * std::sqrt(R) * std::pow(ov, 2.5) +
         4.0 * c.G_star * std::sqrt(R * ov) * pairs_.xi[k].squaredNorm() +
         rolling_spring_energy(c, R, 2.0 * c.E_star * std::sqrt(R * ov), pairs_.roll[k]);
  }
  for (const WallCandidate& c : wall_candidates_) {
    if (!c.touching) continue;
    const int i = c.particle;
    double ov = 0.0, R = p.radius[i];
    if (is_ellipsoid(p, i)) {
      WallHit hit{0, Vec3::Zero(), Feature::face, 0.0};
      if (ellipsoid_facet_hit(ellipsoid_frame(entry_ellipsoid(p, i)), p, i, walls[c.wall],
                              walls[c.wall].facets[c.facet], hit))
        ov = hit.overlap, R = hit.r_eff;
    } else {
      ov = wall_overlap(c);
    }
    if (ov <= 0) continue;
    const auto& co = materials_.coeff(p.material[i], walls[c.wall].material);
    e += 8.0 / 15.0 * co.E_star * std::sqrt(R) * std::pow(ov, 2.5) +
         4.0 * co.G_star * std::sqrt(R * ov) * c.xi.squaredNorm() +
         rolling_spring_energy(co, R, 2.0 * co.E_star * std::sqrt(R * ov), c.roll);
  }
  return decomp_->sum(e);
}

double Simulation::potential_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < particles.n_local; ++i)
    e -= particles.mass[i] * cfg_.gravity.dot(particles.x[i]);
  return decomp_->sum(e);
}

EnergyBalance Simulation::energy_balance() const {
  EnergyBalance b;
  b.kinetic = kinetic_energy();
  b.wrapped = decomp_->sum(wrap_energy_);
  b.potential = potential_energy() - b.wrapped;
  b.elastic = elastic_energy();
  // Running integrals up to the last force evaluation: the trapezoid's
  // second half of this step is already in (integrate_ledger(0.5) after).
  b.dissipated = decomp_->sum(dissipated_);
  b.wall_work = decomp_->sum(wall_work_);
  b.fix_work = decomp_->sum(fix_work_);
  b.spring_work = decomp_->sum(spring_work_);
  b.removed = decomp_->sum(removed_energy_);
  b.inserted = decomp_->sum(inserted_energy_);
  b.initial = ledger_initial_;
  b.potential_change = b.potential - ledger_pe0_;
  b.error = b.kinetic + b.potential + b.elastic + b.dissipated + b.removed - b.initial -
            b.wall_work - b.fix_work - b.spring_work - b.inserted;
  const double turnover = ledger_ke0_ + std::abs(b.potential - ledger_pe0_) + b.dissipated +
                          std::abs(b.wall_work) + std::abs(b.fix_work) + std::abs(b.spring_work) +
                          b.kinetic + b.removed + std::abs(b.inserted);
  b.relative_error = turnover > 0 ? std::abs(b.error) / turnover : 0.0;
  return b;
}

bool Simulation::owned_contacts(ContactTable& out) const {
  out = ContactTable{};
  if (recorded_step_ != step_ || pair_force_.size() != pairs_.size()) return false;
  const Particles& cp = contact_view();
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    if (!pairs_.touching[k]) continue;
    const int a = pairs_.first[k], b = pairs_.second[k];
    // The lower id is first; the rank that owns it writes the contact (an
    // owned-ghost pair is listed on both ranks).
    if (static_cast<std::size_t>(a) >= cp.n_local) continue;
    double r_eff = 0;
    const double overlap = pair_overlap(cp, k, &r_eff);
    // From b towards a: the pair's common normal for ellipsoids, else the
    // line of the (sub-)sphere centres.
    const Vec3 n = is_ellipsoid(cp, a) || is_ellipsoid(cp, b)
                       ? pair_warm_[k]
                       : Vec3((cp.x[a] - cp.x[b]).normalized());
    const Vec3& xa = multisphere_ ? particles.x[sub_body_[a]] : cp.x[a];
    const Vec3& xb = multisphere_ ? particles.x[sub_body_[b]] : cp.x[b];
    const int shift = multisphere_ ? kSubShift : 0;
    out.id.push_back(cp.gid[a] >> shift);
    out.id.push_back(cp.gid[b] >> shift);
    for (int d = 0; d < 3; ++d) out.points.push_back(xa[d]);
    for (int d = 0; d < 3; ++d) out.points.push_back(xb[d]);
    for (int d = 0; d < 3; ++d) out.force.push_back(pair_force_[k][d]);
    out.normal_force.push_back(pair_force_[k].dot(n));
    out.overlap.push_back(overlap);
  }
  return true;
}

long long Simulation::contact_count() const {
  const Particles& particles = contact_view();
  long long c = 0;
  for (std::size_t k = 0; k < pairs_.size(); ++k)
    if (pairs_.touching[k]) {
      // An owned-ghost pair is listed on two ranks: count it on the rank
      // owning the lower gid only.
      const int a = pairs_.first[k], b = pairs_.second[k];
      const int low = particles.gid[a] < particles.gid[b] ? a : b;
      if (static_cast<std::size_t>(low) < particles.n_local) ++c;
    }
  return decomp_->sum(c);
}

std::vector<Vec3> Simulation::wall_forces() const {
  std::vector<Vec3> out(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w)
    for (int d = 0; d < 3; ++d) out[w][d] = decomp_->sum(wall_force_[w][d]);
  return out;
}

std::vector<Vec3> Simulation::wall_torques() const {
  std::vector<Vec3> out(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w)
    for (int d = 0; d < 3; ++d) out[w][d] = decomp_->sum(wall_torque_[w][d]);
  return out;
}

std::vector<double> Simulation::wall_powers() const {
  std::vector<double> out(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) out[w] = decomp_->sum(wall_power_each_[w]);
  return out;
}

std::vector<Vec3> Simulation::region_forces(int w) const {
  std::vector<Vec3> out(region_force_[w].size());
  for (std::size_t q = 0; q < out.size(); ++q)
    for (int d = 0; d < 3; ++d) out[q][d] = decomp_->sum(region_force_[w][q][d]);
  return out;
}

}  // namespace seeddem
