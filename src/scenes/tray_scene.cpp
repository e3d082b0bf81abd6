#include "scenes/tray_scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "analysis/plane_fit.hpp"
#include "core/step_count.hpp"
#include "io/hdf5_output.hpp"
#include "scenes/scene_util.hpp"

namespace seeddem {

namespace fs = std::filesystem;
namespace tp = analysis::tray;

namespace {

using scene_util::fmt;
using scene_util::vec_node;

constexpr double kDeg = std::numbers::pi / 180.0;

// Quintic smootherstep and its derivative (d/ds).
double smoother(double s) { return s * s * s * (s * (6.0 * s - 15.0) + 10.0); }
double smoother_ds(double s) { return 30.0 * s * s * (1.0 - s) * (1.0 - s); }

// splitmix64 (Steele, Lea, Flood 2014): a fixed, portable stream, so the
// interference process is the same on every compiler and standard library.
std::uint64_t splitmix64(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
double uniform01(std::uint64_t& s) { return static_cast<double>(splitmix64(s) >> 11) * 0x1.0p-53; }

Mat3 rot_x(double a) {
  Mat3 m;
  m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return m;
}
Mat3 rot_y(double a) {
  Mat3 m;
  m << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return m;
}

// Density of material `name` from the raw materials list (read again, with
// validation, by build_common); -1 if absent or malformed.
double raw_density(const YAML::Node& root, const std::string& name) {
  try {
    for (const auto& m : root["materials"])
      if (m["name"] && m["name"].as<std::string>() == name && m["density"])
        return m["density"].as<double>();
  } catch (const YAML::Exception&) {
  }
  return -1.0;
}

}  // namespace

// ---------------------------------------------------------------- gamma(t)

InterferenceProcess::InterferenceProcess(const InterferenceSpec& spec)
    : spec_(spec), state_(spec.seed) {
  knots_.push_back({0.0, 0.0});  // vibration starts along the tray axis
}

const std::array<double, 2>& InterferenceProcess::knot(std::size_t k) {
  while (knots_.size() <= k) {
    const double gamma = spec_.max_angle_rad * uniform01(state_);
    const double psi = 2.0 * std::numbers::pi * uniform01(state_);
    knots_.push_back({gamma * std::cos(psi), gamma * std::sin(psi)});
  }
  return knots_[k];
}

void InterferenceProcess::at(double tau, double g[2], double g_dot[2]) {
  g[0] = g[1] = g_dot[0] = g_dot[1] = 0.0;
  if (tau <= 0.0 || spec_.max_angle_rad <= 0.0) return;
  const double T = spec_.interval_s;
  const auto k = static_cast<std::size_t>(std::floor(tau / T));
  const double s = tau / T - static_cast<double>(k);
  // Copies: knot(k + 1) may grow the vector and move knot k.
  const std::array<double, 2> b = knot(k + 1);
  const std::array<double, 2> a = knot(k);
  const double w = smoother(s), wd = smoother_ds(s) / T;
  for (int d = 0; d < 2; ++d) {
    g[d] = (1.0 - w) * a[d] + w * b[d];
    g_dot[d] = wd * (b[d] - a[d]);
  }
}

// ---------------------------------------------------------------- kinematics

TrayKinematics::TrayKinematics(const TrayVibrationSpec& spec)
    : spec_(spec),
      tilt_(rot_x(spec.tilt_x_rad) * rot_y(spec.tilt_y_rad)),
      gamma_(spec.interference) {}

TrayState TrayKinematics::at(double t) {
  TrayState s;
  s.pose.R = tilt_;
  const double tau = t - spec_.start_s;
  double g[2], gd[2];
  gamma_.at(tau, g, gd);
  // n = (sin|g| g/|g|, cos|g|) = (q(th) g, cos th), q = sin(th)/th, th = |g|.
  const double th = std::hypot(g[0], g[1]);
  const double thd = th > 0 ? (g[0] * gd[0] + g[1] * gd[1]) / th : 0.0;
  double q, qd_dth;
  if (th < 1e-4) {  // series: q = 1 - th^2/6, dq/dth = -th/3 (error < 1e-17)
    q = 1.0 - th * th / 6.0;
    qd_dth = -th / 3.0;
  } else {
    q = std::sin(th) / th;
    qd_dth = (th * std::cos(th) - std::sin(th)) / (th * th);
  }
  const Vec3 n_body(q * g[0], q * g[1], std::cos(th));
  const Vec3 n_body_dot(qd_dth * thd * g[0] + q * gd[0], qd_dth * thd * g[1] + q * gd[1],
                        -std::sin(th) * thd);
  s.n_v = tilt_ * n_body;
  const Vec3 n_dot = tilt_ * n_body_dot;
  s.gamma_rad = th;
  s.azimuth_rad = th > 0 ? std::atan2(g[1], g[0]) : 0.0;
  double d = 0.0, dd = 0.0;
  if (tau > 0.0 && spec_.amplitude_m > 0.0) {
    const double w = 2.0 * std::numbers::pi * spec_.frequency_hz;
    const double t_ramp = spec_.ramp_cycles / spec_.frequency_hz;
    double e = 1.0, ed = 0.0;
    if (t_ramp > 0.0 && tau < t_ramp) {
      e = smoother(tau / t_ramp);
      ed = smoother_ds(tau / t_ramp) / t_ramp;
    }
    d = spec_.amplitude_m * e * std::sin(w * tau);
    dd = spec_.amplitude_m * (ed * std::sin(w * tau) + e * w * std::cos(w * tau));
  }
  s.displacement_m = d;
  s.pose.c = d * s.n_v;
  s.pose.ref = s.pose.c;
  s.pose.v_ref = dd * s.n_v + d * n_dot;
  s.pose.omega = Vec3::Zero();
  return s;
}

// ---------------------------------------------------------------- the scene

namespace {

// Everything read from the `tray` block before the common build.
struct TrayInput {
  double length, width, wall_height;
  std::string material, seed_material;
  double seed_radius;      // sphere of the seed's volume (mass per seed)
  std::string seed_shape;  // sphere | multisphere | ellipsoid
  Vec3 semi_axes = Vec3::Zero();
  long long spheres = 0;  // multisphere
  double site_radius;     // lattice site: bounding radius of the shape
  double kappa0;          // g/cm2
  double spacing, jitter;
  double settle_time;
  TrayVibrationSpec vib;
  double sensor_side, inset_x, inset_y, sample_rate;
  int areas_x, areas_y;
  double gt_interval;
  double cutoff, noise_ratio, kf_tau, warmup, cycle_memory;
  std::uint64_t noise_seed;
  std::string output_dir;
};

// An optional sub-block: the child, or an empty mapping (all defaults).
InputNode block(const InputNode& t, const std::string& key) {
  if (auto c = t.optional_child(key)) return *c;
  return InputNode(YAML::Node(YAML::NodeType::Map), t.path() + "." + key,
                   std::make_shared<const std::string>(t.file()));
}

TrayInput parse_tray(const InputNode& t) {
  TrayInput in;
  in.length = t.positive("length", tp::kTrayLengthM);
  in.width = t.positive("width", tp::kTrayWidthM);
  in.wall_height = t.positive("wall_height");
  in.material = t.string("material");
  const InputNode seed = t.child("seed");
  in.seed_material = seed.string("material");
  if (seed.has("semi_axes") == seed.has("radius"))
    seed.fail("radius", "give exactly one of 'radius' and 'semi_axes'");
  if (seed.has("semi_axes")) {
    // A sphere of the seed's volume: r = (a b c)^(1/3) (paper 000 section 2:
    // semi-axes 2.85, 1.55, 1.35 mm give r = 1.8135 mm).
    const Vec3 ax = seed.vec3("semi_axes");
    if ((ax.array() <= 0).any()) seed.fail("semi_axes", "must be > 0");
    in.seed_radius = std::cbrt(ax.x() * ax.y() * ax.z());
    in.semi_axes = ax;
  } else {
    in.seed_radius = seed.positive("radius");
  }
  // The seed's shape: the volume-equivalent sphere (default), a clump of
  // `spheres` spheres or the true ellipsoid of the semi-axes (docs/shapes.md).
  in.seed_shape = seed.choice("shape", {"sphere", "multisphere", "ellipsoid"}, "sphere");
  if (in.seed_shape != "sphere" && !seed.has("semi_axes"))
    seed.fail("shape", "a non-spherical seed needs 'semi_axes'");
  if (in.seed_shape == "multisphere")
    in.spheres = seed.integer("spheres");
  else if (seed.has("spheres"))
    seed.fail("spheres", "applies to shape: multisphere only");
  // The checks of build_common's shapes, here so that they name the tray's
  // keys, not those of the insertion generated from them (a chain fill).
  if (in.seed_shape == "ellipsoid") check_ellipsoid_axes(seed, in.semi_axes);
  if (in.seed_shape == "multisphere")
    (void)fit_clump(seed, in.semi_axes, in.spheres, ClumpMethod::chain, false);
  in.site_radius = in.seed_shape == "sphere" ? in.seed_radius : in.semi_axes.maxCoeff();
  seed.finish();
  in.kappa0 = t.positive("kappa0");
  const InputNode fill = block(t, "fill");
  in.spacing = fill.positive("spacing", 2.2 * in.site_radius);
  in.jitter = fill.in_range("jitter", 0.05 * in.seed_radius, 0.0, 1e9, false, true);
  if (in.spacing - 2.0 * in.jitter < 2.0 * in.site_radius)
    fill.fail(fill.has("spacing") ? "spacing" : "jitter",
              "lattice spacing - 2 jitter must be >= the seed's bounding diameter " +
                  fmt(2.0 * in.site_radius, " m"));
  fill.finish();
  in.settle_time = t.in_range("settle_time", 0.0, 1e9, false, true);

  const InputNode vib = block(t, "vibration");
  in.vib.frequency_hz = vib.positive("frequency", 11.0);
  in.vib.amplitude_m = vib.in_range("amplitude", 0.004, 0.0, 1.0, false, true);
  in.vib.ramp_cycles = vib.in_range("ramp_cycles", 1.0, 0.0, 1e6, false, true);
  // Paper 000 section 2: the parallel mechanism tilts n_v by up to +-10 deg.
  in.vib.tilt_x_rad = vib.in_range("tilt_x_deg", 0.0, -10.0, 10.0, false, false) * kDeg;
  in.vib.tilt_y_rad = vib.in_range("tilt_y_deg", 0.0, -10.0, 10.0, false, false) * kDeg;
  vib.finish();
  in.vib.start_s = in.settle_time;

  const InputNode itf = block(t, "interference");
  in.vib.interference.max_angle_rad =
      itf.in_range("max_angle_deg", 2.5, 0.0, 10.0, false, false) * kDeg;
  in.vib.interference.interval_s = itf.positive("interval", 0.5);
  in.vib.interference.seed = static_cast<std::uint64_t>(itf.integer("seed", 1));
  itf.finish();

  const InputNode sen = block(t, "sensors");
  in.sensor_side = sen.positive("side", tp::kSensorSideM);
  in.inset_x = sen.positive("inset_x", tp::kSensorInsetXM);
  in.inset_y = sen.positive("inset_y", tp::kSensorInsetYM);
  in.sample_rate = sen.positive("sample_rate", 1000.0);
  // Bad input (issue 5): sensors outside the bottom or overlapping.
  const double xs = 0.5 * in.length - in.inset_x, ys = 0.5 * in.width - in.inset_y;
  const double h = 0.5 * in.sensor_side;
  if (xs - h < -0.5 * in.length || xs + h > 0.5 * in.length)
    sen.fail("inset_x", "sensor areas (side " + fmt(in.sensor_side, " m") + ", centres at x = +-" +
                            fmt(xs, " m") + ") lie outside the tray bottom (x in +-" +
                            fmt(0.5 * in.length, " m") + ")");
  if (ys - h < -0.5 * in.width || ys + h > 0.5 * in.width)
    sen.fail("inset_y", "sensor areas (side " + fmt(in.sensor_side, " m") + ", centres at y = +-" +
                            fmt(ys, " m") + ") lie outside the tray bottom (y in +-" +
                            fmt(0.5 * in.width, " m") + ")");
  if (xs < h || ys < h)
    sen.fail(xs < h ? "inset_x" : "inset_y",
             "the four sensor areas overlap (centres at (+-" + fmt(xs) + ", +-" + fmt(ys) +
                 ") m, side " + fmt(in.sensor_side, " m") +
                 "): each centre must be at least half a side from the tray's centre lines");
  sen.finish();

  const InputNode gt = block(t, "ground_truth");
  // At least 2 x 2 for a plane fit; at most 1000 a side (1e5 ran 0.3 s and
  // ended in bad_alloc: each area is a series of the ground truth).
  in.areas_x = static_cast<int>(gt.integer_in("areas_x", tp::kAreasX, 2, 1000));
  in.areas_y = static_cast<int>(gt.integer_in("areas_y", tp::kAreasY, 2, 1000));
  in.gt_interval = gt.positive("interval", 0.01);
  gt.finish();

  const tp::PredictionOptions defaults;
  const InputNode p = block(t, "pipeline");
  in.cutoff = p.positive("cutoff", 1.0);
  in.noise_ratio = p.in_range("noise_ratio", defaults.noise_ratio, 0.0, 1.0, false, false);
  in.noise_seed = static_cast<std::uint64_t>(
      p.integer("noise_seed", static_cast<long long>(defaults.noise_seed)));
  in.kf_tau = p.positive("kf_time_constant", defaults.kf_time_constant_s);
  in.warmup = p.in_range("warmup", 0.5, 0.0, 1e9, false, true);
  // Beyond the paper: the cycle-synchronous estimator's Kalman memory (0: off).
  in.cycle_memory = p.in_range("cycle_memory", 0.0, 0.0, 1e9, false, true);
  p.finish();
  in.output_dir = t.string("output_dir", "");
  return in;
}

}  // namespace

TrayScene::TrayScene(const InputNode& root, MPI_Comm comm)
    : comm_(comm), kin_(TrayVibrationSpec{}) {
  MPI_Comm_rank(comm_, &rank_);
  const InputNode tray = root.child("tray");
  const TrayInput in = parse_tray(tray);
  length_ = in.length;
  width_ = in.width;
  wall_height_ = in.wall_height;
  kappa0_target_ = in.kappa0;
  seed_radius_ = in.seed_radius;
  areas_x_ = in.areas_x;
  areas_y_ = in.areas_y;
  cutoff_hz_ = in.cutoff;
  kin_ = TrayKinematics(in.vib);
  const double r = in.seed_radius;

  // ---- the fill: a lattice centred in the tray, filled by mass ----
  if (root.has("insertion"))
    root.fail("insertion", "the tray scene fills itself to tray.kappa0; remove 'insertion'");
  const double rho = raw_density(root.raw(), in.seed_material);
  if (rho <= 0) tray.child("seed").fail("material", "unknown material '" + in.seed_material + "'");
  const double mass_kg = in.kappa0 * in.length * in.width * 10.0;  // g/cm2 * cm2 / 1000
  const double m_seed = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  // (checked before the casts: a 1e300 m tray must not wrap a count)
  if (!(mass_kg / m_seed < 1e12))
    tray.fail("kappa0", "the loading is " + fmt(mass_kg / m_seed) + " seeds, more than 10^12");
  if (!(std::max(in.length, in.width) / in.spacing < 1e9))
    tray.fail("length", "the tray is more than 10^9 lattice spacings long");
  const auto n_seeds = static_cast<long long>(std::ceil(mass_kg / m_seed));
  // Lattice sites hold the seed's bounding sphere.
  const double rs = in.site_radius;
  const double a = in.spacing, clear = in.jitter + 0.01 * rs;
  const auto n_along = [&](double span) {
    return static_cast<long long>(std::floor((span - 2.0 * (rs + clear)) / a)) + 1;
  };
  const long long nx = n_along(in.length), ny = n_along(in.width);
  if (nx < 1 || ny < 1) tray.fail("width", "the tray is narrower than one seed");
  const long long layers = (n_seeds + nx * ny - 1) / (nx * ny);
  const double z0 = rs + clear;
  const double z_top = z0 + static_cast<double>(layers - 1) * a + rs + in.jitter;
  if (z_top > in.wall_height)
    tray.fail("kappa0", "the loading does not fit the tray's walls: " + std::to_string(n_seeds) +
                            " seeds need " + std::to_string(layers) + " lattice layers of " +
                            std::to_string(nx * ny) + " up to z = " + fmt(z_top, " m") +
                            ", above tray.wall_height = " + fmt(in.wall_height, " m") +
                            "; raise wall_height or lower tray.fill.spacing");
  {
    YAML::Node raw = root.raw();
    YAML::Node ins(YAML::NodeType::Map);
    ins["material"] = in.seed_material;
    ins["mass"] = mass_kg;
    if (in.seed_shape == "sphere") {
      ins["radius"] = r;
    } else {
      ins["shape"]["type"] = in.seed_shape;
      ins["shape"]["semi_axes"] = vec_node(in.semi_axes);
      if (in.seed_shape == "multisphere") ins["shape"]["spheres"] = in.spheres;
    }
    ins["method"] = "lattice";
    ins["spacing"] = a;
    ins["jitter"] = in.jitter;
    const double hx = 0.5 * static_cast<double>(nx - 1) * a + rs + 1e-9 * a;
    const double hy = 0.5 * static_cast<double>(ny - 1) * a + rs + 1e-9 * a;
    ins["region"]["min"] = vec_node(Vec3(-hx, -hy, z0 - rs));
    ins["region"]["max"] =
        vec_node(Vec3(hx, hy, z0 + static_cast<double>(layers - 1) * a + rs + 1e-9 * a));
    YAML::Node list(YAML::NodeType::Sequence);
    list.push_back(ins);
    raw["insertion"] = list;
  }
  // ---- the domain: the tray's box, tilted, grown by the amplitude ----
  Vec3 need_lo = Vec3::Constant(1e300), need_hi = Vec3::Constant(-1e300);
  for (double x : {-0.5 * in.length, 0.5 * in.length})
    for (double y : {-0.5 * in.width, 0.5 * in.width})
      for (double z : {0.0, in.wall_height}) {
        const Vec3 p = kin_.tilt() * Vec3(x, y, z);
        need_lo = need_lo.cwiseMin(p);
        need_hi = need_hi.cwiseMax(p);
      }
  const double margin = in.vib.amplitude_m + 2.0 * rs + 1e-3;
  need_lo -= Vec3::Constant(margin);
  need_hi += Vec3::Constant(margin);
  if (root.has("simulation") && !root.raw()["simulation"]["domain"]) {
    YAML::Node raw = root.raw();
    raw["simulation"]["domain"]["min"] = vec_node(need_lo);
    raw["simulation"]["domain"]["max"] = vec_node(need_hi);
  }

  build_common(*this, root, comm);

  // The given domain must hold the moving tray.
  const DomainBox& dom = sim->config().domain;
  if ((dom.lo.array() > need_lo.array()).any() || (dom.hi.array() < need_hi.array()).any()) {
    std::ostringstream o;
    o << "must contain the tray and its motion: at least min [" << need_lo.transpose() << "] max ["
      << need_hi.transpose() << "] (or leave simulation.domain out)";
    root.child("simulation").fail("domain", o.str());
  }
  if (in.settle_time >= plan.duration)
    tray.fail("settle_time", "must be shorter than simulation.duration");
  if (in.settle_time + in.warmup >= plan.duration)
    block(tray, "pipeline")
        .fail("warmup",
              "settle_time + warmup leave no time for statistics"
              " before simulation.duration");

  // ---- the tray wall: bottom and four sides, sensors as bottom regions ----
  const MaterialTable& mats = sim->materials();
  Wall w;
  w.name = "tray";
  w.material = mats.index_of(in.material);
  if (w.material < 0) tray.fail("material", "unknown material '" + in.material + "'");
  const int seed_mat = mats.index_of(in.seed_material);
  if (!mats.has_interaction(seed_mat, w.material))
    root.fail("interactions", "no interaction for materials '" + in.seed_material + "' and '" +
                                  in.material + "' (the tray)");
  w.facets = make_box_facets(Vec3(-0.5 * in.length, -0.5 * in.width, 0.0),
                             Vec3(0.5 * in.length, 0.5 * in.width, in.wall_height), kBoxOpenTop);
  // Paper 000 section 3 / Figure 2: centres inset_x (X) and inset_y (Y) in
  // from each corner; numbered counter-clockwise from (+x, +y) as
  // tray_prediction's SensorLayout. A contact belongs to the sensor holding
  // its contact point (the region is a thin box around the bottom, z = 0).
  const double xs = 0.5 * in.length - in.inset_x, ys = 0.5 * in.width - in.inset_y;
  const std::array<double, 4> sx{xs, -xs, -xs, xs}, sy{ys, ys, -ys, -ys};
  for (int q = 0; q < 4; ++q) {
    sensors_.push_back({sx[q], sy[q], in.sensor_side});
    const double h = 0.5 * in.sensor_side;
    w.regions.push_back({"sensor_" + std::to_string(q + 1), Vec3(sx[q] - h, sy[q] - h, -0.5 * r),
                         Vec3(sx[q] + h, sy[q] + h, 0.5 * r)});
    options_.sensors.x_m[q] = sx[q];
    options_.sensors.y_m[q] = sy[q];
  }
  options_.sensors.area_cm2 = in.sensor_side * in.sensor_side * 1e4;
  options_.noise_ratio = in.noise_ratio;
  options_.noise_seed = in.noise_seed;
  options_.kf_time_constant_s = in.kf_tau;
  options_.warmup_s = in.warmup;
  cycle_memory_s_ = in.cycle_memory;
  sim->walls.push_back(std::move(w));
  tray_wall_ = static_cast<int>(sim->walls.size()) - 1;
  for (auto& [k, v] : derived)
    if (k == "walls") v = std::to_string(sim->walls.size()) + " (with the tray)";

  // Tilted mechanism: the seeds start in the tilted tray (rank 0 holds them).
  for (std::size_t i = 0; i < sim->particles.n_local; ++i)
    sim->particles.x[i] = kin_.tilt() * sim->particles.x[i];
  const Vec3 n_bottom = kin_.tilt() * Vec3::UnitZ();
  gravity_ = sim->config().gravity.norm();
  bottom_tilt_rad_ =
      gravity_ > 0
          ? std::acos(std::clamp(-n_bottom.dot(sim->config().gravity) / gravity_, -1.0, 1.0))
          : 0.0;

  // Actual kappa_0: the inserted mass (a lattice fills to >= the target).
  double m_local = 0;
  for (std::size_t i = 0; i < sim->particles.n_local; ++i) m_local += sim->particles.mass[i];
  double m_total = m_local;
  MPI_Allreduce(&m_local, &m_total, 1, MPI_DOUBLE, MPI_SUM, comm_);
  kappa0_ = m_total * 1000.0 / (in.length * in.width * 1e4);

  // ---- sampling ----
  const double dt = plan.dt;
  if (in.sample_rate * dt > 1.0 + 1e-9)
    block(tray, "sensors").fail("sample_rate", "above 1 / dt = " + fmt(1.0 / dt, " Hz"));
  // floor: the actual rate is at least the one asked for (paper: >= 1 kHz).
  sample_every_ = interval_steps_floor(1.0 / in.sample_rate, dt);
  const double fs = 1.0 / (static_cast<double>(sample_every_) * dt);
  if (in.cutoff >= 0.5 * fs) {
    const std::string msg = "filter cut-off " + fmt(in.cutoff, " Hz") +
                            " is not below the Nyquist frequency " + fmt(0.5 * fs, " Hz") +
                            " of the sensor sampling (" + fmt(fs, " Hz") + ")";
    block(tray, "pipeline").fail("cutoff", msg);
  }
  gt_stride_ = interval_steps(in.gt_interval, static_cast<double>(sample_every_) * dt);
  record_from_ = in.settle_time;
  output_dir_given_ = !in.output_dir.empty();
  output_dir_ = in.output_dir.empty() ? "out/" + root.child("scene").string("name") : in.output_dir;
  if (rank_ == 0)
    for (int q = 0; q < 4; ++q) lowpass_.emplace_back(in.cutoff, fs);  // paper 000 eq. (5)
  set_signal_units();

  drive(0.0);

  derived.push_back({"tray", fmt(in.length * 1e3) + " x " + fmt(in.width * 1e3) + " mm, walls " +
                                 fmt(in.wall_height * 1e3) + " mm"});
  derived.push_back({"kappa0", fmt(kappa0_, " g/cm2") + " (target " + fmt(in.kappa0) + ")"});
  derived.push_back({"seed radius", fmt(r, " m") + " (sphere of the seed's volume)"});
  derived.push_back({"seed shape", in.seed_shape == "multisphere"
                                       ? "multisphere, " + std::to_string(in.spheres) + " spheres"
                                       : in.seed_shape});
  derived.push_back({"fill lattice", std::to_string(nx) + " x " + std::to_string(ny) + " x " +
                                         std::to_string(layers) + ", spacing " + fmt(a, " m")});
  derived.push_back(
      {"sensor sampling", fmt(fs, " Hz") + " (every " + std::to_string(sample_every_) + " steps)"});
  derived.push_back({"ground truth every", fmt(gt_stride_ / fs, " s") + " (" +
                                               std::to_string(areas_x_) + " x " +
                                               std::to_string(areas_y_) + " areas)"});
  derived.push_back({"vibration", fmt(in.vib.frequency_hz, " Hz, ") +
                                      fmt(in.vib.amplitude_m * 1e3, " mm") + ", from " +
                                      fmt(in.settle_time, " s")});
  derived.push_back({"machine comm/step", "MPI_Bcast 120 B (pose); per sample MPI_Reduce 96 B"});
  // VTK frames one vibration period apart unless the input says otherwise:
  // the 0.05 s default sampled the 11 Hz shake at 0.55 periods (the frames
  // flipped between two phases); at the period each frame shows the same
  // phase, the bed's slow evolution. To see the shake itself, set
  // output.vtk.interval to about 1 / (8 f).
  default_vtk_interval = 1.0 / in.vib.frequency_hz;
  tray.finish();
}

void TrayScene::drive(double t) {
  double buf[15];
  if (rank_ == 0) {
    const TrayState s = kin_.at(t);
    for (int k = 0; k < 9; ++k) buf[k] = s.pose.R(k % 3, k / 3);
    for (int d = 0; d < 3; ++d) {
      buf[9 + d] = s.pose.c[d];
      buf[12 + d] = s.pose.v_ref[d];
    }
  }
  MPI_Bcast(buf, 15, MPI_DOUBLE, 0, comm_);  // the machine on rank 0: 120 B per step
  Pose p;
  for (int k = 0; k < 9; ++k) p.R(k % 3, k / 3) = buf[k];
  for (int d = 0; d < 3; ++d) {
    p.c[d] = buf[9 + d];
    p.v_ref[d] = buf[12 + d];
  }
  p.ref = p.c;
  p.omega = Vec3::Zero();
  sim->set_wall_pose(tray_wall_, p);
}

void TrayScene::after_step() {
  const long long step = sim->step_count();
  const double t = sim->time(), dt = sim->config().dt;
  const auto& rf = sim->local_region_forces(tray_wall_);
  const Mat3& R = sim->walls[tray_wall_].pose.R;
  for (int q = 0; q < 4; ++q) force_acc_[q] += R.transpose() * rf[q];
  ++acc_steps_;
  if (step % sample_every_ == 0) {
    if (t >= record_from_ - 0.5 * dt) sample_sensors(t);
    for (auto& f : force_acc_) f.setZero();
    acc_steps_ = 0;
  }
  drive(t + dt);  // the pose the next step's forces see
  if (step == plan.steps && !finished_) finish_run();
}

void TrayScene::sample_sensors(double t) {
  // The sensor reads the impulse of the interval: the mean force over the
  // steps since the last sample (a boxcar anti-alias in front of eq. 5; the
  // impacts last ~0.1 ms, shorter than the 1 ms sampling).
  double loc[12], glob[12];
  for (int q = 0; q < 4; ++q)
    for (int d = 0; d < 3; ++d)
      loc[3 * q + d] = force_acc_[q][d] / std::max<long long>(1, acc_steps_);
  MPI_Reduce(loc, glob, 12, MPI_DOUBLE, MPI_SUM, 0, comm_);
  const bool gt = samples_ % gt_stride_ == 0;
  if (gt) sample_ground_truth(t);
  ++samples_;
  if (rank_ != 0) return;
  signal_time.push_back(t);
  const TrayState s = kin_.at(t);
  gamma_max_seen_ = std::max(gamma_max_seen_, s.gamma_rad);
  push("tray_gamma_deg", s.gamma_rad / kDeg);
  push("tray_azimuth_deg", s.azimuth_rad / kDeg);
  push("tray_displacement_m", s.displacement_m);
  std::array<double, 4> kappa;
  for (int q = 0; q < 4; ++q) {
    // The region sums are the force on the wall (body frame): the seeds press
    // along -z, so the sensor's normal force is -F_z (paper 000 section 3).
    const double fn = -glob[3 * q + 2];
    push("sensor_force_raw_" + std::to_string(q + 1) + "_N", fn);
    const double filtered = lowpass_[q].step(fn);  // eq. (5)
    push("sensor_force_filtered_" + std::to_string(q + 1) + "_N", filtered);
    kappa[q] =
        tp::sma_from_normal_force(filtered, options_.sensors.area_cm2, gravity_, bottom_tilt_rad_);
    push("kappa_" + std::to_string(q + 1), kappa[q]);
  }
  const analysis::PlaneFit pm =
      analysis::fit_plane(options_.sensors.x_m, options_.sensors.y_m, kappa);  // eq. (6)
  const double km = pm.centre_value();                                         // eq. (7)
  push("kappa0", kappa0_);
  push("kappa_m", km);
  push("E_delta_pct", 100.0 * std::abs(kappa0_ - km) / kappa0_);  // eq. (10) relative
  push("phi", analysis::tilt_angle_phi(pm, 1.0, options_.phi));   // eq. (8)
  push("sigma0", analysis::sma_spread_sigma(kappa, kappa0_));     // eq. (9)
  push("sigma_m", analysis::sma_spread_sigma(kappa, km));
  if (!gt) {
    for (const char* k : {"gt_kappa_p", "gt_kappa_p_error_pct", "gt_r2", "gt_rmse", "gt_rmse_mm"})
      push(k, NAN);
  }
}

void TrayScene::sample_ground_truth(double t) {
  const int n = areas_x_ * areas_y_;
  std::vector<double> loc(n + 1, 0.0), glob(n + 1, 0.0);
  const Pose& pose = sim->walls[tray_wall_].pose;
  const double dx = length_ / areas_x_, dy = width_ / areas_y_;
  const Particles& p = sim->particles;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    const Vec3 b = pose.to_body(p.x[i]);
    const int ix =
        std::clamp(static_cast<int>(std::floor((b.x() + 0.5 * length_) / dx)), 0, areas_x_ - 1);
    const int iy =
        std::clamp(static_cast<int>(std::floor((b.y() + 0.5 * width_) / dy)), 0, areas_y_ - 1);
    loc[iy * areas_x_ + ix] += 1000.0 * p.mass[i];  // g
    loc[n] += 1000.0 * p.mass[i] * b.z();           // for the bed's mean height
  }
  MPI_Reduce(loc.data(), glob.data(), n + 1, MPI_DOUBLE, MPI_SUM, 0, comm_);
  if (rank_ != 0) return;
  const double cell_cm2 = dx * dy * 1e4;
  std::vector<double> x(n), y(n), sma(n), mass(glob.begin(), glob.begin() + n);
  double total = 0;
  for (int k = 0; k < n; ++k) {
    x[k] = -0.5 * length_ + (k % areas_x_ + 0.5) * dx;
    y[k] = -0.5 * width_ + (k / areas_x_ + 0.5) * dy;
    sma[k] = mass[k] / cell_cm2;
    total += mass[k];
  }
  if (!(bulk_density_g_cm3_ > 0) && total > 0) {
    // Bulk density of the settled bed (first sample, end of settling): for
    // a layer of thickness h the mean centre height is h / 2.
    const double h_cm = 2.0 * glob[n] / total * 100.0;
    bulk_density_g_cm3_ = kappa0_ / h_cm;
  }
  const analysis::PlaneFit pf = analysis::fit_plane(x, y, sma);  // paper 000 eq. (3)
  const double kp = pf.centre_value();                           // eq. (4)
  area_time_.push_back(t);
  area_mass_g_.push_back(mass);
  push("gt_kappa_p", kp);
  push("gt_kappa_p_error_pct", 100.0 * std::abs(kp - kappa0_) / kappa0_);
  push("gt_r2", pf.r2);
  push("gt_rmse", pf.rmse);
  push("gt_rmse_mm", 10.0 * pf.rmse / bulk_density_g_cm3_);
}

namespace {
// Signals finish_run derives from the whole recorded series at the end (the
// noisy and Kalman-filtered channels): a run continued past a final
// checkpoint recomputes them, so they are dropped on restart.
bool is_post_run_signal(const std::string& name) {
  return name.find("_noisy") != std::string::npos || name.find("_kf") != std::string::npos;
}
}  // namespace

// What the tray keeps beyond the Simulation and the signals, and why each is
// needed for the restarted run to be the uninterrupted one:
//   tray.lowpass      rank 0: the four Butterworth states (s1, s2, primed);
//                     without them the filters restart primed on the next
//                     sample, a step in kappa_i that decays over ~1 s.
//   tray.counters     samples_ (which sample is a ground-truth one) and the
//                     steps accumulated in the open sample interval.
//   tray.force_acc    the sensors' force sums of the open interval, summed
//                     over the ranks (a checkpoint need not fall on a sample).
//   tray.values       gamma_max_seen, bulk density (from the first ground
//                     truth sample), finished flag.
//   tray.area_time, tray.area_mass_g   the ground-truth record (tray_areas.csv).
// Not stored, because they are functions of the input and the restored
// signals: the interference process (its knots are drawn in order from the
// splitmix64 stream of its seed, so knot k is the same whenever it is first
// asked for: gamma(t) is a pure function of t), the tray pose (the
// checkpoint's wall pose), and the synthetic noise and Kalman filter (run in
// finish_run over the whole recorded kappa_i series, with their seed).
void TrayScene::save_state(State& state) const {
  Scene::save_state(state);
  double loc[12], glob[12];
  for (int q = 0; q < 4; ++q)
    for (int d = 0; d < 3; ++d) loc[3 * q + d] = force_acc_[q][d];
  MPI_Reduce(loc, glob, 12, MPI_DOUBLE, MPI_SUM, 0, comm_);
  if (rank_ != 0) return;
  state["tray.force_acc"].assign(glob, glob + 12);
  state["tray.counters"] = {static_cast<double>(samples_), static_cast<double>(acc_steps_)};
  std::vector<double>& lp = state["tray.lowpass"];
  for (const auto& f : lowpass_)
    for (double v : f.state()) lp.push_back(v);
  state["tray.values"] = {gamma_max_seen_, bulk_density_g_cm3_, finished_ ? 1.0 : 0.0};
  state["tray.area_time"] = area_time_;
  std::vector<double>& am = state["tray.area_mass_g"];
  for (const auto& row : area_mass_g_) am.insert(am.end(), row.begin(), row.end());
}

void TrayScene::load_state(const State& state) {
  Scene::load_state(state);
  const auto get = [&](const std::string& key, std::size_t n) -> const std::vector<double>& {
    const auto it = state.find(key);
    if (it == state.end() || (n > 0 && it->second.size() != n))
      throw std::runtime_error("the checkpoint's tray state has no valid '" + key +
                               "' (written by a version without tray restart support?)");
    return it->second;
  };
  const auto& c = get("tray.counters", 2);
  samples_ = std::llround(c[0]);
  acc_steps_ = std::llround(c[1]);
  // Rank 0 carries the open interval's sum of all ranks; the others start it at 0.
  const auto& fa = get("tray.force_acc", 12);
  for (int q = 0; q < 4; ++q)
    for (int d = 0; d < 3; ++d) force_acc_[q][d] = rank_ == 0 ? fa[3 * q + d] : 0.0;
  if (rank_ == 0) {
    const auto& lp = get("tray.lowpass", 3 * lowpass_.size());
    for (std::size_t q = 0; q < lowpass_.size(); ++q)
      lowpass_[q].set_state({lp[3 * q], lp[3 * q + 1], lp[3 * q + 2]});
    const auto& v = get("tray.values", 3);
    gamma_max_seen_ = v[0];
    bulk_density_g_cm3_ = v[1];
    area_time_ = get("tray.area_time", 0);
    const auto& am = get("tray.area_mass_g", 0);
    const std::size_t n = static_cast<std::size_t>(areas_x_) * areas_y_;
    if (am.size() != area_time_.size() * n)
      throw std::runtime_error("the checkpoint's tray ground-truth record has " +
                               std::to_string(am.size()) + " values for " +
                               std::to_string(area_time_.size()) + " samples of " +
                               std::to_string(n) + " areas (another ground_truth layout?)");
    area_mass_g_.clear();
    for (std::size_t k = 0; k < area_time_.size(); ++k)
      area_mass_g_.emplace_back(am.begin() + k * n, am.begin() + (k + 1) * n);
    for (auto it = signals.begin(); it != signals.end();)
      it = is_post_run_signal(it->first) ? signals.erase(it) : std::next(it);
  }
  // A checkpoint of the last step (or past it): the run's outputs are due
  // now, since no step follows that would finish it.
  finished_ = false;
  if (sim->step_count() >= plan.steps) finish_run();
}

void TrayScene::set_signal_units() {
  const std::string phi = options_.phi.degrees ? "deg" : "rad";
  auto& u = signal_units;
  for (int q = 1; q <= 4; ++q) {
    const std::string n = std::to_string(q);
    u["sensor_force_raw_" + n + "_N"] = "N";
    u["sensor_force_filtered_" + n + "_N"] = "N";
    for (const char* suffix : {"", "_noisy", "_kf"}) u["kappa_" + n + suffix] = "g/cm2";
  }
  for (const char* k : {"kappa0", "kappa_m", "kappa_m_noisy", "kappa_m_kf", "sigma0", "sigma0_kf",
                        "sigma_m", "gt_kappa_p", "gt_rmse"})
    u[k] = "g/cm2";
  for (const char* k :
       {"E_delta_pct", "E_delta_noisy_pct", "E_delta_kf_pct", "gt_kappa_p_error_pct"})
    u[k] = "%";
  u["phi"] = u["phi_kf"] = phi;
  u["gt_r2"] = "-";
  u["gt_rmse_mm"] = "mm";
  u["tray_gamma_deg"] = u["tray_azimuth_deg"] = "deg";
  u["tray_displacement_m"] = "m";
}

void TrayScene::run_cycle_estimator() {
  // rank 0, from the recorded raw forces (the same input analyze reads).
  cycle_ = {};
  std::array<std::vector<double>, 4> f;
  for (int q = 0; q < 4; ++q) f[q] = signals["sensor_force_raw_" + std::to_string(q + 1) + "_N"];
  analysis::CycleEstimatorOptions c;
  c.frequency_hz = kin_.spec().frequency_hz;
  c.start_s = kin_.spec().start_s;
  c.memory_s = cycle_memory_s_;
  c.x_m = options_.sensors.x_m;
  c.y_m = options_.sensors.y_m;
  c.area_cm2 = options_.sensors.area_cm2;
  c.gravity = gravity_;
  c.bottom_tilt_rad = bottom_tilt_rad_;
  try {
    cycle_ = tp::evaluate_cycle_estimator(
        signal_time, f, static_cast<double>(sample_every_) * plan.dt, kappa0_, c, options_);
  } catch (const std::invalid_argument& e) {
    // A run too short for two whole cycles after the warm-up: no column.
    std::cout << "tray: cycle estimator skipped: " << e.what() << "\n";
  }
}

std::vector<SeriesTable> TrayScene::result_tables() const {
  std::vector<SeriesTable> out;
  if (rank_ != 0 || !finished_) return out;
  const auto one = [](const std::string& n, const std::string& unit, std::vector<double> v) {
    return SeriesColumn{n, unit, static_cast<int>(v.size()), std::move(v)};
  };
  const auto& vib = kin_.spec();
  const double dt_s = static_cast<double>(sample_every_) * plan.dt;
  {
    SeriesTable t;
    t.name = "parameters";  // one row each (vectors: one row of their width)
    std::vector<double> ax, ay;
    for (int k = 0; k < areas_x_ * areas_y_; ++k) {
      ax.push_back(-0.5 * length_ + (k % areas_x_ + 0.5) * length_ / areas_x_);
      ay.push_back(-0.5 * width_ + (k / areas_x_ + 0.5) * width_ / areas_y_);
    }
    t.columns = {
        one("kappa0", "g/cm2", {kappa0_}), one("kappa0_target", "g/cm2", {kappa0_target_}),
        one("tray_length", "m", {length_}), one("tray_width", "m", {width_}),
        one("bottom_tilt", "rad", {bottom_tilt_rad_}), one("gravity", "m/s2", {gravity_}),
        one("sensor_x", "m", {sensors_[0].x_m, sensors_[1].x_m, sensors_[2].x_m, sensors_[3].x_m}),
        one("sensor_y", "m", {sensors_[0].y_m, sensors_[1].y_m, sensors_[2].y_m, sensors_[3].y_m}),
        one("sensor_side", "m", {sensors_[0].side_m}),
        one("sensor_area", "cm2", {options_.sensors.area_cm2}), one("sample_interval", "s", {dt_s}),
        one("record_from", "s", {record_from_}),
        one("vibration_frequency", "Hz", {vib.frequency_hz}),
        one("vibration_amplitude", "m", {vib.amplitude_m}),
        one("vibration_start", "s", {vib.start_s}),
        one("interference_max_angle", "rad", {vib.interference.max_angle_rad}),
        one("interference_interval", "s", {vib.interference.interval_s}),
        one("interference_seed", "-", {static_cast<double>(vib.interference.seed)}),
        one("cutoff", "Hz", {cutoff_hz_}), one("noise_ratio", "-", {options_.noise_ratio}),
        // (a double: seeds up to 2^53 come back exactly)
        one("noise_seed", "-", {static_cast<double>(options_.noise_seed)}),
        one("kf_time_constant", "s", {options_.kf_time_constant_s}),
        one("warmup", "s", {options_.warmup_s}), one("cycle_memory", "s", {cycle_memory_s_}),
        one("phi_length_unit", "m", {options_.phi.length_unit_m}),
        one("bulk_density", "g/cm3", {bulk_density_g_cm3_}), one("area_x", "m", ax),
        one("area_y", "m", ay)};
    out.push_back(std::move(t));
  }
  {
    // Table 1, one row per loading (one here): each column (rows, 2) =
    // [max, mean] in %; the paper's way (corrections fitted on this run).
    SeriesTable t;
    t.name = "table1";
    const tp::Table1& tab = prediction_.table;  // rows at the actual kappa_0
    std::vector<double> k0;
    std::map<std::string, std::vector<double>> cols;
    const auto put = [&](const std::string& n, const tp::ErrorStats& e) {
      cols[n].push_back(e.max_pct);
      cols[n].push_back(e.mean_pct);
    };
    for (const auto& row : tab.rows) {
      k0.push_back(row.kappa0);
      for (auto [name, ch] : {std::pair{"dem", &row.dem}, std::pair{"with_kf", &row.with_kf},
                              std::pair{"without_kf", &row.without_kf}}) {
        const std::string n = name;
        put(n + "_E_delta", ch->delta);
        put(n + "_E_phi", ch->paper_way.phi);
        put(n + "_E_sigma", ch->paper_way.sigma0);
        put(n + "_E_sigma_m", ch->paper_way.sigma_m);
      }
      if (cycle_.row.cycles > 0) {
        put("cycle_E_delta", cycle_.row.dem.delta);
        put("cycle_E_sigma", cycle_.row.dem.sigma);
        put("cycle_noisy_E_delta", cycle_.row.noisy.delta);
        put("cycle_noisy_E_sigma", cycle_.row.noisy.sigma);
      }
    }
    t.columns.push_back({"kappa0", "g/cm2", 1, k0});
    for (auto& [n, v] : cols) t.columns.push_back({n, "%", 2, std::move(v)});
    out.push_back(std::move(t));
  }
  {
    // Correction lines delta = slope v + intercept: (1, 2) = [slope,
    // intercept]; delta is a fraction, the slope per unit of v (phi: the
    // phi unit; sigma: g/cm2).
    SeriesTable t;
    t.name = "corrections";
    const std::string phi = options_.phi.degrees ? "deg" : "rad";
    for (auto [name, c] : {std::pair{"dem", &prediction_.table.dem},
                           std::pair{"with_kf", &prediction_.table.with_kf},
                           std::pair{"without_kf", &prediction_.table.without_kf}}) {
      const std::string n = name;
      t.columns.push_back(
          {n + "_L1_phi", "1/" + phi + ", -", 2, {c->l1_phi.slope, c->l1_phi.intercept}});
      t.columns.push_back(
          {n + "_L2_sigma0", "cm2/g, -", 2, {c->l2_sigma0.slope, c->l2_sigma0.intercept}});
      t.columns.push_back(
          {n + "_L2_sigma_m", "cm2/g, -", 2, {c->l2_sigma_m.slope, c->l2_sigma_m.intercept}});
    }
    if (cycle_.row.cycles > 0) {
      t.columns.push_back({"cycle_L2_sigma0",
                           "cm2/g, -",
                           2,
                           {cycle_.row.dem.l2.slope, cycle_.row.dem.l2.intercept}});
      t.columns.push_back({"cycle_noisy_L2_sigma0",
                           "cm2/g, -",
                           2,
                           {cycle_.row.noisy.l2.slope, cycle_.row.noisy.l2.intercept}});
    }
    out.push_back(std::move(t));
  }
  {
    // The ground truth at its samples: plane fits (eq. 3-4) and the SMA of
    // every area (G, nx * ny), area k = iy * nx + ix at (area_x, area_y).
    SeriesTable t;
    t.name = "ground_truth";
    std::vector<double> kp, err, r2, rmse, rmse_mm, sma;
    const double cell_cm2 = length_ / areas_x_ * width_ / areas_y_ * 1e4;
    const auto& skp = signals.at("gt_kappa_p");
    for (std::size_t i = 0; i < skp.size(); ++i) {
      if (!std::isfinite(skp[i])) continue;
      kp.push_back(skp[i]);
      err.push_back(signals.at("gt_kappa_p_error_pct")[i]);
      r2.push_back(signals.at("gt_r2")[i]);
      rmse.push_back(signals.at("gt_rmse")[i]);
      rmse_mm.push_back(signals.at("gt_rmse_mm")[i]);
    }
    for (const auto& row : area_mass_g_)
      for (double m : row) sma.push_back(m / cell_cm2);
    t.columns = {{"time", "s", 1, area_time_},
                 {"kappa_p", "g/cm2", 1, kp},
                 {"kappa_p_error", "%", 1, err},
                 {"r2", "-", 1, r2},
                 {"rmse", "g/cm2", 1, rmse},
                 {"rmse_mm", "mm", 1, rmse_mm},
                 {"area_sma", "g/cm2", areas_x_ * areas_y_, sma}};
    out.push_back(std::move(t));
  }
  if (cycle_.row.cycles > 0) {
    // Beyond the paper: the cycle estimator per vibration cycle.
    SeriesTable t;
    t.name = "cycle_estimate";
    const auto four = [](const std::array<std::vector<double>, 4>& k) {
      std::vector<double> v;
      for (std::size_t j = 0; j < k[0].size(); ++j)
        for (int q = 0; q < 4; ++q) v.push_back(k[q][j]);
      return v;
    };
    t.columns = {{"time", "s", 1, cycle_.dem.t_s},
                 {"kappa_i", "g/cm2", 4, four(cycle_.dem.kappa_i)},
                 {"kappa_m", "g/cm2", 1, cycle_.dem.kappa_m},
                 {"kappa0_estimate", "g/cm2", 1, cycle_.dem.kappa0},
                 {"kappa_i_noisy", "g/cm2", 4, four(cycle_.noisy.kappa_i)},
                 {"kappa0_estimate_noisy", "g/cm2", 1, cycle_.noisy.kappa0}};
    out.push_back(std::move(t));
  }
  return out;
}

tp::Table1 TrayScene::labelled_table() const {
  // The row is labelled with the target loading (the fill overshoots it by
  // less than one seed), so the printer finds the paper's row beside it; the
  // errors themselves use the actual kappa_0.
  tp::Table1 t = prediction_.table;
  for (auto& row : t.rows)
    if (std::abs(row.kappa0 - kappa0_target_) < 5e-3 * kappa0_target_) row.kappa0 = kappa0_target_;
  return t;
}

void TrayScene::finish_run() {
  finished_ = true;
  if (rank_ != 0) return;
  tp::TrayRun run;
  run.kappa0 = kappa0_;
  run.sample_interval_s = static_cast<double>(sample_every_) * plan.dt;
  for (int q = 0; q < 4; ++q) run.sensor_sma[q] = signals["kappa_" + std::to_string(q + 1)];
  // Table 1 (statistics after the warm-up) ...
  prediction_ = tp::predict_tray(std::span<const tp::TrayRun>(&run, 1), options_);
  // ... and the noisy / Kalman-filtered channels at every sample, as signals.
  tp::PredictionOptions all = options_;
  all.warmup_s = 0.0;
  const tp::TrayPredictionResult full =
      tp::predict_tray(std::span<const tp::TrayRun>(&run, 1), all);
  const auto& rp = full.runs[0];
  for (int q = 0; q < 4; ++q) {
    signals["kappa_" + std::to_string(q + 1) + "_noisy"] = rp.without_kf.kappa_i[q];
    signals["kappa_" + std::to_string(q + 1) + "_kf"] = rp.with_kf.kappa_i[q];
  }
  signals["kappa_m_noisy"] = rp.without_kf.kappa_m;
  signals["kappa_m_kf"] = rp.with_kf.kappa_m;
  signals["E_delta_noisy_pct"] = rp.without_kf.e_delta_pct;
  signals["E_delta_kf_pct"] = rp.with_kf.e_delta_pct;
  signals["phi_kf"] = rp.with_kf.phi;
  signals["sigma0_kf"] = rp.with_kf.sigma0;
  run_cycle_estimator();
  std::cout << "\n";
  tp::print_table1(std::cout, labelled_table());
  tp::print_cycle_table(std::cout, std::span<const tp::CycleRow>(&cycle_.row, 1), cycle_memory_s_);
  std::cout << std::flush;
  write_outputs(output_dir_);
}

namespace {

void put_stats(std::map<std::string, double>& m, const std::string& pre, const tp::ErrorStats& s) {
  m[pre + "_max_pct"] = s.max_pct;
  m[pre + "_mean_pct"] = s.mean_pct;
}

void put_channel(std::map<std::string, double>& m, const std::string& ch,
                 const tp::ChannelErrors& e) {
  put_stats(m, "table1_" + ch + "_E_delta", e.delta);
  put_stats(m, "table1_" + ch + "_E_phi", e.paper_way.phi);
  put_stats(m, "table1_" + ch + "_E_sigma", e.paper_way.sigma0);
  put_stats(m, "table1_" + ch + "_E_sigma_m", e.paper_way.sigma_m);
}

nlohmann::json line_json(const tp::CorrectionLine& l) {
  return {{"slope", l.slope}, {"intercept", l.intercept}};
}

nlohmann::json set_json(const tp::CorrectionSet& c) {
  return {{"L1_phi", line_json(c.l1_phi)},
          {"L2_sigma0", line_json(c.l2_sigma0)},
          {"L2_sigma_m", line_json(c.l2_sigma_m)}};
}

}  // namespace

std::map<std::string, double> TrayScene::metrics() const {
  std::map<std::string, double> m = Scene::metrics();  // collective
  for (const auto& [k, v] : tray_metrics()) m[k] = v;
  return m;
}

std::map<std::string, double> TrayScene::tray_metrics() const {
  std::map<std::string, double> m;
  if (rank_ != 0 || !finished_) return m;
  m["kappa0_g_cm2"] = kappa0_;
  m["kappa0_target_g_cm2"] = kappa0_target_;
  m["sensor_sample_rate_Hz"] = 1.0 / (static_cast<double>(sample_every_) * plan.dt);
  m["gamma_max_seen_deg"] = gamma_max_seen_ / kDeg;
  m["bulk_density_g_cm3"] = bulk_density_g_cm3_;
  // Ground truth after the warm-up.
  const auto& t = signal_time;
  const auto& kp = signals.at("gt_kappa_p_error_pct");
  const auto& r2 = signals.at("gt_r2");
  const auto& rm = signals.at("gt_rmse_mm");
  double e_max = 0, e_sum = 0, r2_min = 1e300, r2_sum = 0, rm_max = 0, rm_sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < record_from_ + options_.warmup_s - 1e-12 || !std::isfinite(kp[k])) continue;
    e_max = std::max(e_max, kp[k]);
    e_sum += kp[k];
    r2_min = std::min(r2_min, r2[k]);
    r2_sum += r2[k];
    rm_max = std::max(rm_max, rm[k]);
    rm_sum += rm[k];
    ++n;
  }
  if (n > 0) {
    m["gt_samples"] = n;
    m["gt_kappa_p_error_max_pct"] = e_max;
    m["gt_kappa_p_error_mean_pct"] = e_sum / n;
    m["gt_r2_min"] = r2_min;
    m["gt_r2_mean"] = r2_sum / n;
    m["gt_rmse_max_mm"] = rm_max;
    m["gt_rmse_mean_mm"] = rm_sum / n;
  }
  if (!prediction_.table.rows.empty()) {
    const tp::Table1Row& row = prediction_.table.rows[0];
    put_channel(m, "dem", row.dem);
    put_channel(m, "kf", row.with_kf);
    put_stats(m, "table1_nokf_E_delta", row.without_kf.delta);
  }
  if (cycle_.row.cycles > 0) {  // beyond the paper: the cycle-synchronous estimator
    put_stats(m, "table1_cycle_E_delta", cycle_.row.dem.delta);
    put_stats(m, "table1_cycle_E_sigma", cycle_.row.dem.sigma);
    put_stats(m, "table1_cycle_noisy_E_delta", cycle_.row.noisy.delta);
    put_stats(m, "table1_cycle_noisy_E_sigma", cycle_.row.noisy.sigma);
  }
  return m;
}

