"""Benchmark of the default continuation sweep, warm against cold (issue #3).

The paper's sweep (w = 1.95, b = 3k, 40 k log-spaced over 0.1-200) at n = 200
and n = 800: total solver time (sum of per-point wall times, models built
beforehand), mean and max IPOPT iterations per point, for the continuation
(each point warm-started from its neighbour) and for independent cold solves
of the same points, in the same run.

    python scripts/bench_sweep.py
"""
import argparse
import time

import numpy as np

import xec_nlp
from xec_nlp.continuation import continuation


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", type=int, nargs="+", default=[200, 800])
    ap.add_argument("--nk", type=int, default=40)
    args = ap.parse_args()
    ks = np.geomspace(0.1, 200, args.nk)
    print("| n | mode | solver time [s] | wall [s] | mean it. | max it. | max it. of warm steps |")
    print("|---|---|---|---|---|---|---|")
    for n in args.ns:
        model = xec_nlp.XECModel(n=n)
        model.solve(1.0, 1.95)  # build once
        t0 = time.perf_counter()
        sweep = continuation(ks, solver=model)
        wall = time.perf_counter() - t0
        its = np.array([s.iterations for s in sweep])
        solver_time = sum(s.wall_time for s in sweep)
        start = int(np.argmax(its))
        warm_its = np.delete(its, start)
        print(f"| {n} | continuation | {solver_time:.3f} | {wall:.3f} | {its.mean():.1f} | {its.max()} "
              f"| {warm_its.max()} |", flush=True)
        t0 = time.perf_counter()
        cold = [model.solve(k, 1.95) for k in ks]
        wall = time.perf_counter() - t0
        its_c = np.array([s.iterations for s in cold])
        print(f"| {n} | cold | {sum(s.wall_time for s in cold):.3f} | {wall:.3f} | {its_c.mean():.1f} "
              f"| {its_c.max()} | - |", flush=True)
        dev = max(abs(a.energy - b.energy) for a, b in zip(sweep, cold))
        print(f"|   | max abs(U_warm - U_cold) | {dev:.1e} | | | | |")


if __name__ == "__main__":
    main()
