"""Error against run time.

For n in {25, 50, 100, 200, 400, 800, 1600} and k in {0.1, 1, 100, 1e4}
(w = 1.95, b = 3k): error of U, h, R and the contact radius against the
continuum reference (meniscus shooting, cross-checked by Richardson
extrapolation of the NLP), against wall time, for cold solves, warm-started
solves (from the solution at 1.1 k) and, side by side, IPOPT with a
limited-memory quasi-Newton Hessian instead of the exact one (n <= --qn-max),
plus graded meshes (shorter segments in the foot: linear weights, one of them with a
16-segment first stage, and the power-law grading towards the contact line,
``contact_power = 2``), the meniscus-only method (``--meniscus-max``) and the default
``method="auto"`` (the profile below k = 30, the meniscus with n/4 segments above).  Writes error_vs_time.md,
error_vs_time.csv and error_vs_time.png.

    python -m scripts.reports.error_vs_time --out accuracy_out
"""
import argparse
import csv
import math
import os

import numpy as np

import xec_nlp
from xec_nlp.solve.auto_model import AutoXECModel
from xec_nlp.solve.meniscus_model import MeniscusModel

from scripts._shared import timed
from xec_nlp.progress import progress
from xec_nlp.analyse.reference import solve_reference

NS = [25, 50, 100, 200, 400, 800, 1600]
KS = [0.1, 1.0, 100.0, 1e4]




def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="accuracy_out")
    ap.add_argument("--ns", type=int, nargs="+", default=NS)
    ap.add_argument("--ks", type=float, nargs="+", default=KS)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--qn-max", type=int, default=100, help="largest n for the quasi-Newton runs")
    ap.add_argument("--grading", type=float, default=2.0)
    ap.add_argument("--meniscus-max", type=int, default=400,
                    help="largest n for the meniscus method (n counts its segments)")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    rows = []
    refs = {k: solve_reference(k, 1.95, tol=1e-13) for k in args.ks}
    methods = [("exact", {}, 0.0), ("graded", {}, args.grading),
               ("graded-4, coarse 16", {"coarse_n": 16}, 4.0),
               ("contact-graded (power 2)", {"contact_power": 2.0}, 0.0),
               ("quasi-Newton", {"hessian_approximation": "limited-memory", "max_iter": 3000,
                                 "tol": 1e-9}, 0.0)]
    with open(os.path.join(args.out, "error_vs_time.csv"), "w", newline="") as fh:
        fields = ["method", "start", "k", "n", "seconds", "iterations", "success", "err_U", "rel_err_U",
                  "err_h", "err_R", "err_contact_radius"]
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        methods += [("meniscus", {}, 0.0), ("auto", {}, 0.0)]
        runs = [(method, opts, grading, n) for method, opts, grading in methods for n in args.ns
                if not (method == "quasi-Newton" and n > args.qn_max)
                and not (method == "meniscus" and n > args.meniscus_max)]
        with progress(total=len(runs) * len(args.ks), desc="error vs time") as bar:
            for method, opts, grading, n in runs:
                model = (MeniscusModel(n=n) if method == "meniscus" else
                         AutoXECModel(n=n) if method == "auto" else
                         xec_nlp.XECModel(n=n, grading=grading, **opts))
                for k in args.ks:
                    bar.update(1)
                    ref = refs[k]
                    neighbour = model.solve(1.1 * k, 1.95, raise_on_failure=False)
                    for start in ("cold", "warm"):
                        ws = neighbour if start == "warm" else None
                        sol, t = timed(lambda: model.solve(k, 1.95, warm_start=ws, raise_on_failure=False),
                                       args.repeat)
                        row = {"method": method, "start": start, "k": k, "n": n, "seconds": t,
                               "iterations": sol.iterations, "success": sol.success,
                               "err_U": abs(sol.energy - ref.energy),
                               "rel_err_U": abs(sol.energy - ref.energy) / abs(ref.energy),
                               "err_h": abs(sol.h - ref.h), "err_R": abs(sol.R - ref.R),
                               "err_contact_radius": abs(sol.contact_radius - ref.contact_radius),
                               "U": sol.energy}
                        writer.writerow({f: row[f] for f in fields})
                        fh.flush()
                        rows.append(row)
                        bar.write(f"{method:12s} {start} k={k:<5g} n={n:<5d} {1e3 * t:8.1f} ms "
                                  f"it={sol.iterations:<4d} rel err U {row['rel_err_U']:.1e}")
    report(rows, refs, args)


