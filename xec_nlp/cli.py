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


def _resolve_physical(args):
    given = [args.R0 is not None, args.gamma is not None]
    if not any(given) and args.W is None and args.K_range is None:
        return
    if not all(given):
        raise SystemExit("xec-sweep: physical input needs both --R0 [m] and --gamma [N/m]")
    if args.W is not None:
        args.w = [Params.from_physical(K=1.0, R0=args.R0, gamma=args.gamma, W=W).w for W in args.W]
    if args.K_range is not None:
        args.kmin, args.kmax = (Params.from_physical(K=K, R0=args.R0, gamma=args.gamma, W=1.0).k
                                for K in args.K_range)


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
    """Run the sweep described by parsed arguments; returns timing figures."""
    _resolve_physical(args)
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


def fit_main(argv=None) -> int:
    """``xec-fit profile.csv [more.csv ...]``: fit (k, w) to side-view edge profiles."""
    from . import fitting
    p = argparse.ArgumentParser(prog="xec-fit", description=fit_main.__doc__)
    p.add_argument("files", nargs="+", help="CSV files with columns x, z (edge points)")
    p.add_argument("--unit", default="um", choices=("m", "mm", "um", "nm"), help="length unit of x, z")
    p.add_argument("--library", help="profile library (.npz from a previous run or build_library)")
    p.add_argument("--save-library", help="write the library built here to this .npz")
    p.add_argument("--gamma", type=float, help="surface tension [N/m] for physical K and W")
    p.add_argument("--out", default="fit_out", help="folder for the overlay plots")
    args = p.parse_args(argv)
    scale = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9}[args.unit]
    if args.library:
        library = fitting.ProfileLibrary.load(args.library)
    else:
        print("building the default library (w 1.5..1.95 x k 0.1..100, n = 100) ...", file=sys.stderr)
        library = fitting.build_library(np.geomspace(0.1, 100, 40), np.linspace(1.5, 1.95, 10), n=100)
        if args.save_library:
            library.save(args.save_library)
    os.makedirs(args.out, exist_ok=True)
    print("| file | k | w | R0 [" + args.unit + "] | similarity | note |")
    print("|---|---|---|---|---|---|")
    status = 0
    for path in args.files:
        try:
            with open(path, newline="") as fh:
                rows = list(csv.DictReader(fh))
            x = np.array([float(r["x"]) for r in rows])
            z = np.array([float(r["z"]) for r in rows])
            fit = fitting.fit_profile(x, z, library, gamma=args.gamma, length_unit=scale)
        except (ValueError, KeyError, OSError) as err:
            print(f"| {path} | - | - | - | - | error: {err} |")
            status = 1
            continue
        print(f"| {path} | {fit.k:.4g} ± {fit.k_std:.2g} | {fit.w:.4f} ± {fit.w_std:.2g} | "
              f"{fit.R0:.4g} | {fit.similarity:.2e} | {fit.message} |")
        if fit.physical:
            print(f"|   | K = {fit.physical['K_Pa']:.4g} Pa | W = {fit.physical['W_N_per_m']:.4g} N/m | | | |")
        _overlay(fit, os.path.join(args.out, os.path.splitext(os.path.basename(path))[0] + "_fit.png"))
    return status


def _overlay(fit, path):
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for sign in (-1, 1):
        ax.plot(sign * fit.data_profile[:, 0], fit.data_profile[:, 1], color="black", lw=1.5,
                label="measured" if sign < 0 else None)
        ax.plot(sign * fit.model_profile[:, 0], fit.model_profile[:, 1], "--", color="tab:red",
                lw=1.5, label=f"XEC k={fit.k:.3g}, w={fit.w:.3f}" if sign < 0 else None)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("rho / R0")
    ax.set_ylabel("z / R0")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
