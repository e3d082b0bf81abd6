// The VTK series read back with VTK's own XML readers: the .pvtu joins
// the pieces with every requested array, walls sit at their pose, and the
// .pvd lists every snapshot with its time.
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPUnstructuredGridReader.h>
#include <vtkXMLPolyDataReader.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/clump_fill.hpp"
#include "core/rigid_body.hpp"
#include "io/vtk_output.hpp"

namespace seeddem {
namespace {

namespace fs = std::filesystem;

std::unique_ptr<Simulation> lattice(int n) {
  MaterialTable mats;
  mats.add_material({"seed", 1080, 5e6, 0.25});
  mats.set_interaction(0, 0, {0.5, 0.5, 0.0});
  SimulationConfig cfg;
  cfg.dt = 1e-5;
  cfg.domain.lo = Vec3(-0.1, -0.1, -0.1);
  cfg.domain.hi = Vec3(0.1, 0.1, 0.1);
  auto sim = std::make_unique<Simulation>(MPI_COMM_WORLD, cfg, mats);
  for (int i = 0; i < n; ++i)
    sim->particles.add_sphere(i, 0, 0.001, 1080, Vec3(0.003 * i - 0.05, 0, 0.02), Vec3(i, 0, 0));
  Wall lid;
  lid.name = "lid";
  lid.facets.push_back(make_rectangle(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 0.01, 0.02));
  lid.motion.translation = MotionLaw::Translation::linear;
  lid.motion.velocity = Vec3(0, 0, 1.0);  // m/s: the lid rises 1 mm in 100 steps
  sim->walls.push_back(lid);
  return sim;
}

TEST(VtkOutput, SeriesOpensWithVtkReadersAtEveryStep) {
  const fs::path dir = fs::temp_directory_path() / ("seeddem_vtk_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  auto sim = lattice(25);
  sim->setup();
  VtkSeries vtk(MPI_COMM_WORLD, dir.string(), {"id", "radius", "velocity", "rank", "force"},
                sim->config().domain);
  vtk.write(*sim);
  sim->run(100);
  vtk.write(*sim);

  vtkNew<vtkXMLPUnstructuredGridReader> reader;
  reader->SetFileName((dir / "vtk/particles_0000000100.pvtu").c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  ASSERT_EQ(grid->GetNumberOfPoints(), 25);
  EXPECT_EQ(grid->GetNumberOfCells(), 25);  // one vertex per particle
  vtkPointData* pd = grid->GetPointData();
  for (const char* name : {"id", "radius", "velocity", "rank", "force"})
    EXPECT_NE(pd->GetArray(name), nullptr) << name;
  EXPECT_EQ(pd->GetArray("material"), nullptr);  // not asked for
  EXPECT_EQ(pd->GetArray("velocity")->GetNumberOfComponents(), 3);
  for (vtkIdType k = 0; k < 25; ++k) {
    const auto id = static_cast<int>(pd->GetArray("id")->GetTuple1(k));
    EXPECT_DOUBLE_EQ(pd->GetArray("radius")->GetTuple1(k), 0.001);
    EXPECT_DOUBLE_EQ(pd->GetArray("velocity")->GetComponent(k, 0), id);  // no gravity, free
    double x[3];
    grid->GetPoint(k, x);
    EXPECT_NEAR(x[0], 0.003 * id - 0.05 + id * 100 * 1e-5, 1e-12);
  }

  // The lid at its pose: z = 1 m/s x 100 steps x 1e-5 s.
  vtkNew<vtkXMLPolyDataReader> walls;
  walls->SetFileName((dir / "vtk/walls_0000000100.vtp").c_str());
  walls->Update();
  vtkPolyData* w = walls->GetOutput();
  ASSERT_EQ(w->GetNumberOfCells(), 1);
  EXPECT_NE(w->GetCellData()->GetArray("wall"), nullptr);
  double bounds[6];
  w->GetBounds(bounds);
  EXPECT_NEAR(bounds[4], 1e-3, 1e-12);
  EXPECT_NEAR(bounds[1] - bounds[0], 0.02, 1e-12);

  std::ifstream pvd(dir / "series.pvd");
  std::stringstream text;
  text << pvd.rdbuf();
  EXPECT_NE(text.str().find("timestep=\"0\" part=\"0\""), std::string::npos);
  EXPECT_NE(text.str().find("file=\"vtk/particles_0000000100.pvtu\""), std::string::npos);
  EXPECT_NE(text.str().find("file=\"vtk/walls_0000000100.vtp\""), std::string::npos);
  EXPECT_EQ(vtk.entries().size(), 4u);

  // A restart at step 0 drops the later entry from the series.
  vtk.restore(vtk.entries(), 0);
  EXPECT_EQ(vtk.entries().size(), 2u);
  fs::remove_all(dir);
}

// Shaped particles: the arrays that let ParaView's Tensor Glyph draw each
// body as its ellipsoid, and the sub-spheres as block 2 of the series; the
// sphere scene above gets none of them (checked here too).
TEST(VtkOutput, ShapedParticlesCarryOrientationSemiAxesAndShapeTensor) {
  const fs::path dir =
      fs::temp_directory_path() / ("seeddem_vtk_shapes_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  MaterialTable mats;
  mats.add_material({"seed", 1080, 5e6, 0.25});
  mats.set_interaction(0, 0, {0.5, 0.5, 0.0});
  SimulationConfig cfg;
  cfg.dt = 1e-5;
  cfg.gravity = Vec3::Zero();
  cfg.domain.lo = Vec3(-0.1, -0.1, -0.1);
  cfg.domain.hi = Vec3(0.1, 0.1, 0.1);
  Simulation sim(MPI_COMM_WORLD, cfg, mats);
  const Vec3 axes(2.85e-3, 1.55e-3, 1.35e-3);
  const ClumpTemplate t = fill_ellipsoid(axes, 5);
  Shape shape;
  shape.axes = axes;
  shape.spheres = t.spheres;
  shape.bounding_radius = t.bounding_radius;
  shape.volume = ellipsoid_volume(axes);
  sim.shapes.shapes.push_back(shape);
  const double m = 1080 * shape.volume;
  std::vector<Quat> qs;
  for (int i = 0; i < 6; ++i) {
    const Quat q(Eigen::AngleAxisd(0.4 * i + 0.1, Vec3(1, 2, 3 - i).normalized()));
    qs.push_back(q);
    sim.particles.add_body(i, 0, 0, shape.bounding_radius, m,
                           ellipsoid_principal_inertia(m, axes), Vec3(0.01 * i - 0.03, 0, 0), q);
  }
  sim.setup();
  VtkSeries vtk(MPI_COMM_WORLD, dir.string(), {"id", "radius"}, sim.config().domain);
  vtk.write(sim);

  vtkNew<vtkXMLPUnstructuredGridReader> reader;
  reader->SetFileName((dir / "vtk/particles_0000000000.pvtu").c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  ASSERT_EQ(grid->GetNumberOfPoints(), 6);
  vtkPointData* pd = grid->GetPointData();
  ASSERT_NE(pd->GetArray("orientation"), nullptr);
  ASSERT_NE(pd->GetArray("semi_axes"), nullptr);
  ASSERT_NE(pd->GetArray("shape_tensor"), nullptr);
  ASSERT_NE(pd->GetArray("shape"), nullptr);
  EXPECT_EQ(pd->GetArray("orientation")->GetNumberOfComponents(), 4);
  EXPECT_EQ(pd->GetArray("shape_tensor")->GetNumberOfComponents(), 9);
  ASSERT_NE(pd->GetTensors(), nullptr);  // active: Tensor Glyph's default
  EXPECT_STREQ(pd->GetTensors()->GetName(), "shape_tensor");
  for (vtkIdType k = 0; k < 6; ++k) {
    const int id = static_cast<int>(pd->GetArray("id")->GetTuple1(k));
    const double* qv = pd->GetArray("orientation")->GetTuple4(k);
    const Quat& q = qs[id];
    EXPECT_NEAR(std::abs(qv[0] * q.w() + qv[1] * q.x() + qv[2] * q.y() + qv[3] * q.z()), 1.0,
                1e-14);  // w, x, y, z order
    for (int c = 0; c < 3; ++c)
      EXPECT_DOUBLE_EQ(pd->GetArray("semi_axes")->GetComponent(k, c), axes[c]);
    // S is symmetric with the body axes (columns of R) as eigenvectors and
    // the semi-axes as eigenvalues: S R e_c = axes[c] R e_c.
    Mat3 S;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) S(r, c) = pd->GetArray("shape_tensor")->GetComponent(k, 3 * r + c);
    EXPECT_EQ(S, S.transpose());
    const Mat3 R = q.toRotationMatrix();
    for (int c = 0; c < 3; ++c)
      EXPECT_LT((S * R.col(c) - axes[c] * R.col(c)).norm(), 1e-15) << "axis " << c;
  }

  // The sub-spheres: 5 per body, at x + R offset, with the body's id.
  vtkNew<vtkXMLPUnstructuredGridReader> spheres;
  spheres->SetFileName((dir / "vtk/spheres_0000000000.pvtu").c_str());
  spheres->Update();
  vtkUnstructuredGrid* sg = spheres->GetOutput();
  ASSERT_EQ(sg->GetNumberOfPoints(), 30);
  vtkPointData* spd = sg->GetPointData();
  for (vtkIdType k = 0; k < 30; ++k) {
    const int id = static_cast<int>(spd->GetArray("id")->GetTuple1(k));
    const int j = static_cast<int>(spd->GetArray("sphere")->GetTuple1(k));
    EXPECT_DOUBLE_EQ(spd->GetArray("radius")->GetTuple1(k), t.spheres[j].radius);
    double x[3];
    sg->GetPoint(k, x);
    const Vec3 want = Vec3(0.01 * id - 0.03, 0, 0) + qs[id].toRotationMatrix() * t.spheres[j].offset;
    EXPECT_LT((Vec3(x[0], x[1], x[2]) - want).norm(), 1e-15);
  }
  std::ifstream pvd(dir / "series.pvd");
  std::stringstream text;
  text << pvd.rdbuf();
  EXPECT_NE(text.str().find("part=\"2\" name=\"sub_spheres\" file=\"vtk/spheres_0000000000.pvtu\""),
            std::string::npos)
      << text.str();
  fs::remove_all(dir);
}

TEST(VtkOutput, SphereSceneHasNoShapeArraysNorSubSpheres) {
  const fs::path dir =
      fs::temp_directory_path() / ("seeddem_vtk_spheres_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  auto sim = lattice(5);
  sim->setup();
  VtkSeries vtk(MPI_COMM_WORLD, dir.string(), {"id", "radius"}, sim->config().domain);
  vtk.write(*sim);
  vtkNew<vtkXMLPUnstructuredGridReader> reader;
  reader->SetFileName((dir / "vtk/particles_0000000000.pvtu").c_str());
  reader->Update();
  vtkPointData* pd = reader->GetOutput()->GetPointData();
  EXPECT_EQ(pd->GetNumberOfArrays(), 2);
  for (const char* name : {"orientation", "semi_axes", "shape_tensor", "shape"})
    EXPECT_EQ(pd->GetArray(name), nullptr) << name;
  EXPECT_FALSE(fs::exists(dir / "vtk/spheres_0000000000.pvtu"));
  std::ifstream pvd(dir / "series.pvd");
  std::stringstream text;
  text << pvd.rdbuf();
  EXPECT_EQ(text.str().find("sub_spheres"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seeddem
