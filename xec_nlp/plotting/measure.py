"""Figures of measurements: a side view with its edge map and fit, a population.

Room: *plots*.
"""

from __future__ import annotations

import numpy as np

from ._axes import axes as _axes


def plot_edge_map(edge_map, image=None, ax=None, fit=None):
    """A side view with its edge map: the image (if given), the edge points,
    the glass line, the contact points and angles, and a fitted model.

    Parameters
    ----------
    edge_map : xec_nlp.measure.image.EdgeMap
    image : array_like or path, optional
        Drawn underneath, in pixel coordinates.
    fit : xec_nlp.measure.fit.ProfileFit, optional
        Its sphere and glass drawn over the edge.
    """
    ax = _axes(ax, figsize=(7, 4.5))
    if image is not None:
        from ..measure.segment import load_image
        ax.imshow(load_image(image), cmap="gray", vmin=0, vmax=1)
    px = edge_map.to_pixels(edge_map.points)
    ax.plot(px[:, 0], px[:, 1], ".", ms=1.2, color="tab:cyan", label="edge points")
    if edge_map.edge is not None:
        e = edge_map.edge
        kept = edge_map.to_pixels(e.to_input_frame(e.points))
        ax.plot(kept[:, 0], kept[:, 1], ".", ms=1.2, color="tab:blue", label="edge used")
        cols = np.array([0, edge_map.shape[1] - 1], dtype=float)
        slope, icpt = edge_map.substrate
        xs = cols * edge_map.pixel_size
        line = edge_map.to_pixels(np.column_stack([xs, slope * xs + icpt]))
        ax.plot(line[:, 0], line[:, 1], "-", color="tab:orange", lw=1, label="glass line")
        for (x, z), ang in zip(edge_map.contact_points, edge_map.contact_angles):
            if np.isfinite(x):
                c = edge_map.to_pixels(np.array([[x, z]]))[0]
                ax.plot(*c, "o", color="tab:red", ms=5)
                ax.annotate(f"{ang:.1f}°", c, textcoords="offset points", xytext=(0, 12),
                            color="tab:red", ha="center", fontsize=9)
        if fit is not None:
            curve = edge_map.to_pixels(e.to_input_frame(fit.model_curve()))
            ax.plot(curve[:, 0], curve[:, 1], "--", color="tab:red", lw=1.2,
                    label=f"XEC k={fit.k:.3g}±{fit.k_std:.2g}, w={fit.w:.4g}±{fit.w_std:.2g}")
    ax.set_xlim(0, edge_map.shape[1])
    ax.set_ylim(edge_map.shape[0], 0)
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=2, frameon=False)
    ax.set_axis_off()
    if edge_map.warnings:
        ax.set_title("; ".join(edge_map.warnings)[:110], fontsize=7)
    return ax


def plot_population(population, ax=None):
    """k fitted from each profile against ``K R0 / gamma`` with the population
    gamma, and the identity line (the paper's Fig. 2B inset)."""
    ax = _axes(ax, figsize=(4.5, 4.2))
    p = population
    ax.errorbar(p.k_expected, p.k, yerr=2 * p.k_std, fmt="o", ms=4, color="tab:blue",
                label="spheres (2 sigma)")
    lo = 0.7 * min(p.k.min(), p.k_expected.min())
    hi = 1.4 * max(p.k.max(), p.k_expected.max())
    ax.plot([lo, hi], [lo, hi], "--", color="0.4", lw=1, label="identity")
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log_ticks(ax)
    ax.set_xlabel(r"$K R_0 / \gamma$")
    ax.set_ylabel("k from the profile")
    ax.set_title(f"gamma = {1e3 * p.gamma:.1f} ± {1e3 * p.gamma_std:.1f} mN/m, "
                 f"W = {1e3 * p.W:.1f} ± {1e3 * p.W_std:.1f} mN/m", fontsize=8)
    ax.legend(fontsize=8)
    return ax


def _plain_log_ticks(ax):
    """Log axes labelled at 1, 2, 5 times the decades in plain numbers, no minor
    labels: matplotlib's default labels every minor tick of an axis that spans
    less than a decade or two, in powers of ten that run into each other."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())
