#!/usr/bin/python3
"""Two sets of `seeddem doe fit --format json --out-dir DIR` fits side by side,
e.g. paper 001's Table 3 against the simulated one (postprocess/metering_table3_sim.py).

  /usr/bin/python3 postprocess/metering_fit_compare.py PAPER_DIR SIM_DIR \
      [--response QI_O MI_O QI_I MI_I] [--markdown]

Per response and term: the coded coefficient and its p-value in each fit,
and whether the term is significant (p < 0.05) in each; then R^2 and the
model F / p. Coded coefficients compare directly: each is the change of the
response (in points) from the centre to a face of the design.
"""
import argparse
import json
import os
import sys


def load(d, resp):
    path = os.path.join(d, f"fit_{resp}.json")
    if not os.path.exists(path):
        sys.exit(f"{path}: missing (run seeddem doe fit ... --format json --out-dir {d})")
    with open(path) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--response", nargs="+", default=["QI_O", "MI_O", "QI_I", "MI_I"])
    ap.add_argument("--labels", nargs=2, default=["paper", "sim"])
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    la, lb = args.labels
    agree_all = 0
    total = 0
    for resp in args.response:
        fa, fb = load(args.a, resp), load(args.b, resp)
        ta = {t["name"]: t for t in fa["terms"]}
        tb = {t["name"]: t for t in fb["terms"]}
        names = [t["name"] for t in fa["terms"]] + [n for n in tb if n not in ta]
        if args.markdown:
            print(f"\n{resp}: R^2 {la} {fa['r2']:.3f}, {lb} {fb['r2']:.3f}; model p {la} "
                  f"{fa['model']['p']:.2g}, {lb} {fb['model']['p']:.2g}\n")
            print(f"| term | {la} coef | {la} p | {lb} coef | {lb} p | both or neither significant |")
            print("|---|---|---|---|---|---|")
        else:
            print(f"\n{resp}  (R^2 {la} {fa['r2']:.3f}, {lb} {fb['r2']:.3f})")
            print(f"  {'term':8s} {la + ' coef':>10s} {'p':>8s}   {lb + ' coef':>10s} {'p':>8s}  agree")
        agree = 0
        for n in names:
            a, b = ta.get(n), tb.get(n)
            ca = f"{a['coef_coded']:.2f}" if a else "-"
            pa = f"{a['p']:.3g}" if a else "-"
            cb = f"{b['coef_coded']:.2f}" if b else "-"
            pb = f"{b['p']:.3g}" if b else "-"
            same = a is not None and b is not None and ((a["p"] < 0.05) == (b["p"] < 0.05))
            agree += same
            total += 1
            if args.markdown:
                print(f"| {n} | {ca} | {pa} | {cb} | {pb} | {'yes' if same else 'no'} |")
            else:
                print(f"  {n:8s} {ca:>10s} {pa:>8s}   {cb:>10s} {pb:>8s}  {'yes' if same else 'NO'}")
        agree_all += agree
        print(f"  significance agrees on {agree} of {len(names)} terms")
    print(f"\nall responses: significance (p < 0.05) agrees on {agree_all} of {total} terms")


if __name__ == "__main__":
    main()
