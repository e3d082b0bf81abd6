#pragma once
// Seconds -> step counts without overflow (issue 23). A cast of
// duration / dt to an integer is undefined beyond 2^63 and came out as
// -9223372036854775808 (a run of 0 steps "finished" with exit 0), and an
// interval of 1e29 s wrapped to "every step". Every conversion goes
// through these, so a count is either in range or refused by the caller.
#include <algorithm>
#include <cmath>

namespace seeddem {

// The longest run accepted: 10^12 steps (about 100 days of a 50-particle
// scene at 10^5 steps/s; exact in a double, so step arithmetic stays exact).
inline constexpr long long kMaxRunSteps = 1'000'000'000'000LL;
// An interval longer than any run: never reached, and a step count plus it
// cannot overflow.
inline constexpr long long kNeverSteps = 4 * kMaxRunSteps;

// round(seconds / dt), at least 1 and at most kNeverSteps (NaN: never).
inline long long interval_steps(double seconds, double dt) {
  const double r = seconds / dt;
  if (!(r < static_cast<double>(kNeverSteps))) return kNeverSteps;
  return std::max<long long>(1, std::llround(r));
}

// floor(seconds / dt + 1e-9) with the same bounds.
inline long long interval_steps_floor(double seconds, double dt) {
  const double r = seconds / dt + 1e-9;
  if (!(r < static_cast<double>(kNeverSteps))) return kNeverSteps;
  return std::max<long long>(1, static_cast<long long>(std::floor(r)));
}

}  // namespace seeddem
