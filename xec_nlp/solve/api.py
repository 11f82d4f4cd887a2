"""The function API of the solvers: ``solve_xec``, ``solve_tea`` and the models they reuse.

Room: *solver* (the front door).  Each function builds its model once per
thread and mesh (:func:`cached_xec_model`, :func:`cached_tea_model`,
:func:`cached_meniscus_model`) and solves on it; :func:`solve_xec` picks the
transcription (the full profile, or the meniscus for split gel / fluid surfaces).
"""

from __future__ import annotations

import functools
import threading

from ..model.params import Params, whole_number
from ..model.solution import Solution
from ..model.terms import HERTZ
from ..transcribe.nlp import MAX_SEGMENTS, MAX_SEGMENTS_WHY, MIN_SEGMENTS
from ..transcribe.profile import DEFAULT_CONTACT_POWER
from .auto_model import AutoXECModel
from .ipopt import check_option_value
from .meniscus_model import MeniscusModel
from .outcome import check_warm_start
from .tea_model import TEAModel
from .xec_model import XECModel


#: the transcriptions :func:`solve_xec` offers
METHODS = ("auto", "profile", "meniscus")
#: keyword arguments of the models that are not IPOPT options (the cached models' keys
#: hold them too); ``step_options`` is a dict of IPOPT options
MODEL_KEYWORDS = ("coarse_n", "start_n", "hessian", "terms", "elastic", "step_options", "split")


class _Items(tuple):
    """A dict's sorted items in a cache key (turned back into the dict for the model)."""


def options_key(options: dict) -> tuple:
    """``options`` as a cache key: its sorted items, each IPOPT option's value checked
    (:func:`~xec_nlp.solve.ipopt.check_option_value`: a one-line ValueError naming it,
    where the key's hashing had raised ``TypeError: unhashable type``), a dict of
    ``step_options`` frozen, and a model keyword that cannot be a key refused by name."""
    items = []
    for name, value in sorted(options.items()):
        if name == "step_options" and isinstance(value, dict):
            value = _Items(sorted((key, check_option_value(key, v, "step option"))
                                  for key, v in value.items()))
        elif name not in MODEL_KEYWORDS:
            value = check_option_value(name, value)     # (a NumPy scalar as a Python one)
        try:
            hash(value)
        except TypeError:
            raise ValueError(f"{name} = {value!r:.60} must be hashable (a tuple, not a list): "
                             "the models are cached by their options") from None
        items.append((name, value))
    return tuple(items)


def _options(items) -> dict:
    """The options of a key of :func:`options_key`."""
    return {name: dict(value) if isinstance(value, _Items) else value for name, value in items}


@functools.lru_cache(maxsize=8)
def _cached_auto(n, contact_power, options_items, thread):
    return AutoXECModel(n=n, contact_power=contact_power, **_options(options_items))


def cached_auto_model(n=200, contact_power=DEFAULT_CONTACT_POWER, **options) -> AutoXECModel:
    """The model ``solve_xec(method="auto")`` and the continuation use (one per thread)."""
    return _cached_auto(whole_number("n", n, MIN_SEGMENTS, MAX_SEGMENTS, MAX_SEGMENTS_WHY),
                        float(contact_power), options_key(options), threading.get_ident())


@functools.lru_cache(maxsize=8)
def _cached_meniscus(n, options_items, thread):
    return MeniscusModel(n=n, **_options(options_items))


def cached_meniscus_model(n=100, **options) -> MeniscusModel:
    """The meniscus model ``solve_xec(method="meniscus")`` uses (one per thread, as
    :func:`cached_xec_model`)."""
    return _cached_meniscus(whole_number("n", n, MIN_SEGMENTS, MAX_SEGMENTS, MAX_SEGMENTS_WHY),
                            options_key(options), threading.get_ident())


# Cached per thread too: CasADi's solver objects must not run in two threads
# at once (a Dask worker runs tasks on several threads of one process).
@functools.lru_cache(maxsize=16)
def _cached_xec(n, grading, contact_power, options_items, thread):
    return XECModel(n=n, grading=grading, contact_power=contact_power, **_options(options_items))


@functools.lru_cache(maxsize=8)
def _cached_tea(n_profile, elastic, thread):
    return TEAModel(n_profile, elastic=elastic)


def cached_xec_model(n=200, grading=0.0, contact_power=DEFAULT_CONTACT_POWER,
                     **options) -> "XECModel":
    """The XEC model :func:`solve_xec` uses for this mesh and these options
    (built once per thread and reused)."""
    return _cached_xec(whole_number("n", n, MIN_SEGMENTS, MAX_SEGMENTS, MAX_SEGMENTS_WHY), float(grading),
                       float(contact_power), options_key(options), threading.get_ident())


def cached_tea_model(n_profile=200, elastic=None) -> "TEAModel":
    """The TEA model :func:`solve_tea` uses (built once per thread and reused)."""
    if type(n_profile) is not int or not 2 <= n_profile <= MAX_SEGMENTS:   # (an int: checked)
        n_profile = whole_number("n_profile", n_profile, 2, MAX_SEGMENTS, MAX_SEGMENTS_WHY)
    law = _law(elastic)
    if law is not None:
        try:
            hash(law)
        except TypeError:
            raise ValueError(f"elastic = {elastic!r:.60} must be 'hertz', 'sneddon' or a "
                             "hashable callable (the models are cached by it)") from None
    return _cached_tea(n_profile, law, threading.get_ident())


def _law(elastic):
    """``None`` for the paper's Hertz law (one cache entry for both spellings)."""
    if elastic is None or elastic is HERTZ or (isinstance(elastic, str) and elastic == "hertz"):
        return None
    return elastic



