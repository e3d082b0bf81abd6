#!/usr/bin/python3
"""Response-surface plots from `seeddem doe fit --format json` files.

  /usr/bin/python3 postprocess/doe_plots.py fits/fit_*.json \
      --constraint "QI_O>=94" --constraint "QI_I>=94" \
      --constraint "MI_O<=2.5" --constraint "MI_I<=2.5" \
      --fix CA=60 [--range AV=1.0:3.5] --out-dir plots

Draws
  * optimisation_region.png: like paper 001 Figure 12, the constraint
    contours of every response over the two free factors, the region where
    all constraints hold shaded;
  * surface_<RESPONSE>_<A>_<B>.png: like Figures 10-11, the fitted surface
    over each pair of factors with the others at their fixed value or centre.

The models are evaluated on coded factors exactly as `doe fit` fitted them
(coded = (actual - centre) / half range), from the JSON's terms and powers.
Needs numpy and matplotlib only (Debian python3-numpy, python3-matplotlib).
"""
import argparse
import itertools
import json
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


class Model:
    def __init__(self, path):
        with open(path) as handle:
            data = json.load(handle)
        fits = data if isinstance(data, list) else [data]
        if len(fits) != 1:
            raise SystemExit(f"{path}: holds {len(fits)} fits; write one per file (--out-dir)")
        fit = fits[0]
        self.response = fit["response"]
        self.factors = [f["name"] for f in fit["factors"]]
        self.units = {f["name"]: f.get("unit", "") for f in fit["factors"]}
        self.low = {f["name"]: f["low"] for f in fit["factors"]}
        self.high = {f["name"]: f["high"] for f in fit["factors"]}
        self.intercept = fit["intercept"]["coef_coded"]
        self.terms = [(t["powers"], t["coef_coded"]) for t in fit["terms"]]

    def coded(self, name, actual):
        centre = 0.5 * (self.low[name] + self.high[name])
        half = 0.5 * (self.high[name] - self.low[name])
        return (np.asarray(actual, dtype=float) - centre) / half

    def predict(self, actual):
        """actual: dict factor -> array (broadcastable)."""
        coded = {name: self.coded(name, actual[name]) for name in self.factors}
        value = self.intercept + 0.0 * sum(coded.values())
        for powers, coef in self.terms:
            term = coef
            for name, power in powers.items():
                term = term * coded[name] ** power
            value = value + term
        return value


def parse_constraint(text):
    match = re.fullmatch(r"\s*([A-Za-z_][\w]*)\s*(>=|<=|>|<)\s*([-+0-9.eE]+)\s*", text)
    if not match:
        raise SystemExit(f"constraint '{text}': expected NAME>=VALUE or NAME<=VALUE")
    return match.group(1), match.group(2)[0], float(match.group(3))


def parse_assignment(text, option):
    if "=" not in text:
        raise SystemExit(f"{option} '{text}': expected NAME=VALUE")
    name, value = text.split("=", 1)
    return name, value


