// A factory (insertion.N.rate) on 2 and 3 ranks inserts the same particles
// (gids, sites) as on one rank: each rank checks the candidate sites
// against the particles it owns and one reduction merges the verdicts, so
// the decomposition cannot change what goes in. A bed that piles up on a
// floor across the slab boundaries, spheres and ellipsoids. And the
// contact output of that bed, once per contact over the ranks.
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "io/input_tree.hpp"
#include "mpi_test_util.hpp"
#include "scenes/scene.hpp"

namespace seeddem {
namespace {

std::string factory_scene(const std::string& kind) {
  return R"(
scene: {name: factory_mpi}
simulation:
  duration: 0.2
  domain: {min: [-0.03, -0.03, -0.005], max: [0.03, 0.03, 0.1]}
  seed: 11
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: steel, density: 7800, youngs_modulus: 2.0e11, poisson: 0.3}
interactions:
  - {materials: [seed, seed], friction: 0.5, restitution: 0.4}
  - {materials: [seed, steel], friction: 0.4, restitution: 0.5}
walls:
  - {name: box, material: steel, type: box, min: [-0.025, -0.025, 0.0], max: [0.025, 0.025, 0.1]}
insertion:
  - material: seed
    )" + kind +
         R"(
    region: {min: [-0.022, -0.022, 0.05], max: [0.022, 0.022, 0.09]}
    rate: {count_per_s: 3000, start: 0.01, end: 0.15}
)";
}

// Runs the scene on comm to t_end; every owned particle's position by gid.
std::map<std::int64_t, std::array<double, 3>> run(const std::string& file, MPI_Comm comm,
                                                  double t_end, long long* inserted) {
  auto scene = build_scene(InputNode::load(file, {}), comm);
  Simulation& sim = *scene->sim;
  sim.setup();
  while (sim.time() < t_end) sim.step();
  *inserted = sim.inserted_during_run();
  return test::gather_owned<3>(sim, comm, [&](std::size_t i, std::array<double, 3>& v) {
    for (int d = 0; d < 3; ++d) v[d] = sim.particles.x[i][d];
  });
}

void expect_same_as_one_rank(const std::string& kind, const std::string& tag) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const auto path = std::filesystem::temp_directory_path() /
                    ("seeddem_factory_mpi_" + tag + "_" + std::to_string(size) + ".yaml");
  if (rank == 0) std::ofstream(path) << factory_scene(kind);
  MPI_Barrier(MPI_COMM_WORLD);
  long long n_many = 0, n_one = 0;
  // At 0.1 s the batches (from 0.01 s) are still falling: the positions
  // are the same to round-off, and so is every batch's taken-site check.
  // (Once they collide, summation order makes the bed diverge: 5e-6 m by
  // 0.2 s, and a later batch may then find other sites free.)
  const auto many = run(path.string(), MPI_COMM_WORLD, 0.1, &n_many);
  const auto one = run(path.string(), MPI_COMM_SELF, 0.1, &n_one);
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) std::filesystem::remove(path);
  EXPECT_EQ(n_many, n_one);
  EXPECT_GT(n_one, 200);
  ASSERT_EQ(many.size(), one.size()) << "a particle was lost or duplicated";
  double worst = 0;
  for (const auto& [gid, x] : one) {
    const auto it = many.find(gid);
    ASSERT_NE(it, many.end()) << "gid " << gid << " missing on " << size << " ranks";
    for (int d = 0; d < 3; ++d) worst = std::max(worst, std::abs(it->second[d] - x[d]));
  }
  EXPECT_LT(worst, 1e-8) << size << " ranks against one, " << kind;
}

TEST(FactoryDecomposition, SpheresGoInAsOnOneRank) {
  expect_same_as_one_rank("radius: 1.5e-3", "sphere");
}

TEST(FactoryDecomposition, EllipsoidsGoInAsOnOneRank) {
  expect_same_as_one_rank("shape: {type: ellipsoid, semi_axes: [1.425e-3, 0.775e-3, 0.675e-3]}",
                          "ellipsoid");
}

