"""Energy landscape at an equilibrium: reduced Hessian, parametric
sensitivities (implicit function theorem) and KKT residuals.  Constrained
energy profiles and eps-bands are in :mod:`xec_nlp.analyse.bands`.

Room: *analysis*.  The KKT blocks of an NLP (Hessian of the Lagrangian, constraint
Jacobian, their derivatives in ``p``) come from one Function built with the model
(:meth:`xec_nlp.transcribe.nlp.NLP.kkt_blocks`, evaluated by
:mod:`xec_nlp.solve.sensitivity`), so a query, the first one too, costs an evaluation and
a few matrix factorisations.

Conventions: CasADi's multipliers satisfy ``grad f + J^T lam_g + lam_x = 0``,
so the Lagrangian is ``L = f + lam_g^T g + lam_x^T x``; a lower-bounded
inequality (exclusion, monotone) is active with ``lam < 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._threads import on_one_blas_thread
from ..model.solution import Solution
from ..solve import sensitivity as _sensitivity
from ..solve.api import cached_meniscus_model, cached_tea_model, cached_xec_model
from ..solve.outcome import param_vector as _param_vector
from ..solve.tea_model import TEAModel

PARAMETERS = ("k", "w", "s", "b")
OUTPUTS = ("h", "R", "contact_radius", "foot_volume", "energy")


class DegenerateActiveSetError(ValueError):
    """The active set at a solution is not well defined (weakly active
    constraints) or its Jacobian is rank deficient (LICQ fails), so the
    implicit-function derivatives do not exist there."""


_KKT_CACHE: dict = {}


class KKTFunctions:
    """CasADi functions of one NLP needed by the landscape queries (built once)."""

    def __init__(self, nlp):
        x, p, f, g = nlp.x, nlp.p, nlp.f, nlp.g
        lam = ca.SX.sym("lam", g.numel())
        lag = f + ca.dot(lam, g)
        grad_x = ca.gradient(lag, x)
        der = nlp.derivatives()  # the solver's own Jacobian and Hessian functions
        triu = der["hess_lag"](x, p, 1.0, lam)
        self.hess = ca.Function("hess_L", [x, p, lam], [triu + ca.triu(triu, False).T])
        self.jac = ca.Function("jac_g", [x, p], [der["jac_g"](x, p)[1]])
        self.lag_xp = ca.Function("L_xp", [x, p, lam], [ca.jacobian(grad_x, p)])
        self.g_p = ca.Function("g_p", [x, p], [ca.jacobian(g, p)])
        self.lag_p = ca.Function("L_p", [x, p, lam], [ca.gradient(lag, p)])
        self.f_x = ca.Function("f_x", [x, p], [ca.gradient(f, x)])
        self.g = ca.Function("g", [x, p], [g])
        self.nlp = nlp


def kkt_functions(nlp) -> KKTFunctions:
    """The cached :class:`KKTFunctions` of ``nlp``."""
    entry = _KKT_CACHE.get(id(nlp))
    if entry is None or entry.nlp is not nlp:
        entry = _KKT_CACHE[id(nlp)] = KKTFunctions(nlp)
    return entry


def _model_for(solution: Solution, model=None):
    """The model whose NLP ``solution`` is a point of: ``model``, or the cached one of its
    method and mesh (the paper's terms only; a custom model must be passed); with gravity
    (``bond != 0``) that model's twin with the gravity term (``model.for_params``)."""
    if model is None:
        model = _cached_model_for(solution)
    for_params = getattr(model, "for_params", None)
    return for_params(solution.params) if for_params is not None else model


def _cached_model_for(solution: Solution):
    if solution.custom_terms:
        raise ValueError("this solution has energy terms other than the paper's: pass the "
                         "model that solved it (model=...)")
    law = {} if solution.elastic == "hertz" else {"elastic": solution.elastic}
    if solution.method == "meniscus":
        return cached_meniscus_model(solution.n, split=solution.params.split, **law)
    if solution.x.size <= 3:
        return cached_tea_model(solution.n, **law)
    return cached_xec_model(solution.n, solution.grading, solution.contact_power, **law)


def _nlp_of(solution, model):
    return model.compiled.nlp if isinstance(model, TEAModel) else model.nlp


@dataclass
class ActiveSet:
    """Constraint rows and variable bounds treated as equalities."""

    g_rows: np.ndarray
    x_rows: np.ndarray
    x_fixed: np.ndarray


def _hessian_mode(model) -> str:
    """The Hessian mode of the model's solver (``"sx"`` for the meniscus model's)."""
    mode = getattr(model, "hessian", None)
    return mode if isinstance(mode, str) else ("sx" if hasattr(model, "split") else "auto")


def _kkt_point(solution, model):
    nlp = _nlp_of(solution, model)
    p = _param_vector(nlp, solution.params)
    return nlp, p, _sensitivity.evaluator(nlp, _hessian_mode(model))(solution.x, p, solution.lam_g)


def active_set(solution: Solution, nlp, weak_tol=1e-7, g=None) -> ActiveSet:
    """Active constraints and bounds at a solution; raises on weakly active ones.

    An inequality is active when its multiplier exceeds its slack (interior
    point iterates end with ``slack * multiplier ~ mu``); it is weakly active,
    and the derivatives are not defined, when both are below ``weak_tol``.
    ``g``: the constraints' values at the solution, when known.
    """
    if g is None:
        p = _param_vector(nlp, solution.params)
        g = _sensitivity.evaluator(nlp, None)(solution.x, p, solution.lam_g).g
    act = _sensitivity.active_set(nlp, g, solution.x, solution.lam_g, solution.lam_x, weak_tol)
    if act.degenerate:
        raise DegenerateActiveSetError(
            f"{act.weak_g.size} weakly active constraint(s) at rows {act.weak_g[:10]} and "
            f"{act.weak_x.size} weakly active bound(s) (slack and multiplier both < {weak_tol:g}): "
            "the active set is degenerate and the sensitivities are not defined here")
    return ActiveSet(g_rows=act.g_rows, x_rows=act.x_rows, x_fixed=act.x_fixed)


def _kkt_pieces(solution, model):
    nlp, p, kkt = _kkt_point(solution, model)
    act = active_set(solution, nlp, g=kkt.g)
    return nlp, kkt, p, act, kkt.H, _sensitivity.active_jacobian(kkt, act)


def _factor(A, tol=1e-10):
    """A complete QR of the active constraints' ``A^T``: the bases ``Y`` of their rows'
    span and ``Z`` of their null space, and ``R1`` (``A = R1^T Y^T``).  Raises
    :class:`DegenerateActiveSetError` unless ``A`` has full row rank (``|R1_ii|^2``, the
    Cholesky diagonal of ``A A^T``, below ``tol`` of its largest)."""
    m, nx = A.shape
    if not m:
        return np.zeros((nx, 0)), np.eye(nx), np.zeros((0, 0))
    if m > nx:
        raise DegenerateActiveSetError(f"{m} active constraints on {nx} variables: LICQ fails")
    Q, R = np.linalg.qr(A.T, mode="complete")
    diag = np.diag(R[:m]) ** 2
    if diag.min() < tol * max(diag.max(), 1e-300):
        raise DegenerateActiveSetError(
            f"the {m} active constraints have a (nearly) rank-deficient Jacobian: "
            "LICQ fails, sensitivities are not defined here")
    return Q[:, :m], Q[:, m:], R[:m]


@dataclass
class ReducedHessian:
    """Hessian of the Lagrangian on the null space of the active constraints.

    Attributes
    ----------
    matrix : numpy.ndarray
        ``Z^T H Z`` with ``Z`` an orthonormal null-space basis.
    eigenvalues, eigenvectors : numpy.ndarray
        Of ``matrix``, ascending; eigenvectors in null-space coordinates.
    basis : numpy.ndarray
        ``Z`` (columns are directions in the full vector ``x``).
    softest_mode : dict
        The softest direction ``Z v_0`` (unit norm in ``x``) as changes of
        ``h, R, contact_radius, foot_volume`` and of the profile (``"profile"``:
        array ``(n + 1, 2)``).
    """

    matrix: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    basis: np.ndarray
    softest_mode: dict
    solution: Solution
    blocks: dict

    def quadratic_band(self, eps: float) -> dict:
        """Half-widths in h and R of ``{U <= U_min + eps |U_min|}`` in the
        quadratic model (min of the quadratic form at a given h or R)."""
        budget = 2.0 * eps * abs(self.solution.energy)
        out = {}
        inv = np.linalg.inv(self.matrix)
        for name in ("h", "R"):
            c = self.basis[self.blocks[name]].ravel()
            out[name] = math.sqrt(budget * float(c @ inv @ c))
        return out


def _mode_dict(direction, nlp) -> dict:
    blocks = nlp.blocks
    out = {name: float(direction[blocks[name]][0]) for name in ("h", "R")}
    if nlp.kind == "xec":
        out["contact_radius"] = float(direction[blocks["rho"]][0])
        out["foot_volume"] = float(direction[blocks["dV"]][0])
    else:  # TEA: the contact radius is the cap's
        out["contact_radius"] = float(direction[blocks["a"]][0])
        out["foot_volume"] = 0.0
    out["profile"] = nlp.profile(direction) if nlp.kind == "xec" else None
    if nlp.kind == "xec":  # the top vertex moves with h
        out["profile"][-1] = (0.0, out["h"])
    return out


@on_one_blas_thread
def reduced_hessian(solution: Solution, model=None) -> ReducedHessian:
    """Reduced Hessian of the Lagrangian at ``solution`` (active exclusion
    constraints and active bounds included as equalities)."""
    model = _model_for(solution, model)
    nlp, kkt, p, act, H, A = _kkt_pieces(solution, model)
    _, Z, _ = _factor(A)          # (a QR: an SVD gave the same space at three times the cost)
    M = Z.T @ H @ Z
    M = 0.5 * (M + M.T)
    values, vectors = np.linalg.eigh(M)
    soft = Z @ vectors[:, 0]
    return ReducedHessian(M, values, vectors, Z, _mode_dict(soft, nlp), solution, nlp.blocks)


@on_one_blas_thread
def sensitivity(solution: Solution, model=None) -> dict:
    """Derivatives of h, R, contact_radius, foot_volume and U with respect to
    k, w, s and b at ``solution`` (implicit function theorem on the KKT system), and to
    ``bond`` and ``bond_fluid`` when it was solved with gravity.

    Returns ``{output: {parameter: derivative}}``.  ``dU/dp`` is the partial
    derivative of the Lagrangian (envelope theorem).  Raises
    :class:`DegenerateActiveSetError` when the active set is degenerate.
    """
    model = _model_for(solution, model)
    nlp, kkt, p, act, H, A = _kkt_pieces(solution, model)
    # the null-space method on the QR of A^T (a quarter of the KKT matrix's LU): A dx = -g_p
    # fixes dx's part in A's rows, Z^T (H dx + L_xp) = 0 the rest
    Y, Z, R1 = _factor(A)
    c = np.zeros((A.shape[0], kkt.L_xp.shape[1]))
    c[:act.g_rows.size] = kkt.g_p[act.g_rows]
    dx = Y @ np.linalg.solve(R1.T, -c) if A.shape[0] else np.zeros_like(kkt.L_xp)
    M = Z.T @ H @ Z
    dx = dx + Z @ np.linalg.solve(0.5 * (M + M.T), -Z.T @ (kkt.L_xp + H @ dx))
    dU = kkt.L_p
    out = {name: {} for name in OUTPUTS}
    for j, pname in enumerate(nlp.param_names):
        mode = _mode_dict(dx[:, j], nlp)
        for name in OUTPUTS[:-1]:
            out[name][pname] = mode[name]
        out["energy"][pname] = float(dU[j])
    if nlp.kind == "tea":
        for name in OUTPUTS:
            out[name]["b"] = 0.0
    return out


def kkt_residuals(solution: Solution, model=None) -> dict:
    """First-order optimality of a solution, evaluated independently of IPOPT.

    Returns ``constraint_violation`` (max over g and x bounds), ``stationarity``
    (``max |grad f + J^T lam_g + lam_x|``) and ``complementarity`` (max over
    inequalities of ``|lam| * slack``).
    """
    model = _model_for(solution, model)
    nlp, p, kkt = _kkt_point(solution, model)
    g = kkt.g
    viol = np.concatenate([nlp.lbg - g, g - nlp.ubg, nlp.lbx - solution.x, solution.x - nlp.ubx])
    grad = kkt.grad_f + kkt.J.T @ solution.lam_g + solution.lam_x
    inequality = nlp.lbg != nlp.ubg
    slack = np.minimum(np.abs(g - nlp.lbg), np.abs(nlp.ubg - g))[inequality]
    return {"constraint_violation": float(max(np.max(viol), 0.0)),
            "stationarity": float(np.max(np.abs(grad))),
            "complementarity": float(np.max(np.abs(solution.lam_g[inequality]) * slack, initial=0.0))}