void TrayScene::write_outputs(const std::string& out_dir) const {
  if (rank_ != 0 || !finished_) return;
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  const auto write = [&](const std::string& name, const std::string& text) {
    const fs::path tmp = out / (name + ".tmp");
    {
      std::ofstream o(tmp);
      o << text;
      if (!o) throw std::runtime_error("cannot write " + tmp.string());
    }
    fs::rename(tmp, out / name);
  };
  {
    std::ostringstream o;
    o << std::setprecision(10) << "time_s";
    for (const auto& [k, v] : signals) o << ',' << k;
    o << '\n';
    for (std::size_t i = 0; i < signal_time.size(); ++i) {
      o << signal_time[i];
      for (const auto& [k, v] : signals) o << ',' << (i < v.size() ? v[i] : NAN);
      o << '\n';
    }
    write("tray_signals.csv", o.str());
  }
  {
    std::ostringstream o;
    o << std::setprecision(8) << "time_s";
    for (int k = 0; k < areas_x_ * areas_y_; ++k) o << ",area_" << k << "_g_cm2";
    o << '\n';
    const double cell_cm2 = length_ / areas_x_ * width_ / areas_y_ * 1e4;
    for (std::size_t i = 0; i < area_time_.size(); ++i) {
      o << area_time_[i];
      for (double mg : area_mass_g_[i]) o << ',' << mg / cell_cm2;
      o << '\n';
    }
    write("tray_areas.csv", o.str());
  }
  {
    nlohmann::json j;
    j["tray"] = {{"length_m", length_},
                 {"width_m", width_},
                 {"wall_height_m", wall_height_},
                 {"bottom_tilt_rad", bottom_tilt_rad_}};
    j["kappa0_g_cm2"] = kappa0_;
    j["kappa0_target_g_cm2"] = kappa0_target_;
    j["gravity_m_s2"] = gravity_;
    j["vibration"] = {{"frequency_hz", kin_.spec().frequency_hz},
                      {"amplitude_m", kin_.spec().amplitude_m},
                      {"start_s", kin_.spec().start_s},
                      {"tilt_x_rad", kin_.spec().tilt_x_rad},
                      {"tilt_y_rad", kin_.spec().tilt_y_rad},
                      {"interference_max_rad", kin_.spec().interference.max_angle_rad},
                      {"interference_interval_s", kin_.spec().interference.interval_s},
                      {"interference_seed", kin_.spec().interference.seed}};
    nlohmann::json sens = nlohmann::json::array();
    for (const TraySensor& s : sensors_)
      sens.push_back({{"x_m", s.x_m}, {"y_m", s.y_m}, {"side_m", s.side_m}});
    j["sensors"] = sens;
    j["sensor_area_cm2"] = options_.sensors.area_cm2;
    j["sample_interval_s"] = static_cast<double>(sample_every_) * plan.dt;
    j["record_from_s"] = record_from_;
    j["areas"] = {{"nx", areas_x_}, {"ny", areas_y_}};
    j["bulk_density_g_cm3"] = bulk_density_g_cm3_;
    j["pipeline"] = {
        {"cutoff_hz", cutoff_hz_},           {"noise_ratio", options_.noise_ratio},
        {"noise_seed", options_.noise_seed}, {"kf_time_constant_s", options_.kf_time_constant_s},
        {"warmup_s", options_.warmup_s},     {"cycle_memory_s", cycle_memory_s_}};
    j["corrections"] = {{"dem", set_json(prediction_.table.dem)},
                        {"with_kf", set_json(prediction_.table.with_kf)},
                        {"without_kf", set_json(prediction_.table.without_kf)}};
    const auto mt = tray_metrics();
    nlohmann::json tab;
    for (const auto& [k, v] : mt)
      if (k.rfind("table1_", 0) == 0 || k.rfind("gt_", 0) == 0) tab[k] = v;
    j["results"] = tab;
    write("tray_meta.json", j.dump(2) + "\n");
  }
  {
    std::ostringstream o;
    tp::print_table1(o, labelled_table());
    tp::print_cycle_table(o, std::span<const tp::CycleRow>(&cycle_.row, 1), cycle_memory_s_);
    write("tray_table1.txt", o.str());
  }
  std::cout << "tray outputs: " << (out / "tray_signals.csv").string() << ", tray_areas.csv, "
            << "tray_meta.json, tray_table1.txt\n";
}

