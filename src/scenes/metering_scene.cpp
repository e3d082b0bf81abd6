#include "scenes/metering_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "geometry/wall.hpp"
#include "scenes/metering_design.hpp"
#include "scenes/scene_util.hpp"
#include "scenes/seeding_indices.hpp"

namespace seeddem {

namespace {

using scene_util::fmt;
using scene_util::vec_node;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// The metering input's angles are degrees, and say so in their key (issue
// 25: `cone_angle: 1.0472`, meant as radians, was a 1 degree cone). The bare
// name is refused with the one to write, before its value is read.
void refuse_bare_angle(const InputNode& n, const std::string& key) {
  if (n.has(key))
    n.fail(key, "angles carry their unit in the key: write " + key +
                    "_deg (degrees; the bare name is no longer read)");
}

// Point of the plate plane (y = 0) at radius r and angle phi from the bottom.
Vec3 plate_point(double r, double phi) { return {r * std::sin(phi), 0.0, -r * std::cos(phi)}; }

// Two triangles of the quad a b c d, oriented so that their normal has a
// positive component along `inward` (the side the seeds are on).
void add_quad(std::vector<Facet>& f, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d,
              const Vec3& inward) {
  Facet t1 = make_triangle(a, b, c), t2 = make_triangle(a, c, d);
  if (t1.n.dot(inward) < 0) {
    t1 = make_triangle(a, c, b);
    t2 = make_triangle(a, d, c);
  }
  f.push_back(t1);
  f.push_back(t2);
}

// Reads one pull's end (assumptions 3 / 3b, 4 / 4b) from `node`: either
// `mouth_key` (x the mouth radius) or `gap_key` (x the throat diameter), not
// both. A block that gives only mouth_key drops an inherited gap_key. The
// values passed in are the fallbacks.
void read_pull_end(const InputNode& node, const std::string& mouth_key, const std::string& gap_key,
                   const std::string& what, double& mouth_factor, double& gap_factor) {
  mouth_factor = node.positive(mouth_key, mouth_factor);
  gap_factor = node.positive(gap_key, gap_factor);
  if (node.has(mouth_key) && node.has(gap_key))
    node.fail(gap_key, "give either " + mouth_key + " (" + what + " set by the cone's mouth) or " +
                           gap_key + " (set by the throat), not both");
  if (node.has(mouth_key)) gap_factor = 0;
}

}  // namespace

double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0) a += 2.0 * kPi;
  return a - kPi;
}

// ---------------------------------------------------------------- suction model

double SuctionModel::mouth_radius(double d) const {
  return 0.5 * d + cone_depth * std::tan(0.5 * cone_angle);
}
double SuctionModel::seat_gap(double) const { return cone_depth * std::tan(0.5 * cone_angle); }
double SuctionModel::capture_range(double d) const {
  if (capture_gap_factor > 0) return capture_gap_factor * d - seat_gap(d);  // assumption 3b
  return range_factor * mouth_radius(d);                                    // assumption 3
}
double SuctionModel::leak_range(double d) const {
  if (leak_gap_factor > 0) return leak_gap_factor * d - seat_gap(d);  // assumption 4b
  return leak_range_factor * mouth_radius(d);                         // assumption 4
}
double SuctionModel::capture_end(double d) const { return seat_gap(d) + capture_range(d); }
double SuctionModel::leak_end(double d) const { return seat_gap(d) + leak_range(d); }
double SuctionModel::reach(double d) const { return std::max(capture_end(d), leak_end(d)); }
double SuctionModel::sealed_force(double d) const {
  return efficiency * pressure * kPi * d * d / 4.0;  // assumption 1: NP x throat area
}
double SuctionModel::leak(double d) const {
  const double q = 0.5 * d / mouth_radius(d);
  return leak_fraction * q * q;  // assumption 4
}
namespace {
double quadratic_profile(double gap, double s0, double range) {
  if (gap <= s0) return 1.0;
  if (gap >= s0 + range) return 0.0;
  const double u = 1.0 - (gap - s0) / range;
  return u * u;
}
}  // namespace
double SuctionModel::profile(double gap, double d) const {
  return quadratic_profile(gap, seat_gap(d), capture_range(d));  // assumption 3 (3b)
}
double SuctionModel::leak_profile(double gap, double d) const {
  return quadratic_profile(gap, seat_gap(d), leak_range(d));  // assumption 4 (4b)
}
double SuctionModel::plate_angle(double t) const {
  return angular_velocity * std::max(0.0, t - start_time);
}

// ---------------------------------------------------------------- drop model

DropModel::Path DropModel::path(const Vec3& x, const Vec3& v) const {
  const double g = gravity;
  Path p;
  // 1. Free flight to the tube inlet (z = inlet_height).
  const double dz = x.z() - inlet_height;
  if (dz > 0) p.t1 = (v.z() + std::sqrt(v.z() * v.z() + 2.0 * g * dz)) / g;
  const double x1 = x.x() + v.x() * p.t1;
  const double v1 = std::hypot(v.x(), v.z() - g * p.t1);
  // 2. Sliding down the straight tube: a = g (sin beta - mu cos beta); the
  // funnel turns the inlet speed along the tube without loss (assumption).
  const double sb = std::sin(tube_angle), cb = std::cos(tube_angle);
  const double a = g * (sb - tube_friction * cb);
  if (a > 1e-12)
    p.t2 = (-v1 + std::sqrt(v1 * v1 + 2.0 * a * tube_length)) / a;
  else if (v1 > 1e-12)
    p.t2 = tube_length / v1;  // no acceleration: constant speed (a seed that stops is not modelled)
  else
    p.t2 = std::sqrt(2.0 * tube_length / g);
  const double v2 = v1 + std::max(a, 0.0) * p.t2;
  // The tube points backwards (-x), against the belt's motion.
  p.x_outlet = x1 - tube_length * cb;
  // 3. Free fall from the outlet onto the (sticky) belt.
  const double vd = v2 * sb;
  p.t3 = (-vd + std::sqrt(vd * vd + 2.0 * g * outlet_height)) / g;
  p.x_land = p.x_outlet - v2 * cb * p.t3;
  return p;
}

void DropModel::land(const Vec3& x, const Vec3& v, double t, double& t_land, double& x_land) const {
  const Path p = path(x, v);
  x_land = p.x_land;
  t_land = t + p.t1 + p.t2 + p.t3;
}

// ---------------------------------------------------------------- the fix

