#!/usr/bin/python3
"""Stress suite for the stability guards (issue 10).

Sweeps, on small box scenes (1 rank each, nice 10):
  dt      time step 0.05 .. 1.5 x the Rayleigh step (force: true above 0.5),
          elastic spheres (restitution 1, no friction) dropped into a box:
          the total energy is conserved by the equations, so its drift is
          the integrator's error;
  E       Young's modulus 1 MPa .. 10 GPa at 0.2 x T_R, same elastic drop;
  impact  one layer thrown at the floor at 1 .. 20 m/s (seed material);
  dense   lattice insertions overlapping 5 .. 20 % of the radius, with and
          without soft_start;
  long    a settled bed run for --long-steps steps (default 1e6): energy
          drift and creep of the bed;
  wall    a plate pushed down into a settled bed at 0.05 .. 2 m/s.
For each case: verdict (stable: exit 0 and no warning; warned: exit 0 with
guard warnings; stopped: exit 4 with the guard's message; failed: other),
the largest overlap / radius seen by the guards, the largest speed, and the
energy error where it is defined. Results: CSV + markdown (report.py).

  /usr/bin/python3 scaling/stability/run_stability.py build/seeddem [--out DIR] [--quick]
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

RHO, E_SEED, NU_SEED = 1080.0, 5.0e6, 0.25
E_AL, NU_AL, RHO_AL = 7.17e10, 0.33, 2810.0
R = 0.0018


def scene(name, *, duration, E=E_SEED, factor=0.2, restitution=0.42, friction=0.48,
          count=200, spacing=0.004, max_overlap=None, velocity=None, zmax=0.04,
          soft_start=None, guards=None, walls_extra="", snapshot=None, force=False,
          zmin=0.001, wall_e=None):
    lines = [
        "scene: {name: %s, thermo_interval: %g}" % (name, duration / 200),
        "simulation:",
        "  duration: %r" % duration,
        "  timestep: {rayleigh_factor: %r%s}" % (factor, ", force: true" if force or factor > 0.5 else ""),
        "  domain: {min: [-0.03, -0.03, -0.005], max: [0.03, 0.03, 0.08]}",
        "  seed: 7",
        "materials:",
        "  - {name: seed, density: %r, youngs_modulus: %r, poisson: %r}" % (RHO, E, NU_SEED),
        "  - {name: aluminium, density: %r, youngs_modulus: %r, poisson: %r}" % (RHO_AL, wall_e or E_AL, NU_AL),
        "interactions:",
        "  - {materials: [seed, seed], friction: %r, restitution: %r}" % (friction, restitution),
        "  - {materials: [seed, aluminium], friction: %r, restitution: %r}" % (friction, restitution),
        "walls:",
        "  - {name: box, type: box, material: aluminium, min: [-0.025, -0.025, 0], max: [0.025, 0.025, 0.075]}",
    ]
    if walls_extra:
        lines.append(walls_extra)
    ins = "  - {material: seed, count: %d, radius: %r, method: lattice, spacing: %r" % (count, R, spacing)
    if max_overlap is not None:
        ins += ", max_overlap: %r" % max_overlap
    if velocity is not None:
        ins += ", velocity: [0, 0, %r]" % velocity
    ins += ", region: {min: [-0.0245, -0.0245, %r], max: [0.0245, 0.0245, %r]}}" % (zmin, zmax)
    lines += ["insertion:", ins]
    lines.append("output: {snapshot_interval: %r, vtk: {enabled: false}, checkpoint: {interval: 0}}"
                 % (snapshot if snapshot else duration / 20))
    if soft_start:
        lines.append("soft_start: " + soft_start)
    if guards:
        lines.append("guards: " + guards)
    return "\n".join(lines) + "\n"


def e_star(e1, n1, e2, n2):
    return 1.0 / ((1 - n1 * n1) / e1 + (1 - n2 * n2) / e2)


def energies(results, E, wall_E=E_AL):
    """Total energy (kinetic incl. rotation + gravity above z = 0 + Hertz
    elastic, pairs and the box's 5 faces) at every snapshot."""
    out = []
    es_pp = e_star(E, NU_SEED, E, NU_SEED)
    es_pw = e_star(E, NU_SEED, wall_E, NU_AL)
    with h5py.File(results, "r") as h:
        for name in sorted(h["snapshots"]):
            g = h["snapshots"][name]
            x, v, w, r = g["position"][:], g["velocity"][:], g["angular_velocity"][:], g["radius"][:]
            m = RHO * 4.0 / 3.0 * math.pi * r ** 3
            ke = 0.5 * (m * (v * v).sum(1)).sum() + 0.5 * (0.4 * m * r * r * (w * w).sum(1)).sum()
            pe = (m * 9.81 * x[:, 2]).sum()
            d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
            rs = r[:, None] + r[None, :]
            ov = np.triu(rs - d, 1)
            ov[ov < 0] = 0
            rstar = (r[:, None] * r[None, :]) / rs
            el = (8.0 / 15.0 * es_pp * np.sqrt(rstar) * ov ** 2.5).sum()
            for k, lim, sgn in ((2, 0.0, 1), (0, -0.025, 1), (0, 0.025, -1), (1, -0.025, 1), (1, 0.025, -1)):
                dw = r - sgn * (x[:, k] - lim)
                dw[dw < 0] = 0
                el += (8.0 / 15.0 * es_pw * np.sqrt(r) * dw ** 2.5).sum()
            out.append((g.attrs["time"], ke, pe, el))
    return np.array(out)


def run_case(exe, out, group, label, yaml_text, energy=None, extra=()):
    d = os.path.join(out, group + "_" + label)
    shutil.rmtree(d, ignore_errors=True)  # a stopped run writes no summary.json: no stale one
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "scene.yaml")
    with open(path, "w") as f:
        f.write(yaml_text)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_ess_singleton_isolated="1")
    t0 = time.time()
    p = subprocess.run(["nice", "-n", "10", exe, "run", path, "--out", d, *extra],
                       capture_output=True, text=True, env=env)
    wall = time.time() - t0
    err = p.stderr
    warned = "seeddem: warning:" in err
    row = {"group": group, "case": label, "exit": p.returncode, "wall_s": round(wall, 2)}
    if p.returncode == 0:
        row["verdict"] = "warned" if warned else "stable"
    elif p.returncode == 4:
        row["verdict"] = "stopped"
    else:
        row["verdict"] = "failed"
    msg = [l for l in err.splitlines() if "unstable run stopped" in l or "fatal" in l]
    row["stop_reason"] = ""
    if msg:
        s = msg[0]
        for key in ("non-finite", "largest overlap", "largest speed", "fatal"):
            if key in s:
                row["stop_reason"] = key + " @ " + s.split("stopped at ")[-1].split(":")[0] if "stopped at" in s else key
                break
    # A stopped run's largest value is the one in the guard's message.
    import re
    stop_line = msg[0] if msg else ""
    m_ov = re.search(r"largest overlap ([0-9.e+-]+) %", stop_line)
    m_v = re.search(r"largest speed ([0-9.e+-]+) m/s", stop_line)
    sj = os.path.join(d, "summary.json")
    row["max_overlap_ratio"] = row["max_speed_m_s"] = row["energy_error"] = ""
    row["steps"] = ""
    if os.path.exists(sj):
        j = json.load(open(sj))
        row["max_overlap_ratio"] = "%.4g" % j["guards"]["max_overlap_ratio"]
        row["max_speed_m_s"] = "%.4g" % j["guards"]["max_speed_m_s"]
        row["steps"] = j["cost"]["steps"]
        row["lost"] = int(j["metrics"]["lost_particles"])
    else:
        # stopped: the guard's message has the numbers; the thermo series too
        try:
            with h5py.File(os.path.join(d, "results.h5"), "r") as h:
                row["max_overlap_ratio"] = "%.4g" % h["timeseries/thermo/max_overlap_ratio"][:].max()
        except Exception:
            pass
        if m_ov:
            row["max_overlap_ratio"] = "%.4g" % (float(m_ov.group(1)) / 100)
        if m_v:
            row["max_speed_m_s"] = "%.4g" % float(m_v.group(1))
    if energy and os.path.exists(os.path.join(d, "results.h5")):
        try:
            e = energies(os.path.join(d, "results.h5"), **energy)
            tot = e[:, 1] + e[:, 2] + e[:, 3]
            row["energy_error"] = "%.3g" % (np.abs(tot - tot[0]).max() / abs(tot[0]))
        except Exception as ex:  # noqa
            row["energy_error"] = "n/a"
    print("%-7s %-22s exit %3d  %-8s overlap %-8s speed %-8s energy %-8s %s (%.1f s)" % (
        group, label, p.returncode, row["verdict"], row["max_overlap_ratio"], row["max_speed_m_s"],
        row["energy_error"], row["stop_reason"], wall), flush=True)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("seeddem")
    ap.add_argument("--out", default="out/stability")
    ap.add_argument("--quick", action="store_true", help="a few seconds per case (tests)")
    ap.add_argument("--long-steps", type=float, default=1e6)
    ap.add_argument("--only", default="", help="comma list of groups")
    a = ap.parse_args()
    exe = os.path.abspath(a.seeddem)
    os.makedirs(a.out, exist_ok=True)
    groups = a.only.split(",") if a.only else ["dt", "E", "impact", "dense", "long", "wall"]
    rows = []
    elastic = dict(restitution=1.0, friction=0.0)
    if "dt" in groups:
        for f in ([0.2, 1.5] if a.quick else [0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.5]):
            rows.append(run_case(exe, a.out, "dt", "factor_%g" % f,
                                 scene("dt", duration=0.1, factor=f, **elastic),
                                 energy=dict(E=E_SEED)))
    if "E" in groups:
        for E in ([1e6, 1e8] if a.quick else [1e6, 1e7, 1e8, 1e9, 1e10]):
            rows.append(run_case(exe, a.out, "E", "E_%.0e" % E,
                                 scene("E", duration=0.05, E=E, zmax=0.012, **elastic),
                                 energy=dict(E=E)))
    if "impact" in groups:
        for v in ([5] if a.quick else [1, 2, 5, 10, 20]):
            for E in ([E_SEED] if a.quick else [E_SEED, 1e8]):
                # A contact at 20 m/s lasts ~6 steps: check every step, or the
                # default interval of 10 can miss the whole impact.
                rows.append(run_case(exe, a.out, "impact", "v_%g_E_%.0e" % (v, E),
                                     scene("impact", duration=0.004 + 0.01 / v, E=E, count=100,
                                           zmax=0.006, velocity=-v, snapshot=1e-3,
                                           guards="{interval: 1}")))
    if "dense" in groups:
        for ov in ([0.2] if a.quick else [0.05, 0.1, 0.2]):
            sp = (2.0 - ov) * R
            for soft in (True, False):
                rows.append(run_case(exe, a.out, "dense", "overlap_%g_%s" % (ov, "soft" if soft else "plain"),
                                     scene("dense", duration=0.1, count=400, spacing=sp, max_overlap=ov,
                                           zmin=0.0001,
                                           soft_start="{speed_limit: 0.1, overlap_end: 0.01}" if soft else None)))
    if "long" in groups:
        # dt = 0.2 T_R = 2.86e-5 s: steps x dt of simulated time.
        steps = 2e4 if a.quick else a.long_steps
        dur = steps * 0.2 * 1.4296e-4
        rows.append(run_case(exe, a.out, "long", "steps_%g" % steps,
                             scene("long", duration=dur, count=200, snapshot=dur / 50)))
        rows[-1]["energy_error"] = long_drift(os.path.join(a.out, "long_steps_%g" % steps))
    if "wall" in groups:
        for v in ([0.2] if a.quick else [0.05, 0.2, 1.0, 2.0]):
            # a plate 30 mm up, moving down from t = 0.15 s (the bed has settled)
            plate = ("  - {name: plate, type: rectangle, material: aluminium, center: [0, 0, 0.03], "
                     "u: [1, 0, 0], w: [0, 1, 0], length_u: 0.049, length_w: 0.049, "
                     "motion: {linear: {velocity: [0, 0, %r], start: 0.15}}}" % (-v))
            dur = 0.15 + 0.025 / v
            rows.append(run_case(exe, a.out, "wall", "v_%g" % v,
                                 scene("wall", duration=dur, count=200, walls_extra=plate, zmax=0.02)))
    csv_path = os.path.join(a.out, "stability.csv")
    if a.only and os.path.exists(csv_path):  # keep the other groups' rows
        old_rows = [r for r in csv.DictReader(open(csv_path)) if r["group"] not in groups]
        rows = old_rows + rows
    keys = ["group", "case", "verdict", "exit", "stop_reason", "max_overlap_ratio", "max_speed_m_s",
            "energy_error", "steps", "lost", "wall_s"]
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    subprocess.run([sys.executable, os.path.join(HERE, "report.py"), os.path.join(a.out, "stability.csv")])
    return 0 if all(r["verdict"] != "failed" for r in rows) else 1


def long_drift(d):
    """Settled bed: relative change of KE + PE + elastic over the second half
    (no energy enters after settling, so it may only fall; growth is drift)."""
    try:
        e = energies(os.path.join(d, "results.h5"), E=E_SEED)
    except Exception:
        return "n/a"
    tot = e[:, 1] + e[:, 2] + e[:, 3]
    half = len(tot) // 2
    return "%.3g" % ((tot[half:].max() - tot[half]) / abs(tot[half]))


if __name__ == "__main__":
    sys.exit(main())
