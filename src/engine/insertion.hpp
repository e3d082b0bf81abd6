#pragma once
// Particle insertion into a box region: on a simple cubic lattice (with a
// small jitter) or at random positions without overlap, a given count or a
// target total mass, radii fixed, drawn from a truncated normal or from a
// table of sizes and mass fractions. Fully
// reproducible from `seed`.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "core/particles.hpp"

namespace seeddem {

struct InsertionSpec {
  int material = 0;
  double density = 0;
  long long count = 0;                    // or ...
  double total_mass = 0;                  // ... (kg) when count == 0
  double radius_mean = 0;                 // m
  double radius_std = 0;                  // m (0: monodisperse)
  double radius_min = 0, radius_max = 0;  // truncation
  // A particle size distribution from a table (LIGGGHTS' discrete
  // distributions, EDEM's user-defined ones): radii with their mass
  // fractions (summing to 1). When given, radii are drawn from it with
  // number probabilities w_i / r_i^3 (normalised), and radius_mean,
  // radius_std, radius_min, radius_max hold its number mean, standard
  // deviation and extremes (for the spacing, skin and checks).
  std::vector<double> table_radius, table_mass_fraction;
  Vec3 lo, hi;  // region (centres stay r inside it)
  enum class Method { lattice, random } method = Method::lattice;
  double spacing = 0;  // lattice spacing (0: 2 r_max * 1.1)
  double jitter = 0;   // lattice jitter amplitude (m)
  Vec3 velocity = Vec3::Zero();
  std::uint64_t seed = 1;
};

struct InsertionResult {
  long long inserted = 0;
  double mass = 0;
  long long capacity = 0;  // sites available (lattice) or attempts budget
};

// Appends particles with gids from `first_gid` on. Throws std::runtime_error
// if the region cannot hold what is asked.
InsertionResult insert_particles(Particles& p, const InsertionSpec& spec, std::int64_t first_gid);

// One radius of `spec`'s size distribution (fixed, truncated normal or
// table), drawn from rng (the factories draw theirs with it too).
double draw_radius(const InsertionSpec& spec, std::mt19937_64& rng);

// Expected particle count for a mass target (for `seeddem check`).
long long estimate_count(const InsertionSpec& spec);

// Why `spec` cannot be inserted in bounded time and memory ("" if it can),
// checked before any particle is drawn (issue 23): a truncated normal whose
// [min, max] holds too little of the distribution (rejection sampling would
// not end), a lattice of more sites than a 64-bit count, random sequential
// addition asked for more than it can pack (about 38 % of the volume).
std::string insertion_refusal(const InsertionSpec& spec);

// The fraction of N(mean, std) inside [min, max] (1 for a fixed radius).
double radius_acceptance(const InsertionSpec& spec);

}  // namespace seeddem
