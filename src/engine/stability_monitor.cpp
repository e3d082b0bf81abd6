#include "engine/stability_monitor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/simulation.hpp"
#include "neighbor/neighbor_list.hpp"

namespace seeddem {

namespace {

double wall_surface_speed(const MotionLaw& m, double diagonal) {
  double v = 0;
  if (m.translation == MotionLaw::Translation::sine)
    v += 2.0 * M_PI * m.frequency * m.amplitude;
  else if (m.translation == MotionLaw::Translation::linear)
    v += m.velocity.norm();
  else if (m.translation == MotionLaw::Translation::table)
    for (std::size_t i = 0; i + 1 < m.table_t.size(); ++i)  // the fastest segment
      v = std::max(v, (m.table_d[i + 1] - m.table_d[i]).norm() / (m.table_t[i + 1] - m.table_t[i]));
  if (m.rotates) v += std::abs(m.angular_velocity) * diagonal;
  return v;
}

// Largest overlap / smaller radius of this rank's owned particles against
// every particle it holds (owned and ghosts) and against every wall facet;
// the particle index is returned in `who`. Only called when a limit is
// crossed, so it builds its own cell grid rather than reading the engine's
// lists.
double worst_overlap(const Simulation& sim, std::size_t& who) {
  const Particles& p = sim.particles;
  const std::size_t n = p.size();
  double worst = -std::numeric_limits<double>::infinity();
  who = 0;
  if (p.n_local == 0) return worst;
  Vec3 lo = p.x[0], hi = p.x[0];
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!p.x[i].allFinite()) continue;
    lo = lo.cwiseMin(p.x[i]);
    hi = hi.cwiseMax(p.x[i]);
    rmax = std::max(rmax, p.radius[i]);
  }
  CellGrid grid;
  grid.build(p.x, n, lo - Vec3::Constant(rmax), hi + Vec3::Constant(rmax), 2.0 * rmax);
  const auto& dims = grid.dims();
  for (std::size_t i = 0; i < p.n_local; ++i) {
    if (!p.x[i].allFinite()) continue;
    const auto c = grid.coords_of(p.x[i]);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int ix = c[0] + dx, iy = c[1] + dy, iz = c[2] + dz;
          if (ix < 0 || iy < 0 || iz < 0 || ix >= dims[0] || iy >= dims[1] || iz >= dims[2])
            continue;
          const int cell = grid.index(ix, iy, iz);
          for (int k = grid.start()[cell]; k < grid.start()[cell + 1]; ++k) {
            const std::size_t j = static_cast<std::size_t>(grid.order()[k]);
            if (j == i) continue;
            const double ov = p.radius[i] + p.radius[j] - (p.x[i] - p.x[j]).norm();
            const double r = ov / std::min(p.radius[i], p.radius[j]);
            if (r > worst) worst = r, who = i;
          }
        }
    for (const Wall& w : sim.walls) {
      const Vec3 xb = w.pose.to_body(p.x[i]);
      for (const Facet& f : w.facets) {
        const ClosestPoint cp = closest_point(f, xb);
        const double ov = f.kind == FacetKind::plane ? p.radius[i] - cp.signed_distance
                                                     : p.radius[i] - (xb - cp.point).norm();
        if (ov / p.radius[i] > worst) worst = ov / p.radius[i], who = i;
      }
    }
  }
  return worst;
}

// [request, non-finite, speed^2, overlap] by max, [lost, particles] by sum.
// Applied to blocks of 6 doubles (the type_ of the monitor).
extern "C" void max4_sum2(void* in, void* inout, int* len, MPI_Datatype*) {
  const double* a = static_cast<const double*>(in);
  double* b = static_cast<double*>(inout);
  for (int k = 0; k < 6 * *len; k += 6) {
    for (int j = 0; j < 4; ++j) b[k + j] = std::max(a[k + j], b[k + j]);
    b[k + 4] += a[k + 4];
    b[k + 5] += a[k + 5];
  }
}

}  // namespace

StabilityMonitor::StabilityMonitor(MPI_Comm comm, StabilityLimits limits)
    : comm_(comm), limits_(limits) {
  MPI_Comm_rank(comm_, &rank_);
  limits_.interval = std::max<long long>(1, limits_.interval);
  MPI_Op_create(&max4_sum2, 1, &op_);
  MPI_Type_contiguous(6, MPI_DOUBLE, &type_);
  MPI_Type_commit(&type_);
}

void StabilityMonitor::begin(Simulation& sim) {
  count_before_ = sim.global_count();
  lost_before_ = sim.decomposition().sum(static_cast<long long>(sim.counters().lost_particles));
}

