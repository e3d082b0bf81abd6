// The checkpoint validator (io/checkpoint_validation.hpp): a checkpoint
// written by write_checkpoint passes; each edit made through the HDF5 C API
// (as a damaged or hand-edited file would have it) is refused with
// CheckpointInvalid naming the dataset or attribute. The restart's own
// comparison of the scene identity (io/restart_identity.hpp) and the
// --restart argument rules are checked here too.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <mpi.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "h5_test_util.hpp"
#include "io/checkpoint_validation.hpp"
#include "io/hdf5_output.hpp"
#include "io/restart_identity.hpp"

namespace seeddem {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) { return test::fresh_dir("seeddem_ckval", name); }

// 12 spheres resting on a floor (contacts: wall springs) and on each other.
std::unique_ptr<Simulation> resting_sim() {
  MaterialTable mats;
  mats.add_material({"seed", 1080, 5e6, 0.25});
  mats.add_material({"al", 2810, 7.17e10, 0.33});
  mats.set_interaction(0, 0, {0.48, 0.42, 0.0});
  mats.set_interaction(0, 1, {0.32, 0.48, 0.0});
  SimulationConfig cfg;
  cfg.dt = 1e-5;
  cfg.domain.lo = Vec3(-0.05, -0.05, -0.01);
  cfg.domain.hi = Vec3(0.05, 0.05, 0.1);
  auto sim = std::make_unique<Simulation>(MPI_COMM_WORLD, cfg, mats);
  for (int k = 0; k < 12; ++k)
    sim->particles.add_sphere(k, 0, 0.001, 1080,
                              Vec3(-0.006 + 0.00195 * (k % 6), 0.0, 0.00099 + 0.0019 * (k / 6)),
                              Vec3(0.01, 0, 0));
  Wall floor;
  floor.name = "floor";
  floor.material = 1;
  floor.facets.push_back(make_plane(Vec3::Zero(), Vec3::UnitZ()));
  sim->walls.push_back(floor);
  return sim;
}

RunInfo info_of(const Simulation& sim) {
  RunInfo info;
  info.scene_name = "rest";
  info.scene_type = "generic";
  info.code_version = "test";
  info.ranks = 1;
  for (int m = 0; m < sim.materials().size(); ++m)
    info.materials.push_back(sim.materials().material(m));
  info.particles = 12;
  info.dt = sim.config().dt;
  info.wall_names = {"floor"};
  info.gravity = sim.config().gravity;
  info.domain_lo = sim.config().domain.lo;
  info.domain_hi = sim.config().domain.hi;
  return info;
}

class Validation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fresh_dir("suite");
    auto sim = resting_sim();
    sim->setup();
    sim->run(3);  // the overlaps push the spheres apart within ~30 steps
    RunState state;
    state.series = {{"thermo",
                     {{"time", "s", 1, {0.0, 1e-4}},
                      {"kinetic_energy", "J", 1, {0.0, 0.0}},
                      {"contacts", "-", 1, {0.0, 1.0}},
                      {"max_overlap_ratio", "-", 1, {0.0, 0.0}},
                      {"mean_height", "m", 1, {0.0, 0.0}},
                      {"wall_force", "N", 3, {0, 0, 0, 0, 0, 0}}}}};
    state.output_state["ledger"] = sim->ledger_state();
    good_ = (dir_ / "checkpoint_good.h5").string();
    write_checkpoint(MPI_COMM_WORLD, good_, *sim, info_of(*sim), state);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // A copy of the good checkpoint edited by `edit` (the open file).
  std::string edited(const std::string& name, const std::function<void(hid_t)>& edit) {
    const std::string path = (dir_ / ("checkpoint_" + name + ".h5")).string();
    fs::copy_file(good_, path, fs::copy_options::overwrite_existing);
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(f, 0);
    edit(f);
    H5Fclose(f);
    return path;
  }
  // The message of the refusal ("" if the file passed).
  static std::string refusal(const std::string& path) {
    try {
      validate_checkpoint_file(path);
    } catch (const CheckpointInvalid& e) {
      return e.what();
    }
    return "";
  }

  static fs::path dir_;
  static std::string good_;
};
fs::path Validation::dir_;
std::string Validation::good_;

