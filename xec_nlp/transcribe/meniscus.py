"""The XEC model with only the foot meshed: the detach point is a variable.

Room: *transcription* (a second transcription of the same energy; never calls IPOPT).

The full-profile transcription (:func:`xec_nlp.transcribe.profile.xec_problem`) meshes the
whole free surface from the contact line to the top, most of it lying on the
cap's sphere.  Here the mesh covers only the meniscus, from the contact line
``(rho_0, 0)`` to the *detach point* ``D`` where it leaves the sphere, at polar
angle ``phi_d`` from the top: ``D = (R sin phi_d, c + R cos phi_d)``,
``c = h - R``.  Above ``D`` the exposed cap is exact (a spherical zone of area
``2 pi R^2 (1 - cos phi_d)``), so at large ``k``, where the foot is small, every
segment goes where the geometry changes.

Variables: ``rho_0 .. rho_{n-1}``, ``z_1 .. z_{n-1}`` (vertex ``n`` is ``D``),
``phi_d``, ``h``, ``R``, ``a``, ``dV``.  Constraints: the foot volume
``dV`` equals the volume between the meniscus and the sphere (the meniscus's
volume of revolution over ``z in [0, z_D]`` minus the sphere's); cap volume
plus foot is the sphere's; ``a^2 = 2 R h - h^2``; equal segment lengths;
exclusion ``|X - X0|^2 >= R^2`` at vertices ``0 .. n - 1`` and at the middle of
every segment's arc (without the latter the last arc, curved like the
meniscus, could run inside the cap between two vertices on its sphere: a
spurious minimum 5e-6 below the continuum one); ``z`` monotone up to ``D``.
Area and volume are curvature-corrected as in the full profile, with the
curvature at ``D`` taken from its neighbour (``end="free"``).

The energy terms are those of :mod:`xec_nlp.model.terms` with
``free_area = meniscus area + exposed cap``; with gravity the body's first moment is
the meniscus's (curvature-corrected, up to ``D``) plus the cap's ball above ``D``
(closed form, :func:`xec_nlp.model.geometry.ball_moment_below`).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..model import geometry
from ..model.geometry import SPHERE_VOLUME
from ..model.terms import GRAVITY_PARAMETERS, SPLIT_TERMS, assemble as _term_expressions
from ..model.terms import elastic_name, model_terms, reads_gravity, without_gravity
from ..model.terms import is_custom as _custom
from .nlp import NLP, Layout, _blocks, _bounds
from .profile import mesh_fractions
from .starts import node_positions

CONSTRAINTS = ("foot", "dv", "cap", "segments", "exclusion", "arcs", "monotone")
INEQUALITIES = ("exclusion", "arcs", "monotone")


def meniscus_layout(n: int) -> Layout:
    """Layout of the meniscus transcription with ``n`` segments."""
    frac = mesh_fractions(n, contact_power=1.0)       # the foot alone: uniform
    n = int(n)
    blocks = _blocks([("rho", n), ("z", n - 1), ("phi", 1), ("h", 1), ("R", 1), ("a", 1),
                      ("dV", 1)])
    sizes = {"foot": 1, "dv": 1, "cap": 1, "segments": n - 1, "exclusion": n, "arcs": n,
             "monotone": n}
    return Layout("meniscus", n, blocks, _blocks([(c, sizes[c]) for c in CONSTRAINTS]), frac)


def detach_point(h, R, phi):
    """``(rho, z)`` of the point at polar angle ``phi`` (from the top) on the cap's sphere."""
    c = h - R
    sin, cos = (ca.sin, ca.cos) if isinstance(phi, (ca.SX, ca.MX)) else (math.sin, math.cos)
    return R * sin(phi), c + R * cos(phi)


def sphere_volume_below(h, R, z_top):
    """Volume of the cap's ball between ``z = 0`` and ``z = z_top`` (a slab of revolution)."""
    c = h - R
    return math.pi * (R**2 * z_top - ((z_top - c) ** 3 - (-c) ** 3) / 3.0)


