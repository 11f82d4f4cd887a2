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
1-2. *Length weights and the glass line*: see :mod:`xec_nlp.measure.edge.substrate`.
3. *Orientation.*  The sphere is the side of the line with the edge length:
   if that is below, the input had ``z`` pointing down (image rows) and is
   flipped (``z_down=True`` or ``False`` forces it).
4. *Strays.*  Points below the glass (a reflection, dirt) and points that are
   isolated (far from every other point and not on the glass) are dropped; the
   fit later drops what lies far from the model as well.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .substrate import circle_fit, find_substrate, given_substrate, highest_line, kdtree, line_frame

MIN_POINTS = 30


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
    top_noise : float
        Scatter of the cap's upper half about its circle (input unit): the noise of
        the edge where it is clean, whatever the glass looks like.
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
    top_noise: float = math.nan

    @property
    def clean_noise(self) -> float:
        """The edge's noise where it is clean: the smaller of the glass's scatter about its
        line and the cap top's about its circle (a ragged glass band does not count)."""
        return float(np.nanmin([self.noise, self.top_noise]))

    def to_input_frame(self, points: np.ndarray) -> np.ndarray:
        """Map levelled ``(x, z)`` back to the input's frame (for overlays)."""
        c, s = math.cos(self.tilt), math.sin(self.tilt)
        x, z = points[:, 0], points[:, 1]
        out = np.column_stack([c * x - s * z, s * x + c * z]) + self.offset
        if self.z_down:
            out[:, 1] = -out[:, 1]
        return out


#: edge coordinates (any length unit) must span more than the first and stay under the second
COORDINATE_RANGE = (1e-100, 1e100)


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
    size = float(max(np.max(np.abs(x)), np.max(np.abs(z))))
    span = float(max(np.ptp(x), np.ptp(z)))
    if not (COORDINATE_RANGE[0] < span and size < COORDINATE_RANGE[1]):
        raise ValueError(f"edge points of up to {size:.3g} spanning {span:.3g}: give them in a "
                         f"length unit in which they lie within {COORDINATE_RANGE[0]:g}..."
                         f"{COORDINATE_RANGE[1]:g} (squares and products of such numbers "
                         "over- or underflow)")
    return np.column_stack([x, z])


def connected_components(reps, radius):
    """Connected components of points closer than ``radius``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components as components
    pairs = kdtree(reps).query_pairs(radius, output_type="ndarray")
    m = len(reps)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    return components(graph, directed=False)[1]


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
    given = _validate(x, z)
    near = far_strays(given) == 0
    raw = given[near]
    if len(raw) < MIN_POINTS:
        raise ValueError(f"too few points ({len(raw)}) after dropping far strays: a profile needs "
                         f"at least {MIN_POINTS} edge points")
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
    sub = highest_line(sub)
    above, below = _edge_beside(sub)
    if above <= 0:
        raise ValueError("no sphere above the substrate line: "
                         + ("z points up here? pass z_down=False or None" if z_down else
                            "z points down (image rows?): pass z_down=True or None"))
    edge = _assemble(raw, pts, sub, bool(z_down))
    strays = len(given) - len(raw)
    if strays:
        edge.n_input, edge.n_rejected = len(given), edge.n_rejected + strays
        edge.warnings.append(f"{strays} point(s) far from the edge dropped as strays")
    return edge


def level_on_line(x, z, tilt, offset, sigma) -> LevelledEdge:
    """Level edge points (z up) on a glass line found elsewhere: ``tilt`` [rad] and
    ``offset`` (a point on the line) in the frame of the points, ``sigma`` the glass's
    scatter about it (a field of view's line, :mod:`~xec_nlp.measure.read.field`).  The
    rest is :func:`level_edge`'s: strays, the sphere above the line, its cap."""
    given = _validate(x, z)
    raw = given[far_strays(given) == 0]
    if len(raw) < MIN_POINTS:
        raise ValueError(f"too few points ({len(raw)}) after dropping far strays")
    edge = _assemble(raw, raw.copy(), given_substrate(raw, tilt, offset, sigma), False)
    edge.n_input, edge.n_rejected = len(given), edge.n_rejected + len(given) - len(raw)
    return edge


def far_strays(points, reach=2.0, quantile=0.01) -> np.ndarray:
    """1 for the points far outside the bulk of the edge, 0 for the others.

    The bulk is the box between the 1 % and 99 % quantiles of x and of z; a point
    more than ``reach`` times the box's size beyond it (a mark on the image, a
    stray click 1 mm away) would set the scale of everything that follows (the
    grid of :mod:`~xec_nlp.measure.edge.substrate` is a 400th of the extent) and is
    dropped first.  Sparse glass lies inside: it is part of the box's span."""
    lo, hi = np.quantile(points, quantile, axis=0), np.quantile(points, 1 - quantile, axis=0)
    span = np.maximum(hi - lo, 1e-300)
    size = float(span.max())
    outside = np.any((points < lo - reach * size) | (points > hi + reach * size), axis=1)
    return outside.astype(int)


def _edge_beside(sub):
    """Edge length above and below the line, off it by more than its band."""
    _, across = line_frame(sub["tilt"], sub["offset"], sub["reps"])
    body = ~sub["inlier"] & ~sub["isolated"]
    w = sub["weights"]
    return float(w[body & (across > sub["tau"])].sum()), float(w[body & (across < -sub["tau"])].sum())


def _assemble(raw, pts, sub, z_down) -> LevelledEdge:
    reps, weights, counts, inverse = sub["reps"], sub["weights"], sub["counts"], sub["inverse"]
    tilt, offset, tau, cell = sub["tilt"], sub["offset"], sub["tau"], sub["cell"]
    along_r, across_r = line_frame(tilt, offset, reps)
    glass = sub["inlier"]
    obj = ~glass & (across_r > -tau) & ~sub["isolated"]
    # the sphere: the connected body above the glass (strays that are not
    # isolated from each other are still far from it)
    idx = np.flatnonzero(obj)
    if idx.size < 10:
        raise ValueError("no sphere: fewer than 10 edge points lie above the substrate line")
    spacing = float(np.median(weights[idx]))
    labels = connected_components(reps[idx], 6.0 * max(spacing, cell))
    sizes = np.bincount(labels, weights=weights[idx])
    big = sizes >= 0.1 * sizes.max()
    obj[idx[~big[labels]]] = False
    keep_rep = glass | obj
    warnings = []
    lev = np.column_stack(line_frame(tilt, offset, pts))
    keep = keep_rep[inverse]
    body = obj & (across_r > 3 * tau)
    zs, xs = across_r[body], along_r[body]
    top = zs > 0.5 * zs.max()
    if top.sum() < 5:
        raise ValueError("the cap is not resolved: fewer than 5 edge points in its upper half")
    cx, cz, radius = circle_fit(xs[top], zs[top])
    # the scatter of the points themselves (not of the grid cells' means, which are
    # averages of a few points where the edge is sampled densely: 0.58x the noise at 0.15 px)
    top_raw = np.zeros(len(reps), dtype=bool)
    top_raw[np.flatnonzero(body)[top]] = True
    top_raw = top_raw[inverse]
    off = np.hypot(lev[top_raw, 0] - cx, lev[top_raw, 1] - cz) - radius
    top_noise = 1.4826 * float(np.median(np.abs(off - np.median(off))))
    noise = float(sub["sigma"])
    plain = (glass & (np.abs(along_r - cx) > 1.2 * radius))[inverse]
    if plain.sum() >= 20 and sub.get("per_point") is None:      # the glass far from the sphere
        noise = 1.4826 * float(np.median(np.abs(lev[plain, 1] - np.median(lev[plain, 1]))))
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
                        R0_guess=float(R0_guess), noise=noise, tilt=float(tilt),
                        offset=np.asarray(offset, dtype=float), z_down=z_down, sides=sides,
                        glass_sides=glass_sides, n_input=len(raw), n_rejected=int((~keep).sum()),
                        warnings=warnings, top_noise=top_noise)