def solve_tea(k, w, s=1.0, *, bond=0.0, n_profile=200, elastic="hertz",
              raise_on_failure=True) -> Solution:
    """Equilibrium of the TEA model (no foot) at rigidity ``k``, adhesion ``w``,
    surface tension ``s`` (dimensionless, see :mod:`xec_nlp.model.params`); ``elastic``
    as in :func:`solve_xec`.  ``bond``: the Bond number ``drho g R0^2 / gamma`` (the
    closed form is ``bond = 0``'s; any other is solved on the cap's NLP with its moment)."""
    return cached_tea_model(n_profile, elastic).solve(k, w, s, bond=bond,
                                                      raise_on_failure=raise_on_failure)


def solve_xec(k, w, s=1.0, b=None, n=200, warm_start=None, *, grading=0.0,
              contact_power=DEFAULT_CONTACT_POWER, method="auto",
              s_gel=None, w_gel=None, s_gf=0.0, bond=0.0, bond_fluid=None, elastic="hertz",
              raise_on_failure=True, **options) -> Solution:
    """Equilibrium of the XEC model.

    Parameters
    ----------
    k, w, s : float
        Rigidity, adhesion and surface tension (dimensionless).
    b : float or None
        Bulk modulus; ``None`` means ``3 k`` and ``inf`` an incompressible
        network (no foot: the TEA answer).
    n : int
        Profile segments.
    warm_start : Solution, optional
        A previous XEC solution (any mesh) to start from, primal and dual.
    grading, contact_power : float
        Linear mesh grading (0: none) and the grading towards the contact line (1:
        uniform, the default), see :func:`xec_nlp.transcribe.profile.mesh_fractions`;
        profile method only.
    method : {"auto", "profile", "meniscus"}
        ``"profile"``: the whole free surface meshed (:func:`~xec_nlp.transcribe.profile.xec_problem`);
        ``"meniscus"``: only the foot meshed, the detach point a variable
        (:mod:`xec_nlp.transcribe.meniscus`; ``n`` is then the meniscus's segments, and far
        fewer reach a given accuracy, see the docs); ``"auto"`` (the default): the
        meniscus with ``n // 4`` segments where the foot is small (``k >= 30``), the
        profile elsewhere (:class:`~xec_nlp.solve.auto_model.AutoXECModel`).  The
        Solution's ``method`` says which solved it.
    s_gel, w_gel, s_gf : float, optional
        Gel surface tension, gel adhesion and gel-fluid tension (default ``s``,
        ``w``, 0: the paper's model).  Other values need the meniscus method,
        which is then used whatever ``method`` says; the dry cap competes (see
        :meth:`xec_nlp.solve.meniscus_model.MeniscusModel.solve`).
    bond, bond_fluid : float, optional
        Bond numbers ``drho g R0^2 / gamma`` of the gel and of the expelled fluid
        (default 0 and ``bond``): the body's potential energy ``bond M_cap + bond_fluid
        (M - M_cap)`` (:data:`xec_nlp.model.terms.GRAVITY`).  ``bond < 0`` hangs the
        sphere under the glass; where it comes off,
        :class:`~xec_nlp.model.solution.DetachmentError`.  A Bond number other than 0
        is solved on the model's twin with gravity, built once for every value.
    elastic : str or callable
        Elastic law, see :func:`xec_nlp.model.terms.elastic_law`: ``"hertz"`` (the
        paper's ``k a^5 / 15``) or ``"sneddon"`` (the exact sphere, for large
        contact radii; bounds ``a < 1``).
    raise_on_failure : bool
        Raise :class:`SolverError` when IPOPT fails (default), else return the
        last iterate with ``success=False``.
    **options
        IPOPT options (for example ``tol=1e-8``).  Models are cached per
        ``(n, grading, contact_power, method, options)``, so repeated calls do not rebuild.
    """
    params = Params(k=k, w=w, s=s, b=b, s_gel=s_gel, w_gel=w_gel, s_gf=s_gf, bond=bond,
                    bond_fluid=bond_fluid)
    gravity = {"bond": params.bond, "bond_fluid": params.bond_fluid}
    check_warm_start(warm_start)
    if _law(elastic) is not None:
        options = {**options, "elastic": elastic}   # part of the cached model's key
    if method not in METHODS:
        raise ValueError(f"method = {method!r} must be one of {METHODS}")
    if params.split:
        if params.incompressible:
            raise ValueError("split gel / fluid surfaces with b = inf: there is no fluid foot; "
                             "the answer is solve_tea(k, w_gel, s_gel)")
        model = cached_meniscus_model(n, split=True, **options)
        return model.solve(k, w, s, b, s_gel=params.s_gel, w_gel=params.w_gel, s_gf=params.s_gf,
                           warm_start=warm_start, raise_on_failure=raise_on_failure, **gravity)
    if method == "meniscus":
        if grading:
            raise ValueError("grading applies to the profile method only")
        if params.incompressible:    # no foot: nothing to mesh, the TEA answer
            return cached_xec_model(n, 0.0, **options).solve(k, w, s, b,
                                                             raise_on_failure=raise_on_failure,
                                                             **gravity)
        model = cached_meniscus_model(n, **options)
    elif method == "profile" or grading:
        model = cached_xec_model(n, grading, contact_power, **options)
    else:
        model = cached_auto_model(n, contact_power, **options)
    return model.solve(k, w, s, b, warm_start=warm_start, raise_on_failure=raise_on_failure,
                       **gravity)

