"""The TEA and XEC models: build once, solve many times.

Room: *solver*.  A model compiles its NLP and ``nlpsol`` once (lazily, on first
use) and re-solves it with new parameter values passed as ``p``; only a change
of structure (mesh size, grading, options, terms) builds anew.  IPOPT's options
and the compiled ``nlpsol`` live in :mod:`xec_nlp.ipopt`, the closed-form TEA in
:mod:`xec_nlp.tea`, the Solution of a run in :mod:`xec_nlp.outcome`.  The default XEC start is *mesh sequencing*: the TEA cap
(closed form), then XEC cold on a coarse mesh from it, then meshes 4x finer in
turn, each warm-started from the interpolated last.  A cold start of a fine mesh
from the cap spends its first iterations with hundreds of nearly active
exclusion constraints under heavy inertia regularisation (MUMPS then slows down
by orders of magnitude); the coarse stage takes those iterations where they are
cheap.
"""

from __future__ import annotations

import functools
import math
import threading
import time

from . import kernels, problems, starts, tea
from .ipopt import COLD_OPTIONS, STEP_OPTIONS, SUCCESS_STATUSES, WARM_OPTIONS, CompiledNLP  # noqa: F401 (re-exported)
from .ipopt import merged_options as _ipopt_options, one_solve_at_a_time
from .outcome import fold_text, folded
from .outcome import finish as _finish, param_vector as _param_vector, solution as _solution
from .params import Params
from .solution import Solution
from .terms import HERTZ, is_default, model_terms


_tea_energy_on_manifold = tea.energy_on_manifold

class TEAModel:
    """The TEA model (spherical cap of fixed volume).

    Parameters
    ----------
    n_profile : int
        Points (minus one) of the cap outline reported in ``Solution.profile``.
    method : {"manifold", "ipopt"}
        ``"manifold"`` (default): the closed-form root of :mod:`xec_nlp.tea`
        (microseconds); ``"ipopt"``: the three-variable NLP.  A solve with
        ``fix`` (a constrained landscape query) or with terms other than the
        paper's always takes the NLP.
    terms, elastic
        Energy terms and elastic law, see :func:`xec_nlp.terms.model_terms`
        (default: the paper's four terms, Hertz).
    **options
        IPOPT options overriding :data:`COLD_OPTIONS`.
    """

    def __init__(self, n_profile: int = 200, method: str = "manifold", *, terms=None,
                 elastic=None, **options):
        self.n = _whole("n_profile", n_profile, 1)
        if method not in ("manifold", "ipopt"):
            raise ValueError(f"method = {method!r} must be 'manifold' or 'ipopt'")
        self.terms = model_terms(terms, elastic)
        self.method = method if is_default(self.terms) else "ipopt"
        self.options = options

    @functools.cached_property
    def compiled(self) -> CompiledNLP:
        return CompiledNLP(problems.tea_problem(self.n, self.terms),
                           _ipopt_options(COLD_OPTIONS, self.options), "tea")

    @one_solve_at_a_time
    def solve(self, k, w, s=1.0, *, raise_on_failure=True, fix=None) -> Solution:
        """Minimise the TEA energy at ``(k, w, s)``; see :func:`solve_tea`.

        ``fix`` (for example ``{"h": 1.1}``) holds cap variables fixed.
        """
        params = Params(k=k, w=w, s=s, b=math.inf)
        if fix is None and self.method == "manifold":
            return tea.solve_manifold(params, self.n, time.perf_counter(), time.perf_counter)
        compiled = self.compiled  # build (once) outside the timed region
        t0 = time.perf_counter()
        x0 = tea.nlp_start(compiled.nlp, _param_vector(compiled.nlp, params))
        res = compiled.run(x0, _param_vector(compiled.nlp, params), fixed=fix)
        sol = _solution("tea", params, compiled, res, self.n, time.perf_counter() - t0,
                        res["iterations"])
        return _finish(sol, raise_on_failure)