// Replaces dataset `name` with `rows` x `width` values (1-D when width 0).
template <class T>
void put(hid_t f, const char* name, const std::vector<T>& v, hsize_t rows, hsize_t width) {
  H5Ldelete(f, name, H5P_DEFAULT);
  const hsize_t dims[2] = {rows, width};
  const hid_t s = H5Screate_simple(width == 0 ? 1 : 2, dims, nullptr);
  const hid_t type = std::is_integral_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
  const hid_t d = H5Dcreate2(f, name, type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0) << name;
  if (!v.empty()) H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(s);
}
template <class T>
std::vector<T> get(hid_t f, const char* name, hsize_t* dims) {
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  dims[0] = 0, dims[1] = 0;
  const int rank = H5Sget_simple_extent_ndims(s);
  H5Sget_simple_extent_dims(s, dims, nullptr);
  std::vector<T> v(dims[0] * (rank == 2 ? dims[1] : 1));
  if (!v.empty())
    H5Dread(d, std::is_integral_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
            H5P_DEFAULT, v.data());
  if (rank == 1) dims[1] = 0;
  H5Sclose(s);
  H5Dclose(d);
  return v;
}
void set_ll(hid_t f, const char* name, long long v) {
  H5Adelete(f, name);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, H5T_NATIVE_LLONG, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_LLONG, &v);
  H5Aclose(a);
  H5Sclose(s);
}
void set_double(hid_t f, const char* name, double v) {
  H5Adelete(f, name);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Sclose(s);
}

#define EXPECT_REFUSED(path, text)                                                \
  do {                                                                            \
    const std::string why_ = refusal(path);                                       \
    EXPECT_NE(why_.find(text), std::string::npos) << "message: '" << why_ << "'"; \
    EXPECT_NE(why_.find(path), std::string::npos) << why_;                        \
  } while (0)

