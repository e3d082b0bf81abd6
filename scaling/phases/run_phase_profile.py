#!/usr/bin/python3
"""Where the 2-rank time goes (issue 24 item 1): the vibrated bed of the
peer benchmark (scaling/peer) on 1 and 2 ranks, per phase of the step.

Per cell (N, E) the bed is settled once on one rank (seeddem_peer_bench
--save-settled: settling and the stiffness ramp); every timed run starts its
window from that state, so repeats and variants time the same window. Per
repeat the 1-rank and 2-rank runs of every variant follow each other
(interleaved), and every run records the load average before it and its
CPU utilisation (CPU time / (ranks x elapsed); below ~0.9 other work shared
the cores).

Per run (seeddem_peer_bench --json): the window's wall time; per phase of
Simulation::step() (engine/step_profile.hpp) the max and mean over ranks;
the MPI time by phase (PMPI, scaling/common/mpi_phase_timer.cpp); the pairs
with a ghost (computed on both ranks). The summary gives, per cell and
variant, T1 / (2 T2) per repeat (1-rank and 2-rank runs of the same
repeat), its median and range, and the phase table of the medians in
microseconds per step.

    /usr/bin/python3 scaling/phases/run_phase_profile.py --build build \\
        --out phase-out --cells 5000:5e6,5000:375e6,40000:5e6,40000:375e6 \\
        --variants slab rcb --repeats 3 [--pause PID ...]

--weak: N particles per rank instead of N in all (the peer box keeps its
depth and grows in area with N, so this is weak scaling at a fixed bed);
the 2-rank run of cell N is the bed of 2N, settled on its own.

--pause PID / --pause-pattern REGEX (pgrep -f, looked up before every run,
so processes a paused driver starts in between are caught too): SIGSTOP
these processes (e.g. one's own background study) during every timed run
and SIGCONT them after, so the runs see a quiet machine without ending the
background work.
"""
import argparse
import csv
import json
import os
import resource
import signal
import statistics
import subprocess
import time
from pathlib import Path

CYCLES = {(5000, 5e6): 20, (5000, 375e6): 3, (40000, 5e6): 3, (40000, 375e6): 1}
VARIANTS = {
    "slab": [],
    "rcb": ["--decomposition", "rcb"],
    "slab_overlap": ["--overlap-halo"],
    "rcb_overlap": ["--decomposition", "rcb", "--overlap-halo"],
}
PHASES = ["kick_drift", "vote", "rebuild", "forward", "pairs_interior", "pairs_ghost", "walls",
          "other_forces", "final_kick"]
MPI_PHASES = ["halo_forward", "halo_borders", "migrate", "allreduce"]


def children_cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def mpirun(np_):
    # --bind-to core, never --oversubscribe (it yields in the progress loop).
    return ["mpirun", "-np", str(np_), "--bind-to", "core"]


def signal_all(pids, sig):
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


def pids_of(pattern):
    if not pattern:
        return []
    r = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True)
    me = os.getpid()
    return [int(x) for x in r.stdout.split() if int(x) != me]


