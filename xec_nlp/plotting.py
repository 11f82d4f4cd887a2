"""Figures.  Room: *plots*.

matplotlib is imported inside each function (it is an optional extra: ``pip
install xec_nlp[plot]``).  Every function takes ``ax=None`` (a new figure is
made) and returns the axes.  Inputs are solutions or column tables (dicts of
arrays, as :meth:`xec_nlp.analyse.continuation.Sweep.table` gives, or a CSV read back).
"""

from __future__ import annotations

import numpy as np

from .model import geometry

TERM_STYLE = {"hertz": "tab:red", "bulk": "tab:purple", "surface": "tab:blue",
              "adhesion": "tab:green", "energy": "black"}


#: axis labels of the parameters a sweep can vary, and whether they are drawn in log scale
PARAM_AXES = {"k": ("k = K R0 / gamma", True), "w": ("w = W / gamma", False),
              "s": ("s (surface tension / gamma)", True), "b": ("b = B R0 / gamma", True),
              "s_gel": ("s_gel (gel surface tension / gamma)", False),
              "w_gel": ("w_gel (gel adhesion / gamma)", False),
              "s_gf": ("s_gf (gel-fluid tension / gamma)", False)}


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


def _axes(ax, **subplot_kw):
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(**subplot_kw)
    return ax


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


def plot_tea_landscape(k, w, s=1.0, ax=None, levels=40):
    """TEA energy over (h, R) with the volume-constraint curve (red) and the
    constrained minimiser (the paper's Fig. 3E)."""
    from .analyse.bands import tea_energy_map
    from .solve.api import solve_tea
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
        from .measure.image import load_image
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
                    label=f"XEC k={fit.k:.3g}±{fit.k_std:.2g}, w={fit.w:.3f}±{fit.w_std:.3f}")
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
    ax.set_xlabel(r"$K R_0 / \gamma$")
    ax.set_ylabel("k from the profile")
    ax.set_title(f"gamma = {1e3 * p.gamma:.1f} ± {1e3 * p.gamma_std:.1f} mN/m, "
                 f"W = {1e3 * p.W:.1f} ± {1e3 * p.W_std:.1f} mN/m", fontsize=8)
    ax.legend(fontsize=8)
    return ax
