"""Pixel operations of the reading, each the result of the SciPy or NumPy call it stands
for, computed only where the answer can differ from the obvious one.

Room: *measurement* (images).  A field of view is mostly plain air and plain glass; the
reading needs its erosions, local minima, medians and connected pieces near the objects
only.  Each function here says which call it equals:

* :func:`erode`, :func:`dilate`: ``scipy.ndimage.binary_erosion`` / ``binary_dilation``
  with ``iterations=k`` (the cross, the border outside), on the mask's bounding box;
* :func:`median`, :func:`percentiles`: ``numpy.median`` / ``numpy.percentile`` (linear),
  the order statistics selected from the values between two bounds read off a fixed
  subsample (the whole set sorted only when the bounds miss);
* :func:`local_minimum`: ``scipy.ndimage.minimum_filter`` at the pixels asked for, on the
  bands of rows that hold them;
* :func:`reached_from_top`: the pieces of a mask (``scipy.ndimage.label``) that touch the
  top row, labelled below the rows it fills and above the last row it holds.
"""

from __future__ import annotations

import numpy as np

#: below this many values a median or percentile is NumPy's own
SMALL = 50_000
#: the light smoothing of every image before it is read [px]
SMOOTH_PX = 1.0


def smooth(img):
    """The image smoothed by a Gaussian of :data:`SMOOTH_PX` (``skimage.filters.gaussian``)."""
    from skimage.filters import gaussian
    return gaussian(img, SMOOTH_PX)


