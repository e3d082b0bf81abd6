#include "analysis/tray_prediction.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <iomanip>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "analysis/butterworth_lowpass.hpp"
#include "analysis/least_squares.hpp"
#include "analysis/scalar_kalman.hpp"

namespace seeddem::analysis::tray {

SensorLayout paper_sensor_layout() {
  // Paper 000 section 3 / Figure 2: centres 120 mm (X) and 95 mm (Y) in from
  // each corner of the 700 x 420 mm tray.
  const double xs = 0.5 * kTrayLengthM - kSensorInsetXM;  // 0.230 m
  const double ys = 0.5 * kTrayWidthM - kSensorInsetYM;   // 0.115 m
  SensorLayout s;
  s.x_m = {xs, -xs, -xs, xs};
  s.y_m = {ys, ys, -ys, -ys};
  s.area_cm2 = kSensorAreaCm2;
  return s;
}

std::array<double, 2> area_centre_m(int index) {
  if (index < 0 || index >= kAreaCount) {
    throw std::out_of_range("area_centre_m: index " + std::to_string(index));
  }
  const int ix = index % kAreasX;
  const int iy = index / kAreasX;
  const double dx = kTrayLengthM / kAreasX;
  const double dy = kTrayWidthM / kAreasY;
  return {-0.5 * kTrayLengthM + (ix + 0.5) * dx, -0.5 * kTrayWidthM + (iy + 0.5) * dy};
}

std::array<std::vector<double>, 4> sensor_sma_from_forces(
    const std::array<std::vector<double>, 4>& force_n, double sample_rate_hz, double cutoff_hz,
    double area_cm2, double gravity) {
  std::array<std::vector<double>, 4> kappa;
  for (int s = 0; s < 4; ++s) {
    ButterworthLowpass lp(cutoff_hz, sample_rate_hz);  // paper 000 eq. (5)
    kappa[s] = lp.filter(force_n[s]);
    for (double& v : kappa[s]) v = sma_from_normal_force(v, area_cm2, gravity);
  }
  return kappa;
}

GroundTruth ground_truth_from_area_masses(std::span<const double> mass_g,
                                          double bulk_density_g_cm3) {
  if (mass_g.size() != static_cast<std::size_t>(kAreaCount)) {
    throw std::invalid_argument("ground_truth_from_area_masses: need " +
                                std::to_string(kAreaCount) + " area masses, got " +
                                std::to_string(mass_g.size()));
  }
  std::vector<double> x(kAreaCount), y(kAreaCount), sma(kAreaCount);
  double total = 0.0;
  for (int i = 0; i < kAreaCount; ++i) {
    const auto c = area_centre_m(i);
    x[i] = c[0];
    y[i] = c[1];
    sma[i] = mass_g[i] / kAreaCellCm2;
    total += mass_g[i];
  }
  GroundTruth gt;
  gt.kappa0 = total / kTrayAreaCm2;      // M = S kappa_0 (section 3)
  gt.plane = fit_plane(x, y, sma);       // eq. (3)
  gt.kappa_p = gt.plane.centre_value();  // eq. (4)
  gt.kappa_p_error_pct =
      gt.kappa0 > 0.0 ? 100.0 * std::abs(gt.kappa_p - gt.kappa0) / gt.kappa0 : NAN;
  if (bulk_density_g_cm3 > 0.0) gt.rmse_mm = 10.0 * gt.plane.rmse / bulk_density_g_cm3;
  return gt;
}

CorrectionLine fit_correction_line(std::span<const double> v, std::span<const double> delta) {
  if (v.size() != delta.size() || v.size() < 2) {
    throw std::invalid_argument("fit_correction_line: need >= 2 paired values");
  }
  // A constant regressor (a perfectly flat bed has phi = sigma = 0 at every
  // sample) leaves the slope undetermined: the best line is then the mean
  // delta, with slope 0, instead of a rank-deficient solve.
  const auto [vmin, vmax] = std::minmax_element(v.begin(), v.end());
  if (*vmax - *vmin <= 1e-12 * std::max(1.0, std::abs(*vmax))) {
    double mean = 0.0;
    for (double d : delta) mean += d / static_cast<double>(delta.size());
    return {0.0, mean};
  }
  Eigen::MatrixXd design(static_cast<Eigen::Index>(v.size()), 2);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    design(static_cast<Eigen::Index>(i), 0) = v[i];
    design(static_cast<Eigen::Index>(i), 1) = 1.0;
    rhs(static_cast<Eigen::Index>(i)) = delta[i];
  }
  const auto ls = solve_least_squares(design, rhs);  // eq. (11) / (12)
  return {ls.coef(0), ls.coef(1)};
}

