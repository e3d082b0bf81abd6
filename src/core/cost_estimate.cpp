#include "core/cost_estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace seeddem {

namespace {

using measured::BodyStepRate;
using measured::kBodyStepRates;
using measured::RateShape;

const char* shape_name(RateShape s) {
  switch (s) {
    case RateShape::sphere:
      return "sphere";
    case RateShape::multisphere:
      return "multisphere";
    case RateShape::ellipsoid:
      return "ellipsoid";
  }
  return "?";
}

// Body-steps: exact below 1e6 (a small scene's count can be checked by
// hand), three significant digits above.
std::string body_steps_text(double n) {
  if (n < 1e6) return std::to_string(static_cast<long long>(n));
  return short_number(n, 3);
}

// The rate as the table writes it ("0.21", "4.09"; interpolated: 3 digits).
std::string rate_text(const RateUsed& r) {
  std::ostringstream o;
  o.precision(3);
  o << r.us_per_body_step << " us/body-step (" << r.shape << ", " << r.how << ": " << r.source
    << ")";
  return o.str();
}

}  // namespace

std::string short_number(double v, int digits) {
  if (v == 0 || !std::isfinite(v)) return v == 0 ? "0" : std::to_string(v);
  const double a = std::abs(v);
  int e = static_cast<int>(std::floor(std::log10(a)));
  // Round the mantissa first: 9.96 with 2 digits is 10, one decade up.
  const double scale = std::pow(10.0, digits - 1 - e);
  if (std::round(a * scale) >= std::pow(10.0, digits)) ++e;
  char buf[64];
  if (e >= -3 && e < 6) {
    std::snprintf(buf, sizeof buf, "%.*f", std::max(0, digits - 1 - e), v);
  } else {
    std::snprintf(buf, sizeof buf, "%.*fe%d", digits - 1, v / std::pow(10.0, e), e);
  }
  return buf;
}

RateUsed body_step_rate(const BodyGroup& group) {
  RateUsed r;
  r.shape = shape_name(group.shape);
  if (group.shape != RateShape::multisphere) {
    for (const BodyStepRate& row : kBodyStepRates)
      if (row.shape == group.shape) {
        r.us_per_body_step = row.us_per_body_step;
        r.how = "measured";
        r.source = row.source;
        return r;
      }
    throw std::logic_error(std::string("core/measured_rates.hpp has no rate for ") + r.shape);
  }
  r.shape += " k = " + std::to_string(group.spheres);
  if (group.triaxial_fill) r.shape += " triaxial";
  std::vector<BodyStepRate> clumps;
  for (const BodyStepRate& row : kBodyStepRates)
    if (row.shape == RateShape::multisphere) clumps.push_back(row);
  if (clumps.empty())
    throw std::logic_error("core/measured_rates.hpp has no rate for a multisphere clump");
  std::sort(clumps.begin(), clumps.end(),
            [](const BodyStepRate& a, const BodyStepRate& b) { return a.spheres < b.spheres; });
  const std::string fills = group.triaxial_fill ? " (measured on chain fills)" : "";
  const int k = group.spheres;
  for (const BodyStepRate& row : clumps)
    if (row.spheres == k) {
      r.us_per_body_step = row.us_per_body_step;
      r.how = "measured" + fills;
      r.source = row.source;
      return r;
    }
  if (clumps.size() == 1) {
    r.us_per_body_step = clumps[0].us_per_body_step;
    r.how = "the only measured clump, k = " + std::to_string(clumps[0].spheres) + fills;
    r.source = clumps[0].source;
    return r;
  }
  // The two rows around k, or the two nearest at that end of the table.
  std::size_t hi = 1;
  while (hi + 1 < clumps.size() && clumps[hi].spheres < k) ++hi;
  const BodyStepRate &lo_row = clumps[hi - 1], &hi_row = clumps[hi];
  const bool inside = lo_row.spheres < k && k < hi_row.spheres;
  const double slope = (hi_row.us_per_body_step - lo_row.us_per_body_step) /
                       static_cast<double>(hi_row.spheres - lo_row.spheres);
  r.us_per_body_step = lo_row.us_per_body_step + slope * (k - lo_row.spheres);
  r.how = std::string(inside ? "interpolated linearly in k between"
                             : "extrapolated linearly in k from") +
          " the measured k = " + std::to_string(lo_row.spheres) + " and " +
          std::to_string(hi_row.spheres) + fills;
  // A falling end of the table must not extrapolate to a free clump.
  double cheapest = clumps[0].us_per_body_step;
  for (const BodyStepRate& row : clumps) cheapest = std::min(cheapest, row.us_per_body_step);
  if (r.us_per_body_step < cheapest) {
    r.us_per_body_step = cheapest;
    r.how += ", raised to the cheapest measured clump";
  }
  r.source = lo_row.source == hi_row.source ? std::string(lo_row.source)
                                            : std::string(lo_row.source) + ", " + hi_row.source;
  return r;
}

CostEstimate estimate_cost(const std::vector<BodyGroup>& groups, long long steps) {
  CostEstimate c;
  c.steps = steps;
  for (const BodyGroup& g : groups) {
    CostEstimate::Part p;
    p.group = g;
    p.rate = body_step_rate(g);
    p.body_steps = static_cast<double>(g.bodies) * static_cast<double>(steps);
    p.core_seconds = p.body_steps * p.rate.us_per_body_step * 1e-6;
    c.body_steps += p.body_steps;
    c.core_seconds += p.core_seconds;
    c.parts.push_back(p);
  }
  return c;
}

std::string CostEstimate::summary_line(int ranks) const {
  std::string s = body_steps_text(body_steps) + " body-steps, ~" + short_number(core_hours(), 2) +
                  " core-hours";
  if (parts.size() == 1)
    s += " at " + rate_text(parts[0].rate);
  else
    s += " (the sum over the " + std::to_string(parts.size()) + " insertions below)";
  std::ostringstream efficiency;  // as written in the table: 0.9
  efficiency << measured::kAssumedParallelEfficiency;
  if (ranks > 0)
    s += "; ~" + short_number(wall_hours(ranks), 2) + " wall hours on " + std::to_string(ranks) +
         (ranks == 1 ? " rank" : " ranks") + " at " + efficiency.str() + " efficiency";
  return s;
}

std::string CostEstimate::part_line(std::size_t i) const {
  const Part& p = parts.at(i);
  return std::to_string(p.group.bodies) + " bodies x " + std::to_string(steps) +
         " steps = " + body_steps_text(p.body_steps) + " body-steps, ~" +
         short_number(p.core_seconds / 3600.0, 2) + " core-hours at " + rate_text(p.rate);
}

}  // namespace seeddem
