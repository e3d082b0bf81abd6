#include "analysis/doe_optimize.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace seeddem::analysis {
namespace {

using Json = nlohmann::ordered_json;

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

std::optional<double> to_number(const std::string& text) {
  const std::string cell = trim(text);
  if (cell.empty()) return std::nullopt;
  double value = 0.0;
  const char* begin = cell.data();
  if (*begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, cell.data() + cell.size(), value);
  if (ec != std::errc() || ptr != cell.data() + cell.size() || !std::isfinite(value))
    return std::nullopt;
  return value;
}

// Position and length of the first comparison operator at or after `from`.
std::pair<std::size_t, std::size_t> find_operator(const std::string& text, std::size_t from) {
  for (std::size_t i = from; i < text.size(); ++i) {
    if (text[i] == '<' || text[i] == '>') {
      const bool with_equals = i + 1 < text.size() && text[i + 1] == '=';
      return {i, with_equals ? 2 : 1};
    }
  }
  return {std::string::npos, 0};
}

struct GoalLimits {
  ResponseGoal goal;
  double low = 0.0, high = 0.0;
};

// Derringer-Suich one-sided and two-sided desirabilities (weight 1).
double desirability(const GoalLimits& limits, double y) {
  const double low = limits.low, high = limits.high;
  switch (limits.goal.kind) {
    case GoalKind::kNone:
      return 1.0;
    case GoalKind::kInRange:
      return (y >= low && y <= high) ? 1.0 : 0.0;
    case GoalKind::kMaximize:
      if (y < low) return 0.0;
      if (y >= high || high <= low) return 1.0;
      return (y - low) / (high - low);
    case GoalKind::kMinimize:
      if (y > high) return 0.0;
      if (y <= low || high <= low) return 1.0;
      return (high - y) / (high - low);
    case GoalKind::kTarget: {
      const double target = limits.goal.target;
      if (y < low || y > high) return 0.0;
      if (y <= target) return target > low ? (y - low) / (target - low) : 1.0;
      return high > target ? (high - y) / (high - target) : 1.0;
    }
  }
  return 0.0;
}

std::string number_text(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value == 0.0 ? 0.0 : value);
  return buffer;
}

}  // namespace

ResponseConstraint parse_constraint(const std::string& text) {
  ResponseConstraint constraint;
  constraint.text = text;
  const std::string expected =
      "constraint '" + text + "': expected NAME>=VALUE, NAME<=VALUE or LOW<=NAME<=HIGH";
  const auto [first, first_length] = find_operator(text, 0);
  if (first == std::string::npos) throw DoeInputError(expected);
  const auto [second, second_length] = find_operator(text, first + first_length);
  const auto bound = [&](const std::string& part) {
    const auto value = to_number(part);
    if (!value) throw DoeInputError(expected + " ('" + trim(part) + "' is not a number)");
    return *value;
  };
  const std::string left = trim(text.substr(0, first));
  if (second == std::string::npos) {
    const std::string right = trim(text.substr(first + first_length));
    const bool greater = text[first] == '>';
    // NAME>=V or V<=NAME (and the mirrored forms).
    if (!to_number(left)) {
      constraint.response = left;
      (greater ? constraint.lower : constraint.upper) = bound(right);
    } else {
      constraint.response = right;
      (greater ? constraint.upper : constraint.lower) = bound(left);
    }
  } else {
    if (text[first] != text[second]) throw DoeInputError(expected);
    const std::string middle =
        trim(text.substr(first + first_length, second - first - first_length));
    const std::string right = trim(text.substr(second + second_length));
    constraint.response = middle;
    const double a = bound(left), b = bound(right);
    constraint.lower = std::min(a, b);
    constraint.upper = std::max(a, b);
    if ((text[first] == '<' && a > b) || (text[first] == '>' && a < b))
      throw DoeInputError("constraint '" + text + "': the bounds are in the wrong order");
  }
  if (constraint.response.empty() || to_number(constraint.response)) throw DoeInputError(expected);
  return constraint;
}

