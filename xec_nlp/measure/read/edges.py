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

#: an edge is a step or a rim darker than the air by this many sigmas of the smoothed
#: image's noise there (and by :data:`EDGE_STEP` of the air's grey at least)
EDGE_SIGMAS = 6.0
EDGE_STEP = 0.05
#: the darkest grey within this many pixels [px] of a point is the dark side of its edge:
#: a blurred step (PSF and smoothing, some 1.4 px) reaches its plateau within it, and a
#: rim of 0.5-3 um has its darkest line within it
LEVEL_REACH_PX = 5


def air_noise(g, air) -> float:
    """Scatter of the smoothed grey image ``g`` in the air (``air``: a mask of it), from its
    departure from a wider smoothing (robust: median absolute deviation)."""
    from scipy import ndimage
    inner = ndimage.binary_erosion(air, iterations=4)
    inner = inner if inner.sum() > 200 else air
    d = (g - ndimage.uniform_filter(g, 7))[inner]
    return 1.4826 * float(np.median(np.abs(d - np.median(d)))) if d.size else 0.0


def edge_levels(g, air_level, noise, exclude=None):
    """The local outline level of every pixel and where it is an edge's: half-way between
    the air and the darkest grey within :data:`LEVEL_REACH_PX` (``exclude``: pixels not
    counted, a glass band under a sphere's foot), wherever that darkest grey is a step
    below the air (:data:`EDGE_SIGMAS`, :data:`EDGE_STEP`).  A silhouette's, a thick
    lensing rim's and a thin dark rim's outer edge alike are then traced half-way between
    the air and their own darkest grey, on their outer side; a bright halo (Becke line)
    just outside is never dark, so it is not edge and sets no level.  Returns ``(level,
    significant)``."""
    from scipy import ndimage
    src = g if exclude is None else np.where(exclude, air_level, g)
    m = ndimage.minimum_filter(src, size=2 * LEVEL_REACH_PX + 1)
    step = max(EDGE_SIGMAS * noise, EDGE_STEP * air_level)
    return 0.5 * (air_level + m), m < air_level - step


def edge_mask(g, air):
    """The pixels of ``g`` darker than their local level (:func:`edge_levels`), the air's
    grey ``air`` (a mask of it) setting the level and the noise: thin and faint rims and
    the step of a silhouette alike."""
    air_level = float(np.median(g[air])) if air.any() else 1.0
    level, significant = edge_levels(g, air_level, air_noise(g, air))
    return significant & (g < level)


def is_rim(g, obj, air_level) -> bool:
    """Whether ``obj`` (filled) is a rim around an inside about as bright as the air (a
    transparent sphere) rather than a dark body: the grey of its top quarter, inside its
    outline's darkest band (:data:`LEVEL_REACH_PX`), is nearer the air than that band."""
    from scipy import ndimage
    rows = np.flatnonzero(obj.any(axis=1))
    if rows.size < 4:
        return False
    top = obj & (np.arange(obj.shape[0])[:, None] <= rows[0] + 0.25 * (rows[-1] - rows[0]))
    band = top & ~ndimage.binary_erosion(obj, iterations=LEVEL_REACH_PX)
    body = top & ndimage.binary_erosion(obj, iterations=2 * LEVEL_REACH_PX)
    if band.sum() < 10 or body.sum() < 10:
        return False
    darkest = float(np.median(ndimage.minimum_filter(g, size=2 * LEVEL_REACH_PX + 1)[band]))
    return float(np.median(g[body])) > 0.5 * (air_level + darkest)
