"""The meniscus-only XEC method as a model: build once, solve many times.

Room: *solver*.  :class:`MeniscusModel` solves the transcription of
:mod:`xec_nlp.meniscus` (only the foot meshed, the detach point a variable).
A cold solve starts from a coarse full-profile solution (:class:`XECModel`,
mesh sequencing as usual), which locates the detach point; a 12-segment
meniscus is laid over that part of the profile and solved, then meshes 4x
finer in turn up to ``n``, each warm-started from the last (as the full
profile's cold path).  A warm solve starts from a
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

    def __init__(self, n: int = 100, start_n: int = 128, coarse_n: int = 12, *, terms=None,
                 elastic=None, **options):
        meniscus.meniscus_layout(n)        # validates n
        meniscus.meniscus_layout(coarse_n)
        self.n = int(n)
        self.coarse_n = min(int(coarse_n), self.n)
        self.terms = model_terms(terms, elastic)
        self.options = options
        self.start = XECModel(n=start_n, terms=self.terms)

    @functools.cached_property
    def _stages(self) -> list:
        """Cold solver of the coarse meniscus, then warm solvers 4x finer up to ``n``
        (mesh sequencing: measured, 50 segments cold from the full profile failed on
        29 of 270 grid cases that 12 segments solve)."""
        sizes, m = [self.coarse_n], 4 * self.coarse_n
        while m * 2 < self.n:
            sizes.append(m)
            m *= 4
        cold = merged_options(COLD_OPTIONS, self.options)
        # refining stages may take long: a stage that gives up costs a cold solve of the
        # fine mesh, which fails where the foot nearly vanishes (measured)
        warm = merged_options({**COLD_OPTIONS, **WARM_OPTIONS, "max_iter": 400}, self.options)
        out = [CompiledNLP(meniscus.meniscus_problem(sizes[0], self.terms), cold,
                           f"meniscus_cold_{sizes[0]}", "sx")]
        out += [CompiledNLP(meniscus.meniscus_problem(m, self.terms), warm, f"meniscus_{m}", "sx")
                for m in sizes[1:]]
        out.append(CompiledNLP(self._cold.nlp, warm, "meniscus_refine", "sx"))
        return out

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

    def _cold_path(self, params, p):
        """Full profile -> coarse meniscus (cold) -> finer meshes (warm) -> ``n``; the
        fine mesh cold from the full profile if a stage fails."""
        first = self.start.solve(params.k, params.w, params.s, params.b, raise_on_failure=False)
        iterations = first.iterations
        stages = self._stages if self.coarse_n < self.n else []    # last: the fine mesh
        res = None
        if stages:
            layout = stages[0].nlp.layout
            res = stages[0].run(meniscus.guess_from_profile(layout, first.profile, first.h, first.R,
                                                            first.a, first.foot_volume), p)
            iterations += res["iterations"]
            for solver in stages[1:]:
                if not res["success"]:
                    break
                x0, lam0 = meniscus.transfer(layout, res["x"], res["lam_g"], solver.nlp.layout)
                res = solver.run(x0, p, lam0)
                iterations += res["iterations"]
                layout = solver.nlp.layout
        if res is None or not res["success"] or self._arcs_bind(res):
            x0 = meniscus.guess_from_profile(self.nlp.layout, first.profile, first.h, first.R,
                                             first.a, first.foot_volume)
            res = self._cold.run(x0, p)
            iterations += res["iterations"]
        return res, iterations

    def _arcs_bind(self, res) -> bool:
        """True when an arc-middle exclusion holds the meniscus off the cap: the mesh's
        last arcs hug the sphere, a spurious minimum a warm start can fall into
        (measured 1e-6 above the true one after a large step in k, with multipliers
        0.05-0.15 on the last arcs; at true solutions they stay below 1e-4); a cold
        start, which finds the detach point on a full profile, does not."""
        lam = res["lam_g"][self.nlp.g_blocks["arcs"]]
        return bool(abs(lam).max() > 1e-3)

    def solve(self, k, w, s=1.0, b=None, *, warm_start: Solution | None = None,
              raise_on_failure: bool = True) -> Solution:
        """Minimise the XEC energy at ``(k, w, s, b)`` (finite ``b``: a foot exists)."""
        params = Params(k=k, w=w, s=s, b=b)
        if params.incompressible:
            raise ValueError("b = inf: no foot, nothing to mesh; use solve_tea or XECModel")
        self._cold, self._warm, self._stages  # build (once) outside the timed region
        t0 = time.perf_counter()
        p = _param_vector(self.nlp, params)
        res, iterations = None, 0
        if warm_start is not None and warm_start.method == "meniscus" and warm_start.n == self.n:
            res = self._warm.run(warm_start.x, p, warm_start.lam_g, warm_start.lam_x)
            iterations = res["iterations"]
        if res is None or not res["success"] or self._arcs_bind(res):
            sequenced, its = self._cold_path(params, p)
            res, iterations = sequenced, iterations + its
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
