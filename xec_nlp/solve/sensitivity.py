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
by SciPy's sparse LU where it is loaded already or the system is large
(:data:`SPARSE_ABOVE`), else densely.  Conventions are CasADi's: ``grad f + J^T lam_g + lam_x = 0``, and a lower-bounded
inequality is active with ``lam < 0``; an inequality is taken as active when its
multiplier exceeds its slack (an interior point ends with ``slack * lam ~ mu``).

Used by the fit's Jacobian (:mod:`xec_nlp.measure.fit.objective`: the profile's
derivatives in ``k, w, b, bond``, one evaluation instead of a solve per parameter) and
by the landscape's queries (:mod:`xec_nlp.analyse.landscape`).
"""

from __future__ import annotations

import functools
import sys
import threading
from dataclasses import dataclass

import numpy as np

from .. import _threads


class Sparse:
    """A sparse matrix as its shape, the rows and columns of its structural nonzeros and
    their values; ``dense()`` scatters them into an array."""

    def __init__(self, shape, rows, cols, values):
        self.shape, self.rows, self.cols, self.values = shape, rows, cols, values

    def dense(self) -> np.ndarray:
        out = np.zeros(self.shape)
        out[self.rows, self.cols] = self.values
        return out


@dataclass
class KKTPoint:
    """The KKT blocks of one NLP at one point (see module docs): ``H`` and ``J`` dense
    (built on first access) and as :class:`Sparse` (``H_sparse``, ``J_sparse``), the rest
    as NumPy arrays."""

    H_sparse: Sparse
    J_sparse: Sparse
    L_xp: np.ndarray
    g_p: np.ndarray
    g: np.ndarray
    grad_f: np.ndarray
    L_p: np.ndarray

    @functools.cached_property
    def H(self) -> np.ndarray:
        return self.H_sparse.dense()

    @functools.cached_property
    def J(self) -> np.ndarray:
        return self.J_sparse.dense()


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
        self._lock = threading.Lock()
        self._shapes = [fn.size_out(i) for i in range(fn.n_out())]
        # the nonzeros' rows and columns of H and J, in CasADi's (column-major) order
        self._triplets = [tuple(np.asarray(v, dtype=int) for v in fn.sparsity_out(i).get_triplet())
                          for i in range(2)]

    def __call__(self, x, p, lam_g) -> KKTPoint:
        with self._lock:         # one buffer: calls from several threads take turns
            for arr, value in zip(self._args, (x, p, lam_g)):
                arr[:] = np.ravel(value)
            self._evaluate()
            sparse = [Sparse(self._shapes[i], *self._triplets[i], self._res[i].copy())
                      for i in range(2)]
            # CasADi stores dense matrices column by column
            dense = [res.reshape(shape[::-1]).T.copy()
                     for res, shape in zip(self._res[2:], self._shapes[2:])]
        return KKTPoint(*sparse, dense[0], dense[1], dense[2].ravel(), dense[3].ravel(),
                        dense[4].ravel())


def evaluator(nlp, hessian: str | None = "auto") -> KKTEvaluator:
    """The :class:`KKTEvaluator` of ``nlp`` (one per NLP and Hessian mode, kept with it);
    ``hessian`` None: whichever the NLP has already (its model built one), else ``"auto"``."""
    cache = nlp.__dict__.setdefault("_kkt_evaluators", {})
    if hessian is None:
        if cache:
            return next(iter(cache.values()))
        hessian = "auto"
    if hessian not in cache:
        cache[hessian] = KKTEvaluator(nlp, hessian)
        _threads.warm()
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
    nx = kkt.H_sparse.shape[0]
    E = np.zeros((act.x_rows.size + act.x_fixed.size, nx))
    E[np.arange(E.shape[0]), np.concatenate([act.x_rows, act.x_fixed]).astype(int)] = 1.0
    return np.vstack([kkt.J[act.g_rows], E])


#: above this many unknowns the KKT system is solved sparse whether or not SciPy's sparse
#: solvers are loaded already (importing them takes 0.3-0.5 s; a dense solve of 700
#: unknowns, n = 200, 10 ms, of 1400 some 60 ms)
SPARSE_ABOVE = 1000


def _sparse_kkt(kkt: KKTPoint, act: ActiveSet, size):
    """The KKT matrix of :func:`parameter_derivatives` as a SciPy CSC matrix (its
    structural nonzeros only: some thousands at n = 100 where the dense matrix has 10^5),
    or None: without SciPy, and for systems of at most :data:`SPARSE_ABOVE` unknowns when
    ``scipy.sparse.linalg`` is not imported yet (an image fit has it: scikit-image does)."""
    if size <= SPARSE_ABOVE and "scipy.sparse.linalg" not in sys.modules:
        return None
    try:
        from scipy import sparse
        import scipy.sparse.linalg  # noqa: F401
    except ImportError:
        return None
    H, J = kkt.H_sparse, kkt.J_sparse
    nx = H.shape[0]
    position = np.full(J.shape[0], -1)
    position[act.g_rows] = np.arange(act.g_rows.size)
    on = position[J.rows] >= 0
    jr, jc, jv = nx + position[J.rows[on]], J.cols[on], J.values[on]
    bounds = np.concatenate([act.x_rows, act.x_fixed]).astype(int)
    br = nx + act.g_rows.size + np.arange(bounds.size)
    rows = np.concatenate([H.rows, jr, jc, br, bounds])
    cols = np.concatenate([H.cols, jc, jr, bounds, br])
    vals = np.concatenate([H.values, jv, jv, np.ones(bounds.size), np.ones(bounds.size)])
    size = nx + act.g_rows.size + bounds.size
    return sparse.csc_matrix((vals, (rows, cols)), shape=(size, size))


def parameter_derivatives(kkt: KKTPoint, act: ActiveSet) -> np.ndarray:
    """``d x* / d p`` ``(nx, len(p))`` by the implicit function theorem (module docs): a sparse LU (SciPy's SuperLU) where SciPy is
    installed, else a dense solve.  Raises ``numpy.linalg.LinAlgError`` when the KKT
    matrix is singular (the active constraints' Jacobian rank deficient, or the reduced
    Hessian not positive definite: not a strict minimum)."""
    nx = kkt.H_sparse.shape[0]
    m = act.g_rows.size + act.x_rows.size + act.x_fixed.size
    rhs = np.zeros((nx + m, kkt.L_xp.shape[1]))
    rhs[:nx] = -kkt.L_xp
    rhs[nx:nx + act.g_rows.size] = -kkt.g_p[act.g_rows]
    K = _sparse_kkt(kkt, act, nx + m)
    if K is not None:
        from scipy.sparse.linalg import splu
        try:
            dx = splu(K).solve(rhs)[:nx]
        except RuntimeError as err:              # SuperLU: "Factor is exactly singular"
            raise np.linalg.LinAlgError(f"the KKT matrix is singular ({err})") from None
    else:
        A = active_jacobian(kkt, act)
        dense = np.zeros((nx + m, nx + m))
        dense[:nx, :nx], dense[:nx, nx:], dense[nx:, :nx] = kkt.H, A.T, A
        dx = np.linalg.solve(dense, rhs)[:nx]
    if not np.all(np.isfinite(dx)):
        raise np.linalg.LinAlgError("the KKT system gave non-finite derivatives")
    return dx


def solution_derivatives(nlp, solution, p, hessian: str = "auto") -> np.ndarray:
    """``d x* / d p`` at ``solution`` (a solve of ``nlp`` at parameter vector ``p``)."""
    kkt = evaluator(nlp, hessian)(solution.x, p, solution.lam_g)
    act = active_set(nlp, kkt.g, solution.x, solution.lam_g, solution.lam_x)
    return parameter_derivatives(kkt, act)
