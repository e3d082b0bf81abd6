// The SeedDEM side of the side-by-side benchmark of issue 9 (and the scene
// of the scaling scripts of issue 3): a vibrated bed of spheres in a box,
// driven through the engine API because the YAML input cannot express the
// protocol's stiffness ramp nor time a window apart from settling.
//
// Protocol (shared/peers/README.md, identical in scaling/peer/vibrated_bed.liggghts):
//   1. lattice insertion: simple cubic, pitch 4 mm, first centres 0.2 mm off
//      the plate and walls, +-0.1 mm jitter, layers from the bottom (the top
//      one at random sites);
//   2. settle 0.35 s at E = 5 MPa, dt = 0.2 T_R(5 MPa);
//   3. for a stiffer E: ramp E through 25 and 125 MPa (15, 10 ms) and hold E
//      for 30 ms, each stage at 0.2 T_R of its E (a one-step switch lifts
//      the bed about 2 mm);
//   4. timed window: the bottom starts z(t) = A sin(2 pi f t) at the window's
//      t = 0 and runs a whole number of cycles (throughput swings 2-5x within
//      a cycle, so only whole cycles compare).
// Observables, sampled as LIGGGHTS' fix ave/time does in the deck: settled
// mean centre height (after step 3), mean translational KE per particle over
// the last 10 % of the window (every 10 steps), mean z force on the bottom
// over the window (every step). They are accumulated locally and reduced
// once at the end, so they add no communication to the timed loop.
//
//   seeddem_peer_bench --n 5000 --E 375e6 --cycles 3 --json out.json
//   seeddem_peer_bench --n 5000 --E 375e6 --cycles 3 --write-peer-inputs DIR
// The second form writes the same lattice as a LIGGGHTS data file, the
// bottom as a 2-triangle STL and every number of the protocol (box, time
// steps, step counts) as DIR/params.json, then exits: both codes run the
// very same integers.
//
// Profiling only (scaling/profile_callgrind.sh; the peer script uses none):
//   --save-settled FILE   after settling and the ramp, write the state
//                         (particles, forces, springs, time) and exit (1 rank);
//   --load-settled FILE   start the window from such a state instead of
//                         settling (a run under valgrind then pays only for
//                         the window);
//   --window-steps N      time only the first N steps of the window.
// The run prints `state_hash`, an order-free hash of every particle's gid,
// x, v and omega bits at the end of the window: equal hashes = bitwise
// equal trajectories (same rank count).
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "../common/mpi_phase_timer.hpp"
#include "engine/insertion.hpp"
#include "engine/simulation.hpp"

