"""Stability report on stiff and extreme cases.

Grid: k in [1e-3, 1e5] (9 decades), w in {0.2, 0.5, 1.0, 1.5, 1.95, 1.999},
b/k in {0.1, 1, 10, 1e3, 1e5, inf}, n in {25, 100, 400, 1600}.  For each case:
success, iterations, final constraint violation and KKT residual (evaluated
independently of IPOPT), U against the TEA bound, whether the result lies
on the spurious h -> 0 branch, and the largest angle by which the profile turns
at a vertex (above 90 degrees it folds, see ``xec_nlp.solve.outcome.FOLD_TURN``).  Writes stability.csv (incrementally),
stability.md (success rate by region) and stability_iterations.png (heat map
of mean iterations over (k, w)).

    python -m scripts.reports.stability --out stability_out [--ns 25 100 400 1600]
"""
import argparse
import csv
import math
import os
import time

import numpy as np

import xec_nlp
from xec_nlp.model import geometry
from xec_nlp.progress import progress
from xec_nlp.analyse.landscape import kkt_residuals

KS = [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5]
WS = [0.2, 0.5, 1.0, 1.5, 1.95, 1.999]
BK = [0.1, 1.0, 10.0, 1e3, 1e5, math.inf]
FIELDS = ["n", "k", "w", "b_over_k", "success", "status", "iterations", "seconds", "energy",
          "tea_energy", "above_tea", "spurious", "constraint_violation", "stationarity",
          "complementarity", "h", "R", "contact_radius", "foot_volume", "largest_turn_deg",
          "error"]


