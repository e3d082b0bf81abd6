// Insertion: counts and mass targets honoured, no overlaps from the random
// method, radii inside the truncation, reproducible from the seed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "engine/insertion.hpp"

namespace seeddem {
namespace {

InsertionSpec base_spec() {
  InsertionSpec s;
  s.material = 0;
  s.density = 1080;
  s.radius_mean = 0.001;
  s.lo = Vec3(0, 0, 0);
  s.hi = Vec3(0.03, 0.03, 0.03);
  s.seed = 99;
  return s;
}

TEST(Insertion, LatticeCountAndSpacing) {
  InsertionSpec s = base_spec();
  s.count = 500;
  s.spacing = 0.0025;
  Particles p;
  const auto r = insert_particles(p, s, 10);
  EXPECT_EQ(r.inserted, 500);
  EXPECT_EQ(p.n_local, 500u);
  EXPECT_EQ(p.gid.front(), 10);
  EXPECT_EQ(p.gid.back(), 509);
  double dmin = 1e9;
  for (std::size_t i = 0; i < p.n_local; ++i)
    for (std::size_t j = i + 1; j < p.n_local; ++j) dmin = std::min(dmin, (p.x[i] - p.x[j]).norm());
  EXPECT_NEAR(dmin, 0.0025, 1e-12);
}

TEST(Insertion, RandomWithoutOverlapReachesMassTarget) {
  InsertionSpec s = base_spec();
  s.method = InsertionSpec::Method::random;
  s.radius_std = 0.0001;
  s.radius_min = 0.0008;
  s.radius_max = 0.0012;
  s.total_mass = 0.005;  // kg: about 1100 spheres, packing fraction ~0.19
  Particles p;
  const auto r = insert_particles(p, s, 0);
  EXPECT_GE(r.mass, 0.005);
  double mass = 0;
  for (std::size_t i = 0; i < p.n_local; ++i) {
    mass += p.mass[i];
    EXPECT_GE(p.radius[i], 0.0008);
    EXPECT_LE(p.radius[i], 0.0012);
    for (int d = 0; d < 3; ++d) {
      EXPECT_GE(p.x[i][d] - p.radius[i], -1e-15);
      EXPECT_LE(p.x[i][d] + p.radius[i], 0.03 + 1e-15);
    }
    for (std::size_t j = i + 1; j < p.n_local; ++j)
      ASSERT_GE((p.x[i] - p.x[j]).norm(), p.radius[i] + p.radius[j]) << i << " " << j;
  }
  EXPECT_NEAR(mass, r.mass, 1e-12);
  // One particle past the target at most.
  EXPECT_LT(r.mass - p.mass.back(), 0.005);
}

TEST(Insertion, ReproducibleFromSeedAndDifferentOtherwise) {
  InsertionSpec s = base_spec();
  s.method = InsertionSpec::Method::random;
  s.count = 200;
  Particles a, b, c;
  insert_particles(a, s, 0);
  insert_particles(b, s, 0);
  s.seed = 100;
  insert_particles(c, s, 0);
  for (std::size_t i = 0; i < 200; ++i) EXPECT_EQ(a.x[i], b.x[i]);
  EXPECT_NE(a.x[0], c.x[0]);
}

TEST(Insertion, RefusesWhatDoesNotFit) {
  InsertionSpec s = base_spec();
  s.count = 100000;
  Particles p;
  EXPECT_THROW(insert_particles(p, s, 0), std::runtime_error);
}

// A size distribution from a table (radii with mass fractions, as LIGGGHTS'
// discrete distributions): the inserted mass splits by the table's
// fractions (5000 particles: within 0.03 of each fraction, about 3 standard
// deviations of the largest size's count), and the mass target's count
// estimate is the table's mean particle mass.
TEST(Insertion, SizeTableGivesItsMassFractions) {
  InsertionSpec s = base_spec();
  s.hi = Vec3(0.12, 0.12, 0.12);
  s.table_radius = {0.001, 0.0015, 0.002};
  s.table_mass_fraction = {0.2, 0.5, 0.3};
  s.radius_mean = 0.0013;  // as the scene parser sets them: number moments, extremes
  s.radius_std = 0.0003;
  s.radius_min = 0.001;
  s.radius_max = 0.002;
  // Mean particle mass: rho 4/3 pi / sum(w_i / r_i^3).
  double inv = 0;
  for (int i = 0; i < 3; ++i) inv += s.table_mass_fraction[i] / std::pow(s.table_radius[i], 3);
  const double m_mean = 1080 * 4.0 / 3.0 * std::numbers::pi / inv;
  s.total_mass = 5000 * m_mean;
  Particles p;
  const auto r = insert_particles(p, s, 0);
  EXPECT_GE(r.mass, s.total_mass);
  EXPECT_NEAR(static_cast<double>(r.inserted), 5000.0, 5000.0 * 0.05);
  EXPECT_NEAR(static_cast<double>(estimate_count(s)), 5000.0, 1.0);
  double mass[3] = {0, 0, 0};
  for (std::size_t i = 0; i < p.n_local; ++i) {
    int k = -1;
    for (int j = 0; j < 3; ++j)
      if (p.radius[i] == s.table_radius[j]) k = j;
    ASSERT_GE(k, 0) << "radius " << p.radius[i] << " is not in the table";
    mass[k] += p.mass[i];
  }
  for (int j = 0; j < 3; ++j) {
    std::printf("[measured] size %.4f m: mass fraction %.4f (table %.2f)\n", s.table_radius[j],
                mass[j] / r.mass, s.table_mass_fraction[j]);
    EXPECT_NEAR(mass[j] / r.mass, s.table_mass_fraction[j], 0.03);
  }
}

}  // namespace
}  // namespace seeddem
