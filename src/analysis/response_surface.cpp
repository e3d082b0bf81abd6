#include "analysis/response_surface.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/least_squares.hpp"

namespace seeddem::analysis {
namespace {

using Json = nlohmann::ordered_json;

// Upper tail P(F > f) of F(df1, df2), from Boost.Math.
double f_upper_tail(double f, int df1, int df2) {
  const boost::math::fisher_f_distribution<double> distribution(df1, df2);
  return boost::math::cdf(boost::math::complement(distribution, std::max(f, 0.0)));
}

double student_t_quantile(double probability, int df) {
  const boost::math::students_t_distribution<double> distribution(df);
  return boost::math::quantile(distribution, probability);
}

double term_value(const ModelTerm& term, const std::vector<double>& x) {
  double value = 1.0;
  for (std::size_t j = 0; j < term.powers.size(); ++j)
    for (int p = 0; p < term.powers[j]; ++p) value *= x[j];
  return value;
}

Eigen::MatrixXd model_matrix(const Eigen::MatrixXd& x, const std::vector<ModelTerm>& terms) {
  Eigen::MatrixXd design(x.rows(), terms.size() + 1);
  std::vector<double> row(x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (Eigen::Index j = 0; j < x.cols(); ++j) row[j] = x(i, j);
    design(i, 0) = 1.0;
    for (std::size_t t = 0; t < terms.size(); ++t) design(i, t + 1) = term_value(terms[t], row);
  }
  return design;
}

// Every term's divisors are in the model: then the coded and the actual
// polynomial span the same space and convert exactly into each other.
bool is_hierarchical(const std::vector<ModelTerm>& terms) {
  for (const auto& term : terms) {
    for (std::size_t j = 0; j < term.powers.size(); ++j) {
      if (term.powers[j] == 0) continue;
      ModelTerm divisor = term;
      --divisor.powers[j];
      if (divisor.degree() == 0) continue;
      if (std::find(terms.begin(), terms.end(), divisor) == terms.end()) return false;
    }
  }
  return true;
}

// Exact substitution coded_j = (actual_j - c_j) / h_j into the coded
// polynomial, collected by monomial (powers -> coefficient).
std::map<std::vector<int>, double> coded_to_actual(const ResponseSurfaceFit& fit) {
  const std::size_t k = fit.factors.size();
  std::map<std::vector<int>, double> actual;
  actual[std::vector<int>(k, 0)] += fit.intercept_coded;
  for (const auto& term : fit.terms) {
    // Product over factors of sum_r binom(p, r) a^r (-c)^(p-r) / h^p.
    std::map<std::vector<int>, double> product{{std::vector<int>(k, 0), term.coef_coded}};
    for (std::size_t j = 0; j < k; ++j) {
      const int p = term.term.powers[j];
      if (p == 0) continue;
      const double c = fit.factors[j].centre(), h = fit.factors[j].half_range();
      std::map<std::vector<int>, double> next;
      for (const auto& [powers, coef] : product) {
        double binomial = 1.0;
        for (int r = 0; r <= p; ++r) {
          if (r > 0) binomial = binomial * (p - r + 1) / r;
          auto new_powers = powers;
          new_powers[j] += r;
          next[new_powers] += coef * binomial * std::pow(-c, p - r) / std::pow(h, p);
        }
      }
      product = std::move(next);
    }
    for (const auto& [powers, coef] : product) actual[powers] += coef;
  }
  return actual;
}

// Least-squares fit of the model's terms in actual units (what
// Design-Expert reports as the actual equation of a non-hierarchical model).
// Columns are centred and scaled before the PETSc solve so that, e.g.,
// CA^2 ~ 5000 next to the intercept does not slow LSQR; this is a change of
// basis within the same column space (the intercept absorbs the centring).
void refit_in_actual_units(ResponseSurfaceFit& fit, const Eigen::MatrixXd& coded,
                           const Eigen::VectorXd& y) {
  Eigen::MatrixXd actual = coded;
  for (Eigen::Index j = 0; j < coded.cols(); ++j)
    for (Eigen::Index i = 0; i < coded.rows(); ++i)
      actual(i, j) = fit.factors[j].to_actual(coded(i, j));
  std::vector<ModelTerm> terms;
  for (const auto& term : fit.terms) terms.push_back(term.term);
  Eigen::MatrixXd columns = model_matrix(actual, terms);
  Eigen::VectorXd column_mean = Eigen::VectorXd::Zero(columns.cols());
  Eigen::VectorXd column_scale = Eigen::VectorXd::Ones(columns.cols());
  for (Eigen::Index t = 1; t < columns.cols(); ++t) {
    column_mean(t) = columns.col(t).mean();
    columns.col(t).array() -= column_mean(t);
    const double norm = columns.col(t).norm();
    if (norm > 0.0) column_scale(t) = norm;
    columns.col(t) /= column_scale(t);
  }
  const auto solution = solve_least_squares(columns, y);
  double intercept = solution.coef(0);
  for (Eigen::Index t = 1; t < columns.cols(); ++t) {
    const double coef = solution.coef(t) / column_scale(t);
    fit.terms[t - 1].coef_actual = coef;
    intercept -= coef * column_mean(t);
  }
  fit.intercept_actual = intercept;
}

int count_distinct_points(const Eigen::MatrixXd& coded, std::vector<int>& group_of_row) {
  // Replicates are rows with the same coded settings (to print precision).
  std::map<std::vector<long long>, int> groups;
  group_of_row.assign(coded.rows(), 0);
  for (Eigen::Index i = 0; i < coded.rows(); ++i) {
    std::vector<long long> key(coded.cols());
    for (Eigen::Index j = 0; j < coded.cols(); ++j) key[j] = std::llround(coded(i, j) * 1e8);
    const auto [it, inserted] = groups.emplace(key, static_cast<int>(groups.size()));
    group_of_row[i] = it->second;
  }
  return static_cast<int>(groups.size());
}

// One least-squares fit of the given terms with its full ANOVA.
ResponseSurfaceFit fit_terms(const Eigen::MatrixXd& coded, const Eigen::VectorXd& y,
                             const std::vector<DoeFactor>& factors, const std::string& response,
                             const std::vector<ModelTerm>& terms, const FitOptions& options) {
  const int n = static_cast<int>(y.size());
  const int p = static_cast<int>(terms.size()) + 1;
  ResponseSurfaceFit fit;
  fit.response = response;
  fit.factors = factors;
  fit.runs = n;
  fit.mean = y.mean();
  fit.observed_min = y.minCoeff();
  fit.observed_max = y.maxCoeff();

  std::vector<int> group_of_row;
  fit.distinct_points = count_distinct_points(coded, group_of_row);
  if (fit.distinct_points < p)
    throw DoeInputError("response '" + response + "': the design has " +
                        std::to_string(fit.distinct_points) +
                        " distinct points but the model has " + std::to_string(p) +
                        " terms (intercept included): add runs or fit a smaller model");

  const Eigen::MatrixXd design = model_matrix(coded, terms);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> pivoted(design);
  pivoted.setThreshold(1e-10);
  if (pivoted.rank() < p) {
    std::string aliased;
    const auto& permutation = pivoted.colsPermutation().indices();
    for (Eigen::Index r = pivoted.rank(); r < p; ++r) {
      const int column = permutation(r);
      aliased += (aliased.empty() ? "" : ", ") +
                 (column == 0 ? std::string("intercept") : terms[column - 1].name(factors));
    }
    throw DoeInputError("response '" + response + "': model terms are aliased (linearly " +
                        "dependent on the others in this design): " + aliased);
  }

  // paper 001 eq. (14)-(21): least-squares coefficients, solved with PETSc.
  const LeastSquaresResult solution = solve_least_squares(design, y);
  const Eigen::VectorXd& coef = solution.coef;
  const Eigen::VectorXd fitted = design * coef;
  const Eigen::VectorXd residuals = y - fitted;
  const double ss_residual = residuals.squaredNorm();
  const double ss_total = (y.array() - fit.mean).square().sum();
  const int df_residual = n - p;

  // (X'X)^-1 from the R factor of X (better conditioned than inverting X'X).
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(design);
  const Eigen::MatrixXd r_factor = qr.matrixQR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd r_inverse =
      r_factor.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd covariance_unscaled = r_inverse * r_inverse.transpose();

  const std::optional<double> ms_residual =
      df_residual > 0 ? std::optional<double>(ss_residual / df_residual) : std::nullopt;
  const bool residual_usable = ms_residual && *ms_residual > 0.0;

  fit.intercept_coded = coef(0);
  if (ms_residual) fit.intercept_std_error = std::sqrt(*ms_residual * covariance_unscaled(0, 0));
  // Only used when ms_residual exists, i.e. df_residual > 0.
  const double t_quantile =
      df_residual > 0 ? student_t_quantile(0.5 + 0.5 * options.confidence, df_residual) : 0.0;
  for (std::size_t t = 0; t < terms.size(); ++t) {
    TermResult result;
    result.term = terms[t];
    result.name = terms[t].name(factors);
    result.coef_coded = coef(t + 1);
    const double c_jj = covariance_unscaled(t + 1, t + 1);
    // Partial (type III) SS of a one-DF term: b_j^2 / [(X'X)^-1]_jj.
    result.anova.ss = result.coef_coded * result.coef_coded / c_jj;
    result.anova.df = 1;
    result.anova.mean_square = result.anova.ss;
    if (residual_usable) {
      result.anova.f_value = result.anova.ss / *ms_residual;
      result.anova.p_value = f_upper_tail(*result.anova.f_value, 1, df_residual);
    }
    if (ms_residual) {
      result.std_error = std::sqrt(*ms_residual * c_jj);
      result.ci_low = result.coef_coded - t_quantile * *result.std_error;
      result.ci_high = result.coef_coded + t_quantile * *result.std_error;
    }
    const double column_ss = (design.col(t + 1).array() - design.col(t + 1).mean()).square().sum();
    result.vif = c_jj * column_ss;
    fit.terms.push_back(result);
  }

  fit.cor_total = {ss_total, n - 1, ss_total / (n - 1), std::nullopt, std::nullopt};
  fit.residual = {ss_residual, df_residual, ms_residual, std::nullopt, std::nullopt};
  fit.model_row.ss = std::max(ss_total - ss_residual, 0.0);
  fit.model_row.df = p - 1;
  if (p > 1) {
    fit.model_row.mean_square = fit.model_row.ss / (p - 1);
    if (residual_usable) {
      fit.model_row.f_value = *fit.model_row.mean_square / *ms_residual;
      fit.model_row.p_value = f_upper_tail(*fit.model_row.f_value, p - 1, df_residual);
    }
  }

  // Pure error from replicated points, lack of fit the rest of the residual.
  std::vector<double> group_sum(fit.distinct_points, 0.0);
  std::vector<int> group_count(fit.distinct_points, 0);
  for (int i = 0; i < n; ++i) {
    group_sum[group_of_row[i]] += y(i);
    ++group_count[group_of_row[i]];
  }
  double ss_pure_error = 0.0;
  for (int i = 0; i < n; ++i) {
    const double group_mean = group_sum[group_of_row[i]] / group_count[group_of_row[i]];
    ss_pure_error += (y(i) - group_mean) * (y(i) - group_mean);
  }
  const int df_pure_error = n - fit.distinct_points;
  const int df_lack_of_fit = fit.distinct_points - p;
  if (df_pure_error > 0) {
    fit.pure_error = AnovaRow{ss_pure_error, df_pure_error, ss_pure_error / df_pure_error,
                              std::nullopt, std::nullopt};
    if (df_lack_of_fit > 0) {
      AnovaRow lack;
      lack.ss = std::max(ss_residual - ss_pure_error, 0.0);
      lack.df = df_lack_of_fit;
      lack.mean_square = lack.ss / df_lack_of_fit;
      if (ss_pure_error > 0.0) {
        lack.f_value = *lack.mean_square / (ss_pure_error / df_pure_error);
        lack.p_value = f_upper_tail(*lack.f_value, df_lack_of_fit, df_pure_error);
      }
      fit.lack_of_fit = lack;
    }
  }

  fit.r2 = 1.0 - ss_residual / ss_total;
  if (ms_residual) {
    fit.r2_adj = 1.0 - *ms_residual / (ss_total / (n - 1));
    fit.std_dev = std::sqrt(*ms_residual);
    if (fit.mean != 0.0) fit.cv_percent = 100.0 * *fit.std_dev / std::abs(fit.mean);
  }
  // PRESS with leverages h_ii = x_i' (X'X)^-1 x_i: deleted residuals e_i / (1 - h_ii).
  double press = 0.0;
  bool press_defined = true;
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd row = design.row(i).transpose();
    const double leverage = row.dot(covariance_unscaled * row);
    if (leverage > 1.0 - 1e-10) {
      press_defined = false;
      break;
    }
    const double deleted = residuals(i) / (1.0 - leverage);
    press += deleted * deleted;
  }
  if (press_defined) {
    fit.press = press;
    fit.r2_pred = 1.0 - press / ss_total;
  }
  // Adequate precision (Design-Expert): range of predictions at the design
  // points over the mean prediction standard error, mean V(y_hat) = p s^2 / n.
  if (residual_usable)
    fit.adeq_precision = (fitted.maxCoeff() - fitted.minCoeff()) /
                         std::sqrt(static_cast<double>(p) * *ms_residual / n);

