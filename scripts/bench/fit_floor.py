"""Benchmark of the fit at its floor (issue 30): one view, a field, a stack, a batch, and
the floors beside them (a warm solve, the sensitivities, the reading of a frame).

    python -m scripts.bench.fit_floor --make-inputs DIR [--images 100]
    python scripts/bench_against.py --rounds 3 REV scripts/bench/fit_floor.py -- \\
        --inputs DIR --json DIR/times.jsonl
    python -m scripts.bench.fit_floor --report DIR/times.jsonl [--md PAGE]

The inputs are rendered once, by this checkout, into ``DIR`` (``.npy`` frames and ``.png``
images), so that an older tree (which may lack the renderer) times the very same images.
Each run times, medians of ``--repeat`` after one call that builds what the model needs:
``fit_image`` of one sphere (k = 3, w = 1.8, R0 = 30 um) in a 1600 x 1200 frame at 0.2
um/px; ``fit_field`` of five spheres in such a frame; a stack of 600 x 400 frames (w 1.5 to
1.8), each warm-started from the last (the median frame); and the batch of ``--images``
five-sphere images on 2 worker processes (``xec_nlp.measure.batch.fit_files``).  The floors,
where the tree has them: a warm re-solve at the library's n, the profile's sensitivities
(``XECModel.profile_derivatives``) and reading a frame (``read_field`` and the edge map).
Each run appends one JSON line per measure to ``--json``, labelled ``old`` or ``new`` by
which tree's ``xec_nlp`` it imported; ``--report`` prints the medians over the rounds and
the ratios new / old.
"""
import argparse
import json
import os
import statistics
import time
import warnings

import numpy as np

import xec_nlp

PX = 0.2            # um per pixel
SHAPE = (1200, 1600)
STACK_SHAPE = (400, 600)
HERE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def make_inputs(folder, images, frames):
    """Render the inputs into ``folder`` (this checkout's renderer and solver)."""
    from skimage import io
    from xec_nlp.measure.fit import library as lib_mod
    from xec_nlp.testing import synthetic as syn
    os.makedirs(folder, exist_ok=True)
    bk = lib_mod.default_library(verbose=False).b_over_k

    def profile(k, w):
        return xec_nlp.solve_xec(k, w, b=bk * k, n=300).profile

    def field(rng):
        spheres, x = [], 0.0
        for R0 in (12.0, 18.0, 15.0, 20.0, 13.0):
            prof = profile(0.12 * R0, 1.8)
            half = float(prof[:, 0].max()) * R0
            x = (x + 0.5 * R0 + half) if spheres else 40 * PX + half
            spheres.append((prof, R0, x))
            x += half
        return syn.render_field(spheres, PX, SHAPE, rng=rng, glass_row=0.75, dust=5,
                                tilt_deg=1.0)[0]

    np.save(os.path.join(folder, "single.npy"), syn.render_field(
        [(profile(3.0, 1.8), 30.0, SHAPE[1] * PX / 2)], PX, SHAPE, rng=0, glass_row=0.75,
        tilt_deg=1.0)[0])
    np.save(os.path.join(folder, "field.npy"), field(0))
    for i, w in enumerate(np.linspace(1.5, 1.8, frames)):
        np.save(os.path.join(folder, f"frame{i:03d}.npy"), syn.render_field(
            [(profile(3.0, w), 25.0, 60.0)], PX, STACK_SHAPE, rng=i)[0])
    for i in range(images):
        io.imsave(os.path.join(folder, f"batch{i:03d}.png"), field(i + 1), check_contrast=False)


def _tree() -> str:
    package = os.path.dirname(os.path.realpath(xec_nlp.__file__))
    return "new" if os.path.dirname(package) == os.path.realpath(HERE) else "old"


