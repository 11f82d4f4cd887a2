"""Assembly of the TEA and XEC nonlinear programs.

Room: *problem*.  This module turns parameters, geometry and energy into a
symbolic NLP (decision vector ``x``, parameters ``p``, objective ``f``,
constraints ``g`` and their bounds).  It never calls IPOPT; initial guesses and
the map of a solution from one mesh to another are in :mod:`xec_nlp.starts`.

XEC discretisation (``n`` segments, vertices ``i = 0 .. n``)
--------------------------------------------------------------
Decision variables, all CasADi symbols:

* ``rho_0 .. rho_{n-1}`` and ``z_1 .. z_{n-1}``: the profile vertices.  The
  contact vertex has ``z_0 = 0`` and the top vertex is ``(0, h)``, so neither
  is a variable (a top vertex with its own exclusion constraint would be
  identically active, parallel to ``z_n = h``, and break LICQ).
* ``h`` (cap height), ``R`` (cap radius), ``a`` (cap contact radius, with
  ``a^2 = 2 R h - h^2`` as a constraint: the Hertz term ``a^5`` is then a
  polynomial, where ``(2 R h - h^2)^{5/2}`` is NaN for any iterate with
  ``h > 2 R``) and ``dV`` (foot volume).

Constraints:

* total volume ``= 4 pi / 3``;
* foot volume: ``pi h^2 (3R - h) / 3 + dV = 4 pi / 3``;
* ``a^2 = 2 R h - h^2``;
* consecutive segments have the lengths the mesh prescribes (uniform by
  default, ``l_i / f_i = l_{i+1} / f_{i+1}``): this removes the sliding of
  vertices along the profile, an exact degeneracy of the continuum problem,
  keeps every segment short and forbids needles on the axis;
* exclusion at every free vertex, ``|X_i - X0|^2 >= R^2``;
* ``z_{i+1} >= z_i``: the paper's profile is a graph ``rho(z)``.  This also
  removes the spurious branch ``h -> 0`` in which the profile dives back down
  to a vanishing cap on the axis.

Area and volume are curvature-corrected (:func:`geometry.corrected_area_terms`):
each segment stands for the circular arc through its ends with the Menger
curvature of its vertices.  A profile lying on the cap therefore has the cap's
area and volume to ``O(l^4)``, so the arcs between vertices lie on the sphere
(no chord cuts into the cap) and the TEA state is feasible for XEC up to
``O(l^4)``: a plain polyline would miss the cap's volume by ``O(l^2)``, which a
large bulk modulus turns into a large spurious energy.

With ``b = inf`` there is no foot: the XEC problem *is* the TEA problem, and
:func:`tea_problem` is used (no profile, no ``dV``, no bulk term).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import geometry
from .terms import assemble as _term_expressions, elastic_name, is_custom as _custom
from .terms import upper_bounds as _upper_bounds
from .geometry import SPHERE_VOLUME

MIN_SEGMENTS = 8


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
    grading : float
        The mesh grading that made ``fractions``.
    """

    kind: str
    n: int
    blocks: dict
    g_blocks: dict
    fractions: np.ndarray | None = None
    grading: float = 0.0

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


def tea_layout(n_profile: int = 200) -> Layout:
    return Layout("tea", int(n_profile), _blocks([("h", 1), ("R", 1), ("a", 1)]),
                  _blocks([("volume", 1), ("cap", 1)]))


XEC_CONSTRAINTS = ("volume", "foot", "cap", "segments", "exclusion", "monotone")
XEC_INEQUALITIES = ("exclusion", "monotone")


