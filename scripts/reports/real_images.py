"""Edge map of real side-view photographs against their published contact angles.

The photographs are not part of the project (GPL, see the folder's README):
the script reads them from a folder given on the command line (default
``../shared/real-images`` beside the checkout) and prints one table.

    python -m scripts.reports.real_images [FOLDER]
"""
import os
import sys
import time

import numpy as np

from xec_nlp.measure.image import edges_from_image

#: file -> (published left, right) [deg] and where the numbers come from
PUBLISHED = {
    "opendrop_drop_on_surface.png": ((124.4, 127.2), "OpenDrop's current algorithm"),
    "pydsa_core_image.bmp": ((85.1, 85.9), "pyDSA tests, spline fit"),
    "opendropml_113.98.bmp": ((113.98, 113.98), "file name"),
    "opendropml_359_CA162.bmp": (None, "no flat substrate: must say so"),
    "opendropml_steelball.jpg": (None, "rigid ball: point contact"),
}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    folder = argv[0] if argv else os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "real-images")
    if not os.path.isdir(folder):
        print(f"no folder {folder}: nothing to do")
        return 0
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
