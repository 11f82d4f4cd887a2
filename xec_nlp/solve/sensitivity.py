"""Parametric sensitivities of a solution: ``d x* / d p`` from its KKT system.

Room: *solver*.  At a minimum ``x*(p)`` with multipliers ``lam``, the implicit function
theorem on the KKT conditions (the active constraints held as equalities) gives

    [ H   A^T ] [ dx   ]     [ L_xp ]
    [ A   0   ] [ dlam ] = - [ g_p  ]

with ``H`` the Hessian of the Lagrangian, ``A`` the Jacobian of the active constraints
and bounds, ``L_xp = d grad_x L / d p`` and ``g_p = d g / d p`` (zero rows for bounds).
The blocks come from one CasADi Function per NLP
(:meth:`xec_nlp.transcribe.nlp.NLP.kkt_blocks`, built with the model: nothing symbolic is
built at a query), evaluated into NumPy arrays bound to its buffer; the system is solved
densely.  Conventions are CasADi's: ``grad f + J^T lam_g + lam_x = 0``, and a lower-bounded
inequality is active with ``lam < 0``; an inequality is taken as active when its
multiplier exceeds its slack (an interior point ends with ``slack * lam ~ mu``).

Used by the fit's Jacobian (:mod:`xec_nlp.measure.fit.objective`: the profile's
derivatives in ``k, w, b, bond``, one evaluation instead of a solve per parameter) and
by the landscape's queries (:mod:`xec_nlp.analyse.landscape`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class KKTPoint:
    """The KKT blocks of one NLP at one point, as NumPy arrays (see module docs)."""

    H: np.ndarray
    J: np.ndarray
    L_xp: np.ndarray
    g_p: np.ndarray
    g: np.ndarray
    grad_f: np.ndarray
    L_p: np.ndarray


class KKTEvaluator:
    """:meth:`~xec_nlp.transcribe.nlp.NLP.kkt_blocks` of one NLP, evaluated into arrays
    bound to the Function's buffer (no ``DM`` conversions; a call copies them out)."""

    def __init__(self, nlp, hessian: str = "auto"):
        self.nlp = nlp
        fn = self.function = nlp.kkt_blocks(hessian)
        buffer, self._evaluate = fn.buffer()
        self._args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self._res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        for i, arr in enumerate(self._args):
            buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(self._res):
            buffer.set_res(i, memoryview(arr))
        self._buffer = buffer
        self._shapes = [fn.size_out(i) for i in range(fn.n_out())]

    def __call__(self, x, p, lam_g) -> KKTPoint:
        for arr, value in zip(self._args, (x, p, lam_g)):
            arr[:] = np.ravel(value)
        self._evaluate()
        # CasADi stores dense matrices column by column
        out = [res.reshape(shape[::-1]).T.copy() for res, shape in zip(self._res, self._shapes)]
        out[4], out[5], out[6] = out[4].ravel(), out[5].ravel(), out[6].ravel()
        return KKTPoint(*out)


def evaluator(nlp, hessian: str = "auto") -> KKTEvaluator:
    """The :class:`KKTEvaluator` of ``nlp`` (one per NLP and Hessian mode, kept with it)."""
    cache = nlp.__dict__.setdefault("_kkt_evaluators", {})
    if hessian not in cache:
        cache[hessian] = KKTEvaluator(nlp, hessian)
    return cache[hessian]


@dataclass
class ActiveSet:
    """Constraint rows and variable bounds held as equalities, and those that are weakly
    active (slack and multiplier both below the tolerance: the derivatives are one-sided
    there)."""

    g_rows: np.ndarray
    x_rows: np.ndarray
    x_fixed: np.ndarray
    weak_g: np.ndarray
    weak_x: np.ndarray

    @property
    def degenerate(self) -> bool:
        return bool(self.weak_g.size or self.weak_x.size)


def active_set(nlp, g, x, lam_g, lam_x, weak_tol=1e-7) -> ActiveSet:
    """The active set at a point (module docs); ``g``: the constraints' values there."""
    equality = nlp.lbg == nlp.ubg
    slack = np.minimum(np.abs(g - nlp.lbg), np.abs(nlp.ubg - g))
    lam = np.abs(lam_g)
    weak = ~equality & (np.maximum(slack, lam) < weak_tol)
    fixed = nlp.lbx == nlp.ubx
    x_slack = np.minimum(np.abs(x - nlp.lbx), np.abs(nlp.ubx - x))
    x_lam = np.abs(lam_x)
    x_weak = ~fixed & (np.maximum(x_slack, x_lam) < weak_tol)
    return ActiveSet(g_rows=np.flatnonzero(equality | (lam > slack)),
                     x_rows=np.flatnonzero(~fixed & (x_lam > x_slack)),
                     x_fixed=np.flatnonzero(fixed), weak_g=np.flatnonzero(weak),
                     weak_x=np.flatnonzero(x_weak))


def active_jacobian(kkt: KKTPoint, act: ActiveSet) -> np.ndarray:
    """The rows of the active constraints' Jacobian, then those of the active bounds."""
    nx = kkt.H.shape[0]
    E = np.zeros((act.x_rows.size + act.x_fixed.size, nx))
    E[np.arange(E.shape[0]), np.concatenate([act.x_rows, act.x_fixed]).astype(int)] = 1.0
    return np.vstack([kkt.J[act.g_rows], E])


def parameter_derivatives(kkt: KKTPoint, act: ActiveSet, columns=None) -> np.ndarray:
    """``d x* / d p`` ``(nx, len(columns))`` (all of ``p`` by default) by the implicit
    function theorem (module docs).  Raises ``numpy.linalg.LinAlgError`` when the KKT
    matrix is singular (the active constraints' Jacobian rank deficient, or the reduced
    Hessian not positive definite: not a strict minimum)."""
    cols = slice(None) if columns is None else list(columns)
    A = active_jacobian(kkt, act)
    nx, m = kkt.H.shape[0], A.shape[0]
    K = np.zeros((nx + m, nx + m))
    K[:nx, :nx], K[:nx, nx:], K[nx:, :nx] = kkt.H, A.T, A
    rhs = np.zeros((nx + m, kkt.L_xp[:, cols].shape[1]))
    rhs[:nx] = -kkt.L_xp[:, cols]
    rhs[nx:nx + act.g_rows.size] = -kkt.g_p[act.g_rows][:, cols]
    dx = np.linalg.solve(K, rhs)[:nx]
    if not np.all(np.isfinite(dx)):
        raise np.linalg.LinAlgError("the KKT system gave non-finite derivatives")
    return dx


def solution_derivatives(nlp, solution, p, hessian: str = "auto", columns=None):
    """``d x* / d p`` at ``solution`` (a solve of ``nlp`` at parameter vector ``p``) and
    the :class:`ActiveSet` it was taken on."""
    kkt = evaluator(nlp, hessian)(solution.x, p, solution.lam_g)
    act = active_set(nlp, kkt.g, solution.x, solution.lam_g, solution.lam_x)
    return parameter_derivatives(kkt, act, columns), act
