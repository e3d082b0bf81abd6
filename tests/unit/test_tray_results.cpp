// The tray's outputs in results.h5 (/tray and /timeseries/signals), read
// back with the HDF5 C API, and `seeddem analyze`'s reader on the same
// file: Table 1, the sensor forces, kappa_1..4, kappa_m, the ground truth,
// each with its unit; the reader gets exactly the recorded raw forces and
// the pipeline redone from them gives the run's Table 1.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "h5_test_util.hpp"
#include "io/hdf5_output.hpp"
#include "scenes/tray_scene.hpp"

namespace seeddem {
namespace {

namespace fs = std::filesystem;
using test::attr_string;
using test::read_all;

// The tiny tray of tests/data/tray_tiny.yaml (shared with the MPI restart
// test): 100 x 60 mm, ~340 seeds, 0.052 s (100 Hz from 0.02 s), sensors at
// 5 kHz.
const std::string kTrayYaml = std::string(SEEDDEM_TEST_DATA_DIR) + "/tray_tiny.yaml";

std::string unit_of(hid_t group, const char* dataset) {
  const hid_t d = H5Dopen2(group, dataset, H5P_DEFAULT);
  EXPECT_GE(d, 0) << dataset;
  const std::string u = d >= 0 ? attr_string(d, "unit") : "";
  if (d >= 0) H5Dclose(d);
  return u;
}

TEST(TrayResults, Hdf5HoldsTable1SensorsAndGroundTruthWithUnitsAndAnalyzeReadsThem) {
  const fs::path dir =
      fs::temp_directory_path() / ("seeddem_tray_h5_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const InputNode root = InputNode::load(kTrayYaml, {"scene.name=tray_h5",
                                                     "tray.output_dir=" + (dir / "csv").string()});
  auto scene = build_scene(root, MPI_COMM_WORLD);
  auto* tray = dynamic_cast<TrayScene*>(scene.get());
  ASSERT_NE(tray, nullptr);
  tray->sim->setup();
  for (long long s = 0; s < tray->plan.steps; ++s) {
    tray->sim->step();
    tray->after_step();
  }
  ASSERT_TRUE(tray->finished());

  // What RunOutput writes at the last step.
  RunInfo info;
  info.scene_name = "tray_h5";
  info.scene_type = "tray";
  info.dt = tray->plan.dt;
  const std::string path = (dir / "results.h5").string();
  {
    ResultsFile rf(MPI_COMM_WORLD, path, info, 1);
    rf.write_series({tray->signal_table()});
    rf.write_results("tray", tray->result_tables());
  }
  const auto m = tray->tray_metrics();
  const auto& sig = tray->signals;

  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  // Table 1: [max, mean] (%) per channel, equal to summary.json's metrics.
  const hid_t t1 = H5Gopen2(f, "/tray/table1", H5P_DEFAULT);
  ASSERT_GE(t1, 0);
  for (const auto& [ds, key] :
       std::map<std::string, std::string>{{"dem_E_delta", "table1_dem_E_delta"},
                                          {"dem_E_phi", "table1_dem_E_phi"},
                                          {"dem_E_sigma", "table1_dem_E_sigma"},
                                          {"dem_E_sigma_m", "table1_dem_E_sigma_m"},
                                          {"with_kf_E_delta", "table1_kf_E_delta"},
                                          {"with_kf_E_phi", "table1_kf_E_phi"},
                                          {"with_kf_E_sigma", "table1_kf_E_sigma"},
                                          {"without_kf_E_delta", "table1_nokf_E_delta"},
                                          {"cycle_E_delta", "table1_cycle_E_delta"},
                                          {"cycle_E_sigma", "table1_cycle_E_sigma"},
                                          {"cycle_noisy_E_delta", "table1_cycle_noisy_E_delta"},
                                          {"cycle_noisy_E_sigma", "table1_cycle_noisy_E_sigma"}}) {
    hsize_t dims[2];
    const auto v = read_all<double>(t1, ds.c_str(), H5T_NATIVE_DOUBLE, dims);
    ASSERT_EQ(dims[0], 1u) << ds;  // one loading
    ASSERT_EQ(dims[1], 2u) << ds;  // max, mean
    EXPECT_EQ(v[0], m.at(key + "_max_pct")) << ds;
    EXPECT_EQ(v[1], m.at(key + "_mean_pct")) << ds;
    EXPECT_EQ(unit_of(t1, ds.c_str()), "%") << ds;
  }
  EXPECT_EQ(read_all<double>(t1, "kappa0", H5T_NATIVE_DOUBLE)[0], tray->kappa0());
  EXPECT_EQ(unit_of(t1, "kappa0"), "g/cm2");
  H5Gclose(t1);