def label(model, name):
    unit = model.units.get(name, "")
    return f"{name} ({unit})" if unit else name


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("fits", nargs="+", help="fit JSON files (one response each)")
    parser.add_argument("--constraint", action="append", default=[])
    parser.add_argument("--fix", action="append", default=[], help="FACTOR=VALUE")
    parser.add_argument("--range", action="append", default=[], help="FACTOR=LOW:HIGH plot range")
    parser.add_argument("--grid", type=int, default=301)
    parser.add_argument("--out-dir", default="plots")
    args = parser.parse_args()

    models = [Model(path) for path in args.fits]
    factors = models[0].factors
    for model in models[1:]:
        if model.factors != factors:
            raise SystemExit(f"{model.response}: other factors than {models[0].response}")
    by_response = {m.response: m for m in models}
    fixed = {}
    for text in args.fix:
        name, value = parse_assignment(text, "--fix")
        if name not in factors:
            raise SystemExit(f"--fix {text}: unknown factor (factors: {', '.join(factors)})")
        fixed[name] = float(value)
    ranges = {name: (models[0].low[name], models[0].high[name]) for name in factors}
    for text in args.range:
        name, value = parse_assignment(text, "--range")
        low, high = (float(v) for v in value.split(":"))
        if not low < high:
            raise SystemExit(f"--range {text}: min must be below max")
        ranges[name] = (low, high)
    constraints = [parse_constraint(text) for text in args.constraint]
    for response, _, _ in constraints:
        if response not in by_response:
            raise SystemExit(f"constraint on '{response}': no fit given for it")
    os.makedirs(args.out_dir, exist_ok=True)
    reference = models[0]

    # Figure 12: overlaid constraint contours over the two free factors.
    free = [name for name in factors if name not in fixed]
    if len(free) == 2 and constraints:
        a, b = free
        grid_a = np.linspace(*ranges[a], args.grid)
        grid_b = np.linspace(*ranges[b], args.grid)
        mesh_a, mesh_b = np.meshgrid(grid_a, grid_b)
        actual = {a: mesh_a, b: mesh_b, **{k: np.full_like(mesh_a, v) for k, v in fixed.items()}}
        feasible = np.ones_like(mesh_a, dtype=bool)
        fig, ax = plt.subplots(figsize=(6.4, 5.2))
        colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for index, (response, op, bound) in enumerate(constraints):
            value = by_response[response].predict(actual)
            feasible &= value >= bound if op == ">" else value <= bound
            colour = colours[index % len(colours)]
            contour = ax.contour(mesh_a, mesh_b, value, levels=[bound], colors=[colour])
            ax.clabel(contour, fmt={bound: f"{response} {op}= {bound:g}"}, fontsize=8)
        ax.contourf(mesh_a, mesh_b, feasible.astype(float), levels=[0.5, 1.5],
                    colors=["#4daf4a"], alpha=0.35)
        if feasible.any():
            box = (mesh_a[feasible].min(), mesh_a[feasible].max(),
                   mesh_b[feasible].min(), mesh_b[feasible].max())
            title = (f"feasible: {a} {box[0]:.3g}-{box[1]:.3g}, {b} {box[2]:.3g}-{box[3]:.3g}")
        else:
            title = "feasible region: empty"
        # The design range (where the models were fitted) as a dashed box:
        # anything outside it is extrapolation (paper 001 Figure 12's AV 1.1).
        ax.add_patch(plt.Rectangle((reference.low[a], reference.low[b]),
                                   reference.high[a] - reference.low[a],
                                   reference.high[b] - reference.low[b],
                                   fill=False, ls="--", color="grey", lw=1))
        ax.set_xlabel(label(reference, a))
        ax.set_ylabel(label(reference, b))
        fixed_text = ", ".join(f"{k} = {v:g}" for k, v in fixed.items())
        ax.set_title(f"Optimisation region ({fixed_text})\n{title}", fontsize=10)
        fig.tight_layout()
        path = os.path.join(args.out_dir, "optimisation_region.png")
        fig.savefig(path, dpi=150)
        plt.close(fig)
        print(f"wrote {path}: {title}")
    elif constraints:
        print(f"optimisation plot skipped: {len(free)} free factors (fix all but two)",
              file=sys.stderr)

    # Figures 10-11: response surfaces over each pair of factors.
    for model in models:
        for a, b in itertools.combinations(factors, 2):
            grid_a = np.linspace(model.low[a], model.high[a], 61)
            grid_b = np.linspace(model.low[b], model.high[b], 61)
            mesh_a, mesh_b = np.meshgrid(grid_a, grid_b)
            actual = {a: mesh_a, b: mesh_b}
            others = []
            for name in factors:
                if name in (a, b):
                    continue
                value = fixed.get(name, 0.5 * (model.low[name] + model.high[name]))
                actual[name] = np.full_like(mesh_a, value)
                others.append(f"{name} = {value:g}")
            value = model.predict(actual)
            fig = plt.figure(figsize=(6.0, 4.8))
            ax = fig.add_subplot(projection="3d")
            ax.plot_surface(mesh_a, mesh_b, value, cmap="viridis", linewidth=0, antialiased=True)
            ax.contour(mesh_a, mesh_b, value, zdir="z", offset=value.min(), cmap="viridis")
            ax.set_xlabel(label(model, a))
            ax.set_ylabel(label(model, b))
            ax.set_zlabel(model.response)
            ax.set_title(f"{model.response} ({', '.join(others)})", fontsize=10)
            fig.tight_layout()
            path = os.path.join(args.out_dir, f"surface_{model.response}_{a}_{b}.png")
            fig.savefig(path, dpi=130)
            plt.close(fig)
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