class XECModel:
    """The XEC model on a mesh of ``n`` profile segments, solved by IPOPT.

    The NLP and its solvers are built on first use and reused for every
    parameter set.

    Parameters
    ----------
    n : int
        Number of profile segments (>= 8).
    grading : float
        Mesh grading, see :func:`xec_nlp.problems.mesh_fractions` (0: uniform).
    coarse_n : int
        Mesh of the cold first stage (see module docs).
    terms, elastic
        Energy terms and elastic law, see :func:`xec_nlp.terms.model_terms`
        (default: the paper's four terms, Hertz).  They are structure: another
        choice is another model.
    hessian : {"auto", "compiled", "sx"}
        Where the Lagrangian Hessian's profile part comes from: the compiled
        segment kernels (:mod:`xec_nlp.kernels`; needs a C compiler, once per
        machine), the whole-profile SX graph, or the first available ("auto";
        the environment variable ``XEC_NLP_HESSIAN`` overrides it).  Same
        answers to rounding; the path taken is :attr:`hessian_path`.
    step_options : dict, optional
        IPOPT options of a solve started from another solution of this mesh
        (a continuation step), on top of :data:`STEP_OPTIONS`.
    **options
        IPOPT options, applied to every stage.
    """

    #: Fraction of the secant step a continuation's predictor takes with this
    #: model (:func:`xec_nlp.continuation.continuation`), chosen by measurement
    #: (``scripts/predictor.py``: 40-point k-sweeps, w = 0.5-1.95, b/k = 3 and
    #: 100).  The full secant start lies 10x closer to the next solution than
    #: the last one, yet IPOPT cuts its first steps (the dual step of the first
    #: iteration to < 1 %, the primal steps of the next three to 1-20 %); from
    #: half the step it takes full steps.  Putting the scalar constraints and
    #: the exclusion back in order at the predicted point did not change that.
    secant_fraction = 0.5

    def __init__(self, n: int = 200, grading: float = 0.0, coarse_n: int = 32,
                 hessian: str = "auto", *, terms=None, elastic=None, step_options=None,
                 **options):
        problems.mesh_fractions(n, grading)  # validates n and grading early
        if int(coarse_n) < problems.MIN_SEGMENTS:
            raise ValueError(f"coarse_n = {coarse_n} must be >= {problems.MIN_SEGMENTS}")
        kernels.hessian_mode(hessian)        # validates it early
        self.hessian = hessian
        self.n = int(n)
        self.grading = float(grading)
        self.coarse_n = min(int(coarse_n), self.n)
        self.options = options
        self.step_options = {**STEP_OPTIONS, **(step_options or {})}
        self.terms = model_terms(terms, elastic)
        self.tea = TEAModel(self.n, terms=self.terms)

    @functools.cached_property
    def _warm(self) -> CompiledNLP:
        nlp = problems.xec_problem(self.n, self.grading, self.terms)
        return CompiledNLP(nlp, _ipopt_options({**COLD_OPTIONS, **WARM_OPTIONS}, self.options),
                           "xec_warm", self.hessian)

    @functools.cached_property
    def _step(self) -> CompiledNLP:
        """Warm solver of a start from another solution of this mesh (:attr:`step_options`):
        built on first use."""
        options = _ipopt_options({**COLD_OPTIONS, **WARM_OPTIONS}, self.options)
        return CompiledNLP(self.nlp, _ipopt_options(options, self.step_options), "xec_step",
                           self.hessian)

    @functools.cached_property
    def _cold(self) -> CompiledNLP:
        nlp = problems.xec_problem(self.coarse_n, self.grading if self.coarse_n == self.n else 0.0,
                                   self.terms)
        return CompiledNLP(nlp, _ipopt_options(COLD_OPTIONS, self.options), "xec_cold", self.hessian)

    @functools.cached_property
    def _levels(self) -> list:
        """Warm solvers of the intermediate meshes, 4x apart, between the
        coarse and the fine one: a small foot (large k or b) is lost on a
        32-segment mesh, and a 50x jump in n is a poor start."""
        sizes, n = [], 4 * self.coarse_n
        while n * 2 < self.n:
            sizes.append(n)
            n *= 4
        opts = _ipopt_options({**COLD_OPTIONS, **WARM_OPTIONS}, self.options)
        return [CompiledNLP(problems.xec_problem(m, self.grading, self.terms), opts, f"xec_level_{m}",
                            self.hessian)
                for m in sizes]

    @functools.cached_property
    def _fine_cold(self) -> CompiledNLP:
        """Cold solver on the fine mesh: built only if a coarse or warm stage ever fails."""
        return CompiledNLP(self.nlp, _ipopt_options(COLD_OPTIONS, self.options), "xec_fine_cold",
                           self.hessian)

    @property
    def hessian_path(self) -> str:
        """``"compiled"`` or ``"sx"``: where the fine mesh's Hessian comes from."""
        return self._warm.hessian_path

    @property
    def nlp(self) -> problems.NLP:
        """The fine-mesh NLP (built on first access)."""
        return self._warm.nlp

    @one_solve_at_a_time
    def solve(self, k, w, s=1.0, b=None, *, warm_start: Solution | None = None,
              raise_on_failure: bool = True, fix: dict | None = None, s_gel=None, w_gel=None,
              s_gf=0.0) -> Solution:
        """Minimise the XEC energy at ``(k, w, s, b)``; see :func:`solve_xec`.

        ``fix`` (for example ``{"h": 1.1}``) holds cap variables fixed: the
        minimum over every other variable (a constrained energy profile).
        ``s_gel, w_gel, s_gf`` other than the defaults are refused: the full
        profile cannot tell the gel's surface from the fluid's (use
        ``solve_xec(..., s_gel=...)`` or ``MeniscusModel(split=True)``).
        """
        params = Params(k=k, w=w, s=s, b=b, s_gel=s_gel, w_gel=w_gel, s_gf=s_gf)
        if params.split:
            raise ValueError("the full-profile XECModel cannot split the gel's surface from the "
                             "fluid's: use solve_xec(..., s_gel=, w_gel=, s_gf=) or "
                             "MeniscusModel(n, split=True)")
        if params.incompressible and fix:
            sol = self.tea.solve(params.k, params.w, params.s, fix=fix,
                                 raise_on_failure=raise_on_failure)
            sol.model, sol.params = "xec", params
            return sol
        if not params.incompressible:
            self._warm, self._cold, self._levels  # build (once) outside the timed region
            if self._is_step(warm_start):
                self._step
        t0 = time.perf_counter()
        if params.incompressible:
            return self._solve_incompressible(params, t0, raise_on_failure)
        p = _param_vector(self.nlp, params)
        iterations, res, notes, checked = 0, None, [], None  # checked: a warm profile, not folded
        if warm_start is not None and warm_start.x.size > 3:  # an XEC vector, not a cap
            res = self._from_solution(warm_start, p, fix)
            iterations += res["iterations"]
            if res["success"]:
                checked = self.nlp.profile(res["x"])
                if folded(checked):
                    res, checked = None, None
                    notes.append(f"the warm start ended in a folded profile ({fold_text()}): "
                                 f"solved cold")
        if res is None or not res["success"]:
            res, its = self._cold_path(params, p, fix)
            iterations += its
        sol = _solution("xec", params, self._warm, res, self.n, time.perf_counter() - t0,
                        iterations, profile=checked)
        sol.notes.extend(notes)
        if checked is None and res["success"] and folded(sol.profile):  # not seen on the grid
            sol.notes.append(f"the profile folds ({fold_text()}); its energy may lie below the true "
                             f"one: refine the mesh")
        return _finish(sol, raise_on_failure)

    def _is_step(self, ws: Solution | None) -> bool:
        """A start from a solution of this very mesh: the step solver's job."""
        return ws is not None and ws.x.size == self.nlp.nx and ws.grading == self.grading

    def _from_solution(self, ws: Solution, p, fix):
        """Warm solve from a previous XEC solution, transferred if its mesh differs."""
        if self._is_step(ws):
            return self._step.run(ws.x, p, ws.lam_g, ws.lam_x, fixed=fix)
        src = problems.xec_layout(ws.n, ws.grading)
        x0, lam_g0 = starts.xec_transfer(src, ws.x, ws.lam_g, self.nlp.layout)
        return self._warm.run(x0, p, lam_g0, fixed=fix)

    def _cold_path(self, params: Params, p, fix):
        tea = self.tea.solve(params.k, params.w, params.s, raise_on_failure=False)
        cold = self._cold
        res = cold.run(starts.xec_guess_from_cap(cold.nlp.layout, tea.h, tea.R), p, fixed=fix)
        # IPOPT iterations of every stage (the closed-form TEA start spends none)
        iterations = res["iterations"] + (tea.iterations if self.tea.method == "ipopt" else 0)
        if self.coarse_n == self.n or not res["success"]:
            if self.coarse_n == self.n:
                return res, iterations
            # coarse stage failed: a cold solve of the fine mesh from the cap itself
            fine = self._fine_cold.run(starts.xec_guess_from_cap(self.nlp.layout, tea.h, tea.R),
                                       p, fixed=fix)
            return fine, iterations + fine["iterations"]
        layout, x, lam = cold.nlp.layout, res["x"], res["lam_g"]
        for solver in self._levels + [self._warm]:
            x0, lam0 = starts.xec_transfer(layout, x, lam, solver.nlp.layout)
            res = solver.run(x0, p, lam0, fixed=fix)
            iterations += res["iterations"]
            if res["success"]:
                layout, x, lam = solver.nlp.layout, res["x"], res["lam_g"]
        if not res["success"]:  # the warm finish wandered off: finish cold instead
            res = self._fine_cold.run(x0, p, fixed=fix)
            iterations += res["iterations"]
        return res, iterations

    def _solve_incompressible(self, params, t0, raise_on_failure):
        sol = self.tea.solve(params.k, params.w, params.s, raise_on_failure=raise_on_failure)
        sol.model, sol.params, sol.wall_time = "xec", params, time.perf_counter() - t0
        return sol


