"""Fits of inputs made without the project's renderer: fields of view drawn here by
polygon rasterisation, and edge points sampled the way an edge detector gives them.

    python -m scripts.reports.independent_inputs [--fields 40] [--edges 16] [--seed 0]
                                                 [--md PAGE]

*Fields*: 2-5 spheres of one material (R0 8-60 um, gaps 0.2-2 R0) on one glass, drawn
with matplotlib's ``Path.contains_points`` on a 4x finer grid (not
``xec_nlp.testing.synthetic``): a glass of its own grey (0.15, 0.25 or 0.4 of the air),
a sphere grey of 0.1-0.35, a bright lens spot inside some spheres, a bright halo around
the dark phase in some, Gaussian blur of 0.7-2 px, Poisson noise, light falling off by up
to 40 %, tilt of -3..3 degrees, 8, 12 or 16 bit, 0.1-0.3 um a pixel, and the frame
flipped or turned by a quarter at random.  *Edges*: the solved profile sampled every
0.15 px on both sides or one, glass every 5 px, 0.3 px of noise, strays, rows pointing
down in half of them, shuffled.

A whole sphere is *within* when k is within 10 %, w within 0.02 and R0 within 1 % of the
truth, or the error is at most 2.5 sigma with that sigma at most 2.5x the tolerance;
*flagged* when not, but the fit says why.  A sphere is *cut* when its outline reaches
beyond the outer pixels' centres (a border crosses it) or a contact lies below the
bottom row's.
"""
import argparse
import math
import warnings

import numpy as np

import xec_nlp
from xec_nlp.measure.fit.field import fit_field
from xec_nlp.measure.fit.profile import fit_profile
from xec_nlp.measure.fit.library import default_library

from .._shared import add_markdown_option, markdown_output

TURNS = ("none", "none", "flipud", "fliplr", "rot90", "rot270")


