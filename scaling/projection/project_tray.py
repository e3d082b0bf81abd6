#!/usr/bin/python3
"""The full tray on a cluster, projected from measurement (issue 24 item 4).

A model of one rank's step time, fitted to the phase profiles of
scaling/phases (strong: the peer cells on 1 and 2 ranks; weak: N per rank
on 1 and 2 ranks), then evaluated for paper 000's tray (700 x 420 mm,
kappa_0 1.2 and 1.5: 130770 and 163462 seeds) as spheres and as ellipsoids,
at E = 5 and 375 MPa, on 16, 64 and 256 cores, with slabs and with rcb.

The model, per rank and step (microseconds):

    T(P) = c(n, E) n                      owned particles n = N / P
         + g(E) G(P)                      ghosts per rank G (the halo)
         + m(P) lambda_msg                messages per step m
         + vote(P, T_c)                   the rebuild vote (latency + wait),
                                          T_c the step without it

- c(E): the tray scene's own 1-rank cost per particle-step at stiffness E
  (--tray-rates: inputs/tray_half.yaml, 32693 seeds, 0.1 s settling +
  0.1 s vibration, one rank, quiet machine). The peer bed is cheaper per
  particle (its 40k window: 0.0585 / 0.0196 us at 5 / 375 MPa against the
  tray's 0.079 / 0.062): the tray's bed is dense and in lasting contact, the
  peer bed at 375 MPa mostly collides. The per-ghost cost g below is the
  peer bed's, scaled by the same tray / peer ratio (ghost work is pair
  work). Without --tray-rates, c is the largest peer bed's.
- g(E): the cost per ghost on 2 ranks: the owned-ghost pairs (work done on
  both ranks), the forward's packing and unpacking (forward phase minus its
  MPI wait) and the rebuild's extra (2-rank rebuild minus half the 1-rank
  one), divided by the ghosts per rank.
- lambda_msg: the forward's MPI wait per message on 2 ranks (one neighbour),
  for the ranks of one node; off the node, the network latency plus the
  message size over the bandwidth (assumed: --net-latency-us,
  --net-bandwidth-GBps).
- the vote: on 2 ranks its MPI time is almost all the wait for the slower
  rank (the reduction itself is about a microsecond): a fraction iota of
  the step, measured per cell (median over the cells: iota). On P ranks:
  iota T_c sqrt(log2 P) (the slowest of P waits longer than the slower of
  2: assumed, not measured beyond 2 ranks) plus one latency per tree level
  (log2 P levels; --intra-latency-us on the node, --net-latency-us beyond).
- G(P): the bed is thin against the boxes, so the halo is a band of width
  w = 2 r_max + skin around each box in the tray's plane at the bed's areal
  density: slabs along the 700 mm side, 2 w W n_A (possible only while a
  slab is at least w thick: at most L / w ranks); rcb boxes of the tray's
  area / P with sides a, b from the bisection, n_A (2 w (a + b) + 4 w^2).
- Shapes: the ellipsoid's cost per body and per ghost is the sphere's times
  the measured ratio of src/core/measured_rates.hpp (0.407 / 0.090 us per
  body-step), its ghost width from its bounding radius (2.85 mm).
- dt: 0.2 T_R as `seeddem check` reports (sphere 3.333e-6 s, ellipsoid
  2.481e-6 s at 375 MPa; x sqrt(75) at 5 MPa).

The fit reads only the measured CSVs; the tray numbers are the model's
prediction, not a measurement. The weak-scaling runs check the model: the
predicted 2-rank time of the weak bed against the measured one.

    /usr/bin/python3 scaling/projection/project_tray.py \\
        --strong scaling/phases/results/phase_runs.csv \\
        --weak scaling/phases/results/weak_runs.csv \\
        --tray-rates scaling/projection/tray_rates.csv --out scaling/projection
"""
import argparse
import csv
import math
import statistics
from pathlib import Path

TRAY_L, TRAY_W = 0.70, 0.42
LOADINGS = {"k1.2": 130770, "k1.5": 163462}
SPHERE_R, ELL_BOUND_R, SKIN = 1.81344e-3, 2.85e-3, 0.9e-3
DT_375 = {"sphere": 3.33275e-6, "ellipsoid": 2.48104e-6}
ELL_RATIO = 0.407 / 0.090
# The peer bed: 100 x 60 mm at 5000 seeds, area scaled with N.
PEER_AREA_PER_SEED = 0.100 * 0.060 / 5000
RANKS = [16, 64, 256]


def med(rows, key):
    return statistics.median(float(r[key]) for r in rows)


def load(path):
    return list(csv.DictReader(open(path)))


