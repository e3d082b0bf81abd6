// Tests of the tray seed-mass prediction pipeline (paper 000 sections 3-5) in
// src/analysis/tray_prediction, on synthetic sensor data with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "analysis/tray_prediction.hpp"

namespace {

using namespace seeddem::analysis;
using namespace seeddem::analysis::tray;

TEST(TrayPrediction, SensorLayoutMatchesPaper) {
  // Paper 000 Figure 2: centres 120 mm (X) and 95 mm (Y) in from each corner
  // of the 700 x 420 mm tray -> (+-230, +-115) mm; 60 x 60 mm areas.
  const auto s = paper_sensor_layout();
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(std::abs(s.x_m[i]), 0.230, 1e-15);
    EXPECT_NEAR(std::abs(s.y_m[i]), 0.115, 1e-15);
    EXPECT_NEAR(0.350 - std::abs(s.x_m[i]), 0.120, 1e-15);
    EXPECT_NEAR(0.210 - std::abs(s.y_m[i]), 0.095, 1e-15);
    // Inside the tray with the whole 60 mm square.
    EXPECT_LT(std::abs(s.x_m[i]) + 0.030, 0.350);
    EXPECT_LT(std::abs(s.y_m[i]) + 0.030, 0.210);
  }
  EXPECT_DOUBLE_EQ(s.area_cm2, 36.0);
  // One sensor per quadrant (symmetric about both axes).
  EXPECT_DOUBLE_EQ(s.x_m[0] + s.x_m[1] + s.x_m[2] + s.x_m[3], 0.0);
  EXPECT_DOUBLE_EQ(s.y_m[0] + s.y_m[1] + s.y_m[2] + s.y_m[3], 0.0);
  EXPECT_DOUBLE_EQ(
      s.x_m[0] * s.y_m[0] + s.x_m[1] * s.y_m[1] + s.x_m[2] * s.y_m[2] + s.x_m[3] * s.y_m[3], 0.0);
}

TEST(TrayPrediction, AreaCentresCoverTheTray) {
  // 10 x 6 areas of 70 x 70 mm = 49 cm2; 60 x 49 = 2940 cm2 = tray area.
  EXPECT_DOUBLE_EQ(kAreaCount * kAreaCellCm2, kTrayAreaCm2);
  const auto first = area_centre_m(0), x_last = area_centre_m(9), last = area_centre_m(59);
  EXPECT_NEAR(first[0], -0.315, 1e-15);
  EXPECT_NEAR(first[1], -0.175, 1e-15);
  EXPECT_NEAR(x_last[0], 0.315, 1e-15);
  EXPECT_NEAR(x_last[1], -0.175, 1e-15);
  EXPECT_NEAR(last[0], 0.315, 1e-15);
  EXPECT_NEAR(last[1], 0.175, 1e-15);
  EXPECT_THROW(area_centre_m(60), std::out_of_range);
}

TEST(TrayPrediction, ForceToSmaIsColumnWeight) {
  // 1.2 g/cm2 on 36 cm2 = 43.2 g; weight 0.0432 kg * 9.80665 = 0.42364728 N.
  EXPECT_NEAR(sma_from_normal_force(0.42364728, 36.0), 1.2, 1e-9);
  // A bottom tilted by 10 deg carries m g cos(10 deg).
  const double tilt = 10.0 * std::numbers::pi / 180.0;
  EXPECT_NEAR(sma_from_normal_force(0.42364728 * std::cos(tilt), 36.0, kStandardGravity, tilt), 1.2,
              1e-9);
}

