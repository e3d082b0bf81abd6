#pragma once
// Soft start (issue 10): particles inserted with overlaps (a dense pack, a
// restart of a compacted bed with other radii) would be pushed apart by
// Hertz forces of up to ~E* sqrt(R) delta^1.5 within a few steps, i.e. an
// explosion. While active, this fix caps every owned particle's speed at
// `speed_limit` (and its surface speed |omega| r at the same value) after
// each step, so the overlaps relax at most speed_limit * dt per step and the
// elastic energy is dissipated instead of turned into kinetic energy. The
// run loop switches it off once the largest overlap / radius falls below
// `overlap_end` or after `max_duration` of simulated time (input keys
// `soft_start.*`, docs/input.md).
#include "engine/fix.hpp"

namespace seeddem {

struct SoftStartPlan {
  bool enabled = false;
  double speed_limit = 0.1;   // m/s
  double overlap_end = 0.01;  // largest overlap / radius below which it ends
  double max_duration = 0.1;  // s of simulated time at most (from the run's start)
};

class SoftStartFix : public Fix {
 public:
  explicit SoftStartFix(double speed_limit) : vmax_(speed_limit) {}
  void end_of_step(Simulation& sim) override;
  bool active = false;
  long long capped = 0;  // particle-steps capped on this rank

 private:
  double vmax_;
};

}  // namespace seeddem
