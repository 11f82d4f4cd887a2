"""Benchmark of the paper's default sweep exactly as users call it.

``xec_nlp.continuation(ks, w=1.95, n=200)`` with the ks of ``xec-sweep``'s default
(40 values of k log-spaced over 0.1-200), through the top-level public API only
(``scripts/bench_against.py`` runs this script on releases that predate the
``analyse`` package).  The first call of a process builds the cached model; it is
timed on its own (``first``), then the same call is timed ``--repeat`` times
(``warm``: median).  Prints the walls, the iterations summed over the points, the
solver time the Solutions report (sum of their ``wall_time``), the branch checks
run and skipped where the Sweep says, and the energies' sum (the same answers give
the same sum to the digits printed).

    python -m scripts.bench.default_sweep [--repeat 5] [--check-branches on|off] [--profile]

``--check-branches`` passes ``check_branches=`` (a release without it fails); by
default the call is left as users write it.  ``--profile`` passes
``solver=xec_nlp.XECModel(n=200)`` (built in the first call), the full profile at
every k, as the default was before ``method="auto"`` (the meniscus at k >= 30).
"""
import argparse
import statistics
import time

import numpy as np

import xec_nlp


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--check-branches", choices=("on", "off"), default=None)
    ap.add_argument("--profile", action="store_true", help="solver=XECModel(n=200)")
    args = ap.parse_args()
    ks = np.geomspace(0.1, 200, 40)
    kwargs = {} if args.check_branches is None else {"check_branches": args.check_branches == "on"}
    t0 = time.perf_counter()
    if args.profile:
        kwargs["solver"] = xec_nlp.XECModel(n=200)
    build = time.perf_counter() - t0

    def call():
        t0 = time.perf_counter()
        sweep = xec_nlp.continuation(ks, w=1.95, n=200, **kwargs)
        return sweep, time.perf_counter() - t0

    sweep, first = call()
    first += build
    walls = []
    for _ in range(args.repeat):
        sweep, wall = call()
        walls.append(wall)
    its = sum(s.iterations for s in sweep)
    solver = sum(s.wall_time for s in sweep)
    energy = sum(s.energy for s in sweep)
    checks = getattr(sweep, "cold_checks", "-")
    skipped = getattr(sweep, "checks_skipped", "-")
    check_time = getattr(sweep, "check_time", None)
    check_time = "-" if check_time is None else f"{check_time:.3f}"
    print("| first call [s] | warm call, median [s] | iterations | solver time [s] "
          "| checks run | checks skipped | check time [s] | sum U | all ok |")
    print("|---|---|---|---|---|---|---|---|---|")
    print(f"| {first:.3f} | {statistics.median(walls):.3f} | {its} | {solver:.3f} | {checks} "
          f"| {skipped} | {check_time} | {energy:.10f} | {sweep.all_succeeded} |")


if __name__ == "__main__":
    main()
