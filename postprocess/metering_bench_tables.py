#!/usr/bin/python3
"""Paper 001's bench verification (Tables 5 and 6) from replicated runs.

  /usr/bin/python3 postprocess/metering_bench_tables.py BENCH1.csv [BENCH2.csv ...] \
      [--point 1.63 1.5 60] [--seed-mass-mg 2.41]
  /usr/bin/python3 postprocess/metering_bench_tables.py --paper-check

Input: CSVs of `scaling/metering_sweeps.py --sweep BENCH --seed N` (one per
replicate; the rows of the chosen point, one per seed and row of holes).
Prints, per row (OC, IC), Table 5 (QI and MI of each run, their mean and
the paper's "standard error") and Table 6 (seed mass of each run, mean,
theoretical seed mass TSM, relative error RE, the CV between the two rows'
mean masses), beside the paper's values.

Definitions, read off the paper's own numbers (--paper-check reproduces
them from its data and exits 1 if one is off):
  * Table 5's "Standard Error" is the standard deviation with the n divisor:
    QI OC 94.58, 94.17, 95.42 give 0.52 (the n - 1 one is 0.64, the standard
    error of the mean 0.37).
  * Table 6's TSM is the number of seeds a row should deliver times the
    1000-seed mass (2.068 g = 858 seeds x 2.41 mg); here the seeds a row
    should deliver over its measured spacings, spacings + 1.
  * RE = (TSM - mean) / TSM; CV (5.15 %) is the CV (n - 1) of the two rows'
    mean masses. Its "CV of total seed mass" 8.60 % is the sample standard
    deviation of the five totals in g, x 100 (the CV is 2.29 %;
    tests/unit/test_seeding_indices.cpp).
"""
import argparse
import csv
import math
import sys

PAPER_T5 = {  # Table 5: three experiments, mean, "standard error"
    ("QI", "OC"): ([94.58, 94.17, 95.42], 94.72, 0.52),
    ("QI", "IC"): ([94.17, 94.58, 94.58], 94.44, 0.19),
    ("MI", "OC"): ([2.08, 2.5, 2.5], 2.36, 0.20),
    ("MI", "IC"): ([2.08, 1.25, 1.67], 1.67, 0.34),
}
PAPER_T6 = {"OC": [1.838, 1.808, 1.769, 1.824, 1.816], "IC": [2.072, 1.897, 1.972, 1.910, 1.889]}
PAPER_T6_SUMMARY = {"OC": (1.811, 2.068, 12.43), "IC": (1.948, 2.068, 5.80), "CV": 5.15}


def mean(v):
    return sum(v) / len(v)


def std_n(v):  # Table 5's "standard error"
    m = mean(v)
    return math.sqrt(sum((x - m) ** 2 for x in v) / len(v))


def std_n1(v):
    m = mean(v)
    return math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))


def cv(v):
    return 100.0 * std_n1(v) / mean(v)