  fit.hierarchical = is_hierarchical(terms);
  if (fit.hierarchical) {
    const auto actual = coded_to_actual(fit);
    fit.intercept_actual = actual.at(std::vector<int>(factors.size(), 0));
    for (auto& term : fit.terms) term.coef_actual = actual.at(term.term.powers);
  } else {
    refit_in_actual_units(fit, coded, y);
  }
  return fit;
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

// Table numbers: 4 decimals, scientific for tiny non-zero values (like
// Table 4's 1.14E-13), blank when not defined.
std::string table_number(const std::optional<double>& value) {
  if (!value || !std::isfinite(*value)) return "";
  const double v = *value == 0.0 ? 0.0 : *value;
  if (v != 0.0 && std::abs(v) < 1e-3) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%.3E", v);
    return buffer;
  }
  return fixed(v, 4);
}

std::string p_text(const std::optional<double>& p) {
  if (!p) return "";
  if (*p < 1e-4) return "< 0.0001";
  return fixed(*p, 4);
}

std::string pad_left(const std::string& text, std::size_t width) {
  return text.size() >= width ? text : std::string(width - text.size(), ' ') + text;
}

std::string pad_right(const std::string& text, std::size_t width) {
  return text.size() >= width ? text : text + std::string(width - text.size(), ' ');
}

std::string signed_term(double coef, const std::string& name) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%+.6g", coef);
  std::string text = buffer;
  text.insert(1, " ");
  return " " + text + (name.empty() ? "" : " * " + name);
}

