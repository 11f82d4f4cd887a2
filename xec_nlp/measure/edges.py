"""From raw side-view edge points to a levelled edge: substrate line, orientation, strays.

Room: *measurement* (edge ingestion).  Input: edge points ``(x, z)`` in any
length unit, sampled however an edge detector or a hand tracer gave them
(dense on the sphere, sparse on the glass, one side of the sphere or both,
glass on one side or both, z up or image rows pointing down, stray points).
Output: a :class:`LevelledEdge` in the substrate's frame (``z = 0`` on the
glass, sphere above), every point carrying the edge length it stands for.
Nothing here solves the model or reads an image.

Method
------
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
3. *Orientation.*  The sphere is the side of the line with the edge length:
   if that is below, the input had ``z`` pointing down (image rows) and is
   flipped (``z_down=True`` or ``False`` forces it).
4. *Strays.*  Points below the glass (a reflection, dirt) and points that are
   isolated (far from every other point and not on the glass) are dropped; the
   fit later drops what lies far from the model as well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

GRID_CELLS = 400
END_TOLERANCE = 0.03
TAIL_FRACTION = 0.25
MIN_GLASS = 0.04          # shortest glass run, as a fraction of the edge's extent
MIN_POINTS = 30


def _kdtree(points):
    try:
        from scipy.spatial import cKDTree
    except ImportError as err:  # pragma: no cover - scipy comes with the [image] extra
        raise ImportError("fitting measured edges needs scipy: pip install 'xec_nlp[image]'") from err
    return cKDTree(points)


@dataclass
class LevelledEdge:
    """Edge points in the substrate's frame (input length unit).

    Attributes
    ----------
    points : numpy.ndarray
        ``(N, 2)`` kept points: ``x`` along the glass, ``z`` up from it.
    weights : numpy.ndarray
        ``(N,)`` edge length each point stands for (input unit).
    on_substrate : numpy.ndarray
        ``(N,)`` True for points on the glass line.
    axis : float
        First estimate of the symmetry axis (x of the cap's circle centre).
    apex : float
        Height of the cap's top above the glass (circle fit).
    cap_radius : float
        Radius of the circle fitted to the upper half of the sphere.
    R0_guess : float
        Radius of the sphere of the cap's volume (a start for the fit).
    noise : float
        Scatter of the glass points about their line (input unit).
    tilt : float
        Angle of the glass line in the input frame [rad].
    offset : numpy.ndarray
        A point of the glass line in the input frame (origin of the levelled frame).
    z_down : bool
        Whether the input's z pointed down (and was flipped).
    sides, glass_sides : tuple of str
        Which sides of the sphere (``"left"``, ``"right"``) the edge shows,
        and on which sides glass is seen.
    n_input, n_rejected : int
        Points given, and points dropped as strays or as lying below the glass.
    warnings : list of str
        Reasons to doubt the result (empty when all is well).
    """

    points: np.ndarray
    weights: np.ndarray
    on_substrate: np.ndarray
    axis: float
    apex: float
    cap_radius: float
    R0_guess: float
    noise: float
    tilt: float
    offset: np.ndarray
    z_down: bool
    sides: tuple
    glass_sides: tuple
    n_input: int
    n_rejected: int
    warnings: list = field(default_factory=list)

    def to_input_frame(self, points: np.ndarray) -> np.ndarray:
        """Map levelled ``(x, z)`` back to the input's frame (for overlays)."""
        c, s = math.cos(self.tilt), math.sin(self.tilt)
        x, z = points[:, 0], points[:, 1]
        out = np.column_stack([c * x - s * z, s * x + c * z]) + self.offset
        if self.z_down:
            out[:, 1] = -out[:, 1]
        return out


def _validate(x, z):
    x = np.asarray(x, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    if x.shape != z.shape:
        raise ValueError(f"x and z must have the same length, got {x.size} and {z.size}")
    if x.size < MIN_POINTS:
        raise ValueError(f"too few points ({x.size}): a profile needs at least {MIN_POINTS} edge points")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        raise ValueError("the profile contains NaN or infinite coordinates")
    if np.ptp(x) <= 0:
        raise ValueError("all x are equal: the edge points span no width")
    return np.column_stack([x, z])


def _thin(points, cell):
    """Grid representatives (cell means), their counts and each point's cell."""
    keys = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
    _, inverse, counts = np.unique(keys[:, 0] * (2**31) + keys[:, 1], return_inverse=True,
                                   return_counts=True)
    inverse = inverse.ravel()
    reps = np.zeros((counts.size, 2))
    np.add.at(reps, inverse, points)
    return reps / counts[:, None], counts, inverse


def _line_frame(tilt, offset, points):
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
    along, _ = _line_frame(tilt, offset, reps)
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
    # a stub at the other end (the bottom of a side without glass) is not glass
    longest = max(np.ptp(along[r]) for r in keep)
    keep = [r for r in keep if np.ptp(along[r]) >= 0.25 * longest]
    return np.unique(np.concatenate(keep))


def _refine(reps, weights, off_weight, tilt, offset, tau, gap, rounds=3):
    """Weighted line through the end runs of the band ``|across| < tau``."""
    sigma = float("inf")
    for _ in range(rounds):
        _, across = _line_frame(tilt, offset, reps)
        inl = np.abs(across) < tau
        run = _end_runs(reps, weights, tilt, offset, inl, off_weight, gap)
        if run.size < 3:
            return tilt, offset, inl, float("inf")
        tilt, offset = _weighted_line(reps[run], weights[run])
        _, across = _line_frame(tilt, offset, reps)
        sigma = 1.4826 * float(np.median(np.abs(across[run])))
    return tilt, offset, np.abs(across) < tau, sigma


def _curved(reps, tilt, offset, inl, tau, from_left, gap):
    """Whether the run of inliers from the outer end bends (an apex seen
    edge-on, where glass is flat).  The inner 20 % of the run, where a foot
    may rise within the band, is left out."""
    along, across = _line_frame(tilt, offset, reps[inl])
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
    extent = float(max(np.ptp(points[:, 0]), np.ptp(points[:, 1])))
    cell = extent / GRID_CELLS
    reps, counts, inverse = _thin(points, cell)
    if len(reps) < 8:
        raise ValueError("the edge points cover too little length to find a substrate line")
    tree = _kdtree(reps)
    dist, _ = tree.query(reps, k=3)
    spacing = dist[:, 1:].mean(axis=1)
    weights = np.clip(spacing, cell, 0.05 * extent)
    isolated = dist[:, 2] > 8.0 * float(np.median(dist[:, 2]))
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
    across = reps @ normal.T - np.sum(anchors * normal, axis=1)
    inlier = np.abs(across) < tau0
    x_order = np.argsort(reps[:, 0])
    valid = _end_reaching(x_order, inlier, off_weight, weights)
    score = np.where(valid, (inlier * weights[:, None]).sum(axis=0), -1.0)
    seen = np.zeros(len(reps), dtype=bool)  # inliers of candidates already refined
    accepted = []
    for c in np.argsort(-score)[:400]:
        if score[c] <= 0:
            break
        first = inlier[:, c]
        if (first & seen).sum() >= 0.5 * first.sum():
            continue                           # the same line, or one that was refused
        tilt, offset, inl, sigma = _refine(reps, weights, off_weight, float(tilts[c]), anchors[c],
                                           tau0, gap)
        if not np.isfinite(sigma):
            seen |= first
            continue
        tau = max(4.0 * sigma, 2.0 * cell)
        tilt, offset, inl, sigma = _refine(reps, weights, off_weight, tilt, offset, tau, gap)
        seen |= first | (np.abs(_line_frame(tilt, offset, reps)[1]) < tau0)
        if not np.isfinite(sigma) or abs(tilt) > math.radians(max_tilt_deg) or inl.sum() < 3:
            continue
        along = np.sort(_line_frame(tilt, offset, reps[_end_runs(reps, weights, tilt, offset, inl,
                                                                 off_weight, gap)])[0])
        pieces = np.split(along, np.flatnonzero(np.diff(along) > gap) + 1)
        if max(np.ptp(p) for p in pieces) < max(6.0 * tau, MIN_GLASS * extent):
            continue                           # curves crossing the band, not glass
        if any(abs(tilt - a["tilt"]) < 1e-3 and abs(_line_frame(a["tilt"], a["offset"], offset[None])[1][0])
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
    return {**accepted[0], "alternatives": accepted[1:], "reps": reps, "weights": weights,
            "counts": counts, "inverse": inverse, "isolated": isolated, "cell": cell,
            "extent": extent}


def _highest(sub):
    """The highest accepted line that is parallel to the best one and has the
    sphere above it too: a slab seen with its lower edge, or a glass band with
    the sphere's reflection under it, has flat lines below the glass top."""
    best = sub
    for alt in sub["alternatives"]:
        if abs(alt["tilt"] - sub["tilt"]) > math.radians(2.0) or alt["score"] < 0.3 * sub["score"]:
            continue
        height = _line_frame(best["tilt"], best["offset"], alt["offset"][None])[1][0]
        if height > 3.0 * best["tau"]:
            best = {**alt, "alternatives": []}
    return {**sub, **{key: best[key] for key in ("tilt", "offset", "tau", "sigma", "inlier", "score")}}


_NO_LINE = ("no flat substrate found: no straight edge within {:g} degrees of the x axis "
            "reaches an outer end of the edge points; give edge points of the glass on at least "
            "one side of the sphere (x must run along the glass)")


def _fills_area(reps, tree, k=8):
    """Whether the points are a 2-D cloud rather than a curve: the median
    ratio of the small to the large spread of each point's neighbours."""
    if len(reps) <= k:
        return False
    _, nb = tree.query(reps, k=k + 1)
    d = reps[nb] - reps[nb].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", d, d)
    ev = np.linalg.eigvalsh(cov)
    return float(np.median(ev[:, 0] / np.maximum(ev[:, 1], 1e-300))) > 0.25


def _circle_fit(x, z):
    A = np.column_stack([x, z, np.ones_like(x)])
    sol, *_ = np.linalg.lstsq(A, x**2 + z**2, rcond=None)
    cx, cz = sol[0] / 2, sol[1] / 2
    return cx, cz, math.sqrt(max(sol[2] + cx**2 + cz**2, 0.0))


def _components(reps, radius):
    """Connected components of points closer than ``radius``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    pairs = _kdtree(reps).query_pairs(radius, output_type="ndarray")
    m = len(reps)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    return connected_components(graph, directed=False)[1]


def level_edge(x, z, *, z_down: bool | None = None, max_tilt_deg: float = 8.0, rng=0) -> LevelledEdge:
    """Level raw edge points (any length unit): see the module docs.

    Parameters
    ----------
    x, z : array_like
        Edge points; ``x`` along the glass (to within ``max_tilt_deg``).
    z_down : bool, optional
        ``True`` if ``z`` points down (image rows), ``False`` if up; ``None``
        detects it from the side of the glass line the sphere lies on.
    max_tilt_deg : float
        Largest tilt of the glass against the x axis [deg].

    Raises
    ------
    ValueError
        When the points cannot be fitted, saying what is missing.
    """
    raw = _validate(x, z)
    pts = raw.copy()
    if z_down:
        pts[:, 1] = -pts[:, 1]
    sub = find_substrate(pts, max_tilt_deg=max_tilt_deg, rng=rng)
    if z_down is None:
        above, below = _edge_beside(sub)
        if max(above, below) <= 0:
            raise ValueError("no sphere: no edge departs from the substrate line by more than its noise")
        if below > above:
            return level_edge(x, z, z_down=True, max_tilt_deg=max_tilt_deg, rng=rng)
    sub = _highest(sub)
    above, below = _edge_beside(sub)
    if above <= 0:
        raise ValueError("no sphere above the substrate line: "
                         + ("z points up here? pass z_down=False or None" if z_down else
                            "z points down (image rows?): pass z_down=True or None"))
    return _assemble(raw, pts, sub, bool(z_down))


def _edge_beside(sub):
    """Edge length above and below the line, off it by more than its band."""
    _, across = _line_frame(sub["tilt"], sub["offset"], sub["reps"])
    body = ~sub["inlier"] & ~sub["isolated"]
    w = sub["weights"]
    return float(w[body & (across > sub["tau"])].sum()), float(w[body & (across < -sub["tau"])].sum())


def _assemble(raw, pts, sub, z_down) -> LevelledEdge:
    reps, weights, counts, inverse = sub["reps"], sub["weights"], sub["counts"], sub["inverse"]
    tilt, offset, tau, cell = sub["tilt"], sub["offset"], sub["tau"], sub["cell"]
    along_r, across_r = _line_frame(tilt, offset, reps)
    glass = sub["inlier"]
    obj = ~glass & (across_r > -tau) & ~sub["isolated"]
    # the sphere: the connected body above the glass (strays that are not
    # isolated from each other are still far from it)
    idx = np.flatnonzero(obj)
    if idx.size < 10:
        raise ValueError("no sphere: fewer than 10 edge points lie above the substrate line")
    spacing = float(np.median(weights[idx]))
    labels = _components(reps[idx], 6.0 * max(spacing, cell))
    sizes = np.bincount(labels, weights=weights[idx])
    big = sizes >= 0.1 * sizes.max()
    obj[idx[~big[labels]]] = False
    keep_rep = glass | obj
    warnings = []
    lev = np.column_stack(_line_frame(tilt, offset, pts))
    keep = keep_rep[inverse]
    body = obj & (across_r > 3 * tau)
    zs, xs = across_r[body], along_r[body]
    top = zs > 0.5 * zs.max()
    if top.sum() < 5:
        raise ValueError("the cap is not resolved: fewer than 5 edge points in its upper half")
    cx, cz, radius = _circle_fit(xs[top], zs[top])
    apex = cz + radius
    if not (np.isfinite(apex) and apex > 0 and radius > 0):
        raise ValueError("the cap is not resolved: no circle fits the upper half of the sphere")
    h, R = min(apex, 2 * radius), radius
    vol = math.pi * h * h * (3 * R - h) / 3
    R0_guess = (3 * vol / (4 * math.pi)) ** (1 / 3)
    sides = tuple(name for name, m in (("left", xs < cx - 0.2 * radius), ("right", xs > cx + 0.2 * radius))
                  if weights[body][m].sum() > 0.3 * radius)
    gx = along_r[glass]
    glass_sides = tuple(name for name, m in (("left", gx < cx - 0.8 * radius), ("right", gx > cx + 0.8 * radius))
                        if weights[glass][m].sum() > 0.05 * radius)
    glass_len = float(weights[glass].sum())
    if glass_len < 0.2 * R0_guess:
        warnings.append(f"little glass: {glass_len / R0_guess:.2f} R0 of substrate edge; the glass line "
                        "and the contact line are poorly pinned")
    if not sides:
        raise ValueError("the sphere's sides are not resolved")
    w_pts = (weights / counts)[inverse]
    return LevelledEdge(points=lev[keep], weights=w_pts[keep], on_substrate=glass[inverse][keep],
                        axis=float(cx), apex=float(apex), cap_radius=float(radius),
                        R0_guess=float(R0_guess), noise=float(sub["sigma"]), tilt=float(tilt),
                        offset=np.asarray(offset, dtype=float), z_down=z_down, sides=sides,
                        glass_sides=glass_sides, n_input=len(raw), n_rejected=int((~keep).sum()),
                        warnings=warnings)
