"""Image fits with and without the contact mask (``fit_image(contact_mask_px=)``).

    python -m scripts.reports.contact_mask
    python -m scripts.reports.contact_mask --small --uncapped   # the mask without its 5 % cap
    python -m scripts.reports.contact_mask --reflection         # grey glass with the sphere's mirror image
    python -m scripts.reports.contact_mask --large              # 500 px radius, masks of 8-24 px
    python -m scripts.reports.contact_mask --mask-px 8          # another mask than the default
    python -m scripts.reports.contact_mask --reflection --grey-mask-px 2

Rendered side views (``measure.synthetic.render_side_view``, 16 bit, grey glass
0.6, noise draws 0-3) of profiles solved at n = 400, fitted with the test
library (k 0.05-500, w 0.1-1.98) and the default fit model (n = 100), with every
edge point and with the default contact mask (the points within 2 px, and
within 5 % of R0, of each contact left out).  Prints a markdown table: R0 in
pixels, the w error (min..max and mean over the draws), the median w sigma,
mean error / sigma, the k error, and how many fits warned.
"""
import argparse
import math

import numpy as np

import xec_nlp
from xec_nlp.measure.fit import view as image_mod
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
from xec_nlp.measure.fit.view import CONTACT_MASK_PX, fit_image

#: (k, w, R0 [um], pixel [um], PSF [px])
CASES = ((150.0, 1.7, 60.0, 0.35, 1.0), (150.0, 1.7, 60.0, 0.35, 1.5), (150.0, 1.7, 60.0, 0.35, 2.0),
         (30.0, 1.9, 30.0, 0.2, 1.5), (3.0, 1.85, 30.0, 0.2, 2.0), (0.2, 1.5, 20.0, 0.2, 1.5),
         # small spheres: 27-40 px radius
         (150.0, 1.7, 12.0, 0.3, 1.5), (30.0, 1.9, 8.0, 0.3, 1.5), (3.0, 1.85, 8.0, 0.3, 1.5),
         (0.5, 1.6, 8.0, 0.3, 1.5))


def main(draws=4):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--small", action="store_true", help="only the spheres of 27-40 px radius")
    ap.add_argument("--uncapped", action="store_true", help="no cap of the mask at 5 %% of R0")
    ap.add_argument("--reflection", action="store_true",
                    help="grey glass with the sphere's mirror image, glass points moved or not")
    ap.add_argument("--large", action="store_true", help="spheres of 500 px radius, masks 8-24 px")
    ap.add_argument("--mask-px", type=float, default=CONTACT_MASK_PX,
                    help="the mask compared with none (default: fit_image's)")
    ap.add_argument("--grey-mask-px", type=float,
                    help="the mask on a grey glass (default: fit_image's, 8 px)")
    args = ap.parse_args()
    if args.grey_mask_px is not None:
        image_mod.CONTACT_MASK_GREY_PX = args.grey_mask_px
    if args.reflection:
        return reflection(draws)
    if args.large:
        return large()
    if args.uncapped:
        image_mod.CONTACT_MASK_R0 = math.inf
    cases = CASES[6:] if args.small else CASES
    b_over_k, library, model = _setup()
    print("| k | w | R0 [px] | PSF [px] | contact mask [px] | w error (min..max) | mean w error "
          "| median w sigma | mean / sigma | k error [%] | warned |")
    print("|" + "---|" * 11)
    for k, w, R0, px, psf in cases:
        profile = xec_nlp.solve_xec(k, w, b=b_over_k * k, n=400).profile
        images = [syn.render_side_view(profile, R0, px, rng=seed, psf_px=psf, glass=(0.6, 0.6),
                                       bits=16)[0] for seed in range(draws)]
        for mask in (0.0, args.mask_px):
            fits = [fit_image(img, px, library, model=model, contact_mask_px=mask) for img in images]
            err, sigma, kerr = _errors(fits, k, w)
            radius = min(mask, image_mod.CONTACT_MASK_R0 * R0 / px)
            warned = sum(bool(f.warnings) for f in fits)
            print(f"| {k:g} | {w:g} | {R0 / px:.0f} | {psf:g} | {radius:.3g} "
                  f"| {err.min():+.4f}..{err.max():+.4f} | {err.mean():+.4f} | {sigma:.4f} "
                  f"| {err.mean() / sigma:+.1f} | {kerr.min():+.1f}..{kerr.max():+.1f} "
                  f"| {warned}/{draws} |", flush=True)