def richardson(rows, refs, args):
    """Three-mesh Richardson extrapolation of U (observed order from the three)."""
    out = []
    exact = {(r["k"], r["n"]): r for r in rows if r["method"] == "exact" and r["start"] == "cold"}
    for k, ref in refs.items():
        for n in args.ns:
            trio = [exact.get((k, n * m)) for m in (1, 2, 4)]
            if any(t is None for t in trio):
                continue
            u1, u2, u4 = (t["U"] for t in trio)
            ratio = (u1 - u2) / (u2 - u4) if u2 != u4 else float("nan")
            p = math.log2(abs(ratio)) if ratio and np.isfinite(ratio) and abs(ratio) > 1 else 2.0
            extrap = u4 + (u4 - u2) / (2**p - 1)
            cost = sum(t["seconds"] for t in trio)
            out.append({"k": k, "meshes": f"{n}, {2 * n}, {4 * n}", "order": p,
                        "rel_err": abs(extrap - ref.energy) / abs(ref.energy),
                        "rel_err_finest": trio[2]["rel_err_U"], "seconds": cost})
    return out


def report(rows, refs, args):
    lines = ["Reference energies (meniscus shooting): "
             + ", ".join(f"k={k:g}: {r.energy:.10f}" for k, r in refs.items()), "",
             "| method | start | k | n | time [ms] | iterations | rel. err U | err h | err R | err contact radius |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['start']} | {r['k']:g} | {r['n']} | {1e3 * r['seconds']:.1f} | "
                     f"{r['iterations']} | {r['rel_err_U']:.1e} | {r['err_h']:.1e} | {r['err_R']:.1e} | "
                     f"{r['err_contact_radius']:.1e} |")
    lines += ["", "Richardson extrapolation of U from three cold exact-Hessian meshes:", "",
              "| k | meshes | observed order | rel. err extrapolated | rel. err finest | cost [ms] |",
              "|---|---|---|---|---|---|"]
    for r in richardson(rows, refs, args):
        lines.append(f"| {r['k']:g} | {r['meshes']} | {r['order']:.2f} | {r['rel_err']:.1e} | "
                     f"{r['rel_err_finest']:.1e} | {1e3 * r['seconds']:.1f} |")
    lines += ["", "Exact against quasi-Newton Hessian (cold, same n and k): time ratio QN / exact and "
              "relative errors:", "", "| k | n | exact [ms] | QN [ms] | ratio | QN iterations | QN rel. err U |",
              "|---|---|---|---|---|---|---|"]
    by = {(r["method"], r["start"], r["k"], r["n"]): r for r in rows}
    for (method, start, k, n), r in by.items():
        if method == "quasi-Newton" and start == "cold":
            e = by[("exact", "cold", k, n)]
            lines.append(f"| {k:g} | {n} | {1e3 * e['seconds']:.1f} | {1e3 * r['seconds']:.1f} | "
                         f"{r['seconds'] / e['seconds']:.1f} | {r['iterations']} | "
                         f"{r['rel_err_U']:.1e}{'' if r['success'] else ' (failed)'} |")
    lines += ["", "Cheapest cold solve reaching a relative error in U (per k):", "",
              "| k | target | method | n | time [ms] |", "|---|---|---|---|---|"]
    for k in refs:
        for target in (1e-6, 1e-8):
            ok = [r for r in rows if r["k"] == k and r["start"] == "cold" and r["success"]
                  and r["rel_err_U"] <= target]
            if ok:
                best = min(ok, key=lambda r: r["seconds"])
                lines.append(f"| {k:g} | {target:g} | {best['method']} | {best['n']} | {1e3 * best['seconds']:.1f} |")
            else:
                lines.append(f"| {k:g} | {target:g} | not reached | - | - |")
    text = "\n".join(lines)
    with open(os.path.join(args.out, "error_vs_time.md"), "w") as fh:
        fh.write(text + "\n")
    print(text)
    plot(rows, refs, args)


def plot(rows, refs, args):
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 6.2))
    colors = dict(zip(refs, plt.cm.tab10.colors))
    styles = {("exact", "cold"): "-o", ("exact", "warm"): ":o", ("graded", "cold"): "--s",
              ("graded-4, coarse 16", "cold"): "-D", ("contact-graded (power 2)", "cold"): "--v",
              ("quasi-Newton", "cold"): "-.^", ("meniscus", "cold"): "-*",
              ("auto", "cold"): "-P"}
    for (method, start), style in styles.items():
        for k in refs:
            sel = sorted((r for r in rows if r["method"] == method and r["start"] == start and r["k"] == k),
                         key=lambda r: r["n"])
            if sel:
                ax.loglog([r["seconds"] for r in sel], [max(r["rel_err_U"], 1e-16) for r in sel], style,
                          color=colors[k], ms=3, lw=1,
                          label=f"k={k:g}" if (method, start) == ("exact", "cold") else None)
    for (method, start), style in styles.items():
        ax.plot([], [], style, color="0.3", label=f"{method}, {start}")
    ax.set_xlabel("wall time of one solve [s]")
    ax.set_ylabel("relative error of U")
    ax.set_title("XEC: error against run time (w = 1.95, b = 3k)")
    # below the axes: inside, the legend hid the fastest runs of the lower right
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "error_vs_time.png"), dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