ResponseGoal parse_goal(const std::string& text) {
  ResponseGoal goal;
  if (text == "max" || text == "maximize") {
    goal.kind = GoalKind::kMaximize;
  } else if (text == "min" || text == "minimize") {
    goal.kind = GoalKind::kMinimize;
  } else if (text == "range" || text == "in-range") {
    goal.kind = GoalKind::kInRange;
  } else if (text == "none") {
    goal.kind = GoalKind::kNone;
  } else if (text.starts_with("target=")) {
    const auto value = to_number(text.substr(7));
    if (!value) throw DoeInputError("goal '" + text + "': target must be a number");
    goal.kind = GoalKind::kTarget;
    goal.target = *value;
  } else {
    throw DoeInputError("goal '" + text + "': expected max, min, target=VALUE, range or none");
  }
  return goal;
}

OptimizeResult optimize_response_surfaces(const std::vector<ResponseSurfaceFit>& fits,
                                          const OptimizeOptions& options) {
  if (fits.empty()) throw DoeInputError("no fitted models given");
  OptimizeResult result;
  result.factors = fits.front().factors;
  const auto& factors = result.factors;
  const std::size_t k = factors.size();
  for (const auto& fit : fits) {
    bool same = fit.factors.size() == k;
    for (std::size_t j = 0; same && j < k; ++j)
      same = fit.factors[j].name == factors[j].name && fit.factors[j].low == factors[j].low &&
             fit.factors[j].high == factors[j].high;
    if (!same)
      throw DoeInputError("fit of '" + fit.response + "' has other factors or ranges than '" +
                          fits.front().response + "': all fits must share one design");
    if (std::find(result.responses.begin(), result.responses.end(), fit.response) !=
        result.responses.end())
      throw DoeInputError("response '" + fit.response + "' is given twice");
    result.responses.push_back(fit.response);
  }
  const auto response_index = [&](const std::string& name, const std::string& context) {
    const auto it = std::find(result.responses.begin(), result.responses.end(), name);
    if (it == result.responses.end())
      throw DoeInputError(context + ": no fitted model for response '" + name + "'");
    return static_cast<std::size_t>(it - result.responses.begin());
  };
  const auto factor_index = [&](const std::string& name, const std::string& context) {
    for (std::size_t j = 0; j < k; ++j)
      if (factors[j].name == name) return j;
    throw DoeInputError(context + ": unknown factor '" + name + "'");
  };

  std::vector<std::optional<double>> fixed_value(k);
  for (const auto& [name, value] : options.fixed) {
    if (!std::isfinite(value)) throw DoeInputError("--fix " + name + ": value must be finite");
    fixed_value[factor_index(name, "--fix " + name)] = value;
  }
  result.search_range.resize(k);
  std::vector<std::size_t> free;
  for (std::size_t j = 0; j < k; ++j) {
    result.search_range[j] = {factors[j].low, factors[j].high};
    if (fixed_value[j]) {
      result.search_range[j] = {*fixed_value[j], *fixed_value[j]};
      if (*fixed_value[j] < factors[j].low || *fixed_value[j] > factors[j].high)
        result.extrapolating = true;
    } else {
      free.push_back(j);
      result.region.free_factors.push_back(factors[j].name);
    }
  }
  for (const auto& [name, range] : options.ranges) {
    const std::size_t j = factor_index(name, "--range " + name);
    if (fixed_value[j]) throw DoeInputError("--range " + name + ": the factor is fixed");
    if (!(range.first < range.second) || !std::isfinite(range.first) ||
        !std::isfinite(range.second))
      throw DoeInputError("--range " + name + ": min " + number_text(range.first) +
                          " must be below max " + number_text(range.second));
    result.search_range[j] = range;
    if (range.first < factors[j].low || range.second > factors[j].high) result.extrapolating = true;
  }
  if (options.grid_points != 0 && options.grid_points < 2)
    throw DoeInputError("--grid must be >= 2");
  OptimizeOptions opts = options;
  if (opts.grid_points == 0) {
    opts.grid_points = 201;
    while (opts.grid_points > 2 &&
           std::pow(static_cast<double>(opts.grid_points), static_cast<double>(free.size())) > 1e6)
      --opts.grid_points;
  }
  double grid_total = 1.0;
  for (std::size_t f = 0; f < free.size(); ++f) grid_total *= opts.grid_points;
  if (grid_total > 4e6)
    throw DoeInputError("grid of " + number_text(grid_total) +
                        " points: fix more factors or lower --grid");

  // Goals and their desirability limits.
  std::vector<std::optional<double>> lower(fits.size()), upper(fits.size());
  for (const auto& constraint : options.constraints) {
    const std::size_t r =
        response_index(constraint.response, "constraint '" + constraint.text + "'");
    if (constraint.lower)
      lower[r] = lower[r] ? std::max(*lower[r], *constraint.lower) : *constraint.lower;
    if (constraint.upper)
      upper[r] = upper[r] ? std::min(*upper[r], *constraint.upper) : *constraint.upper;
  }
  std::vector<GoalLimits> limits(fits.size());
  for (std::size_t r = 0; r < fits.size(); ++r) {
    if (lower[r] && upper[r] && *lower[r] > *upper[r])
      throw DoeInputError("constraints on '" + result.responses[r] + "' exclude each other");
    const auto given = options.goals.find(result.responses[r]);
    if (given != options.goals.end()) {
      limits[r].goal = given->second;
    } else if (lower[r] && upper[r]) {
      limits[r].goal.kind = GoalKind::kInRange;
    } else if (lower[r]) {
      limits[r].goal.kind = GoalKind::kMaximize;
    } else if (upper[r]) {
      limits[r].goal.kind = GoalKind::kMinimize;
    }
  }
  for (const auto& [name, goal] : options.goals) response_index(name, "--goal " + name);
  // Without a goal every point is as good as any: the first grid point used
  // to be reported as the "optimum" (issue 25).
  if (std::none_of(limits.begin(), limits.end(),
                   [](const GoalLimits& l) { return l.goal.kind != GoalKind::kNone; }))
    throw DoeInputError(
        "nothing to optimise: give a goal (--goal RESPONSE=max, min, target=VALUE or range) or a "
        "constraint (--constraint 'LOW <= RESPONSE <= HIGH') for at least one response");

  // Grid over the free factors (row-major, first free factor fastest).
  const std::size_t points = static_cast<std::size_t>(grid_total);
  std::vector<double> x(k);
  const auto point_values = [&](std::size_t index) {
    for (std::size_t j = 0; j < k; ++j)
      if (fixed_value[j]) x[j] = *fixed_value[j];
    for (std::size_t f = 0; f < free.size(); ++f) {
      const std::size_t step = index % opts.grid_points;
      index /= opts.grid_points;
      const auto [low, high] = result.search_range[free[f]];
      x[free[f]] = low + (high - low) * static_cast<double>(step) / (opts.grid_points - 1);
    }
  };
  const auto predict_all = [&](const std::vector<double>& actual) {
    std::vector<double> prediction(fits.size());
    for (std::size_t r = 0; r < fits.size(); ++r) prediction[r] = fits[r].predict_actual(actual);
    return prediction;
  };
  const auto is_feasible = [&](const std::vector<double>& prediction) {
    for (std::size_t r = 0; r < fits.size(); ++r) {
      if (lower[r] && prediction[r] < *lower[r]) return false;
      if (upper[r] && prediction[r] > *upper[r]) return false;
    }
    return true;
  };

  result.grid_free_values.reserve(points);
  result.grid_predictions.reserve(points);
  std::vector<double> grid_min(fits.size(), std::numeric_limits<double>::infinity());
  std::vector<double> grid_max(fits.size(), -std::numeric_limits<double>::infinity());
  result.region.min.assign(free.size(), std::numeric_limits<double>::infinity());
  result.region.max.assign(free.size(), -std::numeric_limits<double>::infinity());
  result.region.grid_points = points;
  for (std::size_t index = 0; index < points; ++index) {
    point_values(index);
    auto prediction = predict_all(x);
    const bool feasible = is_feasible(prediction);
    std::vector<double> free_values(free.size());
    for (std::size_t f = 0; f < free.size(); ++f) free_values[f] = x[free[f]];
    for (std::size_t r = 0; r < fits.size(); ++r) {
      grid_min[r] = std::min(grid_min[r], prediction[r]);
      grid_max[r] = std::max(grid_max[r], prediction[r]);
    }
    if (feasible) {
      ++result.region.feasible_points;
      for (std::size_t f = 0; f < free.size(); ++f) {
        result.region.min[f] = std::min(result.region.min[f], free_values[f]);
        result.region.max[f] = std::max(result.region.max[f], free_values[f]);
      }
    }
    result.grid_free_values.push_back(std::move(free_values));
    result.grid_predictions.push_back(std::move(prediction));
    result.grid_feasible.push_back(feasible);
  }
  if (result.region.empty()) {
    result.region.min.assign(free.size(), 0.0);  // no infinities in the output
    result.region.max.assign(free.size(), 0.0);
  }
  // Missing desirability limits: the constraint, else the wider of the
  // observed data and the predictions over the search space.
  for (std::size_t r = 0; r < fits.size(); ++r) {
    limits[r].low = lower[r].value_or(std::min(fits[r].observed_min, grid_min[r]));
    limits[r].high = upper[r].value_or(std::max(fits[r].observed_max, grid_max[r]));
  }
  bool any_goal = false;
  for (const auto& limit : limits) any_goal = any_goal || limit.goal.kind != GoalKind::kNone;
  const auto overall = [&](const std::vector<double>& prediction) {
    if (!any_goal) return is_feasible(prediction) ? 1.0 : 0.0;
    double log_sum = 0.0;
    int count = 0;
    for (std::size_t r = 0; r < fits.size(); ++r) {
      if (limits[r].goal.kind == GoalKind::kNone) continue;
      const double d = desirability(limits[r], prediction[r]);
      if (d <= 0.0) return 0.0;
      log_sum += std::log(d);
      ++count;
    }
    return std::exp(log_sum / count);
  };
  // Best grid point, feasible ones first, then refined by compass search.
  const auto score = [&](const std::vector<double>& actual) {
    const auto prediction = predict_all(actual);
    return std::pair<bool, double>(is_feasible(prediction), overall(prediction));
  };
  std::size_t best_index = 0;
  std::pair<bool, double> best_score{false, -1.0};
  for (std::size_t index = 0; index < points; ++index) {
    const std::pair<bool, double> s(result.grid_feasible[index],
                                    overall(result.grid_predictions[index]));
    if (s > best_score) {
      best_score = s;
      best_index = index;
    }
  }
  point_values(best_index);
  std::vector<double> best = x;
  for (std::size_t f = 0; f < free.size(); ++f) {
    const auto [low, high] = result.search_range[free[f]];
    double step = (high - low) / (opts.grid_points - 1);
    while (step > 1e-9 * (high - low)) {
      bool improved = false;
      for (double direction : {-1.0, 1.0}) {
        auto trial = best;
        trial[free[f]] = std::clamp(best[free[f]] + direction * step, low, high);
        const auto s = score(trial);
        if (s > best_score) {
          best_score = s;
          best = trial;
          improved = true;
        }
      }
      if (!improved) step *= 0.5;
    }
  }
  result.optimum.factors = best;
  const auto prediction = predict_all(best);
  for (std::size_t r = 0; r < fits.size(); ++r) {
    result.optimum.predictions[result.responses[r]] = prediction[r];
    if (limits[r].goal.kind != GoalKind::kNone)
      result.optimum.desirability_of[result.responses[r]] = desirability(limits[r], prediction[r]);
  }
  result.optimum.feasible = best_score.first;
  result.optimum.desirability = std::max(best_score.second, 0.0);
  for (std::size_t r = 0; r < fits.size(); ++r) {
    const double v = prediction[r], lo = fits[r].observed_min, hi = fits[r].observed_max;
    if (v < lo || v > hi)
      result.warnings.push_back(result.responses[r] + " = " + number_text(v) +
                                " at the optimum is outside the range observed in the runs (" +
                                number_text(lo) + " .. " + number_text(hi) +
                                "): the model extrapolates there (a % index below 0 or above 100 "
                                "is not possible)");
  }
  return result;
}

