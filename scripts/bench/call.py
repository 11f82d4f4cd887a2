"""What calling IPOPT costs besides IPOPT: ``CompiledNLP.run`` against a plain call.

    python -m scripts.bench.call [--ns 50 200 800] [--rounds 200]

``CompiledNLP.run`` hands the ``nlpsol`` NumPy arrays bound to a CasADi
``FunctionBuffer``; the plain call, ``solver(x0=..., p=..., ...)`` with NumPy
arguments and ``np.asarray`` of the results (what ``run`` did before), converts
eight arrays to ``DM`` and three back.  Both solve the same step of the default
sweep (from the solution at k = 1 to k = 1.2, w = 1.95) on the same step
solver, taking turns; once as IPOPT solves it, and once with ``max_iter = 0``
(IPOPT starts and stops, so what is left is the call).  Prints medians [ms].
"""
import argparse
import statistics
import time

import numpy as np

import xec_nlp
from xec_nlp.solve.outcome import param_vector
from xec_nlp.model.params import Params


def plain(compiled, x0, p, lam_g0, lam_x0):
    nlp = compiled.nlp
    res = compiled.solver(x0=x0, p=p, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg,
                          lam_g0=lam_g0, lam_x0=lam_x0)
    return {key: np.asarray(res[key], dtype=float).ravel() for key in ("x", "lam_g", "lam_x")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", type=int, nargs="+", default=[50, 200, 800])
    ap.add_argument("--rounds", type=int, default=200)
    args = ap.parse_args()
    print("| n | IPOPT iterations | run() [ms] | plain call [ms] | plain - run() [ms] |")
    print("|---|---|---|---|---|")
    for n in args.ns:
        for step in ({}, {"max_iter": 0}):
            model = xec_nlp.XECModel(n=n, step_options=step)
            start = model.solve(1.0, 1.95)
            model.solve(1.1, 1.95, warm_start=start, raise_on_failure=False)  # builds the step solver
            compiled = model._step
            p = param_vector(model.nlp, Params(k=1.2, w=1.95))
            calls = {"run": lambda: compiled.run(start.x, p, start.lam_g, start.lam_x),
                     "plain": lambda: plain(compiled, start.x, p, start.lam_g, start.lam_x)}
            times = {name: [] for name in calls}
            rounds = max(10, args.rounds // (1 if step else 10))
            for _ in range(rounds):
                for name, call in calls.items():
                    t0 = time.perf_counter()
                    call()
                    times[name].append(time.perf_counter() - t0)
            ran = calls["run"]()
            assert np.array_equal(ran["x"], calls["plain"]()["x"])   # the same solve
            its = ran["iterations"]
            a, b = (1e3 * statistics.median(times[name]) for name in ("run", "plain"))
            print(f"| {n} | {its} | {a:.3f} | {b:.3f} | {b - a:.3f} |", flush=True)


if __name__ == "__main__":
    main()
