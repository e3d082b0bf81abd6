#pragma once
// Parameter optimisation on fitted response surfaces (paper 001 section
// 3.2.4, eq. (22), Figure 12): the region of the free factors where every
// response constraint holds, found on a grid, and a desirability optimum
// (Derringer & Suich 1980, as Design-Expert's numerical optimisation).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/response_surface.hpp"

namespace seeddem::analysis {

// "QI_O>=94", "MI_O<=2.5", "94<=QI_O<=100" (also > and <, treated as >= and <=).
struct ResponseConstraint {
  std::string response;
  std::optional<double> lower, upper;
  std::string text;  // as given, for messages
};
ResponseConstraint parse_constraint(const std::string& text);

enum class GoalKind { kNone, kMaximize, kMinimize, kTarget, kInRange };
struct ResponseGoal {
  GoalKind kind = GoalKind::kNone;
  double target = 0.0;  // for kTarget
};
// "max", "min", "target=VALUE", "range", "none".
ResponseGoal parse_goal(const std::string& text);

struct OptimizeOptions {
  std::vector<ResponseConstraint> constraints;
  std::map<std::string, double> fixed;  // factor -> actual value (e.g. CA = 60)
  // Search range of a free factor in actual units; default the factor's
  // range. Wider ranges extrapolate the models and are flagged.
  std::map<std::string, std::pair<double, double>> ranges;
  // Goals per response; a constrained response without a goal gets max for a
  // lower bound only, min for an upper bound only, in-range for both.
  std::map<std::string, ResponseGoal> goals;
  // Grid points per free factor; 0: automatic, 201 for one or two free
  // factors and as many as keep the grid within 1e6 points for more (the
  // paper's three factors: 100; a fixed 201 was 8.1e6 points and refused).
  int grid_points = 0;
};

struct FeasibleRegion {
  std::vector<std::string> free_factors;
  std::vector<double> min, max;  // bounding box of the feasible grid points, actual units
  std::size_t feasible_points = 0;
  std::size_t grid_points = 0;
  bool empty() const { return feasible_points == 0; }
};

struct DesirabilityOptimum {
  std::vector<double> factors;  // all factors, actual units, fit factor order
  std::map<std::string, double> predictions;
  std::map<std::string, double> desirability_of;  // per response with a goal
  double desirability = 0.0;                      // geometric mean
  bool feasible = false;                          // all constraints hold there
};

struct OptimizeResult {
  std::vector<DoeFactor> factors;
  std::vector<std::string> responses;
  std::vector<std::pair<double, double>> search_range;  // per factor, actual
  bool extrapolating = false;                           // some search range leaves the design range
  // Predictions at the optimum outside the responses' observed ranges (the
  // model extrapolates in the response: e.g. a miss index of -1.67 %).
  std::vector<std::string> warnings;
  FeasibleRegion region;
  DesirabilityOptimum optimum;
  // The grid: actual factor values of free factors per point, predictions,
  // feasibility (for plots).
  std::vector<std::vector<double>> grid_free_values;
  std::vector<std::vector<double>> grid_predictions;  // [point][response]
  std::vector<bool> grid_feasible;
};

// All fits must share the same factors (names and ranges). Throws
// DoeInputError for unknown responses/factors, bad ranges, or a constraint
// on a response with no fit.
OptimizeResult optimize_response_surfaces(const std::vector<ResponseSurfaceFit>& fits,
                                          const OptimizeOptions& options);

std::string format_optimize_report(const OptimizeResult& result);
std::string optimize_to_json(const OptimizeResult& result, bool with_grid);

}  // namespace seeddem::analysis