TEST(TrayPrediction, FilteredImpactForceGivesColumnSma) {
  // The bed hits the bottom once per 11 Hz cycle: force pulses of 10 % duty
  // carrying 10x the weight, so the cycle mean is the weight (zero mean tray
  // acceleration). After the 1 Hz low-pass the ripple is the pulse train's
  // 11 Hz harmonic (amplitude 2 sin(0.1 pi)/(0.1 pi) = 1.97 x weight) times
  // |H(11 Hz)| = 0.00826: 1.6 % of kappa; the 22 and 33 Hz harmonics add
  // 1.87 * 0.00207 = 0.39 % and 1.72 * 0.00092 = 0.16 %, so the peak
  // deviation lies between 1.6 % and 2.2 % (+ smaller harmonics).
  const double fs = 10000.0, f = 11.0, weight = 0.42364728;  // 1.2 g/cm2 on 36 cm2
  const int n = static_cast<int>(8.0 * fs);
  std::array<std::vector<double>, 4> force;
  for (int s = 0; s < 4; ++s) {
    force[s].resize(n);
    for (int k = 0; k < n; ++k) {
      const double phase = std::fmod(k * f / fs, 1.0);
      force[s][k] = phase < 0.1 ? 10.0 * weight : 0.0;
    }
  }
  const auto kappa = sensor_sma_from_forces(force, fs);
  double mean = 0.0, worst = 0.0;
  const int last_cycles = static_cast<int>(fs);  // last second = 11 cycles
  for (int k = n - last_cycles; k < n; ++k) {
    mean += kappa[0][k] / last_cycles;
    worst = std::max(worst, std::abs(kappa[0][k] - 1.2));
  }
  EXPECT_NEAR(mean, 1.2, 2e-3);
  EXPECT_LT(worst, 0.025 * 1.2);
  EXPECT_GT(worst, 0.016 * 1.2);  // the ripple is there: the test sees the filter
}

TEST(TrayPrediction, GroundTruthOfAPlanarBed) {
  // SMA = 1.2 + 0.5 x - 0.3 y (g/cm2, x, y in m) on each area: the plane is
  // recovered, and kappa_p (eq. 4) equals kappa_0 because the area grid is
  // symmetric about the centre.
  std::vector<double> mass(60);
  for (int i = 0; i < 60; ++i) {
    const auto c = area_centre_m(i);
    mass[i] = (1.2 + 0.5 * c[0] - 0.3 * c[1]) * kAreaCellCm2;
  }
  const auto gt = ground_truth_from_area_masses(mass, 0.6);
  EXPECT_NEAR(gt.kappa0, 1.2, 1e-12);
  EXPECT_NEAR(gt.plane.a, 0.5, 1e-12);
  EXPECT_NEAR(gt.plane.b, -0.3, 1e-12);
  EXPECT_NEAR(gt.kappa_p, 1.2, 1e-12);
  EXPECT_LT(gt.kappa_p_error_pct, 1e-10);
  EXPECT_NEAR(gt.plane.r2, 1.0, 1e-12);
  EXPECT_LT(gt.rmse_mm, 1e-10);

  // A ridge on top: 0.06 g/cm2 more on the middle two rows of X (ix 4, 5) -> the
  // RMSE as layer thickness is 10 * rmse / rho mm.
  for (int i = 0; i < 60; ++i) {
    if (i % 10 == 4 || i % 10 == 5) mass[i] += 0.06 * kAreaCellCm2;
  }
  const auto gt2 = ground_truth_from_area_masses(mass, 0.6);
  EXPECT_NEAR(gt2.rmse_mm, 10.0 * gt2.plane.rmse / 0.6, 1e-12);
  // Residual of an even ridge on 2 of 10 columns: values 0.048 (2 cols) and
  // -0.012 (8 cols) -> rmse = sqrt((2 * 0.048^2 + 8 * 0.012^2) / 10) = 0.024.
  EXPECT_NEAR(gt2.plane.rmse, 0.024, 1e-12);
  EXPECT_THROW(ground_truth_from_area_masses(std::vector<double>(59, 1.0)), std::invalid_argument);
}

