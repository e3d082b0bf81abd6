// The tray scene of paper 000: the interference angle process, the tray
// kinematics, the sensor layout and the sensor chain on a static bed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "scenes/tray_scene.hpp"

namespace seeddem {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(TrayInterference, StaysWithinTheConeAndIsReproducibleFromTheSeed) {
  InterferenceSpec spec;  // paper 000 section 2: |gamma| <= 2.5 deg
  spec.max_angle_rad = 2.5 * kDeg;
  spec.interval_s = 0.3;
  spec.seed = 42;
  InterferenceProcess a(spec), b(spec);
  InterferenceSpec other = spec;
  other.seed = 43;
  InterferenceProcess c(other);
  double g_max = 0, diff = 0;
  for (int k = 0; k <= 200000; ++k) {
    const double t = 1e-4 * k;  // 20 s, 66 knots
    double ga[2], gda[2], gb[2], gdb[2], gc[2], gdc[2];
    a.at(t, ga, gda);
    b.at(t, gb, gdb);
    c.at(t, gc, gdc);
    g_max = std::max(g_max, std::hypot(ga[0], ga[1]));
    ASSERT_EQ(ga[0], gb[0]) << "t = " << t;  // bit-identical from the same seed
    ASSERT_EQ(ga[1], gb[1]) << "t = " << t;
    diff = std::max(diff, std::hypot(ga[0] - gc[0], ga[1] - gc[1]));
  }
  EXPECT_LE(g_max, 2.5 * kDeg * (1 + 1e-12));
  EXPECT_GT(g_max, 1.5 * kDeg);  // it does move: knots uniform in [0, 2.5] deg
  EXPECT_GT(diff, 0.5 * kDeg);   // another seed, another process
}

TEST(TrayInterference, RateIsTheDerivativeOfTheAngle) {
  InterferenceSpec spec;
  spec.interval_s = 0.25;
  spec.seed = 7;
  InterferenceProcess p(spec);
  const double h = 1e-6;
  for (double t = 0.013; t < 3.0; t += 0.0371) {
    double g0[2], g1[2], gd[2], unused[2];
    p.at(t - h, g0, unused);
    p.at(t + h, g1, unused);
    p.at(t, unused, gd);
    for (int d = 0; d < 2; ++d) EXPECT_NEAR(gd[d], (g1[d] - g0[d]) / (2 * h), 1e-6) << t;
  }
}

TEST(TrayKinematics, VelocityIsTheTimeDerivativeOfTheDisplacement) {
  TrayVibrationSpec spec;  // paper 000: f = 11 Hz, A = 4 mm
  spec.start_s = 0.1;
  spec.tilt_x_rad = 4 * kDeg;
  spec.tilt_y_rad = -7 * kDeg;
  spec.interference.interval_s = 0.2;
  spec.interference.seed = 3;
  TrayKinematics k(spec);
  const double h = 1e-7;
  double vmax = 0;
  for (double t = 0.0; t < 2.0; t += 0.00173) {
    const TrayState s = k.at(t);
    const Vec3 fd = (k.at(t + h).pose.c - k.at(t - h).pose.c) / (2 * h);
    // Amplitude 4 mm at 11 Hz: |v| up to A w = 0.276 m/s; the changing
    // direction adds d dn/dt (~1e-4 m/s), which a wrong formula would miss.
    EXPECT_NEAR((s.pose.v_ref - fd).norm(), 0.0, 1e-6) << "t = " << t;
    vmax = std::max(vmax, s.pose.v_ref.norm());
    // The tray keeps its (tilted) orientation; n_v is within 2.5 deg of its axis.
    EXPECT_TRUE(s.pose.R.isApprox(k.tilt()));
    const double gamma = std::acos(std::clamp(s.n_v.dot(k.tilt() * Vec3::UnitZ()), -1.0, 1.0));
    EXPECT_LE(gamma, 2.5 * kDeg + 1e-9);
    EXPECT_NEAR(gamma, s.gamma_rad, 1e-6);
    EXPECT_LE(std::abs(s.displacement_m), 0.004 + 1e-15);
  }
  EXPECT_NEAR(vmax, 0.004 * 2 * std::numbers::pi * 11, 1e-3);
  // Before the start the tray rests (the bed settles).
  EXPECT_EQ(k.at(0.05).pose.c.norm(), 0.0);
  EXPECT_EQ(k.at(0.05).pose.v_ref.norm(), 0.0);
}

// A tray scene from YAML text (written to a temporary file).
std::unique_ptr<Scene> tray_from_yaml(const std::string& yaml,
                                      const std::vector<std::string>& overrides = {}) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("seeddem_tray_test_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << yaml;
  const InputNode root = InputNode::load(path.string(), overrides);
  auto scene = build_scene(root, MPI_COMM_WORLD);
  std::filesystem::remove(path);
  return scene;
}

const char* kMaterials = R"(
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: al7075, density: 2810, youngs_modulus: 7.17e10, poisson: 0.33}
interactions:
  - {materials: [seed, seed], friction: 0.48, restitution: 0.42}
  - {materials: [seed, al7075], friction: 0.32, restitution: 0.48}
)";

