#pragma once
// The DEM step loop: velocity-Verlet translation and rotation, Hertz-Mindlin
// pair and wall contacts through Verlet lists with a skin, walls with
// prescribed motion and per-region force sums, on one or many ranks.
//
// Step (LAMMPS order):
//   v += dt/2 F/m, w += dt/2 T/I;  x += dt v;  t += dt;  walls to pose(t)
//   if max displacement > skin/2 (any rank): exchange, borders, rebuild lists
//   else forward ghosts
//   forces (gravity, pairs, walls);  v += dt/2 F/m, w += dt/2 T/I
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "contact/ellipsoid_contact.hpp"
#include "contact/hertz_mindlin.hpp"
#include "core/material.hpp"
#include "core/particles.hpp"
#include "core/shape.hpp"
#include "engine/step_profile.hpp"
#include "engine/fix.hpp"
#include "geometry/wall.hpp"
#include "neighbor/neighbor_list.hpp"
#include "parallel/decomposition.hpp"

namespace seeddem {

struct SimulationConfig {
  double dt = 1e-6;
  Vec3 gravity{0, 0, -9.81};
  double skin = 1e-3;  // m
  DomainBox domain;
  RollingModel rolling = RollingModel::none;
  bool tangential_history = true;
  // Sort owned particles by cell every this many rebuilds (0: never).
  int sort_interval = 10;
  // Load balance (simulation.balance): threshold on max/mean owned
  // particles, and every how many rebuilds it is looked at.
  double balance_threshold = 1.05;
  int balance_interval = 1;
  // Domain decomposition (simulation.decomposition): "slab" or "rcb".
  std::string decomposition = "slab";
  // Overlap the per-step ghost forward with the owned-owned pair forces
  // (non-blocking halo; sphere scenes on several ranks). Bitwise the same
  // trajectory as without.
  bool overlap_halo = false;
};

// A wall contact candidate (particle near a facet) with its spring.
struct WallCandidate {
  int particle;
  int wall;
  int facet;
  Vec3 xi = Vec3::Zero();
  Vec3 roll = Vec3::Zero();  // rolling spring (elastic-plastic model only)
  char touching = 0;
};

// The run's energy ledger (J, summed over ranks), since setup():
//   kinetic + potential + elastic + dissipated + removed
//     = initial + wall_work + fix_work + spring_work + error.
// dissipated integrates the contacts' damping, sliding and rolling-friction
// power; spring_work the energy the tangential springs gained from their
// stiffness changing with the overlap (the incremental Mindlin spring is
// not a potential; ContactResult::spring_power); wall_work the power of moving walls on the
// particles; fix_work that of scene forces (suction); removed the energy of particles that left the
// domain. `potential` is continuous: a particle wrapped across a periodic face along gravity jumps
// by m g L in -m g.x without any work, and that jump is taken out (`wrapped`, the sum of the
// jumps). `error` is then the numerical error of the run (time integration, and the contact model's
// departure from a potential), and `relative_error` = |error| / the energy turned over.
struct EnergyBalance {
  double kinetic = 0, potential = 0, elastic = 0, dissipated = 0, wall_work = 0, fix_work = 0,
         spring_work = 0, removed = 0, initial = 0, error = 0, relative_error = 0;
  double inserted = 0;          // kinetic + potential energy the factories brought in
  double potential_change = 0;  // potential - its value at setup
  double wrapped = 0;           // potential jumps of periodic wraps, taken out of `potential`
};

// A non-finite position, velocity or orientation, found on some rank. The
// decision is collective (folded into the per-step rebuild reduction), so
// every rank throws it at the same step and the run can stop cleanly (no
// abort, the last checkpoint and results.h5 intact); `here` marks the rank
// that holds the particle, whose message names it.
class NonFiniteState : public std::runtime_error {
 public:
  NonFiniteState(const std::string& what, bool here) : std::runtime_error(what), here_(here) {}
  bool here() const { return here_; }

 private:
  bool here_;
};

struct StepCounters {
  long long rebuilds = 0;
  long long lost_particles = 0;    // left the domain box
  long long contacts_started = 0;  // pair contacts that began (this rank)
  // True ellipsoids: pairs inside their bounding spheres proved apart by
  // the last normal, contact searches run (the other such pairs), their
  // Newton steps, and the searches that hit the iteration
  // limit (the best normal found is used; warned once, summary.json).
  long long ellipsoid_listed_pairs = 0;  // listed pairs with an ellipsoid, summed over steps
  long long ellipsoid_certificates = 0;  // pairs proved apart by the last normal alone
  long long ellipsoid_certificates_skipped =
      0;  // of them, by its earlier proof and the motion bound
  long long ellipsoid_searches = 0;
  long long ellipsoid_newton_steps = 0;
  long long ellipsoid_search_failures = 0;
};

class Simulation {
 public:
  Simulation(MPI_Comm comm, SimulationConfig cfg, MaterialTable materials);

