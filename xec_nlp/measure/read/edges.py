"""Edges darker than the air around them, whatever the grey inside: the local outline level.

Room: *measurement* (images).  A dark body on bright air (a gel sphere in air, a lensing
sphere with its bright spot) has one grey inside its outline; a transparent sphere in a
liquid of near refractive index has an inside as bright as the air, a dark rim of
0.5-3 um along its outline, a bright focal spot and a faint bright halo outside (the
Becke line).  Both are read here by their edge: a pixel is edge when it is darker than
half-way between the air and the darkest grey near it (:func:`edge_levels`), that
darkest grey being a step below the air.  The glass band, a silhouette's body, a thick or
a thin rim and a rim of half the contrast are all found so; a halo, brighter than the
air, never is.  Used by :mod:`~xec_nlp.measure.read.segment` (the dark phase, the glass's
side) and :mod:`~xec_nlp.measure.read.outline` (the sub-pixel outline of rims).
"""

from __future__ import annotations

import numpy as np

from .pixels import erode, local_minimum, median

#: an edge is a step or a rim darker than the air by this many sigmas of the smoothed
#: image's noise there (and by :data:`EDGE_STEP` of the air's grey at least)
EDGE_SIGMAS = 6.0
EDGE_STEP = 0.05
#: the darkest grey within this many pixels [px] of a point is the dark side of its edge:
#: a blurred step (PSF and smoothing, some 1.4 px) reaches its plateau within it, and a
#: rim of 0.5-3 um has its darkest line within it
LEVEL_REACH_PX = 5


def air_noise(g, air, floor=None) -> float:
    """Scatter of the smoothed grey image ``g`` in the air (``air``: a mask of it), from its
    departure from a wider smoothing (robust: median absolute deviation).  ``floor``: the
    noise matters only above it (an edge's step, :func:`edge_levels`, is the larger of
    :data:`EDGE_SIGMAS` noises and :data:`EDGE_STEP` of the air): when the air read on every
    fourth row and column puts it under 0.8 of that floor, that reading is returned (on the
    tests' and the photographs' frames it was within 5 % of the whole air's)."""
    inner = erode(air, 4)
    inner = inner if inner.sum() > 200 else air
    if floor is not None and min(g.shape) >= 64:
        d = (g[::4, ::4] - _box_mean_on_grid(g, 7, 4))[inner[::4, ::4]]
        if d.size >= 2000:
            rough = 1.4826 * median(np.abs(d - median(d)))
            if rough < 0.8 * floor:
                return rough
    from scipy import ndimage
    d = (g - ndimage.uniform_filter(g, 7))[inner]
    return 1.4826 * median(np.abs(d - median(d))) if d.size else 0.0


def _box_mean_on_grid(g, size, step):
    """``scipy.ndimage.uniform_filter(g, size)[::step, ::step]`` (reflected borders)."""
    h = size // 2
    p = np.pad(g, h, mode="symmetric")
    rows = sum(p[i:i + g.shape[0]:step] for i in range(size))
    return sum(rows[:, j:j + g.shape[1]:step] for j in range(size)) / (size * size)


def edge_step(air_level, noise) -> float:
    """How far below the air an edge's darkest grey lies at least (:func:`edge_levels`)."""
    return max(EDGE_SIGMAS * noise, EDGE_STEP * air_level)


def edge_levels(g, air_level, noise, exclude=None, where=None, dark_only=False):
    """The local outline level of every pixel and where it is an edge's: half-way between
    the air and the darkest grey within :data:`LEVEL_REACH_PX` (``exclude``: pixels not
    counted, a glass band under a sphere's foot), wherever that darkest grey is a step
    below the air (:data:`EDGE_SIGMAS`, :data:`EDGE_STEP`).  A silhouette's, a thick
    lensing rim's and a thin dark rim's outer edge alike are then traced half-way between
    the air and their own darkest grey, on their outer side; a bright halo (Becke line)
    just outside is never dark, so it is not edge and sets no level.  Returns ``(level,
    significant)``; ``where``: the pixels asked about (elsewhere not significant, the
    level infinite); ``dark_only``: the level wanted only where significant (the darkest
    grey then read only within reach of a pixel a step dark)."""
    src = g if exclude is None else np.where(exclude, air_level, g)
    step = edge_step(air_level, noise)
    size = 2 * LEVEL_REACH_PX + 1
    if where is None:
        where = np.ones(g.shape, dtype=bool)
    if dark_only:   # the blocks of 8 px next to a block with a pixel a step dark (reach 5 px)
        where = where & near_blocks(src < air_level - step, 8)
    m = local_minimum(src, size, where)
    return 0.5 * (air_level + m), (m < air_level - step) & where


def near_blocks(mask, block):
    """The pixels in, or next to, a ``block`` x ``block`` block holding a True of ``mask``."""
    R, C = mask.shape
    pr, pc = -R % block, -C % block
    m = np.pad(mask, ((0, pr), (0, pc))) if pr or pc else mask
    coarse = m.reshape(m.shape[0] // block, block, m.shape[1] // block, block).any(axis=(1, 3))
    grown = coarse.copy()
    grown[1:] |= coarse[:-1]
    grown[:-1] |= coarse[1:]
    wide = grown.copy()
    wide[:, 1:] |= grown[:, :-1]
    wide[:, :-1] |= grown[:, 1:]
    return np.repeat(np.repeat(wide, block, axis=0), block, axis=1)[:R, :C]


def edge_mask(g, air, where=None):
    """The pixels of ``g`` darker than their local level (:func:`edge_levels`), the air's
    grey ``air`` (a mask of it) setting the level and the noise: thin and faint rims and
    the step of a silhouette alike (``where``: the pixels asked about, False elsewhere)."""
    air_level = median(g[air]) if air.any() else 1.0
    noise = air_noise(g, air, floor=EDGE_STEP * air_level / EDGE_SIGMAS)
    level, significant = edge_levels(g, air_level, noise, where=where, dark_only=True)
    return significant & (g < level)


def is_rim(g, obj, air_level) -> bool:
    """Whether ``obj`` (filled) is a rim around an inside about as bright as the air (a
    transparent sphere) rather than a dark body: the grey of its top quarter, inside its
    outline's darkest band (:data:`LEVEL_REACH_PX`), is nearer the air than that band."""
    rows = np.flatnonzero(obj.any(axis=1))
    if rows.size < 4:
        return False
    last = rows[0] + 0.25 * (rows[-1] - rows[0])
    top = obj & (np.arange(obj.shape[0])[:, None] <= last)
    quarter = (rows[0], int(np.floor(last)) + 1)          # the rows of ``top``
    band = top & ~erode(obj, LEVEL_REACH_PX, rows=quarter)
    body = top & erode(obj, 2 * LEVEL_REACH_PX, rows=quarter)
    if band.sum() < 10 or body.sum() < 10:
        return False
    darkest = median(local_minimum(g, 2 * LEVEL_REACH_PX + 1, band)[band])
    return median(g[body]) > 0.5 * (air_level + darkest)
