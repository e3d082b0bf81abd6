#!/usr/bin/python3
"""Paper 001's Table 3 design filled with simulated responses, for `seeddem doe fit`.

  /usr/bin/python3 postprocess/metering_table3_sim.py SWEEPS.csv [MORE.csv ...] \
      [--table3 tests/data/paper001_table3.csv] --out sim_table3.csv

Input: the CSVs of scaling/metering_sweeps.py (sweeps, --sweep CCD corners,
replicates with --seed). Output: a CSV in the layout of
tests/data/paper001_table3.csv (the same `# factor` lines, coded levels and
response columns QI_O, MI_O, QI_I, MI_I, plus the spacings n_O, n_I each
index rests on), one line per Table 3 run that was simulated, in Table 3's
order. Coded levels: NP = 1.5 + c kPa, AV = 2.5 + c rad/s, CA = 60 + 15 c
deg. A design point simulated several times (replicates) gives one line per
replicate at the centre (Table 3's six centre runs 15-20 are replicates too:
as many centre lines as there are simulated centre replicates, at most six)
and the spacing-weighted mean elsewhere. Missing points are listed on
stderr; the fit then runs on the points there are.

  seeddem doe fit sim_table3.csv --response QI_O --response MI_O \
      --response QI_I --response MI_I
"""
import argparse
import csv
import os
import sys


def read_table3(path):
    factors, rows = [], []
    with open(path) as f:
        lines = f.read().splitlines()
    for ln in lines:
        if ln.startswith("# factor"):
            factors.append(ln)
    body = [ln for ln in lines if not ln.startswith("#")]
    for r in csv.DictReader(body):
        rows.append(r)
    return factors, rows


def actual(coded):
    np_c, av_c, ca_c = coded
    return (round(1.5 + np_c, 6), round(2.5 + av_c, 6), round(60 + 15 * ca_c, 6))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="+")
    # Relative to this script, so it runs from any folder (issue 25: the
    # relative default failed outside the repository root).
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--table3",
                    default=os.path.join(here, "..", "tests", "data", "paper001_table3.csv"))
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    # point -> seed -> row -> (QI, MI, n); the last file wins for a repeated (point, seed, row).
    runs = {}
    for path in args.csv:
        with open(path) as f:
            for r in csv.DictReader(f):
                key = (round(float(r["NP_kPa"]), 6), round(float(r["AV_rad_s"]), 6),
                       round(float(r["CA_deg"]), 6))
                runs.setdefault(key, {}).setdefault(r["seed"], {})[r["row"]] = (
                    float(r["QI"]), float(r["MI"]), float(r["spacings"]))

    factors, t3 = read_table3(args.table3)
    out, missing = [], []
    centre_seeds = None  # Table 3's centre runs take the centre replicates in seed order
    for r in t3:
        coded = (int(r["NP_coded"]), int(r["AV_coded"]), int(r["CA_coded"]))
        reps = {s: v for s, v in runs.get(actual(coded), {}).items() if "OC" in v and "IC" in v}
        if coded == (0, 0, 0) and reps:
            if centre_seeds is None:
                centre_seeds = sorted(reps)
            reps = {centre_seeds[0]: reps[centre_seeds.pop(0)]} if centre_seeds else {}
        if not reps:
            missing.append(r["run"])
            continue
        # QI, MI per row: spacing-weighted over the replicates (one at the centre).
        vals, ns = [], []
        for row in ("OC", "IC"):
            n = sum(v[row][2] for v in reps.values())
            vals += [sum(v[row][j] * v[row][2] for v in reps.values()) / n for j in (0, 1)]
            ns.append(n)
        out.append([r["run"], *map(str, coded)] + [f"{x:.2f}" for x in vals] + [f"{n:g}" for n in ns])
    if missing:
        print("not simulated: Table 3 runs " + ", ".join(missing), file=sys.stderr)
    with open(args.out, "w") as f:
        f.write("# Paper 001 Table 3 design with SeedDEM responses (postprocess/metering_table3_sim.py)\n")
        f.write("# from: " + " ".join(args.csv) + "\n")
        for ln in factors:
            f.write(ln + "\n")
        f.write("run,NP_coded,AV_coded,CA_coded,QI_O,MI_O,QI_I,MI_I,n_O,n_I\n")
        for row in out:
            f.write(",".join(row) + "\n")
    print(f"{len(out)} of {len(t3)} Table 3 runs -> {args.out}")


if __name__ == "__main__":
    main()
