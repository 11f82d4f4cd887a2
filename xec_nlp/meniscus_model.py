"""The meniscus-only XEC method as a model: build once, solve many times.

Room: *solver*.  :class:`MeniscusModel` solves the transcription of
:mod:`xec_nlp.meniscus` (only the foot meshed, the detach point a variable).
A cold solve starts from a coarse full-profile solution (:class:`XECModel`,
mesh sequencing as usual), which locates the detach point; the meniscus mesh
is laid over that part of the profile and solved.  A warm solve starts from a
previous meniscus solution of the same mesh (primal and multipliers).
"""

from __future__ import annotations

import functools
import threading
import time

from . import meniscus
from .ipopt import COLD_OPTIONS, WARM_OPTIONS, CompiledNLP, merged_options
from .params import Params
from .solution import Solution
from .solver import XECModel, _finish, _param_vector, _solution
from .terms import model_terms


class MeniscusModel:
    """The XEC model with ``n`` segments on the meniscus only.

    Parameters
    ----------
    n : int
        Segments of the meniscus (>= 8).
    start_n : int
        Segments of the full-profile solve that gives a cold start its detach point.
    terms, elastic
        Energy terms, see :func:`xec_nlp.terms.model_terms`.
    **options
        IPOPT options.
    """

    def __init__(self, n: int = 100, start_n: int = 128, *, terms=None, elastic=None, **options):
        meniscus.meniscus_layout(n)        # validates n
        self.n = int(n)
        self.terms = model_terms(terms, elastic)
        self.options = options
        self.start = XECModel(n=start_n, terms=self.terms)

    @functools.cached_property
    def _cold(self) -> CompiledNLP:
        return CompiledNLP(meniscus.meniscus_problem(self.n, self.terms),
                           merged_options(COLD_OPTIONS, self.options), "meniscus_cold", "sx")

    @functools.cached_property
    def _warm(self) -> CompiledNLP:
        return CompiledNLP(self._cold.nlp, merged_options({**COLD_OPTIONS, **WARM_OPTIONS},
                                                          self.options), "meniscus_warm", "sx")

    @property
    def nlp(self):
        return self._cold.nlp

    def _arcs_bind(self, res) -> bool:
        """True when an arc-middle exclusion holds the meniscus off the cap: the mesh's
        last arcs hug the sphere, a spurious minimum a warm start can fall into
        (measured 1e-6 above the true one after a large step in k); a cold start,
        which finds the detach point on a full profile, does not."""
        lam = res["lam_g"][self.nlp.g_blocks["arcs"]]
        return bool(abs(lam).max() > 1e-6)

    def solve(self, k, w, s=1.0, b=None, *, warm_start: Solution | None = None,
              raise_on_failure: bool = True) -> Solution:
        """Minimise the XEC energy at ``(k, w, s, b)`` (finite ``b``: a foot exists)."""
        params = Params(k=k, w=w, s=s, b=b)
        if params.incompressible:
            raise ValueError("b = inf: no foot, nothing to mesh; use solve_tea or XECModel")
        self._cold, self._warm  # build (once) outside the timed region
        t0 = time.perf_counter()
        p = _param_vector(self.nlp, params)
        res, iterations = None, 0
        if warm_start is not None and warm_start.method == "meniscus" and warm_start.n == self.n:
            res = self._warm.run(warm_start.x, p, warm_start.lam_g, warm_start.lam_x)
            iterations = res["iterations"]
        if res is None or not res["success"] or self._arcs_bind(res):
            first = self.start.solve(params.k, params.w, params.s, params.b, raise_on_failure=False)
            x0 = meniscus.guess_from_profile(self.nlp.layout, first.profile, first.h, first.R,
                                             first.a, first.foot_volume)
            res = self._cold.run(x0, p)
            iterations += first.iterations + res["iterations"]
        layout = self.nlp.layout
        sol = _solution("xec", params, self._cold, res, self.n, time.perf_counter() - t0,
                        iterations, profile=meniscus.full_profile(layout, res["x"]))
        sol.method = "meniscus"
        sol.detach_angle = layout.scalar(res["x"], "phi")
        return _finish(sol, raise_on_failure)


@functools.lru_cache(maxsize=8)
def _cached(n, options_items, thread):
    return MeniscusModel(n=n, **dict(options_items))


def cached_meniscus_model(n=100, **options) -> MeniscusModel:
    """The meniscus model ``solve_xec(method="meniscus")`` uses (one per thread, as
    :func:`xec_nlp.solver.cached_xec_model`)."""
    return _cached(int(n), tuple(sorted(options.items())), threading.get_ident())
