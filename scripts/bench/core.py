"""Benchmark of single cold XEC solves against mesh size.

For n in {50, 100, 200, 400, 800, 1600} at k = 1 and k = 10 (w = 1.95, s = 1,
b = 3k) prints cold-solve wall time (median of --repeat runs, model already
built), IPOPT iterations (all stages), time per iteration and the error of U
against the continuum reference (meniscus shooting, xec_nlp.analyse.reference).

    python -m scripts.bench.core [--repeat 5]
"""
import argparse
import statistics
import time

import numpy as np

import xec_nlp
from xec_nlp.analyse.reference import solve_reference

NS = (50, 100, 200, 400, 800, 1600)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ns", type=int, nargs="+", default=list(NS))
    args = ap.parse_args()
    refs = {k: solve_reference(k, 1.95) for k in (1.0, 10.0)}
    print("| k | n | cold solve [ms] | iterations | ms / iteration | abs(U - U_ref) | rel. error |")
    print("|---|---|---|---|---|---|---|")
    per_it = {k: [] for k in refs}
    for k, ref in refs.items():
        for n in args.ns:
            model = xec_nlp.XECModel(n=n)
            model.solve(k, 1.95)  # builds the NLP and the solvers
            times, sol = [], None
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                sol = model.solve(k, 1.95)
                times.append(time.perf_counter() - t0)
            t = statistics.median(times)
            per_it[k].append(t / sol.iterations)
            err = abs(sol.energy - ref.energy)
            print(f"| {k:g} | {n} | {1e3 * t:.1f} | {sol.iterations} | {1e3 * t / sol.iterations:.2f} "
                  f"| {err:.1e} | {err / abs(ref.energy):.1e} |", flush=True)
    ns = np.array(args.ns, dtype=float)
    for k, values in per_it.items():
        slope = np.polyfit(np.log(ns), np.log(values), 1)[0]
        print(f"\nk = {k:g}: time per iteration ~ n^{slope:.2f} over n = {args.ns[0]}..{args.ns[-1]}")


if __name__ == "__main__":
    main()