void MeteringSuction::post_force(Simulation& sim) {
  MeteringScene& sc = scene_;
  const SuctionModel& m = sc.suction();
  const double t = sim.time();
  const int nh = sc.total_holes();
  local_min_loc_.assign(nh, {1e300, -1});
  cand_.clear();
  Particles& p = sim.particles;
  if (t >= m.start_time) {
    double reach_max = 0, r_row_max = 0;
    for (std::size_t k = 0; k < sc.rows().size(); ++k) {
      reach_max = std::max(reach_max, sc.reach(static_cast<int>(k)));
      r_row_max = std::max(r_row_max, sc.rows()[k].radius);
    }
    const double theta = m.plate_angle(t);
    for (std::size_t i = 0; i < p.n_local; ++i) {
      const Vec3& x = p.x[i];
      const double r = p.radius[i];
      if (x.y() > r + reach_max) continue;  // far from the plate
      const double rho = std::hypot(x.x(), x.z());
      const double phi = std::atan2(x.x(), -x.z());
      for (std::size_t k = 0; k < sc.rows().size(); ++k) {
        const MeteringRow& row = sc.rows()[k];
        const double reach = sc.reach(static_cast<int>(k));
        if (std::abs(rho - row.radius) > r + reach) continue;
        const double pitch = 2.0 * kPi / row.holes;
        long long h = std::llround((phi - row.phase - theta) / pitch);
        h = ((h % row.holes) + row.holes) % row.holes;
        const double psi = wrap_angle(row.phase + pitch * static_cast<double>(h) + theta);
        if (psi < m.start_angle || psi > m.cutoff_angle) continue;  // assumption 5
        const Vec3 hp = plate_point(row.radius, psi);
        const Vec3 d = hp - x;
        const double dist = d.norm();
        const double gap = dist - r;
        if (gap >= reach || dist <= 0) continue;
        const int g = sc.hole_offset(static_cast<int>(k)) + static_cast<int>(h);
        cand_.push_back({i, static_cast<int>(k), g, gap, d / dist});
        if (gap < local_min_loc_[g].gap) local_min_loc_[g] = {gap, static_cast<int>(p.gid[i])};
      }
    }
  }
  // The sealing seed of every hole over all ranks (assumption 4).
  global_min_loc_.resize(nh);
  MPI_Allreduce(local_min_loc_.data(), global_min_loc_.data(), nh, MPI_DOUBLE_INT, MPI_MINLOC,
                sim.decomposition().comm());
  for (const Candidate& c : cand_) {
    const double d = sc.rows()[c.row].hole_diameter;
    const SuctionModel& mr = sc.suction(c.row);
    const double w = mr.profile(c.gap, d);
    double force = mr.sealed_force(d) * w;
    if (global_min_loc_[c.hole].gid != static_cast<int>(p.gid[c.particle])) {
      // Assumption 4: the sealed hole's remaining flow and its leak.
      const double w_min = mr.profile(global_min_loc_[c.hole].gap, d);
      force =
          mr.sealed_force(d) * (w * (1.0 - w_min) + mr.leak(d) * mr.leak_profile(c.gap, d) * w_min);
    }
    p.f[c.particle] += force * c.to_hole;  // assumption 2
  }
}

void MeteringSuction::end_of_step(Simulation& sim) {
  MeteringScene& sc = scene_;
  const SuctionModel& m = sc.suction();
  const double t = sim.time();
  if (t < m.start_time) return;
  const double theta = m.plate_angle(t);
  Particles& p = sim.particles;
  const bool refill = sc.refill_enabled();
  if (refill) sc.refill_begin_step(p, sim.decomposition().comm());
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const Vec3& x = p.x[i];
    if (x.x() >= sc.park_x()) continue;
    const double r = p.radius[i];
    if (refill && sc.spilled(x, r)) {
      sc.refill_spilled(p, i);
      continue;
    }
    const double rho = std::hypot(x.x(), x.z());
    const double phi = std::atan2(x.x(), -x.z());
    for (std::size_t k = 0; k < sc.rows().size(); ++k) {
      const MeteringRow& row = sc.rows()[k];
      const double reach = sc.reach(static_cast<int>(k));
      if (x.y() > r + reach || std::abs(rho - row.radius) > r + reach) continue;
      const double pitch = 2.0 * kPi / row.holes;
      long long h = std::llround((phi - row.phase - theta) / pitch);
      h = ((h % row.holes) + row.holes) % row.holes;
      const double psi = wrap_angle(row.phase + pitch * static_cast<double>(h) + theta);
      // Released by the cut-off: the hole has just left the vacuum sector.
      if (psi <= m.cutoff_angle || psi > m.cutoff_angle + pitch) continue;
      const double gap = (plate_point(row.radius, psi) - x).norm() - r;
      if (gap >= reach) continue;
      ReleaseEvent e;
      e.time = t;
      e.row = static_cast<int>(k);
      e.hole = static_cast<int>(h);
      e.gid = static_cast<double>(p.gid[i]);
      e.mass = p.mass[i];
      e.x = x;
      e.v = p.v[i];
      sc.local_releases().push_back(e);
      // Back into the box (seed_refill.hpp) or out of the DEM: moved beyond
      // the domain, the next rebuild drops it. Either way a shift by one
      // vector per hole crossing: seeds released together (a multiple:
      // touching seeds on one hole) keep their distances, where setting x to
      // one value pressed them into each other (the overlap guard stopped a
      // run with doubles, 41 % overlap at x = park_x).
      const double unwrapped = row.phase + pitch * static_cast<double>(h) + theta;
      if (!refill || !sc.refill_released(
                         p, i, static_cast<int>(k),
                         crossing_index(unwrapped - m.cutoff_angle, row.holes, static_cast<int>(h)),
                         plate_point(row.radius, psi)))
        p.x[i].x() += sc.park_shift();
      p.v[i].setZero();
      p.omega[i].setZero();
      break;
    }
  }
}

// ---------------------------------------------------------------- the refill

bool MeteringScene::spilled(const Vec3& x, double r) const {
  return x.z() < box_floor_ - r || x.y() > box_back_ + r;
}

namespace {
// A refilled seed may touch the seed it was released with (their contact
// overlap, ~1 um, is kept by the group shift), nothing else.
constexpr double kRefillMargin = -0.02;  // x its radius
}  // namespace

void MeteringScene::refill_begin_step(const Particles& p, MPI_Comm comm) {
  // 4 mm: a hole group placed at a site reaches ~2 mm from it, a seed ~0.9 mm
  // further; a seed falling from a spill site marks the release site 4 mm
  // below it busy.
  constexpr double kClear = 4e-3;
  MPI_Comm_rank(comm, &refill_rank_);
  MPI_Comm_size(comm, &refill_ranks_);
  const std::size_t nr = sites_.release.size(), n = nr + sites_.spill.size();
  site_busy_local_.assign(n, 0);
  site_busy_.assign(n, 0);
  const double z_low = sites_.release.front().z() - kClear;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    if (p.x[i].z() < z_low) continue;  // the bed and the box: far below the sites
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3& s = k < nr ? sites_.release[k] : sites_.spill[k - nr];
      if ((p.x[i] - s).squaredNorm() < kClear * kClear) site_busy_local_[k] = 1;
    }
  }
  MPI_Allreduce(site_busy_local_.data(), site_busy_.data(), static_cast<int>(n), MPI_INT, MPI_MAX,
                comm);
}

bool MeteringScene::refill_released(Particles& p, std::size_t i, int row, long long crossing,
                                    const Vec3& hole_point) {
  // Row k takes the sites k, k + rows, ...: consecutive crossings of one row
  // go to different sites, a site is reused after sites / rows crossings.
  const long long ns = static_cast<long long>(sites_.release.size());
  const long long nr = static_cast<long long>(rows_.size());
  const long long k = ((crossing * nr + row) % ns + ns) % ns;
  const Vec3 x = p.x[i] + (sites_.release[static_cast<std::size_t>(k)] - hole_point);
  // Busy: a particle of some rank near the site at the start of this step
  // (the seeds of this group moved in this step are not in it). Used on
  // several ranks only: on one rank the exact overlap check below sees every
  // particle (and the 1-rank sweeps of docs/metering.md were run so).
  if ((refill_ranks_ > 1 && site_busy_[static_cast<std::size_t>(k)]) ||
      !sphere_free(p, x, p.radius[i], i, kRefillMargin * p.radius[i])) {
    ++refill_parked_;
    return false;
  }
  p.x[i] = x;
  ++refilled_released_;
  return true;
}