namespace {

using seeddem::Vec3;

// Scene constants (issue 9 item 1; shared/peers/README.md).
constexpr double kRadius = 1.8e-3, kDensity = 1080.0, kPoisson = 0.25;
constexpr double kWallE = 7.17e10, kWallPoisson = 0.33, kWallDensity = 2810.0;  // Al 7075
constexpr double kFrequency = 11.0, kAmplitude = 4e-3;
constexpr double kLid = 0.145, kDomainTop = 0.15, kDomainBottom = -0.006, kSideBottom = -0.005;
constexpr double kPitch = 4e-3, kGap = 2e-4, kJitter = 1e-4, kInsertTop = 0.140;
constexpr double kSettleE = 5e6;
// Peer box for N = 5000 (0.10 x 0.06 m); other N keep its depth and aspect.
constexpr double kLx5000 = 0.10, kLy5000 = 0.06, kN5000 = 5000.0;

struct Stage {
  double youngs_modulus, dt;
  long long steps;
};

struct Plan {
  long long n = 0;
  double lx = 0, ly = 0;
  double skin = 0;
  Stage settle{};
  std::vector<Stage> ramp;  // after settling, ending at the target E
  Stage window{};
  int cycles = 0;
  int ke_every = 10;
  long long ke_samples = 0;  // samples in the last 10 % of the window
};

double rayleigh_dt(double E, double factor) {
  return factor * seeddem::rayleigh_time_step(kRadius, kDensity, E, kPoisson);
}

long long steps_for(double duration, double dt) { return std::llround(duration / dt); }

Plan make_plan(long long n, double E, int cycles, double bed_depth, double lx, double ly,
               double skin, double settle_time, double factor) {
  Plan p;
  p.n = n;
  p.skin = skin;
  p.cycles = cycles;
  if (lx > 0 && ly > 0) {
    p.lx = lx, p.ly = ly;
  } else if (bed_depth > 0) {
    // Area for a bed `bed_depth` deep at solid fraction 0.6 (a vibrated
    // random packing), aspect 5:3 like the tray (700 x 420 mm).
    const double v = 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
    const double area = n * v / (0.6 * bed_depth);
    p.lx = std::sqrt(area * 5.0 / 3.0);
    p.ly = 0.6 * p.lx;
  } else {
    const double s = std::sqrt(n / kN5000);
    p.lx = kLx5000 * s, p.ly = kLy5000 * s;
  }
  const double dt0 = rayleigh_dt(kSettleE, factor);
  p.settle = {kSettleE, dt0, steps_for(settle_time, dt0)};
  if (E > kSettleE) {
    for (auto [e, t] : {std::pair{25e6, 0.015}, std::pair{125e6, 0.010}})
      if (e < E)
        p.ramp.push_back({e, rayleigh_dt(e, factor), steps_for(t, rayleigh_dt(e, factor))});
    p.ramp.push_back({E, rayleigh_dt(E, factor), steps_for(0.030, rayleigh_dt(E, factor))});
  }
  const double dtw = rayleigh_dt(E, factor);
  // A multiple of ke_every (LIGGGHTS' fix ave/time needs it): off whole
  // cycles by under 10 steps of >= 3000 per cycle.
  const long long nwin = steps_for(cycles / kFrequency, dtw);
  p.window = {E, dtw, (nwin + p.ke_every / 2) / p.ke_every * p.ke_every};
  p.ke_samples = std::max<long long>(1, p.window.steps / 10 / p.ke_every);
  return p;
}

seeddem::MaterialTable make_materials(double E) {
  seeddem::MaterialTable m;
  const int seed = m.add_material({"seed", kDensity, E, kPoisson});
  const int al = m.add_material({"aluminium", kWallDensity, kWallE, kWallPoisson});
  m.set_interaction(seed, seed, {0.48, 0.42, 0.0});
  m.set_interaction(seed, al, {0.32, 0.48, 0.0});
  return m;
}

seeddem::InsertionSpec make_insertion(const Plan& p, std::uint64_t seed) {
  seeddem::InsertionSpec s;
  s.material = 0;
  s.density = kDensity;
  s.count = p.n;
  s.radius_mean = kRadius;
  // Centres kRadius inside the region: the region starts kGap off the walls.
  s.lo = Vec3(-0.5 * p.lx + kGap, -0.5 * p.ly + kGap, kGap);
  s.hi = Vec3(0.5 * p.lx - kGap, 0.5 * p.ly - kGap, kInsertTop);
  s.method = seeddem::InsertionSpec::Method::lattice;
  s.spacing = kPitch;
  s.jitter = kJitter;
  s.seed = seed;
  return s;
}

seeddem::DomainBox make_domain(const Plan& p) {
  return {Vec3(-0.5 * p.lx - 1e-3, -0.5 * p.ly - 1e-3, kDomainBottom),
          Vec3(0.5 * p.lx + 1e-3, 0.5 * p.ly + 1e-3, kDomainTop)};
}

nlohmann::json stage_json(const Stage& s) {
  return {{"youngs_modulus", s.youngs_modulus}, {"dt", s.dt}, {"steps", s.steps}};
}

nlohmann::json plan_json(const Plan& p) {
  const seeddem::DomainBox d = make_domain(p);
  nlohmann::json ramp = nlohmann::json::array();
  for (const Stage& s : p.ramp) ramp.push_back(stage_json(s));
  return {{"n", p.n},
          {"lx", p.lx},
          {"ly", p.ly},
          {"lid", kLid},
          {"domain_lo", {d.lo.x(), d.lo.y(), d.lo.z()}},
          {"domain_hi", {d.hi.x(), d.hi.y(), d.hi.z()}},
          {"skin", p.skin},
          {"settle", stage_json(p.settle)},
          {"ramp", ramp},
          {"window", stage_json(p.window)},
          {"cycles", p.cycles},
          {"frequency", kFrequency},
          {"amplitude", kAmplitude},
          {"ke_every", p.ke_every},
          {"ke_samples", p.ke_samples}};
}

// The same lattice, bottom and numbers for LIGGGHTS (rank 0 only).
void write_peer_inputs(const std::string& dir, const Plan& plan, const seeddem::Particles& p) {
  const seeddem::DomainBox d = make_domain(plan);
  {
    std::FILE* f = std::fopen((dir + "/lattice.data").c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + dir + "/lattice.data");
    std::fprintf(f, "LIGGGHTS data file: SeedDEM peer benchmark lattice (seeddem_peer_bench)\n\n");
    std::fprintf(f, "%zu atoms\n2 atom types\n\n", p.n_local);
    std::fprintf(f, "%.9g %.9g xlo xhi\n%.9g %.9g ylo yhi\n%.9g %.9g zlo zhi\n\nAtoms\n\n",
                 d.lo.x(), d.hi.x(), d.lo.y(), d.hi.y(), d.lo.z(), d.hi.z());
    // atom_style granular: id type diameter density x y z
    for (std::size_t i = 0; i < p.n_local; ++i)
      std::fprintf(f, "%lld 1 %.9g %.9g %.12g %.12g %.12g\n", static_cast<long long>(p.gid[i]) + 1,
                   2.0 * p.radius[i], kDensity, p.x[i].x(), p.x[i].y(), p.x[i].z());
    std::fclose(f);
  }
  {
    std::ofstream f(dir + "/bottom.stl");
    const double x = 0.5 * plan.lx, y = 0.5 * plan.ly;
    auto tri = [&](double ax, double ay, double bx, double by, double cx, double cy) {
      f << "  facet normal 0 0 1\n    outer loop\n"
        << "      vertex " << ax << ' ' << ay << " 0\n"
        << "      vertex " << bx << ' ' << by << " 0\n"
        << "      vertex " << cx << ' ' << cy << " 0\n"
        << "    endloop\n  endfacet\n";
    };
    f.precision(12);
    f << "solid bottom\n";
    tri(-x, -y, x, -y, x, y);
    tri(-x, -y, x, y, -x, y);
    f << "endsolid bottom\n";
  }
  std::ofstream(dir + "/params.json") << plan_json(plan).dump(2) << '\n';
}

void run_stage(seeddem::Simulation& sim, const Stage& s) {
  sim.set_materials(make_materials(s.youngs_modulus));
  sim.set_dt(s.dt);
  sim.run(s.steps);
}

double mean_height(seeddem::Simulation& sim) {
  double z = 0;
  for (std::size_t i = 0; i < sim.particles.n_local; ++i) z += sim.particles.x[i].z();
  return sim.decomposition().sum(z) / static_cast<double>(sim.global_count());
}

// Settled state for profiling (see the header): one rank's particles with
// their forces, the touching springs and the time, in native binary.
constexpr std::uint64_t kStateMagic = 0x5345454444454d31ULL;  // "SEEDDEM1"

template <class T>
void put(std::FILE* f, const T& v) {
  if (std::fwrite(&v, sizeof(T), 1, f) != 1)
    throw std::runtime_error("settled state: write failed");
}
template <class T>
T get(std::FILE* f) {
  T v;
  if (std::fread(&v, sizeof(T), 1, f) != 1) throw std::runtime_error("settled state: truncated");
  return v;
}

void save_settled(const std::string& path, seeddem::Simulation& sim) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  const seeddem::Particles& p = sim.particles;
  put(f, kStateMagic);
  put(f, static_cast<std::uint64_t>(p.n_local));
  put(f, sim.time());
  put(f, sim.step_count());
  for (std::size_t i = 0; i < p.n_local; ++i) {
    put(f, p.gid[i]);
    put(f, p.radius[i]);
    for (const Vec3* a : {&p.x[i], &p.v[i], &p.omega[i], &p.f[i], &p.torque[i]}) put(f, *a);
  }
  seeddem::HistoryStore pair, wall;
  sim.export_history(pair, wall);
  for (const seeddem::HistoryStore* h : {&pair, &wall}) {
    put(f, static_cast<std::uint64_t>(h->records().size()));
    for (const seeddem::HistoryRecord& r : h->records()) put(f, r);
  }
  std::fclose(f);
}