def fit(strong, variant):
    """Per-E parameters from the strong cells of one variant."""
    cells = {}
    for r in strong:
        if r["variant"] != variant:
            continue
        cells.setdefault((int(r["n"]), float(r["E_Pa"])), {}).setdefault(int(r["ranks"]),
                                                                      []).append(r)
    par = {}
    for (n, E), by in sorted(cells.items()):
        if 1 not in by or 2 not in by:
            continue
        one, two = by[1], by[2]
        t1, t2 = med(one, "us_per_step"), med(two, "us_per_step")
        ghosts = med(two, "ghosts") / 2
        per_ghost = (med(two, "pairs_ghost_max_us")
                     + med(two, "forward_max_us") - med(two, "mpi_halo_forward_max_us")
                     + max(0.0, med(two, "rebuild_max_us") - 0.5 * med(one, "rebuild_max_us"))
                     ) / ghosts
        p = par.setdefault(E, {"c": {}, "g": [], "msg": [], "vote": [], "resid": []})
        p["c"][n] = t1 / n
        p["g"].append(per_ghost)
        p["msg"].append(med(two, "mpi_halo_forward_max_us"))
        p["vote"].append(med(two, "mpi_allreduce_max_us"))
        model2 = t1 / 2 + per_ghost * ghosts + p["msg"][-1] + p["vote"][-1]  # this cell's own c
        p["resid"].append((n, t2, model2))
    # The vote's wait as a fraction of the rest of the 2-rank step.
    iota = statistics.median(v / (t2 - v) for p in par.values()
                             for (n, t2, _), v in zip(p["resid"], p["vote"]))
    out = {}
    for E, p in par.items():
        out[E] = {"c": p["c"], "g": statistics.median(p["g"]),
                  "msg": statistics.median(p["msg"]), "vote": statistics.median(p["vote"]),
                  "iota": iota, "resid": p["resid"]}
    return out


def c_of(c, n=None):
    """The bulk cost per particle-step: that of the largest measured bed."""
    return c[max(c)]


def rcb_box(P):
    """Sides of the boxes the bisection makes of the tray (cut the longer side,
    ranks halved: floor / ceil), as the largest box's sides."""
    boxes = [(TRAY_L, TRAY_W, P)]
    leaves = []
    while boxes:
        a, b, k = boxes.pop()
        if k == 1:
            leaves.append((a, b))
            continue
        lo = k // 2
        if a >= b:
            boxes += [(a * lo / k, b, lo), (a * (k - lo) / k, b, k - lo)]
        else:
            boxes += [(a, b * lo / k, lo), (a, b * (k - lo) / k, k - lo)]
    return max(leaves, key=lambda s: s[0] + s[1])


