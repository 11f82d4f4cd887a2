"""The pixel work of a side view: grey levels, the dark object, its sub-pixel outline.

Room: *measurement* (images).  With the read stage's other modules, the only use of
scikit-image (the optional extra ``[image]``).  Grey levels scaled by their 99.5 percentile;
contrast detected from the top rows (air) unless ``inverted`` is given; uneven
illumination divided out by a quadratic surface fitted to the air (an inside
brighter than the air clipped to the air's grey before Otsu's threshold); the dark
phase thresholded half-way between air and object (the edges of a thin or faint rim,
:mod:`~xec_nlp.measure.read.edges`, join it in
:func:`~xec_nlp.measure.read.field.read_field`), holes filled (the bright
lensing spot inside a sphere), specks removed, a pipette or needle that reaches
down from the top border cut off where it widens into the object; the largest
dark component kept; its outline traced at sub-pixel precision by
``skimage.measure.find_contours`` on the lightly smoothed grey image, at the
level half-way between the air and the *sphere's* grey (its upper part); a rim
around a bright inside (:func:`~xec_nlp.measure.read.edges.is_rim`) at every edge's own
level instead (:mod:`~xec_nlp.measure.read.outline`).  What
the outline means (glass, orientation, contact angles) is for
:mod:`~xec_nlp.measure.edge.edge_map`.
"""

from __future__ import annotations

import numpy as np

from .edges import is_rim

# (the orientation's and the pixels' names were this module's before; still importable here)
from .orientation import (  # noqa: F401
    PLAIN_SHARE,
    PLAIN_TILT_DEG,
    consensus_line,
    is_inverted,
    quarter_turns,
    smoothed,
)
from .pixels import (
    SMOOTH_PX,
    background,
    bbox,
    dilate,
    erode,
    fill_holes,
    median,
    percentiles,
    pieces,
    whole,
)


def available() -> bool:
    """Whether scikit-image (the ``[image]`` extra) can be imported."""
    try:
        _skimage()
    except ImportError:
        return False
    return True


def _skimage():
    try:
        import skimage.color
        import skimage.filters
        import skimage.io
        import skimage.measure
        import skimage.morphology
    except ImportError as err:
        raise ImportError("image input needs scikit-image: pip install 'xec_nlp[image]'") from err
    return skimage