void MeteringScene::refill_spilled(Particles& p, std::size_t i) {
  p.v[i].setZero();
  p.omega[i].setZero();
  const std::size_t nr = sites_.release.size();
  for (std::size_t k = 0; k < sites_.spill.size(); ++k) {
    if (static_cast<int>(k % static_cast<std::size_t>(refill_ranks_)) != refill_rank_) continue;
    if (refill_ranks_ > 1 && site_busy_[nr + k]) continue;  // as in refill_released
    const Vec3& s = sites_.spill[k];
    if (sphere_free(p, s, p.radius[i], i, 0.05 * p.radius[i])) {
      p.x[i] = s;
      site_busy_[nr + k] = 1;
      ++refilled_spilled_;
      return;
    }
  }
  ++refill_parked_;
  p.x[i].x() += park_shift_;
}

// ---------------------------------------------------------------- the scene

Vec3 MeteringScene::hole_position(int row, int hole, double t) const {
  const MeteringRow& r = rows_[row];
  return plate_point(r.radius, r.phase + 2.0 * kPi * hole / r.holes + suction_.plate_angle(t));
}

int MeteringScene::nearest_hole(int row, const Vec3& x, double t) const {
  const MeteringRow& r = rows_[row];
  const double pitch = 2.0 * kPi / r.holes;
  const double phi = std::atan2(x.x(), -x.z());
  long long h = std::llround((phi - r.phase - suction_.plate_angle(t)) / pitch);
  return static_cast<int>(((h % r.holes) + r.holes) % r.holes);
}

