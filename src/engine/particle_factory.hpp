#pragma once
// Insertion over time (issue 25): factories, as LIGGGHTS' fix
// insert/rate/region and insert/stream and EDEM's dynamic factories. A
// factory inserts particles at a count or mass rate from a start to an end
// time, in batches every `interval`, into a box region or into the layer
// downstream of a flat face (a parallelogram, which need not be a wall).
//
// A batch goes in at a neighbour-list rebuild (the engine forces one when
// a batch is due, Fix::insertion_due), when every rank holds only its owned
// particles: from a generator seeded by (seed, factory, batch) it draws the
// batch's sizes and 8 candidate sites for each, every rank checks the sites
// against the particles it owns, one reduction gives the sites that are
// taken, and each particle in turn takes its first site that is free and
// apart from the ones already taken (so a crowded source does not favour
// the small sizes). The
// accepted set is therefore the same on any rank count and after a restart
// (the factory's state is its batch counter and totals, in the checkpoint's
// scene state). Rank 0 appends them; the migration of the same rebuild
// sends them to their owners. What a batch could not place (a full region)
// is carried to the next batch and, at the end, reported as missed.
//
// Not checked: a site's clearance to walls (put the source where no wall
// is, as with LIGGGHTS' regions).
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/shape.hpp"
#include "engine/fix.hpp"
#include "engine/insertion.hpp"

namespace seeddem {

struct FactorySpec {
  std::string name;  // its input path, e.g. "insertion.1" (messages)
  // What is inserted: material, density, radius distribution, velocity,
  // seed (InsertionSpec's fields; count / total_mass: the total, 0: none).
  InsertionSpec kind;
  int shape = -1;  // index in the ShapeTable, -1: spheres
  bool random_orientation = true;
  double body_mass = 0;              // shaped bodies
  Vec3 body_inertia = Vec3::Zero();  // principal
  double bounding_radius = 0;        // shaped bodies
  enum class Source { box, face } source = Source::box;
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // box: centres stay r inside it
  // face: origin + s a + t b (s, t in [0, 1]); particles go into the layer
  // from r to r + depth downstream of it (the side `velocity` points to).
  Vec3 origin = Vec3::Zero(), edge_a = Vec3::Zero(), edge_b = Vec3::Zero();
  double count_rate = 0;                                 // particles / s, or ...
  double mass_rate = 0;                                  // ... kg / s
  double start = 0;                                      // s
  double end = std::numeric_limits<double>::infinity();  // s
  double interval = 0;                                   // s between batches

  // The face's unit normal, towards the velocity.
  Vec3 face_normal() const;
  // Thickness of the face's layer: what the particles travel in one
  // interval, at least one diameter.
  double face_depth() const;
  double max_radius() const;
  // Upper bound of the particles this factory can insert (gids, memory).
  long long capacity() const;
  // Time of the last batch (end, or the total's time at the rate).
  double last_time() const;
};

class ParticleFactories : public Fix {
 public:
  // gid_base: the first global id the factories hand out (above every
  // particle the scene inserts before the run).
  ParticleFactories(std::vector<FactorySpec> specs, std::int64_t gid_base);

  bool insertion_due(const Simulation& sim) const override;
  void insert(Simulation& sim) override;

  const std::vector<FactorySpec>& specs() const { return specs_; }
  long long capacity() const;  // sum of the factories' capacities
  std::int64_t gid_base() const { return gid_base_; }

  struct Totals {
    long long batches = 0;
    long long inserted = 0;
    double mass = 0;
    long long missed = 0;  // asked for by the rate but found no free site
  };
  const Totals& totals(std::size_t k) const { return totals_[k]; }

  // Checkpoint: "factory.N" -> {batches, inserted, mass, missed}; "factory.next_gid".
  void save_state(std::map<std::string, std::vector<double>>& state) const;
  void load_state(const std::map<std::string, std::vector<double>>& state);
  // summary.json: factory_N_inserted, factory_N_mass_kg, factory_N_missed.
  void add_metrics(std::map<std::string, double>& m) const;

 private:
  std::vector<FactorySpec> specs_;
  std::vector<Totals> totals_;
  std::int64_t gid_base_ = 0, next_gid_ = 0;
  // Scratch, kept between batches.
  struct Candidate {
    Vec3 x;
    double r;
  };
  std::vector<Candidate> pool_;
  std::vector<double> radii_;
  std::vector<int> taken_, taken_all_;

  double batch_time(std::size_t k, long long b) const;
  bool due(std::size_t k, double t) const;
  void insert_batch(Simulation& sim, std::size_t k);
};

}  // namespace seeddem
