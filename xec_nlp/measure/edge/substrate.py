"""The glass line of a side-view edge: consensus on length-weighted points.

Room: *measurement* (substrate line).  Given edge points in any length unit,
find the line of the flat glass; :mod:`xec_nlp.measure.edge.levelled` uses it to
level the edge.  Nothing here knows about spheres beyond "the object departs
from the glass", and nothing solves the model or reads an image.

1. *Length weights.*  The points are thinned on a grid of cell ``c =
   extent / 400``: a cell stands for the edge inside it, and each cell's
   representative gets the spacing to its two nearest neighbours as its
   length (clipped to ``[c, 5 % extent]``).  A point then weighs the length
   of edge it samples, not 1: a densely sampled sphere does not outvote a
   sparsely sampled glass.
2. *Substrate line by consensus.*  Candidate lines through pairs of points,
   within ``max_tilt_deg`` of the x axis, scored by the edge *length* within a
   band ``tau`` of them.  A candidate counts only if its inliers reach an
   outer end of the edge (the glass is where the edge ends, the sphere is
   where it departs from the line): a line tangent to the top of the sphere
   has edge beyond its inliers on both sides.  The best line is refined by
   weighted least squares with ``tau = max(4 sigma, 2 c)`` (``sigma`` from
   the median absolute deviation of its inliers), and refused if its inliers
   are curved (an apex seen from the side is locally flat too, but its
   sagitta over the inlier run is of order ``tau``, where glass has none).
   Of the lines accepted, the highest parallel one is the glass (a slab's
   lower edge or a glass band with a reflection in it lies below).
"""

from __future__ import annotations

import math

import numpy as np

GRID_CELLS = 400
END_TOLERANCE = 0.03
TAIL_FRACTION = 0.25
MIN_GLASS = 0.04          # shortest glass run, as a fraction of the edge's extent


def kdtree(points):
    try:
        from scipy.spatial import cKDTree
    except ImportError as err:  # pragma: no cover - scipy comes with the [image] extra
        raise ImportError("fitting measured edges needs scipy: pip install 'xec_nlp[image]'") from err
    return cKDTree(points)


def _thin(points, cell):
    """Grid representatives (cell means), their counts and each point's cell."""
    keys = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
    _, inverse, counts = np.unique(keys[:, 0] * (2**31) + keys[:, 1], return_inverse=True,
                                   return_counts=True)
    inverse = inverse.ravel()
    reps = np.zeros((counts.size, 2))
    np.add.at(reps, inverse, points)
    return reps / counts[:, None], counts, inverse


def line_frame(tilt, offset, points):
    """Coordinates along and across the line through ``offset`` at angle ``tilt``."""
    c, s = math.cos(tilt), math.sin(tilt)
    d = points - offset
    return c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]


def _weighted_line(points, weights):
    """Weighted total-least-squares line: (tilt, point on it)."""
    mean = np.average(points, axis=0, weights=weights)
    d = points - mean
    cov = (d * weights[:, None]).T @ d
    evals, evecs = np.linalg.eigh(cov)
    direction = evecs[:, 1] if evecs[0, 1] >= 0 else -evecs[:, 1]
    return math.atan2(direction[1], direction[0]), mean


def _candidates(reps, cell, max_tilt, rng, count=4000, keep=800):
    i = rng.integers(len(reps), size=count)
    j = rng.integers(len(reps), size=count)
    d = reps[j] - reps[i]
    ok = (np.abs(d[:, 0]) > 5 * cell) & (np.abs(d[:, 1]) <= math.tan(max_tilt) * np.abs(d[:, 0]))
    i, d = i[ok][:keep], d[ok][:keep]
    return np.arctan(d[:, 1] / d[:, 0]), reps[i]


def _off_line(x_order, inlier, off_weight):
    """Edge length off each candidate line (columns of ``inlier``) beyond its
    inliers on the left and on the right, and in all."""
    inl = inlier[x_order]                     # (M, C) in x order
    w_off = off_weight[x_order, None] * ~inl
    total = w_off.sum(axis=0)
    first = np.argmax(inl, axis=0)
    last = inl.shape[0] - 1 - np.argmax(inl[::-1], axis=0)
    cum = np.vstack([np.zeros((1, inl.shape[1])), np.cumsum(w_off, axis=0)])
    cols = np.arange(inl.shape[1])
    return cum[first, cols], total - cum[last + 1, cols], total