MeteringScene::MeteringScene(const InputNode& root, MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  const InputNode mt = root.child("metering");

  // ---- plate ----
  const InputNode plate = mt.child("plate");
  const double diameter = plate.positive("diameter");
  const std::string plate_mat = plate.string("material");
  const double av = plate.number("angular_velocity");
  if (!(av > 0)) plate.fail("angular_velocity", "AV must be > 0 rad/s");
  const double t0 = plate.in_range("start_time", 0.1, 0.0, 1e9, false, true);
  // 12 to 100000 facets round the plate (1e9 ended in bad_alloc).
  const int segments = static_cast<int>(plate.integer_in("segments", 120, 12, 100000));
  plate.finish();

  // ---- suction model ----
  suction_.angular_velocity = av;
  suction_.start_time = t0;
  refuse_bare_angle(mt, "cone_angle");
  suction_.cone_angle = mt.in_range("cone_angle_deg", 0.0, 180.0, true, true) * kDeg;
  suction_.cone_depth = mt.in_range("cone_depth", 0.5e-3, 0.0, 1e9, false, true);
  const InputNode vac = mt.child("vacuum");
  suction_.pressure = vac.positive("negative_pressure");
  refuse_bare_angle(vac, "start_angle");
  refuse_bare_angle(vac, "cutoff_angle");
  suction_.start_angle = vac.in_range("start_angle_deg", -180.0, 180.0, false, false) * kDeg;
  suction_.cutoff_angle = vac.in_range("cutoff_angle_deg", -180.0, 180.0, false, false) * kDeg;
  if (suction_.cutoff_angle <= suction_.start_angle)
    vac.fail("cutoff_angle_deg",
             "must be greater than start_angle_deg (angles from the bottom, in the "
             "direction of rotation)");
  vac.finish();
  if (auto s = mt.optional_child("suction")) {
    suction_.efficiency = s->in_range("efficiency", 1.0, 0.0, 1.0, true, false);
    read_pull_end(*s, "range_factor", "capture_gap_factor", "capture", suction_.range_factor,
                  suction_.capture_gap_factor);
    suction_.leak_fraction = s->in_range("leak_fraction", 0.1, 0.0, 1.0, false, false);
    suction_.leak_range_factor = suction_.range_factor;  // the default leak range
    read_pull_end(*s, "leak_range_factor", "leak_gap_factor", "leak range",
                  suction_.leak_range_factor, suction_.leak_gap_factor);
    s->finish();
  }

  // ---- seeds ----
  const InputNode seeds = mt.child("seeds");
  const std::string seed_mat = seeds.string("material");
  const long long count = seeds.integer("count");
  if (count <= 0) seeds.fail("count", "must be > 0");
  const InputNode dia = seeds.child("diameter");
  const double d_mean = dia.positive("mean");
  const double d_std = dia.in_range("std", 0.0, 0.0, 1e9, false, true);
  const double d_min = dia.positive("min", d_mean), d_max = dia.positive("max", d_mean);
  if (!(d_min <= d_mean && d_mean <= d_max)) dia.fail("min", "need min <= mean <= max");
  if (d_std > 0 && !(d_min < d_max)) dia.fail("max", "a distribution needs min < max");
  dia.finish();
  seeds.finish();

  // ---- scrapers (before the rows: a row's gate defaults to these) ----
  double scr_clear = 1.2e-3, scr_len = 6e-3, scr_h = 4e-3;
  std::string scr_mat = plate_mat;
  if (auto s = mt.optional_child("scraper")) {
    scr_clear = s->positive("clearance", scr_clear);
    scr_len = s->positive("length", scr_len);
    scr_h = s->positive("height", scr_h);
    scr_mat = s->string("material", plate_mat);
    s->finish();
  }

  // ---- rows of holes ----
  for (const InputNode& rn : mt.list("rows")) {
    MeteringRow r;
    r.name = rn.string("name");
    r.radius = rn.positive("radius");
    r.hole_diameter = rn.positive("hole_diameter");
    r.holes = static_cast<int>(rn.integer_in("holes", 1, 100000));
    refuse_bare_angle(rn, "phase");
    refuse_bare_angle(rn, "scraper_angle");
    r.phase = rn.number("phase_deg", 0.0) * kDeg;
    r.scraper_angle = rn.in_range("scraper_angle_deg", -180.0, 180.0, false, false) * kDeg;
    r.scraper_clearance = rn.in_range("scraper_clearance", scr_clear, 0.0, 1.0, true, true);
    // The row's own free parameters of the suction model (default: the
    // scene-wide metering.suction ones).
    SuctionModel rs = suction_;
    const std::optional<InputNode> row_s = rn.optional_child("suction");
    if (row_s) {
      const InputNode& s = *row_s;
      read_pull_end(s, "range_factor", "capture_gap_factor", "capture", rs.range_factor,
                    rs.capture_gap_factor);
      rs.leak_fraction =
          s.in_range("leak_fraction", suction_.leak_fraction, 0.0, 1.0, false, false);
      read_pull_end(s, "leak_range_factor", "leak_gap_factor", "leak range", rs.leak_range_factor,
                    rs.leak_gap_factor);
      rs.efficiency = s.in_range("efficiency", suction_.efficiency, 0.0, 1.0, true, false);
      s.finish();
    }
    // Both pulls must end outside the cone's seat; the error names the block
    // that set the gap (the row's, or the scene-wide one it inherited).
    const double d = r.hole_diameter;
    for (const auto& [key, what, factor, range] :
         {std::tuple{"capture_gap_factor", "capture", rs.capture_gap_factor, rs.capture_range(d)},
          std::tuple{"leak_gap_factor", "leak", rs.leak_gap_factor, rs.leak_range(d)}}) {
      if (range > 0) continue;
      const bool own = row_s && row_s->has(key);
      (own ? *row_s : mt.child("suction"))
          .fail(key, std::string(own ? "" : "row '" + r.name + "': ") + "the " + what + " gap " +
                         fmt(factor * d * 1e3, " mm") + " is inside the cone's seat s0 = " +
                         fmt(rs.seat_gap(d) * 1e3, " mm") + " (cone_depth tan(CA/2))");
    }
    // A hole at least as wide as the smallest seed swallows it.
    if (r.hole_diameter >= d_min)
      rn.fail("hole_diameter", "hole " + fmt(r.hole_diameter * 1e3, " mm") +
                                   " is not smaller than the smallest seed " +
                                   fmt(d_min * 1e3, " mm") + " (metering.seeds.diameter.min)");
    if (r.radius + suction_.mouth_radius(r.hole_diameter) >= 0.5 * diameter)
      rn.fail("radius",
              "the hole circle does not fit on the plate (diameter " + fmt(diameter, " m") + ")");
    rn.finish();
    rows_.push_back(r);
    row_suction_.push_back(rs);
    row_reach_.push_back(rs.reach(r.hole_diameter));
  }
  if (rows_.empty() || rows_.size() > 2) mt.fail("rows", "give one or two rows of holes");
  offsets_ = {0};
  for (const MeteringRow& r : rows_) offsets_.push_back(offsets_.back() + r.holes);
  // Holes must not overlap (their cone mouths): every pair, both rows.
  {
    const auto rows_nodes = mt.list("rows");
    for (std::size_t a = 0; a < rows_.size(); ++a)
      for (std::size_t b = a; b < rows_.size(); ++b)
        for (int i = 0; i < rows_[a].holes; ++i)
          for (int j = (a == b ? i + 1 : 0); j < rows_[b].holes; ++j) {
            const Vec3 pa =
                plate_point(rows_[a].radius, rows_[a].phase + 2.0 * kPi * i / rows_[a].holes);
            const Vec3 pb =
                plate_point(rows_[b].radius, rows_[b].phase + 2.0 * kPi * j / rows_[b].holes);
            const double need = suction_.mouth_radius(rows_[a].hole_diameter) +
                                suction_.mouth_radius(rows_[b].hole_diameter);
            if ((pa - pb).norm() < need)
              rows_nodes[b].fail(a == b ? "holes" : "radius",
                                 "holes overlap: hole " + std::to_string(i) + " of row '" +
                                     rows_[a].name + "' and hole " + std::to_string(j) +
                                     " of row '" + rows_[b].name + "' are " +
                                     fmt((pa - pb).norm() * 1e3, " mm") +
                                     " apart, their cone mouths need " + fmt(need * 1e3, " mm"));
          }
  }

  // ---- seed box ----
  const InputNode box = mt.child("seed_box");
  const double bx0 = box.number("x_min"), bx1 = box.number("x_max");
  if (bx1 <= bx0) box.fail("x_max", "must exceed x_min");
  const double depth = box.positive("depth");
  const double floor = box.number("floor");
  const double height = box.positive("height");
  const std::string box_mat = box.string("material", plate_mat);
  double ag_amp = 0, ag_freq = 0;
  if (auto ag = box.optional_child("agitator")) {
    ag_amp = ag->in_range("amplitude", 0.0, 0.0, 1e9, false, true);
    ag_freq = ag->positive("frequency", 10.0);
    if (ag_amp >= 0.25 * depth) ag->fail("amplitude", "must be below a quarter of the box depth");
    ag->finish();
  }
  refill_ = box.boolean("refill", false);
  box_floor_ = floor;
  box_back_ = depth + ag_amp;
  if (floor <= -0.5 * diameter) box.fail("floor", "the box floor must lie above the plate's rim");
  // The plate is the box's front wall: a box corner beyond the plate's rim
  // leaves a gap between the rim, the floor and the side wall through which
  // seeds leak out of the box (issue 7: the first demo lost 192 seeds through
  // the corner x = 0.060, z = -0.085, 104 mm from the centre of a 100 mm
  // plate).
  for (const double x : {bx0, bx1})
    for (const double z : {floor, floor + height})
      if (std::hypot(x, z) > 0.5 * diameter)
        box.fail(x == bx0 ? "x_min" : "x_max",
                 "the box corner (x " + fmt(x, " m") + ", z " + fmt(z, " m") + ") lies " +
                     fmt(std::hypot(x, z) * 1e3, " mm") +
                     " from the plate centre, beyond the plate's rim (" +
                     fmt(0.5e3 * diameter, " mm") +
                     "): seeds leak out through the gap; move the side wall in or the floor up");
  box.finish();

  // ---- belt, drop, measurement ----
  const InputNode belt = mt.child("belt");
  spacing_ = belt.positive("spacing");
  for (const MeteringRow& r : rows_)
    if (r.holes != rows_[0].holes)
      mt.fail("rows", "both rows need the same hole count (one belt for both rows)");
  if (belt.has("speed")) {
    belt_speed_ = belt.number("speed");
    if (!(belt_speed_ > 0)) belt.fail("speed", "belt speed must be > 0 m/s");
  } else {
    belt_speed_ = metering::belt_speed(spacing_, av, rows_[0].holes);
  }
  belt.finish();
  if (auto d = mt.optional_child("drop")) {
    drop_.inlet_height = d->number("inlet_height", drop_.inlet_height);
    drop_.tube_length = d->positive("tube_length", drop_.tube_length);
    refuse_bare_angle(*d, "tube_angle");
    refuse_bare_angle(*d, "release_angle_std");
    drop_.tube_angle = d->in_range("tube_angle_deg", 60.0, 0.0, 90.0, true, false) * kDeg;
    drop_.tube_friction = d->in_range("tube_friction", drop_.tube_friction, 0.0, 1e9, false, true);
    drop_.outlet_height = d->positive("outlet_height", drop_.outlet_height);
    // Scatter of the release and the tube transit (seed_transit.hpp); both
    // default to 0, the deterministic drop.
    scatter_.release_angle_std =
        d->in_range("release_angle_std_deg", 0.0, 0.0, 30.0, false, false) * kDeg;
    scatter_.tube_time_cv = d->in_range("tube_time_cv", 0.0, 0.0, 1.0, false, false);
    const long long sseed = d->integer("scatter_seed", 1);
    if (sseed < 0) d->fail("scatter_seed", "must be >= 0");
    scatter_.seed = static_cast<std::uint64_t>(sseed);
    d->finish();
  }
  drop_.gravity = 9.81;
  spacings_wanted_ = 180;
  if (auto m = mt.optional_child("measurement")) {
    spacings_wanted_ = m->integer("spacings", 180);
    if (spacings_wanted_ < 1) m->fail("spacings", "must be >= 1");
    m->finish();
  }

  // ---- the fill: a lattice in the box, from the floor up ----
  const double r_max = 0.5 * (d_std > 0 ? d_max : d_mean);
  const double lattice = 2.2 * r_max;
  const double clear = 0.02 * r_max;
  const Vec3 fill_lo(bx0 + clear, clear, floor + clear);
  const Vec3 fill_hi(bx1 - clear, depth - ag_amp - clear, floor + height - clear);
  const auto n_along = [&](double span) {
    return static_cast<long long>(std::floor((span - 2.0 * r_max) / lattice)) + 1;
  };
  const long long per_layer =
      n_along(fill_hi.x() - fill_lo.x()) * n_along(fill_hi.y() - fill_lo.y());
  if (per_layer < 1) mt.child("seed_box").fail("depth", "the box is thinner than one seed");
  const long long layers = (count + per_layer - 1) / per_layer;
  const double fill_top = floor + clear + static_cast<double>(layers - 1) * lattice + 2.0 * r_max;
  // The lattice (spacing 2.2 r_max, solid fraction ~0.4) is loose: the seeds
  // settle to a random packing before the plate starts. The settled bed top
  // is estimated from the seed volume at a solid fraction of 0.6 (issue 7:
  // the first demo, 1900 seeds in a 95 x 8 mm box, settled to a bed whose
  // top, -73 mm averaged over x, is within 2 mm of this estimate, -75 mm,
  // while the lattice reached -51 mm). The lattice may stand above the box top (it falls
  // straight down into the box), the settled bed may not.
  if (refill_) {
    // 8 sites 5 mm apart (a hole group spans ~ +-2 mm): per row a site is
    // reused after 4 crossings (>= 0.12 s at AV 3.5 rad/s, in which a seed
    // falls > 70 mm: the site is clear), rows alternate.
    const int nr = static_cast<int>(rows_.size());
    try {
      sites_ = seeddem::refill_sites(bx0, bx1, floor + height, 0.5 * (depth - ag_amp), 0.5 * d_mean,
                                     5e-3, 8);
    } catch (const std::invalid_argument& e) {
      mt.child("seed_box").fail("refill", e.what());
    }
    const std::size_t per_row = sites_.release.size() / static_cast<std::size_t>(nr);
    if (per_row == 0)
      mt.child("seed_box").fail("refill", "the seed box is too narrow for one refill site per row");
    sites_.release.resize(per_row * static_cast<std::size_t>(nr));  // rows alternate exactly
  }
  const double seed_volume = kPi / 6.0 * (d_mean * d_mean * d_mean + 3.0 * d_mean * d_std * d_std);
  settled_top_ = floor + static_cast<double>(count) * seed_volume / (0.6 * (bx1 - bx0) * depth);
  if (fill_top > 0.5 * diameter)
    mt.child("seeds").fail(
        "count", std::to_string(count) + " seeds need " + std::to_string(layers) +
                     " lattice layers up to z = " + fmt(fill_top, " m") + ", above the plate");
  if (settled_top_ > floor + height)
    mt.child("seeds").fail("count",
                           std::to_string(count) +
                               " seeds settle to a bed up to z = " + fmt(settled_top_, " m") +
                               " (estimate), above the box top " + fmt(floor + height, " m"));
  // Rising side: the held seeds leave the box over the top of the x_max side
  // wall, which reaches the plate. If the wall (distances from the plate
  // centre between its top corner and its floor corner) crosses a row's ring
  // [R - r_max, R + r_max], the seeds held by that row run into it (issue 7:
  // the first demo's wall top, x 0.060, z -0.045, lay on the outer circle).
  {
    const double d_top = std::hypot(bx1, floor + height), d_floor = std::hypot(bx1, floor);
    for (const MeteringRow& r : rows_)
      if (bx1 < r.radius + r_max && d_top < r.radius + r_max && d_floor > r.radius - r_max)
        mt.child("seed_box")
            .fail("height", "the top of the x_max side wall (x " + fmt(bx1, " m") + ", z " +
                                fmt(floor + height, " m") + ") is " + fmt(d_top * 1e3, " mm") +
                                " from the plate centre: the seeds held by row '" + r.name +
                                "' (radius " + fmt(r.radius * 1e3, " mm") +
                                ") run into the wall; lower the box top below the row");
  }
  if (root.has("insertion"))
    root.fail("insertion", "the metering scene fills its seed box itself; remove 'insertion'");
  YAML::Node raw = root.raw();
  {
    YAML::Node ins(YAML::NodeType::Map);
    ins["material"] = seed_mat;
    ins["count"] = count;
    if (d_std > 0) {
      ins["radius"]["mean"] = 0.5 * d_mean;
      ins["radius"]["std"] = 0.5 * d_std;
      ins["radius"]["min"] = 0.5 * d_min;
      ins["radius"]["max"] = 0.5 * d_max;
    } else {
      ins["radius"] = 0.5 * d_mean;
    }
    ins["method"] = "lattice";
    ins["spacing"] = lattice;
    ins["region"]["min"] = vec_node(fill_lo);
    // Up to the lattice's top layer, which may stand above the box top.
    ins["region"]["max"] =
        vec_node(Vec3(fill_hi.x(), fill_hi.y(), std::max(fill_hi.z(), fill_top + clear)));
    YAML::Node list(YAML::NodeType::Sequence);
    list.push_back(ins);
    raw["insertion"] = list;
  }

  // ---- the vacuum sector must sweep the seed box (the filling zone) ----
  const auto mt_vac = mt.child("vacuum");
  for (const MeteringRow& r : rows_) {
    bool fills = false;
    for (int q = 0; q < 3600 && !fills; ++q) {
      const double phi = -kPi + (q + 0.5) * 2.0 * kPi / 3600.0;
      const Vec3 hp = plate_point(r.radius, phi);
      // The hole must dip at least one seed diameter into the settled bed
      // (issue 7: the first demo's inner row, lowest point z = -67 mm, ran
      // 7 mm above a bed whose top was at -74 mm and caught nothing).
      fills = phi >= suction_.start_angle && phi <= suction_.cutoff_angle && hp.x() >= bx0 &&
              hp.x() <= bx1 && hp.z() >= floor && hp.z() <= settled_top_ - d_mean;
    }
    if (!fills)
      mt_vac.fail("start_angle_deg", "the vacuum sector never reaches the seed box: row '" + r.name +
                                     "' passes through no filled part of the box with the "
                                     "vacuum on (it must dip one seed diameter into the "
                                     "settled bed, estimated top z = " +
                                     fmt(settled_top_, " m") +
                                     "; raise metering.seeds.count or lower the row)");
  }
  if (suction_.cutoff_angle + 2.0 * kPi / rows_[0].holes > kPi)
    mt_vac.fail("cutoff_angle_deg", "must be at least one hole pitch below 180 deg");

  // ---- simulation.domain and duration when not given ----
  const double R = 0.5 * diameter;
  const Vec3 need_lo(-R - 0.005, -0.002, floor - 0.005);
  const Vec3 need_hi(R + 0.005, depth + ag_amp + 0.005, R + 0.005);
  if (root.has("simulation")) {
    if (!raw["simulation"]["domain"]) {
      raw["simulation"]["domain"]["min"] = vec_node(need_lo);
      raw["simulation"]["domain"]["max"] = vec_node(need_hi);
    }
    // The first hole that saw the whole vacuum sector reaches the cut-off at
    // measure_from; then `spacings` + 2 holes more per row.
    const double sweep = (suction_.cutoff_angle - suction_.start_angle) / av;
    measure_from_ = t0 + sweep;
    if (!raw["simulation"]["duration"]) {
      const double pitch_t = 2.0 * kPi / rows_[0].holes / av;
      raw["simulation"]["duration"] =
          measure_from_ + static_cast<double>(spacings_wanted_ + 2) * pitch_t;
    }
  }

  build_common(*this, root, comm);
  const DomainBox& dom = sim->config().domain;
  if ((dom.lo.array() > need_lo.array()).any() || (dom.hi.array() < need_hi.array()).any()) {
    std::ostringstream o;
    o << "must contain the plate and the seed box: at least min [" << need_lo.transpose()
      << "] max [" << need_hi.transpose() << "] (or leave simulation.domain out)";
    root.child("simulation").fail("domain", o.str());
  }
  park_x_ = dom.hi.x() + 1.0;
  park_shift_ = park_x_ - dom.lo.x();
  if (plan.duration <= measure_from_)
    root.child("simulation")
        .fail("duration", "ends before the first measured hole reaches the cut-off (t = " +
                              fmt(measure_from_, " s") + ")");

  // ---- walls ----
  const MaterialTable& mats = sim->materials();
  const int seed_m = mats.index_of(seed_mat);
  if (seed_m < 0) mt.child("seeds").fail("material", "unknown material '" + seed_mat + "'");
  auto wall_material = [&](const std::string& name, const InputNode& node, const char* key) {
    const int w = mats.index_of(name);
    if (w < 0) node.fail(key, "unknown material '" + name + "'");
    if (!mats.has_interaction(seed_m, w))
      root.fail("interactions",
                "no interaction for materials '" + seed_mat + "' and '" + name + "'");
    return w;
  };
  {  // the plate: a triangle fan, normal +y, rotating about -Y at AV
    Wall w;
    w.name = "plate";
    w.material = wall_material(plate_mat, mt, "plate");
    for (int s = 0; s < segments; ++s) {
      const Vec3 a = plate_point(R, 2.0 * kPi * s / segments);
      const Vec3 b = plate_point(R, 2.0 * kPi * (s + 1) / segments);
      Facet f = make_triangle(Vec3::Zero(), b, a);
      if (f.n.y() < 0) f = make_triangle(Vec3::Zero(), a, b);
      w.facets.push_back(f);
    }
    w.motion.rotates = true;
    w.motion.axis = Vec3(0, -1, 0);
    w.motion.center = Vec3::Zero();
    w.motion.angular_velocity = av;
    w.motion.rotation_start = t0;
    sim->walls.push_back(std::move(w));
  }
  const double y_out = depth + ag_amp + 0.001;
  {  // seed box: floor and sides
    Wall w;
    w.name = "seed_box";
    w.material = wall_material(box_mat, mt, "seed_box");
    const double z1 = floor + height;
    add_quad(w.facets, {bx0, 0, floor}, {bx1, 0, floor}, {bx1, y_out, floor}, {bx0, y_out, floor},
             Vec3::UnitZ());
    add_quad(w.facets, {bx0, 0, floor}, {bx0, y_out, floor}, {bx0, y_out, z1}, {bx0, 0, z1},
             Vec3::UnitX());
    add_quad(w.facets, {bx1, 0, floor}, {bx1, y_out, floor}, {bx1, y_out, z1}, {bx1, 0, z1},
             -Vec3::UnitX());
    sim->walls.push_back(std::move(w));
  }
  {  // back wall = agitator
    Wall w;
    w.name = "agitator";
    w.material = wall_material(box_mat, mt, "seed_box");
    add_quad(w.facets, {bx0, depth, floor}, {bx1, depth, floor}, {bx1, depth, floor + height},
             {bx0, depth, floor + height}, -Vec3::UnitY());
    if (ag_amp > 0) {
      w.motion.translation = MotionLaw::Translation::sine;
      w.motion.direction = Vec3::UnitY();
      w.motion.amplitude = ag_amp;
      w.motion.frequency = ag_freq;
    }
    sim->walls.push_back(std::move(w));
  }
  for (const MeteringRow& r : rows_) {  // scrapers: a gate of two blades per row
    Wall w;
    w.name = "scraper_" + r.name;
    w.material = wall_material(scr_mat, mt, "scraper");
    const double phi = r.scraper_angle;
    const Vec3 tang(std::cos(phi), 0, std::sin(phi)), rad(std::sin(phi), 0, -std::cos(phi));
    const Vec3 up = scr_h * Vec3::UnitY();
    for (int side : {+1, -1}) {
      const Vec3 tip = (r.radius + side * r.scraper_clearance) * rad;
      const Vec3 end = tip + scr_len * std::sqrt(0.5) * (tang + side * rad);
      // Upstream face towards the arriving seeds.
      add_quad(w.facets, tip, end, end + up, tip + up, -tang + side * rad);
    }
    sim->walls.push_back(std::move(w));
  }
  // The fill lattice stands above the box top (it falls into the box), so
  // its top layers reach the scrapers, which stand above the box's x_max
  // wall: a seed that starts inside a blade is shot out at the first step
  // (the demo's stopped at step 10 on the overlap guard, 52 % overlap, 12.8
  // m/s). Such sites are left empty.
  {
    Particles& p = sim->particles;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < p.n_local; ++i) {
      bool inside = false;
      for (const Wall& w : sim->walls) {
        if (w.name.rfind("scraper_", 0) != 0) continue;
        for (const Facet& f : w.facets)
          if (distance_to_facet(f, p.x[i]) < p.radius[i]) inside = true;
      }
      if (inside) continue;
      if (kept != i) p.copy(i, kept);
      ++kept;
    }
    scraper_sites_removed_ = static_cast<long long>(p.n_local - kept);
    p.n_local = kept;
    p.resize(kept);
    // The cost estimate of `seeddem check` (rank 0's: it holds the fill)
    // counts the seeds that stay.
    plan.body_groups.at(0).bodies -= scraper_sites_removed_;
  }
  fix_ = std::make_unique<MeteringSuction>(*this);
  sim->fixes.push_back(fix_.get());

  // ---- derived quantities for `seeddem check` ----
  const Material& sm = mats.material(seed_m);
  seed_mass_mean_ =
      sm.density * kPi / 6.0 * (d_mean * d_mean * d_mean + 3.0 * d_mean * d_std * d_std);
  metering::SuctionBalanceInput sb;
  sb.seed_mass = seed_mass_mean_;
  sb.hole_speed = av * rows_[0].radius;
  sb.hole_circle_radius = rows_[0].radius;
  sb.lever_r2 = 0.5 * rows_[0].hole_diameter;
  const metering::SuctionBalance bal = metering::suction_balance(sb);
  derived.push_back({"mean seed mass", fmt(seed_mass_mean_ * 1e6, " mg")});
  derived.push_back({"belt speed", fmt(belt_speed_, " m/s")});
  derived.push_back({"hole speed (row 0)", fmt(av * rows_[0].radius, " m/s")});
  derived.push_back({"eq. (13) minimum pressure", fmt(bal.P_min, " Pa")});
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    const MeteringRow& r = rows_[k];
    const SuctionModel& m = row_suction_[k];
    derived.push_back(
        {"suction on a sealed hole, row " + r.name,
         fmt(m.sealed_force(r.hole_diameter) * 1e3, " mN") + " (" +
             fmt(m.sealed_force(r.hole_diameter) / (seed_mass_mean_ * 9.81)) +
             " x weight), reach " + fmt(m.reach(r.hole_diameter) * 1e3, " mm") +
             "; capture to gap " + fmt(m.capture_end(r.hole_diameter) * 1e3, " mm") +
             (m.capture_gap_factor > 0 ? " (capture_gap_factor " + fmt(m.capture_gap_factor) + ")"
                                       : " (range_factor " + fmt(m.range_factor) + ")") +
             ", leak_fraction " + fmt(m.leak_fraction) + " (k " + fmt(m.leak(r.hole_diameter)) +
             "), leak pull to gap " + fmt(m.leak_end(r.hole_diameter) * 1e3, " mm") +
             (m.leak_gap_factor > 0 ? " (leak_gap_factor " + fmt(m.leak_gap_factor) + ")"
                                    : " (leak_range_factor " + fmt(m.leak_range_factor) + ")")});
  }
  {
    // The modelled drop (not simulated) of a seed leaving row 0 at the
    // cut-off with its hole's velocity, and how many seeds that keeps out of
    // the DEM at a time (release rate x drop time): what the transit model
    // saves in particles (docs/metering.md, "What the scene skips").
    const MeteringRow& r = rows_[0];
    const double c = suction_.cutoff_angle;
    const Vec3 x = plate_point(r.radius, c);
    const Vec3 v = av * r.radius * Vec3(std::cos(c), 0.0, std::sin(c));
    const DropModel::Path path = drop_.path(x, v);
    const double t_drop = path.t1 + path.t2 + path.t3;
    double rate = 0;
    for (const MeteringRow& q : rows_) rate += q.holes * av / (2.0 * kPi);
    derived.push_back({"drop to the belt (row " + r.name + ", modelled)",
                       fmt(t_drop, " s") + " (flight " + fmt(path.t1, " s") + ", tube " +
                           fmt(path.t2, " s") + ", fall " + fmt(path.t3, " s") + "); " +
                           fmt(rate * t_drop) + " seeds in flight at " + fmt(rate, " seeds/s")});
  }
  derived.push_back({"settled bed top (estimate)", fmt(settled_top_, " m")});
  derived.push_back({"fill sites left empty (inside a scraper)",
                     std::to_string(scraper_sites_removed_) + " (rank 0)"});
  derived.push_back({"measurement from", fmt(measure_from_, " s")});
}