TEST(TrayScene, SensorRegionsSitWhereThePaperSays) {
  // Full-size tray (defaults: 700 x 420 mm, 60 mm sensors 120 / 95 mm in
  // from the corners), a thin loading so it builds fast.
  const std::string yaml = std::string(R"(
scene: {name: t, type: tray}
simulation: {duration: 1.0}
tray:
  wall_height: 0.05
  material: al7075
  seed: {material: seed, semi_axes: [0.00285, 0.00155, 0.00135]}
  kappa0: 0.02
  settle_time: 0.1
)") + kMaterials;
  auto scene = tray_from_yaml(yaml);
  auto* tray = dynamic_cast<TrayScene*>(scene.get());
  ASSERT_NE(tray, nullptr);
  const Wall& w = tray->sim->walls[tray->tray_wall()];
  ASSERT_EQ(w.regions.size(), 4u);
  // Paper 000 Figure 2: centres (+-(350 - 120), +-(210 - 95)) mm = (+-230, +-115) mm.
  const auto paper = analysis::tray::paper_sensor_layout();
  for (int q = 0; q < 4; ++q) {
    const WallRegion& r = w.regions[q];
    EXPECT_NEAR(0.5 * (r.lo.x() + r.hi.x()), paper.x_m[q], 1e-12);
    EXPECT_NEAR(0.5 * (r.lo.y() + r.hi.y()), paper.y_m[q], 1e-12);
    EXPECT_NEAR(r.hi.x() - r.lo.x(), 0.060, 1e-12);
    EXPECT_NEAR(r.hi.y() - r.lo.y(), 0.060, 1e-12);
    EXPECT_LT(r.lo.z(), 0.0);  // holds the contact points on the bottom z = 0
    EXPECT_GT(r.hi.z(), 0.0);
    EXPECT_LT(r.hi.z(), 0.0018);  // and no side-wall contact above it
  }
  EXPECT_NEAR(std::abs(paper.x_m[0]), 0.230, 1e-12);
  EXPECT_NEAR(std::abs(paper.y_m[0]), 0.115, 1e-12);
  // Filled by mass: kappa_0 within one seed of the target.
  const double seed_g = 1080 * 4.0 / 3 * std::numbers::pi * std::pow(0.0018135, 3) * 1000;
  EXPECT_GE(tray->kappa0(), 0.02);
  EXPECT_LT(tray->kappa0(), 0.02 + seed_g / 2940.0 + 1e-9);
  EXPECT_NEAR(tray->sensor_sample_interval(), 1e-3, 2e-5);
}

// The tray swaps the seed shape without changing the pipeline: the same
// mass loading as clumps or true ellipsoids, on a lattice of bounding spheres.
TEST(TrayScene, SeedShapeSwapsInWithTheSameLoading) {
  for (const char* shape : {"multisphere", "ellipsoid"}) {
    std::string seed =
        std::string("{material: seed, semi_axes: [0.00285, 0.00155, 0.00135], shape: ") + shape +
        (std::string(shape) == "multisphere" ? ", spheres: 5}" : "}");
    const std::string yaml = std::string(R"(
scene: {name: t, type: tray}
simulation: {duration: 1.0}
tray:
  wall_height: 0.05
  material: al7075
  seed: )") + seed + R"(
  kappa0: 0.02
  settle_time: 0.1
)" + kMaterials;
    auto scene = tray_from_yaml(yaml);
    auto* tray = dynamic_cast<TrayScene*>(scene.get());
    ASSERT_NE(tray, nullptr);
    ASSERT_EQ(tray->sim->shapes.shapes.size(), 1u) << shape;
    EXPECT_EQ(tray->sim->shapes.shapes[0].kind,
              std::string(shape) == "multisphere" ? ShapeKind::multisphere : ShapeKind::ellipsoid);
    EXPECT_TRUE(tray->sim->particles.shaped);
    // Same mass per seed as the volume-equivalent sphere: same kappa_0.
    const double seed_g = 1080 * 4.0 / 3 * std::numbers::pi * 2.85e-3 * 1.55e-3 * 1.35e-3 * 1000;
    EXPECT_GE(tray->kappa0(), 0.02) << shape;
    EXPECT_LT(tray->kappa0(), 0.02 + seed_g / 2940.0 + 1e-9) << shape;
  }
}

