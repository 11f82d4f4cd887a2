"""Fit of the XEC model to one sphere's edge: (k, w, R0) with honest uncertainties.

Room: *measurement* (one fit).  Input: a :class:`~xec_nlp.measure.edges.LevelledEdge`
(or raw points, levelled first) and a profile library for the start.

Model of the data: the solved profile ``(rho, z)`` [R0] scaled by ``R0``,
its axis at ``x = x_axis``, plus the glass line; the levelled points may
still be off by a small offset ``z0`` and tilt ``t`` of the glass.  The six
parameters ``theta = (log k, w, log R0, x_axis, z0, t)`` minimise the
length-weighted sum of squared signed distances of the points to that curve
by Levenberg–Marquardt; each evaluation with new ``(k, w)`` is an XEC solve
warm-started from the last, the other four need no solve.  The library only
supplies the start: any ``(k, w)`` the model accepts can come out.  Points
farther than ``6 sigma`` from the fitted curve (stray points, dirt, the end
of a needle) are dropped and the fit repeated.

Uncertainties: a heteroscedasticity- and autocorrelation-consistent (HAC) sandwich
covariance along the edge, :mod:`~xec_nlp.measure.uncertainty`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.params import real_number
from ..solve.xec_model import XECModel
from .edges import LevelledEdge, level_edge, thinned
from .library import ProfileLibrary, default_library
from .uncertainty import hac_covariance

PARAMS = ("log_k", "w", "log_R0", "axis", "z0", "tilt")
W_RANGE = (0.02, 1.998)
SUBSTRATE_REACH = 50.0   # the glass line in the model extends this far [R0]


def _extended(profile, reach=SUBSTRATE_REACH):
    """Model curve [R0]: the glass from ``rho = reach`` to the contact line, then the profile."""
    return np.vstack([[profile[0, 0] + reach, 0.0], profile])


def project(points: np.ndarray, polyline: np.ndarray):
    """Signed distance of each point ``(N, 2)`` to a polyline ``(M, 2)`` and
    the arclength of its foot point.  The sign is positive on the right of the
    direction of travel: outside (in the air) for a curve that runs along the
    glass to the contact line and up the profile to the apex.  N x M matrix
    products, no ``(N, M, 2)`` temporaries."""
    a, ab = polyline[:-1], np.diff(polyline, axis=0)
    ab2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    dot = points @ ab.T - np.sum(a * ab, axis=1)
    pa2 = np.sum(points**2, axis=1)[:, None] - 2.0 * points @ a.T + np.sum(a * a, axis=1)
    t = np.clip(dot / ab2, 0.0, 1.0)
    d2 = pa2 - 2.0 * t * dot + t * t * ab2
    j = np.argmin(d2, axis=1)
    rows = np.arange(len(points))
    tj = t[rows, j]
    foot = a[j] + tj[:, None] * ab[j]
    rel = points - foot
    cross = ab[j, 0] * rel[:, 1] - ab[j, 1] * rel[:, 0]
    dist = np.sqrt(np.maximum(d2[rows, j], 0.0))
    seg_len = np.sqrt(ab2)
    s = np.concatenate([[0.0], np.cumsum(seg_len)])[j] + tj * seg_len[j]
    return np.where(cross > 0, -dist, dist), s


def curve_distance(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Unsigned distance from each point ``(N, 2)`` to the polyline ``(M, 2)``."""
    return np.abs(project(points, polyline)[0])


def _frame(points, theta):
    """Levelled points -> model frame [input units]: shifted to the axis and
    the glass, and turned by the residual tilt."""
    _, _, _, axis, z0, tilt = theta
    c, s = math.cos(tilt), math.sin(tilt)
    x, z = points[:, 0] - axis, points[:, 1] - z0
    return np.column_stack([c * x + s * z, -s * x + c * z])


def _residuals(points, sq_weights, theta, profile):
    """Weighted signed distances [input units] and the foot arclengths."""
    R0 = math.exp(theta[2])
    p = _frame(points, theta)
    folded = np.column_stack([np.abs(p[:, 0]), p[:, 1]]) / R0
    d, s = project(folded, _extended(profile))
    return sq_weights * d * R0, s, np.sign(p[:, 0])