// Fills sim (before setup) from a saved state on rank 0.
void load_settled(const std::string& path, seeddem::Simulation& sim, int rank) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot read " + path);
  if (get<std::uint64_t>(f) != kStateMagic)
    throw std::runtime_error(path + ": not a settled state");
  const auto n = get<std::uint64_t>(f);
  const auto time = get<double>(f);
  const auto step = get<long long>(f);
  seeddem::Particles& p = sim.particles;
  if (rank == 0) p.reserve(n);
  for (std::uint64_t k = 0; k < n; ++k) {
    const auto gid = get<std::int64_t>(f);
    const auto r = get<double>(f);
    Vec3 a[5];
    for (Vec3& v : a) v = get<Vec3>(f);
    if (rank != 0) continue;
    const std::size_t i = p.add_sphere(gid, 0, r, kDensity, a[0], a[1]);
    p.omega[i] = a[2], p.f[i] = a[3], p.torque[i] = a[4];
  }
  seeddem::HistoryStore stores[2];
  for (seeddem::HistoryStore& h : stores) {
    const auto m = get<std::uint64_t>(f);
    for (std::uint64_t k = 0; k < m; ++k) {
      const auto r = get<seeddem::HistoryRecord>(f);
      if (rank == 0) h.add(r.key_a, r.key_b, r.xi);
    }
  }
  std::fclose(f);
  sim.restore_state(time, step, std::move(stores[0]), std::move(stores[1]));
}