std::string format_optimize_report(const OptimizeResult& result) {
  std::ostringstream out;
  const auto& factors = result.factors;
  out << "Search space:";
  for (std::size_t j = 0; j < factors.size(); ++j) {
    const auto [low, high] = result.search_range[j];
    out << "  " << factors[j].name
        << (low == high ? " = " + number_text(low)
                        : " " + number_text(low) + ".." + number_text(high))
        << (factors[j].unit.empty() ? "" : " " + factors[j].unit);
  }
  out << '\n';
  if (result.extrapolating)
    out << "WARNING: the search space leaves the design range: the models extrapolate there\n";
  const auto& region = result.region;
  out << "Feasible region: " << region.feasible_points << " of " << region.grid_points
      << " grid points";
  if (region.empty()) {
    out << ": EMPTY (no setting satisfies every constraint)\n";
  } else {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), " (%.2f %%)",
                  100.0 * region.feasible_points / region.grid_points);
    out << buffer << '\n';
    for (std::size_t f = 0; f < region.free_factors.size(); ++f) {
      std::size_t j = 0;
      while (factors[j].name != region.free_factors[f]) ++j;
      out << "  " << region.free_factors[f] << ": " << number_text(region.min[f]) << " .. "
          << number_text(region.max[f]) << (factors[j].unit.empty() ? "" : " " + factors[j].unit)
          << '\n';
    }
  }
  out << "Desirability optimum" << (result.optimum.feasible ? "" : " (NOT feasible)") << ":";
  for (std::size_t j = 0; j < factors.size(); ++j)
    out << "  " << factors[j].name << " = " << number_text(result.optimum.factors[j]);
  out << "\n  D = " << number_text(result.optimum.desirability) << ";";
  for (const auto& response : result.responses)
    out << "  " << response << " = " << number_text(result.optimum.predictions.at(response));
  out << '\n';
  for (const auto& warning : result.warnings) out << "WARNING: " << warning << '\n';
  return out.str();
}