Json optional_json(const std::optional<double>& value) {
  if (value && std::isfinite(*value)) return *value;
  return nullptr;
}

Json anova_json(const AnovaRow& row) {
  Json json;
  json["ss"] = row.ss;
  json["df"] = row.df;
  json["mean_square"] = optional_json(row.mean_square);
  json["F"] = optional_json(row.f_value);
  json["p"] = optional_json(row.p_value);
  return json;
}

}  // namespace

ModelOrder parse_model_order(const std::string& text) {
  if (text == "linear") return ModelOrder::kLinear;
  if (text == "2fi") return ModelOrder::kTwoFactorInteraction;
  if (text == "quadratic") return ModelOrder::kQuadratic;
  throw DoeInputError("model '" + text + "': expected linear, 2fi or quadratic");
}

std::string model_order_name(ModelOrder order) {
  switch (order) {
    case ModelOrder::kLinear:
      return "linear";
    case ModelOrder::kTwoFactorInteraction:
      return "2fi";
    case ModelOrder::kQuadratic:
      return "quadratic";
  }
  return "?";
}

int ModelTerm::degree() const {
  int total = 0;
  for (int p : powers) total += p;
  return total;
}

std::string ModelTerm::name(const std::vector<DoeFactor>& factors) const {
  std::string text;
  for (std::size_t j = 0; j < powers.size(); ++j) {
    if (powers[j] == 0) continue;
    if (!text.empty()) text += "*";
    text += factors.at(j).name;
    if (powers[j] > 1) text += "^" + std::to_string(powers[j]);
  }
  return text;
}