TEST(TrayScene, StaticBedGivesTheColumnWeight) {
  // A 100 x 60 mm tray, no vibration. The fill lattice (4 mm, no jitter) is
  // centred: columns at x = -48..48 mm, y = -28..28 mm, 4 mm apart, so they
  // fall straight down and stack; every 20 x 20 mm sensor (centres (+-32,
  // +-16) mm) holds 5 x 5 whole columns, the tray's mean density of columns.
  // The mean normal force is then the weight of the column above the sensor
  // and kappa_i = kappa_0 (to the one seed missing from the top layer, 1.3 %).
  const std::string yaml = std::string(R"(
scene: {name: static, type: tray}
simulation: {duration: 0.2, skin: 0.0009}
tray:
  length: 0.1
  width: 0.06
  wall_height: 0.03
  material: al7075
  seed: {material: seed, radius: 0.0018}
  kappa0: 0.494
  fill: {spacing: 0.004, jitter: 0}
  settle_time: 0.1
  vibration: {amplitude: 0}
  interference: {max_angle_deg: 0}
  sensors: {side: 0.02, inset_x: 0.018, inset_y: 0.014}
  pipeline: {warmup: 0.05}
  output_dir: )") + (std::filesystem::temp_directory_path() / "seeddem_tray_static").string() +
                           "\n" + kMaterials;
  auto scene = tray_from_yaml(yaml);
  auto* tray = dynamic_cast<TrayScene*>(scene.get());
  ASSERT_NE(tray, nullptr);
  EXPECT_EQ(tray->sim->particles.n_local, 1124u);  // 3 layers of 25 x 15, one short
  tray->sim->setup();
  for (long long s = 0; s < tray->plan.steps; ++s) {
    tray->sim->step();
    tray->after_step();
  }
  ASSERT_TRUE(tray->finished());
  const double k0 = tray->kappa0();
  for (int q = 1; q <= 4; ++q) {
    const auto& kq = tray->signals.at("kappa_" + std::to_string(q));
    ASSERT_FALSE(kq.empty());
    EXPECT_NEAR(kq.back() / k0, 1.0, 0.03) << "sensor " << q;
    // The raw force: 25 columns of 3 (or 2 + the missing one) seeds.
    const auto& f = tray->signals.at("sensor_force_raw_" + std::to_string(q) + "_N");
    const double m = 1080 * 4.0 / 3 * std::numbers::pi * std::pow(0.0018, 3);
    EXPECT_NEAR(f.back() / (75 * m * 9.81), 1.0, 0.015) << "sensor " << q;
  }
  const auto& row = tray->prediction().table.rows.at(0);
  EXPECT_LT(row.dem.delta.max_pct, 3.0);
  // The ground truth of a uniform bed: kappa_p = kappa_0 (eq. 4).
  // (NaN between its samples, every 10 sensor samples.)
  const auto& kp = tray->signals.at("gt_kappa_p");
  int n_gt = 0;
  for (double v : kp)
    if (std::isfinite(v)) {
      EXPECT_NEAR(v / k0, 1.0, 1e-9);
      ++n_gt;
    }
  EXPECT_NEAR(n_gt, kp.size() / 10.0, 1.0);
  const auto m = tray->tray_metrics();
  EXPECT_NEAR(m.at("kappa0_g_cm2"), k0, 1e-12);
  EXPECT_GT(m.at("gt_r2_mean"), -1.0);  // defined (a flat bed has R2 ~ 0 or 1)
  EXPECT_EQ(tray->sim->global_count(), 1124);
  std::filesystem::remove_all(std::filesystem::temp_directory_path() / "seeddem_tray_static");
}

}  // namespace
}  // namespace seeddem