def xec_layout(n: int, grading: float = 0.0) -> Layout:
    """Layout of the XEC problem with ``n`` segments (validates ``n`` and ``grading``)."""
    frac = mesh_fractions(n, grading)
    n = int(n)
    blocks = _blocks([("rho", n), ("z", n - 1), ("h", 1), ("R", 1), ("a", 1), ("dV", 1)])
    sizes = {"volume": 1, "foot": 1, "cap": 1, "segments": n - 1, "exclusion": n, "monotone": n}
    return Layout("xec", n, blocks, _blocks([(name, sizes[name]) for name in XEC_CONSTRAINTS]),
                  frac, float(grading))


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
    #: (area in ``f``, volume in ``g``), whose Hessian :mod:`~xec_nlp.kernels`
    #: assembles, and ``d f / d free_area`` as a Function of ``p`` (XEC only, and
    #: only when ``f`` is linear in the free area with such a coefficient)
    hessian_split: tuple | None = None
    #: True when the energy terms are not the paper's (:mod:`xec_nlp.terms`)
    custom_terms: bool = False
    #: the elastic law, :func:`xec_nlp.terms.elastic_name`
    elastic: str = "hertz"
    #: ``x -> (exposed, meniscus, wetted)`` areas (meniscus transcription only)
    areas: ca.Function | None = None

    def __getattr__(self, name):  # kind, n, blocks, g_blocks, fractions, nx, scalar, profile
        if name in ("layout", "_derivatives", "hessian_split", "areas"):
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
        from . import kernels
        mode = kernels.hessian_mode(hessian)
        cache = self.__dict__.setdefault("_derivatives", {})
        if mode in cache:
            return cache[mode]
        x, p, g = self.x, self.p, self.g
        blocks = list(self.g_blocks.values())
        jac = ca.vertcat(*[ca.jacobian(g[sl], x) for sl in blocks])
        jac_g = ca.Function("jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
        grad_f = ca.Function("grad_f", [x, p], [self.f, ca.gradient(self.f, x)], ["x", "p"],
                             ["f", "grad_f_x"])
        compiled = (kernels.compiled_kernels()
                    if mode != "sx" and self.hessian_split is not None else None)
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


def tea_problem(n_profile: int = 200, terms=None) -> NLP:
    """The TEA model: a spherical cap ``(h, R)`` of the undeformed volume.

    ``n_profile`` only sets how many points of the cap outline a solution
    reports; it does not enter the NLP (three variables, two constraints).
    ``terms`` (default the paper's, :mod:`xec_nlp.terms`): terms that need the
    foot volume vanish here (no foot) and are reported as 0.
    """
    layout = tea_layout(n_profile)
    h, R, a = ca.SX.sym("h"), ca.SX.sym("R"), ca.SX.sym("a")
    k, w, s = ca.SX.sym("k"), ca.SX.sym("w"), ca.SX.sym("s")
    x = ca.vertcat(h, R, a)
    p = ca.vertcat(k, w, s)
    quantities = {"a": a, "h": h, "R": R, "dV": ca.SX(0.0), "rho0_sq": a**2,
                  "free_area": geometry.cap_lateral_area(h, R)}
    names, exprs = _term_expressions(terms, {"k": k, "w": w, "s": s}, quantities, skip_foot=True)
    g = ca.vertcat(
        geometry.cap_volume(h, R) / SPHERE_VOLUME - 1.0,
        a**2 - geometry.cap_contact_radius_sq(h, R),
    )
    lbx, ubx = _bounds(layout, {"h": 0.0, "R": 0.0, "a": 0.0}, {"h": 2.0}, terms)
    return NLP(
        layout=layout, x=x, p=p, f=sum(exprs[1:], exprs[0]), g=g,
        lbx=lbx, ubx=ubx, lbg=np.zeros(2), ubg=np.zeros(2), param_names=("k", "w", "s"),
        terms=ca.Function("tea_terms", [x, p], exprs, ["x", "p"], names),
        custom_terms=_custom(terms), elastic=elastic_name(terms),
    )


def mesh_fractions(n: int, grading: float = 0.0) -> np.ndarray:
    """Fixed fractions ``f_i`` of the profile length per segment (sum 1).

    ``grading = 0`` is a uniform mesh.  ``grading = g > 0`` makes segments near the
    contact line (the foot) shorter: ``f_i`` grows linearly from ``1`` to ``1 + g``
    (relative) from the contact line to the top.
    """
    if int(n) != n or n < MIN_SEGMENTS:
        raise ValueError(f"n = {n} profile segments: use a whole number n >= {MIN_SEGMENTS}")
    if not (np.isfinite(grading) and 0.0 <= grading <= 20.0):
        raise ValueError(f"grading = {grading} must lie in [0, 20]")
    n = int(n)
    weights = 1.0 + grading * (np.arange(n) + 0.5) / n
    return weights / weights.sum()


def xec_problem(n: int = 200, grading: float = 0.0, terms=None) -> NLP:
    """The XEC model discretised with ``n`` profile segments (see module docs);
    ``terms``: the energy terms (default the paper's, :mod:`xec_nlp.terms`)."""
    layout = xec_layout(n, grading)
    n, frac = layout.n, layout.fractions
    rho_free = ca.SX.sym("rho", n)
    z_free = ca.SX.sym("z", n - 1)
    h, R, a, dV = (ca.SX.sym(name) for name in ("h", "R", "a", "dV"))
    k, w, s, b = (ca.SX.sym(name) for name in ("k", "w", "s", "b"))

    rho = ca.vertcat(rho_free, 0.0)
    z = ca.vertcat(0.0, z_free, h)
    rho0_sq = rho[0] ** 2
    free_area = 2.0 * math.pi * ca.sum1(geometry.corrected_area_terms(rho, z))
    # the terms see the free area as a symbol first: if the energy is linear in it
    # with a coefficient of p alone, its Hessian can come from kernels.py
    area = ca.SX.sym("free_area")
    names, exprs = _term_expressions(terms, {"k": k, "w": w, "s": s, "b": b},
                                     {"a": a, "h": h, "R": R, "dV": dV, "rho0_sq": rho0_sq,
                                      "free_area": area})
    f_area = sum(exprs[1:], exprs[0])
    weight = ca.jacobian(f_area, area)
    terms_out = ca.substitute(exprs, [area], [free_area])
    volume = math.pi * ca.sum1(geometry.corrected_volume_terms(rho, z))
    # segment lengths relative to their mesh fraction; times n for an O(1) Jacobian
    rel_sq = geometry.segment_lengths_sq(rho, z) * ca.DM((1.0 / (n * frac)) ** 2)
    c = geometry.cap_center_height(h, R)
    g = {
        "volume": volume / SPHERE_VOLUME - 1.0,
        "foot": (geometry.cap_volume(h, R) + dV) / SPHERE_VOLUME - 1.0,
        "cap": a**2 - geometry.cap_contact_radius_sq(h, R),
        "segments": n * (rel_sq[1:] - rel_sq[:-1]),
        "exclusion": rho_free**2 + (z[:-1] - c) ** 2 - R**2,
        "monotone": z[1:] - z[:-1],
    }
    ubg = np.zeros(layout.ng)
    for name in XEC_INEQUALITIES:
        ubg[layout.g_blocks[name]] = np.inf
    x = ca.vertcat(rho_free, z_free, h, R, a, dV)
    p = ca.vertcat(k, w, s, b)
    lbx, ubx = _bounds(layout, dict.fromkeys(layout.blocks, 0.0), {}, terms)
    split = None
    if not ca.depends_on(weight, ca.vertcat(area, x)):
        # the same without the profile sums (their Hessian comes from kernels.py)
        f_rest = ca.substitute(f_area, area, ca.SX(0.0))
        g_rest = ca.vertcat(*[g[name] if name != "volume" else ca.SX(-1.0)
                              for name in XEC_CONSTRAINTS])
        split = (f_rest, g_rest, ca.Function("area_weight", [p], [weight]))
    return NLP(
        layout=layout, x=x, p=p, f=ca.substitute(f_area, area, free_area),
        g=ca.vertcat(*[g[name] for name in XEC_CONSTRAINTS]),
        lbx=lbx, ubx=ubx, lbg=np.zeros(layout.ng), ubg=ubg, param_names=("k", "w", "s", "b"),
        terms=ca.Function("xec_terms", [x, p], terms_out, ["x", "p"], names),
        hessian_split=split, custom_terms=_custom(terms), elastic=elastic_name(terms),
    )