bool ModelTerm::contains(const ModelTerm& other) const {
  if (other.powers.size() != powers.size() || other == *this) return false;
  for (std::size_t j = 0; j < powers.size(); ++j)
    if (other.powers[j] > powers[j]) return false;
  return other.degree() > 0;
}

std::vector<ModelTerm> model_terms(ModelOrder order, int factor_count) {
  std::vector<ModelTerm> terms;
  const auto unit = [&](int j) {
    ModelTerm term{std::vector<int>(factor_count, 0)};
    term.powers[j] = 1;
    return term;
  };
  for (int j = 0; j < factor_count; ++j) terms.push_back(unit(j));
  if (order == ModelOrder::kLinear) return terms;
  for (int a = 0; a < factor_count; ++a) {
    for (int b = a + 1; b < factor_count; ++b) {
      ModelTerm term = unit(a);
      term.powers[b] = 1;
      terms.push_back(term);
    }
  }
  if (order == ModelOrder::kTwoFactorInteraction) return terms;
  for (int j = 0; j < factor_count; ++j) {
    ModelTerm term = unit(j);
    term.powers[j] = 2;
    terms.push_back(term);
  }
  return terms;
}

ModelTerm parse_model_term(const std::string& text, const std::vector<DoeFactor>& factors) {
  ModelTerm term{std::vector<int>(factors.size(), 0)};
  std::istringstream stream(text);
  std::string part;
  while (std::getline(stream, part, '*')) {
    const auto first = part.find_first_not_of(' ');
    const auto last = part.find_last_not_of(' ');
    if (first == std::string::npos) throw DoeInputError("term '" + text + "': empty factor");
    part = part.substr(first, last - first + 1);
    int power = 1;
    const auto caret = part.find('^');
    if (caret != std::string::npos) {
      try {
        std::size_t used = 0;
        power = std::stoi(part.substr(caret + 1), &used);
        if (used != part.size() - caret - 1 || power < 1) throw std::invalid_argument(part);
      } catch (const std::exception&) {
        throw DoeInputError("term '" + text + "': bad power in '" + part + "'");
      }
      part = part.substr(0, caret);
    }
    const auto it = std::find_if(factors.begin(), factors.end(),
                                 [&](const DoeFactor& f) { return f.name == part; });
    if (it == factors.end()) {
      std::string known;
      for (const auto& f : factors) known += (known.empty() ? "" : ", ") + f.name;
      throw DoeInputError("term '" + text + "': unknown factor '" + part + "' (factors: " + known +
                          ")");
    }
    term.powers[it - factors.begin()] += power;
  }
  if (term.degree() == 0) throw DoeInputError("term '" + text + "' is empty");
  return term;
}

