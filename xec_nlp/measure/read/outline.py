"""The outline of a field whose spheres are rims around a bright inside (transparent spheres).

Room: *measurement* (images).  A transparent sphere in a liquid of near refractive index
(or any weakly refracting bead) shows an inside as bright as the air, a dark rim of
0.5-3 um along its outline, a bright focal spot and a faint bright halo just outside (the
Becke line).  :mod:`~xec_nlp.measure.read.field` finds its pieces from the edges darker
than the air around them (:func:`~xec_nlp.measure.read.edges.edge_levels`); here each
sphere is closed against the glass band and filled whatever its inside's grey, and the
outline is traced at every edge's own level on its outer side: the glass at the
half-way grey between the air and the glass, a rim above it at the half-way grey between
the air and the rim's darkest (the glass band under a sphere's foot not counted there).
A halo is brighter than the air, so it is no edge and sets no level.  Also the frame's
outline read for the glass line (:func:`refined_line`) and without its dust
(:func:`without_specks`), for any look.
"""

from __future__ import annotations

import math

import numpy as np

from .edges import EDGE_SIGMAS, EDGE_STEP, air_noise, edge_levels, is_rim
from .pixels import bbox, bottom_counts, dilate, erode, full_labels, median, whole
from .pixels import pieces as pieces_of
from .segment import _skimage, contour_points, fill_holes

#: how far above the glass line [px] a sphere's rim is joined to the glass band (its
#: foot: the rim's own pixels lie at least 2 px above the line, and a faint rim fades
#: into the glass's blur under that)
CLOSE_PX = 6.0
#: the glass's blur reaches this high above its line [px]: a rim's own level is read
#: above it (the glass's darker grey not counted)
SKIRT_PX = 2.5
#: up to this height above the glass line [px], the outline is traced at the glass's
#: level (the glass's own step; the sphere's outline there is left out of the fit by its
#: contact mask)
GLASS_BAND_PX = 1.5


def without_glass_blur(g, line, clear, air):
    """``g`` with the glass's blurred step taken off above the line: the grey of the plain
    glass's columns (``clear``) as a function of the height above the line, 0.25 px bins,
    is raised to the air's grey ``air`` at every column from :data:`GLASS_BAND_PX` up (a
    linear blur adds the glass's darkness to a rim's near the foot, and moved the rim's
    crossing outwards there by up to 1.6 px on a PSF of 1.5 px)."""
    rows, cols = g.shape
    height = (line[0] * np.arange(cols) + line[1])[None, :] - np.arange(rows)[:, None]
    near = (height > 0) & (height < 12.0)
    pick = near & clear[None, :]
    if pick.sum() < 200:
        return g
    bins = np.clip((height[pick] / 0.25).astype(int), 0, 47)
    sums = np.bincount(bins, weights=g[pick], minlength=48)
    counts = np.bincount(bins, minlength=48)
    profile = np.where(counts > 5, sums / np.maximum(counts, 1), air)
    lift = np.clip(air - profile, 0.0, None)
    lift[: int(GLASS_BAND_PX / 0.25)] = 0.0
    out = g.copy()
    out[near] += lift[np.clip((height[near] / 0.25).astype(int), 0, 47)]
    return out


def closed_on_glass(mask, line, objects, pieces):
    """``mask`` with every object standing on the glass joined to the band under its foot
    (the columns its piece holds in its lowest :data:`CLOSE_PX` above the line) and filled:
    the sphere's inside, whatever its grey, is then inside the glass component."""
    rows, cols = mask.shape
    out = mask.copy()
    for obj in objects:
        if obj.refusal and obj.refusal.startswith("not standing"):
            continue
        piece = pieces == obj.piece
        cc = np.arange(cols)
        ground = line[0] * cc + line[1]
        low = piece & (np.arange(rows)[:, None] >= ground[None, :] - CLOSE_PX - 2.0)
        foot = np.flatnonzero(low.any(axis=0))
        if foot.size == 0:
            continue
        for c in range(int(foot.min()), int(foot.max()) + 1):
            r0 = max(int(np.floor(ground[c] - CLOSE_PX)), 0)
            out[r0:min(int(np.ceil(ground[c] + 2.0)), rows), c] = True
    return fill_holes(out)


def standing(closed, line, pieces, piece):
    """The part of ``closed`` (:func:`closed_on_glass`) more than 2 px above the glass line
    that holds the piece ``piece`` of ``pieces``: an object with its inside filled."""
    rows, cols = closed.shape
    ground = (line[0] * np.arange(cols) + line[1])[None, :]
    found = pieces_of(closed & (np.arange(rows)[:, None] < ground - 2.0))
    labels = full_labels(found, closed.shape)
    hit = labels[(pieces == piece) & (labels > 0)]
    return labels == (np.bincount(hit).argmax() if hit.size else -1)


