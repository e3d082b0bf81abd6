// Optimisation region of paper 001 section 3.2.4 (eq. 22, Figure 12):
// QI >= 94 % and MI <= 2.5 % for both circles at CA = 60 deg, from the
// models fitted to Table 3. The paper reports NP 1.55-1.72 kPa and AV
// 1.1-1.9 rad/s.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/doe_optimize.hpp"

namespace sa = seeddem::analysis;

namespace {

std::vector<sa::ResponseSurfaceFit> paper_fits(bool reduced) {
  const auto table =
      sa::read_doe_table(std::string(SEEDDEM_TEST_DATA_DIR) + "/paper001_table3.csv");
  const auto factors = sa::resolve_factors(table, {});
  sa::FitOptions options;
  if (reduced) options.reduce_alpha = 0.05;
  std::vector<sa::ResponseSurfaceFit> fits;
  for (const char* response : {"QI_O", "MI_O", "QI_I", "MI_I"})
    fits.push_back(sa::fit_response_surface(table, factors, response, options));
  return fits;
}

sa::OptimizeOptions paper_constraints() {
  sa::OptimizeOptions options;
  for (const char* text : {"QI_O>=94", "QI_I>=94", "MI_O<=2.5", "MI_I<=2.5"})
    options.constraints.push_back(sa::parse_constraint(text));
  options.fixed["CA"] = 60.0;
  options.grid_points = 401;
  return options;
}

double bound(const sa::OptimizeResult& result, const std::string& factor, bool upper) {
  for (std::size_t f = 0; f < result.region.free_factors.size(); ++f)
    if (result.region.free_factors[f] == factor)
      return upper ? result.region.max[f] : result.region.min[f];
  throw std::runtime_error("no free factor " + factor);
}

}  // namespace

TEST(DoeOptimize, ConstraintParsing) {
  const auto ge = sa::parse_constraint("QI_O>=94");
  EXPECT_EQ(ge.response, "QI_O");
  EXPECT_EQ(ge.lower, 94.0);
  EXPECT_FALSE(ge.upper.has_value());
  const auto le = sa::parse_constraint(" MI_O <= 2.5 ");
  EXPECT_EQ(le.response, "MI_O");
  EXPECT_EQ(le.upper, 2.5);
  const auto range = sa::parse_constraint("94<=QI_I<=100");
  EXPECT_EQ(range.response, "QI_I");
  EXPECT_EQ(range.lower, 94.0);
  EXPECT_EQ(range.upper, 100.0);
  const auto mirrored = sa::parse_constraint("2.5>=MI_I");
  EXPECT_EQ(mirrored.upper, 2.5);
  for (const char* bad : {"QI_O", "QI_O>=", "QI_O>=abc", ">=94", "100<=QI_O<=94", "1<=Q>=2"})
    EXPECT_THROW(sa::parse_constraint(bad), sa::DoeInputError) << bad;
}

TEST(DoeOptimize, Paper001RegionInsideTheDesignRange) {
  // Eq. (22) restricts AV to 1.5-3.5 rad/s. With the full quadratic models
  // (14)-(17) the feasible region at CA = 60 is NP 1.565-1.73 kPa and
  // AV 1.5-1.953 rad/s: the lower AV bound is the design limit itself.
  const auto result = sa::optimize_response_surfaces(paper_fits(false), paper_constraints());
  ASSERT_FALSE(result.region.empty());
  EXPECT_FALSE(result.extrapolating);
  const double np_step = 2.0 / 400, av_step = 2.0 / 400;  // grid resolution
  EXPECT_NEAR(bound(result, "NP", false), 1.565, np_step);
  EXPECT_NEAR(bound(result, "NP", true), 1.730, np_step);
  EXPECT_NEAR(bound(result, "AV", false), 1.500, 1e-12);
  EXPECT_NEAR(bound(result, "AV", true), 1.953, av_step);
  // The paper's verification setting (NP 1.63 kPa, AV 1.5 rad/s, Table 5)
  // lies inside our region, and so does the optimum.
  EXPECT_TRUE(result.optimum.feasible);
  EXPECT_GT(result.optimum.desirability, 0.0);
  for (const char* r : {"QI_O", "QI_I"}) EXPECT_GE(result.optimum.predictions.at(r), 94.0);
  for (const char* r : {"MI_O", "MI_I"}) EXPECT_LE(result.optimum.predictions.at(r), 2.5);
}