double ResponseSurfaceFit::predict_coded(const std::vector<double>& coded) const {
  double value = intercept_coded;
  for (const auto& term : terms) value += term.coef_coded * term_value(term.term, coded);
  return value;
}

double ResponseSurfaceFit::predict_actual(const std::vector<double>& actual) const {
  std::vector<double> coded(actual.size());
  for (std::size_t j = 0; j < actual.size(); ++j) coded[j] = factors.at(j).to_coded(actual[j]);
  return predict_coded(coded);
}

std::string ResponseSurfaceFit::coded_equation() const {
  std::string text = response + " =" + signed_term(intercept_coded, "");
  for (const auto& term : terms) text += signed_term(term.coef_coded, term.name);
  return text;
}

std::string ResponseSurfaceFit::actual_equation() const {
  std::string text = response + " =" + signed_term(intercept_actual, "");
  for (const auto& term : terms) text += signed_term(term.coef_actual, term.name);
  return text;
}

Eigen::VectorXd response_column(const DoeTable& table, const std::string& response) {
  if (!table.has_column(response)) {
    std::string known;
    for (const auto& c : table.columns) known += (known.empty() ? "" : ", ") + c;
    throw DoeInputError(table.source + ": no response column '" + response +
                        "' (columns: " + known + ")");
  }
  Eigen::VectorXd y(table.cells.size());
  for (std::size_t i = 0; i < table.cells.size(); ++i) y(i) = table.number(i, response);
  return y;
}