def _end_limit(total_off, inlier_length):
    """Edge length allowed beyond a glass line's inliers at the end they reach:
    a few per cent of the edge, or a quarter of the glass seen (the ragged
    end of a slab, a crop through dirt)."""
    return np.maximum(END_TOLERANCE * total_off, TAIL_FRACTION * inlier_length)


def _end_reaching(x_order, inlier, off_weight, weights):
    """Candidates whose inliers reach an outer end of the edge (see :func:`_end_limit`)."""
    left, right, total = _off_line(x_order, inlier, off_weight)
    limit = _end_limit(total, (inlier * weights[:, None]).sum(axis=0))
    return (np.minimum(left, right) <= limit) & inlier.any(axis=0)


def _end_runs(reps, weights, tilt, offset, inl, off_weight, gap):
    """Inliers in the runs that reach an outer end of the edge (the glass),
    without the inner 10 % of each run (where a foot may rise within the band)."""
    along, _ = line_frame(tilt, offset, reps)
    idx = np.flatnonzero(inl)
    if idx.size < 3:
        return idx
    idx = idx[np.argsort(along[idx])]
    cuts = np.flatnonzero(np.diff(along[idx]) > gap) + 1
    runs = np.split(idx, cuts)
    total = float(off_weight[~inl].sum())
    limit = float(_end_limit(total, weights[inl].sum()))
    keep = []
    for run, side in ((runs[0], -1), (runs[-1], 1)):
        lo, hi = along[run[0]], along[run[-1]]
        beyond = (along < lo) if side < 0 else (along > hi)
        if off_weight[beyond & ~inl].sum() <= limit:
            inner = hi - 0.1 * (hi - lo) if side < 0 else lo + 0.1 * (hi - lo)
            keep.append(run[(along[run] <= inner) if side < 0 else (along[run] >= inner)])
        if len(runs) == 1:
            break
    if not keep:
        return idx
    # a stub at the other end (the bottom of a side without glass, a foot
    # rising within the band) is short against the glass and against the edge
    longest = max(np.ptp(along[r]) for r in keep)
    extent = np.ptp(along)
    keep = [r for r in keep if np.ptp(along[r]) >= min(0.25 * longest, MIN_GLASS * extent)]
    return np.unique(np.concatenate(keep))


def _refine(reps, weights, off_weight, tilt, offset, tau, gap, rounds=3):
    """Weighted line through the end runs of the band ``|across| < tau``:
    ``(tilt, offset, inliers, sigma, end runs fitted)``."""
    sigma = float("inf")
    for _ in range(rounds):
        _, across = line_frame(tilt, offset, reps)
        inl = np.abs(across) < tau
        run = _end_runs(reps, weights, tilt, offset, inl, off_weight, gap)
        if run.size < 3:
            return tilt, offset, inl, float("inf"), run
        tilt, offset = _weighted_line(reps[run], weights[run])
        _, across = line_frame(tilt, offset, reps)
        sigma = 1.4826 * float(np.median(np.abs(across[run])))
    return tilt, offset, np.abs(across) < tau, sigma, run


def _curved(reps, tilt, offset, inl, tau, from_left, gap):
    """Whether the run of inliers from the outer end bends (an apex seen
    edge-on, where glass is flat).  The inner 20 % of the run, where a foot
    may rise within the band, is left out."""
    along, across = line_frame(tilt, offset, reps[inl])
    order = np.argsort(along if from_left else -along)
    along, across = along[order], across[order]
    breaks = np.flatnonzero(np.abs(np.diff(along)) > gap)
    end = breaks[0] + 1 if breaks.size else len(along)
    along, across = along[:end], across[:end]
    span = abs(along[-1] - along[0])
    core = np.abs(along - along[0]) <= 0.8 * span
    if core.sum() < 6 or span <= 0:
        return False
    u = 2.0 * (along[core] - along[core].mean()) / max(np.ptp(along[core]), 1e-300)
    return abs(np.polyfit(u, across[core], 2)[0]) > 0.5 * tau


#: candidate lines refined at most (those skipped as a line already seen do not count: a
#: glass whose top's dark layer ends on a wavy line under the sphere too had that line's
#: variants fill the first 400 places, and the glass's own top was never looked at)
MAX_REFINED = 400