TEST(DoeOptimize, Paper001RegionWithAngularVelocityExtrapolated) {
  // The paper's AV 1.1-1.9 rad/s goes below the design range (AV >= 1.5):
  // Figure 12 must have been drawn on an axis extending below 1.5 rad/s.
  // Letting AV extrapolate down to 1.0 rad/s reproduces the paper's region
  // within about one figure-reading error: NP 1.56-1.73 (paper 1.55-1.72),
  // AV 1.09-1.953 (paper 1.1-1.9).
  auto options = paper_constraints();
  options.ranges["AV"] = {1.0, 3.5};
  const auto result = sa::optimize_response_surfaces(paper_fits(false), options);
  ASSERT_FALSE(result.region.empty());
  EXPECT_TRUE(result.extrapolating);
  const double np_step = 2.0 / 400, av_step = 2.5 / 400;
  EXPECT_NEAR(bound(result, "NP", false), 1.5625, np_step);
  EXPECT_NEAR(bound(result, "NP", true), 1.730, np_step);
  EXPECT_NEAR(bound(result, "AV", false), 1.0875, av_step);
  EXPECT_NEAR(bound(result, "AV", true), 1.953, av_step);
  // Against the paper's printed region.
  EXPECT_NEAR(bound(result, "NP", false), 1.55, 0.02);
  EXPECT_NEAR(bound(result, "NP", true), 1.72, 0.02);
  EXPECT_NEAR(bound(result, "AV", false), 1.1, 0.03);
  EXPECT_NEAR(bound(result, "AV", true), 1.9, 0.06);
}

TEST(DoeOptimize, ReducedModelsGiveAWiderRegion) {
  // With the reduced models (18)-(21) the region is larger. At CA = 60
  // (coded 0) the CA terms themselves vanish; the reduced models differ
  // through the dropped AV^2 terms (QI) and the intercept shift caused by
  // dropping CA^2, whose column is not orthogonal to the intercept.
  const auto full = sa::optimize_response_surfaces(paper_fits(false), paper_constraints());
  const auto reduced = sa::optimize_response_surfaces(paper_fits(true), paper_constraints());
  EXPECT_GT(reduced.region.feasible_points, full.region.feasible_points);
  EXPECT_LT(bound(reduced, "NP", false), bound(full, "NP", false));
  EXPECT_GT(bound(reduced, "NP", true), bound(full, "NP", true));
}

TEST(DoeOptimize, ImpossibleConstraintsGiveAnEmptyRegion) {
  auto options = paper_constraints();
  options.constraints.push_back(sa::parse_constraint("QI_O>=99"));
  const auto result = sa::optimize_response_surfaces(paper_fits(false), options);
  EXPECT_TRUE(result.region.empty());
  EXPECT_FALSE(result.optimum.feasible);
  const std::string json = sa::optimize_to_json(result, false);
  EXPECT_EQ(json.find("inf"), std::string::npos);
  EXPECT_EQ(json.find("nan"), std::string::npos);
  EXPECT_NE(sa::format_optimize_report(result).find("EMPTY"), std::string::npos);
}

TEST(DoeOptimize, DesirabilityPrefersTheBetterPoint) {
  // Only "maximise QI_O" over NP at AV = 1.5, CA = 60: the optimum is the
  // maximum of the fitted parabola in NP, dQ/dNP = 0 from eq. (14):
  // 19.622 + 1.875 AV + 0.005 CA... solved numerically here from the fit.
  auto fits = paper_fits(false);
  sa::OptimizeOptions options;
  options.fixed = {{"AV", 1.5}, {"CA", 60.0}};
  options.goals["QI_O"] = sa::parse_goal("max");
  const auto result = sa::optimize_response_surfaces({fits[0]}, options);
  const double np = result.optimum.factors[0];
  const auto q = [&](double x) { return fits[0].predict_actual({x, 1.5, 60.0}); };
  EXPECT_GE(q(np), q(np - 1e-4));
  EXPECT_GE(q(np), q(np + 1e-4));
  EXPECT_GT(np, 0.5);
  EXPECT_LT(np, 2.5);
}

