"""A glass lighter than the sphere: where its own edge is.  Room: *measurement* (images).

The outline of a side view is traced at the grey half-way between air and the
*sphere* (:mod:`xec_nlp.measure.edge.edge_map`); a glass of another grey (a grey glass
with the sphere's reflection in it) has its own step elsewhere, so its traced
edge sits about a pixel low.  :func:`glass_shift` measures by how much, point
by point; :func:`glass_moved` moves the glass points and the levelled frame
with them, for the fit.  Measured on rendered views (README, "Known
shortfalls"): at k = 150 the fit's w error fell from -0.41..+0.12 to +0.012.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .levelled import LevelledEdge


#: a level mismatch moves a blurred step by a fraction of the blur: a larger
#: median shift [px], or per-column shifts spread wider (median absolute
#: deviation [px]), is not a clean grey step and is left alone
MAX_SHIFT_PX = 2.5
MAX_SPREAD_PX = 0.5


def _normal_profiles(g, edge: LevelledEdge, x, pixel_size, offsets):
    """Grey along the glass line's normal at levelled ``x`` (one row per point)."""
    from scipy import ndimage
    levelled = np.column_stack([np.repeat(x, offsets.size), np.tile(offsets, x.size)])
    inp = edge.to_input_frame(levelled)
    rows = g.shape[0] - 1 - inp[:, 1] / pixel_size
    prof = ndimage.map_coordinates(g, [rows, inp[:, 0] / pixel_size], order=1, mode="nearest")
    return prof.reshape(x.size, offsets.size)


def glass_shift(g, edge: LevelledEdge, level, pixel_size, dark_level, air_level) -> np.ndarray:
    """How far a grey glass's true edge lies above its traced one, at each point
    of ``edge`` [input unit]: 0 off the glass and where the glass is as dark as
    the sphere (a reflection of the sphere in it, or a dark glass).

    The outline is traced at the level half-way between air and the *sphere*;
    a grey glass's own step crosses that level off its middle, so its traced
    edge (and the glass line) sits below the true one, by about a pixel.  Far
    from the sphere (beyond 1.3 cap radii from the axis), along the normal of
    the glass line, the crossing of the glass's own half level (air and glass
    grey measured there) is compared with the crossing of ``level``: the median
    difference is the shift of the plain grey glass, scaled at each glass point
    by how grey the glass just under it is (0 for the sphere's dark, 1 for the
    plain glass's grey).
    """
    out = np.zeros(len(edge.points))
    sub = edge.on_substrate
    far = np.abs(edge.points[sub, 0] - edge.axis) > 1.3 * edge.cap_radius   # of the glass points
    if far.sum() < 10:
        return out
    offsets = np.arange(-8.0, 8.01, 0.25) * pixel_size          # along the normal, z up
    below = offsets < -4 * pixel_size
    profiles = _normal_profiles(g, edge, edge.points[sub, 0], pixel_size, offsets)
    local = np.median(profiles[:, below], axis=1)                # glass grey under each point
    prof, glass = profiles[far], local[far]
    air = np.median(prof[:, offsets > 4 * pixel_size], axis=1)
    grey = float(np.median(glass))
    if grey - dark_level < 0.1 * (air_level - dark_level):
        return out                                  # the glass is as dark as the sphere
    shifts = []
    for row, gl, ai in zip(prof, glass, air):
        if not ai - gl > 0.1 * (air_level - dark_level):
            continue
        crossings = []
        for lev in (0.5 * (gl + ai), level):
            i = np.flatnonzero((row[:-1] - lev) * (row[1:] - lev) <= 0)
            if i.size:
                j = i[np.argmin(np.abs(offsets[i]))]
                t = (lev - row[j]) / (row[j + 1] - row[j]) if row[j + 1] != row[j] else 0.5
                crossings.append(offsets[j] + t * (offsets[j + 1] - offsets[j]))
        if len(crossings) == 2:
            shifts.append(crossings[0] - crossings[1])
    shifts = np.asarray(shifts)
    if len(shifts) < 10:
        return out
    typical = float(np.median(shifts))
    spread = float(np.median(np.abs(shifts - typical)))
    if abs(typical) > MAX_SHIFT_PX * pixel_size or spread > MAX_SPREAD_PX * pixel_size:
        return out                 # not a clean step (a ragged or textured glass): leave it
    out[sub] = typical * np.clip((local - dark_level) / (grey - dark_level), 0, 1)
    return out


def glass_moved(edge: LevelledEdge, shift: np.ndarray) -> LevelledEdge:
    """``edge`` with its glass points moved up by ``shift`` and the frame with
    them: z = 0 is the moved glass again (so the fit starts from it)."""
    lift = float(np.median(shift[edge.on_substrate]))
    pts = edge.points.copy()
    pts[:, 1] += shift - lift
    c, s = math.cos(edge.tilt), math.sin(edge.tilt)
    return dataclasses.replace(edge, points=pts, apex=edge.apex - lift,
                               offset=edge.offset + np.array([-s * lift, c * lift]))