def render(spheres, px, shape, rng, tilt_deg, glass_frac, glass_grey, sphere_grey, spot, halo,
           psf, noise, light, bits, ss=4):
    """The field and, per sphere, its axis' foot ``(x, y)`` [px] and which border cuts it."""
    from matplotlib.path import Path
    from scipy import ndimage
    rows, cols = shape
    t = math.radians(tilt_deg)
    xc, yc = cols * px / 2, glass_frac * rows * px          # the glass under the centre [um]
    cc, rr = (np.arange(cols * ss) + 0.5) / ss * px, (np.arange(rows * ss) + 0.5) / ss * px
    img = np.ones((rows * ss, cols * ss))
    img[rr[:, None] > (yc + np.tan(t) * (cc - xc))[None, :]] = glass_grey
    truth = []
    for prof, R0, x0 in spheres:
        rho, z = prof[:, 0] * R0, prof[:, 1] * R0
        X, Z = np.r_[x0 - rho, (x0 + rho)[::-1]] - xc, np.r_[z, z[::-1]]
        xi, yi = xc + np.cos(t) * X + np.sin(t) * Z, yc + np.sin(t) * X - np.cos(t) * Z
        c0, c1 = int(max(xi.min() / px * ss - 4, 0)), int(min(xi.max() / px * ss + 4, cols * ss))
        r0, r1 = int(max(yi.min() / px * ss - 4, 0)), int(min(yi.max() / px * ss + 4, rows * ss))
        foot = ((xc + np.cos(t) * (x0 - xc)) / px, (yc + np.sin(t) * (x0 - xc)) / px)
        feet_y = [(yc + np.sin(t) * (e - xc)) / px for e in (x0 - rho[0], x0 + rho[0])]
        cut = ("left" if xi.min() / px < 0.5 else "right" if xi.max() / px > cols - 1.5
               else "bottom" if max(feet_y) > rows - 1.5 else "top" if yi.min() / px < 0.5 else None)
        truth.append({"foot": foot, "cut": cut})
        if c1 <= c0 or r1 <= r0:
            continue
        gx, gy = np.meshgrid(cc[c0:c1], rr[r0:r1])
        inside = Path(np.column_stack([xi, yi])).contains_points(
            np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
        sub = img[r0:r1, c0:c1]
        grey = np.full(gx.shape, sphere_grey)
        if spot:                        # a lens's bright spot, in the upper middle
            h = z[-1]
            sx, sy = xc + np.cos(t) * (x0 - xc) + np.sin(t) * 0.55 * h, foot[1] * px - np.cos(t) * 0.55 * h
            grey = grey + spot * np.exp(-((gx - sx) ** 2 + (gy - sy) ** 2) / (0.25 * R0) ** 2)
        sub[inside] = grey[inside]
    img = img.reshape(rows, ss, cols, ss).mean(axis=(1, 3))
    if halo:
        outside = img >= 0.6
        img = img + halo * np.exp(-ndimage.distance_transform_edt(outside) / 2.0) * outside
    img = ndimage.gaussian_filter(img, psf)
    yy, xx = np.mgrid[0:rows, 0:cols]
    img = img * (1 - light / 2 + light * (0.3 * xx / cols + 0.7 * (1 - yy / rows)))
    img = rng.poisson(np.clip(img, 0, None) / noise**2) * noise**2
    full = 2**bits - 1
    out = np.clip(np.round(img / img.max() * 0.92 * full), 0, full)
    return out.astype(np.uint8 if bits == 8 else np.uint16), truth


def turned(img, truth, turn):
    """The frame flipped or turned, and each sphere's foot moved with it."""
    R, C = img.shape
    move = {"none": lambda x, y: (x, y), "flipud": lambda x, y: (x, R - 1 - y),
            "fliplr": lambda x, y: (C - 1 - x, y), "rot90": lambda x, y: (y, C - 1 - x),
            "rot270": lambda x, y: (R - 1 - y, x)}[turn]
    view = {"none": img, "flipud": img[::-1], "fliplr": img[:, ::-1], "rot90": np.rot90(img, 1),
            "rot270": np.rot90(img, 3)}[turn]
    for t in truth:
        t["foot"] = move(*t["foot"])
    return np.ascontiguousarray(view), truth


def within(fit, k, w, R0):
    """Within the fitting tolerances (k 10 %, w 0.02, R0 1 %), or an error within 2.5 sigma
    with sigma at most 2.5x them."""
    def ok(value, std, true, tol):
        return abs(value - true) < tol or (abs(value - true) <= 2.5 * std and std <= 2.5 * tol)
    return ok(fit.k, fit.k_std, k, 0.1 * k) and ok(fit.w, fit.w_std, w, 0.02) and \
        ok(fit.R0, fit.R0_std, R0, 0.01 * R0)


def field_case(seed, library, model):
    """One random field: its description and, per sphere, (verdict, detail)."""
    rng = np.random.default_rng(seed)
    px, n = rng.uniform(0.1, 0.3), int(rng.integers(2, 6))
    w, per_um = rng.uniform(1.5, 1.95), rng.uniform(0.05, 0.25)          # k = per_um R0 [um]
    spheres, x = [], 0.0
    for R0 in rng.uniform(8, 60 if px > 0.15 else 35, n):
        k = per_um * R0
        prof = xec_nlp.solve_xec(k, w, b=library.b_over_k * k, n=400).profile
        half = float(prof[:, 0].max()) * R0
        x = (x + rng.uniform(0.2, 2.0) * R0 + half) if spheres else rng.uniform(-0.4, 1.6) * half
        spheres.append((prof, R0, x))
        x += half
    cols = int(min(3000, (x + 40) / px))
    rows = int(min(2000, max(300, 1.6 * max(p[-1, 1] * R for p, R, _ in spheres) / px)))
    img, truth = render(spheres, px, (rows, cols), rng, tilt_deg=rng.uniform(-3, 3),
                        glass_frac=rng.uniform(0.7, 0.92), glass_grey=float(rng.choice([0.15, 0.25, 0.4])),
                        sphere_grey=rng.uniform(0.1, 0.35), spot=float(rng.choice([0, 0, 0.3, 0.6])),
                        halo=float(rng.choice([0, 0.15])), psf=rng.uniform(0.7, 2.0),
                        noise=rng.uniform(0.01, 0.04), light=rng.uniform(0, 0.4),
                        bits=int(rng.choice([8, 12, 16])))
    img, truth = turned(img, truth, str(rng.choice(TURNS)))
    found = fit_field(img, px, library, model=model).spheres
    out = []
    for j, ((prof, R0, _), t) in enumerate(zip(spheres, truth)):
        near = [s for s in found if math.hypot(s.x_px - t["foot"][0], s.y_px - t["foot"][1]) < 0.5 * R0 / px]
        k = per_um * R0
        if not near:
            out.append(("cut, not found" if t["cut"] else "whole, NOT FOUND", ""))
        elif t["cut"]:
            out.append(("cut, refused" if near[0].fit is None else "cut, fitted", t["cut"]))
        elif near[0].fit is None:
            out.append(("whole, REFUSED", near[0].reason))
        elif within(near[0].fit, k, w, R0):
            out.append(("whole, within", ""))
        else:
            f = near[0].fit
            out.append(("whole, flagged" if f.flags else "whole, WRONG",
                        f"k {f.k:.3g} for {k:.3g}, w {f.w:.4f} for {w:.4f}, R0 {f.R0:.2f} for {R0:.2f}"))
    return out


def edge_case(seed, library, model):
    """One edge sampled like an edge detector's output: (verdict, misfit, noise/truth)."""
    rng = np.random.default_rng(1000 + seed)
    k, w = float(np.exp(rng.uniform(np.log(0.3), np.log(100)))), rng.uniform(1.3, 1.95)
    R0, px = rng.uniform(10, 50), rng.uniform(0.1, 0.3)
    prof = xec_nlp.solve_xec(k, w, b=library.b_over_k * k, n=400).profile * R0
    arc = np.r_[0, np.cumsum(np.linalg.norm(np.diff(prof, axis=0), axis=1))]
    s = np.arange(0, arc[-1], 0.15 * px)
    rho, z = np.interp(s, arc, prof[:, 0]), np.interp(s, arc, prof[:, 1])
    one_side = rng.random() < 0.3
    gl = np.arange(prof[0, 0], prof[0, 0] + rng.uniform(0.5, 2) * R0, 5 * px)
    pts = [np.column_stack([rho, z]), np.column_stack([gl, 0 * gl])]
    if not one_side:
        pts += [np.column_stack([-rho, z]), np.column_stack([-gl, 0 * gl])]
    pts = np.vstack(pts)
    pts = pts + rng.normal(0, 0.3 * px, pts.shape)
    pts = np.vstack([pts, rng.uniform([-2 * R0, -0.5 * R0], [2 * R0, 2.5 * R0],
                                      (int(rng.integers(0, 8)), 2))])
    t = math.radians(rng.uniform(-3, 3))
    pts = pts @ np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]).T
    pts = rng.permutation(pts + rng.uniform(-100, 100, 2))
    down = rng.random() < 0.5
    fit = fit_profile(pts[:, 0], -pts[:, 1] if down else pts[:, 1], library, model=model)
    verdict = "within" if within(fit, k, w, R0) else ("flagged" if fit.flags else "WRONG")
    return verdict, fit.misfit, fit.noise / (0.3 * px), "misfit" in fit.flags


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser())
    ap.add_argument("--fields", type=int, default=40)
    ap.add_argument("--edges", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0, help="first seed")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    library = default_library(verbose=False)
    model = xec_nlp.XECModel(n=library.n)
    with markdown_output(args.md, "scripts.reports.independent_inputs"):
        counts, odd = {}, []
        for seed in range(args.seed, args.seed + args.fields):
            for j, (verdict, detail) in enumerate(field_case(seed, library, model)):
                counts[verdict] = counts.get(verdict, 0) + 1
                if verdict not in ("whole, within", "cut, refused", "cut, not found"):
                    odd.append(f"| {seed} | {j + 1} | {verdict} | {detail} |")
        print(f"{args.fields} fields (seeds {args.seed}-{args.seed + args.fields - 1}):\n")
        print("| spheres | count |\n|---|---|")
        for verdict in sorted(counts):
            print(f"| {verdict} | {counts[verdict]} |")
        if odd:
            print("\n| seed | sphere | verdict | detail |\n|---|---|---|---|")
            print("\n".join(odd))
        if args.edges:
            rows = [edge_case(seed, library, model) for seed in range(args.seed, args.seed + args.edges)]
            noise = np.array([r[2] for r in rows])
            print(f"\n{args.edges} edges sampled like an edge detector's: "
                  f"{sum(r[0] == 'within' for r in rows)} within, "
                  f"{sum(r[0] == 'flagged' for r in rows)} flagged, {sum(r[0] == 'WRONG' for r in rows)} wrong; "
                  f"misfit {min(r[1] for r in rows):.2f}-{max(r[1] for r in rows):.2f}, "
                  f"{sum(r[3] for r in rows)} flagged misfit; noise read {noise.min():.2f}-{noise.max():.2f}x the truth")


if __name__ == "__main__":
    main()