def _whole(name, value, minimum):
    """A whole number >= minimum, or a ValueError naming it (10.5 is not 10)."""
    try:
        ok = int(value) == value and value >= minimum
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ValueError(f"{name} = {value!r} must be a whole number >= {minimum}")
    return int(value)


# Cached per thread too: CasADi's solver objects must not run in two threads
# at once (a Dask worker runs tasks on several threads of one process).
@functools.lru_cache(maxsize=16)
def _cached_xec(n, grading, options_items, thread):
    return XECModel(n=n, grading=grading, **dict(options_items))


@functools.lru_cache(maxsize=8)
def _cached_tea(n_profile, elastic, thread):
    return TEAModel(n_profile, elastic=elastic)


def cached_xec_model(n=200, grading=0.0, **options) -> "XECModel":
    """The XEC model :func:`solve_xec` uses for this mesh and these options
    (built once per thread and reused)."""
    return _cached_xec(_whole("n", n, problems.MIN_SEGMENTS), float(grading),
                       tuple(sorted(options.items())), threading.get_ident())


def cached_tea_model(n_profile=200, elastic=None) -> "TEAModel":
    """The TEA model :func:`solve_tea` uses (built once per thread and reused)."""
    return _cached_tea(_whole("n_profile", n_profile, 2), _law(elastic), threading.get_ident())


