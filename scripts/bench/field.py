"""Benchmark of fields of view and stacks: a field of five spheres at
1600 x 1200 px against a single-sphere view of the same size, a stack frame
warm-started from the last against a cold one, and a batch of five-sphere images on
1 and on 2 worker processes, same run.  Ratios are the measure (machines differ).

    python -m scripts.bench.field [--repeat 2] [--frames 6] [--images 20] [--single F.npy]
                                  [--md PAGE]

Runs on older releases too: ``python -m scripts.bench.field --single one.npy
--images 0`` once here (it writes the single view), then ``scripts/bench_against.py
REV scripts.bench.field -- --single one.npy --images 0``: both trees time
``fit_image`` on that one image (each with its own default library); where
``fit_field`` is missing the rest is skipped.
"""
import argparse
import os
import statistics
import tempfile
import time
import warnings

import numpy as np

import xec_nlp
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
from .._shared import add_markdown_option, batch_walls, markdown_output, timed

PX = 0.2          # um per pixel
SHAPE = (1200, 1600)


def _field(bk, radii=(12.0, 18.0, 15.0, 20.0, 13.0), w=1.8, gap=0.5, rng=0):
    """Five spheres of one material (k = 0.12 R0 [um]) across the frame."""
    spheres, x = [], 0.0
    for R0 in radii:
        k = 0.12 * R0
        prof = xec_nlp.solve_xec(k, w, b=bk * k, n=300).profile
        half = float(prof[:, 0].max()) * R0
        x = (x + gap * R0 + half) if spheres else 40 * PX + half
        spheres.append((prof, R0, x))
        x += half
    return syn.render_field(spheres, PX, SHAPE, rng=rng, glass_row=0.75, dust=5, tilt_deg=1.0)[0]


def _single(bk, path=None, rng=0):
    """One sphere (k = 3, w = 1.8, R0 = 30 um) in a 1600 x 1200 frame; read from ``path``
    (a ``.npy``) when it exists, rendered and saved there when it does not, so that an
    older release (which lacks ``render_field``) is timed on the very same image."""
    if path and os.path.exists(path):
        return np.load(path)
    prof = xec_nlp.solve_xec(3.0, 1.8, b=bk * 3.0, n=300).profile
    img = syn.render_field([(prof, 30.0, SHAPE[1] * PX / 2)], PX, SHAPE, rng=rng,
                           glass_row=0.75, tilt_deg=1.0)[0]
    if path:
        np.save(path, img)
    return img


def main(argv=None):
    ap = add_markdown_option(argparse.ArgumentParser())
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--frames", type=int, default=6, help="frames of the stack")
    ap.add_argument("--images", type=int, default=20, help="five-sphere images in the batch")
    ap.add_argument("--single", help="a .npy of the single view: read if it exists, else written "
                    "(for scripts/bench_against.py: both trees time one image)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    with markdown_output(args.md, "scripts.bench.field"):
        run(args)


def _reading_time(img):
    """Seconds to read one frame as fit_field reads a one-sphere view (the frame, then
    its edge map from the same segmentation), without fitting it."""
    from xec_nlp.measure.read.field import read_field
    from xec_nlp.measure.edge.edge_map import edges_from_image
    from xec_nlp.measure.read.segment import load_image
    t = time.perf_counter()
    fld = read_field(load_image(img))
    edges_from_image(img, PX, z_down=None, _phases=fld.first_phases)
    return time.perf_counter() - t


def run(args):
    from xec_nlp.measure.fit.view import fit_image
    try:
        from xec_nlp.measure.fit.field import fit_field
    except ImportError:
        fit_field = None
    library = lib_mod.default_library(verbose=False)
    model = xec_nlp.XECModel(n=library.n)
    bk = library.b_over_k
    single = _single(bk, args.single)
    fit_image(single, PX, library, model=model)          # the model built and warm, as in a batch
    print(f"{SHAPE[1]} x {SHAPE[0]} px at {PX} um/px; median of {args.repeat}\n")
    print("| view | call | spheres fitted | time [s] | ratio to the single view |")
    print("|---|---|---|---|---|")
    _, t_image = timed(lambda: fit_image(single, PX, library, model=model), args.repeat)
    print(f"| one sphere (k = 3, R0 = 30 um) | fit_image | 1 | {t_image:.2f} | 1 |")
    if fit_field is None:
        print("\n(fit_field is not in this release: the rest is skipped)")
        return
    out, t_one = timed(lambda: fit_field(single, PX, library, model=model), args.repeat)
    print(f"| one sphere | fit_field | {len(out.fits)} | {t_one:.2f} | {t_one / t_image:.2f} |")
    field = _field(bk)
    out, t_five = timed(lambda: fit_field(field, PX, library, model=model), args.repeat)
    print(f"| five spheres (k 1.4-2.4, R0 12-20 um) | fit_field | {len(out.fits)} | {t_five:.2f} | "
          f"{t_five / t_image:.2f} |")

    frames = []
    for i, w in enumerate(np.linspace(1.5, 1.8, args.frames)):
        prof = xec_nlp.solve_xec(3.0, w, b=bk * 3.0, n=300).profile
        frames.append(syn.render_field([(prof, 25.0, 60.0)], PX, (400, 600), rng=i)[0])
    cold, warm, previous = [], [], None
    for img in frames:
        t = time.perf_counter()
        fit_field(img, PX, library, model=model)
        cold.append(time.perf_counter() - t)
        t = time.perf_counter()
        previous = fit_field(img, PX, library, model=model, warm_start=previous)
        warm.append(time.perf_counter() - t)
    c, wm = statistics.median(cold[1:]), statistics.median(warm[1:])
    read = statistics.median(_reading_time(img) for img in frames[1:])
    print(f"\n| stack of {args.frames} frames (600 x 400 px, one sphere, w 1.5 to 1.8) | "
          "median per frame [s] | ratio | the fit alone (less the reading) [s] | ratio |")
    print("|---|---|---|---|---|")
    print(f"| cold (library start) | {c:.2f} | 1 | {c - read:.2f} | 1 |")
    print(f"| warm-started from the last frame | {wm:.2f} | {wm / c:.2f} | {wm - read:.2f} | "
          f"{(wm - read) / (c - read):.2f} |")
    print(f"| reading a frame, warm or cold (read_field, edges_from_image) | {read:.3f} | "
          f"{read / c:.2f} | | |")

    if args.images <= 0:
        return
    from skimage import io
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for i in range(args.images):
            paths.append(os.path.join(tmp, f"field{i:03d}.png"))
            io.imsave(paths[-1], _field(bk, rng=i + 1))
        print(f"\n| batch of {args.images} five-sphere images | workers | wall [s] | per image [s] | "
              "spheres fitted |")
        print("|---|---|---|---|---|")
        for workers, wall, res in batch_walls(paths, library, tmp, pixel_size=PX):
            print(f"| | {workers} | {wall:.1f} | {wall / len(paths):.2f} | "
                  f"{sum(len(r.fits) for r in res)} of {5 * len(paths)} |")


if __name__ == "__main__":
    main()