// ---------------------------------------------------------------- recordings

namespace {

// results.h5: /tray/parameters and the raw forces of /timeseries/signals.
TrayRecording read_tray_recording_h5(const std::string& path) {
  TrayRecording rec;
  rec.dir = path;
  const auto tables = read_result_tables(path, "tray");
  const SeriesTable* par = nullptr;
  for (const SeriesTable& t : tables)
    if (t.name == "parameters") par = &t;
  if (!par) throw std::runtime_error(path + ": /tray has no parameters table");
  const auto get = [&](const std::string& n, std::size_t width) -> const std::vector<double>& {
    const SeriesColumn* c = par->find(n);
    if (!c || c->values.size() != width)
      throw std::runtime_error(path + ": /tray/parameters/" + n + " missing or not " +
                               std::to_string(width) + " value(s)");
    return c->values;
  };
  rec.kappa0 = get("kappa0", 1)[0];
  rec.sample_interval_s = get("sample_interval", 1)[0];
  rec.sensor_area_cm2 = get("sensor_area", 1)[0];
  rec.gravity = get("gravity", 1)[0];
  rec.bottom_tilt_rad = get("bottom_tilt", 1)[0];
  rec.cutoff_hz = get("cutoff", 1)[0];
  rec.warmup_s = get("warmup", 1)[0];
  rec.frequency_hz = get("vibration_frequency", 1)[0];
  rec.vibration_start_s = get("vibration_start", 1)[0];
  rec.cycle_memory_s = get("cycle_memory", 1)[0];
  rec.noise_ratio = get("noise_ratio", 1)[0];
  rec.noise_seed = static_cast<std::uint64_t>(get("noise_seed", 1)[0]);
  rec.kf_time_constant_s = get("kf_time_constant", 1)[0];
  const auto& sx = get("sensor_x", 4);
  const auto& sy = get("sensor_y", 4);
  for (int q = 0; q < 4; ++q) rec.layout.x_m[q] = sx[q], rec.layout.y_m[q] = sy[q];
  rec.layout.area_cm2 = rec.sensor_area_cm2;
  const SeriesTable* sig = nullptr;
  const auto ts = read_result_tables(path, "timeseries");
  for (const SeriesTable& t : ts)
    if (t.name == "signals") sig = &t;
  if (!sig) throw std::runtime_error(path + ": has no /timeseries/signals");
  const SeriesColumn* time = sig->find("time");
  if (!time) throw std::runtime_error(path + ": /timeseries/signals has no time");
  rec.time_s = time->values;
  for (int q = 0; q < 4; ++q) {
    const std::string n = "sensor_force_raw_" + std::to_string(q + 1) + "_N";
    const SeriesColumn* c = sig->find(n);
    if (!c || c->values.size() != rec.time_s.size())
      throw std::runtime_error(path + ": /timeseries/signals/" + n +
                               " missing or of another length");
    if (c->unit != "N")
      throw std::runtime_error(path + ": /timeseries/signals/" + n + " has unit '" + c->unit +
                               "', expected N");
    rec.force_n[q] = c->values;
  }
  if (rec.time_s.empty()) throw std::runtime_error(path + ": no sensor samples");
  return rec;
}

TrayRecording read_tray_recording_csv(const std::string& dir) {
  TrayRecording rec;
  rec.dir = dir;
  const fs::path meta = fs::path(dir) / "tray_meta.json";
  std::ifstream mi(meta);
  if (!mi) throw std::runtime_error(meta.string() + ": cannot open (not a tray run folder?)");
  nlohmann::json j;
  try {
    mi >> j;
    rec.kappa0 = j.at("kappa0_g_cm2").get<double>();
    rec.sample_interval_s = j.at("sample_interval_s").get<double>();
    rec.sensor_area_cm2 = j.at("sensor_area_cm2").get<double>();
    rec.gravity = j.at("gravity_m_s2").get<double>();
    rec.bottom_tilt_rad = j.at("tray").at("bottom_tilt_rad").get<double>();
    rec.cutoff_hz = j.at("pipeline").at("cutoff_hz").get<double>();
    rec.warmup_s = j.at("pipeline").at("warmup_s").get<double>();
    rec.frequency_hz = j.at("vibration").at("frequency_hz").get<double>();
    const auto& pl = j.at("pipeline");
    rec.noise_ratio = pl.at("noise_ratio").get<double>();
    rec.noise_seed = pl.at("noise_seed").get<std::uint64_t>();
    rec.kf_time_constant_s = pl.at("kf_time_constant_s").get<double>();
    if (pl.contains("cycle_memory_s")) rec.cycle_memory_s = pl.at("cycle_memory_s").get<double>();
    rec.vibration_start_s = j.at("vibration").at("start_s").get<double>();
    const auto& s = j.at("sensors");
    if (s.size() != 4) throw std::runtime_error("expected 4 sensors");
    for (int q = 0; q < 4; ++q) {
      rec.layout.x_m[q] = s[q].at("x_m").get<double>();
      rec.layout.y_m[q] = s[q].at("y_m").get<double>();
    }
    rec.layout.area_cm2 = rec.sensor_area_cm2;
  } catch (const std::exception& e) {
    throw std::runtime_error(meta.string() + ": " + e.what());
  }
  const fs::path csv = fs::path(dir) / "tray_signals.csv";
  std::ifstream ci(csv);
  if (!ci) throw std::runtime_error(csv.string() + ": cannot open");
  std::string line;
  std::getline(ci, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  int it = -1;
  std::array<int, 4> iff{-1, -1, -1, -1};
  for (int c = 0; c < static_cast<int>(cols.size()); ++c) {
    if (cols[c] == "time_s") it = c;
    for (int q = 0; q < 4; ++q)
      if (cols[c] == "sensor_force_raw_" + std::to_string(q + 1) + "_N") iff[q] = c;
  }
  if (it < 0 || *std::min_element(iff.begin(), iff.end()) < 0)
    throw std::runtime_error(csv.string() + ": needs columns time_s and sensor_force_raw_1..4_N");
  int row = 1;
  while (std::getline(ci, line)) {
    ++row;
    if (line.empty()) continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      try {
        v.push_back(std::stod(c));
      } catch (const std::exception&) {
        v.push_back(NAN);  // "nan" parses; anything else is a broken file
        if (c != "nan" && c != "-nan")
          throw std::runtime_error(csv.string() + ":" + std::to_string(row) + ": bad number '" + c +
                                   "'");
      }
    }
    if (v.size() != cols.size())
      throw std::runtime_error(csv.string() + ":" + std::to_string(row) + ": " +
                               std::to_string(v.size()) + " fields, header has " +
                               std::to_string(cols.size()));
    rec.time_s.push_back(v[it]);
    for (int q = 0; q < 4; ++q) rec.force_n[q].push_back(v[iff[q]]);
  }
  if (rec.time_s.empty()) throw std::runtime_error(csv.string() + ": no samples");
  return rec;
}

}  // namespace

