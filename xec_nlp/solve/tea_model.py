"""The TEA model (a spherical cap of the undeformed volume, no foot): build once, solve many times.

Room: *solver*.  By default a solve is the closed-form root of
:mod:`~xec_nlp.solve.manifold` (microseconds, no IPOPT); a constrained query
(``fix``) or energy terms other than the paper's take the three-variable NLP of
:mod:`~xec_nlp.transcribe.cap`, compiled once on first use.
"""

from __future__ import annotations

import functools
import math
import time

from ..model.params import Params, whole_number
from ..model.solution import Solution
from ..model.terms import has_gravity, is_default, model_terms, with_gravity
from ..transcribe.cap import tea_problem
from ..transcribe.nlp import MAX_SEGMENTS, MAX_SEGMENTS_WHY
from . import manifold
from .ipopt import COLD_OPTIONS, CompiledNLP, check_options, one_solve_at_a_time
from .ipopt import merged_options as _ipopt_options
from .outcome import finish as _finish, param_vector as _param_vector, solution as _solution


class TEAModel:
    """The TEA model (spherical cap of fixed volume).

    Parameters
    ----------
    n_profile : int
        Points (minus one) of the cap outline reported in ``Solution.profile``.
    method : {"manifold", "ipopt"}
        ``"manifold"`` (default): the closed-form root of :mod:`~xec_nlp.solve.manifold`
        (microseconds); ``"ipopt"``: the three-variable NLP.  A solve with
        ``fix`` (a constrained landscape query) or with terms other than the
        paper's always takes the NLP.
    terms, elastic
        Energy terms and elastic law, see :func:`xec_nlp.model.terms.model_terms`
        (default: the paper's four terms, Hertz).  A solve with gravity (``bond != 0``)
        runs on the NLP of these terms and :data:`~xec_nlp.model.terms.GRAVITY`
        (:meth:`for_params`: built once, on first use): the closed form is ``Bo = 0``'s.
    **options
        IPOPT options overriding :data:`COLD_OPTIONS`.
    """

    def __init__(self, n_profile: int = 200, method: str = "manifold", *, terms=None,
                 elastic=None, **options):
        self.n = whole_number("n_profile", n_profile, 1, MAX_SEGMENTS, MAX_SEGMENTS_WHY)
        if method not in ("manifold", "ipopt"):
            raise ValueError(f"method = {method!r} must be 'manifold' or 'ipopt'")
        self.terms = model_terms(terms, elastic)
        self.method = method if is_default(self.terms) else "ipopt"
        check_options(options)
        self.options = options
        self.gravity = has_gravity(self.terms)

    @functools.cached_property
    def _gravity_model(self) -> "TEAModel":
        return TEAModel(self.n, "ipopt", terms=with_gravity(self.terms), **self.options)

    def for_params(self, params: Params) -> "TEAModel":
        """The model that solves ``params``: this one, or (gravity where this model has
        none) its twin with the :data:`~xec_nlp.model.terms.GRAVITY` term."""
        return self._gravity_model if params.gravity and not self.gravity else self

    @functools.cached_property
    def compiled(self) -> CompiledNLP:
        return CompiledNLP(tea_problem(self.n, self.terms),
                           _ipopt_options(COLD_OPTIONS, self.options), "tea")

    @one_solve_at_a_time
    def solve(self, k, w, s=1.0, *, bond=0.0, bond_fluid=None, raise_on_failure=True,
              fix=None) -> Solution:
        """Minimise the TEA energy at ``(k, w, s)``; see :func:`solve_tea`.

        ``bond``: the Bond number (:class:`~xec_nlp.model.params.Params`; no foot, so
        ``bond_fluid`` weighs nothing); ``!= 0`` solves on the NLP with gravity.
        ``fix`` (for example ``{"h": 1.1}``) holds cap variables fixed.
        """
        params = Params(k=k, w=w, s=s, b=math.inf, bond=bond, bond_fluid=bond_fluid)
        if params.gravity and not self.gravity:       # (for_params, inline: the hot path)
            return self._gravity_model.solve(k, w, s, bond=bond, bond_fluid=bond_fluid,
                                             raise_on_failure=raise_on_failure, fix=fix)
        if fix is None and self.method == "manifold":
            sol = manifold.solve_manifold(params, self.n, time.perf_counter(), time.perf_counter)
            return _finish(sol, raise_on_failure)
        compiled = self.compiled  # build (once) outside the timed region
        t0 = time.perf_counter()
        x0 = manifold.nlp_start(compiled.nlp, _param_vector(compiled.nlp, params))
        res = compiled.run(x0, _param_vector(compiled.nlp, params), fixed=fix)
        sol = _solution("tea", params, compiled, res, self.n, time.perf_counter() - t0,
                        res["iterations"])
        return _finish(sol, raise_on_failure)