void MeteringScene::after_step() {
  if (!gathered_ && sim->step_count() >= plan.steps) gather_releases();
}

namespace {
constexpr int kReleaseValues = 11;  // time, row, hole, gid, mass, x (3), v (3)

ReleaseEvent release_from(const double* v) {
  ReleaseEvent e;
  e.time = v[0];
  e.row = static_cast<int>(v[1]);
  e.hole = static_cast<int>(v[2]);
  e.gid = v[3];
  e.mass = v[4];
  e.x = Vec3(v[5], v[6], v[7]);
  e.v = Vec3(v[8], v[9], v[10]);
  return e;
}
}  // namespace

std::vector<double> MeteringScene::gather_local_releases() const {
  std::vector<double> buf;
  for (const ReleaseEvent& e : local_releases_) {
    const double v[kReleaseValues] = {e.time,
                                      static_cast<double>(e.row),
                                      static_cast<double>(e.hole),
                                      e.gid,
                                      e.mass,
                                      e.x.x(),
                                      e.x.y(),
                                      e.x.z(),
                                      e.v.x(),
                                      e.v.y(),
                                      e.v.z()};
    buf.insert(buf.end(), v, v + kReleaseValues);
  }
  int nranks = 1;
  MPI_Comm_size(comm_, &nranks);
  int n = static_cast<int>(buf.size());
  std::vector<int> counts(nranks), displs(nranks);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  int total = 0;
  for (int r = 0; r < nranks; ++r) {
    displs[r] = total;
    total += counts[r];
  }
  std::vector<double> all(rank_ == 0 ? std::max(total, 1) : 1);
  MPI_Gatherv(buf.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0,
              comm_);
  all.resize(rank_ == 0 ? static_cast<std::size_t>(total) : 0);
  return all;
}