def run(cmd, log, pause, pattern=None):
    pause = list(pause) + pids_of(pattern)
    signal_all(pause, signal.SIGSTOP)
    try:
        time.sleep(0.5 if pause else 0)
        load = os.getloadavg()[0]
        t, cpu0 = time.time(), children_cpu_s()
        with open(log, "w") as f:
            subprocess.run(cmd, check=True, stdout=f, stderr=subprocess.STDOUT)
        return load, time.time() - t, children_cpu_s() - cpu0
    finally:
        signal_all(pause, signal.SIGCONT)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="phase-out")
    ap.add_argument("--cells", default="5000:5e6,5000:375e6,40000:5e6,40000:375e6")
    ap.add_argument("--variants", nargs="+", default=["slab"], choices=sorted(VARIANTS))
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pause", type=int, nargs="*", default=[])
    ap.add_argument("--pause-pattern", default=None)
    ap.add_argument("--weak", action="store_true", help="N per rank (weak scaling)")
    ap.add_argument("--from-csv", action="store_true", help="only summarise OUT/phase_runs.csv")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "phase_runs.csv"
    cells = [(int(c.split(":")[0]), float(c.split(":")[1])) for c in a.cells.split(",")]
    if a.from_csv:
        summarise(list(csv.DictReader(open(csv_path))), out)
        return
    exe = Path(a.build) / "scaling" / "seeddem_peer_bench"
    ranks = [int(r) for r in a.ranks.split(",")]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    os.environ.update(env)
    rows = list(csv.DictReader(open(csv_path))) if csv_path.exists() else []
    done = {(r["n"], r["E_Pa"], r["variant"], r["ranks"], r["repeat"]) for r in rows}
    for n, E in cells:
        cycles = CYCLES.get((n, E), 3)

        def settled(total):
            cell = out / f"n{total}_E{E:.0e}"
            cell.mkdir(exist_ok=True)
            state = cell / "settled.bin"
            base = [str(exe), "--n", str(total), "--E", repr(E), "--cycles", str(cycles)]
            if not state.exists():
                print(f"settling N={total} E={E:.3g} ...", flush=True)
                subprocess.run(base + ["--save-settled", str(state) + ".tmp"], check=True,
                               stdout=subprocess.DEVNULL)
                os.replace(str(state) + ".tmp", state)
            return cell, state, base
        for rep in range(a.repeats):
            for variant in a.variants:
                for np_ in ranks:
                    total = n * np_ if a.weak else n
                    key = (str(total), repr(E), variant, str(np_), str(rep))
                    if key in done:
                        continue
                    cell, state, base = settled(total)
                    js = cell / f"{variant}_np{np_}_r{rep}.json"
                    cmd = mpirun(np_) + base + ["--load-settled", str(state), "--json", str(js)]
                    cmd += VARIANTS[variant]
                    load, wall, cpu = run(cmd, js.with_suffix(".log"), a.pause, a.pause_pattern)
                    d = json.loads(js.read_text())
                    steps = d["window_steps"]
                    row = {"n": total, "n_per_rank_cell": n if a.weak else "",
                           "E_Pa": repr(E), "variant": variant, "ranks": np_,
                           "repeat": rep, "cycles": cycles, "steps": steps,
                           "window_s": d["window_wall_s"],
                           "us_per_step": 1e6 * d["window_wall_s"] / steps,
                           "particle_steps_per_s": d["particle_steps_per_s"],
                           "rebuilds": d["rebuilds"], "pairs": d["pairs_listed"],
                           "pairs_with_ghost": d["pairs_with_ghost"], "ghosts": d["ghosts"],
                           "imbalance_particles": d["imbalance_particles"],
                           "mpi_share": d["mpi_share"], "load_before": load,
                           "cpu_utilisation": cpu / (np_ * wall), "state_hash": d["state_hash"]}
                    for ph in PHASES:
                        row[f"{ph}_max_us"] = 1e6 * d["step_phases"][ph]["max_s"] / steps
                        row[f"{ph}_mean_us"] = 1e6 * d["step_phases"][ph]["mean_s"] / steps
                    for ph in MPI_PHASES:
                        row[f"mpi_{ph}_max_us"] = 1e6 * d["mpi_seconds"][ph]["max_s"] / steps
                    rows.append({k: str(v) for k, v in row.items()})
                    print(f"N={total:6d} E={E/1e6:4.0f} MPa {variant:12s} np={np_} rep={rep} "
                          f"{row['us_per_step']:8.1f} us/step  load {load:.2f} "
                          f"cpu {row['cpu_utilisation']:.2f}", flush=True)
                    with open(csv_path, "w", newline="") as f:
                        w = csv.DictWriter(f, fieldnames=list(rows[-1].keys()))
                        w.writeheader()
                        w.writerows(rows)
    summarise(rows, out)


def summarise(rows, out):
    lines = []
    groups = {}
    weak = any(r.get("n_per_rank_cell") for r in rows)
    for r in rows:
        n = int(r["n_per_rank_cell"]) if weak else int(r["n"])
        groups.setdefault((n, float(r["E_Pa"]), r["variant"]), []).append(r)
    eff_name = "T1/T2 (weak, N per rank)" if weak else "T1/(2 T2)"
    lines.append(f"| N | E [MPa] | variant | T1 us/step | T2 us/step | {eff_name} per repeat | "
                 "median (range) | cpu util. min | load max |")
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for (n, E, v), rs in sorted(groups.items()):
        by = {(int(r["ranks"]), int(r["repeat"])): r for r in rs}
        reps = sorted({int(r["repeat"]) for r in rs})
        eff = [float(by[(1, k)]["us_per_step"]) / ((1 if weak else 2) *
                                                     float(by[(2, k)]["us_per_step"]))
               for k in reps if (1, k) in by and (2, k) in by]
        t1 = [float(by[(1, k)]["us_per_step"]) for k in reps if (1, k) in by]
        t2 = [float(by[(2, k)]["us_per_step"]) for k in reps if (2, k) in by]
        if not eff:
            continue
        lines.append(
            f"| {n} | {E/1e6:.0f} | {v} | {statistics.median(t1):.1f} | "
            f"{statistics.median(t2):.1f} | {' '.join(f'{e:.3f}' for e in eff)} | "
            f"{statistics.median(eff):.3f} ({min(eff):.3f}-{max(eff):.3f}) | "
            f"{min(float(r['cpu_utilisation']) for r in rs):.2f} | "
            f"{max(float(r['load_before']) for r in rs):.2f} |")
    lines.append("")
    lines.append("Phases, median over repeats, us per step (2 ranks: the slower rank's, max):")
    lines.append("")
    head = "| N | E [MPa] | variant | ranks | " + " | ".join(PHASES) + \
        " | MPI forward | MPI allreduce | pairs with ghost |"
    lines.append(head)
    lines.append("|" + "---|" * (head.count("|") - 1))
    for (n, E, v), rs in sorted(groups.items()):
        for np_ in sorted({int(r["ranks"]) for r in rs}):
            sel = [r for r in rs if int(r["ranks"]) == np_]
            med = lambda k: statistics.median(float(r[k]) for r in sel)  # noqa: E731
            ghost = statistics.median(float(r["pairs_with_ghost"]) / max(1.0, float(r["pairs"]))
                                      for r in sel)
            lines.append(f"| {n} | {E/1e6:.0f} | {v} | {np_} | " +
                         " | ".join(f"{med(ph + '_max_us'):.1f}" for ph in PHASES) +
                         f" | {med('mpi_halo_forward_max_us'):.1f} | "
                         f"{med('mpi_allreduce_max_us'):.1f} | {100 * ghost:.1f} % |")
    text = "\n".join(lines) + "\n"
    (out / "phase_summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
