"""Benchmark of the image path: edge extraction and image-to-fit
time at about 1000 x 600 pixels with the library loaded, and a batch of
images on 1 and on 2 worker processes, same run.

    python -m scripts.bench.image [--images 100] [--repeat 5]
"""
import argparse
import os
import tempfile
import time
import warnings

import numpy as np

import xec_nlp
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
from xec_nlp.measure.edge.edge_map import edges_from_image
from xec_nlp.measure.fit.view import fit_image

from .._shared import batch_walls


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--images", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from skimage import io
    t0 = time.perf_counter()
    library = lib_mod.default_library()
    print(f"default library ({library.describe()}): {time.perf_counter() - t0:.1f} s to load or build")
    model = xec_nlp.XECModel(n=library.n)
    bk = library.b_over_k
    cases = [(0.5, 1.7), (3.0, 1.85), (30.0, 1.9)]
    print("\n| k | w | image [px] | edge extraction [s] | image to fit [s] | k error | w error |")
    print("|---|---|---|---|---|---|---|")
    for k, w in cases:
        prof = xec_nlp.solve_xec(k, w, b=bk * k, n=400).profile
        # 1000 columns: the crop is 2 (rho0 + 1) R0 wide
        R0, width = 30.0, 2 * (prof[0, 0] + 1.0)
        ps = R0 * width / 1000
        img, _ = syn.render_side_view(prof, R0, ps, rng=1, psf_px=1.5, tilt_deg=1.0, gradient=0.3,
                                      margin=max(0.35, (600 * ps / R0 - prof[-1, 1]) / 2))
        model.solve(k, w, b=bk * k)   # the model built and warm once, as in a batch
        te, tf = [], []
        for _ in range(args.repeat):
            t = time.perf_counter()
            edges_from_image(img, ps)
            te.append(time.perf_counter() - t)
            t = time.perf_counter()
            fit = fit_image(img, ps, library, model=model)
            tf.append(time.perf_counter() - t)
        print(f"| {k:g} | {w:g} | {img.shape[1]} x {img.shape[0]} | {np.median(te):.3f} | "
              f"{np.median(tf):.2f} | {100 * (fit.k / k - 1):+.2f} % | {fit.w - w:+.4f} |")
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for i in range(args.images):
            k, w = float(np.exp(rng.uniform(np.log(0.3), np.log(100)))), float(rng.uniform(1.4, 1.95))
            prof = xec_nlp.solve_xec(k, w, b=bk * k, n=200).profile
            img, _ = syn.render_side_view(prof, rng.uniform(10, 60), 0.2, rng=i, psf_px=1.5,
                                          tilt_deg=rng.uniform(-2, 2))
            paths.append(os.path.join(tmp, f"sphere{i:03d}.png"))
            io.imsave(paths[-1], img)
        print(f"\n| batch of {args.images} images (median {int(np.median([io.imread(p).size for p in paths]))} px) "
              "| workers | wall [s] | per image [s] | failed |")
        print("|---|---|---|---|---|")
        for workers, wall, res in batch_walls(paths, library, tmp, pixel_size=0.2):
            print(f"| | {workers} | {wall:.1f} | {wall / len(paths):.2f} | "
                  f"{sum(r.error is not None for r in res)} |")

if __name__ == "__main__":
    main()
