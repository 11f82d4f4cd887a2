"""Views that are easy to fit wrong, fitted with the default library: errors in sigmas,
the misfit, the flags.  Rendered by ``xec_nlp.testing.synthetic`` (no code shared with
the fit), profiles solved at n = 400, the default library and fit model.

    python -m scripts.reports.hard_views [--md PAGE]
"""
import argparse
import math
import warnings

import numpy as np

import xec_nlp
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
from xec_nlp.measure.fit.field import fit_field

from .._shared import add_markdown_option, markdown_output


def _truth(bk, k, w, **kw):
    return xec_nlp.solve_xec(k, w, b=bk * k, n=400, **kw).profile


def cases(bk):
    """``(name, image, pixel size, [(k, w, R0) of each sphere, None for a liquid's k])``."""
    t = lambda k, w, **kw: _truth(bk, k, w, **kw)          # noqa: E731
    clipped = syn.render_side_view(t(3.0, 1.8), 30.0, 0.25, rng=4, glass=(0.8, 0.8))[0]
    clipped = clipped[int(round(0.35 * 30 / 0.25)) + int(round(0.05 * 30 / 0.25)):]
    two = syn.render_field([(t(3.0, 1.85), 25.0, 70.0), (t(1.44, 1.85), 12.0, 200.0)], 0.2,
                           (320, 1300), rng=2)[0]
    out = [("two whole spheres of two materials", two, 0.2, [(3.0, 1.85, 25.0), (1.44, 1.85, 12.0)]),
           ("apex clipped by the top border by 0.05 R0", clipped, 0.25, [(3.0, 1.8, 30.0)]),
           ("turned by 90 degrees", np.rot90(syn.render_side_view(t(3.0, 1.8), 25.0, 0.2, rng=1)[0]),
            0.2, [(3.0, 1.8, 25.0)])]
    for angle in (30, 70, 110, 120, 150):
        img = syn.render_side_view(syn.liquid_cap(angle), 20.0, 0.2, rng=angle, psf_px=1.5)[0]
        out.append((f"liquid drop, {angle} degrees", img, 0.2,
                    [(None, 1 + math.cos(math.radians(angle)), 20.0)]))
    for seed in range(3):
        img = syn.render_side_view(t(150.0, 1.8), 20.0, 0.16, rng=seed, psf_px=1.0, glass=(0.8, 0.8))[0]
        out.append((f"stiff sphere, noise draw {seed}", img, 0.16, [(150.0, 1.8, 20.0)]))
    for k in (3.0, 30.0):
        img = syn.render_side_view(t(k, 1.8, elastic="sneddon"), 25.0, 0.2, rng=1)[0]
        out.append((f"another elastic law (Sneddon), k = {k:g}", img, 0.2, [(k, 1.8, 25.0)]))
        img = syn.render_side_view(syn.offset_profile(t(k, 1.8), 0.2 / 25), 25.0, 0.2, rng=1)[0]
        out.append((f"the outline 1 px out, k = {k:g}", img, 0.2, [(k, 1.8, 25.0)]))
    img = syn.stretched(syn.render_side_view(t(3.0, 1.8), 25.0, 0.2, rng=1)[0], 1.01)
    out.append(("1 % pixel-aspect stretch", img, 0.2, [(3.0, 1.8, 25.0)]))
    return out


def _sigmas(value, std, true):
    return "bound" if not math.isfinite(std) else f"{(value - true) / std:+.1f}"


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser())
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    library = lib_mod.default_library(verbose=False)
    model = xec_nlp.XECModel(n=library.n)
    with markdown_output(args.md, "scripts.reports.hard_views"):
        print("| view | truth (k, w, R0 [um]) | fit k | fit w | R0 [um] | errors k, w, R0 [sigma] "
              "| misfit | flags |")
        print("|---|---|---|---|---|---|---|---|")
        for name, img, px, truths in cases(library.b_over_k):
            view = fit_field(img, px, library, model=model)
            fits = [s.fit for s in view.spheres if s.fit is not None]
            for (k, w, R0), fit in zip(truths, fits):
                kk = fit.k_text()
                errors = ", ".join([_sigmas(fit.k, fit.k_std, k) if k else "-",
                                    _sigmas(fit.w, fit.w_std, w), _sigmas(fit.R0, fit.R0_std, R0)])
                angle = (f" ({math.degrees(math.acos(min(max(fit.w - 1, -1), 1))):.2f} deg)"
                         if k is None else "")
                true = f"{'liquid' if k is None else f'{k:g}'}, {w:.4g}, {R0:g}"
                print(f"| {name} | {true} | {kk} | {fit.w:.4f} ± {fit.w_std:.2g}{angle} | "
                      f"{fit.R0:.4g} ± {fit.R0_std:.2g} | {errors} | {fit.misfit:.2f} | "
                      f"{' '.join(fit.flags) or '-'} |")
            if len(fits) < len(truths):
                print(f"| {name} | | not fitted: {[s.reason for s in view.spheres]} | | | | | |")


if __name__ == "__main__":
    main()
