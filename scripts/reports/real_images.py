"""Edge map of real side-view photographs against their published contact angles.

The photographs are not part of the project (GPL, see the folder's README):
the script reads them from a folder given on the command line (default
``../shared/real-images`` beside the checkout) and prints one table.

    python -m scripts.reports.real_images [FOLDER] [--md PAGE]

A second table fits each photograph with ``fit_field`` at 2 um a pixel (none states
its size; the fitted k scales with it, w and the flags do not).
"""
import argparse
import os
import time
import warnings

import numpy as np

from xec_nlp.measure.fit.field import fit_field
from xec_nlp.measure.edge.edge_map import edges_from_image
from xec_nlp.measure.fit.library import default_library

from .._shared import add_markdown_option, markdown_output

#: file -> (published left, right) [deg] and where the numbers come from
PUBLISHED = {
    "opendrop_drop_on_surface.png": ((124.4, 127.2), "OpenDrop's current algorithm"),
    "pydsa_core_image.bmp": ((85.1, 85.9), "pyDSA tests, spline fit"),
    "opendropml_113.98.bmp": ((113.98, 113.98), "file name"),
    "opendropml_359_CA162.bmp": (None, "no flat substrate: must say so"),
    "opendropml_steelball.jpg": (None, "rigid ball: point contact"),
}


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser())
    ap.add_argument("folder", nargs="?", default=os.path.join(os.path.dirname(__file__), "..", "..",
                                                             "..", "shared", "real-images"))
    args = ap.parse_args(argv)
    if not os.path.isdir(args.folder):
        print(f"no folder {args.folder}: nothing to do")
        return 0
    warnings.simplefilter("ignore")
    with markdown_output(args.md, "scripts.reports.real_images"):
        _edge_maps(args.folder)
        _fits(args.folder)
    return 0


def _edge_maps(folder):
    print("| photo | published left / right [deg] | edge map left / right [deg] | difference [deg] | "
          "deg per px of glass line | grey-glass shift [px] | time [s] | warnings |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (ref, source) in PUBLISHED.items():
        path = os.path.join(folder, name)
        if not os.path.exists(path):
            continue
        t0 = time.perf_counter()
        emap = edges_from_image(path, 1.0)
        dt = time.perf_counter() - t0
        left, right = emap.contact_angles
        got = "-" if emap.edge is None else f"{left:.1f} / {right:.1f}"
        if ref is None:
            pub, diff = source, "-"
        else:
            pub = f"{ref[0]:.1f} / {ref[1]:.1f} ({source})"
            diff = "-" if emap.edge is None else f"{left - ref[0]:+.1f} / {right - ref[1]:+.1f}"
        per = "-" if emap.edge is None else "/".join(f"{v:+.2f}" for v in emap.angle_per_px)
        warn = "; ".join(emap.warnings) or "none"
        shift = "-" if emap.glass_shift is None else f"{np.max(np.abs(emap.glass_shift)):.2f}"
        print(f"| {name} | {pub} | {got} | {diff} | {per} | {shift} | {dt:.2f} | {warn[:160]} |")


def _fits(folder, pixel_size=2.0):
    library = default_library(verbose=False)
    print(f"\nFits at {pixel_size:g} um a pixel (default library):\n")
    print("| photo | k | w (Young angle) | misfit | noise: cap top / glass [px] | flags | time [s] |")
    print("|---|---|---|---|---|---|---|")
    for name in PUBLISHED:
        path = os.path.join(folder, name)
        if not os.path.exists(path):
            continue
        t0 = time.perf_counter()
        try:
            view = fit_field(path, pixel_size, library)
        except ValueError as err:
            print(f"| {name} | not fitted: {str(err)[:120]} | | | | | |")
            continue
        dt = time.perf_counter() - t0
        for s in view.spheres:
            f = s.fit
            if f is None:
                print(f"| {name} #{s.sphere} | refused: {s.reason} | | | | | |")
                continue
            k = f.k_text(3)
            angle = np.degrees(np.arccos(np.clip(f.w - 1, -1, 1)))
            print(f"| {name} | {k} | {f.w:.3f} ± {f.w_std:.2g} ({angle:.1f} deg) | {f.misfit:.2f} | "
                  f"{f.edge.top_noise / pixel_size:.2f} / {f.edge.noise / pixel_size:.2f} | "
                  f"{' '.join(f.flags) or '-'} | {dt:.1f} |")


if __name__ == "__main__":
    raise SystemExit(main())
