#pragma once
// The double-row pneumatic metering plate of paper 001 (scene type
// `metering`). Every key is in docs/input.md ("metering").
//
// World frame: the plate's seed side (paper Figure 2, side I) is the plane
// y = 0, seeds live at y > 0, the plate centre is the origin, Z up. The plate
// turns at AV about the horizontal axis -Y, so a hole at the bottom moves
// towards +X and rises on the +X side. Angles phi are measured in the plate
// plane from the bottom (-Z) towards +X: a point (x, z) has
// phi = atan2(x, -z).
//
// What is simulated, and what is modelled instead (each a stated choice):
//   * Plate: a triangle-fan disc (diameter D) in y = 0, rotating by its
//     MotionLaw; the disc is rotationally symmetric so the fan is exact for
//     contacts, its rotation gives the plate's friction drag on the seeds.
//   * Holes: not cut into the mesh. Each hole is a point on the plate
//     surface that moves with the plate; its effect is the suction fix
//     below. The cone (countersink, cone angle CA, depth h_c) enters the
//     suction model only, through its mouth radius r_m = d/2 + h_c tan(CA/2).
//   * Seed box: back wall (y = box depth), floor and two side walls against
//     the lower part of the plate, all triangle meshes. Agitation: instead of
//     the paper's stirring wheel (struck periodically by a column on the
//     plate), the back wall oscillates along Y (sine, amplitude and
//     frequency are inputs; 0 amplitude: off). Both keep the seeds of the
//     filling zone flowing; the oscillating wall needs no extra body.
//   * Scrapers (cleaning devices): per row two stationary blades normal to
//     the plate forming a gate around the hole circle at angle phi_s: blade
//     tips at R +- clearance, each blade running 45 deg away from the row and
//     downstream. A seed centred on the row passes; seeds displaced radially
//     (doubles beside the held seed) are pushed off and fall back. The
//     clearance may differ per row (the setting of each row's cleaning
//     device): a gate narrower than a seed knocks it off its hole, so a
//     close gate removes the largest seeds (docs/metering.md, per-row
//     calibration).
//   * Suction: MeteringSuction (a Fix), see below.
//   * Release and transit: when a hole passes the cut-off angle, every seed
//     within the suction range of it is removed from the DEM (moved out of
//     the domain) and logged with its position and velocity. Its path to the
//     belt is modelled (not simulated): free flight under gravity to the tube
//     inlet height, sliding down a straight diversion tube (paper 001
//     section 2.3.2: angle beta = 60 deg, friction angle 18.95 deg), free
//     fall from the tube outlet onto the belt, which is taken as sticky (an
//     oiled belt as GB/T 6973 bench tests use: no bounce, no roll).
//   * Indices: per row, landing positions on the belt (u = x_land - v_belt
//     t_land) -> spacings -> GB/T 6973-2005 indices (seeding_indices.hpp).
//
// Suction force (MeteringSuction). Assumptions and their sources:
//   1. A seed that seals a hole feels the pressure difference over the
//      hole's throat: F0 = eta NP pi d^2 / 4 (pressure formula P = F/S,
//      paper 001 eq. 13; eta <= 1 a sealing efficiency, input, default 1).
//   2. The force points from the seed centre to the hole's mouth centre on
//      the plate surface (the sink of the air flow), so a held seed is pressed
//      into the plate and pulled back over the hole when displaced.
//   3. It depends on the gap s = |x - p| - r between the seed surface and the
//      mouth centre p: full for s <= s0 = h_c tan(CA/2) (a seed inside the
//      cone's mouth still seals it), then w = (1 - (s - s0)/range)^2 down to
//      zero at s = s0 + range, range = range_factor * r_m. Physically the
//      pull on a seed that does not yet seal the hole is the drag of the
//      sink flow into it, and that falls off fast: for the throat a and a
//      seed of radius r at distance rho from the mouth, point-sink drag over
//      the sealed force is about C_D C_d^2 r^2 a^2 / (4 rho^4) (C_D ~ 0.7,
//      orifice C_d ~ 0.6), 0.3 % at rho = 1.5 mm: less than the seed's weight
//      at every NP of the paper unless the seed nearly touches the mouth.
//      A seed is captured when the bed pushes it onto the hole, which is
//      what makes empty holes (misses) possible at low NP and high AV. The
//      capture range is therefore short (range_factor ~ 0.5, calibrated).
//   3b. Alternatively (`capture_gap_factor` > 0) the capture ends at a gap
//      s_c = capture_gap_factor * d from the mouth whatever the cone, so
//      range = s_c - s0. The drag above is that of the sink flow, and the
//      sink is set by the throat (NP and the throat area), not by the cone
//      (docs/metering.md, the CA diagnostic: with range_factor the reach
//      s0 + range_factor r_m shrinks with CA and makes all of the outer
//      row's CA effect). CA then acts through the seat s0 (a wider cone
//      seals a seed further out: w = 1 over a larger gap) and the leak pull
//      of assumption 4 only.
//   4. Once the hole is sealed, the flow (and so the pull on every other
//      seed) drops: the seed with the smallest gap (over all ranks) gets
//      F0 w(s_min); each other seed gets F0 [w(s) (1 - w_min) + k w_l(s)
//      w_min], where w_min is the sealing seed's w, k = leak_fraction
//      (r_throat / r_m)^2 and w_l the profile of assumption 3 with its own
//      range leak_range_factor * r_m. The leak flow passes through the gaps
//      around the sealing seed, so a second seed lodged against it (gap ~1 mm
//      from the mouth) is pulled by it: this is what holds a second seed on
//      one hole (a multiple), harder at high NP; a narrow cone concentrates
//      the leak flow (small CA pulls second seeds harder, the paper's
//      explanation of multiples at small CA, section 3.1.3). With
//      leak_range_factor = range_factor this is the single-range model of
//      the first version. range_factor, leak_fraction (and efficiency) are
//      the model's free parameters, calibrated against paper 001's
//      single-factor results only (docs/metering.md). A row may override
//      them (`rows[k].suction`): the per-row values then stand for what
//      differs between the rows in the device and is not modelled (the bed
//      over each row, the stirring wheel, each row's cleaning device).
//   4b. Alternatively (`leak_gap_factor` > 0) the leak pull ends at a gap
//      leak_gap_factor * d from the mouth whatever the cone (range of w_l =
//      that - s0), as the capture in 3b: the leak flow is the throat's flow
//      through the gaps around the sealing seed. CA then acts on the leak
//      through k = leak_fraction (r_throat / r_m)^2 only, larger for a narrow
//      cone (the paper's "concentrated" suction and its multiples at small
//      CA, section 3.1.3). With leak_range_factor the range grows with r_m,
//      so a wide cone pulled more seeds, further out, and released every
//      seed within its longer reach at the cut-off: CA 75 made the most
//      multiples (docs/metering.md, session 7).
//   5. Only holes inside the vacuum sector [start, cut-off] pull.
#include <mpi.h>