StabilityMonitor::~StabilityMonitor() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized) return;
  if (op_ != MPI_OP_NULL) MPI_Op_free(&op_);
  if (type_ != MPI_DATATYPE_NULL) MPI_Type_free(&type_);
}

double StabilityMonitor::plausible_speed(const Simulation& sim, double max_insertion_speed) {
  const SimulationConfig& cfg = sim.config();
  const Vec3 ext = cfg.domain.hi - cfg.domain.lo;
  const double g = cfg.gravity.norm();
  const double h = g > 0 ? std::abs(ext.dot(cfg.gravity.cwiseAbs() / g)) : 0.0;
  const double diagonal = ext.norm();
  double vw = 0;
  for (const Wall& w : sim.walls) vw = std::max(vw, wall_surface_speed(w.motion, diagonal));
  return std::sqrt(2.0 * g * h) + vw + max_insertion_speed;
}

void StabilityMonitor::derive_speed_limits(const Simulation& sim, double max_insertion_speed) {
  const double v = std::max(plausible_speed(sim, max_insertion_speed), 0.1);
  if (limits_.speed_warn <= 0) limits_.speed_warn = v;
  if (limits_.speed_stop <= 0) limits_.speed_stop = 3.0 * v;
  if (limits_.speed_warn > limits_.speed_stop) limits_.speed_warn = limits_.speed_stop;
}

std::string StabilityMonitor::locate(const Simulation& sim, int what, double value) const {
  const Particles& p = sim.particles;
  struct {
    double v;
    int rank;
  } local{-std::numeric_limits<double>::infinity(), rank_}, global{};
  std::size_t who = 0;
  if (what == 0) {
    local.v = worst_overlap(sim, who);
  } else {
    for (std::size_t i = 0; i < p.n_local; ++i) {
      const bool bad = !p.x[i].allFinite() || !p.v[i].allFinite();
      const double s = what == 2 ? (bad ? 1.0 : 0.0) : (bad ? 0.0 : p.v[i].norm());
      if (s > local.v) local.v = s, who = i;
    }
  }
  if (p.n_local == 0) local.v = -std::numeric_limits<double>::infinity();
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE_INT, MPI_MAXLOC, comm_);
  double buf[8] = {-1, 0, 0, 0, 0, 0, 0, 0};
  if (rank_ == global.rank && p.n_local > 0) {
    buf[0] = static_cast<double>(p.gid[who]);
    for (int c = 0; c < 3; ++c) buf[1 + c] = p.x[who][c], buf[4 + c] = p.v[who][c];
    buf[7] = p.radius[who];
  }
  MPI_Bcast(buf, 8, MPI_DOUBLE, global.rank, comm_);
  std::ostringstream o;
  o.precision(4);
  o << "particle " << static_cast<long long>(buf[0]) << " at x = (" << buf[1] << ", " << buf[2]
    << ", " << buf[3] << ") m, v = (" << buf[4] << ", " << buf[5] << ", " << buf[6]
    << ") m/s, radius " << buf[7] << " m";
  (void)value;
  return o.str();
}

