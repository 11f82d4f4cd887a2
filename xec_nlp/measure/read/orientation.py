"""Which way a side view is turned: the glass's border and the object's phase.

Room: *measurement* (images).  :func:`quarter_turns` brings a glass seen along a side
border to the bottom; :func:`is_inverted` tells whether the object (glass and sphere) is
the bright phase; :func:`consensus_line` is the straight line most of a row per column
lie on (the plain band there, the glass of a field in
:mod:`~xec_nlp.measure.read.field`).  Both decisions read the lightly smoothed image and
its Otsu threshold, computed once per frame (:func:`smoothed`).
"""

from __future__ import annotations

import math

import numpy as np

from .edges import edge_mask
from .pixels import background, erode, reached_from_top, smooth


def smoothed(img):
    """The lightly smoothed image (:func:`~xec_nlp.measure.read.pixels.smooth`) and its Otsu
    threshold: what :func:`quarter_turns` and :func:`is_inverted` read."""
    from skimage.filters import threshold_otsu
    g = smooth(img)
    return g, threshold_otsu(g)


def quarter_turns(img, seen=None) -> int:
    """Quarter turns (``numpy.rot90``'s ``k``) that bring a glass seen along the left or
    right border to the bottom: 1 or -1 when the left and right borders are each of one
    phase and not the same one (glass on one, air on the other), else 0 (the glass is
    at the top or the bottom, which the edge's levelling tells apart).  ``seen``:
    :func:`smoothed` of ``img``, when computed already."""
    g, threshold = seen if seen is not None else smoothed(img)
    bright = g > threshold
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
    for step in (4, 2):
        if min(g.shape) >= step * REDUCED_MIN_PX:
            reduced, agreed = _bulging_phase(g[::step, ::step], bright[::step, ::step], top_bright)
            if agreed:
                return reduced
    return _bulging_phase(g, bright, top_bright)[0]


#: :func:`is_inverted` reads a frame on every fourth (then every other) row and column
#: first, when that leaves this many pixels [px] across, and keeps that reading when both
#: phases' departures there agree
REDUCED_MIN_PX = 150


def _bulging_phase(g, bright, top_bright):
    """:func:`is_inverted` of a frame whose top and bottom rows are of opposite phases
    (``top_bright``: the top's is the bright one), and whether the departures of both
    phases from their plain bands were seen and agree."""
    bottom_bright = not top_bright
    top = bright if top_bright else ~bright
    count = _open_top(g, top, top_bright).sum(axis=0).astype(float)          # top phase
    # and the bottom one from the bottom border: the air's count falls by a whole sphere
    # (a rim closes its inside off), the other's rises by as much for a dark body, by the
    # rim alone for a transparent sphere (flat over a wide one: it passed for the band)
    below = _open_top(g[::-1], ~top[::-1], not top_bright)[::-1].sum(axis=0).astype(float)
    seen = [(d, is_top) for d, is_top in ((_departure(count, g.shape), True),
                                          (_departure(below, g.shape), False)) if d is not None]
    if seen:
        votes = {top_bright if (d > 0) == is_top else bottom_bright for d, is_top in seen}
        d, is_top = max(seen, key=lambda s: abs(s[0]))
        return top_bright if (d > 0) == is_top else bottom_bright, len(seen) == 2 and len(votes) == 1
    width = max(3, g.shape[1] // 50)
    smooth = np.convolve(count, np.ones(width) / width, mode="valid")
    end = max(width, 3, g.shape[1] // 12)           # the plain bands at the frame's sides
    ends = (float(np.median(count[:end])), float(np.median(count[-end:])))
    top_bulges = smooth.max() - max(ends) > min(ends) - smooth.min()
    return (top_bright if top_bulges else bottom_bright), False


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
    gg = g if top_bright else g.max() - g
    air = erode(top, 3)
    air = air if air.sum() > 50 else top
    gg = gg / background(gg, air)
    return reached_from_top(top & ~edge_mask(gg, air, where=top))