#include <array>
#include <string>
#include <vector>

#include "scenes/scene.hpp"
#include "scenes/seed_refill.hpp"
#include "scenes/seed_transit.hpp"

namespace seeddem {

struct MeteringRow {
  std::string name;          // "outer" (OC) or "inner" (IC)
  double radius = 0;         // m, hole-centre circle
  double hole_diameter = 0;  // m, throat
  int holes = 0;
  double phase = 0;              // rad, angle of hole 0 at t = 0
  double scraper_angle = 0;      // rad (phi of the gate)
  double scraper_clearance = 0;  // m, half-width of the gate (default metering.scraper.clearance)
};

struct SuctionModel {
  double pressure = 1500;      // Pa, NP
  double efficiency = 1.0;     // eta
  double cone_angle = 1.0472;  // rad, CA
  double cone_depth = 0.5e-3;  // m, h_c
  double range_factor = 2.0;   // range = range_factor * r_m
  // > 0: the capture ends at the gap capture_gap_factor * d from the mouth
  // whatever the cone (range = that - s0; assumption 3b); 0: range_factor.
  double capture_gap_factor = 0;
  double leak_fraction = 0.1;      // k at r_m = r_throat
  double leak_range_factor = 2.0;  // range of w_l = leak_range_factor * r_m
  // > 0: the leak pull ends at the gap leak_gap_factor * d whatever the cone
  // (range of w_l = that - s0; assumption 4b); 0: leak_range_factor.
  double leak_gap_factor = 0;
  double start_angle = 0, cutoff_angle = 0;  // rad, vacuum sector
  double angular_velocity = 0;               // rad/s, AV
  double start_time = 0;                     // s, rotation and vacuum start

