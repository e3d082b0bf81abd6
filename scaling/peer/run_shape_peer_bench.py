#!/usr/bin/python3
"""Peer benchmark for shaped seeds (issue 19 item 3): LIGGGHTS multisphere vs SeedDEM.

A vibrated bed of rice seeds (ellipsoid 2.85 x 1.55 x 1.35 mm) run, in turn
in this one script, as

  liggghts-clump     LIGGGHTS-PUBLIC 3.8 fix multisphere, 9-sphere clumps
                     (scaling/peer/vibrated_bed_multisphere.liggghts)
  seeddem-clump      SeedDEM shape {type: multisphere, spheres: 9}
                     (inputs/peer_clump_bed.yaml)
  seeddem-ellipsoid  SeedDEM shape {type: ellipsoid}, the same file with the
                     shape replaced by --set

for every N (--n), rank count (--ranks) and repeat (--repeats); every run
records the load average before it. Written into --out:

  shape_peer_runs.csv   one row per run (code, variant, n, ranks, repeat,
                        wall time of the whole process(es), of settling and
                        of the timed vibration window, simulated seconds,
                        observables, load average at start, ...)
  shape_peer_summary.md medians and ranges per (N, ranks, code), ratios per
                        simulated second (paired by repeat), observables of
                        the three codes side by side

Protocol (scaling/peer/README.md, "Shaped seeds"):
  * One SeedDEM preparation run per N (1 step) gives the time step (0.2 x the
    Rayleigh step of the clump's smallest sub-sphere), the body sites and
    orientations of the lattice insertion and the 9 sub-spheres SeedDEM uses
    (results.h5 /shapes); the LIGGGHTS deck gets exactly those (template
    file, one insertion per site with the SeedDEM quaternion). The ellipsoid
    preparation must give the same sites and orientations (checked).
  * All runs use that one dt (--ellipsoid-dt own: the ellipsoid its own
    0.2 x Rayleigh of its smallest semi-axis instead), the same skin, the
    same step counts: settle S steps (~0.25 s), then W steps (~0.25 s) of
    vibration z = A sin(2 pi f t), f = 11 Hz, A = 4 mm (--amplitude).
  * Observables sampled at the same steps in both codes: settled mean centre
    height (step S), mean bottom-wall z force over the window (every W/400
    steps), mean translational KE per body over the last 10 % of the window
    (11 samples, every W/100 steps, ending at the last step); also the
    rotational KE per body at those steps.
  * SeedDEM runs as three processes chained by restart (bitwise-continuing,
    docs/output.md): settle; window up to 90 %; the last 10 % with the KE
    snapshots. Window wall time = the sum of the two window processes'
    cost.wall_time_s (their step loops, including output); whole-process
    time = the sum of the three processes' elapsed times. LIGGGHTS: window =
    its "Loop time" of the window run; whole process = its elapsed time.

  bash scaling/peer/install-peers.sh
  /usr/bin/python3 scaling/peer/run_shape_peer_bench.py --exe /work/main/build/seeddem \\
      --n 2000,5000 --ranks 1,2 --repeats 3 --out shape-peer-out
  # validation only (minutes): --n 300 --ranks 1 --repeats 1 --settle 0.05 --window 0.03
  /usr/bin/python3 scaling/peer/run_shape_peer_bench.py --from-csv shape-peer-out/shape_peer_runs.csv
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

import h5py
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DECK = HERE / "vibrated_bed_multisphere.liggghts"
YAML = ROOT / "inputs" / "peer_clump_bed.yaml"

# Scene (inputs/peer_clump_bed.yaml header; the deck's header).
AXES = (0.00285, 0.00155, 0.00135)        # m, rice semi-axes along body x, y, z
RHO = 1400.0                              # kg/m^3
NSPHERES = 9                              # chain fill
V_BODY = 4.0 / 3.0 * math.pi * AXES[0] * AXES[1] * AXES[2]
M_BODY = RHO * V_BODY
I_BODY = tuple(M_BODY / 5.0 * v for v in (AXES[1] ** 2 + AXES[2] ** 2,
                                           AXES[0] ** 2 + AXES[2] ** 2,
                                           AXES[0] ** 2 + AXES[1] ** 2))
SOLID_FRACTION = 0.6                      # of the settled bed, for the box size
PITCH, JITTER, GAP = 0.006, 1e-4, 1e-4    # lattice; GAP: region off the walls
LID, DOMAIN_TOP, DOMAIN_BOTTOM, SIDE_BOTTOM, INSERT_TOP = 0.145, 0.150, -0.006, -0.005, 0.140
SKIN = 0.0007                             # m, both codes
FREQ = 11.0
SITE_EPS = 1e-8                           # m: half side of LIGGGHTS' per-site insertion box
KS_PER_WINDOW = 100                       # KE sample spacing = W / 100 (10 in the last 10 %)
KT_PER_KS = 4                             # force/thermo samples: 4 per KE spacing
ELLIPSOID_SHAPE = ("{type: ellipsoid, semi_axes: [%r, %r, %r], orientation: random}" % AXES)
CLUMP_SHAPE = ("{type: multisphere, semi_axes: [%r, %r, %r], spheres: %d, orientation: random}"
               % (AXES + (NSPHERES,)))
CODES = ("liggghts-clump", "seeddem-clump", "seeddem-ellipsoid")

# Agreement bounds of seeddem-clump against liggghts-clump (relative
# difference of the medians over all runs of an N), as the sphere peer:
# settled height 3 %, bottom force 10 %, translational KE 35 % (a fraction of
# a cycle of a chaotic, partly airborne bed). The ellipsoid is another shape
# (true surface vs the chain's round cross-sections): reported, not gated.
BOUNDS = {"settled_mean_z_m": 0.03, "mean_bottom_fz_N": 0.10, "mean_ke_trans_per_body_J": 0.35}
OBS = [("settled_mean_z_m", "settled mean z [mm]", 1e3),
       ("mean_bottom_fz_N", "bottom Fz [N]", 1.0),
       ("mean_ke_trans_per_body_J", "KE trans/body [uJ]", 1e6),
       ("mean_ke_rot_per_body_J", "KE rot/body [uJ]", 1e6)]

FIELDS = ["code", "variant", "n", "ranks", "repeat", "bodies", "dt_s", "settle_steps",
          "window_steps", "sim_s", "window_sim_s", "wall_total_s", "wall_settle_s",
          "wall_window_s", "wall_loops_s", "wall_setup_s", "wall_insert_step_s",
          "window_wall_per_sim_s", "loops_wall_per_sim_s", "total_wall_per_sim_s",
          "settled_mean_z_m", "mean_bottom_fz_N", "mean_ke_trans_per_body_J",
          "mean_ke_rot_per_body_J", "ke_samples", "fz_samples", "rebuilds_window",
          "output_s", "guard_s", "max_overlap_ratio", "lost_bodies", "load_before",
          "cpu_utilisation", "amplitude_m", "status"]


def loadavg():
    return os.getloadavg()[0]


def children_cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def mpirun(np_):
    # --bind-to core, never --oversubscribe (as run_peer_bench.py).
    return ["mpirun", "-np", str(np_), "--bind-to", "core"]


def find_exe(given):
    cands = [given] if given else [os.environ.get("SEEDDEM_EXE", ""),
                                   str(ROOT / "build" / "seeddem"),
                                   "/work/main/build/seeddem"]
    for c in cands:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return Path(c).resolve()
    sys.exit(f"run_shape_peer_bench: no SeedDEM executable among {cands} (pass --exe)")


# ---------------------------------------------------------------- the scene

def geometry(n, bed_depth):
    """Box for a bed bed_depth deep at SOLID_FRACTION, aspect 5:3."""
    area = n * V_BODY / (SOLID_FRACTION * bed_depth)
    lx = math.sqrt(area * 5.0 / 3.0)
    ly = 0.6 * lx
    return {"lx": lx, "ly": ly,
            "dlo": (-0.5 * lx - 1e-3, -0.5 * ly - 1e-3, DOMAIN_BOTTOM),
            "dhi": (0.5 * lx + 1e-3, 0.5 * ly + 1e-3, DOMAIN_TOP),
            "rlo": (-0.5 * lx + GAP, -0.5 * ly + GAP, GAP),
            "rhi": (0.5 * lx - GAP, 0.5 * ly - GAP, INSERT_TOP)}


def vec(v):
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def scene_sets(n, g, amp):
    """--set overrides of inputs/peer_clump_bed.yaml for N bodies."""
    s = {"insertion.0.count": str(n),
         "insertion.0.region.min": vec(g["rlo"]), "insertion.0.region.max": vec(g["rhi"]),
         "insertion.0.spacing": repr(PITCH), "insertion.0.jitter": repr(JITTER),
         "simulation.domain.min": vec(g["dlo"]), "simulation.domain.max": vec(g["dhi"]),
         "simulation.skin": repr(SKIN),
         "walls.0.min": vec((-0.5 * g["lx"], -0.5 * g["ly"], SIDE_BOTTOM)),
         "walls.0.max": vec((0.5 * g["lx"], 0.5 * g["ly"], LID)),
         "walls.1.length_u": repr(g["lx"]), "walls.1.length_w": repr(g["ly"]),
         "walls.1.motion.sine.amplitude": repr(amp),
         "walls.1.motion.sine.frequency": repr(FREQ)}
    return s


def set_args(d):
    out = []
    for k, v in d.items():
        out += ["--set", f"{k}={v}"]
    return out


def run_logged(cmd, log, cwd=None):
    with open(log, "a") as f:
        f.write("$ " + " ".join(str(c) for c in cmd) + "\n")
        f.flush()
        t = time.monotonic()
        r = subprocess.run([str(c) for c in cmd], stdout=f, stderr=subprocess.STDOUT, cwd=cwd)
        el = time.monotonic() - t
        f.write(f"# exit {r.returncode}, {el:.2f} s\n")
    return r.returncode, el


def prepare(exe, cell, n, g, amp, shape, log):
    """1-step SeedDEM run: dt, sites, orientations, sub-spheres."""
    out = cell / f"prep_{'ellipsoid' if shape == ELLIPSOID_SHAPE else 'clump'}"
    shutil.rmtree(out, ignore_errors=True)
    sets = scene_sets(n, g, amp)
    sets.update({"insertion.0.shape": shape, "simulation.duration": "1e-9",
                 "scene.thermo_interval": "1e-9", "scene.settled_at": "-1",
                 "scene.average_from": "0"})
    rc, _ = run_logged([exe, "run", YAML, "--out", out, "--quiet"] + set_args(sets), log)
    if rc != 0:
        sys.exit(f"run_shape_peer_bench: SeedDEM preparation failed (exit {rc}), see {log}")
    with h5py.File(out / "results.h5", "r") as f:
        dt = float(f.attrs["dt"])
        snaps = sorted(f["snapshots"].keys())
        s0 = f["snapshots"][snaps[0]]
        if int(s0.attrs["step"]) != 0:
            sys.exit("run_shape_peer_bench: preparation run has no step-0 snapshot")
        pos = s0["position"][...]
        quat = s0["orientation"][...]
        sh = f["shapes"]
        start = sh["sphere_start"][...]
        offs = sh["sphere_offset"][start[0]:start[1]]
        rads = sh["sphere_radius"][start[0]:start[1]]
        kinds = sh.attrs["kinds"]
    if len(pos) != n:
        sys.exit(f"run_shape_peer_bench: preparation inserted {len(pos)} bodies, expected {n}")
    return {"dt": dt, "pos": pos, "quat": quat, "offsets": offs, "radii": rads, "kinds": kinds}


def step_plan(dt, settle, window):
    """Step counts: W = 100 K_s, K_s = 4 K_t, S a multiple of K_s."""
    ks = KT_PER_KS * max(1, round(window / dt / (KS_PER_WINDOW * KT_PER_KS)))
    kt = ks // KT_PER_KS
    W = KS_PER_WINDOW * ks
    S = ks * max(1, round(settle / dt / ks))
    return {"dt": dt, "S": S, "W": W, "ks": ks, "kt": kt,
            "ke_repeat": KS_PER_WINDOW // 10 + 1, "fz_repeat": W // kt}


def write_liggghts_inputs(cell, g, prep):
    """Template, per-site insertions, their removal, the bottom STL."""
    with open(cell / "template.txt", "w") as f:
        for o, r in zip(prep["offsets"], prep["radii"]):
            f.write(f"{o[0]:.17g} {o[1]:.17g} {o[2]:.17g} {r:.17g}\n")
    e = SITE_EPS
    with open(cell / "sites.liggghts", "w") as f, open(cell / "unsites.liggghts", "w") as u:
        f.write("# GENERATED by run_shape_peer_bench.py: one insertion per SeedDEM site\n")
        for i, (p, q) in enumerate(zip(prep["pos"], prep["quat"])):
            f.write(f"region s{i} block {p[0]-e:.17g} {p[0]+e:.17g} {p[1]-e:.17g} {p[1]+e:.17g} "
                    f"{p[2]-e:.17g} {p[2]+e:.17g} units box volume_limit 1e-40\n")
            f.write(f"fix i{i} all insert/pack seed 15485867 distributiontemplate pdd1 verbose no "
                    f"insert_every once overlapcheck no orientation constant {q[0]:.17g} "
                    f"{q[1]:.17g} {q[2]:.17g} {q[3]:.17g} vel constant 0. 0. 0. "
                    f"ntry_mc 1000 particles_in_region 1 region s{i}\n")
            u.write(f"unfix i{i}\n")
    x, y = 0.5 * g["lx"], 0.5 * g["ly"]
    with open(cell / "bottom.stl", "w") as f:
        f.write("solid bottom\n")
        for tri in (((-x, -y), (x, -y), (x, y)), ((-x, -y), (x, y), (-x, y))):
            f.write("  facet normal 0 0 1\n    outer loop\n")
            for vx, vy in tri:
                f.write(f"      vertex {vx:.12g} {vy:.12g} 0\n")
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid bottom\n")


# ---------------------------------------------------------------- LIGGGHTS

LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def run_liggghts(cell, g, plan, amp, np_, run_dir):
    v = {"templatefile": cell / "template.txt", "sitesfile": cell / "sites.liggghts",
         "unsitesfile": cell / "unsites.liggghts", "meshfile": cell / "bottom.stl",
         "dxlo": g["dlo"][0], "dxhi": g["dhi"][0], "dylo": g["dlo"][1], "dyhi": g["dhi"][1],
         "dzlo": g["dlo"][2], "dzhi": g["dhi"][2],
         "xlo": -0.5 * g["lx"], "xhi": 0.5 * g["lx"], "ylo": -0.5 * g["ly"],
         "yhi": 0.5 * g["ly"], "zlid": LID, "skin": SKIN, "dt": plan["dt"], "rho": RHO,
         "mass": M_BODY, "I1": I_BODY[0], "I2": I_BODY[1], "I3": I_BODY[2],
         "nspheres": NSPHERES, "nsettle": plan["S"] - 1, "nwin": plan["W"], "amp": amp,
         "period": 1.0 / FREQ, "ke_every": plan["ks"], "ke_repeat": plan["ke_repeat"],
         "fz_every": plan["kt"], "fz_repeat": plan["fz_repeat"]}
    args = []
    for k, val in v.items():
        args += ["-var", k, repr(val) if isinstance(val, float) else str(val)]
    screen = run_dir / "liggghts.screen"
    # The Debian build segfaults with -screen none when a mesh is loaded.
    cmd = mpirun(np_) + ["liggghts", "-echo", "none", "-in", str(DECK),
                         "-log", str(run_dir / "log.liggghts")] + args
    (run_dir / "command.txt").write_text(" ".join(cmd) + "\n")
    t = time.monotonic()
    with open(screen, "w") as out:
        r = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=run_dir)
    elapsed = time.monotonic() - t
    if r.returncode != 0:
        raise RuntimeError(f"LIGGGHTS exit {r.returncode}, see {screen}")
    text = screen.read_text()
    loops = LOOP_RE.findall(text)
    if len(loops) < 3:
        raise RuntimeError(f"{screen}: expected 3 'Loop time' lines, found {len(loops)}")
    (ti, _, si, _), (ts, _, ss, _), (tw, _, sw, atoms) = loops[-3:]
    if int(si) + int(ss) != plan["S"] or int(sw) != plan["W"]:
        raise RuntimeError(f"{screen}: steps {si}+{ss}, {sw}; expected {plan['S']}, {plan['W']}")

    def tag(name):
        m = re.findall(rf"^{name} (\S+)", text, re.M)
        if not m:
            raise RuntimeError(f"{screen}: no {name}")
        return float(m[-1])

    builds = re.findall(r"Neighbor list builds = (\d+)", text)
    bodies = int(round(tag("PEER_BODIES")))
    # The insertion step (one insert/pack per site: ~30 s for 5000 sites on
    # this machine, an artefact of starting from SeedDEM's sites) counts as
    # set-up, not as settling.
    return {"bodies": bodies, "wall_total_s": elapsed, "wall_settle_s": float(ts),
            "wall_window_s": float(tw), "wall_loops_s": float(ts) + float(tw),
            "wall_setup_s": elapsed - float(ts) - float(tw), "wall_insert_step_s": float(ti),
            "settled_mean_z_m": tag("PEER_SETTLED_Z"), "mean_bottom_fz_N": tag("PEER_FZ"),
            "mean_ke_trans_per_body_J": tag("PEER_KE"), "mean_ke_rot_per_body_J": tag("PEER_KEROT"),
            "ke_samples": plan["ke_repeat"], "fz_samples": plan["fz_repeat"],
            "rebuilds_window": int(builds[-1]) if builds else -1, "output_s": float("nan"),
            "guard_s": float("nan"), "max_overlap_ratio": float("nan"),
            "lost_bodies": None}


# ---------------------------------------------------------------- SeedDEM

def run_seeddem(exe, n, g, plan, amp, shape, np_, run_dir):
    out = run_dir / "out"
    shutil.rmtree(out, ignore_errors=True)
    dt, S, W = plan["dt"], plan["S"], plan["W"]
    sets = scene_sets(n, g, amp)
    sets.update({"insertion.0.shape": shape,
                 "simulation.timestep": "{dt: %r}" % dt,
                 "scene.thermo_interval": repr(plan["kt"] * dt),
                 "scene.settled_at": repr(S * dt),
                 "scene.average_from": repr((S + 0.5) * dt),
                 "walls.1.motion.sine.start": repr(S * dt),
                 "output.snapshot_interval": "0", "output.checkpoint.interval": "0",
                 "output.vtk.enabled": "false"})
    log = run_dir / "seeddem.log"
    log.unlink(missing_ok=True)
    # Durations half a step short of whole steps: steps = ceil(duration / dt).
    stages = [("settle", S, {}),
              ("window_main", S + W - W // 10, {}),
              ("window_tail", S + W, {"output.snapshot_interval": repr(plan["ks"] * dt)})]
    elapsed, costs = [], []
    for k, (name, end, extra) in enumerate(stages):
        s = dict(sets)
        s["simulation.duration"] = repr((end - 0.5) * dt)
        s.update(extra)
        cmd = mpirun(np_) + [exe, "run", YAML, "--out", out] + set_args(s)
        if k > 0:
            cmd += ["--restart", out]
        rc, el = run_logged(cmd, log)
        if rc != 0:
            raise RuntimeError(f"SeedDEM {name} exit {rc}, see {log}")
        summ = json.loads((out / "summary.json").read_text())
        if summ["cost"]["steps"] != end:
            raise RuntimeError(f"SeedDEM {name}: {summ['cost']['steps']} steps, expected {end}")
        (run_dir / f"summary_{name}.json").write_text(json.dumps(summ, indent=1))
        elapsed.append(el)
        costs.append(summ)
    obs = seeddem_observables(out / "results.h5", plan)
    # Each stage's own step loop: since session 10 a restarted run's
    # cost.wall_time_s is the whole run's (all segments), so the segment's
    # figure is the one to take (older summaries only have wall_time_s).
    c = [dict(x["cost"], wall_time_s=x["cost"].get("segment_wall_time_s", x["cost"]["wall_time_s"]))
         for x in costs]
    return dict(obs, wall_total_s=sum(elapsed), wall_settle_s=c[0]["wall_time_s"],
                wall_window_s=c[1]["wall_time_s"] + c[2]["wall_time_s"],
                wall_loops_s=sum(x["wall_time_s"] for x in c),
                wall_setup_s=sum(elapsed) - sum(x["wall_time_s"] for x in c),
                wall_insert_step_s=float("nan"),
                rebuilds_window=c[1]["rebuilds"] + c[2]["rebuilds"],
                output_s=sum(x["output_time_s"] for x in c),
                guard_s=sum(x["guard_time_s"] for x in c),
                max_overlap_ratio=max(x["guards"]["max_overlap_ratio"] for x in costs),
                lost_bodies=n - obs["bodies"])


def seeddem_observables(h5path, plan):
    dt, S, W, ks = plan["dt"], plan["S"], plan["W"], plan["ks"]
    with h5py.File(h5path, "r") as f:
        th = f["timeseries"]["thermo"]
        t = th["time"][...]
        step = np.rint(t / dt).astype(np.int64)
        if np.any(np.diff(step) <= 0):
            raise RuntimeError(f"{h5path}: thermo steps not increasing (restart duplicated samples?)")
        wn = f.attrs["wall_names"]
        wn = wn.decode() if isinstance(wn, bytes) else str(wn)
        names = [s for s in wn.split("\n") if s]
        wb = names.index("bottom")
        fz = th["wall_force"][:, 3 * wb + 2]
        h = th["mean_height"][...]
        ke_tot = th["kinetic_energy"][...]
        iS = np.nonzero(step == S)[0]
        if len(iS) != 1:
            raise RuntimeError(f"{h5path}: no thermo sample at the settling's last step {S}")
        win = (step > S) & (step <= S + W)
        # Translational KE from the snapshots at the KE steps; total KE (with
        # rotation) from the thermo sample at the same step.
        ke_steps = [S + W - j * ks for j in range(plan["ke_repeat"])]
        trans, rot = [], []
        vol = f["shapes"]["volume"][...]
        for name in f["snapshots"]:
            g = f["snapshots"][name]
            st = int(g.attrs["step"])
            if st not in ke_steps:
                continue
            v = g["velocity"][...]
            # Body mass: density x ellipsoid volume (the same for every body).
            m = RHO * vol[g["shape"][...]]
            et = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
            k = np.nonzero(step == st)[0]
            if len(k) != 1:
                raise RuntimeError(f"{h5path}: no thermo sample at KE step {st}")
            trans.append(et / len(v))
            rot.append((ke_tot[k[0]] - et) / len(v))
            nb = len(v)
        if len(trans) != plan["ke_repeat"]:
            raise RuntimeError(f"{h5path}: {len(trans)} KE snapshots, expected {plan['ke_repeat']}")
    return {"bodies": nb, "settled_mean_z_m": float(h[iS[0]]),
            "mean_bottom_fz_N": float(np.mean(fz[win])), "fz_samples": int(np.sum(win)),
            "mean_ke_trans_per_body_J": float(np.mean(trans)),
            "mean_ke_rot_per_body_J": float(np.mean(rot)), "ke_samples": len(trans)}


# ---------------------------------------------------------------- summary

def med(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return statistics.median(xs) if xs else float("nan")


def rng(xs, fmt="{:.1f}"):
    xs = [x for x in xs if not math.isnan(x)]
    return (fmt.format(min(xs)) + "-" + fmt.format(max(xs))) if xs else "-"


def summarise(rows, out):
    ok = [r for r in rows if r.get("status") == "ok"]
    ns = sorted({r["n"] for r in ok})
    ranks = sorted({r["ranks"] for r in ok})
    codes = [c for c in CODES if any(r["code"] + "-" + r["variant"] == c for r in ok)]

    def sel(code, n, np_=None):
        return [r for r in ok if r["code"] + "-" + r["variant"] == code and r["n"] == n
                and (np_ is None or r["ranks"] == np_)]

    L = []
    L.append("# Shaped-seed peer benchmark: LIGGGHTS multisphere vs SeedDEM\n")
    L.append(f"{len(ok)} runs ({len(rows) - len(ok)} failed), load average at the end "
             f"{loadavg():.2f}. Times in s; per simulated second = wall time / simulated "
             "time of that part. Ratios: median over repeats of code / LIGGGHTS per "
             "simulated second, paired by repeat (< 1: faster than LIGGGHTS).\n")
    L.append("| N | ranks | code | runs | dt [s] | window wall (range) | window / sim s | "
             "loops / sim s | total wall (range) | total / sim s | ratio window | "
             "ratio loops | ratio total | load at start |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    per = ("window_wall_per_sim_s", "loops_wall_per_sim_s", "total_wall_per_sim_s")
    for n in ns:
        for np_ in ranks:
            lig = sel("liggghts-clump", n, np_)
            for code in codes:
                R = sel(code, n, np_)
                if not R:
                    continue
                ratio = {k: [] for k in per}
                for r in R:
                    for q in lig:
                        if q["repeat"] == r["repeat"]:
                            for k in per:
                                ratio[k].append(r[k] / q[k])
                rt = [f"{med(ratio[k]):.2f}" if code != "liggghts-clump" and ratio[k] else "-"
                      for k in per]
                L.append(f"| {n} | {np_} | {code} | {len(R)} | {R[0]['dt_s']:.4e} | "
                         f"{med([r['wall_window_s'] for r in R]):.1f} "
                         f"({rng([r['wall_window_s'] for r in R])}) | "
                         f"{med([r['window_wall_per_sim_s'] for r in R]):.1f} | "
                         f"{med([r['loops_wall_per_sim_s'] for r in R]):.1f} | "
                         f"{med([r['wall_total_s'] for r in R]):.1f} "
                         f"({rng([r['wall_total_s'] for r in R])}) | "
                         f"{med([r['total_wall_per_sim_s'] for r in R]):.1f} | "
                         + " | ".join(rt) + " | "
                         f"{rng([r['load_before'] for r in R], '{:.2f}')} |")
    L.append("\nwindow: the timed vibration window; loops: settling + window step loops "
             "(LIGGGHTS' Loop times, SeedDEM's cost.wall_time_s); total: the whole "
             "process(es), with LIGGGHTS' per-site insertion (wall_insert_step_s in the CSV) "
             "and SeedDEM's three start-ups and checkpoint reads.\n")
    if 1 in ranks and 2 in ranks:
        L.append("\nStrong-scaling efficiency of the window, T1 / (2 T2) (medians):\n")
        L.append("| N | " + " | ".join(codes) + " |")
        L.append("|---|" + "---|" * len(codes))
        for n in ns:
            cells = []
            for code in codes:
                t1 = med([r["wall_window_s"] for r in sel(code, n, 1)])
                t2 = med([r["wall_window_s"] for r in sel(code, n, 2)])
                cells.append(f"{t1 / (2 * t2):.2f}" if t1 == t1 and t2 == t2 else "-")
            L.append(f"| {n} | " + " | ".join(cells) + " |")
    L.append("\nObservables (medians over all runs of an N; seeddem-clump gated against "
             "liggghts-clump: " + ", ".join(f"{k} {100 * b:.0f} %" for k, b in BOUNDS.items())
             + "; the ellipsoid is another shape, differences reported only):\n")
    L.append("| N | code | " + " | ".join(lab for _, lab, _ in OBS) + " | vs LIGGGHTS | agree |")
    L.append("|---|---|" + "---|" * len(OBS) + "---|---|")
    flags = []
    for n in ns:
        for code in codes:
            R = sel(code, n)
            G = sel("liggghts-clump", n)
            cols = [f"{med([r[k] for r in R]) * s:.4g}" for k, _, s in OBS]
            diffs, agree = [], "-"
            if code != "liggghts-clump" and G:
                good = True
                for k, _, _ in OBS:
                    a, b = med([r[k] for r in R]), med([r[k] for r in G])
                    d = (a - b) / abs(b) if b else float("nan")
                    diffs.append(f"{100 * d:+.1f} %")
                    if k in BOUNDS and not abs(d) <= BOUNDS[k]:
                        good = False
                agree = ("yes" if good else "NO") if code == "seeddem-clump" else "(shape)"
                if code == "seeddem-clump" and not good:
                    flags.append(n)
            L.append(f"| {n} | {code} | " + " | ".join(cols) + " | "
                     + (", ".join(diffs) if diffs else "-") + f" | {agree} |")
    for n in flags:
        L.append(f"\n**!!! N = {n}: seeddem-clump and liggghts-clump disagree beyond the bounds: "
                 "the speed ratios of that N compare different physics.**")
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:
        L.append("\nFailed runs:\n")
        for r in failed:
            L.append(f"- {r['code']}-{r['variant']} N={r['n']} ranks={r['ranks']} "
                     f"repeat={r['repeat']}: {r['status']}")
    text = "\n".join(L) + "\n"
    (out / "shape_peer_summary.md").write_text(text)
    print("\n" + text)
    print(f"CSV: {out / 'shape_peer_runs.csv'}; summary: {out / 'shape_peer_summary.md'}")
    return 3 if flags or failed else 0


def read_csv(paths):
    rows = []
    for p in paths:
        with open(p) as f:
            rows += list(csv.DictReader(f))
    for r in rows:
        for k in ("n", "ranks", "repeat"):
            r[k] = int(r[k])
        for k in FIELDS:
            if k in ("code", "variant", "status", "n", "ranks", "repeat"):
                continue
            try:
                r[k] = float(r[k])
            except (TypeError, ValueError):
                r[k] = float("nan")
    return rows


# ---------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n", 2)[2])
    ap.add_argument("--exe", default=None, help="SeedDEM executable (default: $SEEDDEM_EXE, "
                    "build/seeddem of this tree, /work/main/build/seeddem)")
    ap.add_argument("--out", default="shape-peer-out", help="work and result folder")
    ap.add_argument("--n", default="2000,5000", help="comma list of body counts")
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--codes", default=",".join(CODES), help="subset of " + ",".join(CODES))
    ap.add_argument("--settle", type=float, default=0.25, help="settling time [s]")
    ap.add_argument("--window", type=float, default=0.25, help="vibration window [s]")
    ap.add_argument("--amplitude", type=float, default=0.004, help="bottom amplitude [m]")
    ap.add_argument("--bed-depth", type=float, default=0.020,
                    help="settled bed depth the box is sized for [m]")
    ap.add_argument("--ellipsoid-dt", choices=("same", "own"), default="same",
                    help="same: the clump's dt; own: 0.2 x the ellipsoid's Rayleigh step")
    ap.add_argument("--from-csv", default=None, help="only summarise earlier runs (comma list)")
    a = ap.parse_args()
    if a.from_csv:
        paths = [Path(p).resolve() for p in a.from_csv.split(",")]
        return summarise(read_csv(paths), paths[-1].parent)

    exe = find_exe(a.exe)
    codes = [c.strip() for c in a.codes.split(",") if c.strip()]
    for c in codes:
        if c not in CODES:
            sys.exit(f"run_shape_peer_bench: unknown code {c!r} (one of {', '.join(CODES)})")
    if "liggghts-clump" in codes and not shutil.which("liggghts"):
        sys.exit("run_shape_peer_bench: liggghts not on PATH: run scaling/peer/install-peers.sh")
    if os.geteuid() == 0:
        os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    ns = [int(x) for x in a.n.split(",")]
    ranks = [int(x) for x in a.ranks.split(",")]
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    ncores = os.cpu_count() or 1
    print(f"shape peer benchmark: SeedDEM {exe}, LIGGGHTS {shutil.which('liggghts')}")
    print(f"N {ns}, ranks {ranks}, repeats {a.repeats}, codes {codes}, settle {a.settle} s, "
          f"window {a.window} s, A = {1e3 * a.amplitude:g} mm, {ncores} cores, "
          f"load average at start {loadavg():.2f}")
    print(f"body: m = {M_BODY:.6e} kg (rho {RHO:g} x ellipsoid), I = "
          + ", ".join(f"{x:.5e}" for x in I_BODY) + " kg m^2")
    for r in ranks:
        if r > ncores:
            print(f"WARNING: {r} ranks on {ncores} cores is oversubscribed: timings invalid")

    rows = []
    raw_csv = out / "shape_peer_runs.csv"

    def flush():
        with open(raw_csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)

    for n in ns:
        cell = out / f"n{n}"
        cell.mkdir(exist_ok=True)
        g = geometry(n, a.bed_depth)
        log = cell / "prepare.log"
        log.unlink(missing_ok=True)
        prep = prepare(exe, cell, n, g, a.amplitude, CLUMP_SHAPE, log)
        if len(prep["radii"]) != NSPHERES or "multisphere" not in str(prep["kinds"]):
            sys.exit(f"run_shape_peer_bench: /shapes has {len(prep['radii'])} sub-spheres "
                     f"({prep['kinds']!r}), expected {NSPHERES}")
        plans = {"clump": step_plan(prep["dt"], a.settle, a.window)}
        if "seeddem-ellipsoid" in codes:
            pe = prepare(exe, cell, n, g, a.amplitude, ELLIPSOID_SHAPE, log)
            dx = float(np.max(np.abs(pe["pos"] - prep["pos"])))
            dq = float(np.max(np.abs(pe["quat"] - prep["quat"])))
            print(f"  N={n}: ellipsoid lattice vs clump lattice: max |dx| {dx:.2e} m, "
                  f"max |dq| {dq:.2e}")
            if dx > 1e-12 or dq > 1e-12:
                print("  WARNING: the ellipsoid starts from other sites/orientations than the clumps")
            plans["ellipsoid"] = (step_plan(pe["dt"], a.settle, a.window)
                                  if a.ellipsoid_dt == "own" else plans["clump"])
        write_liggghts_inputs(cell, g, prep)
        p = plans["clump"]
        (cell / "params.json").write_text(json.dumps(
            {"n": n, "lx": g["lx"], "ly": g["ly"], "domain_lo": g["dlo"], "domain_hi": g["dhi"],
             "region_lo": g["rlo"], "region_hi": g["rhi"], "lid": LID, "skin": SKIN,
             "mass": M_BODY, "inertia": I_BODY, "sub_sphere_offsets": prep["offsets"].tolist(),
             "sub_sphere_radii": prep["radii"].tolist(), "plans": plans,
             "amplitude": a.amplitude, "frequency": FREQ}, indent=1))
        top = float(np.max(prep["pos"][:, 2]))
        print(f"  N={n}: box {1e3 * g['lx']:.2f} x {1e3 * g['ly']:.2f} mm, lattice up to "
              f"z = {1e3 * top:.1f} mm, dt {p['dt']:.6e} s, settle {p['S']} steps "
              f"({p['S'] * p['dt']:.4f} s), window {p['W']} steps ({p['W'] * p['dt']:.4f} s), "
              f"KE every {p['ks']}, Fz every {p['kt']} steps", flush=True)
        for rep in range(a.repeats):
            for np_ in ranks:
                for code in codes:
                    tool, variant = code.split("-", 1)
                    plan = plans["clump" if variant == "clump" else "ellipsoid"]
                    run_dir = cell / f"{code}_np{np_}_r{rep}"
                    run_dir.mkdir(exist_ok=True)
                    load = loadavg()
                    t, cpu0 = time.time(), children_cpu_s()
                    row = {"code": tool, "variant": variant, "n": n, "ranks": np_, "repeat": rep,
                           "dt_s": plan["dt"], "settle_steps": plan["S"],
                           "window_steps": plan["W"], "sim_s": (plan["S"] + plan["W"]) * plan["dt"],
                           "window_sim_s": plan["W"] * plan["dt"], "load_before": load,
                           "amplitude_m": a.amplitude}
                    try:
                        if tool == "liggghts":
                            r = run_liggghts(cell, g, plan, a.amplitude, np_, run_dir)
                            r["lost_bodies"] = n - r["bodies"]
                        else:
                            shape = CLUMP_SHAPE if variant == "clump" else ELLIPSOID_SHAPE
                            r = run_seeddem(exe, n, g, plan, a.amplitude, shape, np_, run_dir)
                        row.update(r)
                        row["status"] = "ok"
                    except Exception as e:  # noqa: BLE001 - a failed run is a row, not the end
                        row["status"] = "FAILED: " + str(e).replace("\n", " ")
                    row["cpu_utilisation"] = ((children_cpu_s() - cpu0)
                                              / (np_ * max(time.time() - t, 1e-9)))
                    if row["status"] == "ok":
                        row["window_wall_per_sim_s"] = row["wall_window_s"] / row["window_sim_s"]
                        row["total_wall_per_sim_s"] = row["wall_total_s"] / row["sim_s"]
                        row["loops_wall_per_sim_s"] = row["wall_loops_s"] / row["sim_s"]
                        print(f"  N={n:5d} np={np_} rep={rep} {code:18s} window "
                              f"{row['wall_window_s']:8.1f} s  total {row['wall_total_s']:8.1f} s"
                              f"  z={1e3 * row['settled_mean_z_m']:.2f} mm"
                              f"  Fz={row['mean_bottom_fz_N']:.4f} N"
                              f"  KEt={row['mean_ke_trans_per_body_J']:.3e} J"
                              f"  KEr={row['mean_ke_rot_per_body_J']:.3e} J"
                              f"  bodies {row['bodies']}  (load {load:.2f}, cpu "
                              f"{row['cpu_utilisation']:.2f})", flush=True)
                    else:
                        print(f"  N={n:5d} np={np_} rep={rep} {code:18s} {row['status']}",
                              flush=True)
                    rows.append(row)
                    flush()
    return summarise(rows, out)


if __name__ == "__main__":
    sys.exit(main())
