"""Time per IPOPT iteration against mesh size, with the fitted exponent.

For n = 25 .. 3200 (doubling), k = 1 and k = 10 (w = 1.95, b = 3k): a warm
solve at k from the solution at 1.05 k, all on the n-segment mesh (so every
iteration is a fine-mesh iteration), timed as the median of --repeat runs, and
the build time of the model (with its first cold solve).  "first step" is the
first warm solve of the model, which also builds its step solver (a second
``nlpsol`` on the same derivatives, see ``xec_nlp.solve.ipopt.STEP_OPTIONS``).
Prints a markdown table and the least-squares exponent of time per iteration
in n.

    python -m scripts.bench.scaling [--repeat 5]
"""
import argparse
import statistics
import time

import numpy as np

import xec_nlp


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", type=int, nargs="+", default=[25, 50, 100, 200, 400, 800, 1600, 3200])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    print("| n | build [s] | first step [s] | k | warm solve [ms] | iterations | ms / iteration |")
    print("|---|---|---|---|---|---|---|")
    per = {1.0: [], 10.0: []}
    for n in args.ns:
        t0 = time.perf_counter()
        model = xec_nlp.XECModel(n=n)
        model.solve(1.0, 1.95)
        build = time.perf_counter() - t0
        first = None
        for k in per:
            start = model.solve(1.05 * k, 1.95)
            if first is None:
                t1 = time.perf_counter()
                model.solve(k, 1.95, warm_start=start)
                first = time.perf_counter() - t1
            times, sol = [], None
            for _ in range(args.repeat):
                t1 = time.perf_counter()
                sol = model.solve(k, 1.95, warm_start=start)
                times.append(time.perf_counter() - t1)
            t = statistics.median(times)
            per[k].append(t / sol.iterations)
            print(f"| {n} | {build:.2f} | {first:.2f} | {k:g} | {1e3 * t:.1f} | {sol.iterations} "
                  f"| {1e3 * t / sol.iterations:.3f} |", flush=True)
    ns = np.array(args.ns, dtype=float)
    for k, values in per.items():
        slope = np.polyfit(np.log(ns), np.log(values), 1)[0]
        big = ns >= 200
        slope_big = np.polyfit(np.log(ns[big]), np.log(np.array(values)[big]), 1)[0]
        print(f"\nk = {k:g}: time per iteration ~ n^{slope:.2f} (n = {args.ns[0]}..{args.ns[-1]}), "
              f"n^{slope_big:.2f} for n >= 200")


if __name__ == "__main__":
    main()