TrayRecording read_tray_recording(const std::string& path) {
  const fs::path p(path);
  if (fs::is_directory(p)) {
    if (fs::exists(p / "tray_meta.json")) return read_tray_recording_csv(path);
    if (fs::exists(p / "results.h5")) return read_tray_recording_h5((p / "results.h5").string());
    throw std::runtime_error((p / "tray_meta.json").string() +
                             ": cannot open, nor results.h5 (not a tray run folder?)");
  }
  return read_tray_recording_h5(path);
}

analysis::CycleEstimatorOptions cycle_options(const TrayRecording& rec, double memory_s) {
  analysis::CycleEstimatorOptions c;
  c.frequency_hz = rec.frequency_hz;
  c.start_s = rec.vibration_start_s;
  c.memory_s = memory_s;
  c.x_m = rec.layout.x_m;
  c.y_m = rec.layout.y_m;
  c.area_cm2 = rec.sensor_area_cm2;
  c.gravity = rec.gravity;
  c.bottom_tilt_rad = rec.bottom_tilt_rad;
  return c;
}

std::array<std::vector<double>, 4> tray_sma_from_forces(const TrayRecording& rec,
                                                        double cutoff_hz) {
  std::array<std::vector<double>, 4> kappa;
  for (int q = 0; q < 4; ++q) {
    analysis::ButterworthLowpass lp(cutoff_hz, 1.0 / rec.sample_interval_s);  // eq. (5)
    kappa[q] = lp.filter(rec.force_n[q]);
    for (double& v : kappa[q])
      v = tp::sma_from_normal_force(v, rec.sensor_area_cm2, rec.gravity, rec.bottom_tilt_rad);
  }
  return kappa;
}

std::unique_ptr<Scene> make_tray_scene(const InputNode& root, MPI_Comm comm) {
  return std::make_unique<TrayScene>(root, comm);
}

}  // namespace seeddem
