"""Benchmark of fits with gravity: the Bond number fitted against held at its true value.

    python -m scripts.bench.gravity_fit [--repeat 3] [--md PAGE]

Millimetre drops of the independent Young-Laplace reference photographed by the
independent goniometer renderer (``tests/independent``), fitted by ``fit_image`` in pixels
with a small library (n = 100); each fit timed ``--repeat`` times, the median kept.
"""
import argparse
import os
import sys
import time

import numpy as np

import xec_nlp
from xec_nlp.measure.fit.library import build_library

from .._shared import add_markdown_option, markdown_output

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tests"))
from independent import goniometer  # noqa: E402

CASES = [(60.0, 0.3), (110.0, 0.6), (90.0, 1.5), (130.0, 0.2)]


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser())
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    angles = np.array([20, 35, 50, 65, 80, 95, 110, 125, 140, 155, 165])
    library = build_library(np.geomspace(0.05, 500, 19), np.round(1 + np.cos(np.radians(angles)), 4),
                            n=100)
    model = xec_nlp.XECModel(n=100)
    with markdown_output(args.md, "scripts.bench.gravity_fit"):
        print("| drop (angle, Bo) | Bo held: time [s] | angle | Bo fitted: time [s] | angle | Bo "
              "| ratio |")
        print("|---|---|---|---|---|---|---|")
        ratios = []
        for theta, bond in CASES:
            img, _ = goniometer.render([{"theta": theta, "bond": bond}], shape=(420, 760),
                                       R0_px=130.0, slab_span=(-100, 900),
                                       stage_span=(-100, 900), tilt_deg=1.0, psf=1.2, seed=0)
            out = {}
            for mode in (bond, "fit"):
                times = []
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    fit = xec_nlp.fit_image(img, 1.0, library, model=model, length_unit=None,
                                            bond=mode)
                    times.append(time.perf_counter() - t0)
                out[mode == "fit"] = (float(np.median(times)), fit)
            (t_held, held), (t_free, free) = out[False], out[True]
            ratios.append(t_free / t_held)
            print(f"| {theta:g}, {bond:g} | {t_held:.2f} | {held.young_angle:.2f} | {t_free:.2f} | "
                  f"{free.young_angle:.2f} | {free.bond:.3f} ± {free.bond_std:.2g} | "
                  f"{t_free / t_held:.2f} |")
        print(f"\nmedian ratio (Bo fitted / Bo held): {np.median(ratios):.2f}")


if __name__ == "__main__":
    main()
