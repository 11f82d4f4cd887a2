"""Where Sneddon's exact-sphere elastic law parts from the paper's Hertz law (both at zero load).

    python -m scripts.reports.elastic_laws [--md docs/physics/generated/elastic_laws.md]

Prints a markdown table: cap height h and gel contact radius a of the TEA model and
of the XEC model (n = 200, b = 3k, each law's own continuation in k) at w = 1.95
for k = 0.1 to 1e6, and the relative difference of a.
"""
import argparse

import numpy as np

import xec_nlp
from scripts._shared import add_markdown_option, markdown_output

KS = (0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6)


def main(argv=None):
    args = add_markdown_option(argparse.ArgumentParser(description=__doc__.split("\n\n")[0]))
    args = args.parse_args(argv)
    with markdown_output(args.md, "scripts.reports.elastic_laws"):
        table()


def table():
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
        bound = "*" if any("sits at the bound" in n for n in ts.notes) else ""
        print(f"| {k:g} | {th.h:.4f} | {ts.h:.4f} | {th.a:.4f} | {ts.a:.4f}{bound} | {ts.a / th.a - 1:+.2e} "
              f"| {xh.h:.4f} | {xs.h:.4f} | {xh.a:.4f} | {xs.a:.4f} | {xh.foot_volume:.4f} "
              f"| {xs.foot_volume:.4f} |")
    print(f"\n(w = {w}, b = 3k; the relative excess of Sneddon's energy over Hertz's at the same a "
          f"is 4 a^2 / 7 + O(a^4): {4 / 7 * 0.1**2:.2e} at a = 0.1; * the TEA contact radius sits "
          "at the law's bound a = R0)")
    assert np.all(np.diff([s.a for s in xec["sneddon"].solutions]) < 0)


if __name__ == "__main__":
    main()
