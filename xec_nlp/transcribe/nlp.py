"""The container every transcription fills: a symbolic NLP, its bounds and its layout.

Room: *transcription* (the shared part).  An :class:`NLP` holds the decision
vector ``x``, the parameters ``p``, the objective ``f`` and the constraints ``g``
as CasADi SX expressions, with their bounds; a :class:`Layout` says where each
named block sits in ``x`` and ``g`` (all a solution needs to be read, with no
symbols).  :meth:`NLP.derivatives` assembles the gradient, Jacobian and Hessian
functions ``nlpsol`` is handed.  The transcriptions themselves are
:mod:`~xec_nlp.transcribe.profile` (the whole free surface),
:mod:`~xec_nlp.transcribe.cap` (TEA) and :mod:`~xec_nlp.transcribe.meniscus`
(only the foot).  Nothing here calls IPOPT.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model import geometry
from ..model.terms import upper_bounds as _upper_bounds
from . import kernels

#: the fewest profile segments a mesh may have
MIN_SEGMENTS = 8
#: the most: the memory and time of a model grow like n (about 60 kB and 3 ms a
#: segment to build and solve; n = 20000 took 1.2 GB and 57 s), and n = 1600 is
#: already within 1e-9 of the continuum (docs: accuracy)
MAX_SEGMENTS = 10000
MAX_SEGMENTS_WHY = (" (more segments cost memory and time in proportion and gain nothing: "
                    "n = 1600 is within about 1e-9 of the continuum)")


@dataclass(frozen=True)
class Layout:
    """Where each named block sits in ``x`` and ``g``: the part of an NLP that
    needs no symbols (reading solutions, moving them between meshes).

    Attributes
    ----------
    kind : str
        ``"tea"`` or ``"xec"``.
    n : int
        Profile segments.
    blocks, g_blocks : dict of str -> slice
        Variable and constraint blocks.
    fractions : numpy.ndarray or None
        Segment length fractions of an XEC mesh.
    grading, contact_power : float
        The mesh grading and the power of the grading towards the contact line that made
        ``fractions`` (:func:`xec_nlp.transcribe.profile.mesh_fractions`).
    """

    kind: str
    n: int
    blocks: dict
    g_blocks: dict
    fractions: np.ndarray | None = None
    grading: float = 0.0
    contact_power: float = 1.0

    @property
    def nx(self) -> int:
        return max(sl.stop for sl in self.blocks.values())

    @property
    def ng(self) -> int:
        return max(sl.stop for sl in self.g_blocks.values())

    def scalar(self, xval, name) -> float:
        return float(np.asarray(xval).ravel()[self.blocks[name]][0])

    def profile(self, xval) -> np.ndarray:
        """Profile ``(n + 1, 2)`` of ``(rho, z)`` from a solution vector."""
        xval = np.asarray(xval, dtype=float).ravel()
        h = self.scalar(xval, "h")
        if self.kind == "tea":
            return geometry.cap_profile(h, self.scalar(xval, "R"), self.n)
        rho = np.append(xval[self.blocks["rho"]], 0.0)
        z = np.concatenate([[0.0], xval[self.blocks["z"]], [h]])
        return np.column_stack([rho, z])


def _blocks(sizes):
    blocks, start = {}, 0
    for name, size in sizes:
        blocks[name] = slice(start, start + size)
        start += size
    return blocks



@dataclass
class NLP:
    """A symbolic NLP with its bounds and its :class:`Layout`.

    Attributes
    ----------
    layout : Layout
        Block positions (``nlp.blocks``, ``nlp.profile(x)`` ... delegate to it).
    x, p, f, g : casadi.SX
        Decision vector, parameter vector, objective and constraints.
    lbx, ubx, lbg, ubg : numpy.ndarray
        Bounds.
    param_names : tuple of str
        Names of the entries of ``p``.
    terms : casadi.Function
        ``(x, p) -> (hertz, bulk, surface, adhesion)``.
    """

    layout: Layout
    x: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    param_names: tuple
    terms: ca.Function
    #: ``(f_rest, g_rest, area_weight)``: ``f`` and ``g`` without the profile sums
    #: (area and, with gravity, the first moment in ``f``, volume in ``g``), whose Hessian
    #: :mod:`~xec_nlp.transcribe.kernels` assembles, and ``d f / d free_area`` (and
    #: ``d f / d moment``, a second output, with gravity) as a Function of ``p`` (XEC
    #: only, and only when ``f`` is linear in those sums with such coefficients)
    hessian_split: tuple | None = None
    #: True when the energy terms are not the paper's (:mod:`xec_nlp.model.terms`)
    custom_terms: bool = False
    #: the elastic law, :func:`xec_nlp.model.terms.elastic_name`
    elastic: str = "hertz"
    #: ``x -> (exposed, meniscus, wetted)`` areas (meniscus transcription only)
    areas: ca.Function | None = None

    def __getattr__(self, name):  # kind, n, blocks, g_blocks, fractions, nx, scalar, profile
        if name in ("layout", "_derivatives", "_kkt_blocks", "_grad_f_expr", "hessian_split",
                    "areas"):
            raise AttributeError(name)
        return getattr(self.layout, name)

    def derivatives(self, hessian: str = "auto") -> dict:
        """``grad_f``, ``jac_g`` and ``hess_lag`` as CasADi Functions in ``nlpsol``'s own
        signature, differentiated block by block (built once per ``hessian`` mode).

        CasADi's automatic Jacobian of the whole ``g`` colours badly here (a
        dense row, the volume, meets dense columns, ``h`` and ``R``) and costs
        seconds at n = 400 and minutes at n = 1600; block by block each part
        colours well (measured: building a model at n = 1600 went from 32 s to 3 s).

        ``hessian`` (see :func:`kernels.hessian_mode`): ``"compiled"`` takes the
        profile sums' Hessian from the compiled segment kernels, ``"sx"`` the
        whole-profile SX graph, ``"auto"`` the first that is available.  The path
        taken is ``self.hessian_path[mode]``.
        """
        mode = kernels.hessian_mode(hessian)
        cache = self.__dict__.setdefault("_derivatives", {})
        if mode in cache:
            return cache[mode]
        x, p, g = self.x, self.p, self.g
        blocks = list(self.g_blocks.values())
        jac = ca.vertcat(*[ca.jacobian(g[sl], x) for sl in blocks])
        jac_g = ca.Function("jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
        grad_f = ca.Function("grad_f", [x, p], [self.f, self._grad_f_x], ["x", "p"],
                             ["f", "grad_f_x"])
        split = self.hessian_split
        compiled = (kernels.compiled_kernels(moment=split[2].n_out() > 1)
                    if mode != "sx" and split is not None else None)
        if mode == "compiled" and compiled is None:
            raise RuntimeError("hessian='compiled': the segment kernels could not be compiled "
                               "(no working C compiler; see the xec_nlp log)")
        f, g_hess = self.hessian_split[:2] if compiled is not None else (self.f, g)
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
        hess = lam_f * ca.hessian(f, x)[0]
        for sl in blocks:
            hess = hess + ca.hessian(ca.dot(lam_g[sl], g_hess[sl]), x)[0]
        names = (["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        hess_lag = ca.Function("hess_lag", [x, p, lam_f, lam_g], [ca.triu(hess)], *names)
        if compiled is not None:
            profile = kernels.profile_hessian(self.layout, self.hessian_split[2],
                                              self.g_blocks["volume"].start, compiled)
            X, P = ca.MX.sym("x", x.numel()), ca.MX.sym("p", p.numel())
            LF, LG = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
            hess_lag = ca.Function("hess_lag", [X, P, LF, LG],
                                   [hess_lag(X, P, LF, LG) + profile(X, P, LF, LG)], *names)
        self.__dict__.setdefault("hessian_path", {})[mode] = "compiled" if compiled else "sx"
        cache[mode] = {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess_lag}
        return cache[mode]

    @property
    def _grad_f_x(self) -> ca.SX:
        """``grad_x f`` as an SX expression, taken once (``nlpsol``'s gradient and the KKT
        blocks share it)."""
        if "_grad_f_expr" not in self.__dict__:
            self.__dict__["_grad_f_expr"] = ca.gradient(self.f, self.x)
        return self.__dict__["_grad_f_expr"]

    def kkt_blocks(self, hessian: str = "auto") -> ca.Function:
        """The blocks of the KKT system at a point, one Function (built once per
        ``hessian`` mode, from the same derivative Functions ``nlpsol`` is handed):
        ``(x, p, lam_g) -> (H, J, L_xp, g_p, g, grad_f, L_p)``: the Hessian of the
        Lagrangian ``L = f + lam_g^T g`` (both triangles) and the constraint Jacobian (both
        sparse), and, dense,
        ``d grad_x L / d p``, ``d g / d p``, ``g``, ``grad f`` and ``d L / d p``.  What
        the implicit-function derivatives of a solution need (:mod:`xec_nlp.solve.sensitivity`)
        and the landscape's queries (:mod:`xec_nlp.analyse.landscape`)."""
        cache = self.__dict__.setdefault("_kkt_blocks", {})
        mode = kernels.hessian_mode(hessian)
        if mode not in cache:
            der = self.derivatives(hessian)
            X, P = ca.MX.sym("x", self.x.numel()), ca.MX.sym("p", self.p.numel())
            LG = ca.MX.sym("lam_g", self.g.numel())
            g, J = der["jac_g"](X, P)
            f, grad_f = der["grad_f"](X, P)
            triu = der["hess_lag"](X, P, 1.0, LG)
            if ca.depends_on(self.g, self.p):
                grad_L = grad_f + ca.mtimes(J.T, LG)
                lag = f + ca.dot(LG, g)
                L_xp, g_p, L_p = ca.jacobian(grad_L, P), ca.jacobian(g, P), ca.jacobian(lag, P).T
            else:
                # constraints that do not see p (every transcription of the paper's terms):
                # d grad_x L / d p is d grad f / d p, taken on f's own graph (differentiating
                # the derivative Functions cost 0.27 s at n = 200, this 0.04 s)
                f_p = ca.Function("f_p", [self.x, self.p], [ca.jacobian(self._grad_f_x, self.p),
                                                            ca.gradient(self.f, self.p)])
                (L_xp, L_p), g_p = f_p(X, P), ca.MX(self.g.numel(), self.p.numel())
            outs = [triu + ca.triu(triu, False).T, J] + [ca.densify(o) for o in (
                L_xp, g_p, g, grad_f, L_p)]
            cache[mode] = ca.Function("kkt_blocks", [X, P, LG], outs, ["x", "p", "lam_g"],
                                      ["H", "J", "L_xp", "g_p", "g", "grad_f", "L_p"])
        return cache[mode]



def _bounds(layout, lower, upper, terms=None):
    """Variable bounds by block; ``terms`` add the upper bounds their domains need."""
    for name, value in _upper_bounds(terms).items():
        upper = {**upper, name: min(value, upper.get(name, np.inf))}
    lbx = np.full(layout.nx, -np.inf)
    ubx = np.full(layout.nx, np.inf)
    for name, sl in layout.blocks.items():
        lbx[sl] = lower.get(name, -np.inf)
        ubx[sl] = upper.get(name, np.inf)
    return lbx, ubx

