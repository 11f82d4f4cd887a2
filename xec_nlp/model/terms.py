"""Energy terms as parts a problem assembles.  Room: *model* (the energy side; CasADi expressions, never a solver).

A :class:`Term` declares the parameters it reads (names in ``p``: ``k, w, s,
b``), the geometric quantities it needs from a transcription and its
expression; :mod:`xec_nlp.transcribe.profile` sums the terms of a model over whatever
transcription it builds.  The quantities a transcription provides:

==============  ===============================================================
``a``           cap contact radius [R0]
``h``, ``R``    cap height and cap radius [R0]
``dV``          foot volume [R0^3] (0 for TEA)
``rho0_sq``     squared radius of the whole wetted disc [R0^2]
``free_area``   area of the free surface (foot and exposed cap) [R0^2]
``exposed``     area of the cap above the detach point [R0^2] (meniscus only)
``meniscus``    area of the meniscus, the foot's free surface [R0^2] (meniscus only)
``wetted``      area of the cap under the foot [R0^2] (meniscus only)
``moment``      first moment ``int z dV`` of the whole body, gel and foot [R0^4]
``cap_moment``  first moment of the gel cap, ``pi h^3 (4R - h) / 12`` [R0^4]
==============  ===============================================================

Gravity (:data:`GRAVITY`, parameters ``bond`` and ``bond_fluid``) is not one of the
default terms: a model gains it (:func:`with_gravity`) when a solve asks for a Bond
number other than 0, so solves without gravity run on the NLP they always had.

The default model is :data:`DEFAULT_TERMS` (the paper's four terms, the
expressions of :mod:`xec_nlp.model.energy`).  A different elastic law is
:func:`elastic_law` (a CasADi expression in ``a, h, R, k``); any other term is
a :class:`Term` passed to ``XECModel(terms=...)`` / ``TEAModel(terms=...)``,
with no edit of the solver.  A term's constants are part of the model's
structure (a new value builds a new model); its parameters come from ``p``.
Terms are reported in ``Solution.terms`` by name; the elastic term keeps the
name ``"hertz"`` whatever its law, so tables keep their columns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca

from . import energy

QUANTITIES = ("a", "h", "R", "dV", "rho0_sq", "free_area", "exposed", "meniscus", "wetted",
              "moment", "cap_moment")
PARAMETERS = ("k", "w", "s", "b", "s_gel", "w_gel", "s_gf", "bond", "bond_fluid")
#: the parameters of gravity, appended to a problem's ``p`` when its terms read them
GRAVITY_PARAMETERS = ("bond", "bond_fluid")
#: quantities every transcription keeps as variables (so a term may bound them)
CAP_VARIABLES = ("a", "h", "R")


@dataclass(frozen=True, eq=False)
class Term:
    """One energy term.

    Parameters
    ----------
    name : str
        Its key in ``Solution.terms`` (``"hertz"``, ``"bulk"``, ``"surface"``,
        ``"adhesion"`` for the paper's; anything else for a new one).
    params : tuple of str
        Parameters it reads, from :data:`PARAMETERS`.
    needs : tuple of str
        Quantities it needs, from :data:`QUANTITIES`.
    expression : callable
        ``expression(p, q) -> casadi.SX``: ``p`` and ``q`` map the names above
        to CasADi symbols or expressions; energy in ``gamma R0^2``.
    upper : dict, optional
        Upper bounds the term's domain puts on the cap variables
        (``{"a": 1.0}``: defined for ``a < 1`` only); a problem bounds those
        variables, so IPOPT never evaluates the term outside (its iterates stay
        strictly inside bounds).
    """

    name: str
    params: tuple
    needs: tuple
    expression: Callable
    upper: dict | None = None

    def __post_init__(self):
        bad = [x for x in self.params if x not in PARAMETERS]
        if bad:
            raise ValueError(f"term {self.name!r}: unknown parameters {bad}; use {PARAMETERS}")
        bad = [x for x in self.needs if x not in QUANTITIES]
        if bad:
            raise ValueError(f"term {self.name!r}: unknown quantities {bad}; use {QUANTITIES}")
        bad = [x for x in (self.upper or {}) if x not in CAP_VARIABLES]
        if bad:
            raise ValueError(f"term {self.name!r}: bounds on {bad}; only {CAP_VARIABLES} can be bounded")
        if not callable(self.expression):
            raise ValueError(f"term {self.name!r}: expression must be callable (p, q) -> SX")

    def __call__(self, p: dict, q: dict):
        return self.expression({x: p[x] for x in self.params}, {x: q[x] for x in self.needs})


HERTZ = Term("hertz", ("k",), ("a",), lambda p, q: energy.hertz(p["k"], q["a"]))
BULK = Term("bulk", ("b",), ("dV",), lambda p, q: energy.bulk(p["b"], q["dV"]))
SURFACE = Term("surface", ("s",), ("free_area", "rho0_sq"),
               lambda p, q: energy.surface(p["s"], q["free_area"], q["rho0_sq"]))
#: Sneddon's exact sphere in place of Hertz's paraboloid (:func:`energy.sneddon`, at
#: zero load like the paper's); defined for contact radii below the sphere's, which it bounds
SNEDDON = Term("hertz", ("k",), ("a",), lambda p, q: energy.sneddon(p["k"], q["a"]),
               upper={"a": energy.SNEDDON_A_MAX})
ADHESION = Term("adhesion", ("w",), ("rho0_sq",), lambda p, q: energy.adhesion(p["w"], q["rho0_sq"]))
#: the paper's model
DEFAULT_TERMS = (HERTZ, BULK, SURFACE, ADHESION)


def _split_surface(p, q):
    a_sq = q["a"] ** 2
    return (p["s_gel"] * q["exposed"] + p["s"] * q["meniscus"] + p["s_gf"] * q["wetted"]
            + p["s_gel"] * math.pi * a_sq + p["s"] * math.pi * (q["rho0_sq"] - a_sq)
            - 4.0 * math.pi * p["s_gel"])


def _split_adhesion(p, q):
    a_sq = q["a"] ** 2
    return -p["w_gel"] * math.pi * a_sq - p["w"] * math.pi * (q["rho0_sq"] - a_sq)


#: surface energy with the gel's and the fluid's tensions apart: ``s_gel`` on the
#: exposed cap and the gel-substrate disc, ``s`` on the meniscus and the
#: fluid-substrate ring, ``s_gf`` on the wetted cap, minus the undeformed gel's
SPLIT_SURFACE = Term("surface", ("s", "s_gel", "s_gf"),
                     ("a", "rho0_sq", "exposed", "meniscus", "wetted"), _split_surface)
#: adhesion split between the gel disc (``w_gel``) and the fluid ring (``w``)
SPLIT_ADHESION = Term("adhesion", ("w", "w_gel"), ("a", "rho0_sq"), _split_adhesion)
#: the model with distinct gel and fluid surfaces (issue 12); needs the meniscus
#: transcription; with ``s_gel = s, w_gel = w, s_gf = 0`` it is the paper's
SPLIT_TERMS = (HERTZ, BULK, SPLIT_SURFACE, SPLIT_ADHESION)


#: the body's potential energy, ``bond * M_cap + bond_fluid * (M - M_cap)``
#: (:func:`energy.gravity`)
GRAVITY = Term("gravity", GRAVITY_PARAMETERS, ("moment", "cap_moment"),
               lambda p, q: energy.gravity(p["bond"], p["bond_fluid"], q["moment"],
                                           q["cap_moment"]))


def has_gravity(terms) -> bool:
    """True when the terms of a model include :data:`GRAVITY` (a term named ``"gravity"``)."""
    return any(t.name == "gravity" for t in model_terms(terms))


def with_gravity(terms) -> tuple:
    """The terms of a model with :data:`GRAVITY` appended (unchanged if they have it)."""
    terms = model_terms(terms)
    return terms if has_gravity(terms) else terms + (GRAVITY,)


def without_gravity(terms) -> tuple:
    """The terms of a model without its gravity term."""
    return tuple(t for t in model_terms(terms) if t.name != "gravity")


def reads_gravity(terms) -> bool:
    """True when a term reads ``bond`` or ``bond_fluid`` (the problem's ``p`` carries them)."""
    return any(set(t.params) & set(GRAVITY_PARAMETERS) for t in model_terms(terms))


#: elastic laws by name
ELASTIC_LAWS = {"hertz": HERTZ, "sneddon": SNEDDON}


def elastic_law(law) -> Term:
    """The elastic term for ``law``: ``"hertz"`` (``k/15 a^5``, the paper's),
    ``"sneddon"`` (the exact sphere, :func:`xec_nlp.model.energy.sneddon`), a
    :class:`Term`, or a callable ``law(a, h, R, k) -> casadi expression``
    [gamma R0^2]."""
    if law is None:
        return HERTZ
    if isinstance(law, str) and law in ELASTIC_LAWS:
        return ELASTIC_LAWS[law]
    if isinstance(law, Term):
        return law
    if callable(law):
        return Term("hertz", ("k",), ("a", "h", "R"),
                    lambda p, q: law(q["a"], q["h"], q["R"], p["k"]))
    raise ValueError(f"elastic law {law!r}: give one of {sorted(ELASTIC_LAWS)}, a Term or a "
                     "callable (a, h, R, k) -> expression")


def model_terms(terms=None, elastic=None) -> tuple:
    """The terms of a model: ``terms`` (default :data:`DEFAULT_TERMS`) with the
    elastic term replaced by ``elastic_law(elastic)`` when ``elastic`` is given."""
    terms = tuple(DEFAULT_TERMS if terms is None else terms)
    if not terms or not all(isinstance(t, Term) for t in terms):
        raise ValueError("terms must be a non-empty sequence of xec_nlp.model.terms.Term")
    names = [t.name for t in terms]
    if len(set(names)) != len(names):
        raise ValueError(f"terms have repeated names: {names}")
    if elastic is not None:
        law = elastic_law(elastic)
        terms = tuple(law if t.name == "hertz" else t for t in terms)
        if "hertz" not in names:
            terms = (law,) + terms
    return terms


def elastic_name(terms) -> str:
    """``"hertz"``, ``"sneddon"`` or ``"custom"``: the elastic law of a model
    (``"none"`` if it has no elastic term)."""
    for term in model_terms(terms):
        if term.name == "hertz":
            return next((name for name, law in ELASTIC_LAWS.items() if law is term), "custom")
    return "none"


def upper_bounds(terms) -> dict:
    """The tightest upper bound each term's domain puts on a cap variable."""
    bounds = {}
    for term in model_terms(terms):
        for name, value in (term.upper or {}).items():
            bounds[name] = min(float(value), bounds.get(name, math.inf))
    return bounds


def is_default(terms) -> bool:
    """True for the paper's four terms (what the closed-form TEA solves)."""
    return tuple(terms) == DEFAULT_TERMS


def is_custom(terms) -> bool:
    """True unless ``terms`` (``None`` for the default) are the paper's four (with or
    without :data:`GRAVITY`, which the solvers add themselves)."""
    terms = model_terms(terms)
    return not is_default(tuple(t for t in terms if t is not GRAVITY))


def assemble(terms, params: dict, quantities: dict, skip_foot: bool = False):
    """Names and CasADi expressions of a model's terms over a transcription's
    ``params`` and ``quantities`` (``skip_foot``: a problem without a foot, whose
    terms that need ``dV`` vanish).  A term needing a parameter or quantity the
    problem does not have is a ValueError."""
    names, exprs = [], []
    for term in model_terms(terms):
        missing = [name for name in term.params if name not in params]
        absent = [name for name in term.needs if name not in quantities]
        if skip_foot and "dV" in term.needs:
            expr = ca.SX(0.0)                     # no foot: the term vanishes
        elif missing or absent:
            raise ValueError(f"term {term.name!r} needs parameters or quantities "
                             f"{missing + absent}, which this problem does not have "
                             f"(parameters {tuple(params)}; quantities {tuple(quantities)}): "
                             "the split surfaces need the meniscus method")
        else:
            expr = term(params, quantities)
        names.append(term.name)
        exprs.append(ca.SX(expr))
    return names, exprs