ResponseSurfaceFit fit_response_surface(const Eigen::MatrixXd& coded, const Eigen::VectorXd& y,
                                        const std::vector<DoeFactor>& factors,
                                        const std::string& response, const FitOptions& options) {
  validate_factors(factors);
  if (coded.rows() != y.size() || coded.cols() != static_cast<Eigen::Index>(factors.size()))
    throw DoeInputError("response '" + response + "': factor matrix is " +
                        std::to_string(coded.rows()) + " x " + std::to_string(coded.cols()) +
                        " but there are " + std::to_string(y.size()) + " responses and " +
                        std::to_string(factors.size()) + " factors");
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    if (!std::isfinite(y(i)))
      throw DoeInputError("response '" + response + "': row " + std::to_string(i + 1) +
                          " is not a finite number");
    // Squares of |y| > 1e150 overflow the sums of squares to inf, and the F
    // distribution then failed on NaN (an internal error, issue 23).
    if (std::abs(y(i)) > 1e150)
      throw DoeInputError("response '" + response + "': row " + std::to_string(i + 1) +
                          " is beyond 1e150 in magnitude (its square overflows the ANOVA)");
    for (Eigen::Index j = 0; j < coded.cols(); ++j)
      if (!std::isfinite(coded(i, j)))
        throw DoeInputError("row " + std::to_string(i + 1) + ", factor '" + factors[j].name +
                            "' is not a finite number");
  }
  if (y.size() < 2) throw DoeInputError("response '" + response + "': fewer than 2 runs");
  const double spread = y.maxCoeff() - y.minCoeff();
  if (!(spread > 1e-12 * std::max(1.0, y.cwiseAbs().maxCoeff())))
    throw DoeInputError("response '" + response + "' is constant (all " + std::to_string(y.size()) +
                        " values " + format_number(y(0)) + "): there is nothing to fit");
  if (options.reduce_alpha && !(*options.reduce_alpha > 0.0 && *options.reduce_alpha < 1.0))
    throw DoeInputError("--reduce alpha must lie in (0, 1)");
  if (!(options.confidence > 0.0 && options.confidence < 1.0))
    throw DoeInputError("confidence level must lie in (0, 1)");

  std::vector<ModelTerm> terms;
  std::string model_name;
  if (!options.explicit_terms.empty()) {
    for (const auto& text : options.explicit_terms) {
      const ModelTerm term = parse_model_term(text, factors);
      if (std::find(terms.begin(), terms.end(), term) != terms.end())
        throw DoeInputError("term '" + text + "' is given twice");
      terms.push_back(term);
    }
    model_name = "custom";
  } else {
    terms = model_terms(options.order, static_cast<int>(factors.size()));
    model_name = model_order_name(options.order);
  }

  ResponseSurfaceFit fit = fit_terms(coded, y, factors, response, terms, options);
  std::vector<std::string> removed;
  const auto significant = [&](const TermResult& t) {
    // An undefined p (no residual DF) gives no grounds to remove a term.
    return !t.anova.p_value || *t.anova.p_value <= *options.reduce_alpha;
  };
  if (options.reduce_alpha && options.reduction == FitOptions::ReductionMethod::kAllAtOnce) {
    // paper 001 eq. (18)-(21): every term with p > alpha in the full model
    // (Table 4) goes at once; with hierarchy, a term that a kept term
    // contains is kept too (repeated until nothing changes).
    std::vector<bool> keep(fit.terms.size());
    for (std::size_t t = 0; t < fit.terms.size(); ++t) keep[t] = significant(fit.terms[t]);
    for (bool changed = options.keep_hierarchy; changed;) {
      changed = false;
      for (std::size_t t = 0; t < fit.terms.size(); ++t) {
        if (!keep[t]) continue;
        for (std::size_t u = 0; u < fit.terms.size(); ++u) {
          if (!keep[u] && fit.terms[t].term.contains(fit.terms[u].term)) {
            keep[u] = true;
            changed = true;
          }
        }
      }
    }
    std::vector<ModelTerm> kept;
    for (std::size_t t = 0; t < fit.terms.size(); ++t) {
      if (keep[t])
        kept.push_back(terms[t]);
      else
        removed.push_back(fit.terms[t].name);
    }
    if (!removed.empty()) {
      terms = kept;
      fit = fit_terms(coded, y, factors, response, terms, options);
    }
  }
  // Stepwise backward elimination: one term at a time, the least
  // significant first, refitting each time.
  while (options.reduce_alpha && options.reduction == FitOptions::ReductionMethod::kStepwise) {
    int worst = -1;
    double worst_p = *options.reduce_alpha;
    for (std::size_t t = 0; t < fit.terms.size(); ++t) {
      const auto& candidate = fit.terms[t];
      if (significant(candidate) || *candidate.anova.p_value <= worst_p) continue;
      if (options.keep_hierarchy) {
        const bool needed = std::any_of(terms.begin(), terms.end(), [&](const ModelTerm& other) {
          return other.contains(candidate.term);
        });
        if (needed) continue;
      }
      worst = static_cast<int>(t);
      worst_p = *candidate.anova.p_value;
    }
    if (worst < 0) break;
    removed.push_back(fit.terms[worst].name);
    terms.erase(terms.begin() + worst);
    fit = fit_terms(coded, y, factors, response, terms, options);
  }
  fit.removed_terms = removed;
  fit.model = removed.empty() ? model_name : "reduced " + model_name;
  return fit;
}

ResponseSurfaceFit fit_response_surface(const DoeTable& table,
                                        const std::vector<DoeFactor>& factors,
                                        const std::string& response, const FitOptions& options) {
  const Eigen::VectorXd y = response_column(table, response);
  const Eigen::MatrixXd coded = coded_factor_matrix(table, factors);
  return fit_response_surface(coded, y, factors, response, options);
}

