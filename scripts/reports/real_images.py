"""Edge map of real side-view photographs against their published contact angles.

The photographs are not part of the project (GPL, see the folder's README):
the script reads them from a folder given on the command line (default
``../shared/real-images`` beside the checkout) and prints one table.

    python -m scripts.reports.real_images [FOLDER] [--md PAGE]

A second table fits each photograph with ``fit_field`` in pixels (none states its
scale), without gravity and with the Bond number fitted; ``--overlays FOLDER`` draws each
fit with gravity over its photograph.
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
    ap.add_argument("--overlays", metavar="FOLDER", help="write an overlay PNG per photograph")
    args = ap.parse_args(argv)
    if not os.path.isdir(args.folder):
        print(f"no folder {args.folder}: nothing to do")
        return 0
    warnings.simplefilter("ignore")
    with markdown_output(args.md, "scripts.reports.real_images"):
        _edge_maps(args.folder)
        _fits(args.folder, args.overlays)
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


def _fits(folder, overlays=None):
    """Each photograph fitted at 1 pixel a pixel (none states its scale: lengths in pixels,
    ``length_unit=None``) without gravity and with the Bond number fitted."""
    library = default_library(verbose=False)
    print("\nFits in pixels (default library), without gravity (Bo = 0) and with the Bond "
          "number fitted (`bond=\"fit\"`); Young angle arccos(w - 1):\n")
    print("| photo | published [deg] | Bo = 0: Young angle [deg] | misfit | flags | "
          "Bo fitted: Young angle [deg] | Bo | misfit | flags | k (Bo fitted) | time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, (ref, source) in PUBLISHED.items():
        path = os.path.join(folder, name)
        if not os.path.exists(path):
            continue
        pub = source if ref is None else f"{ref[0]:.1f} / {ref[1]:.1f}"
        cells, t0 = [], time.perf_counter()
        for bond in (0.0, "fit"):
            try:
                view = fit_field(path, 1.0, library, length_unit=None, bond=bond)
            except ValueError as err:
                cells.append(f"not fitted: {str(err)[:100]} | | ")
                continue
            f = next((s.fit for s in view.spheres if s.fit is not None), None)
            if f is None:
                cells.append("refused: " + "; ".join(s.reason or "" for s in view.spheres)[:100]
                             + " | | ")
                continue
            angle = f"{f.young_angle:.1f} ± {f.young_angle_std:.1f}"
            bo = "" if bond == 0.0 else f" | {f.bond:.3f} ± {f.bond_std:.2g}"
            cells.append(f"{angle}{bo} | {f.misfit:.2f} | {' '.join(f.flags) or '-'}")
            if bond == "fit":
                cells.append(f.k_text(3))
                if overlays:
                    _overlay(view, path, os.path.join(overlays, name.rsplit(".", 1)[0] + ".png"))
        print(f"| {name} | {pub} | " + " | ".join(cells) + f" | {time.perf_counter() - t0:.1f} |")


def _overlay(view, path, out):
    import matplotlib
    matplotlib.use("Agg")
    from xec_nlp import plotting
    ax = plotting.plot_field(view, image=path)
    ax.figure.savefig(out, dpi=110)
    matplotlib.pyplot.close(ax.figure)


if __name__ == "__main__":
    raise SystemExit(main())