def run_case(model, k, w, bk, tea):
    t0 = time.perf_counter()
    try:
        sol = model.solve(k, w, b=bk * k, raise_on_failure=False)
    except Exception as err:  # a clear error is a documented outcome, not a crash
        return {"success": False, "status": type(err).__name__, "error": str(err)[:200],
                "seconds": time.perf_counter() - t0}
    res = kkt_residuals(sol, model.tea if math.isinf(bk) else model)
    return {"success": sol.success, "status": sol.status, "iterations": sol.iterations,
            "seconds": time.perf_counter() - t0, "energy": sol.energy, "tea_energy": tea.energy,
            "above_tea": sol.energy - tea.energy, "spurious": bool(sol.h < 1e-3 or sol.R > 100 * max(tea.R, 1.0)),
            **res, "h": sol.h, "R": sol.R, "contact_radius": sol.contact_radius,
            "foot_volume": sol.foot_volume,
            "largest_turn_deg": math.degrees(geometry.largest_turn(sol.profile)), "error": ""}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="stability_out")
    ap.add_argument("--ns", type=int, nargs="+", default=[25, 100, 400, 1600])
    ap.add_argument("--ks", type=float, nargs="+", default=KS)
    ap.add_argument("--ws", type=float, nargs="+", default=WS)
    ap.add_argument("--bk", type=float, nargs="+", default=BK)
    ap.add_argument("--grading", type=float, default=0.0, help="mesh grading of the XEC models")
    ap.add_argument("--coarse-n", type=int, default=32, help="segments of the first (cold) stage")
    ap.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                    help="IPOPT option for every XEC solve (repeatable), e.g. mumps_pivot_order=6")
    args = ap.parse_args(argv)
    ipopt = {}
    for item in args.option:
        name, _, value = item.partition("=")
        try:
            ipopt[name] = int(value) if value.lstrip("-").isdigit() else float(value)
        except ValueError:
            ipopt[name] = value
    os.makedirs(args.out, exist_ok=True)
    rows = []
    t_start = time.perf_counter()
    with open(os.path.join(args.out, "stability.csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        writer.writeheader()
        teas = {(k, w): xec_nlp.solve_tea(k, w) for k in args.ks for w in args.ws}
        total = len(args.ns) * len(args.ks) * len(args.ws) * len(args.bk)
        with progress(total=total, desc="stability cases") as bar:
            for n in args.ns:
                model = xec_nlp.XECModel(n=n, grading=args.grading, coarse_n=args.coarse_n, **ipopt)
                for k in args.ks:
                    for w in args.ws:
                        for bk in args.bk:
                            row = {"n": n, "k": k, "w": w, "b_over_k": bk,
                                   **run_case(model, k, w, bk, teas[(k, w)])}
                            writer.writerow({f: row.get(f, "") for f in FIELDS})
                            fh.flush()
                            rows.append(row)
                            bar.update(1)
                done = [r for r in rows if r["n"] == n]
                bar.write(f"n={n}: {sum(r['success'] for r in done)}/{len(done)} succeeded "
                          f"({time.perf_counter() - t_start:.0f} s so far)")
    report(rows, args)


def classify(r):
    """"ok"; "mesh" when converged but above the TEA bound by more than 1e-6
    (the discretisation error of a coarse mesh, bounded by 1e-4 here); else "fail"."""
    if not r["success"] or r.get("spurious"):
        return "fail"
    above = r.get("above_tea", 1.0)
    if above <= 1e-6:
        return "ok"
    return "mesh" if above <= 1e-4 else "fail"


def _rate(rows):
    ok = sum(1 for r in rows if classify(r) == "ok")
    return f"{ok}/{len(rows)}"


def report(rows, args):
    lines = ["| n | k <= 1e-2 | 0.1 <= k <= 10 | k >= 100 | w <= 0.5 | w >= 1.95 | b/k >= 1e5 | all "
             "| max iterations | max constraint viol. | max stationarity | largest turn [deg] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for n in args.ns:
        sub = [r for r in rows if r["n"] == n]
        regions = [
            [r for r in sub if r["k"] <= 1e-2], [r for r in sub if 0.1 <= r["k"] <= 10],
            [r for r in sub if r["k"] >= 100], [r for r in sub if r["w"] <= 0.5],
            [r for r in sub if r["w"] >= 1.95], [r for r in sub if r["b_over_k"] >= 1e5], sub]
        its = [r.get("iterations", 0) for r in sub]
        cv = max(r.get("constraint_violation", 0) for r in sub)
        st = max(r.get("stationarity", 0) for r in sub)
        turn = max(r.get("largest_turn_deg", 0) for r in sub)
        lines.append(f"| {n} | " + " | ".join(_rate(g) for g in regions)
                     + f" | {max(its)} | {cv:.1e} | {st:.1e} | {turn:.0f} |")
    failures = [r for r in rows if classify(r) == "fail"]
    mesh = [r for r in rows if classify(r) == "mesh"]
    lines.append("")
    lines.append(f"A case counts as a success when IPOPT converged, the result is not on the spurious "
                 f"branch (h < 1e-3 or R > 100 max(R_TEA, 1)) and U(XEC) <= U(TEA) + 1e-6. "
                 f"{len(mesh)} converged cases lie above the TEA bound by 1e-6 to 1e-4 "
                 f"(discretisation error; n values: {sorted(set(r['n'] for r in mesh))}). "
                 f"Failures: {len(failures)}.")
    slow = sorted(rows, key=lambda r: -r.get("seconds", 0))[:5]
    lines.append("Slowest cases: " + "; ".join(
        f"n={r['n']} k={r['k']:g} w={r['w']:g} b/k={r['b_over_k']:g} {r['seconds']:.2f} s "
        f"({r.get('iterations', '?')} it.)" for r in slow))
    for r in failures[:40]:
        lines.append(f"- n={r['n']} k={r['k']:g} w={r['w']:g} b/k={r['b_over_k']:g}: {r['status']} "
                     f"U-U_TEA={r.get('above_tea', float('nan')):.2e} {r.get('error', '')}")
    text = "\n".join(lines)
    with open(os.path.join(args.out, "stability.md"), "w") as fh:
        fh.write(text + "\n")
    print(text)
    heatmap(rows, args)


def heatmap(rows, args):
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt
    ns = args.ns
    fig, axes = plt.subplots(1, len(ns), figsize=(4 * len(ns), 3.6), squeeze=False)
    for ax, n in zip(axes[0], ns):
        grid = np.full((len(args.ws), len(args.ks)), np.nan)
        for i, w in enumerate(args.ws):
            for j, k in enumerate(args.ks):
                its = [r.get("iterations", np.nan) for r in rows if r["n"] == n and r["k"] == k and r["w"] == w]
                grid[i, j] = np.nanmean(its) if its else np.nan
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="magma")
        ax.set_xticks(range(len(args.ks)), [f"{k:g}" for k in args.ks], rotation=60, fontsize=7)
        ax.set_yticks(range(len(args.ws)), [f"{w:g}" for w in args.ws], fontsize=7)
        ax.set_xlabel("k")
        ax.set_ylabel("w")
        ax.set_title(f"n = {n}: mean iterations over b/k", fontsize=9)
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "stability_iterations.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
