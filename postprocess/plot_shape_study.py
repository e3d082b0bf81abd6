#!/usr/bin/python3
"""Pareto plot of the shape study: cost per simulated second per 1000 bodies
against |relative difference to the true ellipsoid| of the packing fraction
(vibrated bed) and the angle of repose (heap), one marker per variant.

    /usr/bin/python3 postprocess/plot_shape_study.py out/shape_study [--png FILE]

Reads OUT/shape_study.csv and OUT/shape_study_noise.json written by
scaling/shapes/run_shape_study.py. The ellipsoid (reference, error 0) is
drawn at the noise floor with a hollow marker; the grey band is the pooled
seed-to-seed noise floor; error bars are the seed spread of the variant.
"""
import argparse
import csv
import json
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

MARK = {"sphere": "o", "ms3": "v", "ms5": "^", "ms9": "s", "ms15": "D", "ms21": "P",
        "ellipsoid": "*"}
LABEL = {"sphere": "sphere r_eq", "ms3": "multi-sphere k=3", "ms5": "k=5", "ms9": "k=9",
         "ms15": "k=15", "ms21": "k=21", "ellipsoid": "ellipsoid (reference)"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--png", default=None)
    a = ap.parse_args()
    out = Path(a.out)
    rows = list(csv.DictReader(open(out / "shape_study.csv")))
    noise = json.loads((out / "shape_study_noise.json").read_text())
    panels = [("bed", "packing_fraction", "packing fraction (vibrated bed, settled)"),
              ("heap", "angle_of_repose_deg", "angle of repose (heap)")]
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, (scene, obs, title) in zip(axs, panels):
        nf = noise.get(f"{scene}_{obs}")
        ys = [nf or 0.1]
        for r in rows:
            c = r.get(f"{scene}_cost_per_sim_s_per_1000")
            e = r.get(f"{scene}_{obs}_rel_diff_pct")
            if not c or not e:
                continue
            c, e = float(c), abs(float(e))
            if r["variant"] != "ellipsoid":
                ys.append(max(e, 1e-3))
            spread = float(r.get(f"{scene}_{obs}_rel_spread_pct") or 0)
            v = r["variant"]
            if v == "ellipsoid":
                ax.plot(c, nf if nf else 0.1, MARK[v], ms=13, mfc="none", mec="k", label=LABEL[v])
                continue
            ax.annotate(v, (c, max(e, 1e-3)), xytext=(5, 4), textcoords="offset points", fontsize=7)
            ax.errorbar(c, max(e, 1e-3), yerr=[[min(spread / 2, max(e, 1e-3) * 0.999)], [spread / 2]],
                        fmt=MARK[v], ms=8, capsize=3, label=LABEL[v])
        if nf:
            ax.axhspan(1e-3, nf, color="0.85", zorder=0, label=f"noise floor {nf:.2f} %")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(bottom=0.5 * min(ys), top=2.0 * max(ys))
        ax.set_xlabel("cost: wall s per simulated s per 1000 bodies (1 rank)")
        ax.set_ylabel("|difference to ellipsoid| %")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("SeedDEM shape study: rice 2.85 x 1.55 x 1.35 mm, cost vs error (2 seeds per variant)",
                 fontsize=10)
    fig.tight_layout()
    png = Path(a.png) if a.png else out / "shape_study_pareto.png"
    fig.savefig(png, dpi=130)
    print(png)


if __name__ == "__main__":
    main()
