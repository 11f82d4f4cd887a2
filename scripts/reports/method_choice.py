"""Which transcription wins where: the full profile (uniform, and graded towards the contact
line) against the meniscus, at the default n = 200, w = 1.95, b = 3k.

    python -m scripts.reports.method_choice [--md docs/physics/generated/method_choice.md]

For each k: the vertices in the foot (off the cap's sphere) and the relative error
of U for ``XECModel(n=200)`` (uniform), ``XECModel(n=200, contact_power=2)`` and the
default ``solve_xec`` (``method="auto"``), against the meniscus method at 200
segments (within about 1e-11 of the continuum reference, docs: accuracy), and the
Young's-angle error of the free surface at the contact line.
"""
import argparse
import math

import xec_nlp
from xec_nlp.solve.outcome import foot_vertices
from scripts._shared import add_markdown_option, markdown_output

KS = (1e-3, 1e-2, 0.1, 1.0, 10.0, 30.0, 100.0, 1e3, 1e4, 1e5)


def table(w=1.95, n=200):
    young = math.degrees(math.acos(w - 1))
    models = {"uniform": xec_nlp.XECModel(n=n),
              "contact_power = 2": xec_nlp.XECModel(n=n, contact_power=2)}
    print("| k | " + " | ".join(f"{name}: foot vertices, rel. error U, angle error [deg]"
                                for name in models)
          + " | auto: method, foot vertices, rel. error U, angle error [deg] |")
    print("|---|" + "---|" * (len(models) + 1))
    for k in KS:
        ref = xec_nlp.MeniscusModel(n=200).solve(k, w).energy
        cells = []
        runs = [("", m.solve(k, w)) for m in models.values()]
        auto = xec_nlp.solve_xec(k, w, n=n)
        for tag, sol in runs + [(f"{auto.method}, ", auto)]:
            err = abs(sol.energy - ref) / abs(ref)
            angle = abs(math.degrees(sol.contact_angle_micro) - young)
            cells.append(f"{tag}{foot_vertices(sol.profile, sol.h, sol.R)}, {err:.1e}, {angle:.2f}")
        print(f"| {k:g} | " + " | ".join(cells) + " |", flush=True)
    print(f"\n(w = {w}, b = 3k, n = {n}; reference: the meniscus method at 200 segments; Young's "
          f"angle {young:.2f} deg)")


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser(description=__doc__.split("\n\n")[0]))
    args = ap.parse_args(argv)
    with markdown_output(args.md, "scripts.reports.method_choice"):
        table()


if __name__ == "__main__":
    main()