TEST_F(Validation, TheWrittenCheckpointPassesAndHasSprings) {
  EXPECT_EQ(refusal(good_), "");
  const hid_t f = H5Fopen(good_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hsize_t dims[2];
  get<std::int64_t>(f, "/history/wall/keys", dims);
  EXPECT_GT(dims[0], 1u);  // the truncation cases below need rows
  get<std::int64_t>(f, "/history/pair/keys", dims);
  EXPECT_GT(dims[0], 1u);
  H5Fclose(f);
}

TEST_F(Validation, HistoryDatasetsOfOneGroupHaveOneLength) {
  EXPECT_REFUSED(edited("xi_short",
                        [](hid_t f) {
                          hsize_t d[2];
                          auto xi = get<double>(f, "/history/pair/xi", d);
                          xi.resize(3 * (d[0] - 1));
                          put(f, "/history/pair/xi", xi, d[0] - 1, 3);
                        }),
                 "/history/pair/xi: has ");
  EXPECT_REFUSED(edited("wall_xi_long",
                        [](hid_t f) {
                          hsize_t d[2];
                          auto xi = get<double>(f, "/history/wall/xi", d);
                          xi.resize(3 * (d[0] + 5));
                          put(f, "/history/wall/xi", xi, d[0] + 5, 3);
                        }),
                 "/history/wall/xi: has ");
}

TEST_F(Validation, ShapesOfPerParticleDatasets) {
  EXPECT_REFUSED(
      edited("x_1d", [](hid_t f) { put(f, "/particles/x", std::vector<double>(12, 0.0), 12, 0); }),
      "/particles/x: has shape (12,), expected (12, 3)");
  EXPECT_REFUSED(
      edited("v_width4",
             [](hid_t f) { put(f, "/particles/v", std::vector<double>(48, 0.0), 12, 4); }),
      "/particles/v: has shape (12, 4), expected (12, 3)");
  EXPECT_REFUSED(
      edited("mass_short",
             [](hid_t f) { put(f, "/particles/mass", std::vector<double>(11, 1e-6), 11, 0); }),
      "/particles/mass: has 11 rows, expected 12");
  EXPECT_REFUSED(
      edited("no_radius", [](hid_t f) { H5Ldelete(f, "/particles/radius", H5P_DEFAULT); }),
      "/particles/radius: missing dataset");
  EXPECT_REFUSED(
      edited("gid_float",
             [](hid_t f) { put(f, "/particles/gid", std::vector<double>(12, 1.0), 12, 0); }),
      "/particles/gid: is not integer");
}

TEST_F(Validation, IndicesAndIds) {
  auto edit_ints = [&](const char* name, const char* ds, std::size_t row, std::int64_t value) {
    return edited(name, [=](hid_t f) {
      hsize_t d[2];
      auto v = get<std::int64_t>(f, ds, d);
      if (row < v.size()) v[row] = value;
      put(f, ds, v, d[0], d[1]);
    });
  };
  EXPECT_REFUSED(edit_ints("material99", "/particles/material", 3, 99),
                 "/particles/material: row 3 is material 99 of 2");
  EXPECT_REFUSED(edit_ints("material_neg", "/particles/material", 0, -1),
                 "/particles/material: row 0 is material -1");
  EXPECT_REFUSED(edit_ints("gid_neg", "/particles/gid", 4, -2), "/particles/gid: row 4 is -2");
  EXPECT_REFUSED(edit_ints("gid_big", "/particles/gid", 4, 12), "/particles/gid: row 4 is 12");
  const std::string dup = edited("gid_dup", [](hid_t f) {
    hsize_t d[2];
    auto v = get<std::int64_t>(f, "/particles/gid", d);
    v[5] = v[6];
    put(f, "/particles/gid", v, d[0], d[1]);
  });
  EXPECT_REFUSED(dup, "appears more than once");
  EXPECT_REFUSED(edit_ints("pair_key", "/history/pair/keys", 1, 1000), "/history/pair/keys: row 0");
  EXPECT_REFUSED(edit_ints("wall_key", "/history/wall/keys", 1, std::int64_t{7} << 32),
                 "/history/wall/keys: row 0");
}

TEST_F(Validation, Attributes) {
  EXPECT_REFUSED(edited("step_neg", [](hid_t f) { set_ll(f, "step", -1); }),
                 "/ attribute step: -1 is negative");
  EXPECT_REFUSED(edited("step_far", [](hid_t f) { set_ll(f, "step", 500); }), "/ attribute time");
  EXPECT_REFUSED(edited("step_double", [](hid_t f) { set_double(f, "step", 3.0); }),
                 "/ attribute step: is not an integer");
  EXPECT_REFUSED(edited("particles_big", [](hid_t f) { set_ll(f, "particles", 1000000000000); }),
                 "/ attribute particles");
  EXPECT_REFUSED(edited("particles_11", [](hid_t f) { set_ll(f, "particles", 11); }),
                 "/particles/gid: has 12 rows, expected 11");
  EXPECT_REFUSED(
      edited("dt_nan",
             [](hid_t f) { set_double(f, "dt", std::numeric_limits<double>::quiet_NaN()); }),
      "/ attribute dt");
  EXPECT_REFUSED(edited("no_time", [](hid_t f) { H5Adelete(f, "time"); }),
                 "/ attribute time: missing");
  EXPECT_REFUSED(edited("layout", [](hid_t f) { set_ll(f, "checkpoint_layout", 7); }),
                 "checkpoint layout 7");
}

TEST_F(Validation, FiniteValues) {
  EXPECT_REFUSED(edited("x_nan",
                        [](hid_t f) {
                          hsize_t d[2];
                          auto x = get<double>(f, "/particles/x", d);
                          x[3 * 2 + 1] = std::nan("");
                          put(f, "/particles/x", x, d[0], d[1]);
                        }),
                 "/particles/x: row 2 column 1 is nan");
  EXPECT_REFUSED(edited("x_far",
                        [](hid_t f) {
                          hsize_t d[2];
                          auto x = get<double>(f, "/particles/x", d);
                          x[0] = 1e200;
                          put(f, "/particles/x", x, d[0], d[1]);
                        }),
                 "/particles/x: row 0 is far outside the domain");
  EXPECT_REFUSED(edited("radius_zero",
                        [](hid_t f) {
                          hsize_t d[2];
                          auto r = get<double>(f, "/particles/radius", d);
                          r[1] = 0;
                          put(f, "/particles/radius", r, d[0], d[1]);
                        }),
                 "/particles/radius: row 1 is 0 (not positive)");
  EXPECT_REFUSED(edited("ledger_nan",
                        [](hid_t f) {
                          put(f, "/state/output/ledger", std::vector<double>(9, std::nan("")), 9,
                              0);
                        }),
                 "/state/output/ledger");
}

TEST_F(Validation, NotACheckpoint) {
  const std::string text = (dir_ / "notes.txt").string();
  std::ofstream(text) << "hello";
  EXPECT_REFUSED(text, "not an HDF5 file");
  EXPECT_REFUSED((dir_ / "missing.h5").string(), "not a file");
  const std::string empty = (dir_ / "empty.h5").string();
  H5Fclose(H5Fcreate(empty.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  EXPECT_REFUSED(empty, "not a SeedDEM checkpoint");
}

TEST_F(Validation, CollectiveVerdictOnEveryRank) {
  EXPECT_NO_THROW(validate_checkpoint(MPI_COMM_WORLD, good_));
  const std::string bad = edited("coll", [](hid_t f) { set_ll(f, "step", -3); });
  EXPECT_THROW(validate_checkpoint(MPI_COMM_WORLD, bad), CheckpointInvalid);
}

TEST_F(Validation, HeaderRecordsTheSceneIdentity) {
  const CheckpointHeader h = read_checkpoint_header(MPI_COMM_WORLD, good_);
  EXPECT_TRUE(h.has_gravity);
  EXPECT_TRUE(h.has_domain);
  EXPECT_EQ(h.gravity, Vec3(0, 0, -9.81));
  EXPECT_EQ(h.domain_lo, Vec3(-0.05, -0.05, -0.01));
  EXPECT_EQ(h.wall_names, std::vector<std::string>{"floor"});
  auto sim = resting_sim();
  RunInfo info = info_of(*sim);
  RestartComparison c = compare_with_checkpoint(h, info);
  EXPECT_TRUE(c.refused.empty());
  EXPECT_TRUE(c.changed.empty());
  info.gravity = Vec3(0, 0, -1);
  info.scene_name = "other";
  info.overrides = {"interactions.0.friction=0.3", "simulation.duration=2"};
  c = compare_with_checkpoint(h, info);
  ASSERT_EQ(c.changed.size(), 3u);
  EXPECT_NE(c.changed[0].find("--set interactions.0.friction: not given"), std::string::npos)
      << c.changed[0];
  EXPECT_NE(c.changed[1].find("scene name 'rest' in the checkpoint, 'other'"), std::string::npos);
  EXPECT_NE(c.changed[2].find("gravity (0, 0, -9.81)"), std::string::npos) << c.changed[2];
  info.wall_names = {"floor", "lid"};
  info.particles = 13;
  c = compare_with_checkpoint(h, info);
  EXPECT_EQ(c.refused.size(), 2u);
}

TEST(RestartRules, WhatMayChangeOnARestart) {
  EXPECT_TRUE(restart_may_change("simulation.duration"));
  EXPECT_TRUE(restart_may_change("guards.overlap_stop"));
  EXPECT_TRUE(restart_may_change("output.checkpoint.interval"));
  EXPECT_TRUE(restart_may_change("tray.output_dir"));
  EXPECT_FALSE(restart_may_change("simulation.gravity"));
  EXPECT_FALSE(restart_may_change("outputs"));
  EXPECT_FALSE(restart_may_change("materials.0.density"));
  EXPECT_TRUE(
      override_differences({"a.b=1", "simulation.duration=1"}, {"a.b=1", "simulation.duration=5"})
          .empty());
  const auto d = override_differences({"a.b=1"}, {"a.b=2", "c=3"});
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0], "--set a.b: '1' in the checkpoint's run, '2' in this command");
  EXPECT_EQ(d[1], "--set c: not given in the checkpoint's run, '3' in this command");
}

TEST(RestartRules, RestartArgumentsAreCheckedNotGuessed) {
  const fs::path dir = fresh_dir("args");
  fs::create_directories(dir / "checkpoints");
  for (const char* n : {"checkpoint_0000000100.h5", "checkpoint_0000000200.h5",
                        "checkpoint_99999999999999999999999.h5"})
    std::ofstream(dir / "checkpoints" / n) << "x";
  std::ofstream(dir / "mine.h5") << "x";
  const std::string c = (dir / "checkpoints").string();
  // A file the user names is used as given (validation judges it).
  EXPECT_EQ(resolve_restart((dir / "mine.h5").string()), (dir / "mine.h5").string());
  // A folder, its checkpoints/ folder or results.h5 (even missing): the newest.
  EXPECT_EQ(resolve_restart(dir.string()), c + "/checkpoint_0000000200.h5");
  EXPECT_EQ(resolve_restart(c), c + "/checkpoint_0000000200.h5");
  EXPECT_EQ(resolve_restart((dir / "results.h5").string() + ":100"),
            c + "/checkpoint_0000000100.h5");
  EXPECT_THROW(resolve_restart((dir / "gone.h5").string()), OutputError);
  for (const char* bad : {":99999999999999999999", ":-3", ":abc", ":", ":1e3"})
    EXPECT_THROW(resolve_restart(dir.string() + bad), OutputError) << bad;
  EXPECT_THROW(resolve_restart((dir / "mine.h5").string() + ":100"), OutputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seeddem