// Runs whose sensors see a plane with a random slope, and a kappa_m bias
// delta = a * v + b exactly, where v is phi (m, rad) or sigma about kappa_m.
std::vector<TrayRun> runs_with_known_line(bool use_phi, double a, double b, std::uint64_t seed) {
  const auto s = paper_sensor_layout();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> slope(-1.0, 1.0);  // g/cm2 per m
  std::vector<TrayRun> runs;
  for (double k0 : {0.9, 1.2, 1.5}) {
    TrayRun run;
    run.kappa0 = k0;
    run.sample_interval_s = 0.01;
    for (int k = 0; k < 200; ++k) {
      const double gx = slope(rng), gy = slope(rng);
      const double phi = std::atan(std::hypot(gx, gy));  // eq. (8), slope per m
      // sigma about kappa_m of the plane's values at the symmetric sensors.
      const double sigma_m = std::sqrt(gx * gx * 0.230 * 0.230 + gy * gy * 0.115 * 0.115);
      const double delta = a * (use_phi ? phi : sigma_m) + b;
      const double km = k0 * (1.0 - delta);
      for (int i = 0; i < 4; ++i) run.sensor_sma[i].push_back(km + gx * s.x_m[i] + gy * s.y_m[i]);
    }
    runs.push_back(run);
  }
  return runs;
}

TEST(TrayPrediction, CorrectionL1RecoversKnownLine) {
  // Paper 000 eq. (11) coefficients as the generating line.
  const auto runs = runs_with_known_line(true, -0.0188, -0.00859, 1);
  PredictionOptions o;
  o.noise_ratio = 0.0;
  const auto res = predict_tray(runs, o);
  EXPECT_NEAR(res.table.dem.l1_phi.slope, -0.0188, 1e-12);
  EXPECT_NEAR(res.table.dem.l1_phi.intercept, -0.00859, 1e-12);
  for (const auto& row : res.table.rows) {
    EXPECT_LT(row.dem.paper_way.phi.max_pct, 1e-9);
    EXPECT_LT(row.dem.fair_way.phi.max_pct, 1e-9);  // one line for all loadings
    EXPECT_GT(row.dem.delta.mean_pct, 0.5);         // there was something to correct
  }
  // E_delta is |delta|: check one sample by hand.
  const auto& p = res.runs[1].dem;
  EXPECT_NEAR(p.e_delta_pct[7], 100.0 * std::abs(-0.0188 * p.phi[7] - 0.00859), 1e-10);
  EXPECT_NEAR(p.kappa_m[7], 1.2 * (1.0 - p.delta[7]), 1e-12);
}

TEST(TrayPrediction, CorrectionL2RecoversKnownLine) {
  // Paper 000 eq. (12) coefficients, with the usable sigma about kappa_m.
  const auto runs = runs_with_known_line(false, -0.08, -0.00206, 2);
  PredictionOptions o;
  o.noise_ratio = 0.0;
  const auto res = predict_tray(runs, o);
  EXPECT_NEAR(res.table.dem.l2_sigma_m.slope, -0.08, 1e-12);
  EXPECT_NEAR(res.table.dem.l2_sigma_m.intercept, -0.00206, 1e-12);
  for (const auto& row : res.table.rows) {
    EXPECT_LT(row.dem.paper_way.sigma_m.max_pct, 1e-9);
    EXPECT_LT(row.dem.fair_way.sigma_m.max_pct, 1e-9);
    // The paper's sigma about kappa_0 is a different regressor: not exact.
    EXPECT_GT(row.dem.paper_way.sigma0.max_pct, 1e-6);
  }
  // Eq. (9) identity for symmetric sensors: sigma0^2 = sigma_m^2 + (kappa_m - kappa_0)^2.
  const auto& p = res.runs[0].dem;
  for (std::size_t k = 0; k < p.kappa_m.size(); ++k) {
    ASSERT_NEAR(p.sigma0[k] * p.sigma0[k],
                p.sigma_m[k] * p.sigma_m[k] + std::pow(p.kappa_m[k] - 0.9, 2), 1e-13);
  }
}

TEST(TrayPrediction, FairWayIsWorseWhenLoadingsDiffer) {
  // Each loading has its own line: the pooled (paper's way) fit sees all of
  // them, the leave-one-loading-out fit extrapolates and must do worse.
  auto runs = runs_with_known_line(true, -0.0188, -0.00859, 3);
  const auto other = runs_with_known_line(true, -0.04, 0.01, 4);
  runs[2] = other[2];
  PredictionOptions o;
  o.noise_ratio = 0.0;
  const auto res = predict_tray(runs, o);
  EXPECT_GT(res.table.rows[2].dem.fair_way.phi.mean_pct,
            res.table.rows[2].dem.paper_way.phi.mean_pct);
}