def meniscus_problem(n: int = 100, terms=None, split: bool = False) -> NLP:
    """The XEC model with ``n`` segments on the meniscus only (see module docs).

    ``split``: the parameter vector carries ``s_gel, w_gel, s_gf`` too and the
    terms default to :data:`xec_nlp.model.terms.SPLIT_TERMS`.
    """
    layout = meniscus_layout(n)
    n = layout.n
    rho_free, z_free = ca.SX.sym("rho", n), ca.SX.sym("z", n - 1)
    phi, h, R, a, dV = (ca.SX.sym(name) for name in ("phi", "h", "R", "a", "dV"))
    if split and terms is None:
        terms = SPLIT_TERMS
    names_p = (("k", "w", "s", "b") + (("s_gel", "w_gel", "s_gf") if split else ())
               + (GRAVITY_PARAMETERS if reads_gravity(terms) else ()))
    psym = {name: ca.SX.sym(name) for name in names_p}
    rho_d, z_d = detach_point(h, R, phi)
    rho = ca.vertcat(rho_free, rho_d)
    z = ca.vertcat(0.0, z_free, z_d)
    meniscus_area = 2.0 * math.pi * ca.sum1(geometry.corrected_area_terms(rho, z, end="free"))
    exposed = 2.0 * math.pi * R**2 * (1.0 - ca.cos(phi))
    under = math.pi * ca.sum1(geometry.corrected_volume_terms(rho, z, end="free"))
    foot = under - sphere_volume_below(h, R, z_d)
    wetted = 2.0 * math.pi * R * h - exposed          # the cap's zone under the foot
    quantities = {"a": a, "h": h, "R": R, "dV": dV, "rho0_sq": rho[0] ** 2,
                  "free_area": meniscus_area + exposed, "exposed": exposed,
                  "meniscus": meniscus_area, "wetted": wetted}
    if any("moment" in term.needs for term in model_terms(terms)):
        # the body: under the meniscus up to D, then the cap's ball above D
        cap_moment = geometry.cap_moment(h, R)
        quantities["cap_moment"] = cap_moment
        under_moment = math.pi * ca.sum1(geometry.corrected_moment_terms(rho, z, end="free"))
        quantities["moment"] = under_moment + cap_moment - geometry.ball_moment_below(h, R, z_d)
    names, exprs = _term_expressions(terms, psym, quantities)
    c = h - R
    rel_sq = geometry.segment_lengths_sq(rho, z) * ca.DM((1.0 / (n * layout.fractions)) ** 2)
    # the middle of each segment's arc (chord middle plus the sagitta kappa l^2 / 8 along
    # the outward normal) stays outside the sphere too: vertices alone would let the last
    # arc, curved like the meniscus, run inside the cap between two points on it
    dz_seg, _, seg, kappa, _ = geometry._segment_terms(rho, z, end="free")
    drho = rho[1:] - rho[:-1]
    mid_rho = 0.5 * (rho[1:] + rho[:-1]) + kappa * seg / 8.0 * dz_seg
    mid_z = 0.5 * (z[1:] + z[:-1]) - kappa * seg / 8.0 * drho
    g = {
        "foot": (geometry.cap_volume(h, R) + dV) / SPHERE_VOLUME - 1.0,
        "dv": (dV - foot) / SPHERE_VOLUME,
        "cap": a**2 - geometry.cap_contact_radius_sq(h, R),
        "segments": n * (rel_sq[1:] - rel_sq[:-1]),
        "exclusion": rho_free**2 + (z[:-1] - c) ** 2 - R**2,
        "arcs": mid_rho**2 + (mid_z - c) ** 2 - R**2,
        "monotone": z[1:] - z[:-1],
    }
    ubg = np.zeros(layout.ng)
    for name in INEQUALITIES:
        ubg[layout.g_blocks[name]] = np.inf
    x = ca.vertcat(rho_free, z_free, phi, h, R, a, dV)
    p = ca.vertcat(*[psym[name] for name in names_p])
    areas = ca.Function("meniscus_areas", [x], [exposed, meniscus_area, wetted])
    lbx, ubx = _bounds(layout, dict.fromkeys(layout.blocks, 0.0), {"phi": math.pi}, terms)
    return NLP(
        layout=layout, x=x, p=p, f=sum(exprs[1:], exprs[0]),
        g=ca.vertcat(*[g[name] for name in CONSTRAINTS]),
        lbx=lbx, ubx=ubx, lbg=np.zeros(layout.ng), ubg=ubg, param_names=names_p,
        terms=ca.Function("meniscus_terms", [x, p], exprs, ["x", "p"], names),
        custom_terms=_custom(terms) and not (split and without_gravity(terms) == SPLIT_TERMS),
        elastic=elastic_name(terms),
        areas=areas,
    )


