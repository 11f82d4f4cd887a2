"""The XEC model with the whole free surface meshed: the full-profile transcription.

Room: *transcription*.  This module turns parameters, geometry and energy into a
symbolic NLP (decision vector ``x``, parameters ``p``, objective ``f``,
constraints ``g`` and their bounds, in an :class:`~xec_nlp.transcribe.nlp.NLP`).
It never calls IPOPT; initial guesses and the map of a solution from one mesh to
another are in :mod:`xec_nlp.transcribe.starts`.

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

Area and volume are curvature-corrected (:func:`~xec_nlp.model.geometry.corrected_area_terms`):
each segment stands for the circular arc through its ends with the Menger
curvature of its vertices.  A profile lying on the cap therefore has the cap's
area and volume to ``O(l^4)``, so the arcs between vertices lie on the sphere
(no chord cuts into the cap) and the TEA state is feasible for XEC up to
``O(l^4)``: a plain polyline would miss the cap's volume by ``O(l^2)``, which a
large bulk modulus turns into a large spurious energy.

With ``b = inf`` there is no foot: the XEC problem *is* the TEA problem, and
:func:`xec_nlp.transcribe.cap.tea_problem` is used (no profile, no ``dV``, no bulk term).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..model import geometry
from ..model.geometry import SPHERE_VOLUME
from ..model.terms import GRAVITY_PARAMETERS, elastic_name, is_custom as _custom, reads_gravity
from ..model.terms import assemble as _term_expressions, model_terms
from ..model.params import whole_number
from .nlp import MAX_SEGMENTS, MAX_SEGMENTS_WHY, MIN_SEGMENTS, NLP, Layout, _blocks, _bounds


XEC_CONSTRAINTS = ("volume", "foot", "cap", "segments", "exclusion", "monotone")
XEC_INEQUALITIES = ("exclusion", "monotone")

#: the default grading of the mesh towards the contact line (:func:`mesh_fractions`): none.
#: A stiff sphere's foot is a thin ring at the contact line (4 % of the profile at k = 1e4,
#: 1 % at 1e5): 200 uniform segments give it 4 and 2 vertices, ``contact_power = 2`` 30 and
#: 20, and errors 50x smaller there (9e-6 against 4.6e-4 at k = 1e4); but near complete
#: wetting (w = 1.999, b/k = 1e5) its tiny first segments let cold solves at k >= 1e4 fold.
#: Where the foot is small the default solve takes the meniscus instead
#: (:mod:`xec_nlp.solve.auto_model`), which resolves it with all its segments.
DEFAULT_CONTACT_POWER = 1.0


def xec_layout(n: int, grading: float = 0.0, contact_power: float = DEFAULT_CONTACT_POWER) -> Layout:
    """Layout of the XEC problem with ``n`` segments (validates ``n``, ``grading`` and
    ``contact_power``)."""
    frac = mesh_fractions(n, grading, contact_power)
    n = int(n)
    blocks = _blocks([("rho", n), ("z", n - 1), ("h", 1), ("R", 1), ("a", 1), ("dV", 1)])
    sizes = {"volume": 1, "foot": 1, "cap": 1, "segments": n - 1, "exclusion": n, "monotone": n}
    return Layout("xec", n, blocks, _blocks([(name, sizes[name]) for name in XEC_CONSTRAINTS]),
                  frac, float(grading), float(contact_power))



def mesh_fractions(n: int, grading: float = 0.0,
                   contact_power: float = DEFAULT_CONTACT_POWER) -> np.ndarray:
    """Fixed fractions ``f_i`` of the profile length per segment (sum 1).

    ``contact_power = p`` puts the vertices at ``s_j = (j/n)^p`` of the length, from
    the contact line to the top: ``p = 1`` (the default) is uniform, ``p = 2`` gives
    the contact line's region ``sqrt`` of its share of the vertices (the first 1 % of
    the profile gets 10 % of them), where a stiff sphere's foot is (see
    :data:`DEFAULT_CONTACT_POWER`).  ``grading = g > 0``
    multiplies the segments by weights growing linearly from ``1`` to ``1 + g`` (relative)
    from the contact line to the top (``g = 0``: none).
    """
    whole_number("n", n, MIN_SEGMENTS, MAX_SEGMENTS, MAX_SEGMENTS_WHY)
    if not (np.isfinite(grading) and 0.0 <= grading <= 20.0):
        raise ValueError(f"grading = {grading} must lie in [0, 20]")
    if not (isinstance(contact_power, (int, float)) and 1.0 <= contact_power <= 3.0):
        raise ValueError(f"contact_power = {contact_power!r} must lie in [1, 3] (1: uniform)")
    n = int(n)
    fractions = np.diff((np.arange(n + 1) / n) ** float(contact_power))
    weights = fractions * (1.0 + grading * (np.arange(n) + 0.5) / n)
    return weights / weights.sum()



def xec_problem(n: int = 200, grading: float = 0.0, terms=None,
                contact_power: float = DEFAULT_CONTACT_POWER) -> NLP:
    """The XEC model discretised with ``n`` profile segments (see module docs and
    :func:`mesh_fractions`); ``terms``: the energy terms (default the paper's,
    :mod:`xec_nlp.model.terms`)."""
    layout = xec_layout(n, grading, contact_power)
    n, frac = layout.n, layout.fractions
    rho_free = ca.SX.sym("rho", n)
    z_free = ca.SX.sym("z", n - 1)
    h, R, a, dV = (ca.SX.sym(name) for name in ("h", "R", "a", "dV"))
    names_p = ("k", "w", "s", "b") + (GRAVITY_PARAMETERS if reads_gravity(terms) else ())
    psym = {name: ca.SX.sym(name) for name in names_p}

    rho = ca.vertcat(rho_free, 0.0)
    z = ca.vertcat(0.0, z_free, h)
    rho0_sq = rho[0] ** 2
    free_area = 2.0 * math.pi * ca.sum1(geometry.corrected_area_terms(rho, z))
    # the terms see the free area (and the first moment) as symbols first: if the energy
    # is linear in them with coefficients of p alone, its Hessian can come from kernels.py
    area, moment = ca.SX.sym("free_area"), ca.SX.sym("moment")
    gravity = any("moment" in term.needs for term in model_terms(terms))
    names, exprs = _term_expressions(terms, psym,
                                     {"a": a, "h": h, "R": R, "dV": dV, "rho0_sq": rho0_sq,
                                      "free_area": area, "moment": moment,
                                      "cap_moment": geometry.cap_moment(h, R)})
    f_area = sum(exprs[1:], exprs[0])
    sums, values = [area], [free_area]
    if gravity:
        sums.append(moment)
        values.append(math.pi * ca.sum1(geometry.corrected_moment_terms(rho, z)))
    weights = [ca.jacobian(f_area, sym) for sym in sums]
    terms_out = ca.substitute(exprs, sums, values)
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
    p = ca.vertcat(*[psym[name] for name in names_p])
    lbx, ubx = _bounds(layout, dict.fromkeys(layout.blocks, 0.0), {}, terms)
    split = None
    if not any(ca.depends_on(weight, ca.vertcat(*sums, x)) for weight in weights):
        # the same without the profile sums (their Hessian comes from kernels.py)
        f_rest = ca.substitute(f_area, ca.vertcat(*sums), ca.DM.zeros(len(sums)))
        g_rest = ca.vertcat(*[g[name] if name != "volume" else ca.SX(-1.0)
                              for name in XEC_CONSTRAINTS])
        split = (f_rest, g_rest, ca.Function("area_weight", [p], weights))
    return NLP(
        layout=layout, x=x, p=p, f=ca.substitute([f_area], sums, values)[0],
        g=ca.vertcat(*[g[name] for name in XEC_CONSTRAINTS]),
        lbx=lbx, ubx=ubx, lbg=np.zeros(layout.ng), ubg=ubg, param_names=names_p,
        terms=ca.Function("xec_terms", [x, p], terms_out, ["x", "p"], names),
        hessian_split=split, custom_terms=_custom(terms), elastic=elastic_name(terms),
    )

