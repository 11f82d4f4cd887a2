"""Which neglected term could explain the softest spheres?  h/R0 and the contact
radius against k as the gel-fluid tension, the gel's own tension or the elastic
law change.

    python -m scripts.reports.split_effects --out docs/split

Continuation in k (0.3-200, w = 1.9, b = 3k) of the meniscus method with split
surfaces (n = 50) for the paper's model and seven departures from it (the last
two: Sneddon's exact-sphere elastic law in place of Hertz's, see
``xec_nlp.model.energy.sneddon``); writes
``split_effects.csv`` (one row per point, as each is solved) and
``split_effects.png`` (h/R0, contact radius and foot volume against k).  A point
where no foot survives is the dry cap (TEA with the gel's tensions), marked in the
``method`` column.
"""
import argparse
import csv
import os

import numpy as np

import xec_nlp
from xec_nlp.solve.meniscus_model import MeniscusModel

SETS = (
    ("paper: s_gel = s, w_gel = w, s_gf = 0", {}),
    ("s_gf = 0.1", {"s_gf": 0.1}),
    ("s_gf = 0.2", {"s_gf": 0.2}),
    ("s_gel = 0.9, w_gel = 1.75", {"s_gel": 0.9, "w_gel": 1.75}),
    ("s_gel = 1.1, s_gf = 0.1", {"s_gel": 1.1, "s_gf": 0.1}),
    ("w_gel = 1.7", {"w_gel": 1.7}),
    ("elastic law: Sneddon", {}, "sneddon"),
    ("Sneddon, s_gf = 0.1", {"s_gf": 0.1}, "sneddon"),
)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="split_out")
    ap.add_argument("--nk", type=int, default=24)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    ks = np.geomspace(0.3, 200, args.nk)
    models = {law: MeniscusModel(n=50, split=True, elastic=law) for law in ("hertz", "sneddon")}
    fields = ["set", "elastic", "k", "w", "s_gel", "w_gel", "s_gf", "h", "R", "contact_radius", "foot_volume",
              "energy", "contact_angle_gel", "method", "success", "notes"]
    curves = {}
    with open(os.path.join(args.out, "split_effects.csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        for label, split, *law in SETS:
            law = law[0] if law else "hertz"
            sweep = xec_nlp.continuation(ks, w=1.9, solver=models[law], **split)
            rows = []
            for sol in sweep:
                p = sol.params
                row = {"set": label, "elastic": law, "k": p.k, "w": p.w, "s_gel": p.s_gel, "w_gel": p.w_gel,
                       "s_gf": p.s_gf, "h": sol.h, "R": sol.R, "contact_radius": sol.contact_radius,
                       "foot_volume": sol.foot_volume, "energy": sol.energy,
                       "contact_angle_gel": sol.contact_angle_gel,
                       "method": sol.method if sol.foot_volume > 0 else "dry cap",
                       "success": sol.success, "notes": "; ".join(sol.notes)}
                writer.writerow(row)
                rows.append(row)
            fh.flush()
            curves[label] = rows
            dry = sum(r["method"] == "dry cap" for r in rows)
            collapsed = sum("collapsed" in r["notes"] for r in rows)
            print(f"{label}: {len(rows)} points, {dry} dry caps, {collapsed} collapsed gels "
                  f"(foot > half the volume), h/R0 at k = {ks[0]:.2g}: "
                  f"{rows[0]['h']:.4f}, contact radius {rows[0]['contact_radius']:.4f}", flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
    for label, rows in curves.items():
        k = [r["k"] for r in rows]
        for ax, key in zip(axes, ("h", "contact_radius", "foot_volume")):
            ax.plot(k, [r[key] for r in rows], marker=".", ms=3, label=label,
                    ls="--" if rows[0]["elastic"] != "hertz" else "-")
    for ax, name in zip(axes, ("cap height h / R0", "contact radius / R0", "foot volume / R0^3")):
        ax.set_xscale("log")
        ax.set_xlabel("k = K R0 / gamma")
        ax.set_ylabel(name)
    handles, labels = axes[0].get_legend_handles_labels()   # below the panels: off the curves
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("XEC with distinct gel and fluid surfaces, and with Sneddon's elastic law "
                 "(dashed) (meniscus method, n = 50; w = 1.9, b = 3k)", fontsize=9)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.savefig(os.path.join(args.out, "split_effects.png"), dpi=120)


if __name__ == "__main__":
    main()