def _law(elastic):
    """``None`` for the paper's Hertz law (one cache entry for both spellings)."""
    if elastic is None or elastic is HERTZ or (isinstance(elastic, str) and elastic == "hertz"):
        return None
    return elastic


def solve_tea(k, w, s=1.0, *, n_profile=200, elastic="hertz", raise_on_failure=True) -> Solution:
    """Equilibrium of the TEA model (no foot) at rigidity ``k``, adhesion ``w``,
    surface tension ``s`` (dimensionless, see :mod:`xec_nlp.params`); ``elastic``
    as in :func:`solve_xec`."""
    return cached_tea_model(n_profile, elastic).solve(k, w, s, raise_on_failure=raise_on_failure)


def solve_xec(k, w, s=1.0, b=None, n=200, warm_start=None, *, grading=0.0, method="profile",
              s_gel=None, w_gel=None, s_gf=0.0, elastic="hertz", raise_on_failure=True,
              **options) -> Solution:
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
    grading : float
        Mesh grading (0: uniform; profile method only).
    method : {"profile", "meniscus"}
        ``"profile"``: the whole free surface meshed (:func:`problems.xec_problem`);
        ``"meniscus"``: only the foot meshed, the detach point a variable
        (:mod:`xec_nlp.meniscus`; ``n`` is then the meniscus's segments, and far
        fewer reach a given accuracy, see the README).
    s_gel, w_gel, s_gf : float, optional
        Gel surface tension, gel adhesion and gel-fluid tension (default ``s``,
        ``w``, 0: the paper's model).  Other values need the meniscus method,
        which is then used whatever ``method`` says; the dry cap competes (see
        :meth:`xec_nlp.meniscus_model.MeniscusModel.solve`).
    elastic : str or callable
        Elastic law, see :func:`xec_nlp.terms.elastic_law`: ``"hertz"`` (the
        paper's ``k a^5 / 15``) or ``"sneddon"`` (the exact sphere, for large
        contact radii; bounds ``a < 1``).
    raise_on_failure : bool
        Raise :class:`SolverError` when IPOPT fails (default), else return the
        last iterate with ``success=False``.
    **options
        IPOPT options (for example ``tol=1e-8``).  Models are cached per
        ``(n, grading, method, options)``, so repeated calls do not rebuild.
    """
    params = Params(k=k, w=w, s=s, b=b, s_gel=s_gel, w_gel=w_gel, s_gf=s_gf)
    if _law(elastic) is not None:
        options = {**options, "elastic": elastic}   # part of the cached model's key
    if params.split:
        if method not in ("profile", "meniscus"):
            raise ValueError(f"method = {method!r} must be 'profile' or 'meniscus'")
        if params.incompressible:
            raise ValueError("split gel / fluid surfaces with b = inf: there is no fluid foot; "
                             "the answer is solve_tea(k, w_gel, s_gel)")
        from .meniscus_model import cached_meniscus_model
        model = cached_meniscus_model(n, split=True, **options)
        return model.solve(k, w, s, b, s_gel=params.s_gel, w_gel=params.w_gel, s_gf=params.s_gf,
                           warm_start=warm_start, raise_on_failure=raise_on_failure)
    if method == "meniscus":
        from .meniscus_model import cached_meniscus_model
        if grading:
            raise ValueError("grading applies to the profile method only")
        if params.incompressible:    # no foot: nothing to mesh, the TEA answer
            return cached_xec_model(n, 0.0, **options).solve(k, w, s, b,
                                                             raise_on_failure=raise_on_failure)
        model = cached_meniscus_model(n, **options)
    elif method == "profile":
        model = cached_xec_model(n, grading, **options)
    else:
        raise ValueError(f"method = {method!r} must be 'profile' or 'meniscus'")
    return model.solve(k, w, s, b, warm_start=warm_start, raise_on_failure=raise_on_failure)