  double mouth_radius(double hole_diameter) const;
  double seat_gap(double hole_diameter) const;       // s0
  double capture_range(double hole_diameter) const;  // range of w beyond s0
  double leak_range(double hole_diameter) const;     // range of w_l beyond s0
  double capture_end(double hole_diameter) const;    // s0 + capture_range: w = 0 beyond
  double leak_end(double hole_diameter) const;       // s0 + leak_range: w_l = 0 beyond
  double reach(double hole_diameter) const;          // s0 + the larger range
  double sealed_force(double hole_diameter) const;   // F0
  double leak(double hole_diameter) const;           // k
  // Profile w(s) of assumption 3 and the leak profile w_l(s) of 4.
  double profile(double gap, double hole_diameter) const;
  double leak_profile(double gap, double hole_diameter) const;
  // Plate rotation angle at time t.
  double plate_angle(double t) const;
};

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

struct ReleaseEvent {
  double time = 0;
  int row = 0;
  int hole = 0;
  double gid = 0;
  double mass = 0;
  Vec3 x = Vec3::Zero(), v = Vec3::Zero();
};

struct DropModel {
  double inlet_height = -0.02;   // m, z of the tube inlet
  double tube_length = 0.15;     // m
  double tube_angle = 1.0472;    // rad to the horizontal (paper beta = 60 deg)
  double tube_friction = 0.343;  // tan(18.95 deg), paper 001 section 2.3.2
  double outlet_height = 0.03;   // m above the belt
  double gravity = 9.81;
  // The three legs: free flight to the inlet (t1), the tube (t2), the free
  // fall from the outlet (t3); x at the outlet and at the landing point.
  struct Path {
    double t1 = 0, t2 = 0, t3 = 0, x_outlet = 0, x_land = 0;
  };
  Path path(const Vec3& x, const Vec3& v) const;
  // Landing time and belt-axis (x) landing point of a seed released at x, v.
  void land(const Vec3& x, const Vec3& v, double t, double& t_land, double& x_land) const;
};

class MeteringScene;

class MeteringSuction : public Fix {
 public:
  explicit MeteringSuction(MeteringScene& scene) : scene_(scene) {}
  void post_force(Simulation& sim) override;
  void end_of_step(Simulation& sim) override;

 private:
  MeteringScene& scene_;
  struct Candidate {
    std::size_t particle;
    int row;
    int hole;  // global hole index (row offset + hole)
    double gap;
    Vec3 to_hole;  // unit
  };
  std::vector<Candidate> cand_;
  struct MinLoc {
    double gap;
    int gid;
  };
  std::vector<MinLoc> local_min_loc_, global_min_loc_;
};

class MeteringScene : public Scene {
 public:
  MeteringScene(const InputNode& root, MPI_Comm comm);
  void after_step() override;
  std::map<std::string, double> metrics() const override;
  // results.h5 /metering (rank 0, after the last step): `releases` (every
  // release: time, row, hole, id, mass, x, v, measured, belt position and
  // landing time), `indices` (one line per row of holes: the metrics'
  // indices and seed mass) and `spacings` (one column per row, OC / IC).
  std::vector<SeriesTable> result_tables() const override;
  // Restart: the releases recorded so far (all ranks', gathered to rank 0;
  // collective) and the refill counters, "metering.releases" (11 values per
  // release) and "metering.refill". On load rank 0 holds them all.
  void save_state(State& state) const override;
  void load_state(const State& state) override;

  // For the fix and the tests.
  const std::vector<MeteringRow>& rows() const { return rows_; }
  // The scene-wide model (vacuum sector, NP, CA, plate angle) and the one
  // row k's holes pull with: the scene-wide one with the row's own
  // `rows[k].suction` overrides of the free parameters (range_factor,
  // leak_fraction, leak_range_factor, efficiency), if any.
  const SuctionModel& suction() const { return suction_; }
  const SuctionModel& suction(int row) const { return row_suction_[row]; }
  // suction(row).reach of the row's holes, fixed for the run (computed once:
  // the fix needs it per particle and step).
  double reach(int row) const { return row_reach_[row]; }
  const DropModel& drop() const { return drop_; }
  const TransitScatter& scatter() const { return scatter_; }
  double belt_speed() const { return belt_speed_; }
  double theoretical_spacing() const { return spacing_; }
  // World position of hole h of row k at time t (on the plate surface).
  Vec3 hole_position(int row, int hole, double t) const;
  // Nearest hole of row k to the world point x (angle only).
  int nearest_hole(int row, const Vec3& x, double t) const;
  int hole_offset(int row) const { return offsets_[row]; }
  int total_holes() const { return offsets_.back(); }
  std::vector<ReleaseEvent>& local_releases() { return local_releases_; }
  const std::vector<ReleaseEvent>& releases() const { return releases_; }
  double measure_from() const { return measure_from_; }
  // Top of the settled seed bed, estimated at a solid fraction of 0.6 (m).
  double settled_top() const { return settled_top_; }
  double park_x() const { return park_x_; }
  double park_shift() const { return park_shift_; }  // released seeds: x += shift >= park_x

