"""``xec-sweep``: continuation sweeps of the models in any parameter.  Room: *CLI*.

Checks the parsed options (:mod:`.sweep_options` defines them) and plans the
sweep (:func:`plan`), walks each row of the sweep by
:func:`xec_nlp.analyse.continuation` (:func:`run_sweep`), appends every point to
``sweep.csv`` and the profile store as it is solved (:mod:`.sweep_outputs`), and
draws the figures from what was written (:func:`make_figures`).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from dataclasses import dataclass, field

from ..analyse.continuation import continuation, point_params
from ..model.params import DEFAULT_B_OVER_K, Params, b_over_k_from_poisson
from ..progress import progress
from ..records import FolderLock, check_folder
from ..solve.auto_model import AutoXECModel
from ..solve.meniscus_model import MeniscusModel
from ..solve.tea_model import TEAModel
from ..solve.xec_model import XECModel
from ..transcribe.nlp import MAX_SEGMENTS, MAX_SEGMENTS_WHY
from .common import (EXIT_FAILED, EXIT_OK, command, finite, interruptible, output_errors,
                     physical_scale, usage_error)
from .sweep_figures import make_figures
from .sweep_options import PROG, SPLIT, SWEPT, _flags, _physical_values, _values, parser
# the records of a sweep, named here too (``from xec_nlp.cli.sweep import sweep_fields``)
from .sweep_outputs import _checked_rows, _consistent, _Repair, _row_key, _Writer  # noqa: F401
from .sweep_outputs import open_outputs, point_key, sweep_fields  # noqa: F401


@dataclass
class Plan:
    """A checked sweep: the walk axis, every parameter's values (dimensionless), the rest."""

    along: str
    values: dict                 # name -> list of float (b may be None: b = b_over_k k)
    b_over_k: float
    scale: tuple | None          # (R0 [m], gamma [N/m]) for the SI columns
    models: tuple
    n: int
    notes: list = field(default_factory=list)
    method: str = "auto"
    split: bool = False
    elastic: str = "hertz"

    @property
    def across(self) -> list:
        """Parameters with several values besides ``along``: the rows of the grid."""
        return [name for name in SWEPT if name != self.along and self.values[name] is not None
                and len(self.values[name]) > 1]

    def rows(self):
        """Fixed values of each row, ``{name: value}`` (``b`` may be None)."""
        names = self.across
        for combo in itertools.product(*(self.values[name] for name in names)):
            fixed = {name: (vals[0] if vals is not None else None) for name, vals in self.values.items()}
            fixed.update(zip(names, combo))
            yield fixed

    def point(self, model, fixed, value) -> Params:
        p = point_params(self.along, value, **fixed, b_over_k=self.b_over_k)
        return Params(p.k, p.w, p.s, math.inf, bond=p.bond) if model == "tea" else p

    def count(self) -> int:
        return len(self.models) * len(self.values[self.along]) * len(list(self.rows()))

    def points(self) -> set:
        """Every point of the sweep, as :func:`point_key`."""
        return {point_key(model, self.point(model, fixed, v)) for model in self.models
                for fixed in self.rows() for v in self.values[self.along]}

    def options(self) -> dict:
        """What shapes the sweep's results, as JSON values: the manifest ``run.json``
        stores it and ``--resume`` compares it (values rounded to 12 digits, as the
        points' keys)."""
        def rounded(vals):
            return None if vals is None else [float(f"{v:.12g}") for v in vals]
        out = {"command": PROG, "--n": self.n, "--method": self.method,
               "--elastic": self.elastic, "--model": list(self.models), "--vary": self.along,
               "SI columns (--R0 --gamma)": self.scale is not None,
               "b/k": float(f"{self.b_over_k:.12g}")}
        if self.scale is not None:
            out["--R0"], out["--gamma"] = rounded(self.scale)
        out.update({f"{name} values": rounded(vals) for name, vals in self.values.items()})
        return out


