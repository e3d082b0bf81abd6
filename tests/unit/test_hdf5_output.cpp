// results.h5 and checkpoints read back with the HDF5 C API (not through
// our own reader), so a layout bug cannot cancel itself out.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>

#include "core/clump_fill.hpp"
#include "core/rigid_body.hpp"
#include "h5_test_util.hpp"
#include "io/hdf5_output.hpp"

namespace seeddem {
namespace {

using test::attr_string;
using test::read_all;

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) { return test::fresh_dir("seeddem_h5", name); }

// 40 particles in a 4 x 10 lattice, inserted in a shuffled gid order, so a
// writer that forgot to sort by gid fails; gid 7 missing (a lost particle).
std::unique_ptr<Simulation> small_sim() {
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
  std::vector<int> ids(41);
  std::iota(ids.begin(), ids.end(), 0);
  std::reverse(ids.begin(), ids.end());
  std::rotate(ids.begin(), ids.begin() + 13, ids.end());
  int k = 0;
  for (int id : ids) {
    if (id == 7) continue;
    sim->particles.add_sphere(id, 0, 0.001 + 1e-5 * id, 1080,
                              Vec3(-0.04 + 0.004 * (k % 10), -0.01 + 0.004 * (k / 10), 0.01),
                              Vec3(0.1 * id, -0.2 * id, 0.3));
    sim->particles.omega[k] = Vec3(id, 2.0 * id, 3.0 * id);
    ++k;
  }
  Wall floor;
  floor.name = "floor";
  floor.material = 1;
  floor.facets.push_back(make_plane(Vec3::Zero(), Vec3::UnitZ()));
  floor.regions.push_back({"sensor", Vec3(-0.01, -0.01, -0.001), Vec3(0.01, 0.01, 0.001)});
  sim->walls.push_back(floor);
  return sim;
}

RunInfo small_info(const Simulation& sim) {
  RunInfo info;
  info.scene_name = "small";
  info.scene_type = "generic";
  info.input_file = "small.yaml";
  info.input_text = "scene:\n  name: small  # verbatim, comments too\n";
  info.code_version = "9.9.9";
  info.git = "abc";
  info.ranks = 1;
  for (int m = 0; m < sim.materials().size(); ++m)
    info.materials.push_back(sim.materials().material(m));
  info.particles = 40;
  info.dt = sim.config().dt;
  return info;
}

TEST(Hdf5Output, SnapshotRowsOrderedByGidWithEveryField) {
  const fs::path dir = fresh_dir("snap");
  auto sim = small_sim();
  const RunInfo info = small_info(*sim);
  sim->setup();
  ResultsFile results(MPI_COMM_WORLD, (dir / "results.h5").string(), info, 4);
  results.write_snapshot(*sim);

  const hid_t f = H5Fopen((dir / "results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  EXPECT_EQ(attr_string(f, "input_scene"), info.input_text);
  EXPECT_EQ(attr_string(f, "code_version"), "9.9.9");
  EXPECT_NE(attr_string(f, "units").find("SI"), std::string::npos);
  const hid_t g = H5Gopen2(f, "/snapshots/step_0000000000", H5P_DEFAULT);
  ASSERT_GE(g, 0);
  const auto id = read_all<long long>(g, "id", H5T_NATIVE_LLONG);
  ASSERT_EQ(id.size(), 40u);
  EXPECT_TRUE(std::is_sorted(id.begin(), id.end()));
  EXPECT_EQ(std::count(id.begin(), id.end(), 7), 0);
  hsize_t dims[2];
  const auto v = read_all<double>(g, "velocity", H5T_NATIVE_DOUBLE, dims);
  EXPECT_EQ(dims[1], 3u);
  const auto w = read_all<double>(g, "angular_velocity", H5T_NATIVE_DOUBLE);
  const auto r = read_all<double>(g, "radius", H5T_NATIVE_DOUBLE);
  const auto rank = read_all<int>(g, "rank", H5T_NATIVE_INT);
  const auto mat = read_all<int>(g, "material", H5T_NATIVE_INT);
  const auto force = read_all<double>(g, "force", H5T_NATIVE_DOUBLE);
  for (std::size_t k = 0; k < id.size(); ++k) {
    const double g_id = static_cast<double>(id[k]);
    EXPECT_DOUBLE_EQ(v[3 * k], 0.1 * g_id);
    EXPECT_DOUBLE_EQ(v[3 * k + 1], -0.2 * g_id);
    EXPECT_DOUBLE_EQ(w[3 * k + 2], 3.0 * g_id);
    EXPECT_DOUBLE_EQ(r[k], 0.001 + 1e-5 * g_id);
    EXPECT_EQ(rank[k], 0);
    EXPECT_EQ(mat[k], 0);
    // Free particles above the floor: the force is their weight.
    EXPECT_NEAR(force[3 * k + 2], -9.81 * 1080 * 4.0 / 3.0 * M_PI * std::pow(r[k], 3), 1e-15);
  }
  // Compressed where it pays: the snapshot datasets are deflated chunks.
  const hid_t d = H5Dopen2(g, "position", H5P_DEFAULT);
  const hid_t dcpl = H5Dget_create_plist(d);
  EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
  bool deflate = false;
  for (int k = 0; k < H5Pget_nfilters(dcpl); ++k) {
    unsigned flags = 0, cd[4];
    size_t ncd = 4;
    deflate |= H5Pget_filter2(dcpl, k, &flags, &ncd, cd, 0, nullptr, nullptr) == H5Z_FILTER_DEFLATE;
  }
  EXPECT_TRUE(deflate);
  H5Pclose(dcpl);
  H5Dclose(d);
  H5Gclose(g);
  H5Fclose(f);
  fs::remove_all(dir);
}

TEST(Hdf5Output, TimeSeriesAppendsRowsAndKeepsColumnOrder) {
  const fs::path dir = fresh_dir("series");
  auto sim = small_sim();
  ResultsFile results(MPI_COMM_WORLD, (dir / "results.h5").string(), small_info(*sim), 1);
  SeriesTable t{"thermo",
                {{"time", "s", 1, {0.0, 0.1}}, {"wall_force", "N", 3, {1, 2, 3, 4, 5, 6}}}};
  results.write_series({t});
  t.columns[0].values.push_back(0.2);
  for (double x : {7.0, 8.0, 9.0}) t.columns[1].values.push_back(x);
  results.write_series({t});

  const hid_t f = H5Fopen((dir / "results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t g = H5Gopen2(f, "/timeseries/thermo", H5P_DEFAULT);
  EXPECT_EQ(attr_string(g, "columns"), "time\nwall_force\n");
  EXPECT_EQ(read_all<double>(g, "time", H5T_NATIVE_DOUBLE), (std::vector<double>{0, 0.1, 0.2}));
  hsize_t dims[2];
  const auto wf = read_all<double>(g, "wall_force", H5T_NATIVE_DOUBLE, dims);
  EXPECT_EQ(dims[0], 3u);
  EXPECT_EQ(dims[1], 3u);
  EXPECT_EQ(wf, (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  const hid_t d = H5Dopen2(g, "wall_force", H5P_DEFAULT);
  EXPECT_EQ(attr_string(d, "unit"), "N");
  H5Dclose(d);
  H5Gclose(g);
  H5Fclose(f);
  fs::remove_all(dir);
}

TEST(Hdf5Output, CheckpointRoundTripsEveryFieldExactly) {
  const fs::path dir = fresh_dir("ckpt");
  auto a = small_sim();
  const RunInfo info = small_info(*a);
  a->setup();
  a->run(20);
  RunState state;
  state.series = {{"thermo", {{"time", "s", 1, {0.0, 1e-4}}}}};
  state.scene_state["scene.settled_height"] = {0.0123};
  state.output_state["vtk.entries"] = {0, 0.0, 20, 2e-4};
  const std::string path = (dir / "checkpoint_0000000020.h5").string();
  write_checkpoint(MPI_COMM_WORLD, path, *a, info, state);
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  const CheckpointHeader h = read_checkpoint_header(MPI_COMM_WORLD, path);
  EXPECT_EQ(h.layout, kCheckpointLayout);
  EXPECT_EQ(h.step, 20);
  EXPECT_EQ(h.time, a->time());
  EXPECT_EQ(h.particles, 40);
  EXPECT_EQ(checkpoint_incompatibility(h, info), "");

  auto b = small_sim();
  const RunState back = read_checkpoint(MPI_COMM_WORLD, path, *b);
  EXPECT_EQ(back.scene_state.at("scene.settled_height"), std::vector<double>{0.0123});
  EXPECT_EQ(back.output_state.at("vtk.entries"), (std::vector<double>{0, 0.0, 20, 2e-4}));
  ASSERT_EQ(back.series.size(), 1u);
  EXPECT_EQ(back.series[0].columns[0].values, (std::vector<double>{0.0, 1e-4}));
  ASSERT_EQ(b->particles.n_local, a->particles.n_local);
  for (std::size_t k = 0; k < a->particles.n_local; ++k) {
    const Particles &p = a->particles, &q = b->particles;  // one rank: same row order
    EXPECT_EQ(p.gid[k], q.gid[k]);
    EXPECT_EQ(p.mass[k], q.mass[k]);
    EXPECT_EQ(p.inv_inertia[k], q.inv_inertia[k]);
    EXPECT_EQ(p.x[k], q.x[k]);
    EXPECT_EQ(p.v[k], q.v[k]);
    EXPECT_EQ(p.omega[k], q.omega[k]);
    EXPECT_EQ(p.f[k], q.f[k]);
    EXPECT_EQ(p.torque[k], q.torque[k]);
  }
  b->setup();
  EXPECT_EQ(b->step_count(), 20);
  EXPECT_EQ(b->time(), a->time());
  fs::remove_all(dir);
}

TEST(Hdf5Output, IncompatibleCheckpointNamesEveryDifference) {
  auto sim = small_sim();
  RunInfo info = small_info(*sim);
  CheckpointHeader h;
  h.layout = kCheckpointLayout;
  h.scene_type = "generic";
  h.inserted = 40;
  h.dt = info.dt;
  h.materials = info.materials;
  EXPECT_EQ(checkpoint_incompatibility(h, info), "");
  info.particles = 41;
  info.materials[1].density = 2700;
  const std::string why = checkpoint_incompatibility(h, info);
  EXPECT_NE(why.find("40 particles inserted in the checkpoint's run, 41 by the input"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find("density 2810 vs 2700"), std::string::npos) << why;
  h.layout = kCheckpointLayout + 1;
  EXPECT_NE(checkpoint_incompatibility(h, info).find("layout"), std::string::npos);
}

TEST(Hdf5Output, RestartResolvesNewestCompleteCheckpointOrTheStepAsked) {
  const fs::path dir = fresh_dir("resolve");
  fs::create_directories(dir / "checkpoints");
  for (const char* n :
       {"checkpoint_0000000100.h5", "checkpoint_0000000200.h5", "checkpoint_0000000300.h5.tmp"})
    std::ofstream(dir / "checkpoints" / n) << "x";
  std::ofstream(dir / "results.h5") << "x";
  const std::string c = (dir / "checkpoints").string();
  EXPECT_EQ(resolve_restart(dir.string()), c + "/checkpoint_0000000200.h5");
  EXPECT_EQ(resolve_restart((dir / "results.h5").string()), c + "/checkpoint_0000000200.h5");
  EXPECT_EQ(resolve_restart((dir / "results.h5").string() + ":100"),
            c + "/checkpoint_0000000100.h5");
  EXPECT_EQ(resolve_restart(c + "/checkpoint_0000000100.h5"), c + "/checkpoint_0000000100.h5");
  EXPECT_THROW(resolve_restart((dir / "results.h5").string() + ":300"), OutputError);
  // results.h5 may be missing when its folder has checkpoints; another
  // missing file is an error (issue 23: it was replaced by the newest).
  fs::remove(dir / "results.h5");
  EXPECT_EQ(resolve_restart((dir / "results.h5").string()), c + "/checkpoint_0000000200.h5");
  EXPECT_THROW(resolve_restart((dir / "gone.h5").string()), OutputError);
  EXPECT_THROW(resolve_restart((dir / "checkpoints" / "nothing.h5").string()), OutputError);
  fs::remove_all(dir);
}

// Shaped particles: orientation, angular momentum and shape index in every
// snapshot (rows in gid order like the rest), the shape table once in
// /shapes; the checkpoint round-trips the body state exactly. A sphere
// scene's file has none of it.
TEST(Hdf5Output, ShapedSnapshotAndCheckpointCarryTheBodyState) {
  const fs::path dir = fresh_dir("shapes");
  MaterialTable mats;
  mats.add_material({"seed", 1080, 5e6, 0.25});
  mats.set_interaction(0, 0, {0.5, 0.5, 0.0});
  SimulationConfig cfg;
  cfg.dt = 1e-5;
  cfg.domain.lo = Vec3(-0.05, -0.05, -0.05);
  cfg.domain.hi = Vec3(0.05, 0.05, 0.05);
  auto make = [&] {
    auto sim = std::make_unique<Simulation>(MPI_COMM_WORLD, cfg, mats);
    const Vec3 axes(2.85e-3, 1.55e-3, 1.35e-3);
    const ClumpTemplate t = fill_ellipsoid(axes, 5);
    Shape shape;
    shape.name = "rice";
    shape.axes = axes;
    shape.spheres = t.spheres;
    shape.bounding_radius = t.bounding_radius;
    shape.volume = ellipsoid_volume(axes);
    sim->shapes.shapes.push_back(shape);
    return sim;
  };
  auto sim = make();
  const Shape& shape = sim->shapes.shapes[0];
  const double m = 1080 * shape.volume;
  for (int id : {4, 1, 3, 0, 2}) {  // shuffled gids
    const Quat q(Eigen::AngleAxisd(0.3 * id + 0.2, Vec3(1, id, 2).normalized()));
    const std::size_t i = sim->particles.add_body(id, 0, 0, shape.bounding_radius, m,
                                                  ellipsoid_principal_inertia(m, shape.axes),
                                                  Vec3(0.008 * id - 0.02, 0, 0), q);
    sim->particles.angmom[i] = Vec3(1e-9 * id, 2e-9, -3e-9 * id);
  }
  RunInfo info = small_info(*sim);
  info.materials = {mats.material(0)};
  info.particles = 5;
  info.shapes = sim->shapes;
  sim->setup();
  sim->run(30);  // free flight under gravity, tumbling
  ResultsFile results(MPI_COMM_WORLD, (dir / "results.h5").string(), info, 1);
  results.write_snapshot(*sim);

  std::map<std::int64_t, std::size_t> slot;
  for (std::size_t i = 0; i < sim->particles.n_local; ++i) slot[sim->particles.gid[i]] = i;
  const hid_t f = H5Fopen((dir / "results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t g = H5Gopen2(f, "/snapshots/step_0000000030", H5P_DEFAULT);
  ASSERT_GE(g, 0);
  const auto id = read_all<long long>(g, "id", H5T_NATIVE_LLONG);
  hsize_t dims[2];
  const auto q = read_all<double>(g, "orientation", H5T_NATIVE_DOUBLE, dims);
  EXPECT_EQ(dims[0], 5u);
  EXPECT_EQ(dims[1], 4u);
  const auto L = read_all<double>(g, "angular_momentum", H5T_NATIVE_DOUBLE, dims);
  EXPECT_EQ(dims[1], 3u);
  const auto sh = read_all<int>(g, "shape", H5T_NATIVE_INT);
  ASSERT_EQ(id.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    const std::size_t i = slot.at(id[k]);
    const Quat& qi = sim->particles.q[i];
    EXPECT_EQ(q[4 * k], qi.w());
    EXPECT_EQ(q[4 * k + 1], qi.x());
    EXPECT_EQ(q[4 * k + 2], qi.y());
    EXPECT_EQ(q[4 * k + 3], qi.z());
    for (int c = 0; c < 3; ++c) EXPECT_EQ(L[3 * k + c], sim->particles.angmom[i][c]);
    EXPECT_EQ(sh[k], 0);
  }
  H5Gclose(g);
  const hid_t s = H5Gopen2(f, "/shapes", H5P_DEFAULT);
  ASSERT_GE(s, 0);
  EXPECT_EQ(attr_string(s, "names"), "rice\n");
  EXPECT_EQ(attr_string(s, "kinds"), "multisphere\n");
  EXPECT_EQ(read_all<long long>(s, "sphere_start", H5T_NATIVE_LLONG),
            (std::vector<long long>{0, 5}));
  const auto axes = read_all<double>(s, "semi_axes", H5T_NATIVE_DOUBLE, dims);
  EXPECT_EQ(dims[0], 1u);
  EXPECT_EQ(axes, (std::vector<double>{2.85e-3, 1.55e-3, 1.35e-3}));
  const auto offs = read_all<double>(s, "sphere_offset", H5T_NATIVE_DOUBLE, dims);
  EXPECT_EQ(dims[0], 5u);
  const auto rad = read_all<double>(s, "sphere_radius", H5T_NATIVE_DOUBLE);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(rad[k], shape.spheres[k].radius);
    EXPECT_EQ(offs[3 * k], shape.spheres[k].offset[0]);
  }
  EXPECT_EQ(read_all<double>(s, "bounding_radius", H5T_NATIVE_DOUBLE)[0], shape.bounding_radius);
  H5Gclose(s);
  H5Fclose(f);

  // Checkpoint: every body field back bit for bit.
  const std::string path = (dir / "checkpoint_0000000030.h5").string();
  write_checkpoint(MPI_COMM_WORLD, path, *sim, info, RunState{});
  const CheckpointHeader h = read_checkpoint_header(MPI_COMM_WORLD, path);
  EXPECT_EQ(checkpoint_incompatibility(h, info), "");
  auto b = make();
  read_checkpoint(MPI_COMM_WORLD, path, *b);
  const Particles &pa = sim->particles, &pb = b->particles;
  ASSERT_TRUE(pb.shaped);
  ASSERT_EQ(pb.n_local, pa.n_local);
  for (std::size_t k = 0; k < pa.n_local; ++k) {
    EXPECT_EQ(pb.gid[k], pa.gid[k]);
    EXPECT_EQ(pb.shape[k], pa.shape[k]);
    EXPECT_EQ(pb.q[k].coeffs(), pa.q[k].coeffs());
    EXPECT_EQ(pb.angmom[k], pa.angmom[k]);
    EXPECT_EQ(pb.inv_inertia_body[k], pa.inv_inertia_body[k]);
    EXPECT_EQ(pb.torque[k], pa.torque[k]);
  }
  // One more step each: the same numbers.
  b->setup();
  sim->step();
  b->step();
  for (std::size_t k = 0; k < pa.n_local; ++k) {
    EXPECT_EQ(pb.x[k], pa.x[k]);
    EXPECT_EQ(pb.q[k].coeffs(), pa.q[k].coeffs());
    EXPECT_EQ(pb.omega[k], pa.omega[k]);
  }
  fs::remove_all(dir);
}

TEST(Hdf5Output, SphereSceneWritesNoShapeData) {
  const fs::path dir = fresh_dir("spheres_only");
  auto sim = small_sim();
  const RunInfo info = small_info(*sim);
  sim->setup();
  ResultsFile results(MPI_COMM_WORLD, (dir / "results.h5").string(), info, 1);
  results.write_snapshot(*sim);
  write_checkpoint(MPI_COMM_WORLD, (dir / "ck.h5").string(), *sim, info, RunState{});
  auto names = [](hid_t loc) {
    std::vector<std::string> out;
    H5Literate(
        loc, H5_INDEX_NAME, H5_ITER_INC, nullptr,
        [](hid_t, const char* n, const H5L_info_t*, void* d) -> herr_t {
          static_cast<std::vector<std::string>*>(d)->push_back(n);
          return 0;
        },
        &out);
    return out;
  };
  const hid_t f = H5Fopen((dir / "results.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_EQ(names(f), (std::vector<std::string>{"snapshots", "timeseries"}));
  const hid_t g = H5Gopen2(f, "/snapshots/step_0000000000", H5P_DEFAULT);
  EXPECT_EQ(names(g), (std::vector<std::string>{"angular_velocity", "force", "id", "material",
                                                "position", "radius", "rank", "velocity"}));
  H5Gclose(g);
  H5Fclose(f);
  const hid_t c = H5Fopen((dir / "ck.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_EQ(H5Lexists(c, "shapes", H5P_DEFAULT), 0);
  const hid_t p = H5Gopen2(c, "particles", H5P_DEFAULT);
  EXPECT_EQ(names(p).size(),
            11u);  // gid material radius mass inv_mass inv_inertia x v omega f torque
  H5Gclose(p);
  H5Fclose(c);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seeddem