  Particles particles;  // owned + ghosts (rigid bodies: the bodies)
  std::vector<Wall> walls;
  // Non-spherical shapes (Particles::shape indexes it); set on every rank
  // alike before setup(). Empty: a sphere scene, which pays nothing for it.
  ShapeTable shapes;
  // Extra per-step code of the scene (not owned; the scene keeps them alive).
  std::vector<Fix*> fixes;

  const SimulationConfig& config() const { return cfg_; }
  const MaterialTable& materials() const { return materials_; }
  Decomposition& decomposition() { return *decomp_; }
  double time() const { return time_; }
  long long step_count() const { return step_; }
  const StepCounters& counters() const { return counters_; }
  // Listed pairs on this rank, and those between owned particles (the rest
  // have a ghost and are computed on both ranks).
  std::size_t pair_count() const { return pairs_.size(); }
  std::size_t interior_pair_count() const { return pairs_.n_interior; }
  // Time per phase of step() on this rank (off unless enabled).
  StepProfile& step_profile() { return profile_; }
  const StepProfile& step_profile() const { return profile_; }
  // Tests: evaluate every ellipsoid certificate (no motion-bounded skip);
  // the results must be the same bits either way.
  void set_ellipsoid_certificate_skip(bool on) { ell_skip_ = on; }
  // True when setup() enabled the overlapped halo (cfg overlap_halo on a
  // sphere scene on several ranks).
  bool overlapping_halo() const { return overlap_halo_; }

  // Builds the decomposition, distributes particles, lists and first forces.
  // Call once after particles and walls are in place (on any rank: particles
  // may be given on rank 0 only or anywhere; they are migrated to owners).
  void setup();
  void step();
  void run(long long nsteps);

  // Global observables (collective: call on all ranks).
  long long global_count() const;
  double global_mass() const;
  double kinetic_energy() const;  // translational + rotational
  // Elastic energy stored in the normal Hertz springs, sum of
  // (8/15) E* sqrt(R*) delta^(5/2) over pair and wall contacts.
  double elastic_energy() const;
  // Gravitational potential energy -m g . x.
  double potential_energy() const;
  EnergyBalance energy_balance() const;
  // The ledger's running state (collective: summed over ranks), for a
  // checkpoint; continue_ledger() before setup() carries it into a restarted
  // run, whose summary then covers the whole run and not the last segment.
  std::vector<double> ledger_state() const;
  void continue_ledger(const std::vector<double>& state);
  double max_overlap_ratio() const;  // largest overlap / smaller radius
  long long contact_count() const;   // pair contacts
  // Force and torque (about the wall's reference point) on each wall and
  // on each named region, summed over ranks (all ranks get the sums).
  std::vector<Vec3> wall_forces() const;
  std::vector<Vec3> region_forces(int wall) const;
  // The particles' torque on each wall about its reference point
  // (pose.ref: a rotating wall's centre), rolling-resistance torques
  // included, and the power each wall delivers to the particles (the
  // drive power of a moving wall), of the last step; summed over ranks.
  std::vector<Vec3> wall_torques() const;
  std::vector<double> wall_powers() const;
  // Local (this rank's) accumulators, for code that reduces itself.
  const std::vector<Vec3>& local_wall_forces() const { return wall_force_; }
  const std::vector<Vec3>& local_region_forces(int wall) const { return region_force_[wall]; }

  // Checkpoint support. The contact springs of this rank's touching
  // contacts, keyed by global ids (pairs: low gid, high gid; walls: gid,
  // (wall << 32 | facet)). Before setup(), restore_state() seeds the
  // history, time and step of a run continued from a checkpoint; setup()
  // then keeps the particles' forces and torques as given (the
  // checkpoint's) instead of re-evaluating them.
  void export_history(HistoryStore& pair, HistoryStore& wall) const;
  // `lost` particles had left the domain before the checkpoint (this
  // rank's share of the run's lost_particles).
  void restore_state(double time, long long step, HistoryStore pair, HistoryStore wall,
                     long long lost = 0);

  // Staged runs (e.g. settle soft, then ramp the stiffness): new materials
  // (same names and order) and a new time step take effect at the next step.
  void set_materials(MaterialTable materials);
  void set_dt(double dt) { cfg_.dt = dt; }