TEST(TrayPrediction, KalmanReducesNoiseVarianceByPredictedFactor) {
  // A flat bed at kappa_0 = 1.2: every sensor reads 1.2 (1 + 0.025 xi). The
  // unfiltered kappa_m (mean of four) has variance (0.025 * 1.2)^2 / 4; the
  // steady-state KF multiplies each sensor's noise variance by K / (2 - K)
  // (exponential smoother), K = 1 - exp(-dt / tau).
  const double dt = 0.001, tau = 0.05, k0 = 1.2;
  TrayRun run;
  run.kappa0 = k0;
  run.sample_interval_s = dt;
  for (auto& s : run.sensor_sma) s.assign(60000, k0);
  PredictionOptions o;
  o.kf_time_constant_s = tau;
  o.warmup_s = 1.0;  // 20 tau: the filter's start-up transient is gone
  const std::vector<TrayRun> runs{run};
  const auto res = predict_tray(runs, o);
  const auto var_about = [&](const std::vector<double>& v) {
    double s2 = 0.0;
    for (double x : v) s2 += (x - k0) * (x - k0);
    return s2 / static_cast<double>(v.size());
  };
  const double var_raw = var_about(res.runs[0].without_kf.kappa_m);
  const double var_kf = var_about(res.runs[0].with_kf.kappa_m);
  const double expected_raw = std::pow(0.025 * k0, 2) / 4.0;  // 2.25e-4
  EXPECT_NEAR(var_raw, expected_raw, 0.03 * expected_raw);
  const double k = 1.0 - std::exp(-dt / tau);  // 0.0198013
  const double factor = k / (2.0 - k);         // 0.0099995
  // ~59000 samples with memory 1/K = 50: ~1200 independent, 4 % standard error.
  EXPECT_NEAR(var_kf / var_raw, factor, 0.15 * factor);
  // Table: unfiltered mean E_delta = 100 * 0.0125 * sqrt(2/pi) = 0.9974 %.
  EXPECT_NEAR(res.table.rows[0].without_kf.delta.mean_pct, 0.9974, 0.03);
  EXPECT_LT(res.table.rows[0].with_kf.delta.mean_pct,
            0.15 * res.table.rows[0].without_kf.delta.mean_pct);
}

TEST(TrayPrediction, NoiseIsSeededAndReproducible) {
  const auto runs = runs_with_known_line(true, -0.0188, -0.00859, 5);
  PredictionOptions o;
  const auto a = predict_tray(runs, o);
  const auto b = predict_tray(runs, o);
  o.noise_seed += 1;
  const auto c = predict_tray(runs, o);
  EXPECT_EQ(a.runs[0].without_kf.kappa_m, b.runs[0].without_kf.kappa_m);
  EXPECT_NE(a.runs[0].without_kf.kappa_m, c.runs[0].without_kf.kappa_m);
  EXPECT_NE(a.runs[0].without_kf.kappa_m, a.runs[0].dem.kappa_m);
  EXPECT_NE(a.runs[0].without_kf.kappa_m[0], a.runs[1].without_kf.kappa_m[0]);
}

TEST(TrayPrediction, WarmupAndStrideSelectSamples) {
  const auto runs = runs_with_known_line(true, -0.0188, -0.00859, 6);
  PredictionOptions o;
  o.warmup_s = 0.5;  // of 2 s at dt = 0.01
  o.eval_stride = 3;
  const auto res = predict_tray(runs, o);
  const auto& t = res.runs[0].dem.t_s;
  ASSERT_FALSE(t.empty());
  EXPECT_GE(t.front(), 0.5 - 1e-12);
  EXPECT_NEAR(t[1] - t[0], 0.03, 1e-12);
  EXPECT_EQ(res.table.rows[0].dem.delta.n, static_cast<int>(t.size()));
}

