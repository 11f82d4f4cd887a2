"""TEA solves: the closed-form root on the volume manifold against the IPOPT NLP, same run.

    python -m scripts.bench.tea [--repeat 2000]

For a few (k, w) of the paper's range: median wall time of ``solve_tea`` (the
default, :mod:`xec_nlp.solve.manifold`) and of ``TEAModel(method="ipopt")`` (the previous
path: a 400-point grid, then IPOPT on three variables), their ratio, the
iterations of each, and the largest difference in h and U between them.
"""
import argparse

import xec_nlp

from scripts._shared import timed

CASES = ((0.1, 1.95), (1.0, 1.95), (10.0, 1.95), (200.0, 1.95), (1.0, 0.5), (1e4, 1.0))




def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=2000)
    args = ap.parse_args()
    fast, slow = xec_nlp.TEAModel(), xec_nlp.TEAModel(method="ipopt")
    slow.solve(1.0, 1.95)  # build the NLP outside the timing
    print("| k | w | manifold [us] | iterations | IPOPT [us] | iterations | ratio | abs dh | abs dU |")
    print("|---|---|---|---|---|---|---|---|---|")
    for k, w in CASES:
        a, ta = timed(lambda: fast.solve(k, w), args.repeat)
        b, tb = timed(lambda: slow.solve(k, w), max(args.repeat // 20, 5))
        print(f"| {k:g} | {w:g} | {1e6 * ta:.1f} | {a.iterations} | {1e6 * tb:.0f} | {b.iterations} | "
              f"{tb / ta:.0f}x | {abs(a.h - b.h):.1e} | {abs(a.energy - b.energy):.1e} |")


if __name__ == "__main__":
    main()