double corrected_kappa(double kappa_m, double v, const CorrectionLine& line) {
  // delta = (kappa0 - kappa_m) / kappa0 predicted by the line; solved for kappa0.
  return kappa_m / (1.0 - (line.slope * v + line.intercept));
}

namespace {

void validate(std::span<const TrayRun> runs, const PredictionOptions& o) {
  if (runs.empty()) throw std::invalid_argument("predict_tray: no runs");
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto& run = runs[r];
    const std::string where = "predict_tray: run " + std::to_string(r) + ": ";
    if (!(run.kappa0 > 0.0)) throw std::invalid_argument(where + "kappa0 must be > 0");
    if (!(run.sample_interval_s > 0.0)) {
      throw std::invalid_argument(where + "sample interval must be > 0");
    }
    const std::size_t n = run.sensor_sma[0].size();
    if (n == 0) throw std::invalid_argument(where + "empty sensor series");
    for (const auto& s : run.sensor_sma) {
      if (s.size() != n) throw std::invalid_argument(where + "sensor series differ in length");
    }
  }
  if (!(o.noise_ratio >= 0.0)) throw std::invalid_argument("predict_tray: noise ratio < 0");
  if (!(o.kf_time_constant_s > 0.0)) {
    throw std::invalid_argument("predict_tray: Kalman time constant must be > 0");
  }
  if (o.eval_stride < 1) throw std::invalid_argument("predict_tray: eval_stride < 1");
}

// Monitoring plane (eq. 6-7), phi (eq. 8) and sigma (eq. 9) at the evaluated
// samples of four kappa series.
PredictionSeries evaluate(const std::array<std::vector<double>, 4>& kappa, double kappa0, double dt,
                          const PredictionOptions& o) {
  PredictionSeries out;
  const std::size_t n = kappa[0].size();
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < n; k += static_cast<std::size_t>(o.eval_stride)) {
    if (static_cast<double>(k) * dt >= o.warmup_s) idx.push_back(k);
  }
  Eigen::MatrixXd z(4, static_cast<Eigen::Index>(idx.size()));
  for (std::size_t j = 0; j < idx.size(); ++j) {
    for (int s = 0; s < 4; ++s) z(s, static_cast<Eigen::Index>(j)) = kappa[s][idx[j]];
  }
  const auto fits = fit_planes_shared_points(o.sensors.x_m, o.sensors.y_m, z);
  for (std::size_t j = 0; j < idx.size(); ++j) {
    const std::array<double, 4> k{z(0, j), z(1, j), z(2, j), z(3, j)};
    const double km = fits[j].centre_value();     // eq. (7)
    const double delta = (kappa0 - km) / kappa0;  // eq. (10), normalised
    out.t_s.push_back(static_cast<double>(idx[j]) * dt);
    for (int s = 0; s < 4; ++s) out.kappa_i[s].push_back(k[s]);
    out.kappa_m.push_back(km);
    out.delta.push_back(delta);
    out.e_delta_pct.push_back(100.0 * std::abs(delta));
    out.phi.push_back(tilt_angle_phi(fits[j], 1.0, o.phi));  // positions are in m
    out.sigma0.push_back(sma_spread_sigma(k, kappa0));
    out.sigma_m.push_back(sma_spread_sigma(k, km));
  }
  return out;
}

ErrorStats stats_of(std::span<const double> e_pct) {
  ErrorStats s;
  s.n = static_cast<int>(e_pct.size());
  if (e_pct.empty()) return s;
  double sum = 0.0, mx = 0.0;
  for (double e : e_pct) {
    sum += e;
    mx = std::max(mx, e);
  }
  s.max_pct = mx;
  s.mean_pct = sum / static_cast<double>(e_pct.size());
  return s;
}

enum class Regressor { kPhi, kSigma0, kSigmaM };

std::span<const double> regressor(const PredictionSeries& p, Regressor r) {
  switch (r) {
    case Regressor::kPhi:
      return p.phi;
    case Regressor::kSigma0:
      return p.sigma0;
    case Regressor::kSigmaM:
      return p.sigma_m;
  }
  return p.phi;
}

