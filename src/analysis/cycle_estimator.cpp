#include "analysis/cycle_estimator.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "analysis/force_to_sma.hpp"
#include "analysis/plane_fit.hpp"
#include "analysis/scalar_kalman.hpp"

namespace seeddem::analysis {

CycleMeans cycle_means(std::span<const double> t_s, std::span<const double> x, double dt,
                       double start_s, double frequency_hz) {
  if (t_s.size() != x.size()) throw std::invalid_argument("cycle_means: t and x differ in length");
  if (!(dt > 0.0) || !(frequency_hz > 0.0))
    throw std::invalid_argument("cycle_means: need dt > 0 and f > 0");
  for (std::size_t k = 1; k < t_s.size(); ++k)
    if (std::abs(t_s[k] - t_s[k - 1] - dt) > 1e-6 * dt)
      throw std::invalid_argument("cycle_means: samples " + std::to_string(k - 1) + " and " +
                                  std::to_string(k) + " are not dt apart");
  CycleMeans out;
  if (t_s.empty()) return out;
  const double T = 1.0 / frequency_hz;
  // The first whole cycle starting at or after the first sample's interval.
  const double covered_from = t_s.front() - dt;
  long long j = static_cast<long long>(std::ceil((covered_from - start_s) / T - 1e-9));
  j = std::max(j, 0LL);
  std::size_t k = 0;
  for (;; ++j) {
    const double a = start_s + static_cast<double>(j) * T, b = a + T;
    if (b > t_s.back() + 1e-9 * dt) break;      // not covered completely
    while (k < t_s.size() && t_s[k] <= a) ++k;  // samples ending before the cycle
    double sum = 0.0;
    std::size_t i = k;
    for (; i < t_s.size() && t_s[i] - dt < b; ++i) {
      const double overlap = std::min(t_s[i], b) - std::max(t_s[i] - dt, a);
      if (overlap > 0.0) sum += x[i] * overlap;
    }
    out.t_end_s.push_back(b);
    out.mean.push_back(sum / T);
  }
  return out;
}

double quietest_phase(std::span<const double> t_s, const std::array<std::vector<double>, 4>& f_n,
                      double dt, double start_s, double frequency_hz, int bins) {
  std::vector<double> sum(static_cast<std::size_t>(bins), 0.0), n(sum.size(), 0.0);
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    const double ph = (t_s[k] - 0.5 * dt - start_s) * frequency_hz;
    const auto b = static_cast<std::size_t>(
        std::clamp(static_cast<long long>(std::floor((ph - std::floor(ph)) * bins)), 0LL,
                   static_cast<long long>(bins) - 1));
    for (int q = 0; q < 4; ++q) sum[b] += std::abs(f_n[q][k]);
    n[b] += 1.0;
  }
  std::size_t best = 0;
  double best_mean = INFINITY;
  for (std::size_t b = 0; b < sum.size(); ++b) {
    if (n[b] == 0.0) continue;
    const double m = sum[b] / n[b];
    if (m < best_mean) best_mean = m, best = b;
  }
  if (!std::isfinite(best_mean)) return 0.0;
  return (static_cast<double>(best) + 0.5) / bins;
}

CycleSynchronousEstimator::CycleSynchronousEstimator(const CycleEstimatorOptions& options)
    : o_(options) {
  if (!(o_.frequency_hz > 0.0)) throw std::invalid_argument("cycle estimator: frequency <= 0");
  if (!(o_.memory_s >= 0.0)) throw std::invalid_argument("cycle estimator: memory < 0");
  if (!(o_.area_cm2 > 0.0)) throw std::invalid_argument("cycle estimator: sensor area <= 0");
}

CycleEstimate CycleSynchronousEstimator::estimate(std::span<const double> t_s,
                                                  const std::array<std::vector<double>, 4>& f_n,
                                                  double dt) const {
  CycleEstimate e;
  for (int q = 0; q < 4; ++q)
    if (f_n[q].size() != t_s.size())
      throw std::invalid_argument("cycle estimator: sensor series and times differ in length");
  e.phase_offset = o_.phase_offset >= 0.0
                       ? o_.phase_offset - std::floor(o_.phase_offset)
                       : quietest_phase(t_s, f_n, dt, o_.start_s, o_.frequency_hz);
  const double boundary = o_.start_s + e.phase_offset / o_.frequency_hz;
  for (int q = 0; q < 4; ++q) {
    const CycleMeans c = cycle_means(t_s, f_n[q], dt, boundary, o_.frequency_hz);
    if (q == 0) e.t_s = c.t_end_s;
    e.kappa_i[q].reserve(c.mean.size());
    for (double f : c.mean)
      e.kappa_i[q].push_back(
          tray::sma_from_normal_force(f, o_.area_cm2, o_.gravity, o_.bottom_tilt_rad));
  }
  const std::size_t n = e.t_s.size();
  if (n == 0) return e;
  Eigen::MatrixXd z(4, static_cast<Eigen::Index>(n));
  for (int q = 0; q < 4; ++q)
    for (std::size_t j = 0; j < n; ++j) z(q, static_cast<Eigen::Index>(j)) = e.kappa_i[q][j];
  for (const PlaneFit& p : fit_planes_shared_points(o_.x_m, o_.y_m, z))  // eq. (6)
    e.kappa_m.push_back(p.centre_value());                               // eq. (7)
  if (o_.memory_s > 0.0) {
    // The seed mass as the state: only its gain matters (R sets the scale).
    const double k = 1.0 - std::exp(-1.0 / (o_.frequency_hz * o_.memory_s));
    ScalarKalman kf(ScalarKalman::process_noise_for_gain(k, 1.0), 1.0);
    e.kappa0 = kf.filter(e.kappa_m);
  } else {
    e.kappa0 = e.kappa_m;
  }
  return e;
}

}  // namespace seeddem::analysis
