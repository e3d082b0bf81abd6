#!/usr/bin/python3
"""Where the extra seeds of a multiple sit on their hole at the cut-off.

  /usr/bin/python3 postprocess/metering_doubles.py RUN_DIR [--cutoff-deg 100] \
      [--radius 0.075 0.067]

Reads RUN_DIR/results.h5 /metering/releases (docs/output.md). The seeds
released by one hole at one cut-off (same row, hole and time) are one
release; two or more seeds make a multiple. For each multiple, every seed is
placed in the hole's frame at the cut-off angle (the plate plane y = 0, the
hole at radius R): radial offset (x . e_r - R), tangential offset (x . e_t,
positive in the direction of rotation) and height y above the plate. The seed
nearest the hole is the held one; the others are the extra seeds. Prints
their offsets and how many lie in line with the held seed (|radial| below
the tangential) or beside it: the row's cleaning-device gate (blade tips at
R +- clearance) removes seeds displaced radially, so an in-line double passes
it.
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--cutoff-deg", type=float, default=100.0, help="metering.vacuum.cutoff_angle_deg")
    ap.add_argument("--radius", type=float, nargs="+", default=[0.075, 0.067],
                    help="hole-circle radius of each row, m (metering.rows[k].radius)")
    args = ap.parse_args()
    path = os.path.join(args.run, "results.h5")
    with h5py.File(path, "r") as f:
        if "metering/releases" not in f:
            sys.exit(f"{path}: no /metering/releases (a run of an older seeddem?)")
        g = f["metering/releases"]
        t, row, hole = g["time"][:], g["row"][:].astype(int), g["hole"][:].astype(int)
        x = g["x"][:]
    phi = math.radians(args.cutoff_deg)
    e_r = np.array([math.sin(phi), 0.0, -math.cos(phi)])
    e_t = np.array([math.cos(phi), 0.0, math.sin(phi)])
    groups = {}
    for i in range(len(t)):
        groups.setdefault((row[i], hole[i], round(t[i], 9)), []).append(i)
    for k, R in enumerate(args.radius):
        label = {0: "OC", 1: "IC"}.get(k, str(k))
        rel = [v for key, v in groups.items() if key[0] == k]
        multi = [v for v in rel if len(v) >= 2]
        inline = beside = 0
        offsets = []
        for v in multi:
            pos = [(float(x[i] @ e_r) - R, float(x[i] @ e_t), float(x[i][1])) for i in v]
            held = min(range(len(v)), key=lambda j: math.hypot(pos[j][0], pos[j][1]))
            for j, p in enumerate(pos):
                if j == held:
                    continue
                dr, dt = p[0] - pos[held][0], p[1] - pos[held][1]
                offsets.append((dr, dt, p[2]))
                if abs(dr) < abs(dt):
                    inline += 1
                else:
                    beside += 1
        print(f"{label}: {len(rel)} releases, {len(multi)} multiples, {inline + beside} extra seeds: "
              f"{inline} in line with the held seed, {beside} beside it")
        for dr, dt, y in offsets[:12]:
            print(f"    extra seed: radial {1e3 * dr:+6.2f} mm, tangential {1e3 * dt:+6.2f} mm, "
                  f"height {1e3 * y:5.2f} mm")
        if offsets:
            a = np.array(offsets) * 1e3
            print(f"    median |radial| {np.median(np.abs(a[:, 0])):.2f} mm, "
                  f"median |tangential| {np.median(np.abs(a[:, 1])):.2f} mm, "
                  f"median height {np.median(a[:, 2]):.2f} mm")


if __name__ == "__main__":
    main()