std::string format_fit_table(const ResponseSurfaceFit& fit) {
  std::ostringstream out;
  out << "Response " << fit.response << ": " << fit.model << " model, " << fit.runs << " runs, "
      << fit.distinct_points << " distinct points\n";
  out << "ANOVA (partial sum of squares, type III; coded factors)\n";
  const std::size_t name_width = 14;
  out << pad_right("Source", name_width) << pad_left("Sum of Squares", 16) << pad_left("df", 5)
      << pad_left("Mean Square", 14) << pad_left("F Value", 12) << pad_left("p-value", 10) << '\n';
  const auto line = [&](const std::string& source, const AnovaRow& row) {
    out << pad_right(source, name_width) << pad_left(table_number(row.ss), 16)
        << pad_left(std::to_string(row.df), 5) << pad_left(table_number(row.mean_square), 14)
        << pad_left(table_number(row.f_value), 12) << pad_left(p_text(row.p_value), 10);
    if (row.p_value) out << (*row.p_value < 0.01 ? "  **" : *row.p_value < 0.05 ? "  *" : "");
    out << '\n';
  };
  line("Model", fit.model_row);
  for (const auto& term : fit.terms) line(term.name, term.anova);
  line("Residual", fit.residual);
  if (fit.lack_of_fit) line("Lack of Fit", *fit.lack_of_fit);
  if (fit.pure_error) line("Pure Error", *fit.pure_error);
  line("Cor Total", fit.cor_total);
  out << "** p < 0.01, * p < 0.05\n\n";
  const auto stat = [&](const std::string& label, const std::optional<double>& value) {
    out << pad_right(label, 18) << pad_left(value ? table_number(value) : "n/a", 12) << '\n';
  };
  stat("Std. Dev.", fit.std_dev);
  stat("Mean", fit.mean);
  stat("C.V. %", fit.cv_percent);
  stat("PRESS", fit.press);
  stat("R-Squared", fit.r2);
  stat("Adj R-Squared", fit.r2_adj);
  stat("Pred R-Squared", fit.r2_pred);
  stat("Adeq Precision", fit.adeq_precision);
  if (!fit.removed_terms.empty()) {
    out << "Removed by model reduction:";
    for (const auto& name : fit.removed_terms) out << ' ' << name;
    out << '\n';
  }
  out << '\n'
      << pad_right("Term", name_width) << pad_left("Coef (coded)", 14) << pad_left("Std Err", 12)
      << pad_left("95% CI Low", 12) << pad_left("95% CI High", 12) << pad_left("VIF", 8)
      << pad_left("Coef (actual)", 16) << '\n';
  out << pad_right("Intercept", name_width) << pad_left(table_number(fit.intercept_coded), 14)
      << pad_left(table_number(fit.intercept_std_error), 12) << pad_left("", 32)
      << pad_left(table_number(fit.intercept_actual), 16) << '\n';
  for (const auto& term : fit.terms) {
    out << pad_right(term.name, name_width) << pad_left(table_number(term.coef_coded), 14)
        << pad_left(table_number(term.std_error), 12) << pad_left(table_number(term.ci_low), 12)
        << pad_left(table_number(term.ci_high), 12) << pad_left(fixed(term.vif, 2), 8)
        << pad_left(table_number(term.coef_actual), 16) << '\n';
  }
  out << "\nFinal equation in terms of coded factors:\n  " << fit.coded_equation() << '\n';
  out << "Final equation in terms of actual factors:\n  " << fit.actual_equation() << '\n';
  if (!fit.hierarchical)
    out << "  (model is not hierarchical: the actual-factor equation is a separate fit of the "
           "same terms in actual units and predicts slightly differently; use the coded one)\n";
  return out.str();
}

std::string format_fit_csv(const ResponseSurfaceFit& fit) {
  std::ostringstream out;
  const auto value = [](const std::optional<double>& v) { return v ? format_number(*v) : ""; };
  out << "# response " << fit.response << ", model " << fit.model << "\n";
  out << "# r2 " << format_number(fit.r2) << ", r2_adj " << value(fit.r2_adj) << ", r2_pred "
      << value(fit.r2_pred) << ", adeq_precision " << value(fit.adeq_precision) << "\n";
  out << "source,ss,df,mean_square,F,p,coef_coded,coef_actual,std_error\n";
  out << "Intercept,,,,,," << format_number(fit.intercept_coded) << ","
      << format_number(fit.intercept_actual) << "," << value(fit.intercept_std_error) << "\n";
  const auto row = [&](const std::string& source, const AnovaRow& r) {
    out << source << "," << format_number(r.ss) << "," << r.df << "," << value(r.mean_square) << ","
        << value(r.f_value) << "," << value(r.p_value);
  };
  row("Model", fit.model_row);
  out << ",,,\n";
  for (const auto& term : fit.terms) {
    row(term.name, term.anova);
    out << "," << format_number(term.coef_coded) << "," << format_number(term.coef_actual) << ","
        << value(term.std_error) << "\n";
  }
  row("Residual", fit.residual);
  out << ",,,\n";
  if (fit.lack_of_fit) {
    row("Lack of Fit", *fit.lack_of_fit);
    out << ",,,\n";
  }
  if (fit.pure_error) {
    row("Pure Error", *fit.pure_error);
    out << ",,,\n";
  }
  row("Cor Total", fit.cor_total);
  out << ",,,\n";
  return out.str();
}

