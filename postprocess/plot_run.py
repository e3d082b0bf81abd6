#!/usr/bin/python3
"""Draws every figure of one SeedDEM run from its results.h5 (PNG).

    /usr/bin/python3 postprocess/plot_run.py OUT_DIR_OR_RESULTS.h5 [--out FIG_DIR]
                                             [--snapshot STEP]

Writes into FIG_DIR (default: OUT_DIR/figures):
  timeseries.png   kinetic energy, contacts, mean height, max overlap, wall
                   forces (z) and wall positions against time
  regions.png      force (z) on every named wall region (if any)
  signals.png      every scene signal (if the scene recorded any)
  snapshot.png     the last (or STEP's) particle snapshot: side and top
                   views coloured by speed, and the speed histogram

Debian packages only: python3-h5py, python3-numpy, python3-matplotlib.
The layout read here is documented in docs/output.md.
"""
import argparse
import os
import re
import sys

import h5py
import matplotlib

matplotlib.use("Agg")  # batch jobs have no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def lines(attr):
    text = attr.decode() if isinstance(attr, bytes) else str(attr)
    return [s for s in text.split("\n") if s]


def plot_timeseries(f, out):
    t = f["timeseries/thermo"]
    time = t["time"][:]
    walls = lines(f.attrs.get("wall_names", b"")) or None
    panels = [("kinetic_energy", "kinetic energy (J)", True),
              ("contacts", "pair contacts", False),
              ("mean_height", "mean centre height (m)", False),
              ("max_overlap_ratio", "max overlap / radius", False)]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for ax, (name, label, log) in zip(axes.flat, panels):
        y = t[name][:]
        ax.plot(time, y, lw=1)
        ax.set_ylabel(label)
        if log and np.all(y > 0):
            ax.set_yscale("log")
    nw = t["wall_force"].shape[1] // 3 if "wall_force" in t else 0
    for w in range(nw):
        name = walls[w] if walls and w < len(walls) else "wall %d" % w
        axes[2, 0].plot(time, t["wall_force"][:, 3 * w + 2], lw=1, label=name)
        if "wall_position" in t:
            axes[2, 1].plot(time, t["wall_position"][:, 3 * w + 2] * 1e3, lw=1, label=name)
    axes[2, 0].set_ylabel("wall force z (N)")
    axes[2, 1].set_ylabel("wall position z (mm)")
    for ax in axes[2]:
        ax.set_xlabel("time (s)")
        if nw:
            ax.legend(fontsize=8)
    fig.suptitle("%s: time series" % f.attrs["scene_name"].decode()
                 if isinstance(f.attrs["scene_name"], bytes) else f.attrs["scene_name"])
    fig.tight_layout()
    path = os.path.join(out, "timeseries.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written = [path]
    if "region_force" in t:
        names = lines(f.attrs.get("region_names", b""))
        rf = t["region_force"][:]
        fig, ax = plt.subplots(figsize=(8, 4))
        for r in range(rf.shape[1] // 3):
            ax.plot(time, rf[:, 3 * r + 2], lw=1, label=names[r] if r < len(names) else "region %d" % r)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("region force z (N)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = os.path.join(out, "regions.png")
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


def signal_family(name):
    """Panel key: variants (_kf, _noisy) and sensor / area numbers share a panel."""
    key = re.sub(r"_(kf|noisy)(?=_|$)", "", name)
    return re.sub(r"_\d+(?=_|$)", "_i", key)


def plot_signals(f, out):
    # One panel per family of signals (kappa_1..4 with their _kf and _noisy
    # variants in one), two columns: the tray's 40 signals were 40 stacked
    # panels, a 1080 x 10560 px figure (issue 25). Sparse signals (the
    # ground truth is sampled every gt_stride rows, NaN between) are drawn
    # from their finite rows with markers, not as a line broken at every NaN.
    if "timeseries/signals" not in f:
        return []
    g = f["timeseries/signals"]
    names = [c for c in lines(g.attrs["columns"]) if c != "time"]
    if not names:
        return []
    families = {}
    for name in names:
        families.setdefault(signal_family(name), []).append(name)
    keys = list(families)
    ncols = 2 if len(keys) > 4 else 1
    nrows = (len(keys) + ncols - 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(7 * ncols, min(2.0 * nrows, 30)),
                             sharex=True, squeeze=False)
    t = g["time"][:]
    for k, key in enumerate(keys):
        ax = axes[k // ncols, k % ncols] if ncols > 1 else axes[k, 0]
        for name in families[key]:
            v = g[name][:]
            ok = np.isfinite(v)
            sparse = ok.sum() < 0.5 * len(v)
            ax.plot(t[ok], v[ok], lw=1, marker="." if sparse else None, ms=3, label=name)
        unit = g[families[key][0]].attrs.get("unit", b"")
        unit = unit.decode() if isinstance(unit, bytes) else str(unit)
        ax.set_ylabel(f"{key} ({unit})" if unit and unit != "-" else key, fontsize=8)
        if len(families[key]) > 1:
            ax.legend(fontsize=6, ncol=2)
    for k in range(len(keys), nrows * ncols):
        axes[k // ncols, k % ncols].axis("off")
    for ax in axes[-1, :]:
        ax.set_xlabel("time (s)")
    fig.tight_layout()
    path = os.path.join(out, "signals.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return [path]


def plot_snapshot(f, out, step=None):
    snaps = sorted(f["snapshots"])
    if not snaps:
        return []
    name = snaps[-1] if step is None else "step_%010d" % step
    if name not in f["snapshots"]:
        sys.exit("plot_run: no snapshot of step %s (have %s .. %s)" % (step, snaps[0], snaps[-1]))
    g = f["snapshots"][name]
    x = g["position"][:] * 1e3
    speed = np.linalg.norm(g["velocity"][:], axis=1)
    r = g["radius"][:] * 1e3
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), gridspec_kw={"width_ratios": [2, 2, 1]})
    for ax, (a, b, la, lb) in zip(axes[:2], [(0, 2, "x (mm)", "z (mm)"), (0, 1, "x (mm)", "y (mm)")]):
        order = np.argsort(x[:, 3 - a - b])  # draw the far particles first
        sc = ax.scatter(x[order, a], x[order, b], c=speed[order], s=(2 * r[order]) ** 2 * 2,
                        cmap="viridis", edgecolors="none")
        ax.set_xlabel(la)
        ax.set_ylabel(lb)
        ax.set_aspect("equal")
    fig.colorbar(sc, ax=axes[1], label="speed (m/s)")
    axes[2].hist(speed, bins=40)
    axes[2].set_xlabel("speed (m/s)")
    axes[2].set_ylabel("particles")
    fig.suptitle("snapshot %s: t = %.4f s, %d particles" % (name, g.attrs["time"], len(x)))
    fig.tight_layout()
    path = os.path.join(out, "snapshot.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return [path]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", help="a run's output folder or its results.h5")
    ap.add_argument("--out", help="folder for the PNG files (default: RUN/figures)")
    ap.add_argument("--snapshot", type=int, help="step of the snapshot to draw (default: last)")
    args = ap.parse_args()
    path = args.run if args.run.endswith(".h5") else os.path.join(args.run, "results.h5")
    if not os.path.exists(path):
        sys.exit("plot_run: %s does not exist" % path)
    out = args.out or os.path.join(os.path.dirname(os.path.abspath(path)), "figures")
    os.makedirs(out, exist_ok=True)
    with h5py.File(path, "r") as f:
        written = plot_timeseries(f, out) + plot_signals(f, out) + plot_snapshot(f, out, args.snapshot)
    for p in written:
        print(p)


if __name__ == "__main__":
    main()
