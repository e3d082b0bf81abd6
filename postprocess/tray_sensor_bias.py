#!/usr/bin/python3
"""How far each tray sensor's kappa_i is from the seed mass actually above it.

A sensor sums the normal contact forces on its patch of the bottom and turns
them into an SMA (g/cm2) through the weight of the column above it (docs/input.md,
"tray"). This script compares, over the run's statistics window (after
warm-up), the mean of each sensor's filtered kappa_i with the mean SMA of the
seeds whose centres lie over the sensor's square in the particle snapshots
of results.h5 (so the comparison needs `output.snapshot_interval` > 0; the
more snapshots in the window, the better the mean). The tray's own motion
(4 mm along n_v, a tilt of at most a few degrees) moves the square by less
than a millimetre and is ignored: the square is taken at its rest position.

    /usr/bin/python3 postprocess/tray_sensor_bias.py RESULTS.h5 [--from T]

Prints, per sensor: mean kappa_i, the mean SMA over it, their ratio, the
same for the mean of the four, kappa_0, and the ground-truth area that holds
the sensor's centre.
"""
import argparse
import math
import sys

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results")
    ap.add_argument("--from", dest="t_from", type=float, default=None,
                    help="start of the window (s); default record_from + warmup")
    a = ap.parse_args()
    f = h5py.File(a.results, "r")
    par = {k: np.ravel(f["tray/parameters"][k][()]) for k in f["tray/parameters"]}
    t0 = a.t_from if a.t_from is not None else float(par["record_from"][0] + par["warmup"][0])
    sx, sy, side = par["sensor_x"], par["sensor_y"], float(par["sensor_side"][0])
    sig = f["timeseries/signals"]
    t = sig["time"][()]
    sel = t >= t0
    if not sel.any():
        sys.exit(f"tray_sensor_bias: no signal samples after t = {t0} s")
    kappa = [float(np.mean(sig[f"kappa_{i + 1}"][()][sel])) for i in range(4)]

    # Seed mass over each sensor square, per snapshot in the window.
    densities = None
    over = [[] for _ in range(4)]
    times = []
    for name in sorted(f["snapshots"]):
        g = f["snapshots"][name]
        ts = float(g.attrs["time"])
        if ts < t0:
            continue
        x = g["position"][()]
        r = g["radius"][()]
        if densities is None:
            # One seed material in the tray: its density from the embedded
            # input is not needed, the mass follows from kappa0 and the count.
            n = len(r)
            area_cm2 = par["tray_length"][0] * par["tray_width"][0] * 1e4
            mass_g = par["kappa0"][0] * area_cm2 / n  # g per seed (equal seeds)
            densities = mass_g
        times.append(ts)
        for i in range(4):
            inside = (np.abs(x[:, 0] - sx[i]) <= 0.5 * side) & (np.abs(x[:, 1] - sy[i]) <= 0.5 * side)
            over[i].append(densities * np.count_nonzero(inside) / (side * side * 1e4))
    if not times:
        sys.exit(f"tray_sensor_bias: no snapshot after t = {t0} s (set output.snapshot_interval)")
    true = [float(np.mean(v)) for v in over]
    spread = [float(np.std(v)) for v in over]

    gt = f["tray/ground_truth"]
    ax, ay = par["area_x"], par["area_y"]
    area_sma = gt["area_sma"][()]
    gt_t = gt["time"][()]
    gsel = gt_t >= t0

    k0 = float(par["kappa0"][0])
    print(f"{a.results}: window t >= {t0:.3f} s, {int(sel.sum())} sensor samples, "
          f"{len(times)} snapshots; kappa0 = {k0:.4f} g/cm2; sensor side {side * 1e3:.0f} mm")
    print("| sensor | centre (mm) | mean kappa_i | mean SMA over it (snapshot s.d.) | kappa_i / SMA - 1 | "
          "ground-truth area SMA | SMA over it / kappa0 - 1 |")
    print("|---|---|---|---|---|---|---|")
    for i in range(4):
        a_idx = int(np.argmin((ax - sx[i]) ** 2 + (ay - sy[i]) ** 2))
        gt_mean = float(np.mean(area_sma[gsel, a_idx])) if gsel.any() else math.nan
        print(f"| {i + 1} | ({sx[i] * 1e3:.1f}, {sy[i] * 1e3:.1f}) | {kappa[i]:.4f} | "
              f"{true[i]:.4f} ({spread[i]:.4f}) | {100 * (kappa[i] / true[i] - 1):+.2f} % | "
              f"{gt_mean:.4f} | {100 * (true[i] / k0 - 1):+.2f} % |")
    km, tm = float(np.mean(kappa)), float(np.mean(true))
    print(f"| mean of 4 | | {km:.4f} | {tm:.4f} | {100 * (km / tm - 1):+.2f} % | | "
          f"{100 * (tm / k0 - 1):+.2f} % |")
    print(f"kappa_m = mean of the four (symmetric sensors): {km:.4f} g/cm2, "
          f"E_delta of the mean {100 * abs(km / k0 - 1):.2f} %; of which the sensors' bias against the "
          f"mass over them is {100 * (km / tm - 1):+.2f} % and the mass over them against kappa0 "
          f"{100 * (tm / k0 - 1):+.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
