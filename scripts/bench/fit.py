"""Benchmark of the profile library and of fits.

Builds the library 10 w (1.5..1.95) x 100 k (0.1..100) at n = 200 on a
2-worker process pool, then fits synthetic side views (R0 = 10-60 um, tilt up
to 2 degrees, 0.5 % noise, 2000 points) at (k, w) off the grid and prints the
time and the recovered values.

    python -m scripts.bench.fit [--n 200] [--workers 2]
"""
import argparse
import concurrent.futures
import time

import numpy as np

import xec_nlp
from xec_nlp.measure.fit import profile as fitting_fit
from xec_nlp.measure.fit import library as fitting
from xec_nlp.testing import synthetic as synthetic
def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--nk", type=int, default=100)
    ap.add_argument("--nw", type=int, default=10)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
        lib = fitting.build_library(np.geomspace(0.1, 100, args.nk), np.linspace(1.5, 1.95, args.nw),
                                    n=args.n, executor=pool)
    build = time.perf_counter() - t0
    print(f"library {args.nw} w x {args.nk} k at n = {args.n} on {args.workers} workers: {build:.1f} s "
          f"({int(lib.success.sum())}/{lib.success.size} converged)")
    model = xec_nlp.XECModel(n=args.n)
    model.solve(1.0, 1.7)
    lib.curves()
    rng = np.random.default_rng(7)
    print("| true k | true w | fit k | fit w | k error | w error | R0 error | library node (k, w) | fit time [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for k, w in [(0.3, 1.55), (0.8, 1.93), (2.7, 1.66), (7.5, 1.87), (18.0, 1.6), (48.0, 1.78)]:
        sol = model.solve(k, w, b=lib.b_over_k * k)
        R0 = rng.uniform(10, 60)
        x, z = synthetic.synthetic_edge(sol.profile, R0=R0, tilt_deg=rng.uniform(-2, 2),
                                      shift=rng.uniform(-50, 50, 2), noise=0.005, rng=rng)
        t1 = time.perf_counter()
        fit = fitting_fit.fit_profile(x, z, lib, model=model)
        dt = time.perf_counter() - t1
        print(f"| {k:g} | {w:g} | {fit.k:.4g} | {fit.w:.4f} | {abs(fit.k - k) / k:.1%} | {abs(fit.w - w):.3f} | "
              f"{abs(fit.R0 - R0) / R0:.2%} | ({fit.library_k:.3g}, {fit.library_w:.3g}) | {dt:.2f} |", flush=True)


if __name__ == "__main__":
    main()