@dataclass
class ProfileFit:
    """Result of :func:`fit_profile`.

    ``k`` and ``w`` are dimensionless, ``R0`` (undeformed radius), ``axis``
    and ``z0`` are in the input's length unit; each ``*_std`` is one standard
    deviation (HAC, see module docs).  ``physical`` holds ``K_Pa``, ``W_N_per_m``
    and their std when ``gamma`` was given; ``edge_map`` the image's
    :class:`~xec_nlp.measure.image.EdgeMap` when the fit came from an image.
    """

    k: float
    w: float
    R0: float
    k_std: float
    w_std: float
    R0_std: float
    cov: np.ndarray                 # of (log k, w, log R0, axis, z0, tilt)
    residual_rms: float             # length-weighted rms distance [input unit]
    noise: float                    # scatter of the glass points [input unit]
    n_points: int
    n_dropped: int                  # points dropped as farther than 6 sigma from the model
    library_k: float
    library_w: float
    success: bool
    message: str
    iterations: int
    solution: object = field(repr=False)
    edge: LevelledEdge = field(repr=False)
    theta: np.ndarray = field(repr=False)
    warnings: list = field(default_factory=list)
    physical: dict | None = None
    edge_map: object = field(default=None, repr=False)   # EdgeMap, for fits of images
    #: rms distance [input unit] to the model of the edge points an image fit left
    #: out near the contacts (``fit_image(contact_mask_px=)``; NaN if none)
    left_out_rms: float = math.nan

    @property
    def model_profile(self) -> np.ndarray:
        """The fitted profile [R0], contact line to apex."""
        return self.solution.profile

    def model_curve(self) -> np.ndarray:
        """The fitted sphere and glass in the levelled frame of ``edge`` (both
        sides, input units), for overlays."""
        R0 = math.exp(self.theta[2])
        prof = self.solution.profile * R0
        reach = max(np.ptp(self.edge.points[:, 0]), 1e-9)
        half = np.vstack([[prof[0, 0] + reach, 0.0], prof])
        both = np.vstack([np.column_stack([-half[:, 0], half[:, 1]]),
                          np.column_stack([half[::-1, 0], half[::-1, 1]])])
        _, _, _, axis, z0, tilt = self.theta
        c, s = math.cos(tilt), math.sin(tilt)
        x, z = both[:, 0], both[:, 1]
        return np.column_stack([c * x - s * z + axis, s * x + c * z + z0])

    def row(self) -> dict:
        """A flat dict for a CSV row."""
        out = {"k": self.k, "k_std": self.k_std, "w": self.w, "w_std": self.w_std,
               "R0": self.R0, "R0_std": self.R0_std, "residual_rms": self.residual_rms,
               "noise": self.noise, "n_points": self.n_points, "success": self.success,
               "message": self.message, "warnings": "; ".join(self.warnings)}
        if self.physical:
            out.update(self.physical)
        return out


def positive(name, value, what) -> float:
    """``value`` as a float when it is a finite real number > 0, else a ValueError naming it."""
    value = real_number(name, value)
    if not value > 0:
        raise ValueError(f"{name} = {value:g} must be > 0 ({what})")
    return value


