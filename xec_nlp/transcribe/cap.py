"""The TEA model as an NLP: a spherical cap of the undeformed volume, no profile.

Room: *transcription*.  Three variables ``(h, R, a)``, two constraints (volume,
``a^2 = 2 R h - h^2``).  With ``b = inf`` there is no foot and the XEC problem
*is* this one.  The closed-form solution on the volume manifold, which needs no
NLP at all, is :mod:`xec_nlp.solve.manifold`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model import geometry
from ..model.geometry import SPHERE_VOLUME
from ..model.terms import GRAVITY_PARAMETERS, elastic_name, is_custom as _custom, reads_gravity
from ..model.terms import assemble as _term_expressions
from .nlp import NLP, Layout, _blocks, _bounds


def tea_layout(n_profile: int = 200) -> Layout:
    return Layout("tea", int(n_profile), _blocks([("h", 1), ("R", 1), ("a", 1)]),
                  _blocks([("volume", 1), ("cap", 1)]))



def tea_problem(n_profile: int = 200, terms=None) -> NLP:
    """The TEA model: a spherical cap ``(h, R)`` of the undeformed volume.

    ``n_profile`` only sets how many points of the cap outline a solution
    reports; it does not enter the NLP (three variables, two constraints).
    ``terms`` (default the paper's, :mod:`xec_nlp.model.terms`): terms that need the
    foot volume vanish here (no foot) and are reported as 0.  With gravity
    (:data:`xec_nlp.model.terms.GRAVITY`) ``p`` ends in ``bond, bond_fluid`` and the
    body's moment is the cap's own, ``pi h^3 (4R - h) / 12`` (``bond_fluid`` has no foot
    to weigh).
    """
    layout = tea_layout(n_profile)
    h, R, a = ca.SX.sym("h"), ca.SX.sym("R"), ca.SX.sym("a")
    names_p = ("k", "w", "s") + (GRAVITY_PARAMETERS if reads_gravity(terms) else ())
    psym = {name: ca.SX.sym(name) for name in names_p}
    x = ca.vertcat(h, R, a)
    p = ca.vertcat(*[psym[name] for name in names_p])
    moment = geometry.cap_moment(h, R)
    quantities = {"a": a, "h": h, "R": R, "dV": ca.SX(0.0), "rho0_sq": a**2,
                  "free_area": geometry.cap_lateral_area(h, R), "moment": moment,
                  "cap_moment": moment}
    names, exprs = _term_expressions(terms, psym, quantities, skip_foot=True)
    g = ca.vertcat(
        geometry.cap_volume(h, R) / SPHERE_VOLUME - 1.0,
        a**2 - geometry.cap_contact_radius_sq(h, R),
    )
    lbx, ubx = _bounds(layout, {"h": 0.0, "R": 0.0, "a": 0.0}, {"h": 2.0}, terms)
    return NLP(
        layout=layout, x=x, p=p, f=sum(exprs[1:], exprs[0]), g=g,
        lbx=lbx, ubx=ubx, lbg=np.zeros(2), ubg=np.zeros(2), param_names=names_p,
        terms=ca.Function("tea_terms", [x, p], exprs, ["x", "p"], names),
        custom_terms=_custom(terms), elastic=elastic_name(terms),
    )

