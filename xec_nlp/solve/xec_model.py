"""The XEC model on the full profile: build once, solve many times.

Room: *solver*.  A model compiles its NLP and ``nlpsol`` once (lazily, on first
use) and re-solves it with new parameter values passed as ``p``; only a change
of structure (mesh size, grading, options, terms) builds anew.  IPOPT's options
and the compiled ``nlpsol`` live in :mod:`~xec_nlp.solve.ipopt`, the TEA model in
:mod:`~xec_nlp.solve.tea_model`, the Solution of a run in :mod:`~xec_nlp.solve.outcome`.  The default XEC start is *mesh sequencing*: the TEA cap
(closed form), then XEC cold on a coarse mesh from it, then meshes 4x finer in
turn, each warm-started from the interpolated last.  A cold start of a fine mesh
from the cap spends its first iterations with hundreds of nearly active
exclusion constraints under heavy inertia regularisation (MUMPS then slows down
by orders of magnitude); the coarse stage takes those iterations where they are
cheap.
"""

from __future__ import annotations

import functools
import time

import numpy as np

from ..model.params import Params
from ..model.solution import Solution
from ..model.terms import has_gravity, model_terms, with_gravity
from ..transcribe import kernels, starts
from . import sensitivity
from ..transcribe.nlp import MIN_SEGMENTS, NLP
from ..transcribe.profile import DEFAULT_CONTACT_POWER, mesh_fractions, xec_layout, xec_problem
from .ipopt import COLD_OPTIONS, STEP_OPTIONS, WARM_OPTIONS, CompiledNLP, check_options
from .ipopt import merged_options as _ipopt_options, one_solve_at_a_time
from .outcome import check_warm_start, fold_text, folded
from .outcome import finish as _finish, param_vector as _param_vector, solution as _solution
from .tea_model import TEAModel


