#!/usr/bin/python3
"""QI and MI of the simulated single-factor sweeps beside paper 001's values.

  /usr/bin/python3 postprocess/metering_sweeps_plot.py OUT/sweeps.csv [MORE.csv ...] \
      [--table3 tests/data/paper001_table3.csv] [--png OUT/sweeps.png]

Input: the CSV(s) of scaling/metering_sweeps.py; the rows of one point and
row of holes from several CSVs (replicates, --seed) are pooled: each index
is the spacing-weighted mean, n the sum of the spacings. Draws a 3 x 3
figure (QI, MI and the multiple index against NP, AV, CA; outer row OC and
inner row IC), with
  * simulated points (pooled), error bars the binomial standard error
    sqrt(p (1 - p) / n) of n spacings; the replicates as small dots;
  * the paper's single-factor statements (section 3.1, Figures 7-9, whose
    plotted points are not in the text): the QI maxima and where they are,
    the factor range with Q >= 92 % and M <= 4 %, M >= 7 % at low NP / high AV;
  * the paper's Table 3 runs that lie on the sweep's axis (their multiple
    index is 100 - QI - MI) (the others at
    level 0): NP runs 9, 10; AV runs 11, 12; CA runs 13, 14; centre runs 15-20
    (mean, with their min-max as bar). These are the CCD data kept for
    validation, not used in the calibration.
  * the QI peak of each row and sweep as the vertex of a least-squares
    quadratic through the simulated points (the paper reads its maxima off
    its curves; its response surface, eq. 18-21, is quadratic too), drawn
    as a thin line, printed beside the paper's maximum.
Prints the table simulated vs paper (Table 3 axis runs) to stdout.
If the CSVs hold the CCD corners (`metering_sweeps.py --sweep CCD`), also
prints them beside Table 3 runs 1-8 and draws a parity plot (simulated
against Table 3, QI and MI, both rows, every Table 3 point that was
simulated: corners, axial points, centre) into VALIDATION.png (default
beside the figure, sweeps_validation.png), with the mean absolute
difference per index and row.
"""
import argparse
import csv
import math
import os

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FACTORS = {"NP": ("NP_kPa", "NP (kPa)", 1.5, 0.5, 2.5),
           "AV": ("AV_rad_s", "AV (rad/s)", 2.5, 1.5, 3.5),
           "CA": ("CA_deg", "CA (deg)", 60.0, 45.0, 75.0)}
# Section 3.1 (text): maxima (factor value or None if not stated), band.
TEXT = {
    "NP": {"QI_max": {"OC": (1.71, 95.45), "IC": (1.63, 94.58)}, "band": (1.57, 2.16), "low_MI": "low"},
    "AV": {"QI_max": {"OC": (None, 95.45), "IC": (None, 94.58)}, "band": (1.62, 2.28), "low_MI": "high"},
    "CA": {"QI_max": {"OC": (None, 95.91), "IC": (None, 94.78)}, "band": None, "low_MI": None},
}
COLOURS = {"OC": "tab:blue", "IC": "tab:red"}


def read_table3(path):
    rows = []
    with open(path) as h:
        for line in h:
            if line.startswith("#") or line.startswith("run,"):
                continue
            v = line.strip().split(",")
            if len(v) < 8:
                continue
            rows.append({"coded": tuple(int(x) for x in v[1:4]),
                         "OC": (float(v[4]), float(v[5])), "IC": (float(v[6]), float(v[7]))})
    return rows


def table3_axis(t3, sweep):
    """{factor value: {row: [(QI, MI), ...]}} for the runs on this sweep's axis."""
    k = list(FACTORS).index(sweep)
    _, _, centre, lo, hi = FACTORS[sweep]
    out = {}
    for r in t3:
        others = [c for j, c in enumerate(r["coded"]) if j != k]
        if any(others):
            continue
        x = centre + r["coded"][k] * (hi - centre)
        for row in ("OC", "IC"):
            out.setdefault(x, {}).setdefault(row, []).append(r[row])
    return out


def pool(raw):
    """One row per (sweep, point, row of holes): spacing-weighted indices over
    the replicates, n their total; `replicates` keeps each one's indices."""
    groups = {}
    for r in raw:
        k = (r["sweep"], float(r["NP_kPa"]), float(r["AV_rad_s"]), float(r["CA_deg"]), r["row"])
        groups.setdefault(k, []).append(r)
    out = []
    for k, rs in groups.items():
        n = sum(float(r["spacings"]) for r in rs)
        row = dict(rs[0])
        row["spacings"] = n
        for idx in ("QI", "MI", "multiple"):
            row[idx] = sum(float(r[idx]) * float(r["spacings"]) for r in rs) / max(n, 1.0)
        row["replicates"] = [{idx: float(r[idx]) for idx in ("QI", "MI", "multiple")} for r in rs]
        out.append(row)
    return out