StabilityVerdict StabilityMonitor::check(const Simulation& sim, int request) {
  const auto t0 = std::chrono::steady_clock::now();
  ++checks_;
  StabilityVerdict v;
  // [request, non-finite, speed^2, overlap, lost so far, particles]
  double local[6] = {static_cast<double>(request), 0, 0, 0, 0, 0}, global[6] = {};
  if (limits_.enabled) {
    const Particles& p = sim.particles;
    double v2 = 0;
    bool bad = false;
    for (std::size_t i = 0; i < p.n_local; ++i) {
      const double s2 = p.v[i].squaredNorm();
      v2 = std::max(v2, s2);
      bad |= !(s2 < std::numeric_limits<double>::infinity()) || !p.x[i].allFinite();
    }
    local[1] = bad ? 1.0 : 0.0;
    local[2] = v2;
    // max_overlap_ratio is itself collective (all ranks call check()).
    local[3] = sim.max_overlap_ratio();
    local[4] = static_cast<double>(sim.counters().lost_particles);
    local[5] = static_cast<double>(p.n_local);
  }
  // One reduction of 6 doubles (a user op: max of 4, sum of 2).
  MPI_Allreduce(local, global, 1, type_, op_, comm_);
  v.request = static_cast<int>(global[0]);
  v.stop_requested = v.request > 0;
  if (!limits_.enabled) {
    seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return v;
  }
  v.non_finite = global[1] > 0;
  v.max_speed = std::sqrt(global[2]);
  v.max_overlap = global[3];
  const long long lost_total = static_cast<long long>(global[4]);
  const long long count = static_cast<long long>(global[5]);
  if (lost_before_ < 0) lost_before_ = lost_total, count_before_ = count + lost_total;
  v.lost = lost_total - lost_before_;
  const long long count_then = std::max<long long>(1, count_before_);
  lost_before_ = lost_total;
  count_before_ = count;
  auto head = [&] {
    std::ostringstream o;
    o << "step " << sim.step_count() << ", t = " << sim.time() << " s: ";
    return o.str();
  };
  auto pct = [](double r) {
    std::ostringstream o;
    o.precision(3);
    o << 100.0 * r << " %";
    return o.str();
  };
  auto num = [](double x) {
    std::ostringstream o;
    o.precision(4);
    o << x;
    return o.str();
  };
  if (v.non_finite) {
    v.level = StabilityVerdict::Level::stop;
    v.message = head() + "non-finite position or velocity of " + locate(sim, 2, 1.0) +
                "; the time step is probably too large for the stiffness";
  } else if (v.max_overlap > limits_.overlap_stop) {
    v.level = StabilityVerdict::Level::stop;
    v.message = head() + "largest overlap " + pct(v.max_overlap) + " of the radius (" +
                locate(sim, 0, v.max_overlap) + ") above guards.overlap_stop " +
                pct(limits_.overlap_stop);
  } else if (v.lost > limits_.lost_stop * static_cast<double>(count_then)) {
    v.level = StabilityVerdict::Level::stop;
    v.message = head() + std::to_string(v.lost) + " of " + std::to_string(count_then) +
                " particles left the domain since the last check, " +
                std::to_string(limits_.interval) + " steps ago (above guards.lost_stop " +
                pct(limits_.lost_stop) + "; largest speed now " + num(v.max_speed) + " m/s)";
  } else if (v.max_speed > limits_.speed_stop) {
    v.level = StabilityVerdict::Level::stop;
    v.message = head() + "largest speed " + num(v.max_speed) + " m/s (" +
                locate(sim, 1, v.max_speed) + ") above guards.speed_max " +
                num(limits_.speed_stop) + " m/s";
  } else {
    // Warn once, then again each time the quantity doubles.
    std::string w;
    if (v.max_overlap > limits_.overlap_warn && v.max_overlap > 2.0 * overlap_reported_) {
      overlap_reported_ = v.max_overlap;
      w = "largest overlap " + pct(v.max_overlap) + " of the radius (" +
          locate(sim, 0, v.max_overlap) + ") above guards.overlap_warn " +
          pct(limits_.overlap_warn);
    }
    if (v.max_speed > limits_.speed_warn && v.max_speed > 2.0 * speed_reported_) {
      speed_reported_ = v.max_speed;
      w += (w.empty() ? "" : "; ") + std::string("largest speed ") + num(v.max_speed) + " m/s (" +
           locate(sim, 1, v.max_speed) + ") above guards.speed_warn " + num(limits_.speed_warn) +
           " m/s";
    }
    if (v.lost > 0 && !lost_reported_) {
      lost_reported_ = true;
      w += (w.empty() ? "" : "; ") + std::to_string(v.lost) +
           " particle(s) left the domain since the last check (warned once)";
    }
    if (!w.empty()) {
      v.level = StabilityVerdict::Level::warn;
      v.message = head() + w;
    }
  }
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

std::string StabilityMonitor::check_energy(const Simulation& sim) {
  if (!limits_.enabled || limits_.energy_warn <= 0) return {};
  const auto t0 = std::chrono::steady_clock::now();
  const EnergyBalance b = sim.energy_balance();  // collective
  ++energy_.checks;
  energy_.max_relative_error = std::max(energy_.max_relative_error, b.relative_error);
  std::string w;
  if (energy_.warned_step < 0 && b.relative_error > limits_.energy_warn) {
    energy_.warned_step = sim.step_count();
    energy_.warned_time = sim.time();
    energy_.warned_relative_error = b.relative_error;
    std::ostringstream o;
    o.precision(3);
    o << "step " << sim.step_count() << ", t = " << sim.time() << " s: energy balance error "
      << 100.0 * b.relative_error << " % of the energy turned over (" << b.error
      << " J) above guards.energy_warn " << 100.0 * limits_.energy_warn
      << " %: the run creates or loses energy the ledger cannot account for, most likely a "
         "time step too large for the stiffness (warned once; summary.json "
         "guards.energy_warning)";
    w = o.str();
  }
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return w;
}

}  // namespace seeddem
