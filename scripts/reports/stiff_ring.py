"""The stiff sphere at the paper's b = 3k: the solver against the fluid-ring asymptote.

    python -m scripts.reports.stiff_ring [--md docs/physics/generated/stiff_ring.md]

For k = 1e2 .. 1e7 (w = 1.95, b = 3k) the foot volume, the contact radius and the
energy of ``solve_xec`` (the default method: the meniscus, 50 segments, at these k)
against :func:`xec_nlp.model.limits.stiff_ring`, with the relative corrections over
the ring's width ``rho0*``, and the TEA (JKR) energy for comparison.
"""
import argparse

import xec_nlp
from xec_nlp.model import limits
from scripts._shared import add_markdown_option, markdown_output

KS = (1e2, 1e3, 1e4, 1e5, 1e6, 1e7)


def table(w=1.95, b_over_k=3.0):
    print("| k | dV | dV* | 1 - dV/dV* | over rho0* | rho0 | rho0* | U | U* | 1 - U/U* "
          "| U / U_TEA | a / a_JKR |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for k in KS:
        sol = xec_nlp.solve_xec(k, w, b=b_over_k * k)
        ring = limits.stiff_ring(k, w, b_over_k * k)
        tea = xec_nlp.solve_tea(k, w)
        gap = 1 - sol.foot_volume / ring["foot_volume"]
        print(f"| {k:g} | {sol.foot_volume:.4e} | {ring['foot_volume']:.4e} | {gap:+.3f} "
              f"| {gap / ring['contact_radius']:+.2f} | {sol.contact_radius:.4f} "
              f"| {ring['contact_radius']:.4f} | {sol.energy:.5e} | {ring['energy']:.5e} "
              f"| {1 - sol.energy / ring['energy']:+.3f} | {sol.energy / tea.energy:.2f} "
              f"| {sol.a / limits.jkr_contact_radius(k, w):.4f} |", flush=True)
    print(f"\n(w = {w}, b = {b_over_k:g} k; dV*, rho0*, U* of the ring asymptote, U* with the "
          "cap's JKR energy; solved by the default method, the meniscus at these k)")


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser(description=__doc__.split("\n\n")[0]))
    args = ap.parse_args(argv)
    with markdown_output(args.md, "scripts.reports.stiff_ring"):
        table()
    return 0


if __name__ == "__main__":
    main()
