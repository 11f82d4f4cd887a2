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