// Order-free hash of the owned particles' gid and state bits, summed over ranks.
std::uint64_t state_hash(seeddem::Simulation& sim) {
  auto mix = [](std::uint64_t h) {  // splitmix64 finaliser
    h ^= h >> 30, h *= 0xbf58476d1ce4e5b9ULL, h ^= h >> 27, h *= 0x94d049bb133111ebULL;
    return h ^ (h >> 31);
  };
  const seeddem::Particles& p = sim.particles;
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    std::uint64_t h = mix(static_cast<std::uint64_t>(p.gid[i]));
    for (const Vec3* a : {&p.x[i], &p.v[i], &p.omega[i]})
      for (int d = 0; d < 3; ++d) h = mix(h ^ std::bit_cast<std::uint64_t>((*a)[d]));
    sum += h;
  }
  std::uint64_t total = 0;
  MPI_Allreduce(&sum, &total, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  return total;
}

// perf record --control fifo:PATH: "enable"/"disable" bracket the window.
void perf_control(const std::string& path, const char* cmd) {
  if (path.empty()) return;
  std::ofstream f(path);
  f << cmd << '\n';
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, nranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &nranks);

  CLI::App app{"SeedDEM side of the vibrated-bed benchmark (issue 9, issue 3)"};
  long long n = 5000;
  double E = 375e6, bed_depth = 0, lx = 0, ly = 0, skin = 9e-4, settle_time = 0.35, factor = 0.2;
  int cycles = 3;
  std::uint64_t seed = 2026;
  long long window_steps = 0;
  bool overlap_halo = false;
  std::string decomposition = "slab";
  std::string peer_dir, json_path, perf_ctl, save_path, load_path;
  app.add_option("--n", n, "particle count")->check(CLI::PositiveNumber);
  app.add_option("--E", E, "Young's modulus of the timed window (Pa)")->check(CLI::PositiveNumber);
  app.add_option("--cycles", cycles, "vibration cycles timed")->check(CLI::PositiveNumber);
  app.add_option("--bed-depth", bed_depth,
                 "size the box for a bed this deep (m) instead of the peer box");
  app.add_option("--lx", lx, "box length x (m), with --ly");
  app.add_option("--ly", ly, "box length y (m), with --lx");
  app.add_option("--skin", skin, "Verlet skin (m)");
  app.add_option("--settle-time", settle_time, "settling time at 5 MPa (s)");
  app.add_option("--rayleigh-factor", factor, "dt / T_R");
  app.add_option("--seed", seed, "insertion seed");
  app.add_option("--write-peer-inputs", peer_dir, "write LIGGGHTS inputs to DIR and exit");
  app.add_option("--json", json_path, "write the results here (rank 0)");
  app.add_option("--perf-ctl", perf_ctl, "perf --control fifo to enable around the window");
  app.add_flag("--overlap-halo", overlap_halo,
               "overlap the ghost forward with the owned pair forces (SimulationConfig)");
  app.add_option("--decomposition", decomposition, "slab or rcb (simulation.decomposition)")
      ->check(CLI::IsMember({"slab", "rcb"}));
  app.add_option("--save-settled", save_path, "profiling: write the settled state here and exit");
  app.add_option("--load-settled", load_path, "profiling: start the window from this state");
  app.add_option("--window-steps", window_steps, "profiling: time only this many window steps")
      ->check(CLI::PositiveNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    MPI_Finalize();
    return code;
  }

  const Plan plan = make_plan(n, E, cycles, bed_depth, lx, ly, skin, settle_time, factor);
  // Every rank draws the same lattice; rank 0 keeps it and setup()
  // distributes it (as the generic scene does).
  seeddem::Particles lattice;
  seeddem::insert_particles(lattice, make_insertion(plan, seed), 0);
  if (!peer_dir.empty()) {
    if (rank == 0) write_peer_inputs(peer_dir, plan, lattice);
    MPI_Finalize();
    return 0;
  }

  seeddem::SimulationConfig cfg;
  cfg.dt = plan.settle.dt;
  cfg.skin = plan.skin;
  cfg.domain = make_domain(plan);
  cfg.overlap_halo = overlap_halo;
  cfg.decomposition = decomposition;
  seeddem::Simulation sim(MPI_COMM_WORLD, cfg, make_materials(kSettleE));
  if (!load_path.empty()) {
    // The saved state is that after the ramp: the window's stiffness and dt.
    sim.set_materials(make_materials(plan.window.youngs_modulus));
    sim.set_dt(plan.window.dt);
    load_settled(load_path, sim, rank);
  } else if (rank == 0) {
    sim.particles.reserve(lattice.n_local);
    for (std::size_t i = 0; i < lattice.n_local; ++i)
      sim.particles.add_sphere(lattice.gid[i], 0, lattice.radius[i], kDensity, lattice.x[i]);
  }
  seeddem::Wall sides;
  sides.name = "sides";
  sides.material = 1;
  sides.facets = seeddem::make_box_facets(
      Vec3(-0.5 * plan.lx, -0.5 * plan.ly, kSideBottom), Vec3(0.5 * plan.lx, 0.5 * plan.ly, kLid),
      seeddem::kXmin | seeddem::kXmax | seeddem::kYmin | seeddem::kYmax | seeddem::kTop);
  seeddem::Wall bottom;
  bottom.name = "bottom";
  bottom.material = 1;
  bottom.facets.push_back(seeddem::make_rectangle(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(),
                                                  0.5 * plan.lx, 0.5 * plan.ly));
  sim.walls = {sides, bottom};
  constexpr int kBottomWall = 1;
  sim.setup();

  const double t_settle0 = MPI_Wtime();
  if (load_path.empty()) {
    run_stage(sim, plan.settle);
    for (const Stage& s : plan.ramp) run_stage(sim, s);
  }
  const double settle_wall = MPI_Wtime() - t_settle0;
  const double settled_z = mean_height(sim);
  if (!save_path.empty()) {
    if (nranks != 1) throw std::runtime_error("--save-settled needs one rank");
    save_settled(save_path, sim);
    MPI_Finalize();
    return 0;
  }

  // The window: the bottom starts vibrating at its t = 0.
  seeddem::MotionLaw& motion = sim.walls[kBottomWall].motion;
  motion.translation = seeddem::MotionLaw::Translation::sine;
  motion.direction = Vec3::UnitZ();
  motion.amplitude = kAmplitude;
  motion.frequency = kFrequency;
  motion.phase = 0.0;
  motion.translation_start = sim.time();
  sim.set_materials(make_materials(plan.window.youngs_modulus));
  sim.set_dt(plan.window.dt);
  const long long rebuilds0 = sim.counters().rebuilds;
  const long long nwin =
      window_steps > 0 ? std::min(window_steps, plan.window.steps) : plan.window.steps;
  const long long ke_first = nwin - static_cast<long long>(plan.ke_every) * (plan.ke_samples - 1);
  double ke_sum = 0, fz_sum = 0;

  MPI_Barrier(MPI_COMM_WORLD);
  perf_control(perf_ctl, "enable");
  seeddem::bench::reset_mpi_phase_totals();
  sim.step_profile().reset();
  sim.step_profile().enable(true);
  const double t0 = MPI_Wtime();
  for (long long s = 1; s <= nwin; ++s) {
    sim.step();
    fz_sum += sim.local_wall_forces()[kBottomWall].z();
    if (s >= ke_first && (nwin - s) % plan.ke_every == 0) {
      double ke = 0;
      for (std::size_t i = 0; i < sim.particles.n_local; ++i)
        ke += 0.5 * sim.particles.mass[i] * sim.particles.v[i].squaredNorm();
      ke_sum += ke;
    }
  }
  const double rank_wall = MPI_Wtime() - t0;
  const seeddem::bench::MpiPhaseTotals mpi = seeddem::bench::mpi_phase_totals();
  MPI_Barrier(MPI_COMM_WORLD);
  const double wall = MPI_Wtime() - t0;
  perf_control(perf_ctl, "disable");

  // Reductions (after the window).
  const long long count = sim.global_count();
  const double ke_mean = sim.decomposition().sum(ke_sum) / plan.ke_samples / count;
  const double fz_mean = sim.decomposition().sum(fz_sum) / nwin;
  const double imbalance = sim.decomposition().imbalance(sim.particles);
  const std::uint64_t hash = state_hash(sim);
  std::array<double, 4> mpi_max{}, mpi_mean{};
  MPI_Allreduce(mpi.seconds.data(), mpi_max.data(), 4, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(mpi.seconds.data(), mpi_mean.data(), 4, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  for (double& v : mpi_mean) v /= nranks;
  // Compute (non-MPI) time per rank: its max over the mean is the work
  // imbalance that the blocking calls absorb as waiting.
  const double compute = rank_wall - mpi.total_seconds();
  double compute_max = 0, compute_sum = 0;
  MPI_Allreduce(&compute, &compute_max, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(&compute, &compute_sum, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  const double mpi_total_mean = mpi_mean[0] + mpi_mean[1] + mpi_mean[2] + mpi_mean[3];
  // The step's phases (engine/step_profile.hpp): max and mean over ranks.
  constexpr int kPh = static_cast<int>(seeddem::kStepPhases);
  std::array<double, seeddem::kStepPhases> ph_max{}, ph_mean{};
  MPI_Allreduce(sim.step_profile().seconds().data(), ph_max.data(), kPh, MPI_DOUBLE, MPI_MAX,
                MPI_COMM_WORLD);
  MPI_Allreduce(sim.step_profile().seconds().data(), ph_mean.data(), kPh, MPI_DOUBLE, MPI_SUM,
                MPI_COMM_WORLD);
  for (double& v : ph_mean) v /= nranks;
  // Pairs on this rank: owned-owned and owned-ghost (the latter computed
  // on both ranks of the pair: the work done twice).
  const long long pairs_all = sim.decomposition().sum(static_cast<long long>(sim.pair_count()));
  const long long pairs_ghost =
      sim.decomposition().sum(static_cast<long long>(sim.pair_count() - sim.interior_pair_count()));
  const long long ghosts = sim.decomposition().sum(static_cast<long long>(sim.particles.n_ghost));

  if (rank == 0) {
    nlohmann::json mpi_j;
    for (int k = 0; k < 4; ++k)
      mpi_j[seeddem::bench::kMpiPhaseNames[k]] = {{"max_s", mpi_max[k]}, {"mean_s", mpi_mean[k]}};
    nlohmann::json phases_j;
    for (int k = 0; k < kPh; ++k)
      phases_j[seeddem::kStepPhaseNames[k]] = {{"max_s", ph_max[k]}, {"mean_s", ph_mean[k]}};
    nlohmann::json out = {
        {"code", "seeddem"},
        {"ranks", nranks},
        {"plan", plan_json(plan)},
        {"window_steps", nwin},
        {"window_wall_s", wall},
        {"time_per_step_s", wall / nwin},
        {"particle_steps_per_s", static_cast<double>(count) * nwin / wall},
        {"settle_wall_s", settle_wall},
        {"rebuilds", sim.counters().rebuilds - rebuilds0},
        {"particles", count},
        {"lost_particles", plan.n - count},
        {"settled_mean_z_m", settled_z},
        {"mean_ke_per_particle_J", ke_mean},
        {"mean_bottom_fz_N", fz_mean},
        {"imbalance_particles", imbalance},
        {"imbalance_compute", compute_sum > 0 ? compute_max / (compute_sum / nranks) : 1.0},
        {"mpi_share", wall > 0 ? mpi_total_mean / wall : 0.0},
        {"mpi_seconds", mpi_j},
        {"step_phases", phases_j},
        {"pairs_listed", pairs_all},
        {"pairs_with_ghost", pairs_ghost},
        {"ghosts", ghosts},
        {"state_hash", hash},
        {"decomposition", sim.decomposition().describe()}};
    if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << '\n';
    std::printf(
        "seeddem n=%lld ranks=%d E=%.3g steps=%lld wall=%.3f s  %.4g particle-steps/s  "
        "settled_z=%.5g m  ke=%.4g J  fz=%.5g N  mpi=%.1f%%  imbalance=%.3f  "
        "state_hash=%016llx\n",
        count, nranks, plan.window.youngs_modulus, nwin, wall,
        static_cast<double>(count) * nwin / wall, settled_z, ke_mean, fz_mean,
        100.0 * mpi_total_mean / wall, imbalance, static_cast<unsigned long long>(hash));
  }
  MPI_Finalize();
  return 0;
}
