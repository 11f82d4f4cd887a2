"""A material's surface tension gamma and adhesion energy W from many spheres.

Room: *measurement* (population).  A shape fixes only ``k = K R0 / gamma``
and ``w = W / gamma``: with the rigidity ``K`` known (bulk rheology), each
sphere gives ``gamma_i = K_i R0_i / k_i`` and ``W_i = w_i gamma``.  The
population values are inverse-variance weighted means of ``log gamma_i``
(variance from each fit's ``cov`` of ``(log k, log R0)``, which a misfit widens, so
a sphere the model fits badly weighs less; a sphere whose k is only a bound gives
no gamma, and one that did not move from its start neither gamma nor W) and of ``w_i``;
their errors are the weighted standard errors, inflated by the Birge ratio
``sqrt(chi2 / (n - 1))`` when the spheres scatter more than their error bars
say (a material is never perfectly uniform).  Nothing here solves the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.params import positive
from .fit.profile import ProfileFit


@dataclass
class PopulationFit:
    """gamma [N/m] and W [N/m] of one material, with each sphere's part.

    Attributes
    ----------
    gamma, gamma_std, W, W_std : float
    w, w_std : float
        Dimensionless ``W / gamma``.
    K : numpy.ndarray
        Rigidity of each sphere [Pa].
    R0_m, k, k_std : numpy.ndarray
        Each sphere's radius [m] and fitted ``k``.
    k_expected : numpy.ndarray
        ``K R0 / gamma`` with the population gamma (the paper's Fig. 2B inset).
    residual : numpy.ndarray
        ``(log k - log k_expected) / sigma(log k)`` per sphere.
    birge_ratio : float
    """

    gamma: float
    gamma_std: float
    W: float
    W_std: float
    w: float
    w_std: float
    K: np.ndarray
    R0_m: np.ndarray
    k: np.ndarray
    k_std: np.ndarray
    k_expected: np.ndarray
    residual: np.ndarray
    birge_ratio: float


def _weighted(values, sigmas):
    wts = 1.0 / np.maximum(sigmas, 1e-300) ** 2
    mean = float(np.sum(wts * values) / np.sum(wts))
    err = math.sqrt(1.0 / np.sum(wts))
    n = len(values)
    chi2 = float(np.sum(wts * (values - mean) ** 2))
    birge = math.sqrt(chi2 / (n - 1)) if n > 1 else 1.0
    return mean, err * max(birge, 1.0), birge


def fit_population(fits, K, *, length_unit=1e-6) -> PopulationFit:
    """gamma and W of a material from fits of its spheres.

    Parameters
    ----------
    fits : sequence of ProfileFit
        One per sphere (``R0`` in the unit ``length_unit`` metres).
    K : float or sequence of float
        Rigidity [Pa], one value for all or one per sphere.
    """
    fits = list(fits)
    if len(fits) < 1:
        raise ValueError("fit_population needs at least one fit")
    for i, f in enumerate(fits):
        if not isinstance(f, ProfileFit):
            raise TypeError(f"fits[{i}] must be a ProfileFit (fit_profile, fit_image), got "
                            f"{type(f).__name__} {f!r:.40}")
    length_unit = positive("length_unit", length_unit, "metres per unit of the fits' R0")
    K = np.broadcast_to(np.asarray(K, dtype=float), (len(fits),)).copy()
    if not np.all(np.isfinite(K)) or np.any(K <= 0):
        raise ValueError("K (rigidity, Pa) must be finite and > 0")
    k = np.array([f.k for f in fits])
    R0 = np.array([f.R0 for f in fits]) * length_unit
    var_log_gamma = np.array([f.cov[0, 0] + f.cov[2, 2] - 2 * f.cov[0, 2] for f in fits])
    log_gamma = np.log(K * R0 / k)
    fitted = np.array(["unmoved" not in f.flags for f in fits])
    measured = fitted & np.array(["k_bound" not in f.flags for f in fits])
    if not measured.any():
        raise ValueError("no fit measures k (every one is a liquid's shape, k reported as a "
                         "bound, or a fit that did not move from its start): gamma cannot be "
                         "had from K")
    lg, lg_err, birge = _weighted(log_gamma[measured],
                                  np.sqrt(np.maximum(var_log_gamma[measured], 1e-12)))
    gamma = math.exp(lg)
    w_i = np.array([f.w for f in fits])
    w_sd = np.array([max(f.w_std, 1e-6) for f in fits])
    w, w_err, _ = _weighted(w_i[fitted], w_sd[fitted])
    k_expected = K * R0 / gamma
    resid = (np.log(k) - np.log(k_expected)) / np.sqrt(np.maximum(var_log_gamma, 1e-12))
    W = w * gamma
    W_std = W * math.sqrt((w_err / w) ** 2 + lg_err**2)
    return PopulationFit(gamma=gamma, gamma_std=gamma * lg_err, W=W, W_std=W_std, w=w, w_std=w_err,
                         K=K, R0_m=R0, k=k, k_std=np.array([f.k_std for f in fits]),
                         k_expected=k_expected, residual=resid, birge_ratio=birge)
