// Tests of the metering scene (src/scenes/metering_scene): the suction model,
// the drop model, the geometry built from inputs/metering_demo.yaml, and the
// bad inputs of issue 7 (exit code 2 = InputError naming file:line:key).
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "geometry/wall.hpp"
#include "scenes/metering_scene.hpp"

namespace {

using namespace seeddem;
constexpr double kPi = std::numbers::pi;
const std::string kDemo = std::string(SEEDDEM_SOURCE_DIR) + "/inputs/metering_demo.yaml";

std::unique_ptr<Scene> build(const std::vector<std::string>& overrides) {
  return build_scene(InputNode::load(kDemo, overrides), MPI_COMM_WORLD);
}

// The InputError message of a bad override, "" if none is thrown.
std::string error_of(const std::vector<std::string>& overrides) {
  try {
    build(overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MeteringScene, SuctionProfileAndForce) {
  SuctionModel m;
  m.pressure = 1500;
  m.cone_angle = 60.0 * kPi / 180.0;
  m.cone_depth = 0.5e-3;
  m.range_factor = 2.0;
  const double d = 1.1e-3;
  // Assumption 1: NP x throat area = 1500 x pi 0.55e-3^2 = 1.4255 mN.
  EXPECT_NEAR(m.sealed_force(d), 1500 * kPi * 0.55e-3 * 0.55e-3, 1e-15);
  // Mouth radius d/2 + h_c tan(CA/2) = 0.55 + 0.5 tan 30 = 0.8387 mm.
  EXPECT_NEAR(m.mouth_radius(d), 0.55e-3 + 0.5e-3 * std::tan(kPi / 6), 1e-15);
  EXPECT_DOUBLE_EQ(m.profile(0.0, d), 1.0);
  EXPECT_DOUBLE_EQ(m.profile(m.seat_gap(d), d), 1.0);
  EXPECT_DOUBLE_EQ(m.profile(m.reach(d), d), 0.0);
  double last = 1.0;
  for (double s = m.seat_gap(d); s < m.reach(d); s += 1e-5) {
    const double w = m.profile(s, d);
    EXPECT_LE(w, last);
    last = w;
  }
  // A wider cone reaches further and leaks less onto second seeds.
  SuctionModel wide = m;
  wide.cone_angle = 75.0 * kPi / 180.0;
  EXPECT_GT(wide.reach(d), m.reach(d));
  EXPECT_LT(wide.leak(d), m.leak(d));
  // Rotation and vacuum start at start_time.
  m.angular_velocity = 2.5;
  m.start_time = 0.1;
  EXPECT_DOUBLE_EQ(m.plate_angle(0.05), 0.0);
  EXPECT_NEAR(m.plate_angle(0.5), 1.0, 1e-12);
}

// Assumption 3b: with capture_gap_factor the capture ends at a gap set by
// the throat (capture_gap_factor x d) whatever the cone; CA then acts through
// the seat s0 and the leak only. The factor that puts the end where the cone-
// set model has it at CA 60 (s0 + 0.5 r_m = 0.7080 mm on the 1.1 mm hole)
// gives the same profile there and keeps that end at CA 45 and 75, where the
// cone-set end moves (0.5857 mm at 45 deg: 0.5 tan 22.5 + 0.5 (0.55 + 0.5 tan
// 22.5) mm).
TEST(MeteringScene, ThroatSetCaptureIsIndependentOfTheCone) {
  SuctionModel mouth;
  mouth.cone_angle = 60.0 * kPi / 180.0;
  mouth.cone_depth = 0.5e-3;
  mouth.range_factor = 0.5;
  const double d = 1.1e-3;
  const double s0_60 = 0.5e-3 * std::tan(kPi / 6);
  const double end60 = s0_60 + 0.5 * (0.55e-3 + s0_60);
  EXPECT_NEAR(end60, 0.708013e-3, 1e-9);
  // The leak pull's end (assumption 4b) likewise: s0 + 2 r_m = 1.9660 mm.
  mouth.leak_range_factor = 2.0;
  const double leak_end60 = s0_60 + 2.0 * (0.55e-3 + s0_60);
  EXPECT_NEAR(leak_end60, 1.966025e-3, 1e-9);
  SuctionModel throat = mouth;
  throat.capture_gap_factor = end60 / d;
  throat.leak_gap_factor = leak_end60 / d;
  for (double s = 0; s < 2.2e-3; s += 1e-5) {
    EXPECT_NEAR(throat.profile(s, d), mouth.profile(s, d), 1e-12) << s;
    EXPECT_NEAR(throat.leak_profile(s, d), mouth.leak_profile(s, d), 1e-12) << s;
  }
  EXPECT_NEAR(throat.reach(d), mouth.reach(d), 1e-15);
  for (double ca : {45.0, 75.0}) {
    SuctionModel t = throat, m = mouth;
    t.cone_angle = m.cone_angle = ca * kPi / 180.0;
    // The end of the capture stays at 0.708 mm with the throat ...
    EXPECT_NEAR(t.seat_gap(d) + t.capture_range(d), end60, 1e-15) << ca;
    EXPECT_GT(t.profile(end60 - 1e-6, d), 0.0) << ca;
    EXPECT_EQ(t.profile(end60, d), 0.0) << ca;
    EXPECT_NEAR(t.seat_gap(d) + t.leak_range(d), leak_end60, 1e-15) << ca;
    EXPECT_NEAR(t.reach(d), leak_end60, 1e-15) << ca;  // the release reach too
    EXPECT_NEAR(m.reach(d), m.seat_gap(d) + 2.0 * m.mouth_radius(d), 1e-15) << ca;
    EXPECT_EQ(ca < 60, m.reach(d) < leak_end60) << ca;
    // ... and moves with the cone's mouth without it.
    EXPECT_NEAR(m.seat_gap(d) + m.capture_range(d),
                ca == 45.0 ? 0.585660e-3
                           : 0.5e-3 * std::tan(37.5 * kPi / 180) +
                                 0.5 * (0.55e-3 + 0.5e-3 * std::tan(37.5 * kPi / 180)),
                1e-9)
        << ca;
    // The seat still moves with CA (a wider cone seals a seed further out)
    // and so does the leak onto second seeds (a narrow cone concentrates it).
    EXPECT_EQ(t.profile(t.seat_gap(d), d), 1.0);
    if (ca == 45.0) {
      EXPECT_LT(t.profile(s0_60, d), 1.0);
      EXPECT_GT(t.leak(d), throat.leak(d));
    } else {
      EXPECT_EQ(t.profile(s0_60, d), 1.0);
      EXPECT_LT(t.leak(d), throat.leak(d));
    }
  }
}

TEST(MeteringScene, ThroatSetCaptureInputs) {
  // A row may choose the throat-set capture; its check and metrics say so.
  {
    auto scene = build({"metering.rows.0.suction.capture_gap_factor=0.7"});
    auto* m = dynamic_cast<MeteringScene*>(scene.get());
    ASSERT_NE(m, nullptr);
    EXPECT_DOUBLE_EQ(m->suction(0).capture_gap_factor, 0.7);
    EXPECT_NEAR(m->suction(0).seat_gap(1.1e-3) + m->suction(0).capture_range(1.1e-3), 0.77e-3,
                1e-15);
    const auto metrics = scene->metrics();
    EXPECT_NEAR(metrics.at("row_OC_suction_capture_gap_mm"), 0.77, 1e-12);
  }
  // Both ways of setting the capture in one block: an error naming the key.
  const std::string both = error_of({"metering.rows.1.suction.range_factor=0.5",
                                     "metering.rows.1.suction.capture_gap_factor=0.7"});
  EXPECT_NE(both.find("rows.1.suction.capture_gap_factor"), std::string::npos) << both;
  EXPECT_NE(both.find("not both"), std::string::npos) << both;
  const std::string both_scene =
      error_of({"metering.suction.range_factor=0.5", "metering.suction.capture_gap_factor=0.7"});
  EXPECT_NE(both_scene.find("metering.suction.capture_gap_factor"), std::string::npos)
      << both_scene;
  const std::string both_leak =
      error_of({"metering.suction.leak_range_factor=2", "metering.suction.leak_gap_factor=1.8"});
  EXPECT_NE(both_leak.find("metering.suction.leak_gap_factor"), std::string::npos) << both_leak;
  const std::string leak_seat = error_of({"metering.rows.0.suction.leak_gap_factor=0.1"});
  EXPECT_NE(leak_seat.find("rows.0.suction.leak_gap_factor"), std::string::npos) << leak_seat;
  EXPECT_NE(leak_seat.find("inside the cone's seat"), std::string::npos) << leak_seat;
  {
    auto scene = build({"metering.rows.1.suction.leak_gap_factor=1.9"});
    EXPECT_NEAR(scene->metrics().at("row_IC_suction_leak_gap_mm"), 1.9, 1e-12);
    EXPECT_EQ(scene->metrics().at("row_IC_suction_leak_range_factor"), 0.0);  // not used
  }
  // A capture gap inside the seat (0.11 mm < s0 = 0.289 mm at CA 60).
  const std::string seat = error_of({"metering.rows.0.suction.capture_gap_factor=0.1"});
  EXPECT_NE(seat.find("rows.0.suction.capture_gap_factor"), std::string::npos) << seat;
  EXPECT_NE(seat.find("inside the cone's seat"), std::string::npos) << seat;
}

TEST(MeteringScene, WrapAngle) {
  EXPECT_NEAR(wrap_angle(0.0), 0.0, 1e-15);
  EXPECT_NEAR(wrap_angle(2.0 * kPi + 0.3), 0.3, 1e-12);
  EXPECT_NEAR(wrap_angle(-2.0 * kPi - 0.3), -0.3, 1e-12);
  EXPECT_NEAR(wrap_angle(kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
}

TEST(MeteringScene, DropModelFreeFallAndTube) {
  DropModel d;
  d.gravity = 9.81;
  d.inlet_height = 0.0;
  d.tube_length = 0.1;
  d.tube_angle = 60.0 * kPi / 180.0;
  d.tube_friction = 0.0;
  d.outlet_height = 0.02;
  // From rest 0.05 m above the inlet: t1 = sqrt(2 h / g), v1 = g t1.
  double t_land, x_land;
  d.land(Vec3(0, 0, 0.05), Vec3::Zero(), 1.0, t_land, x_land);
  const double g = 9.81, t1 = std::sqrt(2 * 0.05 / g), v1 = g * t1;
  const double a = g * std::sin(d.tube_angle);
  const double t2 = (-v1 + std::sqrt(v1 * v1 + 2 * a * 0.1)) / a, v2 = v1 + a * t2;
  const double vd = v2 * std::sin(d.tube_angle);
  const double t3 = (-vd + std::sqrt(vd * vd + 2 * g * 0.02)) / g;
  EXPECT_NEAR(t_land, 1.0 + t1 + t2 + t3, 1e-12);
  EXPECT_NEAR(x_land, -0.1 * 0.5 - v2 * 0.5 * t3, 1e-12);
  // Same release, later: same landing point, later time (spacing = v_belt dt).
  double t_b, x_b;
  d.land(Vec3(0, 0, 0.05), Vec3::Zero(), 1.5, t_b, x_b);
  EXPECT_NEAR(t_b - t_land, 0.5, 1e-12);
  EXPECT_NEAR(x_b, x_land, 1e-15);
}

TEST(MeteringScene, DemoGeometryAndBeltSpeed) {
  auto scene = build({});
  auto* m = dynamic_cast<MeteringScene*>(scene.get());
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->rows().size(), 2u);
  EXPECT_EQ(m->total_holes(), 120);
  // v_belt = L AV N / (2 pi) = 0.045 x 2.5 x 60 / (2 pi).
  EXPECT_NEAR(m->belt_speed(), 0.045 * 2.5 * 60 / (2 * kPi), 1e-12);
  // Hole 0 of the outer row at the bottom at t = 0, then turned by AV (t - t0).
  const Vec3 h0 = m->hole_position(0, 0, 0.0);
  EXPECT_NEAR(h0.z(), -0.075, 1e-12);
  EXPECT_NEAR(h0.x(), 0.0, 1e-12);
  const double t0 = m->suction().start_time, t = t0 + 0.2;
  const Vec3 h1 = m->hole_position(0, 0, t);
  EXPECT_NEAR(std::atan2(h1.x(), -h1.z()), 2.5 * 0.2, 1e-12);
  EXPECT_EQ(m->nearest_hole(0, h1, t), 0);
  EXPECT_EQ(m->nearest_hole(0, m->hole_position(0, 17, t), t), 17);
  // Walls: plate (rotating about -Y at AV), box, agitator, two scrapers.
  const auto& walls = scene->sim->walls;
  ASSERT_EQ(walls.size(), 5u);
  EXPECT_EQ(walls[0].name, "plate");
  EXPECT_TRUE(walls[0].motion.rotates);
  EXPECT_DOUBLE_EQ(walls[0].motion.angular_velocity, 2.5);
  for (const Facet& f : walls[0].facets) EXPECT_NEAR(f.n.y(), 1.0, 1e-12);
  // The plate's velocity at the bottom hole points towards +X.
  const Pose p = walls[0].motion.pose(t0 + 0.1);
  EXPECT_GT(p.velocity_at(Vec3(0, 0, -0.075)).x(), 0.0);
}

TEST(MeteringScene, BadInputsNameTheirKey) {
  // A hole at least as wide as the smallest seed.
  EXPECT_NE(error_of({"metering.rows.0.hole_diameter=1.5e-3"}).find("rows.0.hole_diameter"),
            std::string::npos)
      << error_of({"metering.rows.0.hole_diameter=1.5e-3"});
  // Overlapping holes: 60 holes of 1.1 mm on a 5 mm circle.
  EXPECT_NE(error_of({"metering.rows.0.radius=0.005"}).find("overlap"), std::string::npos);
  // Inner row on top of the outer one.
  EXPECT_NE(error_of({"metering.rows.1.radius=0.0752", "metering.rows.1.phase_deg=0"}).find("overlap"),
            std::string::npos);
  // AV and belt speed <= 0.
  EXPECT_NE(error_of({"metering.plate.angular_velocity=0"}).find("angular_velocity"),
            std::string::npos);
  EXPECT_NE(error_of({"metering.plate.angular_velocity=-1"}).find("angular_velocity"),
            std::string::npos);
  EXPECT_NE(error_of({"metering.belt.speed=0"}).find("belt.speed"), std::string::npos);
  // A vacuum sector that never reaches the seed box.
  const std::string e =
      error_of({"metering.vacuum.start_angle_deg=90", "metering.vacuum.cutoff_angle_deg=120"});
  EXPECT_NE(e.find("never reaches the seed box"), std::string::npos) << e;
  EXPECT_NE(e.find("metering_demo.yaml:"), std::string::npos) << e;
  // Cut-off before start.
  EXPECT_NE(error_of({"metering.vacuum.cutoff_angle_deg=-40"}).find("cutoff_angle_deg"),
            std::string::npos);
  // Angles say their unit (issue 25): a bare angle key is refused, naming
  // the key to write, wherever it sits.
  for (const char* set : {"metering.cone_angle=1.0472", "metering.vacuum.start_angle=-35",
                          "metering.vacuum.cutoff_angle=100", "metering.rows.0.scraper_angle=56",
                          "metering.rows.1.phase=3", "metering.drop.tube_angle=60",
                          "metering.drop.release_angle_std=0.5"}) {
    const std::string key = std::string(set).substr(0, std::string(set).find('='));
    const std::string bare = key.substr(key.rfind('.') + 1);
    const std::string err = error_of({set});
    EXPECT_NE(err.find(key.substr(std::string("metering.").size())), std::string::npos) << err;
    EXPECT_NE(err.find("write " + bare + "_deg"), std::string::npos) << err;
  }
  // The valid file builds.
  EXPECT_EQ(error_of({}), "");
}

// Issue 7: the first demo's box leaked seeds past the plate's rim, its
// x_max wall top stood on the outer row's path, and its bed settled below the
// inner row, which caught nothing; the scene accepted all three.
TEST(MeteringScene, SeedBoxMustBeClosedByThePlateAndReachBothRows) {
  // A box corner beyond the rim of the plate (hypot(0.065, 0.078) = 101.5 mm
  // > 100 mm): seeds leak out through the gap.
  std::string e = error_of({"metering.seed_box.x_max=0.065"});
  EXPECT_NE(e.find("seed_box.x_max"), std::string::npos) << e;
  EXPECT_NE(e.find("beyond the plate's rim"), std::string::npos) << e;
  // The first demo's box: corner (0.060, -0.085) at 104 mm.
  e = error_of({"metering.seed_box.x_max=0.060", "metering.seed_box.floor=-0.085",
                "metering.seed_box.height=0.040", "metering.seeds.count=2000"});
  EXPECT_NE(e.find("beyond the plate's rim"), std::string::npos) << e;
  // The x_max wall top (0.0625, -0.038), 73 mm from the centre, inside the
  // outer row's ring: the held seeds would run into it.
  e = error_of({"metering.seed_box.height=0.040"});
  EXPECT_NE(e.find("seed_box.height"), std::string::npos) << e;
  EXPECT_NE(e.find("run into the wall"), std::string::npos) << e;
  // 2000 seeds settle to ~ -67.4 mm: the inner row (lowest point -67 mm)
  // does not dip one seed diameter into the bed.
  e = error_of({"metering.seeds.count=2000"});
  EXPECT_NE(e.find("never reaches the seed box: row 'inner'"), std::string::npos) << e;
  EXPECT_NE(e.find("settled bed"), std::string::npos) << e;
  // The demo: 3100 seeds in 97.5 x 8 mm from z = -78 mm at solid fraction 0.6.
  auto scene = build({});
  auto* m = dynamic_cast<MeteringScene*>(scene.get());
  ASSERT_NE(m, nullptr);
  const double dm = 1.673e-3, ds = 0.085e-3;
  const double v = kPi / 6 * (dm * dm * dm + 3 * dm * ds * ds);
  EXPECT_NEAR(m->settled_top(), -0.078 + 3100 * v / (0.6 * 0.0975 * 0.008), 1e-12);
  EXPECT_GT(m->settled_top(), -0.067 + dm);  // the inner row dips > 1 seed diameter
  // Every seed starts inside the box's x and y range (the lattice may stand
  // above the box top).
  // The lattice's top layers stand above the box top and reach the
  // scrapers; the sites inside a blade are left empty (13 in the demo).
  const Particles& p = scene->sim->particles;
  EXPECT_GE(p.n_local, 3100u - 30u);
  EXPECT_LT(p.n_local, 3100u);
  for (std::size_t i = 0; i < p.n_local; ++i) {
    for (const Wall& w : scene->sim->walls) {
      if (w.name.rfind("scraper_", 0) != 0) continue;
      for (const Facet& f : w.facets) {
        EXPECT_GE(distance_to_facet(f, p.x[i]), p.radius[i]);
      }
    }
  }
  for (std::size_t i = 0; i < p.n_local; ++i) {
    EXPECT_GT(p.x[i].x(), -0.035);
    EXPECT_LT(p.x[i].x(), 0.0625);
    EXPECT_GT(p.x[i].y(), 0.0);
    EXPECT_LT(p.x[i].y(), 0.008);
  }
}

// Issue 7, multiples: a second seed beside the sealing one is pulled only by
// the hole's leak flow (assumption 4: F0 w k). On the outer row past its
// scraper (hole 11, 66 deg at t = 0, rising at AV 2.5 rad/s), a seed trailing
// the sealing seed (touching it, both on the plate) has gap 1.03 mm, w = 0.31,
// k = 0.2 (0.55 / 0.839)^2 = 0.086 (run_hole's leak_fraction 0.2): at NP 2.5
// kPa the pull on it, 63.5 uN, 56.8 uN of it along the plate's tangent, beats
// the 20.7 uN of its weight (23.5 uN) down that tangent; at NP 0.5 kPa (11.4
// uN along it) it falls off. (The numbers of session 4, 31.8 and 5.7 uN, were
// for leak_fraction 0.1.) The sealing seed (F0 20 x its weight at 0.5 kPa)
// stays at both.
struct HoleRun {
  int held = 0;              // seeds within the reach of the hole at the end
  std::size_t released = 0;  // release events (the cut-off)
  double parked_gap = 1.0;   // m, surface gap of the parked pair at the release step
};
// Two seeds of the mean size on outer hole 11 at t = 0, moving with it: one
// on the hole, one touching it behind (the double the leak force can hold).
// Empties the particle arrays first.
constexpr int kTestHole = 11;
void two_seeds_on_hole(MeteringScene& m, Particles& p, int seed_m) {
  p.n_local = 0;
  p.resize(0);
  const double r = 0.5 * 1.673e-3, rho = 976.0, av = 2.5;
  const Vec3 h0 = m.hole_position(0, kTestHole, 0.0);
  const double phi = std::atan2(h0.x(), -h0.z());
  const Vec3 tang(std::cos(phi), 0.0, std::sin(phi));
  const Vec3 y = Vec3::UnitY();
  const Vec3 v = av * 0.075 * tang;  // the hole's velocity
  p.add_sphere(0, seed_m, r, rho, h0 + r * y, v);
  p.add_sphere(1, seed_m, r, rho, h0 - 2.002 * r * tang + r * y, v);
}

HoleRun run_hole(double np, double run_time, std::vector<std::string> extra = {});
int seeds_on_hole(double np, double run_time, std::vector<std::string> extra = {}) {
  return run_hole(np, run_time, std::move(extra)).held;
}
HoleRun run_hole(double np, double run_time, std::vector<std::string> extra) {
  // The numbers above are for the outer row's leak_fraction 0.2, whatever
  // the demo input's calibration; `extra` comes later and wins.
  extra.insert(extra.begin(), "metering.rows.0.suction.leak_fraction=0.2");
  extra.push_back("metering.vacuum.negative_pressure=" + std::to_string(np));
  extra.push_back("metering.plate.start_time=0");
  auto scene = build(extra);
  auto* m = dynamic_cast<MeteringScene*>(scene.get());
  Simulation& sim = *scene->sim;
  Particles& p = sim.particles;
  two_seeds_on_hole(*m, p, sim.materials().index_of("seed"));
  sim.setup();
  const long long steps = std::llround(run_time / sim.config().dt);
  HoleRun out;
  for (long long s = 0; s < steps; ++s) {
    sim.step();
    // At the release step both seeds are parked beyond the domain and still
    // in the arrays (the next rebuild drops them).
    if (out.parked_gap == 1.0 && m->local_releases().size() == 2 && p.n_local == 2 &&
        p.x[0].x() >= m->park_x() && p.x[1].x() >= m->park_x())
      out.parked_gap = (p.x[0] - p.x[1]).norm() - p.radius[0] - p.radius[1];
  }
  const Vec3 h = m->hole_position(0, kTestHole, sim.time());
  const double reach = m->suction().reach(1.1e-3);
  for (std::size_t i = 0; i < p.n_local; ++i)
    if ((p.x[i] - h).norm() - p.radius[i] < reach) ++out.held;
  out.released = m->local_releases().size();
  return out;
}

TEST(MeteringScene, SecondSeedOnAHoleHeldAtHighPressureNotAtLow) {
  EXPECT_EQ(seeds_on_hole(2500.0, 0.1), 2);  // a multiple: both reach the cut-off together
  EXPECT_EQ(seeds_on_hole(500.0, 0.1), 1);   // the second seed falls off, the first is held
  // It is the leak pull that holds it: without it the second seed falls at
  // 2.5 kPa too.
  EXPECT_EQ(seeds_on_hole(2500.0, 0.1, {"metering.rows.0.suction.leak_fraction=0"}), 1);
  // A short capture (half the calibrated range beyond the seat: its end at
  // s0 + 0.25 r_m = 0.498 mm, 0.4531 x the 1.1 mm throat) keeps the leak's range.
  EXPECT_EQ(seeds_on_hole(2500.0, 0.1,
                          {"metering.suction.capture_gap_factor=0.4531",
                           "metering.suction.leak_gap_factor=1.7873"}),
            2);
  // Carried to the cut-off (100 deg, 34 deg on: 0.24 s) the double is
  // released together, a multiple, and parked out of the domain without
  // being pressed into each other (the first parking set both x to one
  // value, which overlapped stacked doubles by 41 % of a radius: the guard
  // stopped the run; here it overlapped them by 32 um, 3.8 % of r).
  const HoleRun r = run_hole(2500.0, 0.26, {"metering.seed_box.refill=false"});
  EXPECT_EQ(r.released, 2u);
  EXPECT_GT(r.parked_gap, -2e-6);  // touching as held (contact overlap < 2 um)
  EXPECT_LT(r.parked_gap, 1.0);    // the release step was seen
}

// A row's own suction parameters (rows[k].suction) act on that row only: the
// outer row's double of the test above falls at 2.5 kPa when the outer row's
// leak_fraction is 0, and stays when only the inner row's is. The scene-wide
// values are the default of every key.
TEST(MeteringScene, PerRowSuctionParametersActOnTheirRowOnly) {
  {
    auto scene =
        build({"metering.suction.leak_fraction=0.2", "metering.rows.0.suction.leak_fraction=0.11",
               "metering.rows.1.suction.leak_fraction=0.35",
               "metering.rows.1.suction.capture_gap_factor=0.75"});
    auto* m = dynamic_cast<MeteringScene*>(scene.get());
    ASSERT_NE(m, nullptr);
    EXPECT_DOUBLE_EQ(m->suction().leak_fraction, 0.2);  // the scene-wide value stays
    EXPECT_DOUBLE_EQ(m->suction(0).leak_fraction, 0.11);
    EXPECT_DOUBLE_EQ(m->suction(0).capture_gap_factor, m->suction().capture_gap_factor);
    EXPECT_DOUBLE_EQ(m->suction(1).leak_fraction, 0.35);
    EXPECT_DOUBLE_EQ(m->suction(1).capture_gap_factor, 0.75);
    EXPECT_DOUBLE_EQ(m->suction(1).leak_range_factor, m->suction().leak_range_factor);
    // Not a free parameter: the row's model keeps the scene's NP and CA.
    EXPECT_DOUBLE_EQ(m->suction(1).pressure, m->suction().pressure);
    EXPECT_DOUBLE_EQ(m->suction(1).cone_angle, m->suction().cone_angle);
  }
  {
    // A row's sealing efficiency scales its F0; its own scraper clearance
    // sets its gate's half-width (the other row keeps metering.scraper's).
    auto scene = build(
        {"metering.rows.1.suction.efficiency=0.5", "metering.rows.1.scraper_clearance=0.9e-3"});
    auto* m = dynamic_cast<MeteringScene*>(scene.get());
    ASSERT_NE(m, nullptr);
    EXPECT_DOUBLE_EQ(m->suction(1).sealed_force(1e-3), 0.5 * m->suction(0).sealed_force(1e-3));
    for (int k : {0, 1}) {
      const MeteringRow& r = m->rows()[k];
      const Wall* gate = nullptr;
      for (const Wall& w : scene->sim->walls)
        if (w.name == "scraper_" + r.name) gate = &w;
      ASSERT_NE(gate, nullptr);
      // The gate's narrowest point: its two blade tips, on the row's radius
      // plus and minus the clearance at the scraper angle.
      const Vec3 on_row(r.radius * std::sin(r.scraper_angle), 0.0,
                        -r.radius * std::cos(r.scraper_angle));
      double nearest = 1e9;
      for (const Facet& f : gate->facets) nearest = std::min(nearest, distance_to_facet(f, on_row));
      EXPECT_NEAR(nearest, k == 1 ? 0.9e-3 : 1.2e-3, 1e-12) << r.name;
    }
  }
  EXPECT_EQ(seeds_on_hole(2500.0, 0.1, {"metering.rows.0.suction.leak_fraction=0"}), 1);
  EXPECT_EQ(seeds_on_hole(2500.0, 0.1, {"metering.rows.1.suction.leak_fraction=0"}), 2);
  // Bad values and unknown keys name the row's key.
  const std::string e = error_of({"metering.rows.1.suction.leak_fraction=1.5"});
  EXPECT_NE(e.find("rows.1.suction.leak_fraction"), std::string::npos) << e;
  const std::string u = error_of({"metering.rows.0.suction.pressure=2000"});
  EXPECT_NE(u.find("rows.0.suction.pressure"), std::string::npos) << u;
}

// Issue 7, refill (seed_refill.hpp): the crossing index counts the holes of
// a row in the order they pass the cut-off, over revolutions, so the refill
// cycles through its sites.
TEST(SeedRefill, CrossingIndexCountsHolesInOrder) {
  const int holes = 60;
  const double pitch = 2.0 * kPi / holes, phase = 3.0 * kPi / 180.0, cutoff = 100.0 * kPi / 180.0;
  std::vector<long long> seen;
  // Steps of a tenth of a pitch over 2.5 revolutions: each hole is seen once
  // per crossing, in the window (cutoff, cutoff + pitch] of the release test.
  for (int s = 0; s < 25 * holes; ++s) {
    const double theta = 0.1 * pitch * (s + 0.5);
    for (int h = 0; h < holes; ++h) {
      const double unwrapped = phase + pitch * h + theta;
      const double psi = wrap_angle(unwrapped);
      if (psi <= cutoff || psi > cutoff + 0.1 * pitch) continue;
      seen.push_back(crossing_index(unwrapped - cutoff, holes, h));
    }
  }
  ASSERT_GT(seen.size(), 140u);
  for (std::size_t k = 1; k < seen.size(); ++k) EXPECT_EQ(seen[k], seen[k - 1] + 1) << k;
}

TEST(SeedRefill, SitesAboveTheBoxAndTheFreeCheck) {
  const RefillSites s = refill_sites(-0.035, 0.0625, -0.0435, 0.00375, 0.8e-3, 5e-3, 8);
  ASSERT_EQ(s.release.size(), 8u);
  EXPECT_NEAR(s.release[0].x(), -0.031, 1e-12);
  EXPECT_NEAR(s.release[7].x(), -0.031 + 0.035, 1e-12);
  EXPECT_NEAR(s.release[3].z(), -0.0395, 1e-12);
  EXPECT_NEAR(s.spill[3].z(), -0.0355, 1e-12);
  EXPECT_NEAR(s.release[3].y(), 0.00375 - 0.8e-3, 1e-12);
  EXPECT_NEAR(s.spill[3].y(), 0.00375, 1e-12);
  // A 12 mm box has room for one site (4 mm in from each wall).
  EXPECT_EQ(refill_sites(0.0, 0.012, 0.0, 0.0, 0.0, 5e-3, 8).release.size(), 1u);
  EXPECT_THROW(refill_sites(0.0, 0.007, 0.0, 0.0, 0.0, 5e-3, 8), std::invalid_argument);
  Particles p;
  p.add_sphere(0, 0, 1e-3, 1000, Vec3::Zero());
  p.add_sphere(1, 0, 1e-3, 1000, Vec3(5e-3, 0, 0));
  EXPECT_TRUE(sphere_free(p, Vec3(2.5e-3, 0, 0), 1.4e-3, 99, 0.0));  // gaps 0.1 mm
  EXPECT_FALSE(sphere_free(p, Vec3(2.5e-3, 0, 0), 1.4e-3, 99, 0.2e-3));
  EXPECT_FALSE(sphere_free(p, Vec3(2.5e-3, 0, 0), 1.6e-3, 99, 0.0));  // overlaps both
  EXPECT_TRUE(sphere_free(p, Vec3(0.5e-3, 0, 0), 0.4e-3, 0, 0.0));    // only its old self
}

// A released double goes back into the box as a pair: both seeds leave the
// plate at the cut-off and reappear above the box at the crossing's site,
// their gap kept, at rest; they stay in the DEM (no seed lost) and fall into
// the box. A seed spilled under the box floor goes to a spill site.
TEST(SeedRefill, ReleasedDoubleAndSpilledSeedGoBackIntoTheBox) {
  auto scene = build({"metering.vacuum.negative_pressure=2500", "metering.plate.start_time=0",
                      "metering.seed_box.refill=true"});
  auto* m = dynamic_cast<MeteringScene*>(scene.get());
  ASSERT_TRUE(m->refill_enabled());
  ASSERT_EQ(m->refill_sites().release.size(), 8u);
  Simulation& sim = *scene->sim;
  Particles& p = sim.particles;
  const int seed_m = sim.materials().index_of("seed");
  const double r = 0.5 * 1.673e-3, rho = 976.0;
  two_seeds_on_hole(*m, p, seed_m);
  // Spilled: outside the box (x > x_max 62.5 mm), 3 mm under its floor.
  p.add_sphere(2, seed_m, r, rho, Vec3(0.08, 0.004, -0.081));
  sim.setup();
  const long long steps = std::llround(0.30 / sim.config().dt);
  double gap_at_release = 1.0, gap_held = 1.0;
  Vec3 at_site[2];
  bool released = false;
  for (long long s = 0; s < steps; ++s) {
    auto slot = [&](std::int64_t id) {
      for (std::size_t i = 0; i < p.n_local; ++i)
        if (p.gid[i] == id) return i;
      return p.n_local;
    };
    const std::size_t a = slot(0), b = slot(1);
    if (a < p.n_local && b < p.n_local && !released) gap_held = (p.x[a] - p.x[b]).norm() - 2 * r;
    sim.step();
    if (s == 0) {
      const std::size_t c = slot(2);
      ASSERT_LT(c, p.n_local);
      EXPECT_LT((p.x[c] - m->refill_sites().spill[0]).norm(), 1e-12);
      EXPECT_EQ(m->refilled_spilled(), 1);
    }
    if (!released && m->local_releases().size() == 2) {
      released = true;
      const std::size_t a2 = slot(0), b2 = slot(1);
      ASSERT_LT(a2, p.n_local);
      ASSERT_LT(b2, p.n_local);
      gap_at_release = (p.x[a2] - p.x[b2]).norm() - 2 * r;
      at_site[0] = p.x[a2];
      at_site[1] = p.x[b2];
      EXPECT_EQ(p.v[a2].norm(), 0.0);
    }
  }
  ASSERT_TRUE(released);
  EXPECT_EQ(m->refilled_released(), 2);
  EXPECT_EQ(m->refill_parked(), 0);
  // The pair's gap is the one they had on the hole (one step earlier), to
  // the round-off of the shift.
  EXPECT_NEAR(gap_at_release, gap_held, 1e-6);
  // Near a release site: within ~2 mm (the seeds' offsets from the hole).
  double best = 1.0;
  for (const Vec3& s : m->refill_sites().release) best = std::min(best, (at_site[0] - s).norm());
  EXPECT_LT(best, 2.0 * r + 1e-4);
  // All three seeds are still in the DEM, inside the box's footprint, and
  // below the box top after the fall (box top -43.5 mm, sites 4-8 mm above).
  EXPECT_EQ(p.n_local, 3u);
  for (std::size_t i = 0; i < p.n_local; ++i) {
    EXPECT_GT(p.x[i].x(), -0.035);
    EXPECT_LT(p.x[i].x(), 0.0625);
    EXPECT_LT(p.x[i].z(), -0.0435) << p.gid[i];
  }
}

// Restart (issue 7): the releases recorded before a checkpoint and the
// refill counters come back with it; without them a restarted run measured
// only the seeds released after the restart.
TEST(MeteringScene, ReleasesAndRefillCountsSurviveSaveAndLoad) {
  auto a = build({});
  auto* ma = dynamic_cast<MeteringScene*>(a.get());
  for (int k = 0; k < 3; ++k) {
    ReleaseEvent e;
    e.time = 1.25 + 0.04 * k;
    e.row = k % 2;
    e.hole = 7 + k;
    e.gid = 100.0 + k;
    e.mass = 2.4e-6 + 1e-9 * k;
    e.x = Vec3(0.07, 0.0008, 0.013 + 1e-4 * k);
    e.v = Vec3(-0.03, 0.001 * k, 0.18);
    ma->local_releases().push_back(e);
  }
  Scene::State state;
  a->save_state(state);
  ASSERT_EQ(state.count("metering.releases"), 1u);
  EXPECT_EQ(state.at("metering.releases").size(), 33u);
  auto b = build({});
  auto* mb = dynamic_cast<MeteringScene*>(b.get());
  b->load_state(state);
  ASSERT_EQ(mb->local_releases().size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const ReleaseEvent& x = ma->local_releases()[k];
    const ReleaseEvent& y = mb->local_releases()[k];
    EXPECT_EQ(x.time, y.time);
    EXPECT_EQ(x.row, y.row);
    EXPECT_EQ(x.hole, y.hole);
    EXPECT_EQ(x.gid, y.gid);
    EXPECT_EQ(x.mass, y.mass);
    EXPECT_EQ(x.x, y.x);
    EXPECT_EQ(x.v, y.v);
  }
  EXPECT_EQ(state.at("metering.refill").size(), 3u);
  // A checkpoint without the records (an older version) is refused.
  Scene::State old = state;
  old.erase("metering.releases");
  EXPECT_THROW(b->load_state(old), std::runtime_error);
}

}  // namespace