// Contact output on several ranks: each touching pair once over all ranks
// (an owned-ghost pair is listed on both: the owner of its lower id writes
// it), the same pairs and normal forces as on one rank. A lattice packed
// 0.1 mm tighter than a diameter, without gravity: 903 contacts from the
// start, across the slab boundaries; compared at setup and 20 steps on.
std::string packed_scene() {
  return R"(
scene: {name: contacts_mpi}
simulation:
  duration: 0.01
  gravity: [0, 0, 0]
  domain: {min: [-0.03, -0.03, -0.03], max: [0.03, 0.03, 0.03]}
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
interactions:
  - {materials: [seed, seed], friction: 0.5, restitution: 0.4}
insertion:
  - {material: seed, count: 512, radius: 1.5e-3, spacing: 2.9e-3, max_overlap: 0.1,
     region: {min: [-0.0132, -0.0132, -0.0132], max: [0.0132, 0.0132, 0.0132]}}
)";
}

std::map<std::pair<std::int64_t, std::int64_t>, double> all_contacts(const Simulation& sim,
                                                                     MPI_Comm comm) {
  Simulation::ContactTable c;
  EXPECT_TRUE(sim.owned_contacts(c));
  std::vector<double> mine;
  for (std::size_t k = 0; k < c.size(); ++k)
    mine.insert(mine.end(), {double(c.id[2 * k]), double(c.id[2 * k + 1]), c.normal_force[k]});
  const std::vector<double> all = test::allgather(mine, comm);
  const int tot = static_cast<int>(all.size());
  std::map<std::pair<std::int64_t, std::int64_t>, double> out;
  for (int k = 0; k + 2 < tot; k += 3) {
    const auto key = std::make_pair(std::int64_t(all[k]), std::int64_t(all[k + 1]));
    EXPECT_EQ(out.count(key), 0u) << "contact " << key.first << "-" << key.second << " twice";
    EXPECT_LT(key.first, key.second);
    out[key] = all[k + 2];
  }
  return out;
}

void expect_same_contacts(const std::map<std::pair<std::int64_t, std::int64_t>, double>& many,
                          const std::map<std::pair<std::int64_t, std::int64_t>, double>& one,
                          const char* when) {
  EXPECT_GT(one.size(), 800u) << when;
  ASSERT_EQ(many.size(), one.size()) << when;
  double worst = 0;
  for (const auto& [key, f] : one) {
    const auto it = many.find(key);
    ASSERT_NE(it, many.end()) << "contact " << key.first << "-" << key.second << " missing, "
                              << when;
    worst = std::max(worst, std::abs(it->second - f) / std::abs(f));
  }
  EXPECT_LT(worst, 1e-9) << "normal forces against one rank, " << when;
}

TEST(FactoryDecomposition, ContactsAreWrittenOnceOverRanks) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const auto path = std::filesystem::temp_directory_path() /
                    ("seeddem_contacts_mpi_" + std::to_string(size) + ".yaml");
  if (rank == 0) std::ofstream(path) << packed_scene();
  MPI_Barrier(MPI_COMM_WORLD);
  auto many = build_scene(InputNode::load(path.string(), {}), MPI_COMM_WORLD);
  auto one = build_scene(InputNode::load(path.string(), {}), MPI_COMM_SELF);
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) std::filesystem::remove(path);
  for (Simulation* s : {many->sim.get(), one->sim.get()}) {
    s->set_record_contacts(true);
    s->setup();
  }
  expect_same_contacts(all_contacts(*many->sim, MPI_COMM_WORLD),
                       all_contacts(*one->sim, MPI_COMM_SELF), "at setup");
  for (Simulation* s : {many->sim.get(), one->sim.get()}) {
    s->set_record_contacts(false);
    for (int k = 0; k < 19; ++k) s->step();
    s->set_record_contacts(true);
    s->step();
  }
  expect_same_contacts(all_contacts(*many->sim, MPI_COMM_WORLD),
                       all_contacts(*one->sim, MPI_COMM_SELF), "20 steps on");
}

}  // namespace
}  // namespace seeddem
