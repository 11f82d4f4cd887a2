"""The meniscus-only method against the full profile: error against the continuum
reference and time, then robustness on the stability grid.

    python -m scripts.reports.meniscus_convergence [--grid] [--paper] [--small-foot]

Part 1: at k = 1, 10, 100 (w = 1.95, b = 3k) the relative error in U of
``solve_xec(method="meniscus")`` for n = 12 .. 400 meniscus segments and of the
full profile for n = 25 .. 1600, against ``solve_reference(tol=1e-13)``, with the
cold-solve time (median of 3, model built beforehand) and a warm step's time
(from the solution at k / 1.2).
Part 2 (``--grid``): the 270 cases k in [1e-3, 1e5], w in {0.2 .. 1.999},
b/k in {0.1 .. 1e5} at n = 50: how many converge, and how far their energies are
from the full profile at n = 400.
Part 3 (``--paper``): the paper's range, 40 k over 0.1-200 at w = 1, 1.5, 1.95,
b = 3k, meniscus at n = 50 against the full profile at n = 1600.
Part 4 (``--small-foot``): k = 1000, w = 1.95, b = 1e8 (a foot of 2.5e-5 R0^3),
both methods as their meshes grow.
"""
import argparse

import numpy as np

import xec_nlp
from xec_nlp.solve.meniscus_model import MeniscusModel
from xec_nlp.analyse.reference import solve_reference

from scripts._shared import timed




def convergence():
    print("| k | method | n | rel. error U | cold solve [ms] | warm step [ms] |")
    print("|---|---|---|---|---|---|")
    for k in (1.0, 10.0, 100.0):
        ref = solve_reference(k, 1.95, tol=1e-13)
        rows = [("meniscus", n, MeniscusModel(n=n)) for n in (12, 25, 50, 100, 200, 400)]
        rows += [("profile", n, xec_nlp.XECModel(n=n)) for n in (25, 100, 400, 1600)]
        for name, n, model in rows:
            before = model.solve(k / 1.2, 1.95)
            sol, t_cold = timed(lambda: model.solve(k, 1.95))
            _, t_warm = timed(lambda: model.solve(k, 1.95, warm_start=before))
            err = abs(sol.energy - ref.energy) / abs(ref.energy)
            print(f"| {k:g} | {name} | {n} | {err:.1e} | {1e3 * t_cold:.1f} | {1e3 * t_warm:.1f} |",
                  flush=True)


def grid():
    model = MeniscusModel(n=50)
    fails, diffs = [], []
    for k in (1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5):
        for w in (0.2, 0.5, 1.0, 1.5, 1.95, 1.999):
            for bk in (0.1, 1.0, 10.0, 1e3, 1e5):
                sol = model.solve(k, w, b=bk * k, raise_on_failure=False)
                if not sol.success:
                    fails.append((k, w, bk, sol.status))
                    continue
                full = xec_nlp.solve_xec(k, w, b=bk * k, n=400, raise_on_failure=False)
                diffs.append(((sol.energy - full.energy) / max(1.0, abs(full.energy)), k, w, bk))
    d = np.array([x[0] for x in diffs])
    print(f"\n270 cases at n = 50: {len(diffs)} converged, {len(fails)} did not")
    print("not converged (k, w, b/k):", ", ".join(f"({k:g}, {w:g}, {bk:g})" for k, w, bk, _ in fails))
    print(f"(U_meniscus - U_profile,400) / max(1, |U|): median {np.median(d):.1e}, "
          f"min {d.min():.1e}, max {d.max():.1e}")
    big = sorted(diffs, key=lambda x: -abs(x[0]))[:5]
    print("largest:", "; ".join(f"{x[0]:+.1e} at k={x[1]:g}, w={x[2]:g}, b/k={x[3]:g}" for x in big))


def paper():
    model = MeniscusModel(n=50)
    for w in (1.0, 1.5, 1.95):
        diffs, fails = [], 0
        for k in np.geomspace(0.1, 200, 40):
            sol = model.solve(k, w, raise_on_failure=False)
            if not sol.success:
                fails += 1
                continue
            full = xec_nlp.solve_xec(k, w, n=1600)
            diffs.append((sol.energy - full.energy) / abs(full.energy))
        print(f"\npaper range, w = {w:g}: {fails} of 40 did not converge; (U_meniscus,50 - "
              f"U_profile,1600) / |U| from {min(diffs):.1e} to {max(diffs):.1e}")


def small_foot():
    k, w, b = 1000.0, 1.95, 1e8
    print("\nk = 1000, w = 1.95, b = 1e8:")
    for n in (400, 1600, 3200):
        sol = xec_nlp.solve_xec(k, w, b=b, n=n)
        print(f"  profile  n = {n:4d}: U = {sol.energy:.10f}, dV = {sol.foot_volume:.4e}")
    for n in (25, 50, 100, 200):
        sol = MeniscusModel(n=n).solve(k, w, b=b)
        print(f"  meniscus n = {n:4d}: U = {sol.energy:.10f}, dV = {sol.foot_volume:.4e}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--grid", action="store_true", help="also the 270-case robustness grid")
    ap.add_argument("--paper", action="store_true", help="also the paper's range")
    ap.add_argument("--small-foot", action="store_true", help="also one tiny foot")
    args = ap.parse_args()
    convergence()
    if args.grid:
        grid()
    if args.paper:
        paper()
    if args.small_foot:
        small_foot()


if __name__ == "__main__":
    main()