  // Raw and filtered forces, kappa_1..4 and kappa_m at every sensor sample.
  const hid_t s = H5Gopen2(f, "/timeseries/signals", H5P_DEFAULT);
  ASSERT_GE(s, 0);
  for (int q = 1; q <= 4; ++q) {
    for (const std::string& n :
         {"sensor_force_raw_" + std::to_string(q) + "_N",
          "sensor_force_filtered_" + std::to_string(q) + "_N", "kappa_" + std::to_string(q)}) {
      EXPECT_EQ(read_all<double>(s, n.c_str(), H5T_NATIVE_DOUBLE), sig.at(n)) << n;
      EXPECT_EQ(unit_of(s, n.c_str()), n.back() == 'N' ? "N" : "g/cm2") << n;
    }
  }
  EXPECT_EQ(read_all<double>(s, "kappa_m", H5T_NATIVE_DOUBLE), sig.at("kappa_m"));
  EXPECT_EQ(unit_of(s, "kappa_m"), "g/cm2");
  EXPECT_EQ(unit_of(s, "time"), "s");
  EXPECT_EQ(unit_of(s, "phi"), "rad");
  EXPECT_EQ(unit_of(s, "E_delta_pct"), "%");
  H5Gclose(s);

  // Ground truth at its samples: R2, RMSE (also mm), kappa_p, the areas.
  const hid_t gt = H5Gopen2(f, "/tray/ground_truth", H5P_DEFAULT);
  ASSERT_GE(gt, 0);
  const auto kp = read_all<double>(gt, "kappa_p", H5T_NATIVE_DOUBLE);
  std::vector<double> kp_sig;
  for (double v : sig.at("gt_kappa_p"))
    if (std::isfinite(v)) kp_sig.push_back(v);
  EXPECT_EQ(kp, kp_sig);
  EXPECT_GT(kp.size(), 10u);
  hsize_t dims[2];
  const auto sma = read_all<double>(gt, "area_sma", H5T_NATIVE_DOUBLE, dims);
  EXPECT_EQ(dims[0], kp.size());
  EXPECT_EQ(dims[1], 60u);
  // Area SMA averages to the bed's kappa_0 (all seeds are inside the tray).
  double mean = 0;
  for (std::size_t k = 0; k < 60; ++k) mean += sma[(dims[0] - 1) * 60 + k] / 60;
  EXPECT_NEAR(mean, tray->kappa0(), 1e-9 * tray->kappa0());
  for (const auto& [n, u] : std::map<std::string, std::string>{{"time", "s"},
                                                               {"kappa_p", "g/cm2"},
                                                               {"r2", "-"},
                                                               {"rmse", "g/cm2"},
                                                               {"rmse_mm", "mm"},
                                                               {"area_sma", "g/cm2"}})
    EXPECT_EQ(unit_of(gt, n.c_str()), u) << n;
  H5Gclose(gt);
  const hid_t par = H5Gopen2(f, "/tray/parameters", H5P_DEFAULT);
  ASSERT_GE(par, 0);
  EXPECT_EQ(unit_of(par, "sensor_x"), "m");
  EXPECT_EQ(read_all<double>(par, "sensor_x", H5T_NATIVE_DOUBLE).size(), 4u);
  EXPECT_EQ(unit_of(par, "vibration_frequency"), "Hz");
  H5Gclose(par);
  H5Fclose(f);

  // `seeddem analyze`'s reader: the file's raw forces and parameters, and
  // the pipeline redone from them reproduces the run's Table 1 exactly.
  const TrayRecording rec = read_tray_recording(path);
  EXPECT_EQ(rec.kappa0, tray->kappa0());
  EXPECT_EQ(rec.time_s, tray->signal_time);
  for (int q = 0; q < 4; ++q)
    EXPECT_EQ(rec.force_n[q], sig.at("sensor_force_raw_" + std::to_string(q + 1) + "_N"));
  EXPECT_EQ(rec.frequency_hz, 100.0);
  EXPECT_EQ(rec.vibration_start_s, 0.02);
  EXPECT_EQ(read_tray_recording(dir.string()).kappa0, rec.kappa0);  // the folder holding it
  analysis::tray::TrayRun run;
  run.kappa0 = rec.kappa0;
  run.sample_interval_s = rec.sample_interval_s;
  run.sensor_sma = tray_sma_from_forces(rec, rec.cutoff_hz);
  analysis::tray::PredictionOptions opt;
  opt.sensors = rec.layout;
  opt.warmup_s = rec.warmup_s;
  opt.kf_time_constant_s = 0.005;
  const auto redo = analysis::tray::predict_tray(std::span(&run, 1), opt);
  EXPECT_EQ(redo.table.rows[0].dem.delta.mean_pct, m.at("table1_dem_E_delta_mean_pct"));
  EXPECT_EQ(redo.table.rows[0].with_kf.paper_way.sigma0.max_pct, m.at("table1_kf_E_sigma_max_pct"));
  const auto cyc = analysis::tray::evaluate_cycle_estimator(
      rec.time_s, rec.force_n, rec.sample_interval_s, rec.kappa0, cycle_options(rec, 0.0), opt);
  EXPECT_EQ(cyc.row.dem.delta.mean_pct, m.at("table1_cycle_E_delta_mean_pct"));
  EXPECT_EQ(cyc.row.noisy.sigma.max_pct, m.at("table1_cycle_noisy_E_sigma_max_pct"));
  // A file without /tray: a clear error naming it.
  EXPECT_THROW(
      {
        try {
          ResultsFile other(MPI_COMM_WORLD, (dir / "other.h5").string(), info, 1);
          read_tray_recording((dir / "other.h5").string());
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("other.h5"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace seeddem