// Fits a correction line on the series of the runs flagged in `use`.
CorrectionLine fit_on(const std::vector<const PredictionSeries*>& series,
                      const std::vector<bool>& use, Regressor r) {
  std::vector<double> v, d;
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (!use[i]) continue;
    const auto reg = regressor(*series[i], r);
    v.insert(v.end(), reg.begin(), reg.end());
    d.insert(d.end(), series[i]->delta.begin(), series[i]->delta.end());
  }
  return fit_correction_line(v, d);
}

ErrorStats corrected_errors(const PredictionSeries& p, double kappa0, Regressor r,
                            const CorrectionLine& line) {
  const auto reg = regressor(p, r);
  std::vector<double> e(p.kappa_m.size());
  for (std::size_t k = 0; k < e.size(); ++k) {
    e[k] = 100.0 * std::abs(corrected_kappa(p.kappa_m[k], reg[k], line) - kappa0) / kappa0;
  }
  return stats_of(e);
}

// Error statistics of one channel for all runs: E_delta, and the three
// corrections the paper's way (pooled fit) and the fair way (leave one
// loading out). Returns the pooled correction lines.
CorrectionSet channel_errors(const std::vector<const PredictionSeries*>& series,
                             std::span<const TrayRun> runs, std::vector<ChannelErrors>& out) {
  const std::size_t nr = series.size();
  out.assign(nr, {});
  const std::array<Regressor, 3> regs{Regressor::kPhi, Regressor::kSigma0, Regressor::kSigmaM};
  CorrectionSet pooled;
  std::array<CorrectionLine*, 3> pooled_lines{&pooled.l1_phi, &pooled.l2_sigma0,
                                              &pooled.l2_sigma_m};
  for (std::size_t i = 0; i < nr; ++i) out[i].delta = stats_of(series[i]->e_delta_pct);
  for (int q = 0; q < 3; ++q) {
    *pooled_lines[q] = fit_on(series, std::vector<bool>(nr, true), regs[q]);
    for (std::size_t i = 0; i < nr; ++i) {
      const ErrorStats paper =
          corrected_errors(*series[i], runs[i].kappa0, regs[q], *pooled_lines[q]);
      ErrorStats fair;  // needs at least one other run to fit on
      if (nr >= 2) {
        std::vector<bool> others(nr, true);
        others[i] = false;
        fair =
            corrected_errors(*series[i], runs[i].kappa0, regs[q], fit_on(series, others, regs[q]));
      }
      std::array<ErrorStats*, 3> pw{&out[i].paper_way.phi, &out[i].paper_way.sigma0,
                                    &out[i].paper_way.sigma_m};
      std::array<ErrorStats*, 3> fw{&out[i].fair_way.phi, &out[i].fair_way.sigma0,
                                    &out[i].fair_way.sigma_m};
      *pw[q] = paper;
      *fw[q] = fair;
    }
  }
  return pooled;
}

}  // namespace

