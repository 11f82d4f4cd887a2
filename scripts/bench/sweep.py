"""Benchmark of the default continuation sweep, warm against cold.

The paper's sweep (w = 1.95, b = 3k, 40 k log-spaced over 0.1-200) at n = 200
and n = 800: total solver time (sum of per-point wall times, models built
beforehand), mean and max IPOPT iterations per point, for the continuation
(each point warm-started from its neighbour) and for independent cold solves
of the same points, in the same run.  ``continuation, full secant`` is the
walk with the predictor's full secant step (``predictor=1.0``, the default
before the half step, see ``scripts/bench/predictor.py``).  The last column is the
ratio of the warm steps' solver time to the cold solves of the same points
(the walk's cold first point left out of both).

    python -m scripts.bench.sweep [--repeat 3]

With ``--repeat`` every walk and the cold solves run that many times in turn
and each time is the median (the machine's load moves single runs by 20 %).
"""
import argparse
import statistics
import time

import numpy as np

import xec_nlp
from xec_nlp.analyse.continuation import continuation


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", type=int, nargs="+", default=[200, 800])
    ap.add_argument("--nk", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    ks = np.geomspace(0.1, 200, args.nk)
    print("| n | mode | solver time [s] | wall [s] | mean it. | max it. | max it. of warm steps "
          "| warm steps / cold |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.ns:
        model = xec_nlp.XECModel(n=n)
        model.solve(1.0, 1.95)  # build once
        runs = {"continuation": [], "continuation, full secant": [], "cold": []}
        for _ in range(args.repeat):
            for mode in runs:
                t0 = time.perf_counter()
                if mode == "cold":
                    sols = [model.solve(k, 1.95) for k in ks]
                else:
                    sols = list(continuation(ks, solver=model,
                                             predictor=True if mode == "continuation" else 1.0))
                runs[mode].append((sols, time.perf_counter() - t0))
        # the point solved cold costs most (not Sweep.start: bench_against.py runs this
        # script on releases that predate it)
        start = int(np.argmax([s.iterations for s in runs["continuation"][0][0]]))
        cold_rest = statistics.median(sum(s.wall_time for i, s in enumerate(sols) if i != start)
                                      for sols, _ in runs["cold"])
        for mode, results in runs.items():
            sols = results[0][0]
            its = np.array([s.iterations for s in sols])
            solver_time = statistics.median(sum(s.wall_time for s in r) for r, _ in results)
            wall = statistics.median(w for _, w in results)
            if mode == "cold":
                print(f"| {n} | cold | {solver_time:.3f} | {wall:.3f} | {its.mean():.1f} "
                      f"| {its.max()} | - | - |", flush=True)
                continue
            warm = statistics.median(sum(s.wall_time for i, s in enumerate(r) if i != start)
                                     for r, _ in results)
            print(f"| {n} | {mode} | {solver_time:.3f} | {wall:.3f} | {its.mean():.1f} "
                  f"| {its.max()} | {np.delete(its, start).max()} | {warm / cold_rest:.2f} |",
                  flush=True)
        cold = runs["cold"][0][0]
        dev = max(abs(a.energy - b.energy) for mode in ("continuation", "continuation, full secant")
                  for a, b in zip(runs[mode][0][0], cold))
        print(f"|   | max abs(U_warm - U_cold) | {dev:.1e} | | | | | |")

if __name__ == "__main__":
    main()
