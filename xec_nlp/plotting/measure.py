"""Figures of measurements: a side view with its edge map and fit, a population.

Room: *plots*.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np

from ._axes import axes as _axes


def _w_text(fit) -> str:
    """w with its sigma, or alone when it has none (an ``unmoved`` fit)."""
    return f"{fit.w:.4g} ± {fit.w_std:.2g}" if np.isfinite(fit.w_std) else f"{fit.w:.4g}"


def plot_edge_map(edge_map, image=None, ax=None, fit=None):
    """A side view with its edge map: the image (if given), the edge points,
    the glass line, the contact points and angles, and a fitted model.

    Parameters
    ----------
    edge_map : xec_nlp.measure.edge.edge_map.EdgeMap
    image : array_like or path, optional
        Drawn underneath, in pixel coordinates.
    fit : xec_nlp.measure.fit.profile.ProfileFit, optional
        Its sphere and glass drawn over the edge.
    """
    ax = _axes(ax, figsize=(7, 4.5))
    if image is not None:
        from ..measure.read.segment import load_image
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
                    label=f"XEC k = {fit.k_text(3)}, w = {_w_text(fit)}")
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


def _turned(image, rotation):
    from ..measure.read.segment import load_image
    img = load_image(image)
    return np.rot90(img, rotation) if rotation else img


def _fit_curve_px(fit):
    """The fitted sphere and glass of ``fit`` in pixels of its (turned) image."""
    emap = fit.edge_map
    return emap.to_pixels(fit.edge.to_input_frame(fit.model_curve()))


def _short(text, n=38):
    return text if len(text) <= n else text[: n - 1] + "…"


def plot_field(field_fit, image=None, ax=None):
    """A field of view with every object numbered: the fitted spheres' model over their
    edges (label: number, k, w, flags), the refused ones marked with the reason.

    Parameters
    ----------
    field_fit : xec_nlp.measure.fit.field.FieldFit
    image : array_like or path, optional
        The view, drawn underneath (turned as the fit turned it: glass at the bottom).
    """
    ax = _axes(ax, figsize=(9, 4.5))
    rotation = next((s.fit.edge_map.rotation for s in field_fit.spheres if s.fit is not None),
                    field_fit.field.rotation if field_fit.field is not None else 0)
    shape = None
    if image is not None:
        img = _turned(image, rotation)
        shape = img.shape
        ax.imshow(img, cmap="gray", vmin=0, vmax=1)
    fld = field_fit.field
    if fld is not None:
        shape = shape or fld.shape
        cols = np.array([0.0, shape[1] - 1.0])
        ax.plot(cols, fld.glass_row(cols), "-", color="tab:orange", lw=0.8, label="glass line")
    if shape is not None:
        ax.set_xlim(0, shape[1])
        ax.set_ylim(shape[0], 0)
    labels = []
    for s in field_fit.spheres:
        if s.fit is not None:
            e = s.fit.edge
            used = s.fit.edge_map.to_pixels(e.to_input_frame(e.points))
            ax.plot(used[:, 0], used[:, 1], ".", ms=0.6, color="tab:cyan")
            curve = _fit_curve_px(s.fit)
            ax.plot(curve[:, 0], curve[:, 1], "-", color="tab:red", lw=0.9)
            flags = f" [{', '.join(s.fit.flags)}]" if s.fit.flags else ""
            top = curve[np.argmin(curve[:, 1])].copy()
            top[1] = min(top[1], used[:, 1].min())          # above the edge, where it is higher
            labels.append((top,
                           f"{s.sphere}: k {s.fit.k_text(3)}, w {s.fit.w:.3f}{flags}",
                           "tab:red" if not flags else "tab:purple"))
        elif fld is not None:
            labels.append((fld.objects[s.sphere - 1].apex_px, f"{s.sphere}: {_short(s.reason or '')}",
                           "tab:orange"))
    ax.set_aspect("equal")
    ax.apply_aspect()                 # the axes' final width, which the labels are laid out by
    _stacked_labels(ax, labels)
    ax.set_axis_off()
    if field_fit.warnings:
        ax.set_title("; ".join(field_fit.warnings)[:120], fontsize=7)
    return ax


def _stacked_labels(ax, labels, fontsize=7, gap_pt=11):
    """Each ``(point, text, colour)`` annotated above its point (image rows down), raised
    by a line at a time while its text's box would overlap a box already placed
    (neighbouring spheres' labels ran into each other)."""
    x0, x1 = ax.get_xlim()
    width_px = ax.get_window_extent().width or 1.0
    unit = ax.figure.dpi / 72.0 / (width_px / max(abs(x1 - x0), 1e-300))   # data units per pt
    placed = []                                            # boxes (left, right, top, bottom)
    for point, text, colour in sorted(labels, key=lambda item: item[0][0]):
        half = 0.5 * len(text) * 0.55 * fontsize * unit
        for line in range(len(labels) + 1):
            bottom = point[1] - (8 + gap_pt * line) * unit
            box = (point[0] - half, point[0] + half, bottom - fontsize * unit, bottom)
            if all(box[1] < b[0] or box[0] > b[1] or box[3] < b[2] or box[2] > b[3] for b in placed):
                break
        placed.append(box)
        ax.annotate(text, point, textcoords="offset points", xytext=(0, 8 + gap_pt * line),
                    ha="center", fontsize=fontsize, color=colour)


def sphere_tile(fit, image, name="", max_px=160):
    """A small crop of ``image`` around one fitted sphere with its model curve and the
    outline that was fitted (the traced edge points) in crop pixels, and a label (``name``:
    the file's, say), for :func:`plot_contact_sheet`: a person sees at a glance whether a
    thin rim or a dark body was read right."""
    img = _turned(image, fit.edge_map.rotation)
    curve = _fit_curve_px(fit)
    levelled = fit.model_curve()
    cap = levelled[levelled[:, 1] > 0.02 * levelled[:, 1].max()]
    edge = fit.edge.points[fit.edge.points[:, 1] > 0.02 * levelled[:, 1].max()]
    # the sphere's edge too, where it is not the model's (a blob taller than its fit was cut off)
    body = fit.edge_map.to_pixels(fit.edge.to_input_frame(np.vstack([cap, edge])))
    (cmin, rmin), (cmax, rmax) = body.min(axis=0), body.max(axis=0)
    size = 1.3 * max(cmax - cmin, rmax - rmin, 20.0)
    c0 = int(max(0.5 * (cmin + cmax) - size / 2, 0))
    r0 = int(max(rmax + 0.2 * size - size, 0))
    c1, r1 = int(min(c0 + size, img.shape[1])), int(min(r0 + size, img.shape[0]))
    step = max(1, int(np.ceil(max(r1 - r0, c1 - c0) / max_px)))
    crop = img[r0:r1:step, c0:c1:step].astype(np.float32)
    inside = (curve[:, 0] >= c0) & (curve[:, 0] < c1) & (curve[:, 1] >= r0) & (curve[:, 1] < r1)
    line = np.where(inside[:, None], (curve - [c0, r0]) / step, np.nan)
    traced = fit.edge_map.to_pixels(fit.edge.to_input_frame(fit.edge.points))
    seen = ((traced[:, 0] >= c0) & (traced[:, 0] < c1) & (traced[:, 1] >= r0)
            & (traced[:, 1] < r1))
    outline = (traced[seen] - [c0, r0]) / step
    flags = "\n".join(textwrap.wrap(", ".join(fit.flags), 26))     # a tile's width a line
    frame = f" f{fit.frame}" if fit.frame != "" else ""
    label = (f"{_short(name, 22)} #{fit.sphere}{frame}\nk {fit.k_text(3)}\nw {fit.w:.3f}"
             + (f"\n[{flags}]" if flags else ""))
    return {"image": crop, "curve": line, "outline": outline, "label": label,
            "flagged": bool(flags)}


def plot_contact_sheet(tiles, title=None, columns=8):
    """Many fitted spheres at a glance: one small panel per :func:`sphere_tile`, the
    flagged ones framed in purple.  Returns the figure."""
    import matplotlib.pyplot as plt
    columns = max(1, min(columns, len(tiles)))
    rows = max(1, int(np.ceil(len(tiles) / columns)))
    fig, axs = plt.subplots(rows, columns, figsize=(1.6 * columns, 1.9 * rows + 0.3), squeeze=False)
    for ax in axs.ravel():
        ax.set_axis_off()
    for ax, tile in zip(axs.ravel(), tiles):
        ax.imshow(tile["image"], cmap="gray", vmin=0, vmax=1)
        if len(tile.get("outline", ())):     # the outline fitted, under the model's curve
            ax.plot(tile["outline"][:, 0], tile["outline"][:, 1], ",", color="tab:cyan")
        ax.plot(tile["curve"][:, 0], tile["curve"][:, 1], "-", color="tab:red", lw=0.7)
        ax.set_title(tile["label"], fontsize=5.5, color="tab:purple" if tile["flagged"] else "black")
        if tile["flagged"]:
            ax.set_axis_on()
            ax.set_xticks([])
            ax.set_yticks([])
            for spine in ax.spines.values():
                spine.set_color("tab:purple")
                spine.set_linewidth(1.5)
    if title:
        fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    return fig


def plot_time_series(fits, length_unit_name="um"):
    """A stack's spheres over time: cap height h / R0, contact radius and foot volume
    (``dV / V0``) against the frame's time (or number), one line per sphere.  ``fits``:
    the :class:`~xec_nlp.measure.fit.profile.ProfileFit` of every frame (with ``frame`` and
    ``sphere`` set, and ``time_s`` where the file has it).  Returns the figure."""
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 3, figsize=(10, 3.0))
    by_sphere = {}
    for f in fits:
        by_sphere.setdefault(f.sphere, []).append(f)
    timed = all(math.isfinite(getattr(f, "time_s", math.nan)) for f in fits)
    for sphere, seq in sorted(by_sphere.items()):
        seq.sort(key=lambda f: f.frame)
        t = [f.time_s if timed else f.frame for f in seq]
        sol = [f.solution for f in seq]
        axs[0].plot(t, [s.h for s in sol], "o-", ms=3, label=f"sphere {sphere}")
        axs[1].plot(t, [s.profile[0, 0] * f.R0 for s, f in zip(sol, seq)], "o-", ms=3)
        axs[2].plot(t, [s.foot_volume / (4 * math.pi / 3) for s in sol], "o-", ms=3)
    for ax, name in zip(axs, ("cap height h / R0", f"contact radius [{length_unit_name}]",
                              "foot volume dV / V0")):
        ax.set_xlabel("time [s]" if timed else "frame")
        ax.set_ylabel(name)
    axs[0].legend(fontsize=7)
    fig.tight_layout()
    return fig