TrayPredictionResult predict_tray(std::span<const TrayRun> runs, const PredictionOptions& o) {
  validate(runs, o);
  TrayPredictionResult result;
  result.runs.resize(runs.size());

  for (std::size_t r = 0; r < runs.size(); ++r) {
    const TrayRun& run = runs[r];
    const double dt = run.sample_interval_s;
    const std::size_t n = run.sensor_sma[0].size();
    RunPrediction& rp = result.runs[r];
    rp.kappa0 = run.kappa0;
    rp.dem = evaluate(run.sensor_sma, run.kappa0, dt, o);

    // Synthetic measurement noise (paper 000 section 5.2): each sample is
    // kappa (1 + noise_ratio xi), xi ~ N(0, 1), i.e. a relative standard
    // deviation equal to the noise ratio; one reproducible stream per run and
    // sensor.
    std::array<std::vector<double>, 4> noisy, filtered;
    const double k_gain = 1.0 - std::exp(-dt / o.kf_time_constant_s);
    for (int s = 0; s < 4; ++s) {
      std::seed_seq seq{static_cast<std::uint32_t>(o.noise_seed),
                        static_cast<std::uint32_t>(o.noise_seed >> 32),
                        static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(s)};
      std::mt19937_64 rng(seq);
      std::normal_distribution<double> xi(0.0, 1.0);
      noisy[s].resize(n);
      for (std::size_t k = 0; k < n; ++k) {
        noisy[s][k] = run.sensor_sma[s][k] * (1.0 + o.noise_ratio * xi(rng));
      }
      // Scalar KF, A = H = 1 (eq. 13-19). R from the known noise ratio and
      // the first measurement; Q from the memory time (PredictionOptions).
      if (o.noise_ratio > 0.0) {
        const double r_meas = std::pow(o.noise_ratio * noisy[s][0], 2);
        ScalarKalman kf(ScalarKalman::process_noise_for_gain(k_gain, r_meas), r_meas);
        filtered[s] = kf.filter(noisy[s]);
      } else {
        filtered[s] = noisy[s];  // nothing to filter
      }
    }
    rp.without_kf = evaluate(noisy, run.kappa0, dt, o);
    rp.with_kf = evaluate(filtered, run.kappa0, dt, o);
  }

  // Table 1: per channel, the corrections and their errors.
  std::vector<const PredictionSeries*> dem, kf, nokf;
  for (const auto& rp : result.runs) {
    dem.push_back(&rp.dem);
    kf.push_back(&rp.with_kf);
    nokf.push_back(&rp.without_kf);
  }
  std::vector<ChannelErrors> e_dem, e_kf, e_nokf;
  result.table.dem = channel_errors(dem, runs, e_dem);
  result.table.with_kf = channel_errors(kf, runs, e_kf);
  result.table.without_kf = channel_errors(nokf, runs, e_nokf);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    result.table.rows.push_back({runs[r].kappa0, e_dem[r], e_kf[r], e_nokf[r]});
  }
  return result;
}

CycleRun evaluate_cycle_estimator(std::span<const double> t_s,
                                  const std::array<std::vector<double>, 4>& f_n, double dt,
                                  double kappa0, const CycleEstimatorOptions& estimator,
                                  const PredictionOptions& o) {
  if (!(kappa0 > 0.0)) throw std::invalid_argument("evaluate_cycle_estimator: kappa0 <= 0");
  if (t_s.empty()) throw std::invalid_argument("evaluate_cycle_estimator: no samples");
  const CycleSynchronousEstimator est(estimator);
  CycleRun run;
  run.dem = est.estimate(t_s, f_n, dt);
  // Noise on the raw force: sigma = noise_ratio x the loading's column weight.
  const double weight = kappa0 * estimator.gravity * std::cos(estimator.bottom_tilt_rad) *
                        estimator.area_cm2 / 1000.0;
  std::array<std::vector<double>, 4> noisy;
  for (int s = 0; s < 4; ++s) {
    // Another stream than predict_tray's (tag 0xC7C1E): the channels' noises are independent.
    std::seed_seq seq{static_cast<std::uint32_t>(o.noise_seed),
                      static_cast<std::uint32_t>(o.noise_seed >> 32), 0xC7C1Eu,
                      static_cast<std::uint32_t>(s)};
    std::mt19937_64 rng(seq);
    std::normal_distribution<double> xi(0.0, 1.0);
    noisy[s] = f_n[s];
    for (double& v : noisy[s]) v += o.noise_ratio * weight * xi(rng);
  }
  run.noisy = est.estimate(t_s, noisy, dt);
  run.row.kappa0 = kappa0;
  const double from = t_s.front() + o.warmup_s - 1e-9 * dt;
  for (auto [e, ch] : {std::pair{&run.dem, &run.row.dem}, std::pair{&run.noisy, &run.row.noisy}}) {
    std::vector<double> ed, sigma, delta;
    std::vector<std::size_t> idx;
    for (std::size_t j = 0; j < e->t_s.size(); ++j) {
      if (e->t_s[j] < from) continue;
      idx.push_back(j);
      const double d = (kappa0 - e->kappa0[j]) / kappa0;  // eq. (10), normalised
      delta.push_back(d);
      ed.push_back(100.0 * std::abs(d));
      const std::array<double, 4> k{e->kappa_i[0][j], e->kappa_i[1][j], e->kappa_i[2][j],
                                    e->kappa_i[3][j]};
      sigma.push_back(sma_spread_sigma(k, kappa0));  // eq. (9), the paper's sigma
    }
    if (idx.size() < 2)
      throw std::invalid_argument(
          "evaluate_cycle_estimator: fewer than 2 whole vibration cycles after the warm-up");
    ch->delta = stats_of(ed);
    ch->l2 = fit_correction_line(sigma, delta);  // eq. (12), the paper's way
    std::vector<double> ec(idx.size());
    for (std::size_t i = 0; i < idx.size(); ++i)
      ec[i] =
          100.0 * std::abs(corrected_kappa(e->kappa0[idx[i]], sigma[i], ch->l2) - kappa0) / kappa0;
    ch->sigma = stats_of(ec);
    run.row.cycles = static_cast<int>(idx.size());
  }
  return run;
}

