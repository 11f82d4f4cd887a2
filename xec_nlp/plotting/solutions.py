"""Figures of solutions and sweeps: morphologies, energy terms, cap geometry, 2-D grids.

Room: *plots*.  Inputs are solutions or column tables (dicts of arrays, as
:meth:`xec_nlp.analyse.continuation.Sweep.table` gives, or a CSV read back).
"""

from __future__ import annotations

import numpy as np

from ..model import geometry
from ._axes import axes as _axes

TERM_STYLE = {"hertz": "tab:red", "bulk": "tab:purple", "surface": "tab:blue",
              "adhesion": "tab:green", "energy": "black"}


#: axis labels of the parameters a sweep can vary, and whether they are drawn in log scale
PARAM_AXES = {"k": ("k = K R0 / gamma", True), "w": ("w = W / gamma", False),
              "s": ("s (surface tension / gamma)", True), "b": ("b = B R0 / gamma", True),
              "s_gel": ("s_gel (gel surface tension / gamma)", False),
              "w_gel": ("w_gel (gel adhesion / gamma)", False),
              "s_gf": ("s_gf (gel-fluid tension / gamma)", False),
              "bond": ("Bo = drho g R0^2 / gamma (Bond number)", False),
              "bond_fluid": ("Bond number of the fluid", False)}


def _sorted(table, x="k"):
    """A column table with its rows in increasing ``x`` (a sweep writes rows in walk order)."""
    if table is None:
        return None
    order = np.argsort(np.asarray(table[x], dtype=float))
    return {key: np.asarray(col)[order] for key, col in table.items()}


def _param_axis(ax, x):
    label, log = PARAM_AXES[x]
    ax.set_xscale("log" if log else "linear")
    ax.set_xlabel(label)


def plot_morphology(solution, ax=None, offset=0.0, color="tab:blue", show_cap=True, label=None):
    """Full axisymmetric profile (both sides) of one solution, with its cap outline.

    Parameters
    ----------
    solution : Solution
    offset : float
        Horizontal shift [R0], to lay several morphologies side by side.
    """
    ax = _axes(ax)
    prof = solution.profile
    # left contact line -> top -> right contact line (the profile runs contact -> top)
    rho = np.concatenate([-prof[:, 0], prof[-2::-1, 0]]) + offset
    z = np.concatenate([prof[:, 1], prof[-2::-1, 1]])
    ax.fill(rho, z, color=color, alpha=0.25, lw=0)
    ax.plot(rho, z, color=color, lw=1.5, label=label)
    if show_cap and solution.model == "xec" and solution.foot_volume > 0:
        cap = geometry.cap_profile(solution.h, solution.R, 100)
        ax.plot(np.concatenate([-cap[:, 0], cap[-2::-1, 0]]) + offset,
                np.concatenate([cap[:, 1], cap[-2::-1, 1]]), color="0.2", lw=0.8, ls="--")
    ax.set_aspect("equal")
    return ax


def plot_morphologies(solutions, ax=None, gap=0.4, label_by="k"):
    """Morphologies side by side, labelled by ``label_by`` (the paper's Fig. 2A: by k)."""
    ax = _axes(ax, figsize=(14, 2.2))
    x = 0.0
    import matplotlib.pyplot as plt
    colors = plt.cm.viridis(np.linspace(0.05, 0.9, len(solutions)))
    for sol, color in zip(solutions, colors):
        half = float(np.max(sol.profile[:, 0]))
        x += half
        plot_morphology(sol, ax=ax, offset=x, color=color)
        ax.text(x, -0.25, f"{label_by}={getattr(sol.params, label_by):.3g}", ha="center",
                va="top", fontsize=8)
        x += half + gap
    ax.axhline(0.0, color="0.3", lw=1)
    ax.set_ylim(-0.45, 2.1)
    ax.set_xlim(-gap, x)
    ax.set_axis_off()
    fixed = ", ".join(f"{name} = {getattr(solutions[0].params, name):.3g}"
                      for name in ("k", "w") if name != label_by)
    ax.set_title(f"XEC equilibrium morphologies, {fixed} (dashed: gel cap; shaded: gel + fluid foot)")
    return ax


