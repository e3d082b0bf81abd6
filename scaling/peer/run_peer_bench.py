#!/usr/bin/python3
"""Side-by-side benchmark SeedDEM vs LIGGGHTS on the vibrated bed (issue 9 item 1).

For every cell (N, E) of the matrix and every rank count, both codes run the
same scene in turn (SeedDEM, then LIGGGHTS, then the next repeat), from the
same lattice (written by seeddem_peer_bench --write-peer-inputs), with the same
settling and stiffness ramp, and are timed over the same window of whole
vibration cycles started at the same settled state. Printed:

  * particle-steps/s of each code (median of the repeats, with the range),
  * the ratio SeedDEM/LIGGGHTS: the median of the per-repeat ratios of the
    runs paired in time (the machine is shared: pairs cancel slow drifts),
  * strong-scaling efficiency T1 / (2 T2) of each code (from the medians),
  * physics observables of both codes (settled mean centre height, mean KE per
    particle over the last 10 % of the window, mean bottom-wall force) and
    whether they agree within BOUNDS. A cell whose physics disagrees is
    reported loudly and gets no speed ratio.

Windows (shared/peers/README.md; the first cycle runs 1.4-1.7x faster than
later ones, so cells are compared only at equal windows): N = 5000: 3 cycles
at 375 MPa, 20 at 5 MPa; N = 40000: 1 cycle at 375 MPa, 3 at 5 MPa.

  scaling/peer/install-peers.sh                       # Debian liggghts
  /usr/bin/python3 scaling/peer/run_peer_bench.py --build BUILD --quick
  /usr/bin/python3 scaling/peer/run_peer_bench.py --build BUILD            # full matrix

--quick: the four 5k cells (E = 5, 375 MPa on 1 and 2 ranks), 2 repeats, and
the 40k cell at 5 MPa, 1 repeat (about 30 min on 2 idle cores); the full
matrix adds 40k at 375 MPa, 3 repeats everywhere (about 1.5 h). Every run
records the load average before it and its CPU utilisation: on a shared
machine, runs below ~0.9 were slowed by other work.
"""
import argparse
import csv
import json
import math
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DECK = HERE / "vibrated_bed.liggghts"

# Timed windows in whole vibration cycles, per (N, E).
CYCLES = {(5000, 5e6): 20, (5000, 375e6): 3, (40000, 5e6): 3, (40000, 375e6): 1}

# Agreement bounds between the codes (relative difference of the medians
# over all runs of a cell). Why these widths:
#  - settled height: a deterministic-looking quantity; the two codes settle
#    the same lattice, so beds differ only by packing noise (< 1 % between
#    repeats of one code): 3 %.
#  - bottom force averaged over whole cycles: the bed weight minus what the
#    side walls carry by friction, +- the momentum change over the window:
#    10 %.
#  - KE per particle over the last 10 % of the window: a fraction of a cycle
#    of a chaotic, partly airborne bed; repeats of one code spread by ~20 %:
#    35 %.
BOUNDS = {"settled_mean_z_m": 0.03, "mean_bottom_fz_N": 0.10, "mean_ke_per_particle_J": 0.35}
OBS_LABEL = {"settled_mean_z_m": "settled mean z [mm]", "mean_ke_per_particle_J":
             "KE/particle [uJ]", "mean_bottom_fz_N": "bottom Fz [N]"}
OBS_SCALE = {"settled_mean_z_m": 1e3, "mean_ke_per_particle_J": 1e6, "mean_bottom_fz_N": 1.0}


def loadavg():
    return os.getloadavg()[0]


def children_cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def mpirun(np_):
    # --bind-to core, never --oversubscribe: oversubscribed Open MPI yields
    # in its progress loop and halves the speed of both codes.
    return ["mpirun", "-np", str(np_), "--bind-to", "core"]


def run_seeddem(exe, cell_dir, run_dir, n, E, cycles, np_, extra=()):
    out = run_dir / "seeddem.json"
    cmd = mpirun(np_) + [str(exe), "--n", str(n), "--E", repr(E), "--cycles", str(cycles),
                         "--json", str(out)] + list(extra)
    with open(run_dir / "seeddem.log", "w") as log:
        subprocess.run(cmd, check=True, stdout=log, stderr=subprocess.STDOUT, cwd=cell_dir)
    r = json.loads(out.read_text())
    return {"particle_steps_per_s": r["particle_steps_per_s"], "wall_s": r["window_wall_s"],
            "steps": r["window_steps"], "particles": r["particles"],
            "settled_mean_z_m": r["settled_mean_z_m"],
            "mean_ke_per_particle_J": r["mean_ke_per_particle_J"],
            "mean_bottom_fz_N": r["mean_bottom_fz_N"], "rebuilds": r["rebuilds"],
            "mpi_share": r["mpi_share"]}


