#pragma once
// Wall-clock time per phase of Simulation::step() on this rank (issue 24
// item 1: where the 2-rank time goes). Off by default; a benchmark turns it
// on (Simulation::step_profile().enable(true)). Off, a lap is one
// predictable branch; on, one clock read (about 20 ns, some 10 per step).
//
// Phases, in step order:
//   kick_drift      half kick, drift, displacement watch, wall poses
//   vote            needs_rebuild(): wall displacement and the one
//                   MPI_Allreduce that decides a rebuild on every rank (its
//                   time includes waiting for the slowest rank)
//   rebuild         wrap, migration, sort, borders, lists (rebuild steps)
//   forward         the ghost forward (blocking, or posting and waiting
//                   for the overlapped one)
//   pairs_interior  owned-owned pair forces (all pairs on one rank, and all
//                   ellipsoid pairs)
//   pairs_ghost     owned-ghost pair forces: work done on both ranks
//   walls           wall contacts
//   other_forces    gravity and force reset, clump force sums, fixes
//   final_kick      the second half kick, end-of-step fixes
#include <time.h>

#include <array>
#include <cstddef>

namespace seeddem {

enum class StepPhase {
  kick_drift,
  vote,
  rebuild,
  forward,
  pairs_interior,
  pairs_ghost,
  walls,
  other_forces,
  final_kick,
  count
};
inline constexpr std::size_t kStepPhases = static_cast<std::size_t>(StepPhase::count);
inline constexpr std::array<const char*, kStepPhases> kStepPhaseNames = {
    "kick_drift",  "vote",  "rebuild",      "forward",   "pairs_interior",
    "pairs_ghost", "walls", "other_forces", "final_kick"};

class StepProfile {
 public:
  void enable(bool on) { on_ = on; }
  bool enabled() const { return on_; }
  void reset() { seconds_.fill(0.0); }
  // Starts the clock at the top of a step.
  void start() {
    if (on_) last_ = now();
  }
  // Books the time since the last start or lap to `phase`.
  void lap(StepPhase phase) {
    if (!on_) return;
    const double t = now();
    seconds_[static_cast<std::size_t>(phase)] += t - last_;
    last_ = t;
  }
  const std::array<double, kStepPhases>& seconds() const { return seconds_; }

 private:
  static double now() {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  bool on_ = false;
  double last_ = 0;
  std::array<double, kStepPhases> seconds_{};
};

}  // namespace seeddem