def _start(edge, library, sq_w, max_points=400):
    """Best library node by the weighted distance of (a subset of) the points,
    each node scaled so that its apex meets the measured one."""
    pts, ww = edge.points, sq_w
    if len(pts) > max_points:
        idx = np.linspace(0, len(pts) - 1, max_points).astype(int)
        pts, ww = pts[idx], ww[idx]
    theta = np.array([0.0, 0.0, 0.0, edge.axis, 0.0, 0.0])
    local = _frame(pts, theta)
    folded = np.column_stack([np.abs(local[:, 0]), local[:, 1]])
    best, best_cost = (0, 0), np.inf
    for iw in range(len(library.ws)):
        for ik in range(len(library.ks)):
            if not library.success[iw, ik]:
                continue
            prof = library.profiles[iw, ik]
            step = max(len(prof) // 60, 1)
            prof = np.vstack([prof[::step], prof[-1:]])
            R0 = edge.apex / max(prof[-1, 1], 1e-9)
            d = np.minimum(curve_distance(folded / R0, _extended(prof)), 0.05) * R0
            cost = float(np.sum((ww * d) ** 2))          # truncated: strays do not vote
            if cost < best_cost:
                best, best_cost = (iw, ik), cost
    iw, ik = best
    R0 = edge.apex / library.profiles[iw, ik][-1, 1]
    return float(library.ks[ik]), float(library.ws[iw]), R0


class _Objective:
    """Residuals of theta, each (k, w) solved once and warm-started from the nearest."""

    def __init__(self, model, b_over_k, points, sq_w):
        self.model, self.b_over_k = model, b_over_k
        self.points, self.sq_w = points, sq_w
        self.cache = {}
        self.last = None

    def solution(self, log_k, w):
        key = (round(log_k, 12), round(w, 12))
        if key not in self.cache:
            k = math.exp(log_k)
            sol = self.model.solve(k, w, b=self.b_over_k * k, warm_start=self.last,
                                   raise_on_failure=False)
            if len(self.cache) > 64:
                self.cache.clear()
            self.cache[key] = sol
            if sol.success:
                self.last = sol
        return self.cache[key]

    def __call__(self, theta):
        sol = self.solution(theta[0], theta[1])
        r, s, side = _residuals(self.points, self.sq_w, theta, sol.profile)
        return r, sol, s, side


MAX_STEP = np.array([1.0, 0.2])   # largest LM step in log k and log R0
STEPS = np.array([1e-3, 1e-4, 1e-5, 1e-5, 1e-5, 1e-5])   # FD steps (lengths relative to R0)


def _jacobian(obj, theta, r):
    R0 = math.exp(theta[2])
    J = np.empty((r.size, 6))
    for j in range(6):
        h = STEPS[j] * (R0 if j in (3, 4) else 1.0)
        if j < 2:   # needs a solve: forward difference
            th = theta.copy()
            th[j] += h
            J[:, j] = (obj(th)[0] - r) / h
        else:       # geometry only: central difference
            tp, tm = theta.copy(), theta.copy()
            tp[j] += h
            tm[j] -= h
            J[:, j] = (obj(tp)[0] - obj(tm)[0]) / (2 * h)
    return J


def _lm(obj, theta, max_iter):
    r, sol, *_ = obj(theta)
    lam, it, J = 1e-3, 0, None
    for it in range(1, max_iter + 1):
        J = _jacobian(obj, theta, r)
        g, A = J.T @ r, J.T @ J
        improved = False
        for _ in range(10):
            delta = -np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-300), g)
            scale = np.max(np.abs(delta[[0, 2]]) / MAX_STEP)
            trial = theta + delta / max(scale, 1.0)
            trial[1] = min(max(trial[1], W_RANGE[0]), W_RANGE[1])
            r_new, sol_new, *_ = obj(trial)
            if sol_new.success and r_new @ r_new < r @ r:
                gain = (r @ r - r_new @ r_new) / max(r @ r, 1e-300)
                theta, r, sol, improved = trial, r_new, sol_new, True
                lam = max(lam / 4, 1e-9)
                break
            lam *= 6
        if not improved or gain < 1e-10:
            break
    return theta, r, sol, J, it


