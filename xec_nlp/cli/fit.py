"""Command-line entry points.  Room: *CLI*: arguments, progress lines, files.

``xec-sweep`` runs the paper's default sweep (w = 1.95, s = 1, b = 3k, 40
values of k log-spaced over 0.1–200, XEC and TEA) and writes, to the output
folder:

* ``sweep.csv``: one row per (model, w, k), appended as each point finishes;
* ``profiles.npz``: every profile, keyed ``"<model>_w<w>_k<k>"``;
* ``morphologies.png``, ``energy_terms.png``, ``cap_geometry.png``.
"""

from __future__ import annotations

import argparse
import csv
import functools
import math
import os
import sys
import time

import numpy as np

from .continuation import continuation
from .params import Params, b_over_k_from_poisson
from .solution import ROW_FIELDS
from .solver import TEAModel, XECModel

MORPHOLOGY_KS = (0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200)


def _parser():
    p = argparse.ArgumentParser(prog="xec-sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("--w", type=float, nargs="+", default=[1.95], help="adhesion w = W/gamma")
    p.add_argument("--kmin", type=float, default=0.1)
    p.add_argument("--kmax", type=float, default=200.0)
    p.add_argument("--nk", type=int, default=40, help="number of k values (log-spaced)")
    p.add_argument("--n", type=int, default=200, help="XEC profile segments")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--b-over-k", type=float, default=3.0, help="b/k (default 3, the paper's)")
    g.add_argument("--nu", type=float, help="Poisson ratio: b/k = (1-nu^2)/(4(1-2nu))")
    p.add_argument("--model", choices=("both", "xec", "tea"), default="both")
    p.add_argument("--out", default="sweep_out", help="output folder")
    p.add_argument("--resume", action="store_true", help="skip points already in sweep.csv")
    p.add_argument("--no-figures", action="store_true")
    phys = p.add_argument_group("physical units (instead of k and w)")
    phys.add_argument("--R0", type=float, help="sphere radius [m]")
    phys.add_argument("--gamma", type=float, help="surface tension [N/m]")
    phys.add_argument("--W", type=float, nargs="+", help="adhesion energy [N/m] (sets w)")
    phys.add_argument("--K-range", type=float, nargs=2, metavar=("KMIN", "KMAX"),
                      help="rigidity range [Pa] (sets kmin, kmax)")
    return p


def _positive(name, value):
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value} must be a finite value > 0")
    return value


def _resolve_physical(args):
    """SI options -> dimensionless ``w`` and ``k`` range (``k = K R0 / gamma``,
    ``w = W / gamma``); a ValueError names the option and its valid range."""
    if all(v is None for v in (args.R0, args.gamma, args.W, args.K_range)):
        return
    if args.R0 is None or args.gamma is None:
        raise ValueError("physical input needs both --R0 [m] and --gamma [N/m]")
    R0, gamma = _positive("--R0 [m]", args.R0), _positive("--gamma [N/m]", args.gamma)
    if args.W is not None:
        for W in args.W:
            if not (math.isfinite(W) and 0 < W < 2 * gamma):
                raise ValueError(f"--W = {W} N/m must lie in (0, 2 gamma) = (0, {2 * gamma:g}) N/m")
        args.w = [W / gamma for W in args.W]
    if args.K_range is not None:
        Kmin, Kmax = (_positive("--K-range [Pa]", K) for K in args.K_range)
        if not Kmin < Kmax:
            raise ValueError(f"--K-range {Kmin:g} {Kmax:g}: need KMIN < KMAX [Pa]")
        args.kmin, args.kmax = Kmin * R0 / gamma, Kmax * R0 / gamma


def _key(model, w, k):
    return f"{model}_w{w:.6g}_k{k:.6g}"


def _done_keys(path):
    if not os.path.exists(path):
        return set()
    with open(path, newline="") as fh:
        return {_key(r["model"], float(r["w"]), float(r["k"])) for r in csv.DictReader(fh)}


def _read_table(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    numeric = {"model", "status", "success"}
    return rows, {key: np.array([r[key] if key in numeric else float(r[key]) for r in rows])
                  for key in ROW_FIELDS}


class _Writer:
    """Appends one CSV row and one profile per solved point, flushed at once."""

    def __init__(self, out):
        self.csv_path = os.path.join(out, "sweep.csv")
        self.npz_path = os.path.join(out, "profiles.npz")
        new = not os.path.exists(self.csv_path)
        self.fh = open(self.csv_path, "a", newline="")
        self.writer = csv.DictWriter(self.fh, fieldnames=ROW_FIELDS)
        if new:
            self.writer.writeheader()
            self.fh.flush()
        self.profiles = dict(np.load(self.npz_path)) if os.path.exists(self.npz_path) else {}

    def __call__(self, sol):
        row = sol.as_row()
        self.writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self.profiles[_key(sol.model, sol.params.w, sol.params.k)] = sol.profile
        tmp = self.npz_path + ".tmp.npz"
        np.savez(tmp, **self.profiles)
        os.replace(tmp, self.npz_path)
        p = sol.params
        print(f"[{sol.model}] w={p.w:g} k={p.k:<9.4g} U={sol.energy:+.8f} it={sol.iterations:<3d} "
              f"{1e3 * sol.wall_time:7.1f} ms {'ok' if sol.success else sol.status}",
              file=sys.stderr, flush=True)

    def close(self):
        self.fh.close()


def run_sweep(args) -> dict:
    """Run the sweep described by parsed arguments (physical options already
    resolved by :func:`_resolve_physical`); returns timing figures."""
    b_over_k = b_over_k_from_poisson(args.nu) if args.nu is not None else args.b_over_k
    ks = np.geomspace(args.kmin, args.kmax, args.nk)
    os.makedirs(args.out, exist_ok=True)
    if not args.resume:
        for name in ("sweep.csv", "profiles.npz"):
            path = os.path.join(args.out, name)
            if os.path.exists(path):
                os.remove(path)
    done = _done_keys(os.path.join(args.out, "sweep.csv"))
    writer = _Writer(args.out)
    models = ("xec", "tea") if args.model == "both" else (args.model,)
    solvers = {"xec": XECModel(n=args.n), "tea": TEAModel(n_profile=args.n)}
    timing = {}
    try:
        for model in models:
            for w in args.w:
                todo = [k for k in ks if _key(model, w, k) not in done]
                if not todo:
                    continue
                t0 = time.perf_counter()
                sweep = continuation(todo, w=w, b_over_k=b_over_k, model=model,
                                     solver=solvers[model], on_solution=writer)
                timing[(model, w)] = time.perf_counter() - t0
                for line in sweep.log:
                    print(f"[{model}] {line}", file=sys.stderr)
    finally:
        writer.close()
    if not args.no_figures:
        make_figures(args.out, solvers["xec"], b_over_k)
    return timing


def make_figures(out, xec_model, b_over_k, w=None):
    """The three PNGs of the sweep, from ``sweep.csv`` (plus a small
    continuation over :data:`MORPHOLOGY_KS` for the morphologies)."""
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt

    from . import plotting

    _, table = _read_table(os.path.join(out, "sweep.csv"))
    ws = sorted(set(table["w"]))
    w = ws[len(ws) // 2] if w is None else w
    if 1.95 in ws:
        w = 1.95
    pick = {m: {key: col[(table["model"] == m) & (table["w"] == w)] for key, col in table.items()}
            for m in ("xec", "tea")}
    xec_t = pick["xec"] if pick["xec"]["k"].size else None
    tea_t = pick["tea"] if pick["tea"]["k"].size else None
    for name, func in (("energy_terms.png", plotting.plot_energy_terms),
                       ("cap_geometry.png", plotting.plot_cap_geometry)):
        ax = func(xec_t if xec_t is not None else tea_t, tea_t if xec_t is not None else None)
        ax.set_title(f"w = {w:g}, b/k = {b_over_k:g}")
        ax.figure.tight_layout()
        ax.figure.savefig(os.path.join(out, name), dpi=120)
        plt.close(ax.figure)
    morph = continuation(MORPHOLOGY_KS, w=w, b_over_k=b_over_k, solver=xec_model)
    ax = plotting.plot_morphologies(list(morph))
    ax.figure.tight_layout()
    ax.figure.savefig(os.path.join(out, "morphologies.png"), dpi=120)
    plt.close(ax.figure)


def sweep_main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        _resolve_physical(args)
        for w in args.w:
            Params(k=1.0, w=w)
        if args.kmin <= 0 or args.kmax <= args.kmin or not math.isfinite(args.kmax):
            raise ValueError(f"need 0 < kmin < kmax < inf, got kmin={args.kmin}, kmax={args.kmax}")
        if args.nk < 1:
            raise ValueError(f"--nk = {args.nk} must be >= 1")
    except ValueError as err:
        print(f"xec-sweep: {err}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    timing = run_sweep(args)
    total = time.perf_counter() - t0
    for (model, w), seconds in timing.items():
        print(f"{model} w={w:g}: {seconds:.2f} s", file=sys.stderr)
    print(f"wrote {args.out}/sweep.csv, profiles.npz and figures in {total:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(sweep_main())


UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9}


def _fit_parser():
    p = argparse.ArgumentParser(
        prog="xec-fit",
        description="Fit the XEC model (k, w, R0) to side views of adhered spheres: CSV files of "
                    "edge points (columns x, z) or images (PNG, TIFF, BMP, JPEG). Writes fits.csv "
                    "(one row per file, as each finishes) and an overlay PNG per file. "
                    "Exit status: 0 all fitted, 1 some file failed, 2 bad usage.")
    p.add_argument("files", nargs="+", help="CSV edge files or images")
    p.add_argument("--unit", default="um", choices=tuple(UNITS),
                   help="length unit of CSV coordinates and of --pixel-size (default um)")
    p.add_argument("--pixel-size", type=float, help="pixel size of the images, in --unit")
    p.add_argument("--z-down", choices=("auto", "yes", "no"), default="auto",
                   help="CSV z points down (image rows)? default: detected")
    p.add_argument("--library", help="profile library .npz (default: the cached default library, "
                                     "k 0.05-500, w 1.0-1.98)")
    p.add_argument("--gamma", type=float, help="surface tension [N/m]: K [Pa] and W [N/m] per file")
    p.add_argument("--population", action="store_true",
                   help="fit gamma and W of the material from all files (needs --K)")
    p.add_argument("--K", type=float, help="rigidity K of the material [Pa] (with --population)")
    p.add_argument("--workers", type=int, default=1, help="processes for many files (default 1)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="fit on a Dask distributed scheduler at ADDRESS ('local': a local cluster "
                        "of --workers processes); needs the [dask] extra")
    p.add_argument("--resume", action="store_true", help="skip files already in fits.csv")
    p.add_argument("--out", default="fit_out", help="output folder")
    return p


def fit_main(argv=None) -> int:
    """``xec-fit``: see ``xec-fit --help``."""
    from .measure import library as lib_mod
    from .measure.batch import fit_files, is_image
    from .measure.population import fit_population
    parser = _fit_parser()
    args = parser.parse_args(argv)
    try:
        import scipy.spatial  # noqa: F401  (edge ingestion)
        if any(is_image(f) for f in args.files):
            import skimage  # noqa: F401
    except ImportError:
        parser.error("fitting needs the image extra: pip install 'xec_nlp[image]'")
    for path in args.files:
        if not os.path.exists(path):
            parser.error(f"file {path} does not exist")
    images = [f for f in args.files if is_image(f)]
    if images and not (args.pixel_size and math.isfinite(args.pixel_size) and args.pixel_size > 0):
        parser.error("--pixel-size (> 0, in --unit) is needed for images")
    if args.gamma is not None and not (math.isfinite(args.gamma) and args.gamma > 0):
        parser.error(f"--gamma = {args.gamma} must be > 0 [N/m]")
    if args.population and not (args.K and math.isfinite(args.K) and args.K > 0):
        parser.error("--population needs --K > 0 [Pa]")
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.dask:
        try:
            import distributed  # noqa: F401
        except ImportError:
            parser.error("--dask needs the dask extra: pip install 'xec_nlp[dask]'")
    if args.library and not os.path.exists(args.library):
        parser.error(f"--library {args.library} does not exist")
    library = lib_mod.ProfileLibrary.load(args.library) if args.library else lib_mod.default_library()
    os.makedirs(args.out, exist_ok=True)
    csv_path = os.path.join(args.out, "fits.csv")
    options = {"pixel_size": args.pixel_size, "length_unit": UNITS[args.unit], "gamma": args.gamma,
               "z_down": {"auto": None, "yes": True, "no": False}[args.z_down]}
    print(f"| file | k | w | R0 [{args.unit}] | rms / noise | note |")
    print("|---|---|---|---|---|---|")

    def report(res):
        if res.error is not None:
            print(f"| {res.path} | - | - | - | - | error: {res.error} |")
            return
        fit = res.fit
        note = "; ".join([fit.message] + fit.warnings)
        print(f"| {res.path} | {fit.k:.4g} ± {fit.k_std:.2g} | {fit.w:.4f} ± {fit.w_std:.2g} | "
              f"{fit.R0:.4g} ± {fit.R0_std:.2g} | {fit.residual_rms / max(fit.noise, 1e-300):.2f} | {note} |")
        if fit.physical:
            print(f"|   | K = {fit.physical['K_Pa']:.4g} Pa | W = {fit.physical['W_N_per_m']:.4g} N/m | | | |")
        _overlay(fit, res.path, os.path.join(args.out, os.path.splitext(os.path.basename(res.path))[0]
                                             + "_fit.png"))

    run = functools.partial(fit_files, args.files, library, csv_path, resume=args.resume,
                            on_result=report, **options)
    if args.dask:
        from distributed import Client
        client = (Client(n_workers=args.workers, threads_per_worker=1, dashboard_address=None)
                  if args.dask == "local" else Client(args.dask))
        with client:
            results = run(executor=client.get_executor())
    elif args.workers > 1:
        import concurrent.futures
        with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
            results = run(executor=pool)
    else:
        results = run()
    fits = [r.fit for r in results if r.fit is not None]
    status = 1 if any(r.error for r in results) else 0
    if args.population:
        if not fits:
            print("xec-fit: no fit succeeded: no population fit", file=sys.stderr)
            return 1
        pop = fit_population(fits, args.K, length_unit=UNITS[args.unit])
        print(f"\npopulation of {len(fits)} spheres: gamma = {1e3 * pop.gamma:.2f} ± "
              f"{1e3 * pop.gamma_std:.2f} mN/m, W = {1e3 * pop.W:.2f} ± {1e3 * pop.W_std:.2f} mN/m "
              f"(Birge ratio {pop.birge_ratio:.2f})")
        from . import plotting
        import matplotlib
        matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
        ax = plotting.plot_population(pop)
        ax.figure.tight_layout()
        ax.figure.savefig(os.path.join(args.out, "population.png"), dpi=120)
    print(f"wrote {csv_path}", file=sys.stderr)
    return status


def _overlay(fit, source, path):
    """The model over the raw edge points (and over the image, for images)."""
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt
    from . import plotting
    emap = fit.edge_map
    if emap is not None:
        ax = plotting.plot_edge_map(emap, image=source, fit=fit)
    else:
        fig, ax = plt.subplots(figsize=(6, 3.5))
        e = fit.edge
        ax.plot(e.points[:, 0], e.points[:, 1], ".", ms=1.5, color="0.3", label="edge points (levelled)")
        curve = fit.model_curve()
        ax.plot(curve[:, 0], curve[:, 1], "-", color="tab:red", lw=1.2,
                label=f"XEC k={fit.k:.3g}±{fit.k_std:.2g}, w={fit.w:.3f}±{fit.w_std:.3f}")
        ax.set_xlim(e.points[:, 0].min(), e.points[:, 0].max())
        ax.set_aspect("equal")
        ax.legend(fontsize=7)
    ax.figure.tight_layout()
    ax.figure.savefig(path, dpi=120)
    plt.close(ax.figure)
