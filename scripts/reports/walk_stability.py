"""Continuation on stiff and extreme cases: walks against cold solves.

    python -m scripts.reports.walk_stability [--ns 100 400] [--per-decade 1] [--check-n 1600]
                                     [--ks K..] [--ws W..] [--bk B..] [--method profile|auto]
                                     [--step-options JSON] [--out DIR]

The stability grid's k values (1e-3 .. 1e5, a decade a step; ``--per-decade N``
walks N steps a decade and compares at the decades) walked by continuation at
every w in {0.2, 0.5, 1, 1.5, 1.95, 1.999} and b/k in {0.1, 1, 10, 1e3, 1e5},
each decade point also solved cold, on the same model.  Both
are converged KKT points; where their energies differ by more than 1e-6
(relative to max(1, |U|)) the two found different local minima of the
discretised problem, and the point is solved cold again on a ``--check-n``
mesh to see which of the two is nearer the mesh-converged answer.  Prints a
summary per n and the differing cases; writes walks.csv (incrementally) when
``--out`` is given.  ``--step-options`` (a JSON object) gives the walks'
models IPOPT options for their steps (``XECModel(step_options=...)``).  ``--ks``
(the decades' ends of the walk), ``--ws`` and ``--bk`` replace the grid (the walks near
complete wetting of the accuracy page:
``--ks 30 300 3000 --per-decade 5 --ws 1.99 1.995 1.999 --bk 3``);
``--method auto`` walks the default model (the meniscus at large k) instead of the
full profile.  The summary counts the steps continuation checked against a cold solve
(a jump from its secant prediction) and those it noted as on another minimum.
"""
import argparse
import csv
import json
import os

import numpy as np

import xec_nlp
from xec_nlp.analyse.continuation import continuation
from xec_nlp.solve.auto_model import AutoXECModel

KS = [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5]
WS = [0.2, 0.5, 1.0, 1.5, 1.95, 1.999]
BK = [0.1, 1.0, 10.0, 1e3, 1e5]
FIELDS = ["n", "k", "w", "b_over_k", "walk_success", "cold_success", "walk_energy",
          "cold_energy", "rel_diff", "walk_contact_radius", "cold_contact_radius",
          "walk_iterations", "cold_iterations"]


def rel(a, b):
    return (a - b) / max(1.0, abs(b))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", type=int, nargs="+", default=[100, 400])
    ap.add_argument("--per-decade", type=int, default=1)
    ap.add_argument("--check-n", type=int, default=1600)
    ap.add_argument("--step-options", type=json.loads, default={},
                    help="JSON object of IPOPT step options of the walks")
    ap.add_argument("--ks", type=float, nargs="+", default=KS,
                    help="the walk's values of k at which it is compared (log-spaced)")
    ap.add_argument("--ws", type=float, nargs="+", default=WS)
    ap.add_argument("--bk", type=float, nargs="+", default=BK, help="values of b/k")
    ap.add_argument("--method", choices=("profile", "auto"), default="profile")
    ap.add_argument("--out")
    args = ap.parse_args()
    if args.method == "auto" and args.step_options:
        ap.error("--step-options are the full profile model's: not with --method auto")
    writer = None
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        fh = open(os.path.join(args.out, "walks.csv"), "w", newline="")
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        writer.writeheader()
    check = xec_nlp.XECModel(n=args.check_n)
    ks = sorted(args.ks)
    walk_ks = np.geomspace(ks[0], ks[-1], (len(ks) - 1) * args.per_decade + 1)
    walk_ks[::args.per_decade] = ks  # the compared values exactly
    summary, differing = [], []
    for n in args.ns:
        model = (xec_nlp.XECModel(n=n, step_options=args.step_options) if args.method == "profile"
                 else AutoXECModel(n=n))
        rows, checks, noted = [], 0, 0
        for w in args.ws:
            for bk in args.bk:
                walk = continuation(walk_ks, w=w, b_over_k=bk, solver=model)
                checks += walk.cold_checks
                noted += sum(any("another minimum" in note for note in sol.notes) for sol in walk)
                for sol in list(walk)[::args.per_decade]:
                    k = sol.params.k
                    cold = model.solve(k, w, b=bk * k, raise_on_failure=False)
                    row = {"n": n, "k": k, "w": w, "b_over_k": bk, "walk_success": sol.success,
                           "cold_success": cold.success, "walk_energy": sol.energy,
                           "cold_energy": cold.energy, "rel_diff": rel(sol.energy, cold.energy),
                           "walk_contact_radius": sol.contact_radius,
                           "cold_contact_radius": cold.contact_radius,
                           "walk_iterations": sol.iterations, "cold_iterations": cold.iterations}
                    rows.append(row)
                    if writer:
                        writer.writerow(row)
                        fh.flush()
        both = [r for r in rows if r["walk_success"] and r["cold_success"]]
        apart = [r for r in both if abs(r["rel_diff"]) > 1e-6]
        summary.append((n, len(rows), sum(r["walk_success"] for r in rows),
                        max(abs(r["rel_diff"]) for r in both), len(apart),
                        sum(r["rel_diff"] < 0 for r in apart), checks, noted))
        differing += apart
    print(f"{args.method} model; k {ks[0]:g}..{ks[-1]:g}, {args.per_decade} step(s) between "
          f"compared values; w {args.ws}; b/k {args.bk}\n")
    print("| n | points | walk converged | max rel. diff walk - cold | points > 1e-6 apart "
          "| of them walk lower | steps checked cold | noted on another minimum |")
    print("|---|---|---|---|---|---|---|---|")
    for n, total, ok, worst, count, lower, checks, noted in summary:
        print(f"| {n} | {total} | {ok} | {worst:.1e} | {count} | {lower} | {checks} | {noted} |")
    if not differing:
        return
    print(f"\nPoints > 1e-6 apart, with a cold solve at n = {args.check_n}:\n")
    print(f"| n | k | w | b/k | U walk | U cold | U (n = {args.check_n}) | nearer | "
          "contact radius walk / cold / check |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in differing:
        ref = check.solve(r["k"], r["w"], b=r["b_over_k"] * r["k"], raise_on_failure=False)
        nearer = ("walk" if abs(r["walk_energy"] - ref.energy) < abs(r["cold_energy"] - ref.energy)
                  else "cold")
        print(f"| {r['n']} | {r['k']:g} | {r['w']:g} | {r['b_over_k']:g} | {r['walk_energy']:.6f} "
              f"| {r['cold_energy']:.6f} | {ref.energy:.6f} | {nearer} "
              f"| {r['walk_contact_radius']:.4f} / {r['cold_contact_radius']:.4f} / "
              f"{ref.contact_radius:.4f} |", flush=True)


if __name__ == "__main__":
    main()
