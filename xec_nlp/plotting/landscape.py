"""Figures of the energy landscape: the TEA energy map and the eps-bands (the paper's Fig. 3B-E).

Room: *plots*.
"""

from __future__ import annotations

import numpy as np

from ..model import geometry
from ._axes import axes as _axes


def plot_tea_landscape(k, w, s=1.0, ax=None, levels=40):
    """TEA energy over (h, R) with the volume-constraint curve (red) and the
    constrained minimiser (the paper's Fig. 3E)."""
    from ..analyse.bands import tea_energy_map
    from ..solve.api import solve_tea
    ax = _axes(ax)
    h, R, U = tea_energy_map(k, w, s)
    mesh = ax.contourf(h, R, U.T, levels=levels, cmap="viridis")
    ax.figure.colorbar(mesh, ax=ax, label="U / (gamma R0^2)")
    hh = np.linspace(max(h[0], 0.3), min(h[-1], 2.0), 300)
    RR = geometry.tea_radius(hh)
    keep = (RR >= R[0]) & (RR <= R[-1])
    ax.plot(hh[keep], RR[keep], color="red", lw=2, label="volume constraint")
    sol = solve_tea(k, w, s)
    ax.plot([sol.h], [sol.R], "o", color="white", mec="black", label="minimum")
    ax.set_xlabel("h / R0")
    ax.set_ylabel("R / R0")
    ax.set_title(f"TEA energy landscape, k = {k:g}, w = {w:g}")
    ax.legend(fontsize=8, loc="upper right")
    return ax


def plot_band_vs_k(table, name, ax=None):
    """``name`` ("h" or "R") against k with grey eps-bands (Fig. 3C-D).

    ``table`` maps ``(model, eps)`` to dicts of arrays ``k, value, low, high``.
    """
    ax = _axes(ax)
    styles = {"xec": ("-", "tab:blue"), "tea": ("--", "0.45")}
    for (model, eps), cols in sorted(table.items(), key=lambda item: -item[0][1]):
        ls, shade = styles[model]
        ax.fill_between(cols["k"], cols["low"], cols["high"], color=shade, alpha=0.18,
                        label=f"{model.upper()} within {100 * eps:g} %")
    for model, (ls, _) in styles.items():
        for (m, eps), cols in table.items():
            if m == model:
                ax.semilogx(cols["k"], cols["value"], ls=ls, color="black", label=f"{model.upper()} minimum")
                break
    ax.set_xscale("log")
    ax.set_xlabel("k = K R0 / gamma")
    ax.set_ylabel(f"{name} / R0")
    ax.legend(fontsize=7)
    return ax


def plot_band_plane(table, ax=None):
    """Minimiser (thick) and eps-band limits (thin) in the (h, R) plane as k varies (Fig. 3B).

    ``table`` maps ``(model, eps)`` to dicts with ``h, R, h_low, h_high, R_low, R_high``.
    """
    ax = _axes(ax)
    colors = {"xec": "tab:blue", "tea": "black"}
    for (model, eps), cols in table.items():
        c = colors[model]
        ax.plot(cols["h"], cols["R"], color=c, lw=2.5, label=f"{model.upper()} minimum")
        ax.plot(cols["h_low"], cols["R_high"], color=c, lw=0.8, ls=":" if model == "xec" else "-",
                label=f"{model.upper()} {100 * eps:g} % band")
        ax.plot(cols["h_high"], cols["R_low"], color=c, lw=0.8, ls=":" if model == "xec" else "-")
    ax.set_xlabel("h / R0")
    ax.set_ylabel("R / R0")
    ax.legend(fontsize=7)
    return ax
