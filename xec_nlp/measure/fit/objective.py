"""The fit's objective: signed distances of edge points to the model curve, and its minimiser.

Room: *measurement*, stage *fit* (one fit).  The model curve is the solved profile
``(rho, z)`` [R0] scaled by ``R0``, its axis at ``x = axis``, continued by the glass
line; the seven parameters are ``theta = (log k, w, log R0, axis, z0, tilt, bond)``
(:data:`PARAMS`; ``bond`` is the Bond number ``drho g R0^2 / gamma``, free only in a fit
that frees it, else held at its given value).  :class:`Objective` gives the
length-weighted signed distances of the points to that curve, each ``(k, w, bond)``
solved once and warm-started from the last; :func:`levenberg_marquardt` minimises their
squares, any subset of the parameters free.  Nothing here knows where the points came
from.
"""

from __future__ import annotations

import math

import numpy as np

PARAMS = ("log_k", "w", "log_R0", "axis", "z0", "tilt", "bond")
#: the parameters each of which needs a solve of the model to move (the others move the
#: solved curve as a whole: their Jacobian columns are analytic)
SOLVED = (0, 1, 6)
#: the Bond numbers a fit may reach: a sessile drop flattened up to a puddle, and a
#: sphere hanging under the glass (negative) up to where hanging drops come off
BOND_RANGE = (-1.0, 10.0)
#: the adhesion a fit may reach: 0.02 is a contact angle of 169 degrees, 1.998 of 2.6
W_RANGE = (0.02, 1.998)
#: the k a fit may reach: far beyond where the shape tells k from the liquid's (a k below
#: 1e-2 is reported as a bound) and the rigid sphere's; in between the profile hardly moves
#: with k, and an exact Jacobian's log k column vanishes (its steps ran to k = 1e-33)
K_RANGE = (1e-6, 1e9)
LOG_K_RANGE = (math.log(K_RANGE[0]), math.log(K_RANGE[1]))
SUBSTRATE_REACH = 50.0   # the glass line in the model extends this far [R0]


def extended(profile, reach=SUBSTRATE_REACH):
    """Model curve [R0]: the glass from ``rho = reach`` to the contact line, then the profile."""
    return np.vstack([[profile[0, 0] + reach, 0.0], profile])


def project(points: np.ndarray, polyline: np.ndarray, gradient=False, feet=False):
    """Signed distance of each point ``(N, 2)`` to a polyline ``(M, 2)`` and
    the arclength of its foot point.  The sign is positive on the right of the
    direction of travel: outside (in the air) for a curve that runs along the
    glass to the contact line and up the profile to the apex.  N x M matrix
    products, no ``(N, M, 2)`` temporaries.  ``gradient``: also the signed
    distance's gradient with respect to each point ``(N, 2)``, a unit vector (from
    the foot point to the point, the curve's right normal for a point on it);
    ``feet``: also the segment ``j`` of each foot point and its place ``t`` on it (the
    foot is ``(1 - t) polyline[j] + t polyline[j + 1]``)."""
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
    sign = np.where(cross > 0, -1.0, 1.0)
    # a foot on a vertex two segments share (the contact, where the glass meets the
    # profile): the side by the vertex's normal, the sum of the two segments' right
    # normals; by one segment's direction it flipped with which of the two tied
    right = np.column_stack([ab[:, 1], -ab[:, 0]]) / seg_len[:, None]
    first, last = (tj <= 0.0) & (j > 0), (tj >= 1.0) & (j < len(ab) - 1)
    corner = first | last
    if corner.any():
        jc, lc = j[corner], last[corner]
        vertex = right[jc] + right[np.where(lc, jc + 1, jc - 1)]
        sign[corner] = np.where(np.sum(rel[corner] * vertex, axis=1) < 0.0, -1.0, 1.0)
    if not gradient:
        return sign * dist, s
    normal = right[j]
    tiny = dist <= 1e-12 * max(float(np.max(np.abs(polyline))), 1e-300)
    grad = np.where(tiny[:, None], normal, sign[:, None] * rel / np.where(tiny, 1.0, dist)[:, None])
    return (sign * dist, s, grad, j, tj) if feet else (sign * dist, s, grad)


