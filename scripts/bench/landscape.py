"""Timings of the landscape queries: one XEC eps-band at n = 200
(>= 40 constrained solves) and one sensitivity query (first, with the build of
the derivative functions, and repeated).

    python -m scripts.bench.landscape
"""
import statistics
import time

import xec_nlp
from xec_nlp.analyse import bands, landscape


def main():
    print("| query | k | first [s] | repeated, median of 3 (bands) or 5 [s] | constrained solves |")
    print("|---|---|---|---|---|")
    for k in (0.3, 3.0, 30.0):
        for eps in (0.01, 0.1):
            bands.energy_band(k, 1.95, eps=eps, n=200)  # builds the model and derivatives once
            times, band = [], None
            for _ in range(3):
                t0 = time.perf_counter()
                band = bands.energy_band(k, 1.95, eps=eps, n=200)
                times.append(time.perf_counter() - t0)
            print(f"| XEC band eps={eps:g} | {k:g} | - | {statistics.median(times):.2f} | {band.solves} |",
                  flush=True)
    model = xec_nlp.XECModel(n=200)
    for k in (0.3, 3.0, 30.0):
        sol = model.solve(k, 1.95)
        t0 = time.perf_counter()
        landscape.sensitivity(sol, model)
        first = time.perf_counter() - t0
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            landscape.sensitivity(sol, model)
            times.append(time.perf_counter() - t0)
        print(f"| sensitivity | {k:g} | {first:.3f} | {statistics.median(times):.3f} | - |", flush=True)


if __name__ == "__main__":
    main()
