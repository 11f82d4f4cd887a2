"""The fit's objective: signed distances of edge points to the model curve, and its minimiser.

Room: *measurement* (one fit).  The model curve is the solved profile ``(rho, z)``
[R0] scaled by ``R0``, its axis at ``x = axis``, continued by the glass line; the
six parameters are ``theta = (log k, w, log R0, axis, z0, tilt)``
(:data:`PARAMS`).  :class:`Objective` gives the length-weighted signed distances of
the points to that curve, each ``(k, w)`` solved once and warm-started from the last;
:func:`levenberg_marquardt` minimises their squares, any subset of the parameters
free.  Nothing here knows where the points came from.
"""

from __future__ import annotations

import math

import numpy as np

PARAMS = ("log_k", "w", "log_R0", "axis", "z0", "tilt")
#: the adhesion a fit may reach: 0.02 is a contact angle of 169 degrees, 1.998 of 2.6
W_RANGE = (0.02, 1.998)
SUBSTRATE_REACH = 50.0   # the glass line in the model extends this far [R0]


def extended(profile, reach=SUBSTRATE_REACH):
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


def to_model_frame(points, theta):
    """Levelled points -> model frame [input units]: shifted to the axis and
    the glass, and turned by the residual tilt."""
    _, _, _, axis, z0, tilt = theta
    c, s = math.cos(tilt), math.sin(tilt)
    x, z = points[:, 0] - axis, points[:, 1] - z0
    return np.column_stack([c * x + s * z, -s * x + c * z])


def residuals(points, sq_weights, theta, profile):
    """Weighted signed distances [input units] and the foot arclengths."""
    R0 = math.exp(theta[2])
    p = to_model_frame(points, theta)
    folded = np.column_stack([np.abs(p[:, 0]), p[:, 1]]) / R0
    d, s = project(folded, extended(profile))
    return sq_weights * d * R0, s, np.sign(p[:, 0])


class Objective:
    """Residuals of theta, each (k, w) solved once and warm-started from the nearest."""

    def __init__(self, model, b_over_k, points, sq_w):
        self.model, self.b_over_k = model, b_over_k
        self.points, self.sq_w = points, sq_w
        self.cache = {}
        self.last = None

    def seed(self, theta, sol):
        """Take ``sol`` as the solve at ``theta``'s ``(log k, w)`` (one made already)."""
        if sol is not None and sol.success:
            self.cache[(round(theta[0], 12), round(theta[1], 12))] = sol
            self.last = sol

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
        r, s, side = residuals(self.points, self.sq_w, theta, sol.profile)
        return r, sol, s, side


MAX_STEP = np.array([1.0, 0.2])   # largest LM step in log k and log R0
#: a step smaller than this fraction of every free parameter's least-squares sigma ends
#: the minimisation (the last steps of a converged fit only chase the solves' noise)
STEP_TOL = 0.02
STEPS = np.array([1e-3, 1e-4, 1e-5, 1e-5, 1e-5, 1e-5])   # FD steps (lengths relative to R0)


def jacobian(obj, theta, r, free=None):
    """Finite-difference Jacobian of the residuals (forward in log k and w, which need a
    solve each; central in the four geometric parameters); columns of parameters not
    ``free`` are left 0."""
    R0 = math.exp(theta[2])
    J = np.zeros((r.size, 6))
    for j in range(6):
        if free is not None and not free[j]:
            continue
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


def levenberg_marquardt(obj, theta, max_iter, free=None):
    """Minimise ``|r(theta)|^2`` from ``theta``; ``free``: a boolean mask of the
    parameters that move (default all).  Returns ``theta, r, solution, J, iterations``."""
    free = np.ones(len(theta), dtype=bool) if free is None else np.asarray(free, dtype=bool)
    r, sol, *_ = obj(theta)
    lam, it, J = 1e-3, 0, None
    for it in range(1, max_iter + 1):
        J = jacobian(obj, theta, r, free)
        Jf = J[:, free]
        g, A = Jf.T @ r, Jf.T @ Jf
        # the parameters' plain least-squares sigmas, the yardstick of a step too small to matter
        sigma = np.sqrt(np.abs(np.diag(np.linalg.pinv(A))) * (r @ r) / max(len(r) - free.sum(), 1))
        improved, small = False, False
        for _ in range(10):
            delta = np.zeros(len(theta))
            delta[free] = -np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-300), g)
            scale = np.max(np.abs(delta[[0, 2]]) / MAX_STEP)
            trial = theta + delta / max(scale, 1.0)
            trial[1] = min(max(trial[1], W_RANGE[0]), W_RANGE[1])
            r_new, sol_new, *_ = obj(trial)
            if sol_new.success and r_new @ r_new < r @ r:
                gain = (r @ r - r_new @ r_new) / max(r @ r, 1e-300)
                small = bool(np.all(np.abs((trial - theta)[free]) <= STEP_TOL * sigma))
                theta, r, sol, improved = trial, r_new, sol_new, True
                lam = max(lam / 4, 1e-9)
                break
            lam *= 6
        if not improved or gain < 1e-8 or small:
            break
    return theta, r, sol, J, it