def _median(func, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        func()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def run(args):
    from xec_nlp.measure.batch import fit_files
    library = xec_nlp.measure.default_library(verbose=False)
    model = xec_nlp.XECModel(n=library.n)
    folder = args.inputs
    single, field = (np.load(os.path.join(folder, f"{n}.npy")) for n in ("single", "field"))
    frames = [np.load(os.path.join(folder, f)) for f in sorted(os.listdir(folder))
              if f.startswith("frame")]
    times = {}
    xec_nlp.fit_image(single, PX, library, model=model)        # builds what the model needs
    times["fit_image, one sphere"] = _median(
        lambda: xec_nlp.fit_image(single, PX, library, model=model), args.repeat)
    xec_nlp.fit_field(field, PX, library, model=model)
    times["fit_field, five spheres"] = _median(
        lambda: xec_nlp.fit_field(field, PX, library, model=model), args.repeat)
    per_frame, previous = [], None
    for img in frames:
        t = time.perf_counter()
        previous = xec_nlp.fit_field(img, PX, library, model=model, warm_start=previous)
        per_frame.append(time.perf_counter() - t)
    times["stack frame, warm"] = statistics.median(per_frame[1:])
    times.update(_floors(library, model, single, args.repeat))
    paths = sorted(os.path.join(folder, f) for f in os.listdir(folder) if f.startswith("batch"))
    if paths:
        import concurrent.futures
        import tempfile
        with tempfile.TemporaryDirectory() as tmp, \
                concurrent.futures.ProcessPoolExecutor(2) as pool:
            t = time.perf_counter()
            fit_files(paths, library, os.path.join(tmp, "fits.csv"), executor=pool,
                      pixel_size=PX)
            times[f"batch of {len(paths)} five-sphere images, 2 workers"] = \
                time.perf_counter() - t
    tree = _tree()
    for name, seconds in times.items():
        print(f"| {name} | {seconds:.4f} |")
    if args.json:
        with open(args.json, "a") as fh:
            for name, seconds in times.items():
                fh.write(json.dumps({"tree": tree, "measure": name, "seconds": seconds}) + "\n")


def _floors(library, model, image, repeat):
    """The floors a fit stands on, where the tree has them."""
    out = {}
    bk = library.b_over_k
    sol = model.solve(3.0, 1.8, b=bk * 3.0)
    step = [sol]

    def warm():
        step[0] = model.solve(3.0 * (1.001 if len(step) % 2 else 1.0), 1.8, b=bk * 3.0,
                              warm_start=sol)
    out["floor: a warm re-solve (n = 100)"] = _median(warm, 5 * repeat)
    if hasattr(model, "profile_derivatives"):
        model.profile_derivatives(sol)
        out["floor: the profile's sensitivities"] = _median(
            lambda: model.profile_derivatives(sol), 5 * repeat)
    try:
        from xec_nlp.measure.read.field import read_field
        from xec_nlp.measure.edge.edge_map import edges_from_image
        from xec_nlp.measure.read.segment import load_image
    except ImportError:
        return out

    def reading():
        fld = read_field(load_image(image))
        edges_from_image(image, PX, z_down=None, _phases=fld.first_phases)
    out["floor: reading the one-sphere frame"] = _median(reading, repeat)
    return out


def report(path, md=None):
    records = [json.loads(line) for line in open(path) if line.strip()]
    names = list(dict.fromkeys(r["measure"] for r in records))
    lines = ["| measure | old [s] | new [s] | new / old | rounds |", "|---|---|---|---|---|"]
    for name in names:
        got = {t: [r["seconds"] for r in records if r["measure"] == name and r["tree"] == t]
               for t in ("old", "new")}
        med = {t: statistics.median(v) if v else None for t, v in got.items()}
        cells = [f"{med[t]:.3f}" if med[t] is not None else "-" for t in ("old", "new")]
        ratio = f"{med['new'] / med['old']:.2f}" if got["old"] and got["new"] else "-"
        lines.append(f"| {name} | {cells[0]} | {cells[1]} | {ratio} | "
                     f"{len(got['old'])} / {len(got['new'])} |")
    from .._shared import markdown_output
    with markdown_output(md, "scripts.bench.fit_floor"):
        print("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--make-inputs", metavar="DIR", help="render the inputs into DIR and stop")
    ap.add_argument("--images", type=int, default=100, help="batch images (--make-inputs)")
    ap.add_argument("--frames", type=int, default=8, help="stack frames (--make-inputs)")
    ap.add_argument("--inputs", metavar="DIR", help="time the inputs rendered into DIR")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", metavar="FILE", help="append each measure as a JSON line")
    ap.add_argument("--report", metavar="FILE", help="print the medians and ratios of FILE")
    ap.add_argument("--md", metavar="PAGE", help="with --report: also write the table here")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.make_inputs:
        make_inputs(args.make_inputs, args.images, args.frames)
    elif args.report:
        report(args.report, args.md)
    elif args.inputs:
        run(args)
    else:
        ap.error("give --make-inputs DIR, --inputs DIR or --report FILE")


if __name__ == "__main__":
    main()