  // Refill of the seed box (seed_refill.hpp), `metering.seed_box.refill`.
  bool refill_enabled() const { return refill_; }
  const RefillSites& refill_sites() const { return sites_; }
  // A seed outside the box below its top: under the floor or behind the back wall.
  bool spilled(const Vec3& x, double r) const;
  // Owned seed i of a hole group released at crossing `crossing` of row
  // `row` with the hole at hole_point: moved with the group onto its
  // release site. False (nothing moved) if the site is not free.
  bool refill_released(Particles& p, std::size_t i, int row, long long crossing,
                       const Vec3& hole_point);
  // Owned spilled seed i: onto the first free spill site of this rank's
  // share (site k with k % ranks == rank, so two ranks never fill one site
  // in the same step), at rest; parked out of the domain if none is free.
  void refill_spilled(Particles& p, std::size_t i);
  // Collective, every step before the refills: which sites have a particle
  // of any rank within 4 mm (a rank sees only its own and its ghosts; the
  // first 2-rank run put a spilled seed of rank 1 onto a site in rank 0's
  // slab, onto a seed there: 24 m/s, the speed guard stopped it).
  void refill_begin_step(const Particles& p, MPI_Comm comm);
  // This rank's counts: released seeds put back, spilled seeds put back,
  // seeds parked because their site was taken.
  long long refilled_released() const { return refilled_released_; }
  long long refilled_spilled() const { return refilled_spilled_; }
  long long refill_parked() const { return refill_parked_; }

 private:
  MPI_Comm comm_;
  int rank_ = 0;
  std::vector<MeteringRow> rows_;
  std::vector<int> offsets_;
  SuctionModel suction_;
  std::vector<SuctionModel> row_suction_;  // per row: suction_ with the row's overrides
  std::vector<double> row_reach_;          // per row: row_suction_[k].reach(hole diameter)
  DropModel drop_;
  TransitScatter scatter_;
  double belt_speed_ = 0, spacing_ = 0.045;
  long long spacings_wanted_ = 180;
  double measure_from_ = 0;
  double settled_top_ = 0;
  double park_x_ = 0, park_shift_ = 0;
  bool refill_ = false;
  RefillSites sites_;
  double box_floor_ = 0, box_back_ = 0;  // spilled: z < floor - r or y > back + r
  long long refilled_released_ = 0, refilled_spilled_ = 0, refill_parked_ = 0;
  std::vector<int> site_busy_, site_busy_local_;  // release sites, then spill sites
  int refill_rank_ = 0, refill_ranks_ = 1;
  double seed_mass_mean_ = 0;
  long long scraper_sites_removed_ = 0;
  bool gathered_ = false;
  std::unique_ptr<MeteringSuction> fix_;
  std::vector<ReleaseEvent> local_releases_;  // this rank's, not yet gathered
  std::vector<ReleaseEvent> releases_;        // rank 0, all
  void gather_releases();
  // Where each of releases_ lands on the belt (transit model), in order;
  // only the measured ones (time >= measure_from_) are computed.
  struct Landed {
    bool measured = false;
    double belt_position = 0, time = 0;  // m (u = x_land - v_belt t_land), s
  };
  std::vector<Landed> landings() const;
  // Paper 001's label of row k: OC (outer), IC (inner), else its name.
  std::string row_label(std::size_t k) const;
  // The per-row metrics (indices, seed mass, suction parameters) from the
  // releases' landings: rank 0, not collective. Returns each row's measured
  // spacings along the belt (results.h5 /metering/spacings).
  std::vector<std::vector<double>> add_row_metrics(std::map<std::string, double>& m,
                                                   const std::vector<Landed>& landed) const;
  // All ranks' local releases, flattened (kReleaseValues per event), on rank 0.
  std::vector<double> gather_local_releases() const;
};

}  // namespace seeddem