TEST(DoeOptimize, BadInput) {
  auto fits = paper_fits(false);
  auto options = paper_constraints();
  options.constraints.push_back(sa::parse_constraint("XX>=1"));
  EXPECT_THROW(sa::optimize_response_surfaces(fits, options), sa::DoeInputError);
  options = paper_constraints();
  options.fixed["ZZ"] = 1.0;
  EXPECT_THROW(sa::optimize_response_surfaces(fits, options), sa::DoeInputError);
  options = paper_constraints();
  options.ranges["NP"] = {2.0, 1.0};
  EXPECT_THROW(sa::optimize_response_surfaces(fits, options), sa::DoeInputError);
  options = paper_constraints();
  options.constraints.push_back(sa::parse_constraint("QI_O<=90"));  // with QI_O>=94
  EXPECT_THROW(sa::optimize_response_surfaces(fits, options), sa::DoeInputError);
  EXPECT_THROW(sa::parse_goal("maybe"), sa::DoeInputError);
  EXPECT_THROW(sa::optimize_response_surfaces({}, paper_constraints()), sa::DoeInputError);
}

TEST(DoeOptimize, ThreeFreeFactorsRunOnTheAutomaticGrid) {
  // Paper 001's three factors, none fixed: the fixed default of 201 points a
  // factor was 8.1e6 points and refused (issue 25); the automatic grid keeps
  // 100 a factor (1e6 points) and the optimum still satisfies the goal.
  auto fits = paper_fits(false);
  sa::OptimizeOptions options;
  options.goals["QI_O"] = sa::parse_goal("max");
  const auto result = sa::optimize_response_surfaces({fits[0]}, options);
  EXPECT_EQ(result.region.grid_points, 1000000u);
  EXPECT_GT(result.optimum.predictions.at("QI_O"), 94.0);
  // An explicit grid too large is still refused.
  options.grid_points = 201;
  EXPECT_THROW(sa::optimize_response_surfaces({fits[0]}, options), sa::DoeInputError);
}

TEST(DoeOptimize, NoGoalIsRefusedNotAnOptimum) {
  // Without a goal or a constraint every point is as good as any; the first
  // grid point used to be reported as the optimum.
  auto fits = paper_fits(false);
  sa::OptimizeOptions options;
  options.fixed["CA"] = 60.0;
  EXPECT_THROW(sa::optimize_response_surfaces(fits, options), sa::DoeInputError);
  options.goals["MI_O"] = sa::parse_goal("none");
  EXPECT_THROW(sa::optimize_response_surfaces(fits, options), sa::DoeInputError);
}

TEST(DoeOptimize, APredictionOutsideTheObservedRangeIsFlagged) {
  // Minimising MI_O over the design range drives the quadratic below every
  // observed miss index (0.54 % against the runs' 2.78 .. 22.78 %; the issue
  // saw -1.67 % from another search space):
  // the result carries a warning naming the response; maximising QI_O at
  // the design centre's AV and CA stays inside and carries none.
  auto fits = paper_fits(false);
  sa::OptimizeOptions options;
  options.goals["MI_O"] = sa::parse_goal("min");
  const auto low = sa::optimize_response_surfaces({fits[1]}, options);
  const double mi = low.optimum.predictions.at("MI_O");
  std::printf("[measured] min MI_O prediction %.3f %% (observed %.2f .. %.2f)\n", mi,
              fits[1].observed_min, fits[1].observed_max);
  ASSERT_LT(mi, fits[1].observed_min);
  ASSERT_EQ(low.warnings.size(), 1u);
  EXPECT_NE(low.warnings[0].find("MI_O"), std::string::npos);
  EXPECT_NE(sa::format_optimize_report(low).find("WARNING: MI_O"), std::string::npos);
  sa::OptimizeOptions inside;
  inside.fixed = {{"AV", 2.5}, {"CA", 60.0}};
  inside.goals["QI_O"] = sa::parse_goal("max");
  EXPECT_TRUE(sa::optimize_response_surfaces({fits[0]}, inside).warnings.empty());
}