def plan(args) -> Plan:
    """Check the parsed options and turn them into a :class:`Plan`; a ValueError names the
    option and its valid range."""
    vary = args.vary or ["k"]
    if len(vary) > 2 or len(set(vary)) != len(vary):
        raise ValueError(f"--vary given as {' '.join(vary)}: give one parameter, or two different "
                         "ones for a grid")
    scale = physical_scale(args)
    physical = _physical_values(args, scale)
    values = {name: _values(args, name, name in vary, physical) for name in SWEPT}
    if values["b"] is not None and (args.b_over_k is not None or args.nu is not None):
        raise ValueError("b is given (--b/--B): drop --b-over-k and --nu, which set b = (b/k) k")
    if args.nu is not None:
        b_over_k = b_over_k_from_poisson(args.nu)
    elif args.b_over_k is not None:
        b_over_k = float(args.b_over_k)
        if not b_over_k >= 0:        # inf allowed: an incompressible network, no foot
            raise ValueError(f"--b-over-k = {b_over_k:g} must be >= 0 (inf allowed: no foot)")
    else:
        b_over_k = DEFAULT_B_OVER_K
    for name, vals in values.items():
        flag = _flags(name)[0]
        for v in vals or ():
            if name == "b":
                if not (v >= 0):
                    raise ValueError(f"--b = {v:g} must be >= 0 (inf allowed: no foot)")
                if math.isinf(v) and vary[0] == "b":
                    raise ValueError("--b inf cannot be walked to by continuation in b: give "
                                     "finite values with --vary b (b = inf, no foot, is a "
                                     "sweep of its own: --b inf --vary k)")
            elif name == "bond":
                finite(flag, v)                  # either sign: sessile or hanging
            else:
                finite(flag, v, low=0, low_open=name != "s_gf")
        if vals is not None and len(set(vals)) != len(vals):
            raise ValueError(f"the values of {name} repeat")
    if not 8 <= args.n <= MAX_SEGMENTS:
        raise ValueError(f"--n = {args.n} must be an integer in 8 .. {MAX_SEGMENTS} (XEC profile "
                         f"segments){MAX_SEGMENTS_WHY}")
    models = ("xec", "tea") if args.model == "both" else (args.model,)
    notes = []
    split = any(values[name] is not None for name in SPLIT)
    if split:
        if args.model == "tea":
            raise ValueError("the gel/fluid split needs the XEC model (its dry cap is the TEA limit)")
        if "tea" in models:
            notes.append("split gel/fluid surfaces: the TEA rows are left out (the XEC solve "
                         "compares its dry cap, the TEA state with the gel's tensions)")
        models = ("xec",)
        if args.method != "meniscus":
            notes.append("split gel/fluid surfaces: solved by the meniscus method")
        args.method = "meniscus"
    if values["b"] is not None and len(values["b"]) > 1 and "tea" in models:
        if args.model == "tea":
            raise ValueError("the TEA model has no bulk modulus: vary k, w or s with --model tea")
        models = ("xec",)
        notes.append("b has several values: TEA (no bulk modulus) left out")
    if args.method == "meniscus" and "xec" in models:
        if any(math.isinf(v) for v in (values["b"] if values["b"] is not None else [b_over_k])):
            raise ValueError("--method meniscus needs a finite bulk modulus (b = inf: no foot)")
    out = Plan(along=vary[0], values=values, b_over_k=b_over_k, scale=scale, models=models,
               n=args.n, notes=notes, method=args.method, split=split,
               elastic=args.elastic)
    for model in out.models:       # every point's parameters checked before anything runs
        for fixed in out.rows():
            for v in values[out.along]:
                out.point(model, fixed, v)
    return out


def xec_solver(pl: Plan):
    """The XEC model of ``--method``: auto (profile or meniscus by k), profile, meniscus."""
    if pl.method == "meniscus":
        return MeniscusModel(n=pl.n, split=pl.split, elastic=pl.elastic)
    return (AutoXECModel if pl.method == "auto" else XECModel)(n=pl.n, elastic=pl.elastic)


def run_sweep(pl: Plan, out, resume=False, figures=True, quiet=False, stop=lambda: False) -> dict:
    """Run a checked sweep into folder ``out``; returns ``{"timing": ..., "summaries": ...,
    "failed": ..., "written": ...}`` (``summaries``: each walk's :meth:`Sweep.summary
    <xec_nlp.analyse.continuation.Sweep.summary>`, with what its branch checks cost).
    One run at a time per folder (:class:`~xec_nlp.records.FolderLock`); ``stop()`` true
    after a point: :class:`~xec_nlp.cli.common.Interrupted`."""
    out = check_folder(out)
    with FolderLock(out, PROG), output_errors(out):
        table, store, done, repair = open_outputs(pl, out, resume)
        note = repair.note() if repair is not None else None
        if note:
            print(f"{PROG}: note: {note}", file=sys.stderr)
        solvers = {"tea": TEAModel(n_profile=pl.n, elastic=pl.elastic), "xec": xec_solver(pl)}
        timing, summaries = {}, {}
        todo_total = len(pl.points() - done)
        with progress(total=todo_total, desc="sweep", unit="pt") as bar:
            writer = _Writer(table, store, pl.scale, bar, quiet, stop,
                             options=(pl.n, pl.method))
            try:
                for model in pl.models:
                    for fixed in pl.rows():
                        todo = [v for v in pl.values[pl.along]
                                if point_key(model, pl.point(model, fixed, v)) not in done]
                        if not todo:
                            continue
                        kwargs = {name: v for name, v in fixed.items() if name != pl.along}
                        t0 = time.perf_counter()
                        sweep = continuation(todo, vary=pl.along, b_over_k=pl.b_over_k,
                                             model=model, solver=solvers[model],
                                             on_solution=writer, **kwargs)
                        label = " ".join(f"{name}={v:g}" for name, v in kwargs.items()
                                         if name in pl.across)
                        timing[(model, label)] = time.perf_counter() - t0
                        summaries[(model, label)] = sweep.summary()
                        for line in sweep.log:
                            bar.write(f"[{model}] {line}")
            finally:
                table.close()
                store.close()
        if figures:
            make_figures(out, pl, solvers["xec"])
    return {"timing": timing, "summaries": summaries, "failed": writer.failed,
            "written": writer.written}


@command(PROG)
def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        pl = plan(args)
    except ValueError as err:
        return usage_error(PROG, err)
    for note in pl.notes:
        print(f"{PROG}: note: {note}", file=sys.stderr)
    t0 = time.perf_counter()
    with interruptible(PROG) as stop:
        result = run_sweep(pl, args.out, resume=args.resume, figures=not args.no_figures,
                           quiet=args.quiet, stop=stop)
    total = time.perf_counter() - t0
    for (model, label), seconds in result["timing"].items():
        # the walk's summary: its points, iterations, and the branch checks' cost
        summary = result["summaries"].get((model, label))
        print(f"{model}{' ' + label if label else ''}: {seconds:.2f} s"
              + (f" ({summary})" if summary else ""), file=sys.stderr)
    wrote = "sweep.csv, profiles.f8 + profiles_index.csv" + ("" if args.no_figures else " and figures")
    print(f"wrote {wrote} to {args.out} in {total:.1f} s", file=sys.stderr)
    if result["failed"]:
        print(f"{PROG}: {result['failed']} points did not converge (their status is in "
              "sweep.csv)", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
