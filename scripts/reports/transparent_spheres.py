"""Fits of brightfield side views of transparent spheres (a bead in a liquid of near
refractive index, or any weakly refracting bead): the inside as bright as the air, a
dark rim of 0.5-3 um along the outline, a bright focal spot, a faint halo outside.

    python -m scripts.reports.transparent_spheres [--md PAGE] [--seed 0] [--png FOLDER]

The views are drawn by ``tests/independent/transparent.py`` (a signed distance to the
solved outline, 4x supersampled; no code of ``xec_nlp.measure``), its ``issue_cases()``,
and fitted with the public ``xec_nlp.fit_field(image, pixel_size)`` and its default
library.  The cases: a field of four spheres R0 6-45 um with a 1.6 um rim at 0.16 um
a pixel; one sphere R0 20 um with a 1 um rim; a 2.5 um rim with and without a focal
spot; rims of 0.5, 1, 2 and 3 um; half-contrast rims in noise; a small tilt; a brighter
inside with halo, spot and mirror image; spheres of different materials; a sphere cut
by the frame's border; and as controls the classic looks, a thick 6-8 um lensing rim
around a bright inside and a dark silhouette.

A sphere is *within* when k is within 10 %, w within 0.02 and R0 within 1 % of the
truth, or the error is at most 2.5 sigma with that sigma at most 2.5x the tolerance;
*off* when fitted but not within (its flags said); *refused* with the reason the reader
gave; *not found* when no object read stands within half a radius of its axis' foot.  A
sphere cut by a border should be refused (``cut left, refused``).
"""
import argparse
import math
import os
import warnings

import numpy as np

import xec_nlp
from tests.independent import transparent as tr

from .._shared import add_markdown_option, markdown_output


def within(fit, k, w, R0):
    """The issue's tolerances, or an error within 2.5 sigma with sigma at most 2.5x them."""
    def ok(value, std, true, tol):
        return abs(value - true) < tol or (abs(value - true) <= 2.5 * std and std <= 2.5 * tol)
    return ok(fit.k, fit.k_std, k, 0.1 * k) and ok(fit.w, fit.w_std, w, 0.02) and \
        ok(fit.R0, fit.R0_std, R0, 0.01 * R0)


def _pm(value, std, digits=3):
    return f"{value:.{digits}g}" + ("" if not math.isfinite(std) else f" ± {std:.2g}")


def fit_case(image, truth):
    """Per sphere of the truth: (verdict, k fitted, w fitted, R0 fitted, detail)."""
    px = truth[0]["pixel_size"]
    try:
        view = xec_nlp.fit_field(image, px)
    except Exception as err:              # a report of every case: a failure is a row
        why = str(err) if isinstance(err, ValueError) else f"{type(err).__name__}: {err}"
        return [("view refused", "", "", "", why)] * len(truth)
    out = []
    for t, (verdict, *rest) in zip(truth, _verdicts(view, truth, px)):
        if t["cut"]:                      # refused is right for it
            fitted = verdict in ("within", "off")
            verdict = f"cut {t['cut']}, " + ("fitted" if fitted else verdict)
        out.append((verdict, *rest))
    return out


def _verdicts(view, truth, px):
    """Per sphere of the truth, what the view's nearest object says of it."""
    out = []
    for t in truth:
        fc, fr = t["foot_px"]
        by = sorted((math.hypot(s.x_px - fc, s.y_px - fr), j) for j, s in enumerate(view.spheres))
        if not by or by[0][0] >= 0.5 * t["R0_um"] / px:
            what = ""
            if by:
                s = view.spheres[by[0][1]]
                what = (f"; the nearest, {by[0][0] * px:.3g} um from its foot, "
                        + (f"refused: {s.reason}" if s.fit is None else "fitted"))
            out.append(("not found", "", "", "", f"{len(view.spheres)} objects read{what}"))
            continue
        s = view.spheres[by[0][1]]
        if s.fit is None:
            out.append(("refused", "", "", "", s.reason or ""))
            continue
        f = s.fit
        good = within(f, t["k"], t["w"], t["R0_um"])
        detail = f"misfit {f.misfit:.2f}" + (f"; flags: {' '.join(f.flags)}" if f.flags else "")
        out.append(("within" if good else "off", _pm(f.k, f.k_std), _pm(f.w, f.w_std),
                    _pm(f.R0, f.R0_std, 4), detail))
    return out


def _png(folder, number, image):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(folder, exist_ok=True)
    full = 255 if image.dtype == np.uint8 else (65535 if image.dtype == np.uint16 else image.max())
    plt.imsave(os.path.join(folder, f"transparent_{number:02d}.png"), image, cmap="gray", vmin=0,
               vmax=full)


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser())
    ap.add_argument("--seed", type=int, default=0, help="seed of every view (noise, layout)")
    ap.add_argument("--png", metavar="FOLDER", help="also save each view as a PNG there")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    library = xec_nlp.measure.default_library(verbose=False)
    with markdown_output(args.md, "scripts.reports.transparent_spheres"):
        if not math.isclose(library.b_over_k, tr.B_OVER_K, rel_tol=1e-9):
            print(f"(the default library's b/k {library.b_over_k:.4g} is not the views' "
                  f"{tr.B_OVER_K:.4g}: k is compared across models)\n")
        rows, counts = [], {}
        for number, (name, draw) in enumerate(tr.issue_cases(), start=1):
            image, truth = draw(args.seed)
            if args.png:
                _png(args.png, number, image)
            for t, (verdict, k, w, R0, detail) in zip(truth, fit_case(image, truth)):
                counts[verdict] = counts.get(verdict, 0) + 1
                rows.append(f"| {number} {name if t['number'] == 1 else ''} | {t['number']} | "
                            f"{t['R0_um']:.4g} | {t['k']:.3g} | {k} | {t['w']:.3g} | {w} | {R0} | "
                            f"{verdict} | {detail} |")
        total = sum(counts.values())
        print(f"{len(tr.issue_cases())} views, {total} spheres (seed {args.seed}): " +
              ", ".join(f"{counts[v]} {v}" for v in sorted(counts)) + "\n")
        print("| case | sphere | R0 [um] | k | k fitted | w | w fitted | R0 fitted [um] | verdict "
              "| detail |\n|---|---|---|---|---|---|---|---|---|---|")
        print("\n".join(rows))


if __name__ == "__main__":
    main()
