#!/usr/bin/python3
"""Pareto plot of the tray accuracy study: run time against |relative
difference to the reference| of the tray scene's outputs, one series per
knob (seed Young's modulus, time-step factor, neighbour skin, duration,
region) and the tray_small default, one panel per output.

    /usr/bin/python3 postprocess/plot_accuracy_study.py out/accuracy [--png FILE] [--time cpu|wall]

Reads OUT/accuracy_study.csv and OUT/accuracy_noise.json written by
scaling/accuracy/run_accuracy_study.py. The reference (difference 0 by
definition) is drawn as a hollow star at the bottom of each panel; the grey
band is 2 x the noise floor of a single-seed setting's difference (seed
noise alone): points inside it are not resolved. Hollow markers are not
resolved, filled ones are.
"""
import argparse
import csv
import math
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

SERIES = {  # knob -> (marker, colour)
    "E": ("o", "tab:blue"),
    "dt factor": ("s", "tab:orange"),
    "skin": ("^", "tab:green"),
    "duration": ("D", "tab:red"),
    "region": ("P", "tab:purple"),
    "tray_small default": ("X", "k"),
    "E at dt factor 0.2": ("v", "tab:cyan"),
}
PANELS = [("kappa_i", "four sensors' mean SMA (rms over kappa_1..4)"),
          ("kappa_m", "kappa_m (mean over the window)"),
          ("E_delta_mean", "E_delta mean (Table 1, DEM)"),
          ("E_delta_max", "E_delta max (Table 1, DEM)"),
          ("layer_mm", "settled layer thickness"),
          ("ke_per_particle_uJ", "mean kinetic energy per seed")]


def num(r, k):
    v = r.get(k, "")
    return float(v) if v not in ("", None) else math.nan


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--png", default=None)
    ap.add_argument("--time", choices=["wall", "cpu"], default="cpu",
                    help="x axis: the run's wall seconds (summary.json) or its CPU seconds")
    a = ap.parse_args()
    out = Path(a.out)
    rows = list(csv.DictReader(open(out / "accuracy_study.csv")))
    xkey = "wall_time_s" if a.time == "wall" else "cpu_s"
    fig, axs = plt.subplots(2, 3, figsize=(15, 8.4))
    for ax, (obs, title) in zip(axs.flat, PANELS):
        dkey = "kappa_i_rms_rel_diff_pct" if obs == "kappa_i" else f"{obs}_rel_diff_pct"
        fkey = "kappa_i_floor_pct" if obs == "kappa_i" else f"{obs}_floor_pct"
        floors = [num(r, fkey) for r in rows if r["setting"] != "ref" and r["runs"] == "1"]
        floor = max([f for f in floors if math.isfinite(f)] or [0.01])
        errs = [abs(num(r, dkey)) for r in rows if r["setting"] != "ref"]
        ymin = 0.3 * min([e for e in errs if e > 0] + [floor])
        ymax = 3.0 * max(errs + [2 * floor])
        ax.axhspan(ymin * 1e-3, 2 * floor, color="0.87", zorder=0, label=f"2 x noise floor ({2 * floor:.2g} %)")
        ref = next(r for r in rows if r["setting"] == "ref")
        ax.plot(num(ref, xkey), ymin * 1.4, "*", ms=15, mfc="none", mec="k", label="reference (375 MPa, 0.05)")
        by = {}
        for r in rows:
            if r["setting"] != "ref":
                by.setdefault(r["knob"], []).append(r)
        for knob, rs in by.items():
            mk, col = SERIES.get(knob, ("x", "0.4"))
            xs = [num(r, xkey) for r in rs]
            ys = [max(abs(num(r, dkey)), ymin * 1.05) for r in rs]
            ax.plot(xs, ys, "-", color=col, lw=0.8, alpha=0.6)
            for r, x, y in zip(rs, xs, ys):
                resolved = abs(num(r, dkey)) > 2 * num(r, fkey)
                ax.plot(x, y, mk, color=col, ms=8, mfc=col if resolved else "none", mec=col)
                ax.annotate(r["value"].split(" (")[0], (x, y), xytext=(4, 3), textcoords="offset points",
                            fontsize=6.5, color=col)
            ax.plot([], [], mk, color=col, label=knob)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(ymin, ymax)
        ax.set_xlabel(("wall" if a.time == "wall" else "CPU") + " seconds of the run (1 rank)")
        ax.set_ylabel("|difference to reference| %")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    # One legend for all panels (the band's label is the first panel's floor).
    h, lab = axs.flat[0].get_legend_handles_labels()
    h, lab = h[1:], lab[1:]
    h.insert(0, plt.Rectangle((0, 0), 1, 1, color="0.87"))
    lab.insert(0, "2 x noise floor of a single-seed setting")
    fig.legend(h, lab, loc="lower center", ncol=len(h), fontsize=8)
    fig.suptitle("SeedDEM tray accuracy study (50 x 30 mm tray, 668 seeds, 1.7 s): run time vs error; "
                 "filled = resolved above the seed noise, hollow = not resolved", fontsize=10)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    png = Path(a.png) if a.png else out / "accuracy_pareto.png"
    fig.savefig(png, dpi=120)
    print(png)


if __name__ == "__main__":
    main()