  // The machine (rank 0) may drive a wall's pose directly each step.
  void set_wall_pose(int wall, const Pose& pose);

  // Contact output (output.contacts, LIGGGHTS' compute pair/gran/local):
  // with recording on, the force loop keeps each pair's force of the step
  // (the run turns it on for the snapshot steps only).
  void set_record_contacts(bool on) { record_contacts_ = on; }
  struct ContactTable {
    std::vector<std::int64_t> id;      // 2 per contact: the two particles (bodies), lower id first
    std::vector<double> points;        // 6 per contact: the two centres (m)
    std::vector<double> force;         // 3 per contact: on the first by the second (N)
    std::vector<double> normal_force;  // its component along the contact normal (N, > 0: repulsion)
    std::vector<double> overlap;       // m
    std::size_t size() const { return overlap.size(); }
  };
  // The touching particle pairs whose first (lower-id) particle this rank
  // owns, each contact once over all ranks, with the forces of the current
  // step. False (and `out` empty) when the step was not recorded.
  bool owned_contacts(ContactTable& out) const;

  // Particles a fix will insert during the run (factories): the largest
  // bounding radius and the largest radius the contacts see, so that setup()
  // sizes the ghost layer and the cells for them too.
  void reserve_insertion_radius(double bounding, double contact);
  // Called by an inserting fix (Fix::insert) on every rank: `count`
  // particles inserted in all (the same on every rank), `energy` their
  // kinetic + potential energy on this rank (the ledger sums over ranks).
  void note_inserted(long long count, double energy);
  long long inserted_during_run() const { return inserted_count_; }
  void set_inserted_during_run(long long n) { inserted_count_ = n; }

 private:
  SimulationConfig cfg_;
  MaterialTable materials_;
  std::unique_ptr<Decomposition> decomp_;
  double time_ = 0.0;
  long long step_ = 0;
  StepCounters counters_;
  // Energy ledger of this rank: running integrals (trapezoid over steps) of
  // the last force evaluation's powers.
  double dissipated_ = 0, wall_work_ = 0, fix_work_ = 0, spring_work_ = 0, removed_energy_ = 0;
  double wrap_energy_ = 0;  // -m g.shift summed over periodic wraps (this rank)
  ContactPower contact_power_;
  double wall_power_ = 0, fix_power_ = 0;
  double ledger_initial_ = 0, ledger_ke0_ = 0, ledger_pe0_ = 0;
  bool record_contacts_ = false;
  long long recorded_step_ = -1;  // the step whose pair forces pair_force_ holds
  std::vector<Vec3> pair_force_;  // per listed pair: force on first by second (recording only)
  double inserted_energy_ = 0;    // kinetic + potential of inserted particles (this rank)
  long long inserted_count_ = 0;  // inserted by fixes since the start (global)
  double insert_bounding_radius_ = 0, insert_contact_radius_ = 0;
  bool ledger_continued_ = false;  // continue_ledger() was called: setup() keeps it
  std::vector<Vec3> f_before_fix_;
  void integrate_ledger(double weight);
  bool rotation_ = true;
  bool overlap_halo_ = false;        // cfg_.overlap_halo where it applies
  StepProfile profile_;
  bool halo_pending_ = false;        // forward_begin() done, forward_end() not yet
  double max_radius_ = 0.0;          // largest bounding radius (ghost width)
  double max_contact_radius_ = 0.0;  // largest sphere the contacts see