def load_image(image) -> np.ndarray:
    """A 2-D float array in [0, 1] (scaled by the 99.5 percentile) from an
    array or a file (grey or colour, 8 or 16 bit)."""
    ski = _skimage()
    if isinstance(image, (str, bytes)) or hasattr(image, "__fspath__"):
        import os
        if not os.path.exists(image):
            raise FileNotFoundError(f"image file {image} does not exist")
        try:
            arr = ski.io.imread(image)
        except Exception as err:         # the imaging backends' messages run over many lines
            lines = [line.strip() for line in str(err).splitlines() if line.strip()]
            raise ValueError(f"cannot read {image} as an image (PNG, TIFF, BMP, JPEG): "
                             f"{lines[0][:160] if lines else type(err).__name__}") from None
    else:
        arr = np.asarray(image)
    if arr.ndim == 3 and arr.shape[-1] in (3, 4):
        arr = ski.color.rgb2gray(arr[..., :3].astype(float) / (np.iinfo(arr.dtype).max
                                                               if arr.dtype.kind in "ui" else 1.0))
    elif arr.ndim != 2:
        raise ValueError(f"image must be 2-D (grey) or colour (rows, cols, 3|4), got shape {arr.shape}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError("image contains NaN or infinite values")
    if min(arr.shape) < 16:
        raise ValueError(f"image of {arr.shape} pixels is too small")
    lo, hi = percentiles(arr, [0.5, 99.5])
    if hi <= lo or hi <= 0:
        raise ValueError("image has no contrast (all pixels alike)")
    # scaled, not stretched: illumination multiplies the grey levels, so only
    # with zero kept at zero does dividing by the air's background make the
    # object's grey uniform across the image (a stretch would leave the glass,
    # lit differently from the sphere's top, at another grey)
    return np.clip(arr / hi, 0.0, 1.0)



def _cut_needle(mask):
    """Remove a dark object reaching down from the top border, down to where it widens.

    A needle keeps its width for at least as many rows as it is wide; an object
    clipped by the top border (a sphere whose apex is out of the frame) widens at
    once, like a circle's chord, and is left whole."""
    top = np.flatnonzero(mask[0])
    if top.size == 0:
        return mask, False
    c0, c1 = top.min(), top.max()
    width = c1 - c0 + 1
    if width > 0.3 * mask.shape[1]:
        return mask, False          # not a needle: the object fills the top
    band = slice(max(c0 - width, 0), min(c1 + width + 1, mask.shape[1]))
    widths = mask[:, band].sum(axis=1)
    straight = np.flatnonzero((widths > 1.3 * width) | (widths == 0))
    if (straight[0] if straight.size else mask.shape[0]) < max(width, 5):
        return mask, False          # widens at once: a clipped object, not a needle
    out = mask.copy()
    for r in range(mask.shape[0]):
        row = mask[r, band]
        if row.sum() > 1.6 * width or row.sum() == 0:
            break
        out[r, band] = False
    return out, True



def phases(img, inverted, seen=None):
    """The smoothed, illumination-corrected grey image ``g``, the mask of the dark phase
    (specks removed, a needle cut off), whether the image was inverted, whether a needle
    was cut off, and the air's and the dark phase's grey (``img``: :func:`load_image`'s
    output; ``inverted``: None detects it; ``seen``: :func:`smoothed` of ``img``, when
    computed already)."""
    ski = _skimage()
    g, threshold = seen if seen is not None else (smoothed(img) if inverted is None
                                                   else (ski.filters.gaussian(img, SMOOTH_PX), None))
    if inverted is None:
        inverted = is_inverted(g, threshold)
    if inverted:
        g = 1.0 - g
    # the air read from the frame's borders up: an inside brighter than the air (a
    # transparent sphere's, a focal spot) is clipped to the air's grey, or Otsu's threshold
    # would part it from the air and take the air for dark
    depth = max(2, min(g.shape) // 50)
    brightest = max(float(np.median(strip)) for strip in
                    (g[:depth], g[-depth:], g[:, :depth], g[:, -depth:]))
    air = g > ski.filters.threshold_otsu(np.minimum(g, brightest))
    g = g / background(g, erode(air, 3))
    air_level = median(g[air])
    dark_level = median(g[~air]) if (~air).any() else 0.0
    # (the edges darker than the air around them, a thin or faint rim's, join the dark
    # phase in read_field, where a whole field is seen: here they cut a photograph's
    # drop, hazy and textured, into pieces, and a light fitted to the open air alone
    # lost pyDSA's contact)
    mask = g < 0.5 * (air_level + dark_level)
    mask, needle = _cut_needle(mask)
    found = pieces(mask, connectivity=1)     # skimage.morphology.remove_small_objects
    mask = mask & ~whole(found, mask.shape, found[3] <= max(int(2e-4 * mask.size), 16))
    if not mask.any():
        raise ValueError("no dark object in the image (is it brightfield? pass inverted=True otherwise)")
    return g, mask, bool(inverted), needle, air_level, dark_level


def sphere_level(g, obj, air_level, dark_level):
    """The outline level half-way between the air and the sphere's own grey (the top
    quarter of ``obj``, far from the glass), and that grey."""
    rows = np.flatnonzero(obj.any(axis=1))
    top = obj & (np.arange(obj.shape[0])[:, None] <= rows[0] + 0.25 * (rows[-1] - rows[0]))
    body = erode(top, 2)
    if body.sum() > 20:
        dark_level = median(g[body])
    return 0.5 * (air_level + dark_level), dark_level


def segment(img, inverted, known=None):
    """The smoothed, illumination-corrected grey image ``g``, the object mask (the largest
    dark component, holes filled), the outline level, whether the image was inverted,
    whether a needle was cut off, and the air's and the object's grey (``img``:
    :func:`load_image`'s output; ``inverted``: None detects it; ``known``: the output of
    :func:`phases` for this image, when it was computed already)."""
    _skimage()                          # (scikit-image, the [image] extra, is needed)
    g, mask, inverted, needle, air_level, dark_level = known or phases(img, inverted)
    found = pieces(mask)
    sizes = found[3].copy()
    sizes[0] = 0
    obj = fill_holes(whole(found, mask.shape, np.arange(sizes.size) == np.argmax(sizes)))
    if is_rim(g, obj, air_level):       # the glass's grey (traced at its own level)
        depth = max(2, obj.shape[0] // 100)
        bottom = obj[-4 * depth:]
        dark_level = float(np.median(g[-4 * depth:][bottom])) if bottom.any() else dark_level
        return g, obj, 0.5 * (air_level + dark_level), inverted, needle, air_level, dark_level
    level, dark_level = sphere_level(g, obj, air_level, dark_level)
    return g, obj, level, inverted, needle, air_level, dark_level


def contour_points(g, obj, level):
    """Sub-pixel outline of ``obj`` at ``level`` on the grey image ``g``, as (row, col)."""
    ski = _skimage()
    near = dilate(obj, 3)
    rows, cols = g.shape
    # the level's crossings lie in the box around ``near`` (the air beyond is all above it);
    # traced on the whole frame all the same, for the coordinates' last bits
    r0, r1, c0, c1 = bbox(near, pad=1) or (0, rows, 0, cols)
    comp = np.full(g.shape, max(1.0, level * 2))                       # other objects -> air
    inner = erode(obj, 3)[r0:r1, c0:c1]
    box = np.where(near[r0:r1, c0:c1], g[r0:r1, c0:c1], comp[r0:r1, c0:c1])
    comp[r0:r1, c0:c1] = np.where(inner, level * 0.5, box)   # texture, bright spots -> object
    contours = ski.measure.find_contours(comp, level)
    pts = np.vstack([c for c in contours if len(c) > 10]) if contours else np.zeros((0, 2))
    inside = ((pts[:, 0] > 1.5) & (pts[:, 0] < rows - 2.5) & (pts[:, 1] > 1.5) & (pts[:, 1] < cols - 2.5))
    return pts[inside]