def project(params, N, shape, E, P, decomposition, a):
    p = params[E]
    scale = p.get("tray_scale", 1.0)
    n = N / P
    w = 2 * (SPHERE_R if shape == "sphere" else ELL_BOUND_R) + SKIN
    n_area = N / (TRAY_L * TRAY_W)
    if decomposition == "slab":
        if TRAY_L / P < w:
            return None
        ghosts, msgs = 2 * w * TRAY_W * n_area, 2
    else:
        bx, by = rcb_box(P)
        ghosts, msgs = n_area * (2 * w * (bx + by) + 4 * w * w), 8
    ratio = 1.0 if shape == "sphere" else ELL_RATIO
    compute = (c_of(p["c"], n) * ratio * n + p["g"] * ratio * ghosts) * scale
    off_node = P > a.node_cores
    bytes_per_msg = 72 * ghosts / msgs
    msg = p["msg"] if not off_node else a.net_latency_us + bytes_per_msg / (a.net_bandwidth_GBps * 1e3)
    levels = math.log2(P)
    node_levels = min(levels, math.log2(a.node_cores))
    t_c = compute + msgs * msg
    vote = (a.intra_latency_us * node_levels + (levels - node_levels) * a.net_latency_us
            + p["iota"] * t_c * math.sqrt(levels))
    t = t_c + vote
    dt = DT_375[shape] * math.sqrt(375e6 / E)
    return {"us_per_step": t, "ghosts": ghosts, "owned": n,
            "core_h_per_sim_s": t * 1e-6 / dt * P / 3600, "h_per_sim_s": t * 1e-6 / dt / 3600,
            "efficiency": c_of(p["c"], N) * ratio * scale * N / (P * t)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--strong", required=True)
    ap.add_argument("--weak", default=None)
    ap.add_argument("--tray-rates", default=None, help="CSV: E_Pa, particle_steps_per_s of the tray")
    ap.add_argument("--variant", default="slab", help="the variant whose 2-rank runs fit g, lambda")
    ap.add_argument("--node-cores", type=int, default=32)
    ap.add_argument("--net-latency-us", type=float, default=2.0)
    ap.add_argument("--intra-latency-us", type=float, default=0.5)
    ap.add_argument("--net-bandwidth-GBps", type=float, default=10.0)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    params = fit(load(a.strong), a.variant)
    if a.tray_rates:
        for r in load(a.tray_rates):
            E = float(r["E_Pa"])
            if E in params:
                params[E]["tray_scale"] = 1e6 / float(r["particle_steps_per_s"]) / c_of(params[E]["c"])
    lines = ["# The full tray on a cluster, projected (scaling/projection/project_tray.py)", "",
             f"Fit: {a.strong} (variant {a.variant}); node {a.node_cores} cores, latency "
             f"{a.intra_latency_us} us on the node, network {a.net_latency_us} us, "
             f"{a.net_bandwidth_GBps} GB/s (assumed).", "",
             "| E [MPa] | c per particle-step [us] by N | g per ghost [us] | lambda_msg [us] | "
             "vote on 2 ranks [us] | 2-rank step measured / model [us] |", "|---|---|---|---|---|---|"]
    for E, p in sorted(params.items()):
        cs = ", ".join(f"{n}: {c:.4f}" for n, c in sorted(p["c"].items()))
        rs = ", ".join(f"{n}: {t2:.1f} / {m:.1f}" for n, t2, m in p["resid"])
        lines.append(f"| {E/1e6:.0f} | {cs} | {p['g']:.4f} | {p['msg']:.2f} | {p['vote']:.2f} | "
                     f"{rs} |")
    for E, p in sorted(params.items()):
        if "tray_scale" in p:
            lines.append(f"Tray scene at {E/1e6:.0f} MPa: {c_of(p['c']) * p['tray_scale']:.4f} us per "
                         f"particle-step, {p['tray_scale']:.2f} x the 40k peer bed ({a.tray_rates}).")
    any_p = next(iter(params.values()))
    lines += ["", f"Vote: iota = {any_p['iota']:.4f} (its wait over the rest of the 2-rank step, "
              "median over the cells above)."]
    if a.weak:
        weak = load(a.weak)
        lines += ["", "Weak-scaling check (N per rank on 1 and 2 ranks; the model's 2-rank time uses "
                  "the bed's own ghosts):", "",
                  "| N per rank | E [MPa] | T1 measured | T2 measured | T2 model | model / measured |",
                  "|---|---|---|---|---|---|"]
        cells = {}
        for r in weak:
            if r["variant"] == a.variant:
                cells.setdefault((int(r["n_per_rank_cell"]), float(r["E_Pa"])), {}).setdefault(
                    int(r["ranks"]), []).append(r)
        for (n, E), by in sorted(cells.items()):
            if 1 not in by or 2 not in by or E not in params:
                continue
            p = params[E]
            t1, t2 = med(by[1], "us_per_step"), med(by[2], "us_per_step")
            ghosts = med(by[2], "ghosts") / 2
            t_c = t1 + p["g"] * ghosts + p["msg"]  # the bed's own 1-rank step as compute
            model = t_c + a.intra_latency_us + p["iota"] * t_c
            lines.append(f"| {n} | {E/1e6:.0f} | {t1:.1f} | {t2:.1f} | {model:.1f} | "
                         f"{model / t2:.3f} |")
    lines += ["", "Projection (per rank and step; hours of wall time per simulated second; the "
              "paper's run is 10.5 s):", "",
              "| loading | seeds | shape | E [MPa] | decomposition | P | owned/rank | ghosts/rank | "
              "us/step | h per sim. s | core-h per sim. s | efficiency vs 1 rank |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = []
    for name, N in LOADINGS.items():
        for shape in ("sphere", "ellipsoid"):
            for E in sorted(params):
                for dec in ("slab", "rcb"):
                    for P in RANKS:
                        r = project(params, N, shape, E, P, dec, a)
                        if r is None:
                            lines.append(f"| {name} | {N} | {shape} | {E/1e6:.0f} | {dec} | {P} | "
                                         f"slabs thinner than the ghost layer: refused | | | | | |")
                            continue
                        rows.append({"loading": name, "N": N, "shape": shape, "E_Pa": E,
                                     "decomposition": dec, "P": P, **r})
                        lines.append(
                            f"| {name} | {N} | {shape} | {E/1e6:.0f} | {dec} | {P} | "
                            f"{r['owned']:.0f} | {r['ghosts']:.0f} | {r['us_per_step']:.1f} | "
                            f"{r['h_per_sim_s']:.3f} | {r['core_h_per_sim_s']:.2f} | "
                            f"{r['efficiency']:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "projection.md").write_text(text)
        with open(out / "projection.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