std::string optimize_to_json(const OptimizeResult& result, bool with_grid) {
  Json json;
  Json factors = Json::array();
  for (std::size_t j = 0; j < result.factors.size(); ++j) {
    const auto& factor = result.factors[j];
    factors.push_back({{"name", factor.name},
                       {"low", factor.low},
                       {"high", factor.high},
                       {"unit", factor.unit},
                       {"search_min", result.search_range[j].first},
                       {"search_max", result.search_range[j].second}});
  }
  json["factors"] = factors;
  json["responses"] = result.responses;
  json["extrapolating"] = result.extrapolating;
  json["warnings"] = result.warnings;
  Json region;
  region["free_factors"] = result.region.free_factors;
  region["feasible_points"] = result.region.feasible_points;
  region["grid_points"] = result.region.grid_points;
  region["empty"] = result.region.empty();
  Json bounds = Json::object();
  for (std::size_t f = 0; f < result.region.free_factors.size(); ++f) {
    if (result.region.empty())
      bounds[result.region.free_factors[f]] = nullptr;
    else
      bounds[result.region.free_factors[f]] = {result.region.min[f], result.region.max[f]};
  }
  region["bounds"] = bounds;
  json["region"] = region;
  Json optimum;
  Json settings = Json::object();
  for (std::size_t j = 0; j < result.factors.size(); ++j)
    settings[result.factors[j].name] = result.optimum.factors[j];
  optimum["factors"] = settings;
  optimum["predictions"] = result.optimum.predictions;
  optimum["desirability_of"] = result.optimum.desirability_of;
  optimum["desirability"] = result.optimum.desirability;
  optimum["feasible"] = result.optimum.feasible;
  json["optimum"] = optimum;
  if (with_grid) {
    Json grid;
    grid["free_values"] = result.grid_free_values;
    grid["predictions"] = result.grid_predictions;
    Json feasible = Json::array();
    for (bool f : result.grid_feasible) feasible.push_back(f);
    grid["feasible"] = feasible;
    json["grid"] = grid;
  }
  return json.dump(2) + "\n";
}

}  // namespace seeddem::analysis
