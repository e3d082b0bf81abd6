#!/usr/bin/python3
"""Accuracy study of the tray scene (issue 9 item 5, "run time against error").

Runs a reduced tray (inputs/tray_small.yaml made smaller and shorter with
--set overrides, see scaling/accuracy/README.md) at a reference setting and
with one accuracy knob changed at a time (seed Young's modulus, time-step
factor, neighbour skin, simulated duration, simulated region), one run at a
time on 1 rank, then collects summary.json / tray_signals.csv into

    OUT/accuracy_runs.csv     one row per run (cost and observables)
    OUT/accuracy_study.csv    one row per setting (seed means, relative
                              differences to the reference, noise floor)
    OUT/accuracy_noise.json   pooled seed-to-seed noise floor per observable
    OUT/accuracy_study.md     the markdown table

Usage (from the repository root):

    /usr/bin/python3 scaling/accuracy/run_accuracy_study.py --exe build/seeddem --out out/accuracy
    /usr/bin/python3 scaling/accuracy/run_accuracy_study.py --collect-only --out out/accuracy

Runs whose summary.json exists are not repeated (delete the run folder or
pass --force). --only NAME... runs a subset (in the order given).
"""
import argparse
import csv
import json
import math
import os
import resource
import subprocess
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BASE_INPUT = ROOT / "inputs/tray_small.yaml"
R_SEED = 1.81344e-3  # m: the volume-equivalent sphere of the rice seed (seeddem check)

# The reduced scene: a 50 x 30 mm tray (1/14 of the paper's 700 x 420 mm) with
# four 10 mm sensors, 0.2 s settling + 1.5 s vibration, statistics after a
# 0.4 s warm-up; output reduced to what the study reads (no VTK, no periodic
# checkpoints).
SETTLE, WARMUP = 0.2, 0.4
BASE = {
    "tray.length": 0.05, "tray.width": 0.03,
    "tray.sensors.side": 0.01, "tray.sensors.inset_x": 0.01, "tray.sensors.inset_y": 0.008,
    "tray.settle_time": SETTLE, "tray.pipeline.warmup": WARMUP,
    "simulation.duration": 1.7,
    "output.vtk.enabled": "false", "output.checkpoint.interval": 0, "output.snapshot_interval": 0.1,
}
# The reference: the paper's seed stiffness and the smallest time step asked for.
REF = {"materials.0.youngs_modulus": 3.75e8, "simulation.timestep.rayleigh_factor": 0.05,
       "simulation.skin": 0.0009}

# name -> (knob, value label, overrides on top of BASE + REF). Listed in run order
# (the ones the defaults depend on first).
SETTINGS = {
    "ref": ("reference", "375 MPa, 0.05, skin 0.5 R, 50x30 mm, 1.7 s", {}),
    "default": ("tray_small default", "5 MPa, 0.2", {"materials.0.youngs_modulus": 5e6,
                                                      "simulation.timestep.rayleigh_factor": 0.2}),
    "E100": ("E", "100 MPa", {"materials.0.youngs_modulus": 1e8}),
    "E30": ("E", "30 MPa", {"materials.0.youngs_modulus": 3e7}),
    "E10": ("E", "10 MPa", {"materials.0.youngs_modulus": 1e7}),
    "E5": ("E", "5 MPa", {"materials.0.youngs_modulus": 5e6}),
    "f0.1": ("dt factor", "0.1", {"simulation.timestep.rayleigh_factor": 0.1}),
    "f0.2": ("dt factor", "0.2", {"simulation.timestep.rayleigh_factor": 0.2}),
    "f0.3": ("dt factor", "0.3", {"simulation.timestep.rayleigh_factor": 0.3}),
    "f0.4": ("dt factor", "0.4", {"simulation.timestep.rayleigh_factor": 0.4}),
    "skin0.25": ("skin", "0.25 R", {"simulation.skin": 0.00045}),
    "skin1.0": ("skin", "1.0 R", {"simulation.skin": 0.0018}),
    "dur1.2": ("duration", "1.2 s (1.0 s vibration)", {"simulation.duration": 1.2}),
    "tray70": ("region", "70x42 mm", {"tray.length": 0.07, "tray.width": 0.042,
                                      "tray.sensors.inset_x": 0.014, "tray.sensors.inset_y": 0.0112}),
    # Candidate defaults: a softened seed at the tray_small time-step factor.
    "E10f0.2": ("E at dt factor 0.2", "10 MPa", {"materials.0.youngs_modulus": 1e7,
                                                 "simulation.timestep.rayleigh_factor": 0.2}),
    "E30f0.2": ("E at dt factor 0.2", "30 MPa", {"materials.0.youngs_modulus": 3e7,
                                                 "simulation.timestep.rayleigh_factor": 0.2}),
    "E100f0.2": ("E at dt factor 0.2", "100 MPa", {"materials.0.youngs_modulus": 1e8,
                                                   "simulation.timestep.rayleigh_factor": 0.2}),
}
# Settings repeated with other simulation.seed values: the noise floor.
# The cheap knob settings and the candidate defaults get three seeds too, so
# that their differences are seed means as well.
REPEATED = {"ref": [1, 2, 3, 4, 5], "default": [1, 2, 3, 4, 5, 6, 7, 8],
            "E5": [1, 2, 3], "E10": [1, 2, 3], "E30": [1, 2, 3], "E100": [1, 2, 3],
            "f0.2": [1, 2, 3], "f0.4": [1, 2, 3],
            "E10f0.2": [1, 2, 3], "E30f0.2": [1, 2, 3], "E100f0.2": [1, 2, 3]}
