"""Uncertainties of a fit of the model to an edge: the HAC sandwich covariance.

Room: *measurement* (uncertainties).  The residuals of neighbouring edge points are correlated (an
edge detector smooths over its PSF; a model that misses a detail misses it
over a stretch), so the plain Gauss–Newton covariance is too small.  We use
the heteroscedasticity- and autocorrelation-consistent (HAC) sandwich
``A^-1 S A^-1`` with ``A = J^T J`` and ``S`` the Newey–West sum of the
score products ``g_i g_j^T`` along the edge (Bartlett kernel, bandwidth by
Andrews' AR(1) rule from the residuals' lag-one correlation), the points
ordered by side and by arclength along the fitted curve (Newey & West 1987,
Econometrica 55:703; Andrews 1991, Econometrica 59:817).  The covariance of
the four nuisance parameters is part of the same matrix, so the error of
levelling, centring and scaling is carried into ``k`` and ``w``.
"""

from __future__ import annotations

import math

import numpy as np


def hac_covariance(J, r, groups, order, p=None):
    """Newey–West sandwich covariance of a least-squares fit (see module docs).

    Parameters
    ----------
    J, r : numpy.ndarray
        Jacobian ``(N, p)`` and residuals ``(N,)`` at the optimum.
    groups : numpy.ndarray
        ``(N,)`` labels of independent sequences (the two sides of the edge).
    order : numpy.ndarray
        ``(N,)`` position along each sequence (arclength).

    Returns
    -------
    cov : numpy.ndarray
    bandwidth : int
        Lags kept by the Bartlett kernel.
    """
    n, p = J.shape
    # columns scaled to unit norm first: the length parameters' columns are O(1) while the
    # log parameters' are O(R0), so in nanometre units J^T J spans 1e-36 and a pinv
    # cut the latter off (k's sigma came out 1e5x too small); the scaling is undone below
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    J = J / scale
    A_inv = np.linalg.pinv(J.T @ J)
    seqs = [np.flatnonzero(groups == g) for g in np.unique(groups)]
    seqs = [idx[np.argsort(order[idx])] for idx in seqs]
    num = sum(float(r[s][1:] @ r[s][:-1]) for s in seqs if len(s) > 1)
    den = sum(float(r[s] @ r[s]) for s in seqs)
    rho = min(max(num / max(den, 1e-300), 0.0), 0.97)
    alpha = 4 * rho**2 / ((1 - rho) ** 2 * (1 + rho) ** 2)
    bandwidth = int(math.ceil(1.1447 * (alpha * n) ** (1 / 3))) if rho > 0 else 0
    S = np.zeros((p, p))
    for s in seqs:
        g = J[s] * r[s, None]
        S += g.T @ g
        for lag in range(1, min(bandwidth, len(s) - 1) + 1):
            weight = 1.0 - lag / (bandwidth + 1)
            G = g[lag:].T @ g[:-lag]
            S += weight * (G + G.T)
    cov = A_inv @ S @ A_inv * n / max(n - p, 1)
    return cov / np.outer(scale, scale), bandwidth


def edge_shift_effect(J, sq_w, shift) -> np.ndarray:
    """Change of the parameters when edge points move out along their normal by
    ``shift`` (input unit; an array gives each point its own, 0 for those that stay):
    their signed distances grow by it, and the Gauss–Newton step that absorbs that
    is the change."""
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    step, *_ = np.linalg.lstsq(J / scale, -sq_w * shift, rcond=None)
    return step / scale


def covariance(J, r, groups, order, sq_w, glass, edge_position=0.0, misfit=math.nan):
    """The fit's covariance: :func:`hac_covariance`, widened by ``misfit^2`` when the
    residuals exceed the clean noise (``misfit > 1``), plus the outer products
    of :func:`edge_shift_effect` for the sphere's outline and for the glass (``glass``:
    the points on it) each moving by ``edge_position`` (one sigma, independently: two
    interfaces of their own grey and focus)."""
    cov, _ = hac_covariance(J, r, groups, order)
    if math.isfinite(misfit) and misfit > 1.0:
        cov = cov * misfit**2
    if edge_position > 0:
        for part in (~glass, glass):
            d = edge_shift_effect(J, sq_w, edge_position * part)
            cov = cov + np.outer(d, d)
    return cov


#: chi-square of one parameter at 95 %
CHI2_95 = 3.841


#: the range of k in which :func:`k_upper_bound` and :func:`k_lower_bound` look
K_BOUND_RANGE = (1e-2, 1e4)


def k_upper_bound(obj, theta, r, cov, k_max=K_BOUND_RANGE[1], free=None):
    """The 95 % upper bound of k of a fit whose k runs to the liquid limit: the k above
    the optimum where the profile of the cost (the other five parameters refitted)
    rises by :data:`CHI2_95` in units of the residual variance, that variance scaled
    by the HAC covariance of log R0 over its plain least-squares one (the edge's
    correlation length); ``k_max`` when it never does.  ``free``: the fit's free
    parameters (default all but the Bond number)."""
    return _k_bound(obj, theta, r, cov, math.log(k_max), +1, free)


def k_lower_bound(obj, theta, r, cov, k_min=K_BOUND_RANGE[0], free=None):
    """The 95 % lower bound of k of a fit whose k runs to the rigid limit (a sphere
    that hardly flattens): as :func:`k_upper_bound`, walking down; ``k_min`` when the
    cost never rises by :data:`CHI2_95`."""
    return _k_bound(obj, theta, r, cov, math.log(k_min), -1, free)


def _k_bound(obj, theta, r, cov, log_limit, direction, free=None):
    from .objective import jacobian, levenberg_marquardt
    fit_free = (np.arange(len(theta)) < 6) if free is None else np.asarray(free, dtype=bool)
    J = jacobian(obj, theta, r, fit_free)[:, fit_free]
    n, p = J.shape
    s2 = float(r @ r) / max(n - p, 1)
    JtJ_inv = np.linalg.pinv(J.T @ J)
    inflation = max(cov[2, 2] / max(s2 * JtJ_inv[2, 2], 1e-300), 1.0)
    scale = s2 * inflation
    base = float(r @ r)
    free = fit_free.copy()
    free[0] = False
    step = 0.25 * math.log(10) * direction
    start = (max(theta[0], math.log(1e-6)) if direction > 0 else min(theta[0], math.log(1e12)))
    th, log_prev, rise_prev = theta.copy(), theta[0], 0.0
    for log_k in np.arange(start + 2 * step, log_limit, step):
        th[0] = log_k
        th, r_k, *_ = levenberg_marquardt(obj, th, 6, free=free)
        rise = (float(r_k @ r_k) - base) / scale
        if rise >= CHI2_95:
            t = (CHI2_95 - rise_prev) / max(rise - rise_prev, 1e-300)
            return float(math.exp(log_prev + t * (log_k - log_prev)))
        log_prev, rise_prev = log_k, max(rise, 0.0)
    return float(math.exp(log_limit))
