#pragma once
// The expected cost of a scene, printed by `seeddem check`: body-steps
// (bodies x steps, summed over the insertions) times the measured cost of one
// body-step of each insertion's contact shape (core/measured_rates.hpp, the
// one table of numbers). Multi-sphere clumps whose sub-sphere count k is not
// in the table get a rate interpolated, or extrapolated, linearly in k from
// the two nearest measured k; the description says which.
//
// What it does not know: bodies that leave the domain during the run (the
// count at t = 0 is used, so the estimate is an upper bound there), how
// dense the contacts are (the rates are a vibrated bed's), and the load of
// the machine (the rates varied 2-3x between runs).
#include <string>
#include <vector>

#include "core/measured_rates.hpp"

namespace seeddem {

// What one insertion puts in the scene.
struct BodyGroup {
  measured::RateShape shape = measured::RateShape::sphere;
  int spheres = 0;             // multisphere: sub-spheres per body
  bool triaxial_fill = false;  // multisphere: fill: triaxial (the rates are chain fills')
  long long bodies = 0;
};

// The rate used for one group, and in words where it comes from.
struct RateUsed {
  double us_per_body_step = 0;
  std::string shape;  // "sphere", "ellipsoid", "multisphere k = 7"
  std::string how;    // "measured", "interpolated linearly in k between the measured k = 5 and 9"
  std::string source;
};

// Throws std::logic_error if the table has no row for the group's shape.
RateUsed body_step_rate(const BodyGroup& group);

struct CostEstimate {
  struct Part {
    BodyGroup group;
    RateUsed rate;
    double body_steps = 0;
    double core_seconds = 0;
  };
  std::vector<Part> parts;  // one per insertion, in input order
  long long steps = 0;
  double body_steps = 0;    // sum over the parts (exact below 2^53)
  double core_seconds = 0;  // sum over the parts
  double core_hours() const { return core_seconds / 3600.0; }
  // On `ranks` ranks at the given parallel efficiency.
  double wall_hours(int ranks, double efficiency = measured::kAssumedParallelEfficiency) const {
    return core_hours() / (ranks * efficiency);
  }
  // One line: "1.2e9 body-steps, ~1.4 core-hours at 4.09 us/body-step
  // (ellipsoid, measured: scaling/shapes/README.md)"; with several parts the
  // rates are left to part_line(). ranks > 0 appends the wall time.
  std::string summary_line(int ranks = 0) const;
  // "600 bodies x 20000 steps = 1.2e7 body-steps at 4.09 us/body-step (...)"
  std::string part_line(std::size_t i) const;
};

CostEstimate estimate_cost(const std::vector<BodyGroup>& groups, long long steps);

// v with `digits` significant digits: plain below 1e6 and from 1e-3 on
// ("17500", "1.4", "0.0037"), otherwise "1.2e9", "3.7e-6".
std::string short_number(double v, int digits);

}  // namespace seeddem
