#pragma once
// Measured cost of one body-step (one body advanced by one time step, with
// its contacts, walls and neighbour-list share), by contact shape: the
// numbers `seeddem check` turns into an expected cost (core/cost_estimate.hpp).
//
// THE table to update after a re-measurement: one row per measured shape,
// each with its source (benchmark, scene, ranks, date). Multi-sphere rows are
// by sub-sphere count k; other k are interpolated (or extrapolated) linearly
// in k from the two nearest rows. Keep the clump rows in increasing k.
//
// How the figure is measured (scaling/shapes/README.md, "Cost"): (wall time -
// output time) / sum over steps of the bodies, from summary.json's cost block
// (the segment's wall time of a continued run), 1 rank, median over the timed
// runs. A body is one seed, whatever its sub-spheres. Another machine runs at
// another rate (the session-8 machine was 2.7-5x slower), so an estimate
// from these rates is good to a factor of a few.
#include <array>

namespace seeddem::measured {

enum class RateShape { sphere, multisphere, ellipsoid };

struct BodyStepRate {
  RateShape shape;
  int spheres;              // sub-spheres per body (multisphere rows; 0 otherwise)
  double us_per_body_step;  // microseconds of one core
  const char* source;       // where the number comes from (printed by `seeddem check`)
};

// All rows: one run of the shape bench (inputs/shape_bench_bed.yaml: 5000
// rice seeds poured into a 150 x 100 mm box, 5 MPa, bottom vibrated 11 Hz
// 2 mm; each variant's first vibration cycle from its settled checkpoint),
// 1 rank on the 2-core development machine, median of 3 interleaved rounds,
// 2026-12-23, commit b203a72 (scaling/shapes/run_shape_bench.py, log
// scaling/shapes/shape_bench_rates_session12.md). The machine was shared:
// the k = 9 rounds ranged 0.565-0.753, and a quieter run of the same binary
// an hour earlier gave sphere 0.077, k = 9 0.440, ellipsoid 0.380
// (scaling/shapes/README.md, "Session 12"). Clumps are chain fills.
inline constexpr const char* kShapeBenchBed = "scaling/shapes/README.md";
inline constexpr std::array kBodyStepRates = {
    BodyStepRate{RateShape::sphere, 0, 0.090, kShapeBenchBed},
    BodyStepRate{RateShape::multisphere, 3, 0.216, kShapeBenchBed},
    BodyStepRate{RateShape::multisphere, 5, 0.303, kShapeBenchBed},
    BodyStepRate{RateShape::multisphere, 9, 0.676, kShapeBenchBed},
    BodyStepRate{RateShape::multisphere, 15, 1.459, kShapeBenchBed},
    BodyStepRate{RateShape::multisphere, 21, 2.150, kShapeBenchBed},
    BodyStepRate{RateShape::ellipsoid, 0, 0.407, kShapeBenchBed},
};

// Parallel efficiency assumed for `seeddem check --ranks N` (wall time =
// core time / (N x efficiency)). An assumption, not a measurement of the
// shaped scenes: scaling/README.md measures 0.74-0.96 for spheres on 2 ranks.
inline constexpr double kAssumedParallelEfficiency = 0.9;

}  // namespace seeddem::measured