def curve_distance(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Unsigned distance from each point ``(N, 2)`` to the polyline ``(M, 2)``."""
    return np.abs(project(points, polyline)[0])


def to_model_frame(points, theta):
    """Levelled points -> model frame [input units]: shifted to the axis and
    the glass, and turned by the residual tilt."""
    axis, z0, tilt = theta[3:6]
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


def projection(points, theta, profile):
    """The points in the model frame ``q``, their side of the axis, folded ``u``, and
    :func:`project` of ``u / R0`` onto the model curve with its gradient and feet:
    ``(q, side, u, d, s, grad, j, t)`` (what :func:`residuals` and
    :func:`geometric_jacobian` both need)."""
    R0 = math.exp(theta[2])
    q = to_model_frame(points, theta)
    side = np.where(q[:, 0] < 0, -1.0, 1.0)
    u = np.column_stack([side * q[:, 0], q[:, 1]])
    return (q, side, u) + project(u / R0, extended(profile), gradient=True, feet=True)


def geometric_jacobian(points, sq_weights, theta, profile, moved=None, projected=None):
    """Derivatives of :func:`residuals` with respect to ``log R0, axis, z0, tilt``
    ``(N, 4)``, analytic: the signed distance's gradient (:func:`project`) times how the
    model-frame point moves (its solve is not needed: the curve is the same).

    ``moved``: derivatives of the profile [R0] ``{column: (n + 1, 2) array}`` in other
    parameters (the model's own sensitivities, :meth:`xec_nlp.XECModel.profile_derivatives`);
    then also returns their columns ``{column: (N,)}``: the distance changes by minus
    the gradient times how the foot point moves with the curve (its place on its segment
    held: the distance is stationary in it).  ``projected``: :func:`projection` of the points
    at ``theta`` when it was computed already."""
    R0 = math.exp(theta[2])
    c, s = math.cos(theta[5]), math.sin(theta[5])
    q, side, u, d, _, grad, j, t = projected or projection(points, theta, profile)
    gx, gz = side * grad[:, 0], grad[:, 1]            # the gradient in q, through the fold
    cols = [R0 * d - np.sum(grad * u, axis=1),         # log R0: r = R0 d(u / R0)
            -c * gx + s * gz,                          # axis: q moves by (-c, s)
            -s * gx - c * gz,                          # z0: by (-s, -c)
            q[:, 1] * gx - q[:, 0] * gz]               # tilt: by (q_z, -q_x)
    geometric = sq_weights[:, None] * np.column_stack(cols)
    if moved is None:
        return geometric
    solved = {}
    for column, dprofile in moved.items():
        dcurve = np.vstack([[dprofile[0, 0], 0.0], dprofile])     # the glass moves with rho(0)
        dfoot = (1.0 - t)[:, None] * dcurve[j] + t[:, None] * dcurve[j + 1]
        solved[column] = -sq_weights * R0 * np.sum(grad * dfoot, axis=1)
    return geometric, solved


def bond_of(theta) -> float:
    """The Bond number of ``theta`` (0 for a six-parameter theta of a fit without gravity)."""
    return float(theta[6]) if len(theta) > 6 else 0.0


class Objective:
    """Residuals of theta, each (k, w, bond) solved once and warm-started from the nearest."""

    def __init__(self, model, b_over_k, points, sq_w):
        self.model, self.b_over_k = model, b_over_k
        self.points, self.sq_w = points, sq_w
        self.cache = {}
        self.last = None

    def seed(self, theta, sol):
        """Take ``sol`` as the solve at ``theta``'s ``(log k, w, bond)`` (one made already)."""
        if sol is not None and sol.success:
            self.cache[(round(theta[0], 12), round(theta[1], 12), round(bond_of(theta), 12))] = sol
            self.last = sol

    def solution(self, log_k, w, bond=0.0):
        key = (round(log_k, 12), round(w, 12), round(bond, 12))
        if key not in self.cache:
            k = math.exp(log_k)
            sol = solve_at(self.model, k, w, self.b_over_k, bond, self.last)
            if len(self.cache) > 64:
                self.cache.clear()
            self.cache[key] = sol
            if sol.success:
                self.last = sol
        return self.cache[key]

    def __call__(self, theta):
        sol = self.solution(theta[0], theta[1], bond_of(theta))
        projected = projection(self.points, theta, sol.profile)
        q, d, s = projected[0], projected[3], projected[4]
        # kept for the Jacobian at this theta (its geometric columns need the same projection)
        self.projected = (np.array(theta, dtype=float), sol.profile, projected)
        return self.sq_w * d * math.exp(theta[2]), sol, s, np.sign(q[:, 0])

    def projection_at(self, theta, profile):
        """:func:`projection` at ``theta`` onto ``profile`` if the last call made it, else None."""
        last = getattr(self, "projected", None)
        if last is not None and last[1] is profile and np.array_equal(last[0], theta):
            return last[2]
        return None


def solve_at(model, k, w, b_over_k, bond=0.0, warm_start=None):
    """The model's solve at ``(k, w, b = b_over_k k)`` and Bond number ``bond`` (a model
    without gravity is asked for none: its solves stay those it always made)."""
    extra = {"bond": bond} if bond else {}
    return model.solve(k, w, b=b_over_k * k, warm_start=warm_start, raise_on_failure=False,
                       **extra)


MAX_STEP = np.array([1.0, 0.2, 0.5])   # largest LM step in log k, log R0 and bond
#: a step smaller than this fraction of every free parameter's least-squares sigma ends
#: the minimisation (the last steps of a converged fit only chase the solves' noise)
STEP_TOL = 0.02
#: forward-difference steps in log k, w and bond (the Jacobian's fallback)
STEPS = {0: 1e-3, 1: 1e-4, 6: 1e-3}


def profile_moves(model, sol, theta, b_over_k, columns):
    """The profile's derivatives [R0] in the solved parameters ``columns`` (of
    :data:`SOLVED`) at ``sol``, ``{column: (n + 1, 2)}``, from the model's KKT system
    (``b = b_over_k k`` moves with ``k``; the fluid's Bond number with the gel's); None
    when the model has none to give (another kind of model, a singular KKT matrix)."""
    derivatives = getattr(model, "profile_derivatives", None)
    if derivatives is None or sol is None or not sol.success:
        return None
    try:
        D = derivatives(sol, gravity=6 in columns)
    except (np.linalg.LinAlgError, ValueError):
        return None
    k = math.exp(theta[0])
    moves = {0: k * (D["k"] + b_over_k * D["b"]), 1: D["w"]}
    if 6 in columns:
        moves[6] = D["bond"] + D["bond_fluid"]
    return {column: moves[column] for column in columns}


def jacobian(obj, theta, r, free=None):
    """Jacobian of the residuals: in log k, w and bond from the model's sensitivities
    (:func:`profile_moves`; forward differences, a solve each, where it has none), in the
    four geometric parameters analytic (:func:`geometric_jacobian`); columns of
    parameters not ``free`` are left 0 (``free`` None: all of a six-parameter theta, all
    but bond of a seven-parameter one)."""
    if free is None:
        free = np.arange(len(theta)) < 6
    obj.jacobian_at = np.array(theta, dtype=float)
    J = np.zeros((r.size, len(theta)))
    sol = obj.solution(theta[0], theta[1], bond_of(theta))
    columns = [j for j in SOLVED if j < len(theta) and free[j]]
    moves = profile_moves(obj.model, sol, theta, obj.b_over_k, columns) if columns else None
    if moves is None:
        for j in columns:
            th = theta.copy()
            th[j] += STEPS[j]
            J[:, j] = (obj(th)[0] - r) / STEPS[j]
        moves = {}
    if np.any(free[2:6]) or moves:
        geometric, solved = geometric_jacobian(obj.points, obj.sq_w, theta, sol.profile, moves,
                                               obj.projection_at(theta, sol.profile))
        J[:, 2:6] = geometric * free[2:6]
        for j, column in solved.items():
            J[:, j] = column
    return J


def _damped_step(A, g, lam, log_k=None):
    """The Levenberg-Marquardt step of the free parameters, ``-(A + lam diag A)^-1 g``.
    ``log_k``: its value when it is free (it comes first): its step is then held within
    :data:`MAX_STEP` and :data:`K_RANGE` and the others' taken for that step of it (its
    column vanishes towards the liquid and the rigid limits, where its own step grows
    without bound; scaling the whole step by it froze the others, clipping it alone sent
    them on the step that assumed it whole)."""
    M = A + lam * np.diag(np.diag(A) + 1e-300)
    step = -np.linalg.solve(M, g)
    if log_k is None:
        return step
    held = min(max(log_k + max(min(step[0], MAX_STEP[0]), -MAX_STEP[0]), LOG_K_RANGE[0]),
               LOG_K_RANGE[1]) - log_k
    if held != step[0] and len(g) > 1:
        step[0] = held
        step[1:] = -np.linalg.solve(M[1:, 1:], g[1:] + M[1:, 0] * held)
    return step


def levenberg_marquardt(obj, theta, max_iter, free=None):
    """Minimise ``|r(theta)|^2`` from ``theta``; ``free``: a boolean mask of the
    parameters that move (default all).  Returns ``theta, r, solution, J, iterations``
    (``J``: the last Jacobian, computed at ``obj.jacobian_at``: the returned ``theta``, or
    the one before the last accepted step).

    Ends when a step gains less than 1e-8 of the cost, when an accepted step or, once a
    step was accepted, the Gauss-Newton step is smaller than :data:`STEP_TOL` of every
    free parameter's sigma (the minimum is reached: further trials would only chase the
    solves' noise), or when ten ever more damped trials all fail."""
    free = (np.arange(len(theta)) < 6) if free is None else np.asarray(free, dtype=bool)
    r, sol, *_ = obj(theta)
    lam, it, J, moved = 1e-3, 0, None, False
    for it in range(1, max_iter + 1):
        J = jacobian(obj, theta, r, free)
        Jf = J[:, free]
        g, A = Jf.T @ r, Jf.T @ Jf
        # the parameters' plain least-squares sigmas, the yardstick of a step too small to matter
        pinv = np.linalg.pinv(A)
        sigma = np.sqrt(np.abs(np.diag(pinv)) * (r @ r) / max(len(r) - free.sum(), 1))
        if moved and np.all(np.abs(pinv @ g) <= STEP_TOL * sigma):
            break
        improved, small = False, False
        for _ in range(10):
            delta = np.zeros(len(theta))
            delta[free] = _damped_step(A, g, lam, theta[0] if free[0] else None)
            limited = [2] + ([6] if len(theta) > 6 else [])
            scale = np.max(np.abs(delta[limited]) / MAX_STEP[1:1 + len(limited)])
            trial = theta + delta / max(scale, 1.0)
            trial[1] = min(max(trial[1], W_RANGE[0]), W_RANGE[1])
            if len(trial) > 6:
                trial[6] = min(max(trial[6], BOND_RANGE[0]), BOND_RANGE[1])
            r_new, sol_new, *_ = obj(trial)
            if sol_new.success and r_new @ r_new < r @ r:
                gain = (r @ r - r_new @ r_new) / max(r @ r, 1e-300)
                small = bool(np.all(np.abs((trial - theta)[free]) <= STEP_TOL * sigma))
                theta, r, sol, improved, moved = trial, r_new, sol_new, True, True
                lam = max(lam / 4, 1e-9)
                break
            lam *= 6
        if not improved or gain < 1e-8 or small:
            break
    return theta, r, sol, J, it