  // Rigid bodies. Multi-sphere clumps are contacted through a derived
  // "contact view": one sphere entry per sub-sphere of every owned and ghost
  // body (spheres: one entry), rebuilt at each list rebuild and refreshed
  // from the bodies every step. Lists, springs (keyed by sub-sphere ids),
  // walls and sensors all work on it unchanged; its forces are summed back
  // into body forces and torques. Sphere scenes contact `particles` itself.
  bool shaped_ = false;
  bool multisphere_ = false;
  // True ellipsoids: contact-view entries with shape >= 0 are ellipsoid
  // bodies, contacted by contact/ellipsoid_contact.hpp (with the last
  // normal of each listed pair as the Newton warm start).
  bool ellipsoids_ = false;
  std::vector<Vec3> pair_warm_;
  // Per contact-view entry, this step's frame (R, M): computed once
  // per step before the pair loop, reused by every pair and wall contact.
  std::vector<EllipsoidFrame> ell_frame_;
  std::vector<Sym3> ell_msym_;  // the frames' M, compact: the certificate reads only it
  std::vector<int> rot_idx_;    // the step's turning bodies (scratch of the rotation batches)
  // Scratch of the ellipsoid pair loop's passes: the pairs with force work
  // (k: a search, -(k + 1): a sphere pair) and the searches' results.
  std::vector<long long> work_k_;
  std::vector<EllipsoidContact> work_out_;
  // Motion-bounded certificates. ell_motion_[i] bounds how far any surface
  // point of entry i has moved since the last list rebuild (translation
  // plus the chord 2 r_max sin(theta / 2) of its rotation, from the pose at
  // the rebuild, ell_xref_ / ell_qref_). A pair proved apart by its last
  // normal with gap s stays apart while the two bodies' surfaces have moved
  // by less than s; pair_clear_[k] = s / 2 - motion_a - motion_b at the
  // proof, so the certificate is skipped while motion_a + motion_b is below
  // it (the skip implies the certificate would pass: results are bitwise
  // those of evaluating it; reset at every rebuild, not checkpointed).
  std::vector<Vec3> ell_xref_;
  std::vector<Quat> ell_qref_;
  std::vector<double> ell_motion_;
  std::vector<double> pair_clear_;
  bool ell_skip_ = true;
  // The touching ellipsoid pairs' overlap and R* at the last force
  // evaluation, valid while no body has moved and the list is the same
  // (cleared by the drift and by rebuilds): the diagnostics read them
  // instead of searching again.
  std::vector<double> ell_overlap_, ell_reff_;
  bool ell_cache_valid_ = false;
  Particles sub_;
  std::vector<int> sub_body_;     // body (local index) of each entry
  std::vector<Vec3> sub_offset_;  // body-frame offset of each entry
  std::vector<Vec3> sub_arm_;     // world offset from the body centre
  Particles& contact_view() { return multisphere_ ? sub_ : particles; }
  const Particles& contact_view() const { return multisphere_ ? sub_ : particles; }
  void build_contact_view();
  void update_contact_view(std::size_t begin, std::size_t end);
  void sum_contact_forces();

  NeighborList pairs_;
  HistoryStore pair_history_, wall_history_;
  HistoryStore restored_pair_history_, restored_wall_history_;
  bool restored_ = false;
  CellGrid grid_, sort_grid_;
  std::vector<WallCandidate> wall_candidates_;
  std::vector<Vec3> x_at_build_;
  std::vector<Pose> wall_pose_at_build_;
  std::vector<Vec3> wall_force_, wall_torque_;
  std::vector<double> wall_power_each_;
  std::vector<std::vector<Vec3>> region_force_;
  std::vector<int> region_offset_;
  // Scratch for the mesh edge filter (kept to avoid allocation per step).
  struct WallHit {
    std::size_t cand;
    Vec3 point_body;  // on the facet (body frame)
    Feature feature;
    double overlap;
    // Ellipsoids only: contact normal (body frame, wall -> particle), the
    // contact point (body frame) and Hertz R*.
    Vec3 normal_body = Vec3::Zero();
    Vec3 contact_body = Vec3::Zero();
    double r_eff = 0.0;
  };
  std::vector<WallHit> hits_;
  std::vector<char> translating_;  // per wall: pose.R == I and no spin (this step)

  // True ellipsoids (simulation_ellipsoid.cpp).
  bool is_ellipsoid(const Particles& cp, int i) const { return ellipsoids_ && cp.shape[i] >= 0; }
  Ellipsoid entry_ellipsoid(const Particles& cp, int i) const;
  void update_ellipsoid_frames();
  void count_search(const EllipsoidContact& c, std::int64_t gid_a, std::int64_t gid_b);
  void pair_forces_ellipsoids();
  // Contact of ellipsoid entry i (world frame `e`: the step's cached frame
  // in the force loop, a fresh one in diagnostics) with facet f of `wall`.
  bool ellipsoid_facet_hit(const EllipsoidFrame& e, const Particles& cp, int i, const Wall& wall,
                           const Facet& f, WallHit& hit) const;
  // Overlap and R* of a listed pair / wall candidate, any shape (diagnostics).
  double pair_overlap(const Particles& cp, std::size_t k, double* r_eff) const;

  void update_walls();
  bool needs_rebuild(double max_disp2);
  void rebuild();
  void build_wall_candidates();
  void compute_forces();
  void pair_forces();
  void wall_forces_compute();
  void remove_lost_particles();
  void sort_particles();
  // Overlap of a wall candidate's particle with its facet (diagnostics).
  double wall_overlap(const WallCandidate& c) const;
  std::string non_finite_message(std::size_t i) const;
};

}  // namespace seeddem