TEST(TrayPrediction, Table1PrinterShowsPaperValues) {
  const auto runs = runs_with_known_line(true, -0.0188, -0.00859, 7);
  const auto res = predict_tray(runs);
  std::ostringstream out;
  print_table1(out, res.table);
  const std::string text = out.str();
  for (const char* v : {"6.75", "5.01", "2.07", "11.60", "12.80", "3.95", "1.47", "3.46"}) {
    EXPECT_NE(text.find(v), std::string::npos) << v;
  }
  EXPECT_NE(text.find("k0=1.2 sim"), std::string::npos);
  EXPECT_NE(text.find("k0=1.5 paper"), std::string::npos);
  EXPECT_EQ(paper_table1().size(), 3u);
  EXPECT_DOUBLE_EQ(paper_table1()[0].dem_mean[2], 2.07);

  // A run filled by mass has kappa0 near, not at, its target (seeddem analyze
  // prints the measured 1.2000062): the paper's row is still found.
  auto filled = res.table;
  for (auto& row : filled.rows) row.kappa0 += 6.2e-6;
  std::ostringstream out_filled;
  print_table1(out_filled, filled);
  for (const char* line : {"k0=0.9 paper       6.75", "k0=1.2 paper       3.82",
                           "k0=1.5 paper       3.29"}) {
    EXPECT_NE(out_filled.str().find(line), std::string::npos) << line;
  }

  // One run: no fair way (nothing else to fit on), printed as n/a.
  const std::vector<TrayRun> one{runs[0]};
  const auto single = predict_tray(one);
  EXPECT_EQ(single.table.rows[0].dem.fair_way.phi.n, 0);
  EXPECT_TRUE(std::isnan(single.table.rows[0].dem.fair_way.phi.mean_pct));
  std::ostringstream out1;
  print_table1(out1, single.table);
  EXPECT_NE(out1.str().find("n/a"), std::string::npos);
}

TEST(TrayPrediction, BadInputThrows) {
  EXPECT_THROW(predict_tray(std::vector<TrayRun>{}), std::invalid_argument);
  auto runs = runs_with_known_line(true, -0.0188, -0.00859, 8);
  auto bad = runs;
  bad[0].sensor_sma[2].pop_back();
  EXPECT_THROW(predict_tray(bad), std::invalid_argument);
  bad = runs;
  bad[1].kappa0 = 0.0;
  EXPECT_THROW(predict_tray(bad), std::invalid_argument);
  bad = runs;
  bad[0].sample_interval_s = 0.0;
  EXPECT_THROW(predict_tray(bad), std::invalid_argument);
  PredictionOptions o;
  o.kf_time_constant_s = 0.0;
  EXPECT_THROW(predict_tray(runs, o), std::invalid_argument);
  // Cut-off above Nyquist in the force path.
  std::array<std::vector<double>, 4> f{std::vector<double>(10, 1.0), std::vector<double>(10, 1.0),
                                       std::vector<double>(10, 1.0), std::vector<double>(10, 1.0)};
  EXPECT_THROW(sensor_sma_from_forces(f, 1.5, 1.0), std::invalid_argument);
}

}  // namespace

namespace {

TEST(TrayPrediction, ConstantRegressorGivesMeanLine) {
  const std::vector<double> v(5, 0.0), d{0.01, 0.02, 0.03, 0.0, -0.01};
  const auto line = seeddem::analysis::tray::fit_correction_line(v, d);
  EXPECT_DOUBLE_EQ(line.slope, 0.0);
  EXPECT_NEAR(line.intercept, 0.01, 1e-15);
  // And a real line: delta = 2 v - 1 on v = 0..3.
  const std::vector<double> v2{0, 1, 2, 3}, d2{-1, 1, 3, 5};
  const auto l2 = seeddem::analysis::tray::fit_correction_line(v2, d2);
  EXPECT_NEAR(l2.slope, 2.0, 1e-13);
  EXPECT_NEAR(l2.intercept, -1.0, 1e-13);
  // kappa_c = kappa_m / (1 - delta): kappa_m = 0.95 with delta 0.05 -> 1.0.
  EXPECT_NEAR(seeddem::analysis::tray::corrected_kappa(0.95, 0.0, {0.0, 0.05}), 1.0, 1e-15);
}

}  // namespace