std::string fit_to_json(const ResponseSurfaceFit& fit) {
  Json json;
  json["response"] = fit.response;
  json["model"] = anova_json(fit.model_row);
  json["model"]["name"] = fit.model;
  json["coding"] = "coded factors: -1..+1 over [low, high]";
  Json factors = Json::array();
  for (const auto& factor : fit.factors)
    factors.push_back(
        {{"name", factor.name}, {"low", factor.low}, {"high", factor.high}, {"unit", factor.unit}});
  json["factors"] = factors;
  json["intercept"] = {{"coef_coded", fit.intercept_coded},
                       {"coef_actual", fit.intercept_actual},
                       {"std_error", optional_json(fit.intercept_std_error)}};
  Json terms = Json::array();
  for (const auto& term : fit.terms) {
    Json powers = Json::object();
    for (std::size_t j = 0; j < fit.factors.size(); ++j)
      if (term.term.powers[j] > 0) powers[fit.factors[j].name] = term.term.powers[j];
    Json entry;
    entry["name"] = term.name;
    entry["powers"] = powers;
    entry["coef_coded"] = term.coef_coded;
    entry["coef_actual"] = term.coef_actual;
    entry["std_error"] = optional_json(term.std_error);
    entry["ci_low"] = optional_json(term.ci_low);
    entry["ci_high"] = optional_json(term.ci_high);
    entry["vif"] = term.vif;
    entry["ss"] = term.anova.ss;
    entry["df"] = term.anova.df;
    entry["F"] = optional_json(term.anova.f_value);
    entry["p"] = optional_json(term.anova.p_value);
    terms.push_back(entry);
  }
  json["terms"] = terms;
  json["removed_terms"] = fit.removed_terms;
  json["hierarchical"] = fit.hierarchical;
  json["residual"] = anova_json(fit.residual);
  json["lack_of_fit"] = fit.lack_of_fit ? anova_json(*fit.lack_of_fit) : Json(nullptr);
  json["pure_error"] = fit.pure_error ? anova_json(*fit.pure_error) : Json(nullptr);
  json["cor_total"] = anova_json(fit.cor_total);
  json["r2"] = fit.r2;
  json["r2_adj"] = optional_json(fit.r2_adj);
  json["r2_pred"] = optional_json(fit.r2_pred);
  json["press"] = optional_json(fit.press);
  json["adeq_precision"] = optional_json(fit.adeq_precision);
  json["std_dev"] = optional_json(fit.std_dev);
  json["mean"] = fit.mean;
  json["cv_percent"] = optional_json(fit.cv_percent);
  json["runs"] = fit.runs;
  json["distinct_points"] = fit.distinct_points;
  json["observed_min"] = fit.observed_min;
  json["observed_max"] = fit.observed_max;
  json["equation_coded"] = fit.coded_equation();
  json["equation_actual"] = fit.actual_equation();
  return json.dump(2) + "\n";
}

ResponseSurfaceFit fit_from_json(const std::string& json_text, const std::string& source) {
  Json json;
  try {
    json = Json::parse(json_text);
  } catch (const std::exception& error) {
    throw DoeInputError(source + ": not valid JSON: " + error.what());
  }
  ResponseSurfaceFit fit;
  try {
    fit.response = json.at("response").get<std::string>();
    for (const auto& factor : json.at("factors")) {
      DoeFactor parsed;
      parsed.name = factor.at("name").get<std::string>();
      parsed.low = factor.at("low").get<double>();
      parsed.high = factor.at("high").get<double>();
      if (factor.contains("unit")) parsed.unit = factor["unit"].get<std::string>();
      fit.factors.push_back(parsed);
    }
    validate_factors(fit.factors);
    fit.intercept_coded = json.at("intercept").at("coef_coded").get<double>();
    fit.intercept_actual = json.at("intercept").value("coef_actual", 0.0);
    for (const auto& entry : json.at("terms")) {
      TermResult term;
      term.name = entry.at("name").get<std::string>();
      term.term = parse_model_term(term.name, fit.factors);
      term.coef_coded = entry.at("coef_coded").get<double>();
      term.coef_actual = entry.value("coef_actual", 0.0);
      fit.terms.push_back(term);
    }
    if (json.contains("model") && json["model"].is_object())
      fit.model = json["model"].value("name", "");
    fit.r2 = json.value("r2", 0.0);
    fit.observed_min = json.value("observed_min", 0.0);
    fit.observed_max = json.value("observed_max", 0.0);
    fit.hierarchical = json.value("hierarchical", true);
  } catch (const DoeInputError& error) {
    throw DoeInputError(source + ": " + error.what());
  } catch (const std::exception& error) {
    throw DoeInputError(source + ": missing or malformed key: " + error.what());
  }
  return fit;
}

}  // namespace seeddem::analysis
