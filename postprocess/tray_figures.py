#!/usr/bin/python3
"""Paper 000's figures and Table 1 from tray runs (seeddem run, scene type tray).

    /usr/bin/python3 postprocess/tray_figures.py RUN_DIR [RUN_DIR ...] [--out DIR]

Reads each run folder's tray_meta.json, tray_signals.csv and tray_areas.csv
(written by the tray scene) and draws, as PNG into DIR (default
RUN_DIR/figures for one run, ./tray_figures for several):
  fig4_<run>.png   ground-truth SMA of the 10 x 6 areas and the fitted plane P
                   (eq. 3) at three moments (paper Fig. 4)
  fig5_<run>.png   kappa_1..4 of the four sensors against time (Fig. 5)
  fig6.png         kappa_m against time with kappa_0 and kappa_p (Fig. 6)
  fig7.png         delta against phi and sigma with the fitted L1, L2 (Fig. 7)
  fig10.png        kappa_m from noisy kappa_i, with and without the Kalman filter (Fig. 10)
  table1.png       Table 1 of the runs beside the paper's (also table1.txt)
  cycle_<run>.png  beyond the paper: the cycle-synchronous estimator's kappa_0
                   per vibration cycle beside the paper's kappa_m (only if the
                   run folder has results.h5 with /tray/cycle_estimate and h5py
                   is installed, or `seeddem analyze`'s analysis/analysis_cycles_0.csv)
Needs only numpy and matplotlib (Debian python3-numpy, python3-matplotlib).
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# Paper 000 Table 1 (%): DEM max (Ed, Ep, Es), DEM mean, KF max, KF mean, no-KF max, mean Ed.
PAPER_TABLE1 = {
    0.9: [6.75, 5.21, 5.01, 2.85, 2.16, 2.07, 11.6, 10.4, 10.2, 4.07, 3.49, 3.24, 12.8, 3.95],
    1.2: [3.82, 3.85, 3.62, 1.62, 1.46, 1.36, 7.85, 7.45, 7.02, 2.72, 2.75, 2.37, 8.53, 2.85],
    1.5: [3.29, 3.66, 3.37, 1.33, 1.69, 1.47, 8.85, 8.70, 8.52, 3.62, 3.44, 3.46, 11.1, 3.79],
}
TABLE_KEYS = [
    "dem_E_delta_max", "dem_E_phi_max", "dem_E_sigma_max",
    "dem_E_delta_mean", "dem_E_phi_mean", "dem_E_sigma_mean",
    "kf_E_delta_max", "kf_E_phi_max", "kf_E_sigma_max",
    "kf_E_delta_mean", "kf_E_phi_mean", "kf_E_sigma_mean",
    "nokf_E_delta_max", "nokf_E_delta_mean",
]


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in body if r], dtype=float)
    return {h: data[:, i] for i, h in enumerate(head)}


class Run:
    def __init__(self, d):
        self.dir = d
        self.name = os.path.basename(os.path.normpath(d))
        with open(os.path.join(d, "tray_meta.json")) as f:
            self.meta = json.load(f)
        self.sig = read_csv(os.path.join(d, "tray_signals.csv"))
        self.areas = read_csv(os.path.join(d, "tray_areas.csv"))
        self.k0 = self.meta["kappa0_g_cm2"]
        self.t0 = self.meta["record_from_s"] + self.meta["pipeline"]["warmup_s"]
        self.cycles = self.read_cycles(d)

    @staticmethod
    def read_cycles(d):
        """(t_end, kappa0 estimate) of the cycle estimator, or None."""
        h5 = os.path.join(d, "results.h5")
        if os.path.exists(h5):
            try:
                import h5py
                with h5py.File(h5, "r") as f:
                    g = f["tray/cycle_estimate"]
                    return g["time"][:], g["kappa0_estimate"][:]
            except (ImportError, KeyError, OSError):
                pass
        csv_path = os.path.join(d, "analysis", "analysis_cycles_0.csv")
        if os.path.exists(csv_path):
            c = read_csv(csv_path)
            return c["t_end_s"], c["kappa0_estimate"]
        return None

    def table_row(self):
        r = self.meta["results"]
        out = []
        for k in TABLE_KEYS:
            ch, rest = k.split("_", 1)
            name, stat = rest.rsplit("_", 1)
            out.append(r.get("table1_%s_%s_%s_pct" % (ch, name, stat), float("nan")))
        return out


def fig4(run, out):
    m = run.meta
    nx, ny = m["areas"]["nx"], m["areas"]["ny"]
    L, W = m["tray"]["length_m"], m["tray"]["width_m"]
    xc = (-0.5 * L + (np.arange(nx) + 0.5) * L / nx) * 1e3
    yc = (-0.5 * W + (np.arange(ny) + 0.5) * W / ny) * 1e3
    X, Y = np.meshgrid(xc, yc)
    t = run.areas["time_s"]
    picks = [i for i in np.linspace(np.searchsorted(t, run.t0), len(t) - 1, 3).astype(int)]
    fig = plt.figure(figsize=(15, 4.6))
    for n, i in enumerate(picks):
        z = np.array([run.areas["area_%d_g_cm2" % k][i] for k in range(nx * ny)]).reshape(ny, nx)
        A = np.c_[X.ravel(), Y.ravel(), np.ones(X.size)]
        coef, *_ = np.linalg.lstsq(A, z.ravel(), rcond=None)  # eq. (3)
        zf = (A @ coef).reshape(ny, nx)
        r2 = 1 - ((z - zf) ** 2).sum() / max(((z - z.mean()) ** 2).sum(), 1e-300)
        ax = fig.add_subplot(1, 3, n + 1, projection="3d")
        ax.scatter(X, Y, z, c="tab:red", s=12, label="areas")
        ax.plot_surface(X, Y, zf, alpha=0.35, color="tab:blue")
        ax.set_title("t = %.2f s: kappa_p = %.3f g/cm2, R2 = %.2f" % (t[i], coef[2], r2), fontsize=9)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("SMA (g/cm2)")
    fig.suptitle("%s: ground-truth SMA and fitted plane P (paper 000 Fig. 4), kappa_0 = %.3f g/cm2"
                 % (run.name, run.k0))
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig4_%s.png" % run.name), dpi=110)
    plt.close(fig)


def fig5(run, out):
    s = run.sig
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for q in range(1, 5):
        ax.plot(s["time_s"], s["kappa_%d" % q], lw=1, label="kappa_%d" % q)
    ax.axhline(run.k0, color="k", ls="--", lw=0.8, label="kappa_0")
    ax.axvline(run.t0, color="gray", ls=":", lw=0.8, label="statistics from")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("SMA (g/cm2)")
    ax.set_title("%s: SMA in the four monitoring areas (paper 000 Fig. 5)" % run.name)
    ax.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig5_%s.png" % run.name), dpi=110)
    plt.close(fig)


def fig6(runs, out):
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for r in runs:
        s = r.sig
        ln, = ax.plot(s["time_s"], s["kappa_m"], lw=1, label="kappa_m %s" % r.name)
        ax.axhline(r.k0, color=ln.get_color(), ls="--", lw=0.8)
        ok = np.isfinite(s["gt_kappa_p"])
        ax.plot(s["time_s"][ok], s["gt_kappa_p"][ok], ".", ms=1.5, color=ln.get_color(), alpha=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("SMA (g/cm2)")
    ax.set_title("Prediction kappa_m (eq. 7); dashed kappa_0, dots kappa_p (paper 000 Fig. 6)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig6.png"), dpi=110)
    plt.close(fig)


def fig7(runs, out):
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    for r in runs:
        s = r.sig
        sel = s["time_s"] >= r.t0
        delta = (r.k0 - s["kappa_m"][sel]) / r.k0  # eq. (10), normalised
        axs[0].plot(s["phi"][sel], delta, ".", ms=1, alpha=0.4, label=r.name)
        axs[1].plot(s["sigma0"][sel], delta, ".", ms=1, alpha=0.4, label=r.name)
        c = r.meta["corrections"]["dem"]
        for ax, key, v in ((axs[0], "L1_phi", s["phi"][sel]), (axs[1], "L2_sigma0", s["sigma0"][sel])):
            a, b = c[key]["slope"], c[key]["intercept"]
            if v.size and all(map(math.isfinite, (a, b))):
                xs = np.linspace(v.min(), v.max(), 2)
                ax.plot(xs, a * xs + b, "-", lw=1.5,
                        label="%s: delta = %.4g %s %+.4g" % (r.name, a, key[:2], b))
    axs[0].set_xlabel("phi (rad, x and y in m; eq. 8)")
    axs[1].set_xlabel("sigma (g/cm2, about kappa_0; eq. 9)")
    for ax in axs:
        ax.set_ylabel("delta = (kappa_0 - kappa_m) / kappa_0")
        ax.legend(fontsize=7)
    fig.suptitle("Error against phi and sigma with the fitted corrections L1, L2 (paper 000 Fig. 7)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig7.png"), dpi=110)
    plt.close(fig)


def fig10(runs, out):
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for r in runs:
        s = r.sig
        ax.plot(s["time_s"], s["kappa_m_noisy"], lw=0.4, alpha=0.5, label="noisy %s" % r.name)
        ln, = ax.plot(s["time_s"], s["kappa_m_kf"], lw=1.2, label="with KF %s" % r.name)
        ax.axhline(r.k0, color=ln.get_color(), ls="--", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("kappa_m (g/cm2)")
    ax.set_title("kappa_m from noisy kappa_i (%.1f %% noise) with the Kalman filter (Fig. 10)"
                 % (100 * runs[0].meta["pipeline"]["noise_ratio"]))
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig10.png"), dpi=110)
    plt.close(fig)


def fig_cycle(run, out):
    if run.cycles is None:
        return
    t, k = run.cycles
    s = run.sig
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(s["time_s"], s["kappa_m"], lw=1, label="kappa_m, paper (1 Hz Butterworth, eq. 7)")
    ax.step(t, k, where="pre", lw=1.5, label="cycle-synchronous estimate (mean over each cycle)")
    ax.axhline(run.k0, color="k", ls="--", lw=0.8, label="kappa_0")
    ax.axvline(run.t0, color="gray", ls=":", lw=0.8, label="statistics from")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("SMA (g/cm2)")
    ax.set_title("%s: beyond the paper, kappa_0 from whole vibration cycles" % run.name)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "cycle_%s.png" % run.name), dpi=110)
    plt.close(fig)


def table1(runs, out):
    head = ["", "DEM max Ed", "Ep", "Es", "DEM mean Ed", "Ep", "Es", "KF max Ed", "Ep", "Es",
            "KF mean Ed", "Ep", "Es", "noKF max Ed", "mean Ed"]
    rows = []
    for r in sorted(runs, key=lambda r: r.k0):
        rows.append(["%s (k0=%.3f)" % (r.name, r.k0)] + ["%.2f" % v for v in r.table_row()])
        near = min(PAPER_TABLE1, key=lambda k: abs(k - r.meta["kappa0_target_g_cm2"]))
        if abs(near - r.meta["kappa0_target_g_cm2"]) < 1e-6:
            rows.append(["paper k0=%.1f" % near] + ["%.2f" % v for v in PAPER_TABLE1[near]])
    with open(os.path.join(out, "table1.txt"), "w") as f:
        f.write("Table 1 (paper 000), error analysis of prediction results (%)\n")
        f.write("E_phi, E_sigma: corrections fitted on the run(s) of each row (paper's way);"
                " KF columns: the paper's experiment vs our 2.5 % synthetic noise.\n")
        for row in [head] + rows:
            f.write(" ".join("%-18s" % row[0] if i == 0 else "%11s" % c for i, c in enumerate(row)) + "\n")
    fig, ax = plt.subplots(figsize=(16, 0.6 + 0.35 * (len(rows) + 1)))
    ax.axis("off")
    tab = ax.table(cellText=rows, colLabels=head, loc="center", cellLoc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(8)
    # Columns as wide as their text: with equal widths the first column
    # (run names such as "tray_k0.9 (k0=0.900)") was cut (issue 25).
    tab.auto_set_column_width(col=list(range(len(head))))
    tab.scale(1, 1.3)
    ax.set_title("Table 1 (paper 000): error analysis of prediction results (%)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "table1.png"), dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("runs", nargs="+", help="tray run output folders")
    ap.add_argument("--out", help="figure folder")
    a = ap.parse_args()
    try:
        runs = [Run(d) for d in a.runs]
    except (OSError, KeyError, ValueError) as e:
        print("tray_figures.py: error: %s" % e, file=sys.stderr)
        return 2
    out = a.out or (os.path.join(a.runs[0], "figures") if len(runs) == 1 else "tray_figures")
    os.makedirs(out, exist_ok=True)
    for r in runs:
        fig4(r, out)
        fig5(r, out)
        fig_cycle(r, out)
    fig6(runs, out)
    fig7(runs, out)
    fig10(runs, out)
    table1(runs, out)
    print("figures in %s: %s" % (out, ", ".join(sorted(os.listdir(out)))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