def background(img, air, degree=2, samples=20000, rng=0):
    """Quadratic illumination surface fitted to the air pixels (``air``: their mask), at
    least 5 % of the air's median grey (``img`` in [0, 1]: that floor is read only where the
    surface falls under 5 %)."""
    idx = np.flatnonzero(air)
    if idx.size < 50:
        return np.ones_like(img)
    pick = idx[np.random.default_rng(rng).choice(idx.size, size=min(samples, idx.size),
                                                 replace=False)]
    rows, cols = np.divmod(pick, img.shape[1])
    r, c = rows / img.shape[0], cols / img.shape[1]
    terms = [r**i * c**j for i in range(degree + 1) for j in range(degree + 1 - i)]
    coef, *_ = np.linalg.lstsq(np.column_stack(terms), img[rows, cols], rcond=None)
    # sum of coef r^i c^j over the grid, as (rows, degree + 1) @ (degree + 1, cols) products
    powers = np.zeros((degree + 1, degree + 1))
    powers[tuple(np.array([(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]).T)] = coef
    R = (np.arange(img.shape[0]) / img.shape[0])[:, None] ** np.arange(degree + 1)
    C = (np.arange(img.shape[1]) / img.shape[1])[:, None] ** np.arange(degree + 1)
    surface = R @ powers @ C.T
    if surface.min() >= 0.05:              # over any floor (the air's median is <= 1)
        return surface
    return np.maximum(surface, 0.05 * max(median(img[air]), 1e-3))


def bbox(mask, pad=0):
    """``(r0, r1, c0, c1)`` (half-open) of the True pixels of ``mask`` grown by ``pad``
    and clipped to the array, or None when there are none."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask[rows[0]:rows[-1] + 1].any(axis=0))
    R, C = mask.shape
    return (max(int(rows[0]) - pad, 0), min(int(rows[-1]) + 1 + pad, R),
            max(int(cols[0]) - pad, 0), min(int(cols[-1]) + 1 + pad, C))


def erode(mask, k=1, rows=None):
    """``scipy.ndimage.binary_erosion(mask, iterations=k)``: the cross ``k`` times, the
    border outside the image False.  ``rows``: ``(r0, r1)``, only those rows wanted (the
    rest False; the erosion reads ``k`` rows beyond them)."""
    out = np.zeros(mask.shape, dtype=bool)
    lo, hi = (0, mask.shape[0]) if rows is None else (max(int(rows[0]), 0),
                                                      min(int(rows[1]), mask.shape[0]))
    a, b = max(lo - k, 0), min(hi + k, mask.shape[0])
    box = bbox(mask[a:b])
    if box is None or hi <= lo:
        return out
    r0, r1, c0, c1 = box
    r0, r1 = r0 + a, r1 + a
    m = np.zeros((r1 - r0 + 2, c1 - c0 + 2), dtype=bool)      # False all round
    m[1:-1, 1:-1] = mask[r0:r1, c0:c1]
    for _ in range(k):
        m[1:-1, 1:-1] = (m[1:-1, 1:-1] & m[:-2, 1:-1] & m[2:, 1:-1]
                         & m[1:-1, :-2] & m[1:-1, 2:])
    out[r0:r1, c0:c1] = m[1:-1, 1:-1]
    if rows is not None:
        out[:lo] = False
        out[hi:] = False
    return out


def dilate(mask, k=1):
    """``scipy.ndimage.binary_dilation(mask, iterations=k)``: the cross ``k`` times,
    nothing grown from outside the image (taxicab paths stay in the grown box)."""
    out = np.zeros(mask.shape, dtype=bool)
    box = bbox(mask, pad=k)
    if box is None:
        return out
    r0, r1, c0, c1 = box
    m = np.zeros((r1 - r0 + 2, c1 - c0 + 2), dtype=bool)
    m[1:-1, 1:-1] = mask[r0:r1, c0:c1]
    for _ in range(k):
        m[1:-1, 1:-1] = (m[1:-1, 1:-1] | m[:-2, 1:-1] | m[2:, 1:-1]
                         | m[1:-1, :-2] | m[1:-1, 2:])
        m[0] = m[-1] = m[:, 0] = m[:, -1] = False
    out[r0:r1, c0:c1] = m[1:-1, 1:-1]
    return out


def _order_statistics(v, ranks):
    """The values of ranks ``ranks`` (0-based, ascending) of the 1-D array ``v``, as
    ``numpy.partition`` gives them: selected among the values between two bounds read off
    a strided subsample, the whole array partitioned only when the bounds miss."""
    n = v.size
    lo_rank, hi_rank = min(ranks), max(ranks)
    if n >= SMALL:
        sample = np.sort(v[:: max(1, n // 8192)])
        m = sample.size
        margin = 4.0 * np.sqrt(m) + 16       # order statistics of the sample, in ranks
        a = int(np.floor(lo_rank / n * m - margin))
        b = int(np.ceil(hi_rank / n * m + margin))
        lo = sample[a] if a >= 0 else -np.inf
        hi = sample[b] if b < m else np.inf
        below = int(np.count_nonzero(v < lo))
        inside = v[(v >= lo) & (v <= hi)]
        if below <= lo_rank and below + inside.size > hi_rank:
            picked = np.partition(inside, [r - below for r in ranks])
            return [picked[r - below] for r in ranks]
    picked = np.partition(v, list(ranks))
    return [picked[r] for r in ranks]


def median(values) -> float:
    """``float(numpy.median(values))`` of a 1-D array."""
    v = np.asarray(values).ravel()
    if v.size < SMALL:
        return float(np.median(v))
    if np.isnan(v[:: max(1, v.size // 1024)]).any() or np.isnan(v.min()):
        return float(np.median(v))
    k1, k2 = (v.size - 1) // 2, v.size // 2
    a, b = _order_statistics(v, (k1, k2))
    return float(np.mean(np.array([a, b])))


def percentiles(values, qs):
    """``numpy.percentile(values, qs)`` (linear) of an array without NaN, as floats."""
    v = np.asarray(values).ravel()
    if v.size < SMALL:
        return [float(x) for x in np.percentile(v, qs)]
    out = []
    for q in qs:
        index = (v.size - 1) * (q / 100.0)
        prev = int(np.floor(index))
        nxt = min(prev + 1, v.size - 1)
        a, b = _order_statistics(v, (prev, nxt))
        t = index - prev
        diff = b - a
        out.append(float(b - diff * (1 - t) if t >= 0.5 else a + diff * t))
    return out


def local_minimum(src, size, where):
    """``scipy.ndimage.minimum_filter(src, size)`` at the pixels ``where`` (and around them;
    ``inf`` far from them): the filter run on the bands of rows that hold them, with the filter's
    reach above and below (its own reflection at the image's borders)."""
    from scipy import ndimage
    out = np.full(src.shape, np.inf)
    reach = size // 2
    rows = np.flatnonzero(where.any(axis=1))
    if rows.size == 0:
        return out
    # runs of rows, joined when closer than twice the reach (one filter call each)
    cuts = np.flatnonzero(np.diff(rows) > 2 * reach + 8) + 1
    for run in np.split(rows, cuts):
        r0, r1 = int(run[0]), int(run[-1]) + 1
        cols = np.flatnonzero(where[r0:r1].any(axis=0))
        c0, c1 = int(cols[0]), int(cols[-1]) + 1
        a0, a1 = max(r0 - reach, 0), min(r1 + reach, src.shape[0])
        b0, b1 = max(c0 - reach, 0), min(c1 + reach, src.shape[1])
        m = ndimage.minimum_filter(src[a0:a1, b0:b1], size=size)
        out[r0:r1, c0:c1] = m[r0 - a0:r1 - a0, c0 - b0:c1 - b0]
    return out


def reached_from_top(mask, connectivity=1):
    """The pixels of ``mask`` in pieces (4-connected, ``scipy.ndimage.label``; 8-connected
    with ``connectivity=2``) that touch its top row.  Rows it fills from the top are one piece with that row, rows below its last
    True none: only the rows between are labelled."""
    from scipy import ndimage
    out = np.zeros(mask.shape, dtype=bool)
    filled = mask.all(axis=1)
    k = int(np.argmin(filled)) if not filled.all() else mask.shape[0]
    if k == mask.shape[0]:
        return mask.copy()
    held = np.flatnonzero(mask.any(axis=1))
    if held.size == 0 or held[0] > 0:
        return out
    a, b = max(k - 1, 0), int(held[-1]) + 1
    labels, _ = ndimage.label(mask[a:b], structure=np.ones((3, 3), dtype=bool)
                              if connectivity == 2 else None)
    reach = np.zeros(labels.max() + 1, dtype=bool)
    reach[labels[0]] = True
    reach[0] = False
    out[a:b] = reach[labels]
    out[:a] = True
    return out


def _strips(mask):
    """Rows of ``mask`` all False from the top and all True from the bottom."""
    empty, full = ~mask.any(axis=1), mask.all(axis=1)
    top = int(np.argmin(empty)) if not empty.all() else mask.shape[0]
    bottom = int(np.argmin(full[::-1])) if not full.all() else mask.shape[0]
    return top, bottom


def pieces(mask, connectivity=2):
    """The connected pieces of ``mask`` (``skimage.measure.label``, the same numbers),
    labelled on the rows between those it leaves empty at the top and those it leaves
    empty, or fills, at the bottom (filled rows: one piece with the row above them).
    Returns ``(labels, a, filled, sizes)``: the labels of rows ``a`` on, whether the rows
    after them are filled, the pieces' pixel counts (label 0: the background's there)."""
    from scipy import ndimage
    rows, cols = mask.shape
    top, full = _strips(mask)
    empty = _strips(~mask)[1]
    a = min(top, rows)
    b = rows - max(full - 1, 0) if full else rows - empty
    b = max(a, b)
    structure = np.ones((3, 3), dtype=bool) if connectivity == 2 else None
    labels, count = ndimage.label(mask[a:b], structure=structure)
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    filled = bool(full) and b < rows and b > a
    if filled:
        sizes[labels[-1, 0]] += (rows - b) * cols
    return labels, a, filled, sizes


def whole(found, shape, keep):
    """The full-frame mask of the pieces ``keep`` (a boolean per label, the background's
    ignored) of :func:`pieces`' output ``found``."""
    labels, a, filled, _ = found
    out = np.zeros(shape, dtype=bool)
    b = a + labels.shape[0]
    out[a:b] = keep[labels]
    out[a:b][labels == 0] = False
    if filled:
        out[b:] = keep[labels[-1, 0]]
    return out


def full_labels(found, shape):
    """The full-frame label image of :func:`pieces`' output ``found``."""
    labels, a, filled, _ = found
    out = np.zeros(shape, dtype=labels.dtype)
    b = a + labels.shape[0]
    out[a:b] = labels
    if filled:
        out[b:] = labels[-1, 0]
    return out


def fill_holes(mask):
    """``scipy.ndimage.binary_fill_holes(mask)``: the background pieces off the border
    filled.  Rows all background at the top or the bottom are one piece with the border
    (one of them is kept), rows all foreground there hold no background (left out): only
    the rows between are labelled."""
    from scipy import ndimage
    rows = mask.shape[0]
    bg_top, fg_bottom = _strips(mask)
    fg_top, bg_bottom = _strips(~mask)
    a, top_border = (bg_top - 1, True) if bg_top else (fg_top, fg_top == 0)
    b, bottom_border = ((rows - bg_bottom + 1, True) if bg_bottom
                        else (rows - fg_bottom, fg_bottom == 0))
    if a >= b:
        return mask.copy()
    labels, count = ndimage.label(~mask[a:b])
    outer = np.zeros(count + 1, dtype=bool)
    border = [labels[:, 0], labels[:, -1]] + ([labels[0]] if top_border else []) + \
        ([labels[-1]] if bottom_border else [])
    outer[np.unique(np.concatenate(border))] = True
    outer[0] = True
    out = mask.copy()
    out[a:b] |= ~outer[labels]
    return out


def bottom_counts(found, shape, depth):
    """Pixels of each piece of :func:`pieces`' output ``found`` in the last ``depth`` rows."""
    labels, a, filled, sizes = found
    rows, cols = shape
    b = a + labels.shape[0]
    counts = np.zeros(sizes.size, dtype=np.int64)
    lo = max(rows - depth, a)
    if lo < b:
        counts += np.bincount(labels[lo - a:].ravel(), minlength=sizes.size)
    if filled:
        counts[labels[-1, 0]] += (rows - max(b, rows - depth)) * cols
    return counts