FIRST_SEED = 1

# Observables: name -> (label, unit)
OBS = {
    "kappa_1": ("kappa_1 mean", "g/cm2"), "kappa_2": ("kappa_2 mean", "g/cm2"),
    "kappa_3": ("kappa_3 mean", "g/cm2"), "kappa_4": ("kappa_4 mean", "g/cm2"),
    "kappa_m": ("kappa_m mean", "g/cm2"),
    "E_delta_mean": ("E_delta mean (Table 1, DEM)", "%"),
    "E_delta_max": ("E_delta max (Table 1, DEM)", "%"),
    "layer_mm": ("settled layer thickness (2 x mean centre height)", "mm"),
    "ke_per_particle_uJ": ("mean kinetic energy per seed (window)", "uJ"),
}


def overrides(name, seed, run_dir):
    o = dict(BASE)
    o.update(REF)
    o.update(SETTINGS[name][2])
    o["simulation.seed"] = seed
    o["tray.output_dir"] = str(run_dir)
    return o


def run_dir_of(out, name, seed):
    return out / "runs" / f"{name}_s{seed}"


def nice_level(args):
    if args.nice_file and Path(args.nice_file).exists():
        return args.nice_after
    return args.nice


def run_one(exe, name, seed, run_dir, args, log):
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    cmd = [str(exe), "run", str(BASE_INPUT), "--out", str(run_dir), "--quiet"]
    for k, v in overrides(name, seed, run_dir).items():
        cmd += ["--set", f"{k}={v}"]
    load = os.getloadavg()[0]
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    with open(run_dir.parent / (run_dir.name + ".log"), "w") as f:
        # An absolute nice level (not `nice -n`, which adds to this script's own).
        level = nice_level(args)
        rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT,
                             preexec_fn=lambda: os.setpriority(os.PRIO_PROCESS, 0, level))
    dt = time.monotonic() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    if run_dir.exists():
        (run_dir / "run_meta.json").write_text(json.dumps(
            {"command": cmd, "rc": rc, "elapsed_s": dt, "cpu_s": cpu,
             "cpu_utilisation": cpu / dt if dt > 0 else float("nan"),
             "nice": level, "loadavg_1min_at_start": load}, indent=1))
    log(f"  rc={rc}  {dt:.1f} s  cpu {cpu / dt:.2f}  (load {load:.2f})")
    return rc


def read_signals(run_dir):
    with open(run_dir / "tray_signals.csv") as f:
        rd = csv.reader(f)
        head = next(rd)
        cols = {h: [] for h in head}
        for row in rd:
            for h, v in zip(head, row):
                cols[h].append(float(v) if v not in ("", "nan") else math.nan)
    return {h: np.array(v) for h, v in cols.items()}


