#pragma once
// Refill of the metering scene's seed box (paper 001, issue 7).
//
// Why: the engine inserts particles only before a run, and without a refill
// the box drains while the plate meters (released seeds leave the DEM, seeds
// knocked over the box's walls by the plate and the scrapers fall out of the
// domain): ~2 % of the bed per second at NP 1.5 kPa in the demo, so a run of
// 180 spacings (~8 s) lowers the bed top by a good part of the inner row's
// ~5 mm dip into it. The paper's box is kept stocked (a hopper above it).
//
// What: a seed that leaves the box is not deleted but put back above the
// box, at rest, and falls onto the bed (the same particle, so no insertion is
// needed and the run stays reproducible):
//   * released seeds (recorded at the cut-off, metering_scene.hpp) are
//     translated as a hole's group by one vector, so seeds released together
//     (a multiple: touching seeds) keep their distances and cannot overlap;
//     the target site cycles with the hole crossing (crossing_index), so a
//     site is reused only after `release_sites / rows` crossings of a row;
//   * spilled seeds (below the box floor or behind its back wall: only
//     outside the box) go to the first free spill site.
// A site must be free: no particle this rank holds (owned or ghost) within
// the sum of the radii plus a margin; if it is not, the seed is parked out
// of the domain as without the refill (counted). The check is exact on one
// rank; on several ranks two ranks could put seeds at one site in the same
// step only if both use it in that step, which the crossing cycle excludes
// for released seeds (spilled seeds: a rare, stated residual).
#include <vector>

#include "core/particles.hpp"

namespace seeddem {

struct RefillSites {
  std::vector<Vec3> release;  // hole-group sites: where the hole point is moved to
  std::vector<Vec3> spill;    // single spilled seeds
};

// Sites in a line above the box top along x, from x_min + 4 mm every
// `spacing` (m) up to `count` sites (fewer if the box is narrower), at
// z = top + 4 mm (release) and top + 8 mm (spill). A spill site is a seed
// centre, at y = y_centre; a release site is where the hole point (on the
// plate, y = 0) goes, at y_centre - r_seed, so that a seed seated on the
// hole lands at y_centre. Throws std::invalid_argument when no site fits.
RefillSites refill_sites(double x_min, double x_max, double box_top, double y_centre, double r_seed,
                         double spacing, int count);

// Sequential index of the cut-off crossing of one row's hole: +1 for every
// hole that crosses, over all revolutions. `angle` is the hole's unwrapped
// angle minus the cut-off angle, in (2 pi n, 2 pi n + pitch] at its crossing
// on revolution n; hole h of `holes` (hole h - 1 crosses after h).
long long crossing_index(double angle, int holes, int hole);

// True if a sphere of radius r at x keeps a gap of at least `margin` to every
// particle of p (owned and ghosts) except index `skip`.
bool sphere_free(const Particles& p, const Vec3& x, double r, std::size_t skip, double margin);

}  // namespace seeddem