void MeteringScene::gather_releases() {
  gathered_ = true;
  const std::vector<double> all = gather_local_releases();
  if (rank_ != 0) return;
  releases_.clear();
  for (std::size_t q = 0; q + kReleaseValues <= all.size(); q += kReleaseValues)
    releases_.push_back(release_from(&all[q]));
  std::sort(releases_.begin(), releases_.end(), [](const ReleaseEvent& a, const ReleaseEvent& b) {
    return a.time != b.time ? a.time < b.time : a.gid < b.gid;
  });
}

// Without these a restarted run measured only the seeds released after the
// restart (issue 7): the spacings before it were lost.
void MeteringScene::save_state(State& state) const {
  Scene::save_state(state);
  std::vector<double> all = gather_local_releases();  // collective
  long long loc[3] = {refilled_released_, refilled_spilled_, refill_parked_};
  long long sum[3] = {0, 0, 0};
  MPI_Reduce(loc, sum, 3, MPI_LONG_LONG, MPI_SUM, 0, comm_);
  if (rank_ != 0) return;
  state["metering.releases"] = std::move(all);
  state["metering.refill"] = {static_cast<double>(sum[0]), static_cast<double>(sum[1]),
                              static_cast<double>(sum[2])};
}

void MeteringScene::load_state(const State& state) {
  Scene::load_state(state);
  local_releases_.clear();
  refilled_released_ = refilled_spilled_ = refill_parked_ = 0;
  // Every rank gets rank 0's map; rank 0 alone keeps the records, so the
  // gather at the end counts each once.
  if (rank_ != 0) return;
  const auto rel = state.find("metering.releases");
  if (rel == state.end() || rel->second.size() % kReleaseValues != 0)
    throw std::runtime_error(
        "the checkpoint has no valid 'metering.releases' (written by a version without metering "
        "restart support?)");
  for (std::size_t q = 0; q + kReleaseValues <= rel->second.size(); q += kReleaseValues)
    local_releases_.push_back(release_from(&rel->second[q]));
  const auto ref = state.find("metering.refill");
  if (ref != state.end() && ref->second.size() == 3) {
    refilled_released_ = std::llround(ref->second[0]);
    refilled_spilled_ = std::llround(ref->second[1]);
    refill_parked_ = std::llround(ref->second[2]);
  }
}