def liggghts_vars(p, cell_dir):
    ramp = list(p["ramp"]) + [None] * (3 - len(p["ramp"]))
    v = {"datafile": cell_dir / "lattice.data", "meshfile": cell_dir / "bottom.stl",
         "xlo": -0.5 * p["lx"], "xhi": 0.5 * p["lx"], "ylo": -0.5 * p["ly"],
         "yhi": 0.5 * p["ly"], "zlid": p["lid"], "skin": p["skin"],
         "E0": p["settle"]["youngs_modulus"], "dt0": p["settle"]["dt"],
         "n0": p["settle"]["steps"], "Ewin": p["window"]["youngs_modulus"],
         "dtwin": p["window"]["dt"], "nwin": p["window"]["steps"], "amp": p["amplitude"],
         "period": 1.0 / p["frequency"], "ke_every": p["ke_every"],
         "ke_repeat": p["ke_samples"]}
    for k, s in enumerate(ramp, start=1):
        v[f"E{k}"] = s["youngs_modulus"] if s else p["window"]["youngs_modulus"]
        v[f"dt{k}"] = s["dt"] if s else p["window"]["dt"]
        v[f"n{k}"] = s["steps"] if s else 0
    args = []
    for k, val in v.items():
        args += ["-var", k, repr(val) if isinstance(val, float) else str(val)]
    return args


LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def run_liggghts(p, cell_dir, run_dir, np_):
    screen = run_dir / "liggghts.screen"
    # The Debian build segfaults with -screen none when a mesh is loaded.
    cmd = mpirun(np_) + ["liggghts", "-echo", "none", "-in", str(DECK),
                         "-log", str(run_dir / "log.liggghts")] + liggghts_vars(p, cell_dir)
    with open(screen, "w") as out:
        subprocess.run(cmd, check=True, stdout=out, stderr=subprocess.STDOUT, cwd=run_dir)
    text = screen.read_text()
    loops = LOOP_RE.findall(text)
    if not loops:
        raise RuntimeError(f"no 'Loop time' in {screen}")
    t, procs, steps, atoms = loops[-1]
    t, steps, atoms = float(t), int(steps), int(atoms)
    if steps != p["window"]["steps"]:
        raise RuntimeError(f"{screen}: last run had {steps} steps, expected the window")

    def tag(name):
        m = re.findall(rf"^{name} (\S+)", text, re.M)
        if not m:
            raise RuntimeError(f"{screen}: no {name}")
        return float(m[-1])

    builds = re.findall(r"Neighbor list builds = (\d+)", text)
    return {"particle_steps_per_s": atoms * steps / t, "wall_s": t, "steps": steps,
            "particles": atoms, "settled_mean_z_m": tag("PEER_SETTLED_Z"),
            "mean_ke_per_particle_J": tag("PEER_KE"), "mean_bottom_fz_N": tag("PEER_FZ"),
            "rebuilds": int(builds[-1]) if builds else -1, "mpi_share": float("nan")}


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def span(xs):
    return f"{min(xs):.2e}-{max(xs):.2e}" if xs else "no runs"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("SEEDDEM_BUILD", "build"),
                    help="SeedDEM build folder (holds scaling/seeddem_peer_bench)")
    ap.add_argument("--out", default="peer-bench-out", help="work and result folder")
    ap.add_argument("--quick", action="store_true",
                    help="5k cells (2 repeats) + 40k at 5 MPa (1 repeat)")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--cells", default=None,
                    help="comma list of N:E, e.g. 5000:375e6,40000:5e6 (default: the matrix)")
    ap.add_argument("--from-csv", default=None,
                    help="only print the summary of earlier runs' peer_runs.csv (comma list)")
    ap.add_argument("--variant", action="append", default=[], metavar="LABEL=BUILD[:ARGS]",
                    help="a further SeedDEM variant run in turn with the others (e.g. "
                         "v3=build-v3 or ovl=build:--overlap-halo); repeatable")
    a = ap.parse_args()
    if a.from_csv:
        return summarise_csv([Path(p).resolve() for p in a.from_csv.split(",")])

    exe = Path(a.build).resolve() / "scaling" / "seeddem_peer_bench"
    if not exe.exists():
        sys.exit(f"run_peer_bench: {exe} not found (build with -DSEEDDEM_BUILD_BENCHMARKS=ON)")
    # SeedDEM variants: (code name, executable, extra arguments), all run in
    # turn with LIGGGHTS so that each gets its own paired ratio.
    variants = [("seeddem", exe, [])]
    for v in a.variant:
        label, _, rest = v.partition("=")
        bdir, _, extra = rest.partition(":")
        vexe = Path(bdir).resolve() / "scaling" / "seeddem_peer_bench"
        if not label or not vexe.exists():
            sys.exit(f"run_peer_bench: bad --variant {v!r} ({vexe} not found?)")
        variants.append((f"seeddem-{label}", vexe, extra.split()))
    if not shutil.which("liggghts"):
        sys.exit("run_peer_bench: liggghts not on PATH: run scaling/peer/install-peers.sh")
    if os.geteuid() == 0:
        os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")

    if a.cells:
        cells = []
        for c in a.cells.split(","):
            n, e = c.split(":")
            cells.append((int(n), float(e)))
    elif a.quick:
        cells = [(5000, 5e6), (5000, 375e6), (40000, 5e6)]
    else:
        cells = [(5000, 5e6), (5000, 375e6), (40000, 5e6), (40000, 375e6)]
    repeats = a.repeats or (2 if a.quick else 3)
    # --quick: one repeat of the 40k cells (each run takes minutes).
    repeats_of = {c: (1 if a.quick and not a.repeats and c[0] >= 40000 else repeats)
                  for c in cells}
    ranks = [int(r) for r in a.ranks.split(",")]
    ncores = os.cpu_count() or 1
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)

    print(f"peer benchmark: SeedDEM ({exe}) vs LIGGGHTS ({shutil.which('liggghts')})")
    print(f"cells {cells}, ranks {ranks}, repeats {repeats}, {ncores} cores, "
          f"load average at start {loadavg():.2f}")
    for r in ranks:
        if r > ncores:
            print(f"WARNING: {r} ranks on {ncores} cores is oversubscribed: timings invalid")

    rows = []
    raw_csv = out / "peer_runs.csv"
    fields = ["code", "n", "E_Pa", "ranks", "repeat", "cycles", "steps", "particles",
              "wall_s", "particle_steps_per_s", "settled_mean_z_m", "mean_ke_per_particle_J",
              "mean_bottom_fz_N", "rebuilds", "mpi_share", "load_before", "cpu_utilisation"]
    for n, E in cells:
        cycles = CYCLES.get((n, E), 3)
        cell_dir = out / f"n{n}_E{E:.0e}"
        cell_dir.mkdir(exist_ok=True)
        subprocess.run([str(exe), "--n", str(n), "--E", repr(E), "--cycles", str(cycles),
                        "--write-peer-inputs", str(cell_dir)], check=True,
                       stdout=subprocess.DEVNULL)
        p = json.loads((cell_dir / "params.json").read_text())
        for rep in range(repeats_of[(n, E)]):
            for np_ in ranks:
                for code, vexe, extra in variants + [("liggghts", None, None)]:
                    run_dir = cell_dir / f"{code}_np{np_}_r{rep}"
                    run_dir.mkdir(exist_ok=True)
                    load = loadavg()
                    t, cpu0 = time.time(), children_cpu_s()
                    if vexe is not None:
                        r = run_seeddem(vexe, cell_dir, run_dir, n, E, cycles, np_, extra)
                    else:
                        r = run_liggghts(p, cell_dir, run_dir, np_)
                    # CPU time of the whole run (all ranks) over ranks x elapsed:
                    # below ~0.9 the run shared its cores with other work (MPI
                    # ranks spin while waiting, so 2-rank runs read high even
                    # when a partner was descheduled).
                    cpu_util = (children_cpu_s() - cpu0) / (np_ * (time.time() - t))
                    r.update(code=code, n=n, E_Pa=E, ranks=np_, repeat=rep, cycles=cycles,
                             load_before=load, cpu_utilisation=cpu_util)
                    rows.append(r)
                    print(f"  N={n:6d} E={E/1e6:5.0f} MPa np={np_} rep={rep} {code:12s} "
                          f"{r['particle_steps_per_s']:.3e} p-steps/s  window {r['wall_s']:.1f} s"
                          f"  z={r['settled_mean_z_m']*1e3:.2f} mm"
                          f"  KE={r['mean_ke_per_particle_J']:.3e} J"
                          f"  Fz={r['mean_bottom_fz_N']:.4f} N  (load {load:.2f}, cpu "
                          f"{cpu_util:.2f},"
                          f" {time.time()-t:.0f} s total)", flush=True)
                    with open(raw_csv, "w", newline="") as f:
                        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
                        w.writeheader()
                        w.writerows(rows)

    return summarise(rows, cells, ranks, out)


