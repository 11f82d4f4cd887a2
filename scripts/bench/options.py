"""Time IPOPT option sets against the current defaults, interleaved in one process.

    python -m scripts.bench.options [--n 200] [--rounds 7] [--step] \
        '{"mumps_scaling": 77, "mumps_permuting_scaling": 7}' ...

Each argument is a JSON object of IPOPT options given to ``XECModel(n, **options)``
(every stage), or with ``--step`` to ``XECModel(n, step_options=...)`` (only the
solves started from another solution); ``{}``, the current defaults, always
comes first.  On the paper's
default sweep (w = 1.95, b = 3k, 40 k over 0.1-200, solved once by continuation
for the starts) it times 11 warm steps (from the neighbouring solution, up and
down the sweep) and 6 cold solves per model and round, the models taking turns
within each round so all see the same machine load; prints the medians over the
rounds, the iterations, and the largest energy difference from the defaults.
Robustness is the stability grid's job (``scripts/reports/stability.py --option``).
"""
import argparse
import json
import statistics

import numpy as np

import xec_nlp
from xec_nlp.analyse.continuation import continuation


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("options", nargs="*", help="JSON objects of IPOPT options")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--step", action="store_true", help="the options are step options")
    args = ap.parse_args()
    sets = [{}] + [json.loads(text) for text in args.options]
    ks = np.geomspace(0.1, 200, 40)
    sweep = continuation(ks, solver=xec_nlp.XECModel(n=args.n))
    steps = [(sweep[i - 1], ks[i]) for i in range(21, 40, 3)]
    steps += [(sweep[i + 1], ks[i]) for i in range(2, 18, 4)]
    colds = [k for _, k in steps[::2]]
    models = []
    for options in sets:
        model = (xec_nlp.XECModel(n=args.n, step_options=options) if args.step
                 else xec_nlp.XECModel(n=args.n, **options))
        model.solve(ks[20], 1.95, warm_start=sweep[19])  # builds every solver it uses
        models.append(model)
    warm_t = [[] for _ in models]
    cold_t = [[] for _ in models]
    iterations = [[0, 0] for _ in models]
    energies = [[] for _ in models]
    for r in range(args.rounds):
        for i, model in enumerate(models):
            warm = [model.solve(k, 1.95, warm_start=ws) for ws, k in steps]
            cold = [model.solve(k, 1.95) for k in colds]
            warm_t[i].append(sum(s.wall_time for s in warm))
            cold_t[i].append(sum(s.wall_time for s in cold))
            if r == 0:
                iterations[i] = [sum(s.iterations for s in warm), sum(s.iterations for s in cold)]
                energies[i] = [s.energy for s in warm + cold]
    kind = "step options" if args.step else "options"
    print(f"{kind}; n = {args.n}, {len(steps)} warm steps and {len(colds)} cold solves, "
          f"medians of {args.rounds} rounds\n")
    print("| options | warm steps [ms] | iterations | cold solves [ms] | iterations "
          "| vs defaults (warm, cold) | max abs dU |")
    print("|---|---|---|---|---|---|---|")
    base_w, base_c = statistics.median(warm_t[0]), statistics.median(cold_t[0])
    for i, options in enumerate(sets):
        w, c = statistics.median(warm_t[i]), statistics.median(cold_t[i])
        dev = float(np.max(np.abs(np.array(energies[i]) - np.array(energies[0]))))
        print(f"| `{json.dumps(options)}` | {1e3 * w:.1f} | {iterations[i][0]} | {1e3 * c:.1f} "
              f"| {iterations[i][1]} | {w / base_w:.2f}, {c / base_c:.2f} | {dev:.1e} |")


if __name__ == "__main__":
    main()