def find_substrate(points, *, max_tilt_deg=8.0, rng=0):
    """Glass line of an edge point set (see the module docs, steps 1-2).

    Returns
    -------
    dict with ``tilt`` [rad], ``offset`` (a point on the line), ``tau`` (band
    half-width), ``sigma`` (scatter of its inliers), ``inlier`` flags, the
    other accepted lines as ``alternatives`` (same keys, best first), and the
    thinned representatives with their weights, counts, inverse map and
    isolation flags.
    """
    base = _representatives(points)
    reps, weights, isolated, cell, extent = (base[key] for key in
                                             ("reps", "weights", "isolated", "cell", "extent"))
    tree = kdtree(reps)
    off_weight = np.where(isolated, 0.0, weights)
    if _fills_area(reps, tree):
        raise ValueError("the points do not trace an edge: around most of them they fill an area "
                         "instead of lying along a curve (give the outline, not a filled region "
                         "or noise)")
    generator = np.random.default_rng(rng)
    tilts, anchors = _candidates(reps, cell, math.radians(max_tilt_deg), generator)
    if tilts.size == 0:
        raise ValueError(_NO_LINE.format(max_tilt_deg))
    tau0 = max(0.01 * extent, 2 * cell)
    gap = max(20 * cell, 0.05 * extent)
    normal = np.column_stack([-np.sin(tilts), np.cos(tilts)])
    # (reps @ normal.T, written out: a product over two coordinates is no work for BLAS)
    across = (reps[:, :1] * normal[:, 0] + reps[:, 1:] * normal[:, 1]
              - np.sum(anchors * normal, axis=1))
    inlier = np.abs(across) < tau0
    x_order = np.argsort(reps[:, 0])
    valid = _end_reaching(x_order, inlier, off_weight, weights)
    score = np.where(valid, (inlier * weights[:, None]).sum(axis=0), -1.0)
    seen = np.zeros(len(reps), dtype=bool)  # inliers of candidates already refined
    accepted, refined = [], 0
    for c in np.argsort(-score):
        if score[c] <= 0 or refined == MAX_REFINED:
            break
        first = inlier[:, c]
        if (first & seen).sum() >= 0.5 * first.sum():
            continue                           # the same line, or one that was refused
        refined += 1
        tilt, offset, inl, sigma, _ = _refine(reps, weights, off_weight, float(tilts[c]),
                                              anchors[c], tau0, gap)
        if not np.isfinite(sigma):
            seen |= first
            continue
        tau = max(4.0 * sigma, 2.0 * cell)
        tilt, offset, inl, sigma, run = _refine(reps, weights, off_weight, tilt, offset, tau, gap)
        seen |= first | (np.abs(line_frame(tilt, offset, reps)[1]) < tau0)
        if not np.isfinite(sigma) or abs(tilt) > math.radians(max_tilt_deg) or inl.sum() < 3:
            continue
        along = np.sort(line_frame(tilt, offset, reps[run])[0])
        pieces = np.split(along, np.flatnonzero(np.diff(along) > gap) + 1)
        if max(np.ptp(p) for p in pieces) < max(6.0 * tau, MIN_GLASS * extent):
            continue                           # curves crossing the band, not glass
        if any(abs(tilt - a["tilt"]) < 1e-3 and abs(line_frame(a["tilt"], a["offset"], offset[None])[1][0])
               < a["tau"] for a in accepted):
            continue
        left, right, total = (float(v[0]) for v in _off_line(x_order, inl[:, None], off_weight))
        limit = float(_end_limit(total, weights[inl].sum()))
        if min(left, right) > limit:
            continue
        # glass on both ends of the edge cannot be an apex; one end must be flat
        if max(left, right) > limit and _curved(reps, tilt, offset, inl, tau, left <= right, gap):
            continue
        accepted.append({"tilt": tilt, "offset": offset, "tau": tau, "sigma": sigma, "inlier": inl,
                         "score": float(score[c])})
        if len(accepted) == 6:
            break
    if not accepted:
        raise ValueError(_NO_LINE.format(max_tilt_deg))
    return {**accepted[0], "alternatives": accepted[1:], **base}


