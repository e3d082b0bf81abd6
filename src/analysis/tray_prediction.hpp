#pragma once
// The seed-mass prediction pipeline of paper 000 (sections 3-5), standing
// alone: from four sensor SMA time series (and, for ground truth, the seed
// mass on the 10 x 6 tray areas) to kappa_m, its error E_delta, the
// distribution parameters phi and sigma, the linear corrections L1 and L2,
// the Kalman-filtered noisy variant and the paper's Table 1. No DEM here: the
// tray scene feeds the sensor forces and area masses.
//
// Units: positions in metres (origin at the tray centre), SMA kappa in g/cm2,
// forces in N, masses in g, errors in percent where named _pct.
#include <array>
#include <cmath>
#include <cstdint>
#include <iosfwd>
#include <span>
#include <vector>

#include "analysis/cycle_estimator.hpp"
#include "analysis/force_to_sma.hpp"
#include "analysis/plane_fit.hpp"

namespace seeddem::analysis::tray {

// ---- geometry of paper 000 (section 2-3, Figure 2) ----
inline constexpr double kTrayLengthM = 0.700;  // along X
inline constexpr double kTrayWidthM = 0.420;   // along Y
inline constexpr double kTrayAreaCm2 = 2940.0;
inline constexpr int kAreasX = 10;  // ground-truth areas, 70 x 70 mm each
inline constexpr int kAreasY = 6;
inline constexpr int kAreaCount = kAreasX * kAreasY;
inline constexpr double kAreaCellCm2 = 49.0;
inline constexpr double kSensorSideM = 0.060;    // 60 x 60 mm monitoring areas
inline constexpr double kSensorInsetXM = 0.120;  // centre to tray corner along X
inline constexpr double kSensorInsetYM = 0.095;  // and along Y
inline constexpr double kSensorAreaCm2 = 36.0;

// Sensor centres: 120 mm and 95 mm in from each corner, i.e. (+-230, +-115)
// mm; numbered counter-clockwise from the (+x, +y) corner.
struct SensorLayout {
  std::array<double, 4> x_m{};
  std::array<double, 4> y_m{};
  double area_cm2 = kSensorAreaCm2;
};
SensorLayout paper_sensor_layout();

// Centre of ground-truth area `index` = iy * kAreasX + ix (ix along X from
// -x, iy along Y from -y), in metres.
std::array<double, 2> area_centre_m(int index);

// ---- force to SMA: sma_from_normal_force (analysis/force_to_sma.hpp) ----

// Raw sensor forces (N, sampled at sample_rate_hz) -> kappa_1..4 (g/cm2):
// Butterworth low-pass (eq. 5) then the linear relation above.
std::array<std::vector<double>, 4> sensor_sma_from_forces(
    const std::array<std::vector<double>, 4>& force_n, double sample_rate_hz,
    double cutoff_hz = 1.0, double area_cm2 = kSensorAreaCm2, double gravity = kStandardGravity);

// ---- ground truth ----
struct GroundTruth {
  double kappa0 = 0.0;             // total mass / tray area, g/cm2
  PlaneFit plane;                  // z = SMA over (x, y) in m: eq. (3)
  double kappa_p = 0.0;            // -D/C (eq. 4)
  double kappa_p_error_pct = 0.0;  // |kappa_p - kappa0| / kappa0 (paper: < 0.4 %)
  double rmse_mm = NAN;            // plane RMSE as layer thickness, if a bulk density was given
};
// mass_g: seed mass on each of the 60 areas (index as area_centre_m).
// bulk_density_g_cm3 > 0 converts the SMA RMSE to mm of layer (h = kappa / rho).
GroundTruth ground_truth_from_area_masses(std::span<const double> mass_g,
                                          double bulk_density_g_cm3 = NAN);

// ---- prediction pipeline ----
struct TrayRun {
  double kappa0 = 0.0;                            // the loading's true mean SMA, g/cm2
  double sample_interval_s = 0.0;                 // of the sensor series
  std::array<std::vector<double>, 4> sensor_sma;  // kappa_1..4 (g/cm2), equal lengths
};

struct PredictionOptions {
  SensorLayout sensors = paper_sensor_layout();
  PhiConvention phi;           // default: slope per metre, radians (see plane_fit.hpp)
  double noise_ratio = 0.025;  // paper 000 section 5.2: "random noise ratio 2.5 %"
  std::uint64_t noise_seed = 20190812;
  // The Kalman filter's Q is chosen so that its steady-state gain is
  // K = 1 - exp(-dt / tau): an exponential memory of tau seconds. The true
  // kappa_i drift on the scale of seconds (paper Fig. 5), so tau must be
  // shorter than that (or the estimate lags) and much longer than dt (or the
  // noise passes). R = (noise_ratio * z_0)^2 from the known noise ratio and
  // the first measurement of each sensor.
  double kf_time_constant_s = 0.5;
  double warmup_s = 0.0;  // samples before this time are left out of the statistics
  int eval_stride = 1;    // use every n-th sample (after noise and KF at full rate)
};

// One prediction channel of one run, per evaluated sample.
struct PredictionSeries {
  std::vector<double> t_s;
  std::array<std::vector<double>, 4> kappa_i;  // as fed to the plane (noisy / filtered)
  std::vector<double> kappa_m;                 // eq. (7)
  std::vector<double> delta;        // (kappa0 - kappa_m) / kappa0: eq. (10) normalised by kappa0
  std::vector<double> e_delta_pct;  // |delta| * 100
  std::vector<double> phi;          // eq. (8), in PredictionOptions::phi units
  std::vector<double> sigma0;       // eq. (9), about kappa0 (the paper's)
  std::vector<double> sigma_m;      // about kappa_m (usable on a running seeder)
};

// delta = slope * v + intercept; applied as kappa_c = kappa_m / (1 - delta),
// the exact inverse of the normalised eq. (10).
struct CorrectionLine {
  double slope = NAN;
  double intercept = NAN;
};
struct CorrectionSet {
  CorrectionLine l1_phi;      // eq. (11) L1: delta = a phi + b
  CorrectionLine l2_sigma0;   // eq. (12) L2: delta = a sigma + b, sigma about kappa0
  CorrectionLine l2_sigma_m;  // L2 with the usable sigma about kappa_m
};
// Least squares (PETSc) on [v 1]; a constant v gives slope 0 and the mean delta.
CorrectionLine fit_correction_line(std::span<const double> v, std::span<const double> delta);
double corrected_kappa(double kappa_m, double v, const CorrectionLine& line);

struct ErrorStats {
  double max_pct = NAN;
  double mean_pct = NAN;
  int n = 0;
};
struct CorrectedErrors {
  ErrorStats phi;      // E_phi
  ErrorStats sigma0;   // E_sigma (the paper's sigma)
  ErrorStats sigma_m;  // E_sigma with the usable sigma
};
struct ChannelErrors {
  ErrorStats delta;           // E_delta
  CorrectedErrors paper_way;  // corrections fitted on all runs, evaluated on the same data
  CorrectedErrors fair_way;   // fitted on the other runs, evaluated on this one
};
struct Table1Row {
  double kappa0 = 0.0;
  ChannelErrors dem;         // clean sensor SMA (the paper's "DEM simulation" block)
  ChannelErrors with_kf;     // noisy, then Kalman-filtered
  ChannelErrors without_kf;  // noisy, unfiltered
};
struct Table1 {
  std::vector<Table1Row> rows;
  // Paper's way correction lines (fitted on all runs) per channel.
  CorrectionSet dem, with_kf, without_kf;
};

struct RunPrediction {
  double kappa0 = 0.0;
  PredictionSeries dem, with_kf, without_kf;
};
struct TrayPredictionResult {
  std::vector<RunPrediction> runs;
  Table1 table;
};

// Throws std::invalid_argument for empty runs, unequal series, non-positive
// kappa0 / sample interval / noise parameters.
TrayPredictionResult predict_tray(std::span<const TrayRun> runs,
                                  const PredictionOptions& options = {});

// ---- beyond the paper: the cycle-synchronous estimator (cycle_estimator.hpp) ----
// Its Table 1 columns for one run, from the raw sensor forces: E_delta of
// its kappa_0 estimate, and E_sigma after the paper's L2 correction
// (delta = a sigma + b, sigma about kappa_0, fitted on the same data: the
// paper's way) with sigma of its cycle-mean kappa_i; on the clean forces
// ("dem") and with synthetic noise ("noisy"). The noise is the paper's
// 2.5 % white noise at the sampling rate, put on the raw force (where a
// real sensor has it) instead of on the filtered SMA: additive, standard
// deviation noise_ratio x the loading's column weight on the sensor
// (kappa_0 g cos(theta) S), a seeded stream per sensor.
struct CycleChannel {
  ErrorStats delta;  // E_delta of the estimate
  ErrorStats sigma;  // E_sigma (L2 on this channel's own data)
  CorrectionLine l2;
};
struct CycleRow {
  double kappa0 = 0.0;
  int cycles = 0;  // evaluated (after the warm-up)
  CycleChannel dem, noisy;
};
struct CycleRun {
  CycleEstimate dem, noisy;
  CycleRow row;
};
// t_s: sample times (interval ends), f_n: raw normal forces; warm-up as in
// PredictionOptions, counted from the first sample: a cycle is evaluated if
// it ends at or after t_s[0] + warmup_s. options.noise_ratio / noise_seed
// give the noise. Throws std::invalid_argument if no cycle is evaluated.
CycleRun evaluate_cycle_estimator(std::span<const double> t_s,
                                  const std::array<std::vector<double>, 4>& f_n, double dt,
                                  double kappa0, const CycleEstimatorOptions& estimator,
                                  const PredictionOptions& options);
// The cycle estimator's rows beside the paper's Table 1 (max / mean, %).
void print_cycle_table(std::ostream& out, std::span<const CycleRow> rows, double memory_s);

// Paper 000 Table 1 (%): the published numbers, for comparison.
struct PaperTable1Row {
  double kappa0;
  double dem_max[3];  // E_delta, E_phi, E_sigma
  double dem_mean[3];
  double kf_max[3];
  double kf_mean[3];
  double no_kf_max;  // E_delta
  double no_kf_mean;
};
std::span<const PaperTable1Row> paper_table1();

// Prints the paper's way beside the paper's Table 1 (one "sim" and one "paper"
// line per loading), then the fair-way and usable-sigma columns.
void print_table1(std::ostream& out, const Table1& table);

}  // namespace seeddem::analysis::tray