class XECModel:
    """The XEC model on a mesh of ``n`` profile segments, solved by IPOPT.

    The NLP and its solvers are built on first use and reused for every
    parameter set.  A model whose terms lack :data:`~xec_nlp.model.terms.GRAVITY`
    solves a Bond number other than 0 on its twin with it (:meth:`for_params`, built on
    first use: one build for every ``Bo``, which is in its ``p``); ``Bo = 0`` keeps the
    NLP without it, so its solves are those of the model without gravity.

    Parameters
    ----------
    n : int
        Number of profile segments (>= 8).
    grading : float
        Linear mesh grading, see :func:`~xec_nlp.transcribe.profile.mesh_fractions` (0: none).
    contact_power : float
        Grading towards the contact line, the vertices at ``(j/n)^p`` of the profile's
        length (default 1: uniform; see :data:`~xec_nlp.transcribe.profile.DEFAULT_CONTACT_POWER`).
    coarse_n : int
        Mesh of the cold first stage (see module docs).
    terms, elastic
        Energy terms and elastic law, see :func:`xec_nlp.model.terms.model_terms`
        (default: the paper's four terms, Hertz).  They are structure: another
        choice is another model.
    hessian : {"auto", "compiled", "sx"}
        Where the Lagrangian Hessian's profile part comes from: the compiled
        segment kernels (:mod:`xec_nlp.transcribe.kernels`; needs a C compiler, once per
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
    #: model (:func:`xec_nlp.analyse.continuation.continuation`), chosen by measurement
    #: (``scripts/bench/predictor.py``: 40-point k-sweeps, w = 0.5-1.95, b/k = 3 and
    #: 100).  The full secant start lies 10x closer to the next solution than
    #: the last one, yet IPOPT cuts its first steps (the dual step of the first
    #: iteration to < 1 %, the primal steps of the next three to 1-20 %); from
    #: half the step it takes full steps.  Putting the scalar constraints and
    #: the exclusion back in order at the predicted point did not change that.
    secant_fraction = 0.5

    def __init__(self, n: int = 200, grading: float = 0.0, coarse_n: int = 32,
                 hessian: str = "auto", *, terms=None, elastic=None, step_options=None,
                 contact_power: float = DEFAULT_CONTACT_POWER, **options):
        mesh_fractions(n, grading, contact_power)  # validates n and the mesh early
        if int(coarse_n) < MIN_SEGMENTS:
            raise ValueError(f"coarse_n = {coarse_n} must be >= {MIN_SEGMENTS}")
        kernels.hessian_mode(hessian)        # validates it early
        self.hessian = hessian
        self.n = int(n)
        self.grading = float(grading)
        self.contact_power = float(contact_power)
        self.coarse_n = min(int(coarse_n), self.n)
        check_options(options)
        check_options(step_options or {}, "step option")
        self.options = options
        self.step_options = {**STEP_OPTIONS, **(step_options or {})}
        self.terms = model_terms(terms, elastic)
        self.tea = TEAModel(self.n, terms=self.terms)
        self.gravity = has_gravity(self.terms)
        self._args = dict(n=self.n, grading=self.grading, coarse_n=self.coarse_n, hessian=hessian,
                          step_options=step_options, contact_power=self.contact_power, **options)

    @functools.cached_property
    def _gravity_model(self) -> "XECModel":
        return XECModel(terms=with_gravity(self.terms), **self._args)

    def for_params(self, params: Params) -> "XECModel":
        """The model that solves ``params``: this one, or (gravity where this model has
        none) its twin with the :data:`~xec_nlp.model.terms.GRAVITY` term."""
        return self._gravity_model if params.gravity and not self.gravity else self

    @functools.cached_property
    def _warm(self) -> CompiledNLP:
        nlp = xec_problem(self.n, self.grading, self.terms, self.contact_power)
        compiled = CompiledNLP(nlp, _ipopt_options({**COLD_OPTIONS, **WARM_OPTIONS}, self.options),
                               "xec_warm", self.hessian)
        sensitivity.evaluator(nlp, self.hessian)   # the KKT blocks, built with the model
        return compiled

    @functools.cached_property
    def _step(self) -> CompiledNLP:
        """Warm solver of a start from another solution of this mesh (:attr:`step_options`):
        built on first use."""
        options = _ipopt_options({**COLD_OPTIONS, **WARM_OPTIONS}, self.options)
        return CompiledNLP(self.nlp, _ipopt_options(options, self.step_options), "xec_step",
                           self.hessian)

    @functools.cached_property
    def _cold(self) -> CompiledNLP:
        nlp = xec_problem(self.coarse_n, self.grading if self.coarse_n == self.n else 0.0,
                          self.terms, self.contact_power)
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
        return [CompiledNLP(xec_problem(m, self.grading, self.terms, self.contact_power), opts,
                            f"xec_level_{m}",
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
    def nlp(self) -> NLP:
        """The fine-mesh NLP (built on first access)."""
        return self._warm.nlp

    @one_solve_at_a_time
    def solve(self, k, w, s=1.0, b=None, *, bond=0.0, bond_fluid=None,
              warm_start: Solution | None = None, raise_on_failure: bool = True,
              fix: dict | None = None, s_gel=None, w_gel=None, s_gf=0.0) -> Solution:
        """Minimise the XEC energy at ``(k, w, s, b)`` with Bond numbers ``bond``,
        ``bond_fluid`` (:class:`~xec_nlp.model.params.Params`); see :func:`solve_xec`.

        ``fix`` (for example ``{"h": 1.1}``) holds cap variables fixed: the
        minimum over every other variable (a constrained energy profile).
        ``s_gel, w_gel, s_gf`` other than the defaults are refused: the full
        profile cannot tell the gel's surface from the fluid's (use
        ``solve_xec(..., s_gel=...)`` or ``MeniscusModel(split=True)``).
        """
        params = Params(k=k, w=w, s=s, b=b, s_gel=s_gel, w_gel=w_gel, s_gf=s_gf, bond=bond,
                        bond_fluid=bond_fluid)
        check_warm_start(warm_start)
        if params.split:
            raise ValueError("the full-profile XECModel cannot split the gel's surface from the "
                             "fluid's: use solve_xec(..., s_gel=, w_gel=, s_gf=) or "
                             "MeniscusModel(n, split=True)")
        if params.gravity and not self.gravity:
            return self._gravity_model.solve(k, w, s, b, bond=bond, bond_fluid=bond_fluid,
                                             warm_start=warm_start, fix=fix,
                                             raise_on_failure=raise_on_failure)
        if params.incompressible and fix:
            sol = self.tea.solve(params.k, params.w, params.s, bond=params.bond, fix=fix,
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
        if (warm_start is not None and warm_start.x.size > 3     # an XEC vector, not a cap
                and warm_start.method == "profile"):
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

    def solution_from_state(self, k, w, b, state) -> Solution:
        """The :class:`Solution` at ``(k, w, b)`` whose solution vector and multipliers are
        ``state`` (``x, lam_g, lam_x`` of this model's NLP, one after the other; a profile
        library's node), to warm-start a solve from (its energy is recomputed; it is taken
        as converged)."""
        nlp = self.nlp
        nx, ng = nlp.nx, nlp.g.numel()
        state = np.asarray(state, dtype=float)
        if state.size != 2 * nx + ng:
            raise ValueError(f"a state of {state.size} values is not one of this model's "
                             f"(n = {self.n}: {2 * nx + ng})")
        x, lam_g, lam_x = state[:nx], state[nx:nx + ng], state[nx + ng:]
        params = Params(k=k, w=w, b=b)
        res = {"x": x, "lam_g": lam_g, "lam_x": lam_x, "success": True, "status": "stored",
               "f": float(nlp.derivatives(self.hessian)["grad_f"](x, _param_vector(nlp, params))[0])}
        return _solution("xec", params, self._warm, res, self.n, 0.0, 0)

    def profile_derivatives(self, solution: Solution, gravity: bool = False) -> dict:
        """Derivatives of ``solution``'s profile [R0] in each parameter of the model's NLP,
        ``{name: (n + 1, 2) array}`` (``k, w, s, b`` and, on the model with gravity,
        ``bond, bond_fluid``), by the implicit function theorem on its KKT system
        (:mod:`~xec_nlp.solve.sensitivity`; no solve, nothing built).  ``gravity``: take
        them on the twin with gravity even at ``Bo = 0`` (a fit that frees the Bond
        number).  Raises ``numpy.linalg.LinAlgError`` where the KKT matrix is singular and
        ValueError for a solution of another mesh."""
        model = (self._gravity_model if (gravity or solution.params.gravity) and not self.gravity
                 else self)
        nlp = model.nlp
        if (solution.x.size != nlp.nx or solution.method != "profile"
                or solution.grading != self.grading or solution.contact_power != self.contact_power):
            raise ValueError(f"profile_derivatives: the solution is not one of this model's mesh "
                             f"(n = {self.n}, a profile solve)")
        dx = sensitivity.solution_derivatives(nlp, solution, _param_vector(nlp, solution.params),
                                                 model.hessian)
        return {name: nlp.profile(dx[:, j]) for j, name in enumerate(nlp.param_names)}

    def _is_step(self, ws: Solution | None) -> bool:
        """A start from a solution of this very mesh: the step solver's job."""
        return (ws is not None and ws.x.size == self.nlp.nx and ws.grading == self.grading
                and ws.contact_power == self.contact_power)

    def _from_solution(self, ws: Solution, p, fix):
        """Warm solve from a previous XEC solution, transferred if its mesh differs."""
        if self._is_step(ws):
            return self._step.run(ws.x, p, ws.lam_g, ws.lam_x, fixed=fix)
        src = xec_layout(ws.n, ws.grading, ws.contact_power)
        x0, lam_g0 = starts.xec_transfer(src, ws.x, ws.lam_g, self.nlp.layout)
        return self._warm.run(x0, p, lam_g0, fixed=fix)

    def _cold_path(self, params: Params, p, fix):
        tea = self._start_cap(params)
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

    def _start_cap(self, params: Params) -> Solution:
        """The TEA cap a cold solve starts from: at the same Bond number when it holds on
        (a hanging sphere's cap may come off: then the cap without gravity)."""
        if params.gravity:
            tea = self.tea.solve(params.k, params.w, params.s, bond=params.bond,
                                 raise_on_failure=False)
            if tea.success and tea.a > 0.05:
                return tea
        return self.tea.solve(params.k, params.w, params.s, raise_on_failure=False)

    def _solve_incompressible(self, params, t0, raise_on_failure):
        sol = self.tea.solve(params.k, params.w, params.s, bond=params.bond,
                             raise_on_failure=raise_on_failure)
        sol.model, sol.params, sol.wall_time = "xec", params, time.perf_counter() - t0
        return sol

