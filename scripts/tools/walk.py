"""Walk one image through ``fit_field`` and print the modules of ``xec_nlp.measure`` it
passes, in order: how the data flows through the measurement room's stages.

    python -m scripts.tools.walk [--spheres 3]

A *stay* is a run of function calls inside one module (its callees in other rooms, the
solver say, do not end it; methods of the data objects a stage hands on, such as a
``LevelledEdge``'s, are not counted); a *return* is a stay in a module (or stage) already
left once.  ``fit.field`` is the walk's driver: it reads the field once, then hands each
sphere's outline to the edge stage and its edge to the fit.
The view is rendered by ``xec_nlp.testing.synthetic.render_field``; a small library
keeps the fit quick.
"""
import argparse
import sys

import numpy as np

import xec_nlp
from xec_nlp.measure.fit.library import build_library
from xec_nlp.testing import synthetic


def trace(call):
    """``call()`` run under a profiler: the modules of ``xec_nlp.measure`` it enters, one
    entry per stay."""
    stays = []

    def hook(frame, event, arg):
        code = frame.f_code
        if event != "call" or code.co_name.startswith("<") or code.co_varnames[:1] == ("self",):
            return                    # comprehensions, and methods of the stages' data objects
        name = frame.f_globals.get("__name__", "")
        if name.startswith("xec_nlp.measure.") and (not stays or stays[-1] != name):
            stays.append(name)

    sys.setprofile(hook)
    try:
        call()
    finally:
        sys.setprofile(None)
    return stays


def returns(stays):
    """Stays in a name already left once."""
    seen, count = set(), 0
    for i, name in enumerate(stays):
        if name in seen and stays[i - 1] != name:
            count += 1
        seen.add(name)
    return count


def merged(names):
    out = []
    for name in names:
        if not out or out[-1] != name:
            out.append(name)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--spheres", type=int, default=3)
    args = ap.parse_args(argv)
    library = build_library(np.geomspace(0.5, 50, 9), [1.5, 1.7, 1.85], n=60)
    model = xec_nlp.XECModel(n=60)
    prof = xec_nlp.solve_xec(5.0, 1.7, n=100).profile
    spheres = [(prof, 15.0, 40.0 + 70.0 * i) for i in range(args.spheres)]
    img, _ = synthetic.render_field(spheres, 0.3, (260, int(80 + 233 * args.spheres)), rng=1)
    stays = trace(lambda: xec_nlp.fit_field(img, 0.3, library, model=model))
    stages = merged(".".join(s.split(".")[:3]) for s in stays)
    short = [s.replace("xec_nlp.measure.", "") for s in merged(stays)]
    print(f"{len(stays)} stays in {len(set(stays))} modules, {returns(stays)} returns to a module "
          f"already left")
    print(f"stages in order: {' -> '.join(s.replace('xec_nlp.measure.', '') for s in stages)}")
    print(f"{len(stages)} stage stays, {returns(stages)} returns to a stage already left")
    print("walk: " + " > ".join(short))


if __name__ == "__main__":
    main()