def plot_energy_terms(xec_table, tea_table=None, ax=None, x="k"):
    """Magnitudes of the energy terms at equilibrium against ``x`` (Fig. 3A: against k):
    XEC solid, TEA dashed."""
    ax = _axes(ax)
    for table, ls, tag in ((_sorted(xec_table, x), "-", "XEC"), (_sorted(tea_table, x), "--", "TEA")):
        if table is None:
            continue
        xs = np.asarray(table[x], dtype=float)
        for term, color in TERM_STYLE.items():
            values = np.abs(np.asarray(table[term], dtype=float))
            if np.all(values == 0):
                continue
            ax.plot(xs, values, ls=ls, color=color, label=f"|{term}| {tag}")
    ax.set_yscale("log")
    _param_axis(ax, x)
    ax.set_ylabel("|energy| / (gamma R0^2)")
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_cap_geometry(xec_table, tea_table=None, ax=None, x="k"):
    """h/R0 and R/R0 against ``x`` (default k) for both models."""
    ax = _axes(ax)
    for table, ls, tag in ((_sorted(xec_table, x), "-", "XEC"), (_sorted(tea_table, x), "--", "TEA")):
        if table is None:
            continue
        xs = np.asarray(table[x], dtype=float)
        ax.plot(xs, table["h"], ls=ls, color="tab:blue", label=f"h/R0 {tag}")
        ax.plot(xs, table["R"], ls=ls, color="tab:orange", label=f"R/R0 {tag}")
    _param_axis(ax, x)
    ax.set_ylabel("cap height h / R0, cap radius R / R0")
    ax.legend(fontsize=8)
    return ax


def plot_grid(table, along, across, model="xec", quantities=("h", "foot_volume", "energy")):
    """A 2-D sweep as lines: each quantity against ``along``, one line per value of ``across``.

    Returns the figure (one axes per quantity).
    """
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(quantities), figsize=(4.2 * len(quantities), 3.6))
    axes = np.atleast_1d(axes)
    mask = np.asarray(table["model"]) == model
    rows = np.unique(np.asarray(table[across], dtype=float)[mask])
    colors = plt.cm.viridis(np.linspace(0.05, 0.9, len(rows)))
    labels = {"h": "cap height h / R0", "foot_volume": "foot volume dV / R0^3",
              "energy": "energy U / (gamma R0^2)", "R": "cap radius R / R0",
              "contact_radius": "contact radius / R0"}
    for value, color in zip(rows, colors):
        sel = mask & np.isclose(np.asarray(table[across], dtype=float), value, rtol=1e-12)
        part = _sorted({key: np.asarray(col)[sel] for key, col in table.items()}, along)
        for ax, q in zip(axes, quantities):
            ax.plot(part[along], part[q], "-", marker=".", ms=3, color=color,
                    label=f"{across} = {value:.3g}")
    for ax, q in zip(axes, quantities):
        _param_axis(ax, along)
        ax.set_ylabel(labels.get(q, q))
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{model.upper()}: rows of continuation along {along}", fontsize=9)
    return fig


def plot_solution(solution, ax=None):
    """One solution's profile over its cap, the substrate and a title with its figures."""
    ax = _axes(ax, figsize=(6, 3.6))
    plot_morphology(solution, ax=ax, label="gel + fluid" if solution.model == "xec" else "cap")
    ax.axhline(0.0, color="0.3", lw=1)
    p = solution.params
    ax.set_title(f"{solution.model.upper()} k = {p.k:.4g}, w = {p.w:.4g}, s = {p.s:g}, b = {p.b:.4g}:"
                 f" h = {solution.h:.4f}, dV = {solution.foot_volume:.3g}", fontsize=8)
    ax.set_xlabel("rho / R0")
    ax.set_ylabel("z / R0")
    return ax