#: (label, k, w, R0 [um], pixel [um], renderer options) with reflection=True
REFLECTION_CASES = (
    ("plain", 150.0, 1.7, 40.0, 0.2, {}), ("plain", 30.0, 1.85, 40.0, 0.2, {}),
    ("plain", 3.0, 1.85, 40.0, 0.2, {}), ("plain", 0.5, 1.6, 40.0, 0.2, {}),
    ("tilt 3 deg", 30.0, 1.85, 40.0, 0.2, {"tilt_deg": 3.0}),
    ("PSF 2 px, 8 bit", 150.0, 1.7, 40.0, 0.2, {"psf_px": 2.0, "bits": 8}),
    ("inverted", 3.0, 1.85, 30.0, 0.2, {"inverted": True}),
    ("33 px radius", 30.0, 1.9, 10.0, 0.3, {}),
    ("glass 0.15 R0 on one side", 10.0, 1.8, 30.0, 0.2, {"glass": (0.15, 0.8)}),
)


def _setup():
    """b/k, the test library and the default fit model."""
    b_over_k = lib_mod.b_over_k_from_poisson(lib_mod.PAPER_NU)
    library = lib_mod.build_library(np.geomspace(0.05, 500, 25), np.linspace(1.0, 1.98, 8), n=100)
    return b_over_k, library, xec_nlp.XECModel(n=100)


def _errors(fits, k, w):
    """w errors, median w sigma and k errors [%] of ``fits``."""
    err = np.array([f.w - w for f in fits])
    return err, float(np.median([f.w_std for f in fits])), 100 * np.array([f.k / k - 1 for f in fits])


#: (k, w, PSF [px]) of a sphere of R0 = 50 um at 0.1 um per pixel
LARGE_CASES = ((3.0, 1.85, 1.5), (150.0, 1.7, 1.5), (30.0, 1.9, 1.0), (30.0, 1.9, 2.0))


def large():
    b_over_k, library, model = _setup()
    print("| k | w | PSF [px] | contact mask [px] | w error | w sigma | error / sigma | k error [%] |")
    print("|" + "---|" * 8)
    for k, w, psf in LARGE_CASES:
        profile = xec_nlp.solve_xec(k, w, b=b_over_k * k, n=400).profile
        img = syn.render_side_view(profile, 50.0, 0.1, rng=0, psf_px=psf, glass=(0.4, 0.4))[0]
        for mask in (8.0, 16.0, 24.0):
            err, sigma, kerr = _errors([fit_image(img, 0.1, library, model=model,
                                                  contact_mask_px=mask)], k, w)
            print(f"| {k:g} | {w:g} | {psf:g} | {mask:g} | {err[0]:+.5f} | {sigma:.5f} "
                  f"| {err[0] / sigma:+.1f} | {kerr[0]:+.2f} |", flush=True)


def reflection(draws):
    b_over_k, library, model = _setup()
    print("| view | k | w | glass points moved | w error (min..max) | median w sigma "
          "| mean / sigma | k error [%] | warned |")
    print("|" + "---|" * 9)
    draws = max(1, draws // 2)
    for label, k, w, R0, px, opts in REFLECTION_CASES:
        profile = xec_nlp.solve_xec(k, w, b=b_over_k * k, n=400).profile
        opts = {"psf_px": 1.5, "bits": 16, **opts}
        images = [syn.render_side_view(profile, R0, px, rng=seed, reflection=True, **opts)[0]
                  for seed in range(draws)]
        for move in (False, True):
            fits = [fit_image(img, px, library, model=model, move_grey_glass=move) for img in images]
            err, sigma, kerr = _errors(fits, k, w)
            print(f"| {label} | {k:g} | {w:g} | {'yes' if move else 'no'} "
                  f"| {err.min():+.4f}..{err.max():+.4f} | {sigma:.4f} | {err.mean() / sigma:+.1f} "
                  f"| {kerr.min():+.1f}..{kerr.max():+.1f} "
                  f"| {sum(bool(f.warnings) for f in fits)}/{draws} |", flush=True)


if __name__ == "__main__":
    main()