def rim_outline(g, gs, closed, line, air, noise):
    """The glass component (closed, filled), the sub-pixel outline ``(row, col)`` and the
    glass's grey of a field of rims (module docs); ``gs``: ``g`` without the glass's blur
    (:func:`without_glass_blur`); ``closed``: :func:`closed_on_glass`.  The local levels
    (:func:`~xec_nlp.measure.read.edges.edge_levels`) are the glass band's under
    :data:`GLASS_BAND_PX`, above it those read without the band under the line (from
    :data:`SKIRT_PX` up)."""
    rows, cols = closed.shape
    found = pieces_of(closed)
    bottom = bottom_counts(found, closed.shape, max(2, rows // 100))
    bottom[0] = 0
    glass = whole(found, closed.shape, np.arange(bottom.size) == np.argmax(bottom))
    rr = np.arange(rows)[:, None]
    ground = (line[0] * np.arange(cols) + line[1])[None, :]
    ring = _ring(glass)
    upper = rr < ground - GLASS_BAND_PX
    full, _ = edge_levels(g, air, noise, where=ring & ~upper)
    own, _ = edge_levels(gs, air, noise, exclude=rr >= ground - SKIRT_PX, where=ring & upper)
    level_map = np.where(upper, own, full)
    under = (rr >= ground + 4) & (rr <= ground + 12) & glass
    dark = median(g[under]) if under.any() else median(g[glass])
    return glass, rim_contour(gs, glass, level_map), dark


def _ring(obj):
    """The pixels whose level :func:`rim_contour` reads: ``obj``'s outer ring of pixels
    and its own pixels less than 3 px deep (deeper ones, and the air beyond the ring, take
    part in no crossing)."""
    return dilate(obj, 1) & ~erode(obj, 3)


def rim_contour(g, obj, level_map):
    """Sub-pixel outer outline ``(row, col)`` of ``obj`` at the local levels ``level_map``
    (:func:`edge_levels`; read on :func:`_ring` of ``obj`` only): the crossing of each
    edge's own half-way grey on its outer side.  Pixels outside ``obj`` count as air, its
    inside (a bright inside, a focal spot, the inner side of a rim) as dark, so only its
    outer boundary is traced."""
    ski = _skimage()
    rows, cols = g.shape
    ring = _ring(obj)
    r0, r1, c0, c1 = bbox(ring, pad=1) or (0, rows, 0, cols)
    o, rg = obj[r0:r1, c0:c1], ring[r0:r1, c0:c1]
    h = np.where(rg, g[r0:r1, c0:c1] - np.where(rg, level_map[r0:r1, c0:c1], 0.0),
                 np.where(o, -0.5, 1.0))
    inner = erode(obj, 1)[r0:r1, c0:c1]
    full = np.ones(g.shape)                   # (traced on the whole frame: the same last bits)
    full[r0:r1, c0:c1] = np.where(o, np.where(inner & (h >= 0), -0.5, h), np.maximum(h, 1e-6))
    contours = ski.measure.find_contours(full, 0.0)
    pts = np.vstack([c for c in contours if len(c) > 10]) if contours else np.zeros((0, 2))
    inside = ((pts[:, 0] > 1.5) & (pts[:, 0] < rows - 2.5) & (pts[:, 1] > 1.5) & (pts[:, 1] < cols - 2.5))
    return pts[inside]


def outline_points(g, obj, level, air_level):
    """The sub-pixel outline of a single view's object: :func:`contour_points` at ``level``
    for a dark body, :func:`rim_contour` at the local levels for a rim (:func:`is_rim`)."""
    if not is_rim(g, obj, air_level):
        return contour_points(g, obj, level)
    air = erode(~obj, 3)
    noise = air_noise(g, air if air.any() else ~obj, floor=EDGE_STEP * air_level / EDGE_SIGMAS)
    level_map, _ = edge_levels(g, air_level, noise, where=_ring(obj))
    return rim_contour(g, obj, level_map)


def refined_line(outline, line, objects_cols, cols):
    """The line fitted to the sub-pixel glass outline away from every object, and its scatter."""
    a, b = line
    r, c = outline[:, 0], outline[:, 1]
    away = np.ones(len(c), dtype=bool)
    for c0, c1, margin in objects_cols:
        away &= (c < c0 - margin) | (c > c1 + margin)
    sigma = math.nan
    for _ in range(3):
        d = r - (a * c + b)
        near = away & (np.abs(d) < 2.0)
        if near.sum() < 20:
            break
        a, b = np.polyfit(c[near], r[near], 1)
        d = r[near] - (a * c[near] + b)
        sigma = 1.4826 * float(np.median(np.abs(d - np.median(d))))
    return (float(a), float(b)), sigma


def without_specks(outline, line, specks):
    """The outline without the dust standing on the glass (its points above the line)."""
    r, c = outline[:, 0], outline[:, 1]
    drop = np.zeros(len(c), dtype=bool)
    for c0, c1, *rows in specks:
        this = (c >= c0 - 3) & (c <= c1 + 3) & (r < line[0] * c + line[1] - 1.5)
        if rows:                                    # floating: only its own box
            this &= (r >= rows[0] - 3) & (r <= rows[1] + 3)
        drop |= this
    return outline[~drop]
