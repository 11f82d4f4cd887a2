"""Energy-landscape figures (the paper's Fig. 3B-E, for TEA and XEC).

    python -m scripts.figures.landscape --out landscape_out [--nk 12] [--n 200]

Writes bands.csv (one row per model, eps and k: minimiser and band limits in
h and R), tea_landscape.png (Fig. 3E), band_plane.png (Fig. 3B), h_bands.png
and R_bands.png (Fig. 3C-D).
"""
import argparse
import csv
import os
import sys
import time

import numpy as np

from xec_nlp.analyse.bands import energy_band


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="landscape_out")
    ap.add_argument("--kmin", type=float, default=0.1)
    ap.add_argument("--kmax", type=float, default=200.0)
    ap.add_argument("--nk", type=int, default=12)
    ap.add_argument("--eps", type=float, nargs="+", default=[0.01, 0.1])
    ap.add_argument("--w", type=float, default=1.95)
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--models", nargs="+", default=["tea", "xec"])
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    ks = np.geomspace(args.kmin, args.kmax, args.nk)
    table = {}
    with open(os.path.join(args.out, "bands.csv"), "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["model", "eps", "k", "w", "h", "R", "h_low", "h_high", "R_low", "R_high",
                         "energy", "constrained_solves", "seconds"])
        for model in args.models:
            for eps in args.eps:
                cols = {key: [] for key in ("k", "h", "R", "h_low", "h_high", "R_low", "R_high")}
                for k in ks:
                    t0 = time.perf_counter()
                    band = energy_band(k, args.w, eps=eps, model=model, n=args.n)
                    dt = time.perf_counter() - t0
                    sol = band.minimum
                    row = [model, eps, k, args.w, sol.h, sol.R, *band.h_range, *band.R_range,
                           sol.energy, band.solves, dt]
                    writer.writerow(row)
                    fh.flush()
                    for key, value in zip(cols, [k, sol.h, sol.R, *band.h_range, *band.R_range]):
                        cols[key].append(value)
                    print(f"[{model}] eps={eps:g} k={k:<8.4g} h in {band.h_range[0]:.4f}..{band.h_range[1]:.4f} "
                          f"R in {band.R_range[0]:.4f}..{band.R_range[1]:.4f} ({dt:.2f} s)",
                          file=sys.stderr, flush=True)
                table[(model, eps)] = {key: np.array(v) for key, v in cols.items()}
    figures(table, args)


def figures(table, args):
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt

    from xec_nlp import plotting
    ax = plotting.plot_tea_landscape(1.0, args.w)
    ax.figure.savefig(os.path.join(args.out, "tea_landscape.png"), dpi=120)
    plt.close(ax.figure)
    widest = max(args.eps)
    ax = plotting.plot_band_plane({key: v for key, v in table.items() if key[1] == widest})
    ax.set_title(f"minimum and {100 * widest:g} % band in the (h, R) plane, k = {args.kmin:g}..{args.kmax:g}")
    ax.figure.savefig(os.path.join(args.out, "band_plane.png"), dpi=120)
    plt.close(ax.figure)
    for name in ("h", "R"):
        sub = {key: {"k": v["k"], "value": v[name], "low": v[f"{name}_low"], "high": v[f"{name}_high"]}
               for key, v in table.items()}
        ax = plotting.plot_band_vs_k(sub, name)
        ax.set_title(f"{name} against k, w = {args.w:g}, with energy bands")
        ax.figure.savefig(os.path.join(args.out, f"{name}_bands.png"), dpi=120)
        plt.close(ax.figure)


if __name__ == "__main__":
    main()