std::span<const PaperTable1Row> paper_table1() {
  // Paper 000 Table 1 (%), copied: DEM simulation max / mean (E_delta, E_phi,
  // E_sigma), experiment with KF max / mean, experiment without KF E_delta.
  static const PaperTable1Row rows[] = {
      {0.9,
       {6.75, 5.21, 5.01},
       {2.85, 2.16, 2.07},
       {11.6, 10.4, 10.2},
       {4.07, 3.49, 3.24},
       12.8,
       3.95},
      {1.2,
       {3.82, 3.85, 3.62},
       {1.62, 1.46, 1.36},
       {7.85, 7.45, 7.02},
       {2.72, 2.75, 2.37},
       8.53,
       2.85},
      {1.5,
       {3.29, 3.66, 3.37},
       {1.33, 1.69, 1.47},
       {8.85, 8.70, 8.52},
       {3.62, 3.44, 3.46},
       11.1,
       3.79},
  };
  return rows;
}

namespace {

std::string cell(double v) {
  if (!std::isfinite(v)) return "   n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(2) << std::setw(6) << v;
  return s.str();
}

const PaperTable1Row* paper_row_for(double kappa0) {
  // A run's kappa0 is its filled mass over the tray area (1.2000062 for a
  // 1.2 target), so match within 0.01 g/cm2: the loadings are 0.3 apart.
  for (const auto& row : paper_table1()) {
    if (std::abs(row.kappa0 - kappa0) < 0.01) return &row;
  }
  return nullptr;
}

void print_line(std::ostream& out, const std::string& label, const std::array<double, 14>& v) {
  out << std::left << std::setw(16) << label << std::right;
  for (std::size_t i = 0; i < v.size(); ++i) {
    out << (i == 3 || i == 6 || i == 9 || i == 12 ? " |" : " ") << cell(v[i]);
  }
  out << '\n';
}

}  // namespace

