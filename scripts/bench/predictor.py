"""How far along the secant a continuation's predictor should step.

    python -m scripts.bench.predictor [--ns 50 200 800] [--fractions 1 0.75 0.5 0.25 0]
                                [--meniscus] [--step-mu-init 1e-9 1e-12]
                                [--step-options '{"recalc_y": "yes"}' ...]

40-point k-sweeps over 0.1-200 (the paper's range) at five (w, b/k) cases, each
walked with the predictor taking a fraction of the secant step (1: the full
secant, the default up to commit 717f746; 0: the last solution
itself), same model, same run.  Per case and fraction: the mean and largest
IPOPT iterations of the warm steps (the cold first point left out; iteration
counts do not depend on the machine's load), the solver time of the warm steps
and the largest energy difference from the case's first walk (the first
fraction with the first step options; every walk must find the same minima).  ``--meniscus`` walks ``MeniscusModel(n)`` instead
(n = 25 and 50 unless ``--ns`` is given).  ``--step-mu-init`` repeats every
row with IPOPT's initial barrier parameter of the steps set to each value
(``XECModel(step_options={"mu_init": ...})``; the default is
``xec_nlp.solve.ipopt.STEP_OPTIONS``); ``--step-options`` does the same with whole
JSON objects of step options.
"""
import argparse
import json

import numpy as np

import xec_nlp
from xec_nlp.analyse.continuation import continuation
from xec_nlp.solve.meniscus_model import MeniscusModel

CASES = [(1.95, 3.0), (1.5, 3.0), (1.0, 3.0), (0.5, 3.0), (1.95, 100.0)]


def row(model, ks, w, b_over_k, fractions):
    """Cells "mean / max (time)" per fraction, and the energies of each walk."""
    cells, energies = [], []
    for f in fractions:
        sweep = continuation(ks, w=w, b_over_k=b_over_k, solver=model, predictor=f)
        warm = [s for i, s in enumerate(sweep) if i != sweep.start]  # cold start left out
        its = np.array([s.iterations for s in warm])
        fail = "" if sweep.all_succeeded else f", {sum(not s.success for s in sweep)} failed"
        cells.append(f"{its.mean():.2f} / {its.max()} ({sum(s.wall_time for s in warm):.2f}{fail})")
        energies.append(np.array([s.energy for s in sweep]))
    return cells, energies


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", type=int, nargs="+")
    ap.add_argument("--fractions", type=float, nargs="+", default=[1.0, 0.75, 0.5, 0.25, 0.0])
    ap.add_argument("--nk", type=int, default=40)
    ap.add_argument("--meniscus", action="store_true")
    ap.add_argument("--step-mu-init", type=float, nargs="+", default=[])
    ap.add_argument("--step-options", type=json.loads, nargs="+", default=[],
                    help="JSON objects of IPOPT step options")
    args = ap.parse_args()
    steps = [{"mu_init": mu} for mu in args.step_mu_init] + args.step_options or [None]
    if args.meniscus and steps != [None]:
        ap.error("step options belong to the full-profile XECModel, not to --meniscus")
    ns = args.ns or ([25, 50] if args.meniscus else [50, 200, 800])
    ks = np.geomspace(0.1, 200, args.nk)
    head = " | ".join(f"f = {f:g}" for f in args.fractions)
    print("warm-step iterations, mean / max (warm-step solver time [s]); "
          "f: fraction of the secant step")
    print()
    print(f"| model | n | step options | w | b/k | {head} | max abs dU |")
    print("|" + "---|" * (6 + len(args.fractions)))
    reference = {}   # (n, w, b/k) -> energies of the first walk: first fraction, first options
    for n, step in [(n, step) for n in ns for step in steps]:
        if args.meniscus:
            model, name, mu_text = MeniscusModel(n), "meniscus", "-"
        else:
            model = xec_nlp.XECModel(n=n, step_options=step)
            name, mu_text = "profile", json.dumps(model.step_options)
        model.solve(1.0, 1.95)  # build outside the timed walks
        for w, b_over_k in CASES:
            cells, energies = row(model, ks, w, b_over_k, args.fractions)
            first = reference.setdefault((n, w, b_over_k), energies[0])
            dev = max(np.max(np.abs(e - first)) for e in energies)
            print(f"| {name} | {n} | {mu_text} | {w:g} | {b_over_k:g} | {' | '.join(cells)} "
                  f"| {dev:.1e} |", flush=True)


if __name__ == "__main__":
    main()