std::map<std::string, double> MeteringScene::metrics() const {
  std::map<std::string, double> m = Scene::metrics();  // collective
  long long refill_local[3] = {refilled_released_, refilled_spilled_, refill_parked_};
  long long refill[3] = {0, 0, 0};
  MPI_Reduce(refill_local, refill, 3, MPI_LONG_LONG, MPI_SUM, 0, comm_);
  if (rank_ != 0) return m;
  if (refill_) {
    m["seeds_refilled_released"] = static_cast<double>(refill[0]);
    m["seeds_refilled_spilled"] = static_cast<double>(refill[1]);
    m["seeds_refill_site_taken"] = static_cast<double>(refill[2]);
  }
  m["belt_speed_m_s"] = belt_speed_;
  m["theoretical_spacing_m"] = spacing_;
  m["measure_from_s"] = measure_from_;
  m["negative_pressure_Pa"] = suction_.pressure;
  m["angular_velocity_rad_s"] = suction_.angular_velocity;
  m["cone_angle_deg"] = suction_.cone_angle / kDeg;
  m["seeds_released"] = static_cast<double>(releases_.size());
  // Released seeds put back by the refill are not lost.
  m["seeds_lost_not_released"] =
      m["lost_particles"] - static_cast<double>(releases_.size()) + static_cast<double>(refill[0]);
  add_row_metrics(m, landings());
  return m;
}