def quadratic_peak(xs, ys):
    """(x, y) of the vertex of the least-squares quadratic through the points,
    the coefficients, or None if it has no maximum inside [min x, max x]."""
    if len(xs) < 3:
        return None
    c = np.polyfit(xs, ys, 2)
    if c[0] >= 0:
        return None
    xv = -c[1] / (2 * c[0])
    if not min(xs) <= xv <= max(xs):
        return None
    return xv, float(np.polyval(c, xv)), c


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--table3", default=os.path.join(HERE, "..", "tests", "data", "paper001_table3.csv"))
    ap.add_argument("--png")
    ap.add_argument("--validation-png")
    args = ap.parse_args()
    png = args.png or os.path.join(os.path.dirname(args.csv[0]), "sweeps.png")
    raw = []
    for path in args.csv:
        with open(path) as h:
            raw += list(csv.DictReader(h))
    sim = pool(raw)
    t3 = read_table3(args.table3)

    fig, axes = plt.subplots(3, 3, figsize=(13, 10), sharey="row")
    print("sweep  value  row  sim QI  sim MI  sim mult  n (reps) | paper QI  MI (Table 3)")
    for j, sweep in enumerate(FACTORS):
        key, label, centre, lo, hi = FACTORS[sweep]
        pts = [r for r in sim if r["sweep"] == sweep]
        axis = table3_axis(t3, sweep)
        for row in ("OC", "IC"):
            rs = sorted((r for r in pts if r["row"] == row), key=lambda r: float(r[key]))
            xs = [float(r[key]) for r in rs]
            for i, idx in enumerate(("QI", "MI", "multiple")):
                ys = [float(r[idx]) for r in rs]
                for r in rs:
                    reps = r["replicates"]
                    if len(reps) > 1:
                        axes[i][j].plot([float(r[key])] * len(reps), [q[idx] for q in reps], ".",
                                        ms=4, color=COLOURS[row], alpha=0.5)
                ns = [max(float(r["spacings"]), 1.0) for r in rs]
                es = [100 * math.sqrt(max(y / 100 * (1 - y / 100), 0) / n) for y, n in zip(ys, ns)]
                axes[i][j].errorbar(xs, ys, yerr=es, fmt="o-", color=COLOURS[row], capsize=3,
                                    label=f"simulated {row}")
                tx = sorted(axis)
                def val(v):  # QI, MI or the multiple index 100 - QI - MI of a Table 3 run
                    return v[i] if i < 2 else 100.0 - v[0] - v[1]
                tm = [sum(val(v) for v in axis[x][row]) / len(axis[x][row]) for x in tx]
                lo_e = [tm[q] - min(val(v) for v in axis[tx[q]][row]) for q in range(len(tx))]
                hi_e = [max(val(v) for v in axis[tx[q]][row]) - tm[q] for q in range(len(tx))]
                axes[i][j].errorbar(tx, tm, yerr=[lo_e, hi_e], fmt="s--", mfc="none",
                                    color=COLOURS[row], alpha=0.6, capsize=3,
                                    label=f"paper Table 3 {row} (validation)")
            for r in rs:
                x = float(r[key])
                p = axis.get(x, {}).get(row)
                pq = sum(v[0] for v in p) / len(p) if p else float("nan")
                pm = sum(v[1] for v in p) / len(p) if p else float("nan")
                print(f"{sweep:5s} {x:6g} {row}  {float(r['QI']):6.1f}  {float(r['MI']):6.1f}  "
                      f"{float(r['multiple']):6.1f}  {int(float(r['spacings'])):3d} ({len(r['replicates'])}) | "
                      f"{pq:6.1f}  {pm:5.1f}")
            xm, qm = TEXT[sweep]["QI_max"][row]
            peak = quadratic_peak(xs, [float(r["QI"]) for r in rs])
            if peak:
                xv, yv, c = peak
                xf = np.linspace(min(xs), max(xs), 60)
                axes[0][j].plot(xf, np.polyval(c, xf), "-", lw=0.7, color=COLOURS[row], alpha=0.6)
                axes[0][j].plot([xv], [yv], "^", ms=8, color=COLOURS[row], mfc="none",
                                label=f"simulated {row} QI peak (quadratic fit)")
            where = f"at {xm:g}" if xm is not None else "(position not stated)"
            print(f"{sweep:5s} {row} QI peak of the quadratic fit: "
                  + (f"{peak[0]:.2f}, {peak[1]:.1f} %" if peak else "none inside the range")
                  + f" | paper text {qm:.2f} % {where}")
            if xm is not None:
                axes[0][j].plot([xm], [qm], "*", ms=14, color=COLOURS[row],
                                label=f"paper text: {row} QI max")
            else:
                axes[0][j].axhline(qm, color=COLOURS[row], ls=":", lw=1,
                                   label=f"paper text: {row} QI max (at ~level 0)")
        band = TEXT[sweep]["band"]
        if band:
            for i in (0, 1):
                axes[i][j].axvspan(*band, color="green", alpha=0.08,
                                   label="paper text: Q >= 92 %, M <= 4 %" if i == 0 else None)
            axes[0][j].axhline(92, color="green", lw=0.8, ls="--")
            axes[1][j].axhline(4, color="green", lw=0.8, ls="--")
        if TEXT[sweep]["low_MI"]:
            axes[1][j].axhline(7, color="k", lw=0.8, ls=":")
            axes[1][j].text(lo if TEXT[sweep]["low_MI"] == "low" else hi, 7.3,
                            "paper: M >= 7 %", ha="left" if TEXT[sweep]["low_MI"] == "low" else "right",
                            fontsize=8)
        if sweep == "CA":
            axes[0][j].axhline(93, color="k", lw=0.8, ls=":")
            axes[0][j].text(lo, 93.3, "paper: Q <= 93 % at small CA", fontsize=8)
        axes[2][j].set_xlabel(label)
        others = {"NP": "AV 2.5 rad/s, CA 60 deg", "AV": "NP 1.5 kPa, CA 60 deg",
                  "CA": "NP 1.5 kPa, AV 2.5 rad/s"}[sweep]
        axes[0][j].set_title(f"{sweep} sweep ({others})", fontsize=10)
    axes[0][0].set_ylabel("qualified index QI (%)")
    axes[1][0].set_ylabel("miss index MI (%)")
    axes[2][0].set_ylabel("multiple index (%)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(png, dpi=120)
    print("wrote", png)
    validation(sim, t3, args.validation_png or os.path.join(os.path.dirname(png), "sweeps_validation.png"))


def validation(sim, t3, png):
    """Every Table 3 run whose point was simulated: simulated against paper."""
    def coded(r):
        out = []
        for f in FACTORS:
            key, _, centre, lo, hi = FACTORS[f]
            out.append(int(round((float(r[key]) - centre) / (hi - centre))))
        return tuple(out)
    by_point = {}
    for r in sim:
        by_point.setdefault(coded(r), {})[r["row"]] = r
    corners = [r for r in sim if r["sweep"] == "CCD"]
    if corners:
        print("CCD corners (validation): run  NP AV CA  row  sim QI  MI  mult  n | Table 3 QI  MI")
        for k, run in enumerate(t3[:8]):
            for row in ("OC", "IC"):
                r = by_point.get(run["coded"], {}).get(row)
                if r is None:
                    continue
                print(f"  {k + 1:2d}  {run['coded']}  {row}  {float(r['QI']):6.1f} {float(r['MI']):5.1f} "
                      f"{float(r['multiple']):5.1f} {int(float(r['spacings'])):4d} | "
                      f"{run[row][0]:6.2f} {run[row][1]:5.2f}")
    pairs = {(row, i): [] for row in ("OC", "IC") for i in (0, 1)}
    for run in t3:
        for row in ("OC", "IC"):
            r = by_point.get(run["coded"], {}).get(row)
            if r is None:
                continue
            for i, idx in enumerate(("QI", "MI")):
                pairs[(row, i)].append((run[row][i], float(r[idx]), run["coded"]))
    if not any(pairs.values()):
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for i, idx in enumerate(("QI", "MI")):
        ax = axes[i]
        vals = [v for row in ("OC", "IC") for a, b, _ in pairs[(row, i)] for v in (a, b)]
        lim = (min(vals) - 2, max(vals) + 2)  # every point in view, the outliers too
        for row in ("OC", "IC"):
            pr = pairs[(row, i)]
            if not pr:
                continue
            corner = [p for p in pr if all(p[2])]
            other = [p for p in pr if not all(p[2])]
            mad = sum(abs(a - b) for a, b, _ in pr) / len(pr)
            ax.plot([a for a, _, _ in other], [b for _, b, _ in other], "o", color=COLOURS[row],
                    mfc="none", label=f"{row}: axial and centre (calibration region)")
            ax.plot([a for a, _, _ in corner], [b for _, b, _ in corner], "o", color=COLOURS[row],
                    label=f"{row}: CCD corners (validation only)")
            print(f"parity {idx} {row}: {len(pr)} Table 3 runs, mean |sim - paper| {mad:.1f} points")
        ax.plot(lim, lim, "k-", lw=0.8)
        ax.set_xlim(*lim)
        ax.set_ylim(*lim)
        ax.set_xlabel(f"paper 001 Table 3 {idx} (%)")
        ax.set_ylabel(f"simulated {idx} (%)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print("wrote", png)


if __name__ == "__main__":
    main()
