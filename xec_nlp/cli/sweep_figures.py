"""The figures of ``xec-sweep``, drawn from what the sweep wrote.  Room: *CLI*.

``energy_terms.png``, ``cap_geometry.png`` and ``morphologies.png`` against the
varied parameter (for the main row), ``grid.png`` when the sweep has rows.
matplotlib is imported inside :func:`make_figures` only.
"""

from __future__ import annotations

import csv
import os

import numpy as np

from ..analyse.continuation import continuation
from ..model.solution import ROW_FIELDS, TEXT_FIELDS
from .sweep_options import RUN_TEXT_FIELDS

MORPHOLOGY_KS = (0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200)


def _read_table(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    text = set(TEXT_FIELDS) | set(RUN_TEXT_FIELDS)
    keys = rows[0].keys() if rows else ROW_FIELDS
    return {key: np.array([r[key] if key in text else float(r[key]) for r in rows]) for key in keys}


def _main_row(pl) -> dict:
    """The row the single-row figures show: w = 1.95 if swept, else the middle one."""
    rows = list(pl.rows())
    for fixed in rows:
        if fixed.get("w") == 1.95:
            return fixed
    return rows[len(rows) // 2]


def make_figures(out, pl, xec_model):
    """``energy_terms.png``, ``cap_geometry.png`` and ``morphologies.png`` against the varied
    parameter (for the main row), plus ``grid.png`` when the sweep has several rows.

    ``pl`` is the sweep's :class:`~xec_nlp.cli.sweep.Plan`; ``xec_model`` the model that
    solves the few extra points of the morphology figure."""
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt

    from .. import plotting

    table = _read_table(os.path.join(out, "sweep.csv"))
    if table["k"].size == 0:
        return
    main = _main_row(pl)
    title = ", ".join(f"{n} = {v:g}" for n, v in main.items() if n != pl.along and v is not None)
    if main.get("b") is None and pl.along != "b":
        title += f", b/k = {pl.b_over_k:g}"

    def pick(model):
        mask = table["model"] == model
        for name in pl.across:
            mask &= np.isclose(table[name], main[name], rtol=1e-12)
        return {key: col[mask] for key, col in table.items()} if mask.any() else None

    xec_t, tea_t = pick("xec"), pick("tea")
    for name, func in (("energy_terms.png", plotting.plot_energy_terms),
                       ("cap_geometry.png", plotting.plot_cap_geometry)):
        ax = func(xec_t if xec_t is not None else tea_t, tea_t if xec_t is not None else None,
                  x=pl.along)
        ax.set_title(title)
        ax.figure.tight_layout()
        ax.figure.savefig(os.path.join(out, name), dpi=120)
        plt.close(ax.figure)
    if "xec" in pl.models:
        vals = np.array(pl.values[pl.along])
        picks = [v for v in MORPHOLOGY_KS if vals.min() <= v <= vals.max()] if pl.along == "k" else []
        if len(picks) < 3:
            picks = list(np.unique(vals[np.linspace(0, len(vals) - 1, min(11, len(vals))).astype(int)]))
        kwargs = {name: v for name, v in main.items() if name != pl.along}
        morph = continuation(picks, vary=pl.along, b_over_k=pl.b_over_k, solver=xec_model, **kwargs)
        ax = plotting.plot_morphologies(list(morph), label_by=pl.along)
        ax.figure.tight_layout()
        ax.figure.savefig(os.path.join(out, "morphologies.png"), dpi=120)
        plt.close(ax.figure)
    if pl.across:
        fig = plotting.plot_grid(table, along=pl.along, across=pl.across[0])
        fig.tight_layout()
        fig.savefig(os.path.join(out, "grid.png"), dpi=120)
        plt.close(fig)