// The per-row part of metrics(): rank 0's releases only, no communication
// (result_tables() calls it on rank 0 alone).
std::vector<std::vector<double>> MeteringScene::add_row_metrics(
    std::map<std::string, double>& m, const std::vector<Landed>& landed) const {
  std::vector<double> row_mass;
  std::vector<std::vector<double>> row_spacings;
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    const std::string p = "row_" + row_label(k) + "_";
    std::vector<double> u;
    double mass = 0;
    for (std::size_t i = 0; i < releases_.size(); ++i) {
      if (releases_[i].row != static_cast<int>(k) || !landed[i].measured) continue;
      u.push_back(landed[i].belt_position);
      mass += releases_[i].mass;
    }
    // The suction parameters this row ran with (its overrides, if any). Of
    // each pull's two ways to set its end, the unused factor is recorded as 0;
    // *_gap_mm is the end in either case.
    const SuctionModel& rs = row_suction_[k];
    const double hole = rows_[k].hole_diameter;
    const auto pull = [&](const std::string& name, const std::string& mouth_key, double mouth,
                          double gap_factor, double end) {
      m[p + "suction_" + mouth_key] = gap_factor > 0 ? 0.0 : mouth;
      m[p + "suction_" + name + "_gap_factor"] = gap_factor;
      m[p + "suction_" + name + "_gap_mm"] = end * 1e3;
    };
    pull("capture", "range_factor", rs.range_factor, rs.capture_gap_factor, rs.capture_end(hole));
    pull("leak", "leak_range_factor", rs.leak_range_factor, rs.leak_gap_factor, rs.leak_end(hole));
    m[p + "suction_leak_fraction"] = rs.leak_fraction;
    m[p + "seeds_measured"] = static_cast<double>(u.size());
    m[p + "seed_mass_g"] = mass * 1e3;
    row_mass.push_back(mass);
    const std::vector<double>& d = row_spacings.emplace_back(
        metering::spacings_from_positions(u, static_cast<std::size_t>(spacings_wanted_)));
    m[p + "spacings"] = static_cast<double>(d.size());
    if (d.empty()) continue;
    const metering::SeedingIndices s = metering::seeding_indices(d, spacing_);
    m[p + "QI_percent"] = s.qualified_index;
    m[p + "MI_percent"] = s.miss_index;
    m[p + "multiple_index_percent"] = s.multiple_index;
    m[p + "precision_CV_percent"] = s.precision_cv;
    m[p + "mean_qualified_spacing_m"] = s.qualified_mean;
  }
  if (row_mass.size() == 2 && row_mass[0] + row_mass[1] > 0)
    m["row_seed_mass_CV_percent"] = metering::coefficient_of_variation(row_mass);
  return row_spacings;
}

std::string MeteringScene::row_label(std::size_t k) const {
  // Paper 001's names: OC outer circle, IC inner circle.
  const std::string& nm = rows_[k].name;
  return nm == "outer" ? "OC" : nm == "inner" ? "IC" : nm;
}

std::vector<MeteringScene::Landed> MeteringScene::landings() const {
  std::vector<Landed> out(releases_.size());
  // With the refill a seed can be released more than once: its n-th
  // release (n = 0, 1, ..., in time order) draws its scatter from the key
  // gid + n 2^40, so the draws are independent and, without a refill (n =
  // 0), those of the seed's id as before.
  std::map<double, std::uint64_t> times_released;
  for (std::size_t i = 0; i < releases_.size(); ++i) {
    const ReleaseEvent& e = releases_[i];
    const std::uint64_t n = times_released[e.gid]++;
    if (e.time < measure_from_) continue;
    const std::uint64_t key = static_cast<std::uint64_t>(e.gid) + (n << 40);
    const Landing l = transit(drop_, scatter_, suction_.angular_velocity, key, e.x, e.v, e.time);
    out[i] = {true, l.x - belt_speed_ * l.time, l.time};
  }
  return out;
}

std::vector<SeriesTable> MeteringScene::result_tables() const {
  std::vector<SeriesTable> out;
  if (rank_ != 0 || !gathered_) return out;
  const auto col = [](const std::string& n, const std::string& unit, int width,
                      std::vector<double> v) {
    return SeriesColumn{n, unit, width, std::move(v)};
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Landed> landed = landings();
  {
    SeriesTable t;
    t.name = "releases";
    std::vector<double> time, row, hole, id, mass, x, v, measured, belt, land;
    for (std::size_t i = 0; i < releases_.size(); ++i) {
      const ReleaseEvent& e = releases_[i];
      time.push_back(e.time);
      row.push_back(e.row);
      hole.push_back(e.hole);
      id.push_back(e.gid);
      mass.push_back(e.mass);
      x.insert(x.end(), {e.x.x(), e.x.y(), e.x.z()});
      v.insert(v.end(), {e.v.x(), e.v.y(), e.v.z()});
      measured.push_back(landed[i].measured ? 1.0 : 0.0);
      belt.push_back(landed[i].measured ? landed[i].belt_position : nan);
      land.push_back(landed[i].measured ? landed[i].time : nan);
    }
    t.columns = {col("time", "s", 1, time),
                 col("row", "-", 1, row),
                 col("hole", "-", 1, hole),
                 col("id", "-", 1, id),
                 col("mass", "kg", 1, mass),
                 col("x", "m", 3, x),
                 col("v", "m/s", 3, v),
                 col("measured", "-", 1, measured),
                 col("belt_position", "m", 1, belt),
                 col("landing_time", "s", 1, land)};
    out.push_back(std::move(t));
  }
  std::map<std::string, double> m;
  const std::vector<std::vector<double>> row_spacings = add_row_metrics(m, landed);
  // indices/: one line per row of holes, each column a summary.json metric.
  static const std::array<std::array<const char*, 3>, 8> kIndexColumns = {{
      {"QI", "%", "QI_percent"},
      {"MI", "%", "MI_percent"},
      {"multiple_index", "%", "multiple_index_percent"},
      {"precision_CV", "%", "precision_CV_percent"},
      {"mean_qualified_spacing", "m", "mean_qualified_spacing_m"},
      {"spacings", "-", "spacings"},
      {"seeds_measured", "-", "seeds_measured"},
      {"seed_mass", "g", "seed_mass_g"},
  }};
  SeriesTable ind, sp;
  ind.name = "indices";
  sp.name = "spacings";
  ind.columns.push_back(col("row", "-", 1, {}));
  for (const auto& c : kIndexColumns) ind.columns.push_back(col(c[0], c[1], 1, {}));
  ind.columns.push_back(col("theoretical_spacing", "m", 1, {}));
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    const std::string p = "row_" + row_label(k) + "_";
    ind.columns.front().values.push_back(static_cast<double>(k));
    for (std::size_t c = 0; c < kIndexColumns.size(); ++c) {
      const auto it = m.find(p + kIndexColumns[c][2]);
      ind.columns[c + 1].values.push_back(it == m.end() ? nan : it->second);
    }
    ind.columns.back().values.push_back(spacing_);
    sp.columns.push_back(col(row_label(k), "m", 1, row_spacings[k]));  // spacings/
  }
  out.push_back(std::move(ind));
  out.push_back(std::move(sp));
  return out;
}

std::unique_ptr<Scene> make_metering_scene(const InputNode& root, MPI_Comm comm) {
  return std::make_unique<MeteringScene>(root, comm);
}

}  // namespace seeddem