def fit_profile(x, z=None, library: ProfileLibrary | None = None, *, gamma=None, length_unit=1e-6,
                z_down=None, max_iter=30, model=None, edge: LevelledEdge | None = None) -> ProfileFit:
    """Fit ``(k, w, R0)`` of the XEC model to one sphere's side-view edge.

    Parameters
    ----------
    x, z : array_like
        Edge points (any unit; ``length_unit`` converts it to metres for the
        physical values): the sphere (one or both sides) and some glass,
        sampled in any way (see :mod:`xec_nlp.measure.edges`).
    library : ProfileLibrary
        Supplies the start (default: :func:`~xec_nlp.measure.library.default_library`).
    gamma : float, optional
        Surface tension [N/m]: gives ``K = k gamma / R0`` [Pa] and ``W = w gamma`` [N/m].
    length_unit : float
        Metres per input unit (default micrometres).
    z_down : bool, optional
        Force the orientation (see :func:`~xec_nlp.measure.edges.level_edge`).
    edge : LevelledEdge, optional
        An already levelled edge (then ``x, z`` are ignored).
    """
    length_unit = positive("length_unit", length_unit, "metres per input unit, e.g. 1e-6 for um")
    if gamma is not None:
        gamma = positive("gamma", gamma, "surface tension [N/m]")
    if library is not None and not isinstance(library, ProfileLibrary):
        raise TypeError(f"library must be a ProfileLibrary (xec_nlp.build_library, "
                        f"ProfileLibrary.load) or None for the default, got "
                        f"{type(library).__name__} {library!r:.40}")
    if edge is None:
        edge = level_edge(x, z, z_down=z_down)
    elif not isinstance(edge, LevelledEdge):
        raise TypeError(f"edge must be a LevelledEdge (xec_nlp.level_edge), got {type(edge).__name__}")
    edge = thinned(edge)
    library = default_library() if library is None else library
    model = model or XECModel(n=library.n)
    pts, weights = edge.points, edge.weights
    sq_w = np.sqrt(weights / weights.mean())
    k0, w0, R00 = _start(edge, library, sq_w)
    theta = np.array([math.log(k0), w0, math.log(R00), edge.axis, 0.0, 0.0])
    # points far from the start (strays, dirt) would pull the first steps away
    start_sol = model.solve(k0, w0, b=library.b_over_k * k0, raise_on_failure=False)
    d0 = np.abs(_residuals(pts, np.ones(len(pts)), theta, start_sol.profile)[0])
    keep = d0 <= max(0.03 * R00, 6.0 * edge.noise)
    total_it, last = 0, start_sol
    for _ in range(4):
        obj = _Objective(model, library.b_over_k, pts[keep], sq_w[keep])
        obj.last = last
        theta, r, sol, J, it = _lm(obj, theta, max_iter)
        total_it, last = total_it + it, sol
        d = np.abs(_residuals(pts, np.ones(len(pts)), theta, sol.profile)[0])
        sigma = 1.4826 * float(np.median(d[keep]))     # median |d| = 0.6745 sigma
        near = d <= 6.0 * max(sigma, 1e-12)
        if np.array_equal(near, keep):
            break
        keep = near
    n_drop = int((~keep).sum())
    obj = _Objective(model, library.b_over_k, pts[keep], sq_w[keep])
    obj.last = last
    r, sol, s, side = obj(theta)
    J = _jacobian(obj, theta, r)
    cov, _ = hac_covariance(J, r, side, s)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    k, w, R0 = math.exp(theta[0]), float(theta[1]), math.exp(theta[2])
    warnings = list(edge.warnings)
    notes = []
    if not library.contains(k, w):
        notes.append(f"outside the library range ({library.describe()}): the fit is not bounded "
                     f"by it, but check the start; nearest library node k={k0:g}, w={w0:g}")
    rms = float(math.sqrt(np.sum(weights[keep] * (r / sq_w[keep]) ** 2) / np.sum(weights[keep])))
    if edge.noise > 0 and rms > 3.0 * edge.noise:
        warnings.append(f"the model misses the edge: rms distance {rms:.3g} is "
                        f"{rms / edge.noise:.1f}x the glass points' scatter")
    if theta[1] >= W_RANGE[1] - 1e-6:
        warnings.append("w reached its upper bound 2 (complete wetting): the foot is not resolved")
    physical = None
    if gamma is not None:
        R0_m = R0 * length_unit
        K = k * gamma / R0_m
        var_logK = cov[0, 0] + cov[2, 2] - 2 * cov[0, 2]
        physical = {"R0_m": R0_m, "K_Pa": K, "K_Pa_std": K * math.sqrt(max(var_logK, 0.0)),
                    "W_N_per_m": w * gamma, "W_std": std[1] * gamma}
    return ProfileFit(k=k, w=w, R0=R0, k_std=k * std[0], w_std=float(std[1]), R0_std=R0 * std[2],
                      cov=cov, residual_rms=rms, noise=edge.noise, n_points=int(keep.sum()),
                      n_dropped=n_drop, library_k=k0, library_w=w0, success=bool(sol.success),
                      message="; ".join(notes) or "ok", iterations=total_it, solution=sol, edge=edge,
                      theta=theta, warnings=warnings, physical=physical)