def full_profile(layout: Layout, x, cap_points: int = 100) -> np.ndarray:
    """The whole free surface of a meniscus solution: its ``n + 1`` vertices, then
    the exposed cap from ``D`` to the top ``(0, h)`` (``cap_points`` more points)."""
    x = np.asarray(x, dtype=float).ravel()
    h, R, phi = (layout.scalar(x, name) for name in ("h", "R", "phi"))
    rho_d, z_d = detach_point(h, R, phi)
    men = np.column_stack([np.append(x[layout.blocks["rho"]], rho_d),
                           np.concatenate([[0.0], x[layout.blocks["z"]], [z_d]])])
    ang = np.linspace(phi, 0.0, cap_points + 1)[1:]
    cap = np.column_stack([R * np.sin(ang), (h - R) + R * np.cos(ang)])
    return np.vstack([men, cap])


def guess_from_profile(layout: Layout, profile, h, R, a, dV, rel_tol=1e-6):
    """A start for the meniscus problem from a full-profile solution.

    The detach point is the first vertex (from the contact line) on the cap's
    sphere, to ``rel_tol``; the meniscus up to it is resampled at the mesh's
    equal arclengths.
    """
    prof = np.asarray(profile, dtype=float)
    c = h - R
    gap = np.hypot(prof[:, 0], prof[:, 1] - c) / R - 1.0
    on = np.flatnonzero(gap[1:] < rel_tol) + 1
    j = int(on[0]) if on.size else len(prof) - 1
    j = max(j, 2)
    men = prof[: j + 1]
    phi = math.atan2(men[-1, 0], men[-1, 1] - c)
    rho_d, z_d = detach_point(h, R, phi)
    men = men.copy()
    men[-1] = (rho_d, z_d)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(men, axis=0).T))])
    nodes = node_positions(layout.fractions) * arc[-1]
    rho = np.interp(nodes, arc, men[:, 0])
    z = np.maximum.accumulate(np.clip(np.interp(nodes, arc, men[:, 1]), 0.0, z_d))
    return _pack(layout, rho, z, phi=phi, h=h, R=R, a=a, dV=dV)


def _pack(layout: Layout, rho, z, **scalars) -> np.ndarray:
    """The decision vector from the ``n + 1`` vertices (the fixed ones dropped) and scalars."""
    x = np.zeros(layout.nx)
    x[layout.blocks["rho"]] = rho[:-1]
    x[layout.blocks["z"]] = z[1:-1]
    for name, value in scalars.items():
        x[layout.blocks[name]] = value
    return x


def transfer(coarse: Layout, x_coarse, lam_g_coarse, fine: Layout):
    """A meniscus solution moved to another mesh (mesh sequencing): vertices
    interpolated at the fine mesh's arclength fractions, scalars and the
    multipliers of the scalar constraints kept, the per-vertex multipliers
    (exclusion, arcs) interpolated and rescaled by the segment count.

    Returns
    -------
    x0, lam_g0 : numpy.ndarray
    """
    x_coarse = np.asarray(x_coarse, dtype=float).ravel()
    lam = np.asarray(lam_g_coarse, dtype=float).ravel()
    prof = full_profile(coarse, x_coarse, cap_points=0)
    s_c, s_f = node_positions(coarse.fractions), node_positions(fine.fractions)
    rho = np.interp(s_f, s_c, prof[:, 0])
    z = np.maximum.accumulate(np.interp(s_f, s_c, prof[:, 1]))
    x0 = _pack(fine, rho, z, **{name: coarse.scalar(x_coarse, name)
                                for name in ("phi", "h", "R", "a", "dV")})
    lam0 = np.zeros(fine.ng)
    for name in ("foot", "dv", "cap"):
        lam0[fine.g_blocks[name]] = lam[coarse.g_blocks[name]]
    scale = coarse.n / fine.n
    lam0[fine.g_blocks["exclusion"]] = np.interp(s_f[:-1], s_c[:-1],
                                                 lam[coarse.g_blocks["exclusion"]]) * scale
    mid_c, mid_f = 0.5 * (s_c[1:] + s_c[:-1]), 0.5 * (s_f[1:] + s_f[:-1])
    lam0[fine.g_blocks["arcs"]] = np.interp(mid_f, mid_c, lam[coarse.g_blocks["arcs"]]) * scale
    return x0, lam0
