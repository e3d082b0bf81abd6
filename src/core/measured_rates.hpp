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
// output time) / sum over steps of the bodies, from summary.json's cost block,
// 1 rank, median over the timed runs. A body is one seed, whatever its
// sub-spheres. The machine was shared (1-minute load 2 to 11): single runs
// varied 2-3x, so an estimate from these rates is good to that factor.
#include <array>

namespace seeddem::measured {

enum class RateShape { sphere, multisphere, ellipsoid };

struct BodyStepRate {
  RateShape shape;
  int spheres;              // sub-spheres per body (multisphere rows; 0 otherwise)
  double us_per_body_step;  // microseconds of one core
  const char* source;       // where the number comes from (printed by `seeddem check`)
};

// All rows: the shape study's vibrated bed (inputs/shape_study_bed.yaml: 600
// rice-sized seeds, 5 MPa, bottom vibrated 11 Hz 2 mm), 1 rank on the 2-core
// development machine, median of 4 timed runs; clumps are chain fills.
// scripts: scaling/shapes/run_shape_study.py; table committed 2026-12-13
// (commit c46a40a), column "us / particle-step" of the "Vibrated bed" table.
inline constexpr const char* kShapeStudyBed = "scaling/shapes/README.md";
inline constexpr const char* kShapeBenchBed = "scaling/shapes/README.md";  // its "Ellipsoid cost"
inline constexpr std::array kBodyStepRates = {
    BodyStepRate{RateShape::sphere, 0, 0.21, kShapeStudyBed},        // bed, 2026-12-13
    BodyStepRate{RateShape::multisphere, 3, 0.759, kShapeStudyBed},  // bed ms3, 2026-12-13
    BodyStepRate{RateShape::multisphere, 5, 0.737, kShapeStudyBed},  // bed ms5, 2026-12-13
    BodyStepRate{RateShape::multisphere, 9, 1.21, kShapeStudyBed},   // bed ms9, 2026-12-13
    BodyStepRate{RateShape::multisphere, 15, 1.81, kShapeStudyBed},  // bed ms15, 2026-12-13
    BodyStepRate{RateShape::multisphere, 21, 3.16, kShapeStudyBed},  // bed ms21, 2026-12-13
    // The true ellipsoid after issue 19's fast contact path: the 5000-seed
    // bed (inputs/shape_bench_bed.yaml, scaling/shapes/run_shape_bench.py,
    // first vibration cycle, 1 rank, median of 3, 2026-12-19; was 4.81 on
    // the same bed before, 4.09 in the 600-seed study bed). The clump rows
    // are still the 600-seed bed's: on the 5000-seed bed k = 9 measured
    // 2.57 (2.1 x its row), so clump estimates of deep beds are low.
    BodyStepRate{RateShape::ellipsoid, 0, 2.07, kShapeBenchBed},
};

// Parallel efficiency assumed for `seeddem check --ranks N` (wall time =
// core time / (N x efficiency)). An assumption, not a measurement of the
// shaped scenes: scaling/README.md measures 0.74-0.96 for spheres on 2 ranks.
inline constexpr double kAssumedParallelEfficiency = 0.9;

}  // namespace seeddem::measured