def paper_check():
    bad = []
    for (idx, row), (vals, m, se) in PAPER_T5.items():
        for name, got, want, tol in (("mean", mean(vals), m, 0.005), ("SE", std_n(vals), se, 0.005)):
            ok = abs(got - want) <= tol
            print(f"Table 5 {idx} {row} {name}: {got:.3f} (paper {want})" + ("" if ok else "  MISMATCH"))
            if not ok:
                bad.append(f"T5 {idx} {row} {name}")
    means = {}
    for row, vals in PAPER_T6.items():
        m, tsm, re = PAPER_T6_SUMMARY[row]
        means[row] = mean(vals)
        got_re = 100.0 * (tsm - means[row]) / tsm
        for name, got, want, tol in (("mean", means[row], m, 0.0005), ("RE", got_re, re, 0.005)):
            ok = abs(got - want) <= tol
            print(f"Table 6 {row} {name}: {got:.4f} (paper {want})" + ("" if ok else "  MISMATCH"))
            if not ok:
                bad.append(f"T6 {row} {name}")
    got_cv = cv([means["OC"], means["IC"]])
    ok = abs(got_cv - PAPER_T6_SUMMARY["CV"]) <= 0.005
    print(f"Table 6 CV between rows: {got_cv:.3f} % (paper 5.15)" + ("" if ok else "  MISMATCH"))
    if not ok:
        bad.append("T6 CV")
    # 858 seeds x 2.41 mg = 2.06778 g, printed 2.068.
    tsm_seeds = round(2.068 / 2.41e-3)
    print(f"Table 6 TSM 2.068 g = {tsm_seeds} seeds x 2.41 mg = {tsm_seeds * 2.41e-3:.5f} g")
    if round(tsm_seeds * 2.41e-3, 3) != 2.068:
        bad.append("T6 TSM seeds")
    # Table 5's MI values are whole seeds out of 240 spacings per run
    # (2.08 = 5/240, 2.5 = 6/240, 1.25 = 3/240, 1.67 = 4/240).
    for (idx, row), (vals, _, _) in PAPER_T5.items():
        if idx == "MI" and any(abs(x - round(x * 2.4) / 2.4) > 0.005 for x in vals):
            bad.append(f"T5 MI {row} not k/240")
    print("Table 5 MI: whole seeds of 240 spacings per run")
    if bad:
        print("paper check failed: " + ", ".join(bad))
        return 1
    print("paper check: Tables 5 and 6 reproduced from their own data")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="*")
    ap.add_argument("--point", type=float, nargs=3, default=[1.63, 1.5, 60], metavar=("NP_kPa", "AV", "CA"))
    ap.add_argument("--seed-mass-mg", type=float, default=2.41, help="1000-seed mass / 1000 (paper: 2.41 mg)")
    ap.add_argument("--paper-check", action="store_true")
    args = ap.parse_args()
    if args.paper_check:
        return paper_check()
    if not args.csv:
        ap.error("give the BENCH sweeps.csv files, or --paper-check")

    runs = {}  # seed -> row -> dict
    for path in args.csv:
        with open(path) as f:
            for r in csv.DictReader(f):
                pt = (float(r["NP_kPa"]), float(r["AV_rad_s"]), float(r["CA_deg"]))
                if any(abs(a - b) > 1e-9 for a, b in zip(pt, args.point)):
                    continue
                if "seed_mass_g" not in r:
                    sys.exit(f"{path}: no seed_mass_g column (rerun with the current metering_sweeps.py)")
                runs.setdefault(r["seed"], {})[r["row"]] = r
    seeds = sorted(s for s, v in runs.items() if "OC" in v and "IC" in v)
    if len(seeds) < 2:
        sys.exit(f"need at least two replicates of the point {args.point}, found {len(seeds)}")

    print(f"Point NP {args.point[0]} kPa, AV {args.point[1]} rad/s, CA {args.point[2]} deg; "
          f"{len(seeds)} replicates (seeds {', '.join(seeds)})")
    print("\nTable 5 (QI, MI %): runs | mean | SE (n divisor, the paper's) || paper mean, SE")
    for idx in ("QI", "MI"):
        for row in ("OC", "IC"):
            v = [float(runs[s][row][idx]) for s in seeds]
            _, pm, pse = PAPER_T5[(idx, row)]
            print(f"  {idx} {row}: {' '.join(f'{x:6.2f}' for x in v)} | {mean(v):6.2f} | {std_n(v):5.2f}"
                  f" || {pm:6.2f}, {pse:4.2f}")
    print("  spacings per run: " + ", ".join(
        f"{s}: {float(runs[s]['OC']['spacings']):g} / {float(runs[s]['IC']['spacings']):g}" for s in seeds))

    print("\nTable 6 (seed mass per row, g): runs | mean | TSM | RE % || paper mean, RE")
    means = {}
    for row in ("OC", "IC"):
        v = [float(runs[s][row]["seed_mass_g"]) for s in seeds]
        tsm = mean([(float(runs[s][row]["spacings"]) + 1) * args.seed_mass_mg * 1e-3 for s in seeds])
        means[row] = mean(v)
        pm, _, pre = PAPER_T6_SUMMARY[row]
        print(f"  {row}: {' '.join(f'{x:.4f}' for x in v)} | {means[row]:.4f} | {tsm:.4f} | "
              f"{100 * (tsm - means[row]) / tsm:6.2f} || {pm}, {pre}")
        print(f"      mass per seed {1e3 * sum(v) / sum(float(runs[s][row]['seeds']) for s in seeds):.3f} mg")
    print(f"  CV between the rows' mean masses: {cv([means['OC'], means['IC']]):.2f} % (paper 5.15)")
    print(f"  inner / outer mean mass: {means['IC'] / means['OC']:.3f} (paper {1.948 / 1.811:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