def near_contacts(edge: LevelledEdge, radius: float) -> np.ndarray:
    """True for the points of ``edge`` within ``radius`` (input unit) of a
    contact point (the lowest sphere point on each side of the axis).

    In a blurred image the threshold contour fills the air wedge between sphere
    and glass, which a fit reads as a foot (on spheres of 27-40 px radius w was
    biased up by 3-10 of its sigmas, README); the image fit leaves that corner
    out (:func:`subset` of the other points), which costs some precision and
    removes most of the bias.
    ``radius <= 0``: no point.
    """
    p, sub = edge.points, edge.on_substrate
    near = np.zeros(len(p), dtype=bool)
    if radius <= 0:
        return near
    for side in (-1.0, 1.0):
        body = ~sub & (np.sign(p[:, 0] - edge.axis) == side)
        if body.any():
            contact = p[np.argmin(np.where(body, p[:, 1], np.inf))]
            near |= np.hypot(p[:, 0] - contact[0], p[:, 1]) <= radius
    return near


def subset(edge: LevelledEdge, keep: np.ndarray) -> LevelledEdge:
    """``edge`` with only the points where ``keep`` is True."""
    return dataclasses.replace(edge, points=edge.points[keep], weights=edge.weights[keep],
                               on_substrate=edge.on_substrate[keep])


#: the most points a fit takes (:func:`thinned`): every evaluation projects each point on
#: the model curve, so the time grows with the points; averaged in cells of about a
#: thousandth of the edge, a sphere keeps its shape to far below a pixel
MAX_FIT_POINTS = 4000


def thinned(edge: LevelledEdge, max_points: int = MAX_FIT_POINTS) -> LevelledEdge:
    """``edge`` with its points averaged in square cells when it has more than
    ``max_points`` (1e6 points of one edge took 15 minutes and 5 GB to fit): each cell's
    point is the mean of its points, standing for the sum of their edge lengths (glass
    and sphere points binned apart).  The cell starts at a thousandth of the edge's extent
    and doubles until the points are few enough."""
    p = edge.points
    if len(p) <= max_points:
        return edge
    extent = float(np.ptp(p, axis=0).max())
    cell = extent / 1000.0
    while True:
        keys = np.floor((p - p.min(axis=0)) / cell).astype(np.int64)
        # glass and sphere points apart: a cell across the contact corner would fill it
        _, inverse, counts = np.unique((keys[:, 0] * (2**31) + keys[:, 1]) * 2 + edge.on_substrate,
                                       return_inverse=True, return_counts=True)
        if counts.size <= max_points:
            break
        cell *= 2.0
    inverse = inverse.ravel()
    points = np.zeros((counts.size, 2))
    np.add.at(points, inverse, p)
    glass = np.zeros(counts.size, dtype=bool)
    glass[inverse] = edge.on_substrate
    weights = np.zeros(counts.size)
    np.add.at(weights, inverse, edge.weights)
    return dataclasses.replace(edge, points=points / counts[:, None], weights=weights,
                               on_substrate=glass)