def observe(name, seed, run_dir):
    s = json.loads((run_dir / "summary.json").read_text())
    c, m = s["cost"], s["metrics"]
    meta = json.loads((run_dir / "run_meta.json").read_text()) if (run_dir / "run_meta.json").exists() else {}
    sig = read_signals(run_dir)
    # Table 1's window: from the vibration start + warm-up to the end.
    w = sig["time_s"] >= SETTLE + WARMUP - 1e-9
    r = {"setting": name, "knob": SETTINGS[name][0], "value": SETTINGS[name][1], "seed": seed,
         "loadavg_1min_at_start": meta.get("loadavg_1min_at_start", math.nan),
         "cpu_utilisation": meta.get("cpu_utilisation", math.nan),
         "cpu_s": meta.get("cpu_s", math.nan), "nice": meta.get("nice", math.nan),
         "particles": c["particles"], "dt_s": c["dt_s"], "steps": c["steps"], "rebuilds": c["rebuilds"],
         "wall_time_s": c["wall_time_s"], "output_time_s": c.get("output_time_s", 0.0),
         "particle_steps_per_s": c["particle_steps_per_s"],
         "simulated_time_s": c["simulated_time_s"],
         "kappa0_g_cm2": m["kappa0_g_cm2"]}
    # Wall time per simulated second per 1000 seeds: compares the region and
    # duration settings, whose size differs, with the rest.
    r["cost_s_per_sim_s_per_1000"] = ((c["wall_time_s"] - r["output_time_s"]) / c["simulated_time_s"]
                                      / (c["particles"] / 1000.0))
    for i in range(1, 5):
        r[f"kappa_{i}"] = float(np.nanmean(sig[f"kappa_{i}"][w]))
    r["kappa_m"] = float(np.nanmean(sig["kappa_m"][w]))
    r["E_delta_mean"] = m["table1_dem_E_delta_mean_pct"]
    r["E_delta_max"] = m["table1_dem_E_delta_max_pct"]
    # Cross-check of the window: the mean of the recorded E_delta over it.
    r["E_delta_mean_check"] = float(np.nanmean(sig["E_delta_pct"][w]))
    r["layer_mm"] = 10.0 * m["kappa0_g_cm2"] / m["bulk_density_g_cm3"]
    # Kinetic energy per seed over the same window (thermo.csv, every 10 ms;
    # summary.json's mean starts at t = 0 and includes the pour).
    with open(run_dir / "thermo.csv") as f:
        th = [(float(q["time_s"]), float(q["kinetic_energy_J"])) for q in csv.DictReader(f)]
    ke = [e for t, e in th if t >= SETTLE + WARMUP - 1e-9]
    r["ke_per_particle_uJ"] = 1e6 * float(np.mean(ke)) / c["particles"]
    r["max_overlap_ratio"] = m["max_overlap_ratio"]
    r["energy_balance_error_relative"] = m.get("energy_balance_error_relative", math.nan)
    r["lost_particles"] = m["lost_particles"]
    return r


def fmt(v, d=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{d}g}"


