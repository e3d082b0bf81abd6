// The expected cost of `seeddem check` (src/core/cost_estimate.*): the rate
// of each shape comes from the one table (core/measured_rates.hpp), clumps
// between or beyond the measured k are linear in k, and the cost is the sum
// over the insertions of bodies x steps x rate. The expected numbers are
// computed from the table here, so a re-measured table needs no edit.
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "core/cost_estimate.hpp"

namespace seeddem {
namespace {

using measured::RateShape;

double table(RateShape shape, int k = 0) {
  for (const auto& row : measured::kBodyStepRates)
    if (row.shape == shape && row.spheres == k) return row.us_per_body_step;
  throw std::logic_error("no such row");
}

TEST(CostEstimate, MeasuredShapesUseTheirRow) {
  EXPECT_EQ(body_step_rate({RateShape::sphere, 0, false, 1}).us_per_body_step,
            table(RateShape::sphere));
  const RateUsed e = body_step_rate({RateShape::ellipsoid, 0, false, 1});
  EXPECT_EQ(e.us_per_body_step, table(RateShape::ellipsoid));
  EXPECT_EQ(e.shape, "ellipsoid");
  EXPECT_EQ(e.how, "measured");
  EXPECT_EQ(e.source, "scaling/shapes/README.md");
  for (const auto& row : measured::kBodyStepRates)
    if (row.shape == RateShape::multisphere) {
      const RateUsed c = body_step_rate({RateShape::multisphere, row.spheres, false, 1});
      EXPECT_EQ(c.us_per_body_step, row.us_per_body_step) << row.spheres;
      EXPECT_EQ(c.how, "measured");
    }
}

TEST(CostEstimate, ClumpsAreLinearInKBetweenAndBeyondTheMeasuredK) {
  // k = 7 between 5 and 9; k = 18 between 15 and 21; k = 51 beyond 21 (from
  // 15 and 21); k = 1 below 3 (from 3 and 5).
  auto line = [](int k0, int k1, int k) {
    const double r0 = table(RateShape::multisphere, k0), r1 = table(RateShape::multisphere, k1);
    return r0 + (r1 - r0) * (k - k0) / (k1 - k0);
  };
  const RateUsed k7 = body_step_rate({RateShape::multisphere, 7, false, 1});
  EXPECT_NEAR(k7.us_per_body_step, line(5, 9, 7), 1e-12);
  EXPECT_EQ(k7.how, "interpolated linearly in k between the measured k = 5 and 9");
  EXPECT_EQ(k7.shape, "multisphere k = 7");
  const RateUsed k18 = body_step_rate({RateShape::multisphere, 18, true, 1});
  EXPECT_NEAR(k18.us_per_body_step, line(15, 21, 18), 1e-12);
  EXPECT_EQ(k18.how,
            "interpolated linearly in k between the measured k = 15 and 21 (measured on chain "
            "fills)");
  const RateUsed k51 = body_step_rate({RateShape::multisphere, 51, false, 1});
  EXPECT_NEAR(k51.us_per_body_step, line(15, 21, 51), 1e-12);
  EXPECT_EQ(k51.how, "extrapolated linearly in k from the measured k = 15 and 21");
  // (never below the cheapest measured clump, should a re-measured table fall at its end)
  double cheapest = 1e300;
  for (const auto& row : measured::kBodyStepRates)
    if (row.shape == RateShape::multisphere) cheapest = std::min(cheapest, row.us_per_body_step);
  const RateUsed k1 = body_step_rate({RateShape::multisphere, 1, false, 1});
  EXPECT_NEAR(k1.us_per_body_step, std::max(line(3, 5, 1), cheapest), 1e-12);
  EXPECT_NE(k1.how.find("extrapolated linearly in k from the measured k = 3 and 5"),
            std::string::npos);
}

TEST(CostEstimate, SumsBodiesTimesStepsTimesRateOverTheInsertions) {
  const long long steps = 20000;
  const CostEstimate one = estimate_cost({{RateShape::ellipsoid, 0, false, 600}}, steps);
  EXPECT_EQ(one.body_steps, 600.0 * steps);
  EXPECT_NEAR(one.core_seconds, 600.0 * steps * table(RateShape::ellipsoid) * 1e-6, 1e-9);
  EXPECT_NEAR(one.wall_hours(2), one.core_hours() / (2 * measured::kAssumedParallelEfficiency),
              1e-15);
  // "1.20e7 body-steps, ~0.0014 core-hours at 0.407 us/body-step (ellipsoid, measured: ...)"
  const std::string line = one.summary_line();
  EXPECT_EQ(line.rfind("1.20e7 body-steps, ~", 0), 0u) << line;
  EXPECT_NE(line.find(" core-hours at "), std::string::npos) << line;
  EXPECT_NE(line.find(" us/body-step (ellipsoid, measured: scaling/shapes/README.md)"),
            std::string::npos)
      << line;
  EXPECT_NE(one.summary_line(3).find("wall hours on 3 ranks at 0.9 efficiency"), std::string::npos);

  const CostEstimate mixed = estimate_cost(
      {{RateShape::sphere, 0, false, 1000}, {RateShape::multisphere, 9, false, 50}}, 350);
  ASSERT_EQ(mixed.parts.size(), 2u);
  EXPECT_EQ(mixed.body_steps, 1050.0 * 350);
  EXPECT_NEAR(mixed.core_seconds,
              (1000 * table(RateShape::sphere) + 50 * table(RateShape::multisphere, 9)) * 350e-6,
              1e-12);
  EXPECT_EQ(mixed.summary_line().rfind("367500 body-steps", 0), 0u) << mixed.summary_line();
  EXPECT_NE(mixed.summary_line().find("the sum over the 2 insertions below"), std::string::npos);
  EXPECT_EQ(mixed.part_line(1).rfind("50 bodies x 350 steps = 17500 body-steps", 0), 0u)
      << mixed.part_line(1);
}

TEST(CostEstimate, ShortNumbers) {
  EXPECT_EQ(short_number(1.2e9, 2), "1.2e9");
  EXPECT_EQ(short_number(1.234e9, 3), "1.23e9");
  EXPECT_EQ(short_number(1.4, 2), "1.4");
  EXPECT_EQ(short_number(0.0037, 2), "0.0037");
  EXPECT_EQ(short_number(3.7e-6, 2), "3.7e-6");
  EXPECT_EQ(short_number(1400, 2), "1400");
  EXPECT_EQ(short_number(9.96, 2), "10");
  EXPECT_EQ(short_number(999999, 2), "1.0e6");
  EXPECT_EQ(short_number(0, 2), "0");
}

}  // namespace
}  // namespace seeddem
