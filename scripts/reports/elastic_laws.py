"""Where Sneddon's exact-sphere elastic law parts from the paper's Hertz law.

    python -m scripts.reports.elastic_laws

Prints a markdown table (the README's): cap height h and gel contact radius a of
the TEA model and of the XEC model (n = 200, b = 3k, each law's own continuation
in k) at w = 1.95 for k = 0.1 to 1e6, and the relative difference of a.
"""
import numpy as np

import xec_nlp

KS = (0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6)


def main():
    w = 1.95
    tea = {law: xec_nlp.TEAModel(method="ipopt", elastic=law) for law in ("hertz", "sneddon")}
    xec = {law: xec_nlp.continuation(KS, w=w, n=200, solver=xec_nlp.XECModel(n=200, elastic=law))
           for law in ("hertz", "sneddon")}
    print("| k | TEA h, Hertz | TEA h, Sneddon | TEA a, Hertz | TEA a, Sneddon | a: Sneddon/Hertz - 1 "
          "| XEC h, Hertz | XEC h, Sneddon | XEC a, Hertz | XEC a, Sneddon | XEC dV, Hertz "
          "| XEC dV, Sneddon |")
    print("|" + "---|" * 13)
    for i, k in enumerate(KS):
        th, ts = tea["hertz"].solve(k, w), tea["sneddon"].solve(k, w)
        xh, xs = xec["hertz"].solutions[i], xec["sneddon"].solutions[i]
        assert all(s.success for s in (th, ts, xh, xs))
        print(f"| {k:g} | {th.h:.4f} | {ts.h:.4f} | {th.a:.4f} | {ts.a:.4f} | {ts.a / th.a - 1:+.2e} "
              f"| {xh.h:.4f} | {xs.h:.4f} | {xh.a:.4f} | {xs.a:.4f} | {xh.foot_volume:.4f} "
              f"| {xs.foot_volume:.4f} |")
    print(f"\n(w = {w}, b = 3k; the relative excess of Sneddon's energy over Hertz's at the same a "
          f"is 16 a^2 / 21 + O(a^4): {16 / 21 * 0.1**2:.2e} at a = 0.1)")
    assert np.all(np.diff([s.a for s in xec["sneddon"].solutions]) < 0)


if __name__ == "__main__":
    main()
