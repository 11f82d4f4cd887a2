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


def reached_from_top(mask):
    """The pixels of ``mask`` in pieces (4-connected, ``scipy.ndimage.label``) that touch its
    top row.  Rows it fills from the top are one piece with that row, rows below its last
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
    labels, _ = ndimage.label(mask[a:b])
    reach = np.zeros(labels.max() + 1, dtype=bool)
    reach[labels[0]] = True
    reach[0] = False
    out[a:b] = reach[labels]
    out[:a] = True
    return out
