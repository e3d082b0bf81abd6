#!/usr/bin/python3
"""Single-factor sweeps of paper 001 (Figures 7-9, issue 7 item 6) on the
metering scene, one run after another, and a CSV of their indices.

  /usr/bin/python3 scaling/metering_sweeps.py --seeddem build/seeddem \
      --input inputs/metering_demo.yaml --out /tmp/sweeps [--sweep NP AV CA] \
      [--values V ...] [--spacings 30] [--seed N] [--nice 10] [--set KEY=VALUE ...] [--dry-run]

Sweeps (the paper's, section 3.1):
  NP 0.5 1.0 1.5 2.0 2.5 kPa at AV 2.5 rad/s, CA 60 deg   (Figure 7)
  AV 1.5 2.0 2.5 3.0 3.5 rad/s at NP 1.5 kPa, CA 60 deg   (Figure 8)
  CA 45 60 75 deg at NP 1.5 kPa, AV 2.5 rad/s             (Figure 9)
  CCD the 8 corners of the CCD (Table 3 runs 1-8; NP 0.5/2.5, AV 1.5/3.5,
      CA 45/75), validation only, run with --sweep CCD
  BENCH the bench verification point of Tables 5-6 (1.63 kPa, 1.5 rad/s,
      60 deg), validation only, run with --sweep BENCH and several --seed
The centre point (1.5 kPa, 2.5 rad/s, 60 deg) is run once and shared.
Every point is `seeddem run INPUT --set ...` into OUT/<NP>_<AV>_<CA>/; a point
whose summary.json holds metrics is not run again (resume by rerunning).
Snapshots, VTK and checkpoints are switched off (only summary.json and
thermo.csv are needed). Runs are serial and niced: the machine is shared.
Several processes may share one OUT (e.g. one per core): a point being run
by another live process (OUT/<point>/run.lock holds its pid) is skipped and
waited for, and OUT/sweeps.csv lists every finished point of every sweep in
OUT, whichever process ran it.
Writes OUT/sweeps.csv (one row per point and row of holes); plot it with
postprocess/metering_sweeps_plot.py (several CSVs, e.g. one per --seed, are
pooled there).
--seed N sets simulation.seed (the fill: seed sizes) and
metering.drop.scatter_seed (the drop scatter) to N, a replicate; the CSV
gets a `seed` column (-1: the input's).
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

SWEEPS = {
    "NP": [(np, 2.5, 60) for np in (0.5, 1.0, 1.5, 2.0, 2.5)],
    "AV": [(1.5, av, 60) for av in (1.5, 2.0, 2.5, 3.0, 3.5)],
    "CA": [(1.5, 2.5, ca) for ca in (45, 60, 75)],
    # The 8 corners of paper 001's face-centred CCD (Table 3 runs 1-8), off
    # the sweep axes: the validation runs the calibration never saw. Not in
    # the default --sweep list.
    "CCD": [(np_kpa, av, ca) for ca in (45, 75) for av in (1.5, 3.5) for np_kpa in (0.5, 2.5)],
    # The paper's bench verification at the optimised parameters (section 3.3,
    # Tables 5 and 6: NP 1.63 kPa, AV 1.5 rad/s, CA 60 deg); run it with
    # several --seed values and summarise with postprocess/metering_bench_tables.py.
    "BENCH": [(1.63, 1.5, 60)],
}


def point_name(np_kpa, av, ca):
    return f"NP{np_kpa:g}_AV{av:g}_CA{ca:g}"


def finished(out):
    summary = os.path.join(out, "summary.json")
    if not os.path.exists(summary):
        return False
    with open(summary) as h:
        return bool(json.load(h).get("metrics"))


def take_lock(out):
    """True if this process may run the point in `out`: no other live process
    holds its lock (a lock whose pid is gone is stale and taken over)."""
    os.makedirs(out, exist_ok=True)
    lock = os.path.join(out, "run.lock")
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                with open(lock) as h:
                    pid = int(h.read().strip() or 0)
                os.kill(pid, 0)
                return False  # alive: someone else runs it
            except (ValueError, ProcessLookupError):
                os.remove(lock)  # stale
                continue
            except PermissionError:
                return False
        with os.fdopen(fd, "w") as h:
            h.write(str(os.getpid()))
        return True
    return False


def run_point(args, np_kpa, av, ca):
    """Runs one point; returns False if another process is running it."""
    out = os.path.join(args.out, point_name(np_kpa, av, ca))
    if finished(out):
        return True
    if not args.dry_run and not take_lock(out):
        return False
    if finished(out):  # finished between the check and the lock
        os.remove(os.path.join(out, "run.lock"))
        return True
    sets = [
        f"metering.vacuum.negative_pressure={np_kpa * 1000:g}",
        f"metering.plate.angular_velocity={av:g}",
        f"metering.cone_angle_deg={ca:g}",
        f"metering.measurement.spacings={args.spacings}",
        "output.snapshots=false",
        "output.vtk.enabled=false",
        "output.checkpoint.interval=0",
    ] + ([f"simulation.seed={args.seed}", f"metering.drop.scatter_seed={args.seed}"]
         if args.seed is not None else []) + args.set
    cmd = ["nice", "-n", str(args.nice), args.seeddem, "run", args.input, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    print(" ".join(cmd), flush=True)
    if args.dry_run:
        return True
    t0 = time.time()
    try:
        with open(os.path.join(out, "run.log"), "w") as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
        if rc != 0:
            sys.exit(f"{out}: seeddem exited with {rc} (see run.log)")
        with open(os.path.join(out, "wall_s.txt"), "w") as h:
            h.write(f"{time.time() - t0:.1f}\n")
    finally:
        os.remove(os.path.join(out, "run.lock"))
    return True


def point_rows(args, sweep, pt, out):
    with open(os.path.join(out, "summary.json")) as h:
        m = json.load(h)["metrics"]
    wall = 0.0
    if os.path.exists(os.path.join(out, "wall_s.txt")):
        with open(os.path.join(out, "wall_s.txt")) as h:
            wall = float(h.read())
    rows = []
    for row in ("OC", "IC"):
        rows.append({
            "sweep": sweep, "NP_kPa": pt[0], "AV_rad_s": pt[1], "CA_deg": pt[2], "row": row,
            "seed": args.seed if args.seed is not None else -1,
            "spacings": m.get(f"row_{row}_spacings", 0),
            "QI": m.get(f"row_{row}_QI_percent", float("nan")),
            "MI": m.get(f"row_{row}_MI_percent", float("nan")),
            "multiple": m.get(f"row_{row}_multiple_index_percent", float("nan")),
            "CV": m.get(f"row_{row}_precision_CV_percent", float("nan")),
            "wall_s": wall,
            "seeds": m.get(f"row_{row}_seeds_measured", float("nan")),
            "seed_mass_g": m.get(f"row_{row}_seed_mass_g", float("nan")),
        })
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeddem", default="build/seeddem")
    ap.add_argument("--input", default="inputs/metering_demo.yaml")
    ap.add_argument("--out", required=True)
    ap.add_argument("--sweep", nargs="+", default=["NP", "AV", "CA"], choices=sorted(SWEEPS))
    ap.add_argument("--spacings", type=int, default=30, help="spacings per row and point")
    ap.add_argument("--seed", type=int, help="replicate: simulation.seed and scatter_seed")
    ap.add_argument("--nice", type=int, default=10)
    ap.add_argument("--set", action="append", default=[], help="extra override for every point")
    ap.add_argument("--values", type=float, nargs="+",
                    help="run only these values of the swept factor (e.g. --sweep NP --values 2.5)")
    ap.add_argument("--dry-run", action="store_true")
    args = ap.parse_args()

    wanted = []
    for sweep in args.sweep:
        k = {"NP": 0, "AV": 1, "CA": 2}.get(sweep)
        if args.values and k is None:
            sys.exit(f"--values needs a single-factor sweep (NP, AV or CA), not {sweep}")
        for pt in SWEEPS[sweep]:
            if args.values and not any(abs(pt[k] - v) < 1e-9 for v in args.values):
                continue
            if pt not in wanted:
                wanted.append(pt)
    waiting = [pt for pt in wanted if not run_point(args, *pt)]
    if args.dry_run:
        return
    while waiting:  # points other processes are running
        print("waiting for", ", ".join(point_name(*pt) for pt in waiting), flush=True)
        time.sleep(20)
        # Finished, or run here if its process died without finishing it.
        waiting = [pt for pt in waiting if not run_point(args, *pt)]
    for pt in wanted:
        out = os.path.join(args.out, point_name(*pt))
        r = point_rows(args, "", pt, out)
        print(f"{point_name(*pt)}: OC QI {r[0]['QI']:.1f} MI {r[0]['MI']:.1f} "
              f"mult {r[0]['multiple']:.1f} | IC QI {r[1]['QI']:.1f} MI {r[1]['MI']:.1f} "
              f"mult {r[1]['multiple']:.1f}  ({r[0]['wall_s']:.0f} s)", flush=True)
    # The CSV: every finished point of every sweep in OUT (the centre point in
    # each sweep it belongs to), whichever process ran it.
    rows = []
    for sweep, pts in SWEEPS.items():
        for pt in pts:
            out = os.path.join(args.out, point_name(*pt))
            if finished(out):
                rows += point_rows(args, sweep, pt, out)
    if rows:
        path = os.path.join(args.out, "sweeps.csv")
        with open(path + ".tmp", "w", newline="") as h:
            w = csv.DictWriter(h, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        os.replace(path + ".tmp", path)
        print("wrote", path)


if __name__ == "__main__":
    main()