def summarise_csv(paths):
    rows = []
    for path in paths:
        with open(path) as f:
            rows += list(csv.DictReader(f))
    for r in rows:
        for k in ("n", "ranks", "repeat", "cycles", "steps", "particles", "rebuilds"):
            r[k] = int(r[k])
        for k in ("E_Pa", "wall_s", "particle_steps_per_s", "settled_mean_z_m",
                  "mean_ke_per_particle_J", "mean_bottom_fz_N", "mpi_share", "load_before",
                  "cpu_utilisation"):
            r[k] = float(r[k]) if r.get(k) not in (None, "") else float("nan")
    # Runs of several invocations (e.g. a cell re-run later) are pooled;
    # repeats are renumbered per (code, cell, ranks) so pairs stay in turn.
    seen = {}
    for r in rows:
        key = (r["code"], r["n"], r["E_Pa"], r["ranks"])
        r["repeat"] = seen.get(key, 0)
        seen[key] = r["repeat"] + 1
    cells = list(dict.fromkeys((r["n"], r["E_Pa"]) for r in rows))
    ranks = sorted({r["ranks"] for r in rows})
    return summarise(rows, cells, ranks, paths[-1].parent)


def summarise(rows, cells, ranks, out):
    raw_csv = out / "peer_runs.csv"
    # "seeddem" first, then the variants in the order they ran.
    codes = list(dict.fromkeys(r["code"] for r in rows if r["code"] != "liggghts"))

    def sel(code, n, E, np_=None):
        return [r for r in rows if r["code"] == code and r["n"] == n and r["E_Pa"] == E
                and (np_ is None or r["ranks"] == np_)]

    summary = []
    print()
    print(f"load average at end {loadavg():.2f}")
    print()
    print("| N | E [MPa] | ranks | cycles | SeedDEM variant | SeedDEM p-steps/s (min-max) | "
          "LIGGGHTS p-steps/s (min-max) | ratio SeedDEM/LIGGGHTS | CPU util. S / L | "
          "per CPU-s S / L |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    physics_ok = {}
    for n, E in cells:
        for code in codes:
            ok = True
            notes = []
            for key, bound in BOUNDS.items():
                s = med([r[key] for r in sel(code, n, E)])
                g = med([r[key] for r in sel("liggghts", n, E)])
                rel = abs(s - g) / max(abs(g), 1e-300)
                if not rel <= bound:
                    ok = False
                    notes.append(f"{key}: {code} {s:.4g} vs LIGGGHTS {g:.4g} "
                                 f"(|diff| {100*rel:.1f} % > {100*bound:.0f} %)")
            physics_ok[(n, E, code)] = (ok, notes)
            for np_ in ranks:
                S, L = sel(code, n, E, np_), sel("liggghts", n, E, np_)
                ps = [r["particle_steps_per_s"] for r in S]
                pl = [r["particle_steps_per_s"] for r in L]
                pairs = [a["particle_steps_per_s"] / b["particle_steps_per_s"]
                         for a in S for b in L if a["repeat"] == b["repeat"]]
                ratio = med(pairs) if ok else float("nan")
                summary.append({"n": n, "E_Pa": E, "ranks": np_, "variant": code,
                                "cycles": CYCLES.get((n, E), 3), "seeddem_psps": med(ps),
                                "liggghts_psps": med(pl), "ratio": ratio, "physics_ok": ok})
                rtxt = f"{ratio:.2f}" if ok else "NONE: physics disagrees"
                cu_s = med([r["cpu_utilisation"] for r in S])
                cu_l = med([r["cpu_utilisation"] for r in L])
                # On one rank, throughput per CPU-second estimates the idle-machine
                # figure on a shared machine; on 2 ranks spinning MPI waits burn CPU
                # too, so no such estimate is made.
                if np_ == 1 and S and L:
                    pc_s = med([r["particle_steps_per_s"] / r["cpu_utilisation"] for r in S])
                    pc_l = med([r["particle_steps_per_s"] / r["cpu_utilisation"] for r in L])
                    pc = f"{pc_s:.2e} / {pc_l:.2e}"
                    summary[-1].update(seeddem_per_cpu_s=pc_s, liggghts_per_cpu_s=pc_l)
                else:
                    pc = "-"
                summary[-1].update(cpu_util_seeddem=cu_s, cpu_util_liggghts=cu_l)
                print(f"| {n} | {E/1e6:.0f} | {np_} | {CYCLES.get((n, E), 3)} | {code} | "
                      f"{med(ps):.3e} ({span(ps)}) | {med(pl):.3e} ({span(pl)}) | {rtxt} | "
                      f"{cu_s:.2f} / {cu_l:.2f} | {pc} |")

    if 1 in ranks and 2 in ranks:
        print()
        print("Strong-scaling efficiency T1 / (2 T2) (medians):")
        print("| N | E [MPa] | " + " | ".join(codes) + " | LIGGGHTS |")
        print("|---|---|" + "---|" * (len(codes) + 1))
        for n, E in cells:
            eff = {}
            for code in codes + ["liggghts"]:
                p1 = med([r["particle_steps_per_s"] for r in sel(code, n, E, 1)])
                p2 = med([r["particle_steps_per_s"] for r in sel(code, n, E, 2)])
                eff[code] = p2 / (2 * p1)
            for s in summary:
                if s["n"] == n and s["E_Pa"] == E:
                    s["eff_seeddem"], s["eff_liggghts"] = eff[s["variant"]], eff["liggghts"]
            print(f"| {n} | {E/1e6:.0f} | " + " | ".join(f"{eff[c]:.2f}" for c in codes)
                  + f" | {eff['liggghts']:.2f} |")

    print()
    print("Physics (medians over all runs of a cell; bounds: " +
          ", ".join(f"{OBS_LABEL[k]} {100*b:.0f} %" for k, b in BOUNDS.items()) + "):")
    print("| N | E [MPa] | SeedDEM variant | " +
          " | ".join(f"{OBS_LABEL[k]} SeedDEM / LIGGGHTS" for k in BOUNDS) + " | agree |")
    print("|---|---|---|" + "---|" * len(BOUNDS) + "---|")
    for n, E in cells:
        for code in codes:
            cols = []
            for key in BOUNDS:
                s = med([r[key] for r in sel(code, n, E)]) * OBS_SCALE[key]
                g = med([r[key] for r in sel("liggghts", n, E)]) * OBS_SCALE[key]
                cols.append(f"{s:.4g} / {g:.4g}")
            ok, notes = physics_ok[(n, E, code)]
            print(f"| {n} | {E/1e6:.0f} | {code} | " + " | ".join(cols) +
                  f" | {'yes' if ok else 'NO'} |")
    for (n, E, code), (ok, notes) in physics_ok.items():
        if not ok:
            bar = "!" * 78
            print(f"\n{bar}\n!!! PHYSICS DISAGREES for N={n}, E={E/1e6:.0f} MPa ({code}): no "
                  f"speed ratio reported\n" + "\n".join(f"!!!   {x}" for x in notes) +
                  f"\n{bar}")

    with open(out / "peer_summary.csv", "w", newline="") as f:
        keys = ["n", "E_Pa", "ranks", "variant", "cycles", "seeddem_psps", "liggghts_psps",
                "ratio", "physics_ok", "eff_seeddem", "eff_liggghts", "cpu_util_seeddem",
                "cpu_util_liggghts", "seeddem_per_cpu_s", "liggghts_per_cpu_s"]
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(summary)
    print(f"\nCSV: {raw_csv} (every run), {out / 'peer_summary.csv'} (table)")
    return 0 if all(ok for ok, _ in physics_ok.values()) else 3


if __name__ == "__main__":
    sys.exit(main())