def collect(out, names):
    runs = []
    for name in names:
        for seed in REPEATED.get(name, [FIRST_SEED]):
            d = run_dir_of(out, name, seed)
            if (d / "summary.json").exists():
                runs.append(observe(name, seed, d))
    timings, mismatch = {}, []
    for name in names:
        d = run_dir_of(out, name, FIRST_SEED)
        t = d.parent / (d.name + "_t1")
        if (t / "summary.json").exists():
            r = observe(name, FIRST_SEED, t)
            r["timing_repeat"] = 1
            timings.setdefault(name, []).append(r)
            base = next((q for q in runs if q["setting"] == name and q["seed"] == FIRST_SEED), None)
            if base and any(r[k] != base[k] for k in OBS):
                mismatch.append(name)
    if mismatch:
        print("WARNING: timing repeats do not reproduce seed {}'s observables: {}".format(
            FIRST_SEED, ", ".join(mismatch)))
    if not runs:
        return
    runs += [r for ts in timings.values() for r in ts]
    keys = list(runs[0].keys()) + ["timing_repeat"]
    with open(out / "accuracy_runs.csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=keys)
        wr.writeheader()
        wr.writerows(runs)

    by = {}
    for r in runs:
        if not r.get("timing_repeat"):
            by.setdefault(r["setting"], []).append(r)
    ref = by.get("ref")
    if not ref:
        return
    ref_mean = {k: float(np.mean([r[k] for r in ref])) for k in OBS}
    n_ref = len(ref)
    # Noise floor: pooled seed-to-seed standard deviation of one run, relative
    # to its setting's mean, over the repeated settings.
    noise = {}
    for k in OBS:
        var, dof = 0.0, 0
        for name, rs in by.items():
            if len(rs) < 2:
                continue
            v = np.array([r[k] for r in rs])
            var += float(np.sum((v / v.mean() - 1.0) ** 2))
            dof += len(v) - 1
        noise[k] = 100.0 * math.sqrt(var / dof) if dof else math.nan
    per_setting = {}
    for name, rs in by.items():
        if len(rs) > 1:
            per_setting[name] = {k: 100.0 * float(np.std([r[k] for r in rs], ddof=1) /
                                                   np.mean([r[k] for r in rs])) for k in OBS}
    noise_meta = {"definition": "pooled seed-to-seed standard deviation of one run, % of the setting's "
                                "mean, over the settings " + ", ".join(n for n in by if len(by[n]) > 1),
                  "degrees_of_freedom": sum(len(r) - 1 for r in by.values() if len(r) > 1),
                  "sigma_one_run_pct": noise, "per_setting_sigma_one_run_pct": per_setting}
    (out / "accuracy_noise.json").write_text(json.dumps(noise_meta, indent=1))

    def timing(name):
        # The cost of a setting: its fastest run (least disturbed by the other
        # jobs on the shared machine). The timing round (seed 1 again, every
        # setting back to back once the machine was quieter) counts if present;
        # the observables come from the seed runs only (serial runs are
        # deterministic, so a timing repeat reproduces them: checked below).
        ts = timings.get(name) or by[name]
        return min(ts, key=lambda r: r["wall_time_s"]), len(ts), bool(timings.get(name))

    ref_t = timing("ref")[0]
    agg = []
    for name in names:
        rs = by.get(name)
        if not rs:
            continue
        t, n_t, clean = timing(name)
        a = {"setting": name, "knob": SETTINGS[name][0], "value": SETTINGS[name][1], "runs": len(rs),
             "particles": rs[0]["particles"], "dt_s": rs[0]["dt_s"], "steps": rs[0]["steps"],
             "timed_runs": n_t, "timing_round": clean,
             "wall_time_s": t["wall_time_s"], "cpu_s": t["cpu_s"], "cpu_utilisation": t["cpu_utilisation"],
             "particle_steps_per_s": t["particle_steps_per_s"],
             "cost_s_per_sim_s_per_1000": t["cost_s_per_sim_s_per_1000"],
             "wall_time_all_min_max": "{:.0f}-{:.0f}".format(
                 min(r["wall_time_s"] for r in rs + timings.get(name, [])),
                 max(r["wall_time_s"] for r in rs + timings.get(name, []))),
             "max_overlap_ratio": float(np.mean([r["max_overlap_ratio"] for r in rs]))}
        a["cost_ratio_to_ref"] = a["wall_time_s"] / ref_t["wall_time_s"]
        a["cpu_ratio_to_ref"] = a["cpu_s"] / ref_t["cpu_s"]
        for k in OBS:
            v = np.array([r[k] for r in rs])
            a[k] = float(v.mean())
            a[f"{k}_rel_diff_pct"] = 100.0 * (v.mean() / ref_mean[k] - 1.0)
            # Standard deviation of that difference from seed noise alone: the
            # setting's n-run mean against the reference's n_ref-run mean.
            same = name == "ref"
            a[f"{k}_floor_pct"] = (math.nan if same else
                                   noise[k] * math.sqrt(1.0 / len(rs) + 1.0 / n_ref))
        # The four sensors in one number: root mean square of their differences.
        a["kappa_i_rms_rel_diff_pct"] = math.sqrt(np.mean([a[f"kappa_{i}_rel_diff_pct"] ** 2
                                                           for i in range(1, 5)]))
        a["kappa_i_floor_pct"] = (math.nan if name == "ref" else
                                  math.sqrt(np.mean([noise[f"kappa_{i}"] ** 2 for i in range(1, 5)]))
                                  * math.sqrt(1.0 / len(rs) + 1.0 / n_ref))
        agg.append(a)
    keys = list(agg[0].keys())
    for a in agg:
        for k in a:
            if k not in keys:
                keys.append(k)
    with open(out / "accuracy_study.csv", "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=keys)
        wr.writeheader()
        wr.writerows(agg)
    write_markdown(out, agg, ref_mean, noise, n_ref)


def diff_cell(a, k):
    d = a[f"{k}_rel_diff_pct"]
    fl = a[f"{k}_floor_pct"]
    if a["setting"] == "ref":
        return "0 (ref)"
    mark = "" if not math.isfinite(fl) or abs(d) > 2.0 * fl else " n.r."
    return f"{d:+.1f}{mark}"


def write_markdown(out, agg, ref_mean, noise, n_ref):
    L = ["Differences in % of the reference's mean over its seeds; `n.r.` = not resolved: "
         "|difference| < 2 x the noise floor of that difference (seed noise alone; see below). Cost: the fastest "
         "run of the setting (wall s, its CPU s and particle-steps/s from the same run); `*` = no run of the "
         "timing round, timed while other jobs shared the cores.",
         "",
         "| knob | value | runs | particles | dt us | steps | wall s | x ref | CPU s | x ref | Mp-steps/s | "
         "s / sim. s / 1000 seeds | kappa_1 | kappa_2 | kappa_3 | kappa_4 | kappa_i rms | kappa_m | "
         "E_delta mean | E_delta max | layer | KE/seed | max overlap / r |",
         "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for a in agg:
        rms = a["kappa_i_rms_rel_diff_pct"]
        rms_s = "0 (ref)" if a["setting"] == "ref" else (
            f"{rms:.1f}" + ("" if rms > 2.0 * a["kappa_i_floor_pct"] else " n.r."))
        L.append("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
            a["knob"], a["value"], a["runs"], fmt(a["particles"], 5), fmt(1e6 * a["dt_s"], 3), fmt(a["steps"], 7),
            f'{a["wall_time_s"]:.1f}' + ("" if a["timing_round"] else " *"),
            fmt(a["cost_ratio_to_ref"], 3), f'{a["cpu_s"]:.1f}', fmt(a["cpu_ratio_to_ref"], 3),
            fmt(a["particle_steps_per_s"] / 1e6, 3),
            fmt(a["cost_s_per_sim_s_per_1000"], 3),
            diff_cell(a, "kappa_1"), diff_cell(a, "kappa_2"), diff_cell(a, "kappa_3"), diff_cell(a, "kappa_4"),
            rms_s, diff_cell(a, "kappa_m"), diff_cell(a, "E_delta_mean"), diff_cell(a, "E_delta_max"),
            diff_cell(a, "layer_mm"), diff_cell(a, "ke_per_particle_uJ"), fmt(a["max_overlap_ratio"], 2)))
    L += ["", "Reference values (mean over {} seeds): ".format(n_ref) +
          ", ".join(f"{OBS[k][0]} {ref_mean[k]:.4g} {OBS[k][1]}" for k in OBS), "",
          "Noise floor: seed-to-seed standard deviation of ONE run, % of the mean (pooled over the "
          "repeated settings): " + ", ".join(f"{k} {v:.2f} %" for k, v in noise.items()) +
          ". The floor of a single-seed setting's difference is this x sqrt(1 + 1/{}).".format(n_ref), ""]
    (out / "accuracy_study.md").write_text("\n".join(L))
    print("\n".join(L))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exe", default=str(ROOT / "build/seeddem"))
    ap.add_argument("--out", default=str(ROOT / "out/accuracy"))
    ap.add_argument("--only", nargs="+", choices=list(SETTINGS), help="run only these settings, in this order")
    ap.add_argument("--seeds-only", nargs="+", type=int, help="with --only: only these seeds")
    ap.add_argument("--nice", type=int, default=19, help="nice level of the runs")
    ap.add_argument("--nice-file", default=None, help="once this file exists, use --nice-after instead")
    ap.add_argument("--nice-after", type=int, default=5)
    ap.add_argument("--timing-round", action="store_true",
                    help="run seed {} of the settings once more (runs/<name>_s{}_t1), for the cost only".format(
                        FIRST_SEED, FIRST_SEED))
    ap.add_argument("--collect-only", action="store_true")
    ap.add_argument("--force", action="store_true", help="rerun runs that have a summary.json")
    args = ap.parse_args()
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    logf = open(out / "run_log.txt", "a")

    def log(msg):
        print(msg, flush=True)
        logf.write(msg + "\n")
        logf.flush()

    if not args.collect_only:
        exe = Path(args.exe).resolve()
        for name in (args.only or list(SETTINGS)):
            for seed in ([FIRST_SEED] if args.timing_round else REPEATED.get(name, [FIRST_SEED])):
                if args.seeds_only and seed not in args.seeds_only:
                    continue
                d = run_dir_of(out, name, seed)
                if args.timing_round:
                    d = d.parent / (d.name + "_t1")
                if (d / "summary.json").exists() and not args.force:
                    continue
                log(f"{time.strftime('%H:%M:%S')} {name} seed {seed}")
                rc = run_one(exe, name, seed, d, args, log)
                if rc != 0:
                    log(f"  FAILED (rc {rc}), see {d}.log")
    collect(out, list(SETTINGS))


if __name__ == "__main__":
    main()