def _representatives(points):
    """Step 1: grid representatives of ``points`` with their length weights, counts,
    inverse map and isolation flags, the cell and the extent."""
    extent = float(max(np.ptp(points[:, 0]), np.ptp(points[:, 1])))
    cell = extent / GRID_CELLS
    reps, counts, inverse = _thin(points, cell)
    if len(reps) < 8:
        raise ValueError("the edge points cover too little length to find a substrate line")
    dist, _ = kdtree(reps).query(reps, k=3)
    weights = np.clip(dist[:, 1:].mean(axis=1), cell, 0.05 * extent)
    isolated = dist[:, 2] > 8.0 * float(np.median(dist[:, 2]))
    return {"reps": reps, "weights": weights, "counts": counts, "inverse": inverse,
            "isolated": isolated, "cell": cell, "extent": extent}


def given_substrate(points, tilt, offset, sigma):
    """The substrate of :func:`find_substrate`'s output for a glass line found
    elsewhere (a field of view's line, fitted to the glass of the whole frame):
    ``tilt`` [rad] and ``offset`` (a point on it) in the frame of ``points``,
    ``sigma`` the scatter of the glass's points about it (``per_point``: kept as the
    edge's noise, not measured again)."""
    base = _representatives(points)
    tau = max(4.0 * float(sigma), 2.0 * base["cell"])
    offset = np.asarray(offset, dtype=float)
    inlier = np.abs(line_frame(tilt, offset, base["reps"])[1]) < tau
    return {"tilt": float(tilt), "offset": offset, "tau": tau, "sigma": float(sigma),
            "inlier": inlier, "score": float(base["weights"][inlier].sum()), "alternatives": [],
            "per_point": True, **base}


def highest_line(sub):
    """The highest accepted line that is parallel to the best one and has the
    sphere above it too: a slab seen with its lower edge, or a glass band with
    the sphere's reflection under it, has flat lines below the glass top.  Higher means
    beyond the band of the line below and three bands of its own (a clean top 11 px
    over the wavy lower end of its dark layer, whose band was 7.5 px, had been passed
    over for lying within three of that band)."""
    best = sub
    for alt in sub["alternatives"]:
        if abs(alt["tilt"] - sub["tilt"]) > math.radians(2.0) or alt["score"] < 0.3 * sub["score"]:
            continue
        height = line_frame(best["tilt"], best["offset"], alt["offset"][None])[1][0]
        if height > max(best["tau"], 3.0 * alt["tau"]):
            best = {**alt, "alternatives": []}
    return {**sub, **{key: best[key] for key in ("tilt", "offset", "tau", "sigma", "inlier", "score")}}


_NO_LINE = ("no flat substrate found: no straight edge within {:g} degrees of the x axis "
            "reaches an outer end of the edge points; give edge points of the glass on at least "
            "one side of the sphere (x must run along the glass)")


def _fills_area(reps, tree, k=24):
    """Whether the points are a 2-D cloud rather than a curve: the median
    ratio of the small to the large spread of each point's ``k`` nearest
    neighbours.  ``k`` must reach well beyond the noise band of a densely sampled
    edge: with 8 neighbours, 40,000 points of a sphere with a 0.005 R0 scatter
    filled two grid cells across and read as an area."""
    if len(reps) <= k:
        return False
    _, nb = tree.query(reps, k=k + 1)
    d = reps[nb] - reps[nb].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", d, d)
    ev = np.linalg.eigvalsh(cov)
    return float(np.median(ev[:, 0] / np.maximum(ev[:, 1], 1e-300))) > 0.25


def circle_fit(x, z):
    """Algebraic (Kasa) circle through ``(x, z)``: centre and radius, in the points' unit.

    The points are centred and scaled to unit size first, so that the columns of the
    least-squares problem are of one magnitude in any length unit (in metres, or
    scaled by 1e20, the raw columns ``x``, ``z`` and ``1`` differed by 20 orders and
    the fit lost every digit)."""
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    x0, z0 = float(np.mean(x)), float(np.mean(z))
    scale = float(max(np.ptp(x), np.ptp(z))) or 1.0
    u, v = (x - x0) / scale, (z - z0) / scale
    A = np.column_stack([u, v, np.ones_like(u)])
    sol, *_ = np.linalg.lstsq(A, u**2 + v**2, rcond=None)
    cu, cv = sol[0] / 2, sol[1] / 2
    radius = math.sqrt(max(sol[2] + cu**2 + cv**2, 0.0))
    return x0 + scale * cu, z0 + scale * cv, scale * radius