void print_table1(std::ostream& out, const Table1& table) {
  out << "Table 1 (paper 000): error analysis of prediction results (%)\n"
         "Paper's way: corrections fitted on all loadings and evaluated on the same data.\n"
         "Paper columns 'with/without KF' are its experiment; ours add 2.5 % noise to the\n"
         "simulated sensor SMA. Paper E_sigma uses sigma about kappa_0 (eq. 9).\n";
  out << std::left << std::setw(16) << "" << std::right
      << "   DEM max (Ed Ep Es)  |  DEM mean (Ed Ep Es) |  KF max (Ed Ep Es)   |"
         "  KF mean (Ed Ep Es)  | noKF max,mean Ed\n";
  const double na = NAN;
  for (const auto& row : table.rows) {
    std::ostringstream k0;
    k0 << "k0=" << std::setprecision(3) << row.kappa0;
    const auto& d = row.dem;
    const auto& f = row.with_kf;
    const auto& u = row.without_kf;
    print_line(
        out, k0.str() + " sim",
        {d.delta.max_pct, d.paper_way.phi.max_pct, d.paper_way.sigma0.max_pct, d.delta.mean_pct,
         d.paper_way.phi.mean_pct, d.paper_way.sigma0.mean_pct, f.delta.max_pct,
         f.paper_way.phi.max_pct, f.paper_way.sigma0.max_pct, f.delta.mean_pct,
         f.paper_way.phi.mean_pct, f.paper_way.sigma0.mean_pct, u.delta.max_pct, u.delta.mean_pct});
    if (const auto* p = paper_row_for(row.kappa0)) {
      print_line(out, k0.str() + " paper",
                 {p->dem_max[0], p->dem_max[1], p->dem_max[2], p->dem_mean[0], p->dem_mean[1],
                  p->dem_mean[2], p->kf_max[0], p->kf_max[1], p->kf_max[2], p->kf_mean[0],
                  p->kf_mean[1], p->kf_mean[2], p->no_kf_max, p->no_kf_mean});
    } else {
      print_line(out, k0.str() + " paper",
                 {na, na, na, na, na, na, na, na, na, na, na, na, na, na});
    }
  }
  out << "\nBeyond the paper: E_sigma with the usable sigma about kappa_m (sm), and the fair\n"
         "way (corrections fitted on the other loadings, evaluated on this one), max / mean:\n";
  out << std::left << std::setw(16) << "" << std::right << std::setw(14) << "DEM paper |"
      << std::setw(38) << "DEM fair |" << std::setw(14) << "KF paper |" << std::setw(38)
      << "KF fair |" << '\n';
  out << std::left << std::setw(16) << "(max, mean)" << std::right;
  for (int ch = 0; ch < 2; ++ch) {
    out << std::setw(14) << "Esm |" << std::setw(38) << "Ep          Es          Esm |";
  }
  out << '\n';
  for (const auto& row : table.rows) {
    std::ostringstream k0;
    k0 << "k0=" << std::setprecision(3) << row.kappa0;
    const auto& d = row.dem;
    const auto& f = row.with_kf;
    out << std::left << std::setw(16) << k0.str() << std::right;
    for (const auto* ch : {&d, &f}) {
      out << cell(ch->paper_way.sigma_m.max_pct) << cell(ch->paper_way.sigma_m.mean_pct) << " |";
      for (const auto* s : {&ch->fair_way.phi, &ch->fair_way.sigma0, &ch->fair_way.sigma_m}) {
        out << cell(s->max_pct) << cell(s->mean_pct);
      }
      out << " |";
    }
    out << '\n';
  }
  const auto term = [](double slope, const char* var, double intercept) {
    std::ostringstream t;
    t << std::setprecision(4) << slope << ' ' << var << (intercept < 0.0 ? " - " : " + ")
      << std::abs(intercept);
    return t.str();
  };
  const auto line = [&](const char* name, const CorrectionSet& c) {
    out << "  " << std::left << std::setw(11) << name << "L1: delta = " << std::setw(24)
        << term(c.l1_phi.slope, "phi", c.l1_phi.intercept) << "L2: delta = " << std::setw(26)
        << term(c.l2_sigma0.slope, "sigma", c.l2_sigma0.intercept)
        << "L2m: delta = " << term(c.l2_sigma_m.slope, "sigma_m", c.l2_sigma_m.intercept)
        << std::right << '\n';
  };
  out << "\nCorrection lines fitted on all loadings (paper: L1 -0.0188 phi - 0.00859,\n"
         "L2 -0.08 sigma - 0.00206; KF experiment L3 -0.0153 phi + 0.0103, L4 -0.0553 sigma"
         " - 0.0075):\n";
  line("DEM", table.dem);
  line("with KF", table.with_kf);
  line("without KF", table.without_kf);
}

void print_cycle_table(std::ostream& out, std::span<const CycleRow> rows, double memory_s) {
  bool any = false;
  for (const auto& r : rows) any = any || r.cycles > 0;
  if (!any) return;  // too short a run for whole cycles after the warm-up
  out << "\nBeyond the paper: cycle-synchronous estimator (raw force averaged over whole "
         "vibration\n"
         "cycles of the known tray phase, monitoring plane per cycle"
      << (memory_s > 0 ? ", Kalman memory " : "");
  if (memory_s > 0) out << memory_s << " s";
  out << "), max / mean (%); Es: L2 fitted on the same data (paper's way):\n";
  out << std::left << std::setw(16) << "" << std::right
      << "   clean max (Ed Es) | clean mean (Ed Es) |  noisy max (Ed Es) | noisy mean (Ed Es) | "
         "cycles\n";
  for (const auto& r : rows) {
    if (r.cycles == 0) continue;
    std::ostringstream k0;
    k0 << "k0=" << std::setprecision(3) << r.kappa0 << " cycle";
    out << std::left << std::setw(16) << k0.str() << std::right << "    "
        << cell(r.dem.delta.max_pct) << ' ' << cell(r.dem.sigma.max_pct) << "    |  "
        << cell(r.dem.delta.mean_pct) << ' ' << cell(r.dem.sigma.mean_pct) << "   |    "
        << cell(r.noisy.delta.max_pct) << ' ' << cell(r.noisy.sigma.max_pct) << "   |  "
        << cell(r.noisy.delta.mean_pct) << ' ' << cell(r.noisy.sigma.mean_pct) << "    | "
        << r.cycles << '\n';
  }
}

}  // namespace seeddem::analysis::tray
