"""What continuation's branch checks cost and what they catch.

Each walk runs three ways: without checks (``check_branches=False``), with the
default checks (a cold solve only where a step is in doubt,
``xec_nlp.analyse.continuation._doubt``), and checking every step whose foot the
full profile does not resolve (the rule before, the same code with
``FEW_FOOT_VERTICES`` set beyond any foot).

1. Cost, on the paper's sweep (40 k over 0.1-200, w = 1.95) on the full-profile
   model at n = 200, where k >= 62 has an unresolved foot: wall time (median of
   ``--repeat``), checks run and skipped, their time.
2. Catch, on walks near complete wetting (k over 30-1e4, 16 points, w = 1.99 and
   1.999, n = 50, 200, 400, from the middle and from the stiff end, and the test's
   walk): every point is also solved cold; a point *missed* ends above the cold
   solve (by more than 1e-9 relative: the walk stayed on a higher minimum), a note
   *missed* is a point 1e-6 away from the cold solve without a note saying so.

    python -m scripts.bench.branch_checks [--repeat 5] [--no-catch]

Uses this checkout's internals (``bench_against.py`` cannot run it on old releases).
"""
import argparse
import contextlib
import statistics
import time

import numpy as np

import xec_nlp
from xec_nlp.analyse import continuation as walk_module
from xec_nlp.analyse.continuation import continuation


@contextlib.contextmanager
def every_unresolved_step():
    """The rule before: every step whose foot is not resolved is checked."""
    saved = walk_module.FEW_FOOT_VERTICES
    walk_module.FEW_FOOT_VERTICES = 10 ** 9
    try:
        yield
    finally:
        walk_module.FEW_FOOT_VERTICES = saved


MODES = {"off": (False, contextlib.nullcontext), "doubt (default)": (True, contextlib.nullcontext),
         "every unresolved step": (True, every_unresolved_step)}


def run(mode, ks, **kwargs):
    check, context = MODES[mode]
    with context():
        t0 = time.perf_counter()
        sweep = continuation(ks, check_branches=check, **kwargs)
        return sweep, time.perf_counter() - t0


def cost(repeat):
    ks = np.geomspace(0.1, 200, 40)
    model = xec_nlp.XECModel(n=200)
    model.solve(1.0, 1.95)
    walls = {mode: [] for mode in MODES}
    last = {}
    for _ in range(repeat):
        for mode in MODES:
            last[mode], wall = run(mode, ks, w=1.95, solver=model)
            walls[mode].append(wall)
    print("Paper's sweep on XECModel(n=200), medians of", repeat)
    print()
    print("| checks | wall [s] | iterations | checks run | skipped | check time [s] "
          "| check iterations | sum U |")
    print("|---|---|---|---|---|---|---|---|")
    for mode, sweep in last.items():
        print(f"| {mode} | {statistics.median(walls[mode]):.3f} "
              f"| {sum(s.iterations for s in sweep)} | {sweep.cold_checks} "
              f"| {sweep.checks_skipped} | {sweep.check_time:.3f} | {sweep.check_iterations} "
              f"| {sum(s.energy for s in sweep):.10f} |")
    print()


def catch():
    ks = list(np.geomspace(30, 1e4, 16))
    cases = [(100, 1.995, list(np.geomspace(100, 3000, 8)), None)]
    cases += [(n, w, ks, start) for n in (50, 200, 400) for w in (1.99, 1.999)
              for start in (None, 1e4)]
    print("Walks near complete wetting (XECModel(n), b = 3k); missed: points left above the "
          "cold solve / points 1e-6 off it without a note")
    print()
    print("| n | w | k | start | unchecked: above cold | default: checks | missed | notes missed "
          "| every unresolved: checks | missed | notes missed |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    totals = np.zeros(5, dtype=int)
    for n, w, values, start in cases:
        model = xec_nlp.XECModel(n=n)
        cold = {k: model.solve(k, w, raise_on_failure=False) for k in values}
        row = []
        for mode in MODES:
            sweep, _ = run(mode, values, w=w, solver=model, start=start)
            above = notes = 0
            for sol in sweep:
                ref = cold[sol.params.k]
                if not ref.success:
                    continue
                gap = (sol.energy - ref.energy) / abs(ref.energy)
                above += gap > 1e-9
                notes += (abs(gap) > 1e-6
                          and not any("another minimum" in note for note in sol.notes))
            row.append((sweep.cold_checks, above, notes))
        (_, off_above, _), (c1, a1, n1), (c2, a2, n2) = row
        totals += (c1, a1, n1, c2, a2)
        print(f"| {n} | {w:g} | {values[0]:g}-{values[-1]:g} ({len(values)}) "
              f"| {'middle' if start is None else f'{start:g}'} | {off_above} | {c1} | {a1} | {n1} "
              f"| {c2} | {a2} | {n2} |", flush=True)
    print()
    print(f"Checks run: {totals[0]} by default against {totals[3]} on every unresolved step; "
          f"points left above the cold solve: {totals[1]} against {totals[4]}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-catch", action="store_true", help="only the cost table")
    args = ap.parse_args()
    cost(args.repeat)
    if not args.no_catch:
        catch()


if __name__ == "__main__":
    main()
