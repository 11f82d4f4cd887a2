"""The pixel work of a side view: grey levels, the dark object, its sub-pixel outline.

Room: *measurement* (images).  The only module that imports scikit-image (the
optional extra ``[image]``).  Grey levels scaled by their 99.5 percentile;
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

import math

import numpy as np

from .edges import edge_mask, is_rim

SMOOTH_PX = 1.0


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
    lo, hi = np.percentile(arr, [0.5, 99.5])
    if hi <= lo or hi <= 0:
        raise ValueError("image has no contrast (all pixels alike)")
    # scaled, not stretched: illumination multiplies the grey levels, so only
    # with zero kept at zero does dividing by the air's background make the
    # object's grey uniform across the image (a stretch would leave the glass,
    # lit differently from the sphere's top, at another grey)
    return np.clip(arr / hi, 0.0, 1.0)



def _background(img, air, degree=2, samples=20000, rng=0):
    """Quadratic illumination surface fitted to the air pixels."""
    rows, cols = np.nonzero(air)
    if rows.size < 50:
        return np.ones_like(img)
    pick = np.random.default_rng(rng).choice(rows.size, size=min(samples, rows.size), replace=False)
    r, c = rows[pick] / img.shape[0], cols[pick] / img.shape[1]
    terms = [r**i * c**j for i in range(degree + 1) for j in range(degree + 1 - i)]
    coef, *_ = np.linalg.lstsq(np.column_stack(terms), img[rows[pick], cols[pick]], rcond=None)
    # sum of coef r^i c^j over the grid, as (rows, degree + 1) @ (degree + 1, cols) products
    powers = np.zeros((degree + 1, degree + 1))
    powers[tuple(np.array([(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]).T)] = coef
    R = (np.arange(img.shape[0]) / img.shape[0])[:, None] ** np.arange(degree + 1)
    C = (np.arange(img.shape[1]) / img.shape[1])[:, None] ** np.arange(degree + 1)
    return np.maximum(R @ powers @ C.T, 0.05 * max(float(np.median(img[air])), 1e-3))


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


def quarter_turns(img) -> int:
    """Quarter turns (``numpy.rot90``'s ``k``) that bring a glass seen along the left or
    right border to the bottom: 1 or -1 when the left and right borders are each of one
    phase and not the same one (glass on one, air on the other), else 0 (the glass is
    at the top or the bottom, which the edge's levelling tells apart)."""
    ski = _skimage()
    g = ski.filters.gaussian(img, SMOOTH_PX)
    bright = g > ski.filters.threshold_otsu(g)
    depth = max(2, min(g.shape) // 100)
    frac = {name: float(np.mean(strip)) for name, strip in
            (("top", bright[:depth]), ("bottom", bright[-depth:]),
             ("left", bright[:, :depth]), ("right", bright[:, -depth:]))}

    def opposite(a, b):
        return min(frac[a], frac[b]) < 0.03 and max(frac[a], frac[b]) > 0.97

    if opposite("top", "bottom") or not opposite("left", "right"):
        return 0
    # the glass is the phase that bulges into the other (is_inverted): counted row by
    # row, its share rises above its share in the plain rows at the frame's ends
    share = (bright == (frac["left"] > 0.5)).mean(axis=1)       # the left border's phase
    end = max(3, g.shape[0] // 12)
    ends = (float(np.median(share[:end])), float(np.median(share[-end:])))
    left_bulges = share.max() - max(ends) > min(ends) - share.min()
    return 1 if left_bulges else -1


def consensus_line(cols, tops, max_tilt, rng, trials=3000, below_penalty=2.0):
    """The straight line most of ``tops`` (a row per column, NaN where none) lie on, within
    ``max_tilt`` [rad] of the rows: ``(slope, intercept)`` [rows per column, rows].  Random
    pairs of columns propose lines, scored by the columns within 2 px of them less
    ``below_penalty`` times those more than 3 px below; the best refined by least squares on its inliers.  (A
    field's glass from the envelope of its glass band, :mod:`~xec_nlp.measure.read.field`;
    the plain band of a view in :func:`is_inverted`.)"""
    ok = np.isfinite(tops)
    c, t = cols[ok], tops[ok]
    if c.size < 10:
        raise ValueError("no glass band along the bottom of the view")
    i, j = rng.integers(c.size, size=(2, trials))
    keep = np.abs(c[j] - c[i]) > 0.05 * c.size
    i, j = i[keep], j[keep]
    slope = (t[j] - t[i]) / (c[j] - c[i])
    good = np.abs(slope) <= math.tan(max_tilt)
    slope, icpt = slope[good], t[i][good] - slope[good] * c[i][good]
    if slope.size == 0:
        raise ValueError("no glass band along the bottom of the view")
    score = np.zeros(slope.size)
    for a in range(0, slope.size, 256):                  # (candidates, columns) in blocks
        d = t[None, :] - (slope[a:a + 256, None] * c[None, :] + icpt[a:a + 256, None])
        score[a:a + 256] = (np.abs(d) <= 2.0).sum(axis=1) - below_penalty * (d > 3.0).sum(axis=1)
    best = int(np.argmax(score))
    a, b = slope[best], icpt[best]
    for tol in (2.0, 1.5):
        inl = np.abs(t - (a * c + b)) <= tol
        if inl.sum() < 2:
            break
        a, b = np.polyfit(c[inl], t[inl], 1)
    return float(a), float(b)


def _stretches(on, share=0.02):
    """Runs of True in ``on`` at least ``share`` of its length long, runs closer than
    that (a noisy column inside one stretch) taken as one."""
    size = max(3.0, share * on.size)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    runs = []
    for a, b in zip(edges[::2], edges[1::2]):
        if runs and a - runs[-1][1] < size:
            runs[-1][1] = b
        else:
            runs.append([a, b])
    return sum(b - a >= size for a, b in runs)


#: the plain band of :func:`is_inverted`: within this tilt [deg], on this share of columns
PLAIN_TILT_DEG = 8.0
PLAIN_SHARE = 0.1


def is_inverted(g, threshold) -> bool:
    """Whether the object (glass and sphere) is the *bright* phase of a side view.

    The object phase is the one that bulges into the other: the sphere stands on (or
    hangs from) the glass, so counted column by column, the phase that holds the glass
    band has more pixels where the sphere is.  The count per column of the phase met at
    the top of the frame lies on a straight line where the band is plain (the glass,
    tilted or not: :func:`consensus_line` on at least :data:`PLAIN_SHARE` of the
    columns, at one side of the frame or in two stretches apart, for a sphere's flat
    top is not the glass); where the count departs from that line, it departs upwards
    if the top phase is the object.  With no such line (a view the sphere fills), the
    frame's left and right ends are taken as the plain band, the phase whose count
    rises furthest above its count there being the object (alone, that rule was fooled
    by a sphere cut by a border and a tilted glass: a field read as bright objects on
    dark air).  (The top rows alone decided before: a sphere hanging under a dark glass
    then read as a bright object on dark air.)  Where the frame shows no such bands, a
    dark top is read as inverted, as before."""
    bright = g > threshold
    top_bright = bool(np.median(bright[: max(2, g.shape[0] // 20)]) > 0.5)
    bottom_bright = bool(np.median(bright[-max(2, g.shape[0] // 20):]) > 0.5)
    if top_bright == bottom_bright:
        return not top_bright
    top = bright if top_bright else ~bright
    count = _open_top(g, top, top_bright).sum(axis=0).astype(float)          # top phase
    # and the bottom one from the bottom border: the air's count falls by a whole sphere
    # (a rim closes its inside off), the other's rises by as much for a dark body, by the
    # rim alone for a transparent sphere (flat over a wide one: it passed for the band)
    below = _open_top(g[::-1], ~top[::-1], not top_bright)[::-1].sum(axis=0).astype(float)
    seen = [(d, is_top) for d, is_top in ((_departure(count, g.shape), True),
                                          (_departure(below, g.shape), False)) if d is not None]
    if seen:
        d, is_top = max(seen, key=lambda s: abs(s[0]))
        return top_bright if (d > 0) == is_top else bottom_bright
    width = max(3, g.shape[1] // 50)
    smooth = np.convolve(count, np.ones(width) / width, mode="valid")
    end = max(width, 3, g.shape[1] // 12)           # the plain bands at the frame's sides
    ends = (float(np.median(count[:end])), float(np.median(count[-end:])))
    top_bulges = smooth.max() - max(ends) > min(ends) - smooth.min()
    return top_bright if top_bulges else bottom_bright


def _departure(count, shape):
    """The signed sum of the departures of a phase's count per column from the plain
    band's straight line (:func:`is_inverted`), None when no plain band is seen."""
    cols = np.arange(count.size, dtype=float)
    # a column all of one phase is an object cut by the top or bottom border, no band
    banded = np.where((count > 1) & (count < shape[0] - 1), count, np.nan)
    try:    # the plain band: the straight line most columns' counts lie on (any tilt)
        slope, icpt = consensus_line(cols, banded, math.radians(PLAIN_TILT_DEG),
                                     np.random.default_rng(0), below_penalty=0.0)
    except ValueError:
        return None
    end = max(3, shape[1] // 12)              # the frame's sides
    resid = count - (slope * cols + icpt)
    on, off = np.abs(resid) <= 2.0, np.abs(resid) > 3.0
    # the glass, not a sphere's flat top: on the line at one side of the frame at
    # least, or in two stretches apart (between spheres cut by both sides)
    at_a_side = max(on[:end].mean(), on[-end:].mean()) > 0.5
    if on.mean() >= PLAIN_SHARE and (at_a_side or _stretches(on) >= 2) and off.any():
        return float(resid[off].sum())
    return None


def _open_top(g, top, top_bright):
    """The top phase's pixels reached from the top border without crossing an edge of the
    other phase's sign (:func:`edge_mask`): a transparent sphere's inside, as bright as the
    air, is closed off by its rim and counts with the glass it stands on."""
    from scipy import ndimage
    gg = g if top_bright else g.max() - g
    air = ndimage.binary_erosion(top, iterations=3)
    air = air if air.sum() > 50 else top
    gg = gg / _background(gg, air)
    labels, _ = ndimage.label(top & ~edge_mask(gg, air))
    reach = np.zeros(labels.max() + 1, dtype=bool)
    reach[labels[0]] = True
    reach[0] = False
    return reach[labels]


def phases(img, inverted):
    """The smoothed, illumination-corrected grey image ``g``, the mask of the dark phase
    (specks removed, a needle cut off), whether the image was inverted, whether a needle
    was cut off, and the air's and the dark phase's grey (``img``: :func:`load_image`'s
    output; ``inverted``: None detects it)."""
    ski = _skimage()
    from scipy import ndimage
    g = ski.filters.gaussian(img, SMOOTH_PX)
    if inverted is None:
        inverted = is_inverted(g, ski.filters.threshold_otsu(g))
    if inverted:
        g = 1.0 - g
    # the air read from the frame's borders up: an inside brighter than the air (a
    # transparent sphere's, a focal spot) is clipped to the air's grey, or Otsu's threshold
    # would part it from the air and take the air for dark
    depth = max(2, min(g.shape) // 50)
    brightest = max(float(np.median(strip)) for strip in
                    (g[:depth], g[-depth:], g[:, :depth], g[:, -depth:]))
    air = g > ski.filters.threshold_otsu(np.minimum(g, brightest))
    g = g / _background(g, ndimage.binary_erosion(air, iterations=3))
    air_level = float(np.median(g[air]))
    dark_level = float(np.median(g[~air])) if (~air).any() else 0.0
    # (the edges darker than the air around them, a thin or faint rim's, join the dark
    # phase in read_field, where a whole field is seen: here they cut a photograph's
    # drop, hazy and textured, into pieces, and a light fitted to the open air alone
    # lost pyDSA's contact)
    mask = g < 0.5 * (air_level + dark_level)
    mask, needle = _cut_needle(mask)
    mask = ski.morphology.remove_small_objects(mask, max_size=max(int(2e-4 * mask.size), 16))
    if not mask.any():
        raise ValueError("no dark object in the image (is it brightfield? pass inverted=True otherwise)")
    return g, mask, bool(inverted), needle, air_level, dark_level


def fill_holes(mask):
    """``scipy.ndimage.binary_fill_holes`` by labelling the background once (3x faster on
    a field of view; the same result: holes are background pieces off the border)."""
    from scipy import ndimage
    labels, count = ndimage.label(~mask)
    outer = np.zeros(count + 1, dtype=bool)
    outer[np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))] = True
    outer[0] = True
    return mask | ~outer[labels]


def sphere_level(g, obj, air_level, dark_level):
    """The outline level half-way between the air and the sphere's own grey (the top
    quarter of ``obj``, far from the glass), and that grey."""
    from scipy import ndimage
    rows = np.flatnonzero(obj.any(axis=1))
    top = obj & (np.arange(obj.shape[0])[:, None] <= rows[0] + 0.25 * (rows[-1] - rows[0]))
    body = ndimage.binary_erosion(top, iterations=2)
    if body.sum() > 20:
        dark_level = float(np.median(g[body]))
    return 0.5 * (air_level + dark_level), dark_level


def segment(img, inverted, known=None):
    """The smoothed, illumination-corrected grey image ``g``, the object mask (the largest
    dark component, holes filled), the outline level, whether the image was inverted,
    whether a needle was cut off, and the air's and the object's grey (``img``:
    :func:`load_image`'s output; ``inverted``: None detects it; ``known``: the output of
    :func:`phases` for this image, when it was computed already)."""
    ski = _skimage()
    g, mask, inverted, needle, air_level, dark_level = known or phases(img, inverted)
    labels = ski.measure.label(mask)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    obj = fill_holes(labels == np.argmax(sizes))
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
    from scipy import ndimage
    near = ndimage.binary_dilation(obj, iterations=3)
    inner = ndimage.binary_erosion(obj, iterations=3)
    comp = np.where(near, g, max(1.0, level * 2))            # other objects -> air
    comp = np.where(inner, level * 0.5, comp)               # texture, bright spots inside -> object
    contours = ski.measure.find_contours(comp, level)
    pts = np.vstack([c for c in contours if len(c) > 10]) if contours else np.zeros((0, 2))
    rows, cols = g.shape
    inside = ((pts[:, 0] > 1.5) & (pts[:, 0] < rows - 2.5) & (pts[:, 1] > 1.5) & (pts[:, 1] < cols - 2.5))
    return pts[inside]
