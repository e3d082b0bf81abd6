#!/usr/bin/python3
"""Why is the simulated bed flatter than paper 000's? (issue 20 item 1)

One factor at a time from inputs/tray_half.yaml (350 x 210 mm, full-size
60 mm sensors, kappa_0 1.2, spheres at 5 MPa, 0.5 s settling + 10 s
vibration), each over several interference seeds (tray.interference.seed).
Every run is one rank, into OUT/<case>/s<seed>; a run with a summary.json
is done and skipped, a run with checkpoints but no summary is continued
with --restart (a stopped session loses at most one checkpoint interval,
0.25 s). After each run one row is appended to the results CSV.

What a row holds, from the run's tray_areas.csv (the 10 x 6 ground-truth
areas every ~0.01 s; the plane fitted here with numpy, as eq. 3):
  - the plane's R2 and its slope |grad kappa| (g/cm2 per m) averaged over
    each second of vibration (r2_s1 .. r2_s10, slope_s1 .. slope_s10), so
    convergence can be read off: is R2 still rising at the end?
  - from summary.json: the paper's chain's mean and max E_delta over the
    statistics window (table1_dem_E_delta_*), the ground truth's mean R2,
    and the cost (wall time, particle-steps per second, the load average
    at the start).

Cases (CASES below): base; the seed shape (9-sphere clump, true
ellipsoid); rolling resistance; friction; stiffness 50 MPa (375 MPa: the
paper's, 8 x the steps, run with --cases stiffness_375 when the budget
allows); the interference process (re-targeted every 0.25 s or 1 s, up to
5 deg, a fixed 1 deg tilt); and no interference at all.

  /usr/bin/python3 scaling/tray_factors/run_factor_study.py --exe build/seeddem \\
      --out out/tray_factors --cases base --seeds 1 2 3 --jobs 2

Cost (check): 32693 seeds x 363795 steps = 1.19e10 body-steps, ~0.3
core-hours a sphere run on a quiet core; the ellipsoid about 5 x that.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SCENE = os.path.join(ROOT, "inputs", "tray_half.yaml")

# Shaped seeds sit on a lattice of bounding spheres: the fill needs higher walls.
TALL = ["tray.wall_height=0.125"]
CASES = {
    "base": [],
    "shape_clump9": ["tray.seed.shape=multisphere", "tray.seed.spheres=9"] + TALL,
    "shape_ellipsoid": ["tray.seed.shape=ellipsoid"] + TALL,
    "rolling_0.05": ["contact.rolling=constant_directional_torque",
                     "interactions.0.rolling_friction=0.05",
                     "interactions.1.rolling_friction=0.05"],
    "friction_0.7": ["interactions.0.friction=0.7", "interactions.1.friction=0.5"],
    "stiffness_50": ["materials.0.youngs_modulus=5.0e7"],
    "stiffness_375": ["materials.0.youngs_modulus=3.75e8"],
    "interference_0.25s": ["tray.interference.interval=0.25"],
    "interference_1s": ["tray.interference.interval=1.0"],
    "interference_5deg": ["tray.interference.max_angle_deg=5"],
    "interference_none": ["tray.interference.max_angle_deg=0"],
    "tilt_1deg": ["tray.vibration.tilt_x_deg=1"],
}
SETTLE = 0.5  # s: tray.settle_time of tray_half.yaml
NO_INTERFERENCE = {"interference_none"}


def plane_stats(areas_csv, nx=10, ny=6, length=0.35, width=0.21):
    """R2 and slope of the least-squares plane of every ground-truth sample."""
    d = np.loadtxt(areas_csv, delimiter=",", skiprows=1, ndmin=2)
    t, sma = d[:, 0], d[:, 1:]
    k = np.arange(nx * ny)
    x = -0.5 * length + (k % nx + 0.5) * length / nx
    y = -0.5 * width + (k // nx + 0.5) * width / ny
    a = np.column_stack([np.ones_like(x), x, y])
    coef, *_ = np.linalg.lstsq(a, sma.T, rcond=None)  # (3, samples)
    fit = (a @ coef).T
    ss_res = ((sma - fit) ** 2).sum(axis=1)
    ss_tot = ((sma - sma.mean(axis=1, keepdims=True)) ** 2).sum(axis=1)
    # A bed that does not vary (ss_tot at rounding level): R2 0 by convention.
    varies = ss_tot > 1e-20 * (sma ** 2).sum(axis=1)
    r2 = np.where(varies, 1 - ss_res / np.where(varies, ss_tot, 1), 0.0)
    slope = np.hypot(coef[1], coef[2])
    return t, r2, slope


def run_one(exe, out, case, seed, nice):
    d = os.path.join(out, case, f"s{seed}")
    summary = os.path.join(d, "summary.json")
    if os.path.exists(summary):
        return d, "done before"
    sets = CASES[case] + [f"tray.interference.seed={seed}"]
    # Without an interference angle its seed changes nothing (seeds 2 and 3
    # were bitwise copies of seed 1): the repeats vary the fill's jitter
    # instead (simulation.seed; seed 1 keeps the input's 2019).
    if case in NO_INTERFERENCE:
        sets.append(f"simulation.seed={2018 + seed}")
    cmd = ["nice", "-n", str(nice), exe, "run", SCENE, "--quiet", "--out", d]
    for s in sets:
        cmd += ["--set", s]
    ck = os.path.join(d, "checkpoints")
    if os.path.isdir(ck) and any(f.endswith(".h5") for f in os.listdir(ck)):
        cmd += ["--restart", d]
    os.makedirs(os.path.dirname(d), exist_ok=True)
    load = os.getloadavg()[0]
    t0 = time.time()
    with open(d + ".log", "a") as log:
        log.write(f"# {time.ctime()} load {load:.2f}: {' '.join(cmd)}\n")
        log.flush()
        rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT,
                             env=dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1",
                                      OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1"))
    if rc != 0:
        return d, f"exit {rc} (see {d}.log)"
    return d, f"ran in {time.time() - t0:.0f} s, load {load:.2f} at its start"


def row_of(d, case, seed):
    m = json.load(open(os.path.join(d, "summary.json")))
    met, cost = m["metrics"], m["cost"]
    t, r2, slope = plane_stats(os.path.join(d, "tray_areas.csv"))
    row = {"case": case, "seed": seed,
           "dem_E_delta_mean_pct": met.get("table1_dem_E_delta_mean_pct"),
           "dem_E_delta_max_pct": met.get("table1_dem_E_delta_max_pct"),
           "gt_r2_mean": met.get("gt_r2_mean"),
           "wall_time_s": cost.get("wall_time_s"),
           "particle_steps_per_s": cost.get("particle_steps_per_s")}
    for s in range(1, 11):
        w = (t >= SETTLE + s - 1) & (t < SETTLE + s)
        row[f"r2_s{s}"] = float(r2[w].mean()) if w.any() else float("nan")
        row[f"slope_s{s}"] = float(slope[w].mean()) if w.any() else float("nan")
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--exe", required=True)
    ap.add_argument("--out", default="out/tray_factors")
    ap.add_argument("--cases", nargs="+", default=["base"], choices=sorted(CASES))
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--jobs", type=int, default=1, help="runs side by side (one rank each)")
    ap.add_argument("--nice", type=int, default=19)
    ap.add_argument("--csv", default=os.path.join(HERE, "factor_runs.csv"))
    a = ap.parse_args()
    exe = os.path.abspath(a.exe)
    todo = [(c, s) for c in a.cases for s in a.seeds]
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = {pool.submit(run_one, exe, a.out, c, s, a.nice): (c, s) for c, s in todo}
        for f in futures:
            c, s = futures[f]
            d, what = f.result()
            print(f"{c} seed {s}: {what}", flush=True)
            if not os.path.exists(os.path.join(d, "summary.json")):
                continue
            row = row_of(d, c, s)
            rows = []
            if os.path.exists(a.csv):
                rows = [r for r in csv.DictReader(open(a.csv))
                        if not (r["case"] == c and int(r["seed"]) == s)]
            rows.append(row)
            with open(a.csv, "w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=list(row))
                w.writeheader()
                w.writerows(rows)
            print(f"  R2 by second {[round(row[f'r2_s{k}'], 3) for k in range(1, 11)]}; "
                  f"E_delta mean {row['dem_E_delta_mean_pct']}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
