#!/usr/bin/python3
"""Groups a perf self-time profile (perf report --no-children --sort symbol)
of a shaped-seed run into the step's phases, and prints the run's ellipsoid
pair counters (summary.json cost.ellipsoid_*). Functions are assigned by
name; inlined code counts where it was inlined (the pair loop holds the
inlined Hertz-Mindlin kernel and the separating-axis certificate).

    profile_phases.py self.txt [summary.json]
"""
import json
import re
import sys

PHASES = [
    ("pair loop: bounding spheres, certificate, Hertz-Mindlin",
     r"pair_forces_ellipsoids|ellipsoid_support\b|entry_ellipsoid|sphere_pair_loop|sphere_pair_force"),
    ("contact point search (Newton) and curvature",
     r"minimise|::solve|::value|add_norm|ldlt|LDLT|any_perpendicular|hypot|ellipsoid_ellipsoid|ellipsoid_track_batch|equivalent_radius|tangent_basis"),
    ("per-body frames (R, M) / sub-sphere positions",
     r"ellipsoid_frame|update_ellipsoid_frames|update_contact_view|anonymous namespace\)::rotation|toRotationMatrix"),
    ("rigid-body rotation (free_rotate, omega)", r"free_rotate|sincos|__sin|__cos|angular_velocity"),
    ("walls", r"wall_forces_compute|ellipsoid_facet_hit|ellipsoid_plane|ellipsoid_triangle|closest_point|closest_on_triangle|distance_to_facet"),
    ("neighbour lists, history, sorting", r"NeighborList|CellGrid|HistoryStore|rebuild|sort_particles|permute|build_wall_candidates|build_contact_view|borders|exchange"),
    ("step, kicks, force sums", r"Simulation::step|compute_forces|sum_contact_forces|needs_rebuild"),
]


def main():
    rows = []
    for line in open(sys.argv[1]):
        m = re.match(r"\s*([0-9.]+)%\s+(.*?)\s*(-\s+-\s*)?$", line)
        if m:
            rows.append((float(m.group(1)), m.group(2)))
    total = sum(p for p, _ in rows)
    share = {name: 0.0 for name, _ in PHASES}
    other = 0.0
    for p, sym in rows:
        for name, pat in PHASES:
            if re.search(pat, sym):
                share[name] += p
                break
        else:
            other += p
    print(f"| phase | share of samples % |")
    print("|---|---:|")
    for name, _ in PHASES:
        print(f"| {name} | {share[name]:.1f} |")
    print(f"| other (start-up, output, libraries) | {other:.1f} |")
    if len(sys.argv) > 2:
        c = json.load(open(sys.argv[2]))["cost"]
        listed = c.get("ellipsoid_listed_pair_evaluations")
        cert = c.get("ellipsoid_pairs_proved_apart_by_last_normal")
        searches = c.get("ellipsoid_contact_searches")
        if listed:
            print(f"\nlisted ellipsoid pair evaluations {listed}: bounding spheres apart "
                  f"{100 * (listed - cert - searches) / listed:.1f} %, proved apart by the last normal "
                  f"{100 * cert / listed:.1f} %, searched {100 * searches / listed:.1f} % "
                  f"({c['ellipsoid_newton_steps_per_search']:.2f} Newton steps each)")
        seg_s, seg_n = c.get("segment_wall_time_s", c["wall_time_s"]), c.get("segment_steps", c["steps"])
        print(f"window: wall time {seg_s:.2f} s (guards {c.get('guard_time_s', 0):.2f} s), {seg_n} steps, "
              f"dt {c['dt_s']:.4g} s, {1e6 * seg_s / (seg_n * c['particles']):.3f} us per body-step")


if __name__ == "__main__":
    main()
