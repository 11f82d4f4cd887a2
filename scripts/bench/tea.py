"""TEA solves: the closed-form root on the volume manifold against the IPOPT NLP, same run.

    python -m scripts.bench.tea [--repeat 2000] [--no-ipopt]

For a few (k, w) of the paper's range: median wall time of a call of the function
``solve_tea`` (its input checks, the cached model and the Solution included), of
``TEAModel.solve`` (the default, :mod:`xec_nlp.solve.manifold`) and of
``TEAModel(method="ipopt")`` (the previous path: a 400-point grid, then IPOPT on
three variables), the manifold's ratio to IPOPT, the iterations of each, and the
largest difference in h and U between them.  ``--no-ipopt`` leaves the IPOPT
columns out (the per-call figures alone, for ``scripts/bench_against.py``).
"""
import argparse

import xec_nlp

from scripts._shared import timed

CASES = ((0.1, 1.95), (1.0, 1.95), (10.0, 1.95), (200.0, 1.95), (1.0, 0.5), (1e4, 1.0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=2000)
    ap.add_argument("--no-ipopt", action="store_true", help="time the manifold solves only")
    args = ap.parse_args()
    fast = xec_nlp.TEAModel()
    xec_nlp.solve_tea(1.0, 1.95)  # the cached model built outside the timing
    if args.no_ipopt:
        print("| k | w | solve_tea [us] | manifold [us] | iterations |")
        print("|---|---|---|---|---|")
    else:
        slow = xec_nlp.TEAModel(method="ipopt")
        slow.solve(1.0, 1.95)  # build the NLP outside the timing
        print("| k | w | solve_tea [us] | manifold [us] | iterations | IPOPT [us] | iterations | "
              "ratio | abs dh | abs dU |")
        print("|---|---|---|---|---|---|---|---|---|---|")
    for k, w in CASES:
        _, tc = timed(lambda: xec_nlp.solve_tea(k, w), args.repeat)
        a, ta = timed(lambda: fast.solve(k, w), args.repeat)
        row = f"| {k:g} | {w:g} | {1e6 * tc:.1f} | {1e6 * ta:.1f} | {a.iterations} |"
        if not args.no_ipopt:
            b, tb = timed(lambda: slow.solve(k, w), max(args.repeat // 20, 5))
            row += (f" {1e6 * tb:.0f} | {b.iterations} | {tb / ta:.0f}x | {abs(a.h - b.h):.1e} | "
                    f"{abs(a.energy - b.energy):.1e} |")
        print(row, flush=True)


if __name__ == "__main__":
    main()
