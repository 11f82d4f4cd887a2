"""The meniscus-only XEC method as a model: build once, solve many times.

Room: *solver*.  :class:`MeniscusModel` solves the transcription of
:mod:`xec_nlp.transcribe.meniscus` (only the foot meshed, the detach point a variable).
A cold solve starts from a coarse full-profile solution (:class:`XECModel`,
mesh sequencing as usual), which locates the detach point; a 12-segment
meniscus is laid over that part of the profile and solved, then meshes 4x
finer in turn up to ``n``, each warm-started from the last (as the full
profile's cold path).  A warm solve starts from a
previous meniscus solution of the same mesh (primal and multipliers), or from a
full profile's solution (a walk that changes method: the profile's foot is laid on the
coarse meniscus and refined, with no full-profile solve of its own).  A continuation
extrapolates the last meniscus solutions in coordinates about the cap's sphere
(:meth:`MeniscusModel.predict`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np

from ..model.geometry import vertex_curvatures
from ..model.params import Params
from ..model.solution import Solution
from ..model.terms import ADHESION, SPLIT_ADHESION, SPLIT_SURFACE, SPLIT_TERMS, SURFACE, model_terms
from ..model.terms import has_gravity, with_gravity
from ..transcribe import meniscus
from .ipopt import (COLD_OPTIONS, MENISCUS_STEP_OPTIONS, WARM_OPTIONS, CompiledNLP,
                    check_options, merged_options, one_solve_at_a_time)
from .outcome import check_warm_start, finish as _finish, param_vector as _param_vector
from .outcome import solution as _solution
from .tea_model import TEAModel
from .xec_model import XECModel


#: cap contact radius [R0] below which a split-surface solution counts as lifted off
LIFT_OFF = 1e-3
#: a foot [R0^3] below this on the coarse meniscus has vanished: with split surfaces the
#: footed states then lead into the dry cap, and refining them is degenerate (dV -> 0 on
#: the bound: 293 iterations at 48 segments, 113 s in all at n = 400 for
#: k = 0.3, s_gf = 0.2, where the coarse stage already gave dV = 4e-15)
VANISHED = 1e-10


class GelLiftOffError(ValueError):
    """The gel lifts off the substrate (``a -> 0``): no equilibrium inside the model.

    ``.solution`` is the last state (``success=False``, status ``"Gel_Lift_Off"``).
    """

    def __init__(self, solution):
        self.solution = solution
        p = solution.params
        super().__init__(f"at k={p.k:g}, w={p.w:g}, w_gel={p.w_gel:g}, s_gel={p.s_gel:g}, "
                         f"s_gf={p.s_gf:g} the gel lifts off the substrate (a = {solution.a:.2g} "
                         "R0): the fluid takes the substrate and the gel would float in its own "
                         "drop; there is no equilibrium inside this model (pass "
                         "raise_on_failure=False for the last state)")


class MeniscusModel:
    """The XEC model with ``n`` segments on the meniscus only.

    Parameters
    ----------
    n : int
        Segments of the meniscus (>= 8).
    start_n : int
        Segments of the full-profile solve that gives a cold start its detach point.
    terms, elastic
        Energy terms, see :func:`xec_nlp.model.terms.model_terms`; a Bond number other
        than 0 is solved on the twin with :data:`~xec_nlp.model.terms.GRAVITY`
        (:meth:`for_params`, as :class:`XECModel`).
    **options
        IPOPT options.
    """

    #: Fraction of the secant step a continuation's predictor takes (see
    #: :attr:`XECModel.secant_fraction`): the full step, measured (half of it
    #: doubled the iterations of a w = 1 sweep at n = 25 and 50).
    secant_fraction = 1.0
    #: Solutions a continuation keeps for :meth:`predict` (a cubic through four).
    predictor_points = 4

    def __init__(self, n: int = 100, start_n: int = 128, coarse_n: int = 12, *, terms=None,
                 elastic=None, split: bool = False, **options):
        meniscus.meniscus_layout(n)        # validates n
        meniscus.meniscus_layout(coarse_n)
        self.n = int(n)
        self.coarse_n = min(int(coarse_n), self.n)
        self.split = bool(split)
        if self.split and terms is None:
            terms = SPLIT_TERMS
        self.terms = model_terms(terms, elastic)
        check_options(options)
        self.options = options
        # the start is the plain model (no split surfaces: a full profile cannot split them)
        unsplit = {SPLIT_SURFACE: SURFACE, SPLIT_ADHESION: ADHESION}
        self.start = XECModel(n=start_n, terms=tuple(unsplit.get(t, t) for t in self.terms))
        self.gravity = has_gravity(self.terms)
        self._args = dict(n=self.n, start_n=start_n, coarse_n=self.coarse_n, split=self.split,
                          **options)

    @functools.cached_property
    def _gravity_model(self) -> "MeniscusModel":
        return MeniscusModel(terms=with_gravity(self.terms), **self._args)

    def for_params(self, params: Params) -> "MeniscusModel":
        """The model that solves ``params``: this one, or (gravity where this model has
        none) its twin with the :data:`~xec_nlp.model.terms.GRAVITY` term."""
        return self._gravity_model if params.gravity and not self.gravity else self

    def _problem(self, m):
        return meniscus.meniscus_problem(m, self.terms, self.split)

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
        out = [CompiledNLP(self._problem(sizes[0]), cold,
                           f"meniscus_cold_{sizes[0]}", "sx")]
        out += [CompiledNLP(self._problem(m), warm, f"meniscus_{m}", "sx")
                for m in sizes[1:]]
        out.append(CompiledNLP(self._cold.nlp, warm, "meniscus_refine", "sx"))
        return out

    @functools.cached_property
    def _cold(self) -> CompiledNLP:
        return CompiledNLP(self._problem(self.n), merged_options(COLD_OPTIONS, self.options),
                           "meniscus_cold", "sx")

    @functools.cached_property
    def _warm(self) -> CompiledNLP:
        """The solver of a step from another meniscus solution: IPOPT starts at the final
        barrier parameter, as the full profile's steps do (:data:`MENISCUS_STEP_OPTIONS`).
        (With the secant predictor in ``(rho, z)`` that saved 2 of 13 iterations a step at
        k >= 30 but cost more than it saved on a walk over k = 0.5-50, where more warm steps
        landed on the hugging minimum and were redone cold; from :meth:`predict` it saves
        most of each step: measured, :data:`MENISCUS_STEP_OPTIONS`.)"""
        options = {**COLD_OPTIONS, **WARM_OPTIONS, **MENISCUS_STEP_OPTIONS}
        return CompiledNLP(self._cold.nlp, merged_options(options, self.options),
                           "meniscus_warm", "sx")

    @property
    def nlp(self):
        return self._cold.nlp

    @functools.cached_property
    def _dry(self) -> TEAModel:
        """The dry cap's model (no foot: TEA with this model's elastic law)."""
        law = next((t for t in self.terms if t.name == "hertz"), None)
        return TEAModel(self.n, elastic=law)

    def _starts_from_profile(self, warm_start) -> bool:
        """True when ``warm_start`` is a converged full profile with a foot, from which the
        coarse meniscus can start instead of a full-profile solve of its own (a walk of
        :class:`~xec_nlp.solve.auto_model.AutoXECModel` changing method: measured on the
        paper's sweep, 30 iterations and 35 ms from the last profile point against 58 and
        62 ms cold, the same minimum)."""
        return (warm_start is not None and not self.split and warm_start.method == "profile"
                and warm_start.success and warm_start.profile is not None
                and warm_start.foot_volume > 0)

    def _cold_path(self, params, p, first=None):
        """Full profile -> coarse meniscus (cold) -> finer meshes (warm) -> ``n``; the
        fine mesh cold from the full profile if a stage fails.  ``first``: a full
        profile to start from (a neighbour's); a start of its own is solved otherwise."""
        iterations = 0
        if first is None:
            first = self.start.solve(params.k, params.w, params.s, params.b, bond=params.bond,
                                     bond_fluid=params.bond_fluid, raise_on_failure=False)
            iterations = first.iterations
        stages = self._stages if self.coarse_n < self.n else []    # last: the fine mesh
        res = None
        if stages:
            layout = stages[0].nlp.layout
            res = stages[0].run(meniscus.guess_from_profile(layout, first.profile, first.h, first.R,
                                                            first.a, first.foot_volume), p)
            iterations += res["iterations"]
            if self.split and res["success"] and layout.scalar(res["x"], "dV") < VANISHED:
                return None, iterations      # the foot vanishes: the footed states end in the dry cap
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

    def predict(self, history, coords, target) -> Solution | None:
        """The start of a continuation step at walk coordinate ``target`` from the last
        solutions ``history`` (at ``coords``, oldest first): the trailing run of this
        model's meniscus solutions, up to :attr:`predictor_points`, extrapolated by the
        polynomial through them (cubic through four), with the last one's multipliers;
        None where there are fewer than two (the walk takes the last solution itself).

        The vertices go about the cap's sphere, as polar angle and log height above it
        (:func:`_about_sphere`): near the detach point the meniscus hugs the sphere, so
        in ``(rho, z)`` a curved extrapolation puts vertices inside it and the step ends
        where the last arcs bind (:meth:`_arcs_bind`: solved cold), and the energy is so
        flat in the detach angle that IPOPT halves an error in it an iteration at a
        time.  Measured on the paper's sweep (w = 1.95, 50 segments, k = 35-200): 10
        iterations a step with the secant, 3 with the cubic about the sphere (with
        :data:`MENISCUS_STEP_OPTIONS`), the same energies (1e-13)."""
        size = self.nlp.x.numel()
        run = []
        for sol, c in zip(reversed(history), reversed(coords)):
            if sol.method != "meniscus" or sol.x.size != size or len(run) == self.predictor_points:
                break
            run.append((float(c), sol))
        run.reverse()
        while len(run) >= 2:
            weights = _extrapolation_weights([c for c, _ in run], float(target))
            if weights is not None and np.abs(weights).sum() <= MAX_EXTRAPOLATION_GAIN:
                break
            run = run[1:]                  # irregular steps: a lower order
        if len(run) < 2:
            return None
        layout = self.nlp.layout
        ys = [_about_sphere(layout, sol.x) for _, sol in run]
        y = sum(w * yi for w, yi in zip(weights, ys))
        logs = np.array([yi[layout.blocks["z"]] for yi in ys])
        y[layout.blocks["z"]] = np.clip(y[layout.blocks["z"]], logs.min(axis=0) - 2.0,
                                        logs.max(axis=0) + 2.0)
        last = run[-1][1]
        return dataclasses.replace(last, x=_about_sphere(layout, y, inverse=True))

    def _arcs_bind(self, res) -> bool:
        """True when an arc-middle exclusion holds the meniscus off the cap: the mesh's
        last arcs hug the sphere, a spurious minimum a warm start can fall into
        (measured 1e-6 above the true one after a large step in k, with multipliers
        0.05-0.15 on the last arcs; at true solutions they stay below 1e-4); a cold
        start, which finds the detach point on a full profile, does not.  On the
        paper's sweep (w = 1.95, n = 50) half the warm steps below k = 0.7 land there,
        with multipliers 1.3-2.6e-3 and energies 1.5-2.4e-7 *below* the continuum
        reference (:func:`xec_nlp.analyse.reference.solve_reference`), where the cold path
        gives +1.5e-9: an artefact of the mesh either way, and those steps cost a
        cold solve."""
        lam = res["lam_g"][self.nlp.g_blocks["arcs"]]
        return bool(abs(lam).max() > 1e-3)

    @one_solve_at_a_time
    def solve(self, k, w, s=1.0, b=None, *, s_gel=None, w_gel=None, s_gf=0.0, bond=0.0,
              bond_fluid=None, warm_start: Solution | None = None,
              raise_on_failure: bool = True) -> Solution:
        """Minimise the XEC energy at ``(k, w, s, b)`` (finite ``b``: a foot exists) with the
        Bond numbers ``bond``, ``bond_fluid`` (:class:`~xec_nlp.model.params.Params`).

        ``s_gel, w_gel, s_gf`` (see :class:`~xec_nlp.model.params.Params`) need a model
        built with ``split=True``.  With them the dry cap (no foot: the TEA model at
        ``w_gel, s_gel``) competes: the lower of the two is returned and the other
        named in ``notes``.
        """
        params = Params(k=k, w=w, s=s, b=b, s_gel=s_gel, w_gel=w_gel, s_gf=s_gf, bond=bond,
                        bond_fluid=bond_fluid)
        check_warm_start(warm_start)
        if params.incompressible:
            raise ValueError("b = inf: no foot, nothing to mesh; use solve_tea or XECModel")
        if params.split and not self.split:
            raise ValueError("s_gel, w_gel or s_gf given: build the model with split=True")
        if params.gravity and not self.gravity:
            return self._gravity_model.solve(k, w, s, b, s_gel=s_gel, w_gel=w_gel, s_gf=s_gf,
                                             bond=bond, bond_fluid=bond_fluid,
                                             warm_start=warm_start,
                                             raise_on_failure=raise_on_failure)
        self._cold, self._warm  # build (once) outside the timed region
        if self.coarse_n < self.n:
            self._stages
        t0 = time.perf_counter()
        p = _param_vector(self.nlp, params)
        res, iterations = None, 0
        if warm_start is not None and warm_start.method == "meniscus" and warm_start.n == self.n:
            res = self._warm.run(warm_start.x, p, warm_start.lam_g, warm_start.lam_x)
            iterations = res["iterations"]
        elif self._starts_from_profile(warm_start):
            res, iterations = self._cold_path(params, p, first=warm_start)
        if res is None or not res["success"] or self._arcs_bind(res):
            sequenced, its = self._cold_path(params, p)
            res, iterations = sequenced, iterations + its
        if res is None:
            return _finish(self._against_dry_cap(None, params), raise_on_failure)
        layout = self.nlp.layout
        sol = _solution("xec", params, self._cold, res, self.n, time.perf_counter() - t0,
                        iterations, profile=meniscus.full_profile(layout, res["x"]))
        sol.method = "meniscus"
        sol.detach_angle = layout.scalar(res["x"], "phi")
        sol.exposed_area, sol.meniscus_area, sol.wetted_area = (
            float(v) for v in self.nlp.areas(res["x"]))
        sol.contact_angle_gel = _gel_angle(sol.profile[: self.n + 1], sol.h, sol.R,
                                           sol.detach_angle)
        if self.split:
            sol = self._against_dry_cap(sol, params)
        if self.split and sol.foot_volume > 0 and sol.a < LIFT_OFF:
            # the gel is lifting off (a -> 0): a gel ball inside its own drop, no
            # equilibrium inside this model; not a number to report
            sol.success, sol.status = False, "Gel_Lift_Off"
            sol.notes.append(f"the gel lifts off the substrate (contact radius a = {sol.a:.2g} R0 "
                             "-> 0): no equilibrium inside this model")
            if raise_on_failure:
                raise GelLiftOffError(sol)
            return sol
        return _finish(sol, raise_on_failure)

    def _against_dry_cap(self, sol, params):
        """The dry cap (no foot) is the TEA model with the gel's tensions; ``sol`` None: the
        footed states lead into it (their foot vanished)."""
        dry = self._dry.solve(params.k, params.w_gel, params.s_gel, bond=params.bond)
        # a foot can grow from the dry cap's edge only if theta + theta_gel is below the
        # cap's own contact angle; otherwise the dry cap is a local minimum too
        dry_stable = params.young_angle + params.gel_angle >= dry.contact_angle_macro
        if sol is None:
            note = ("the footed states lead into it: on the coarse meniscus the foot vanishes "
                    f"(dV < {VANISHED:g})")
            sol = dry                                     # (for the note below)
        elif sol.success and sol.energy <= dry.energy:
            if dry_stable:
                sol.notes.append(f"the dry cap (no foot) is a local minimum too, at U = "
                                 f"{dry.energy:.8g} ({dry.energy - sol.energy:.3g} higher)")
            return sol
        else:
            note = ("no footed state converged" if not sol.success else
                    f"a footed state at U = {sol.energy:.8g} lies above it")
        if not dry_stable:
            note += ("; but theta + theta_gel < the dry cap's angle, so a foot should grow: "
                     "treat this result with suspicion")
        dry.model, dry.params = "xec", params
        dry.terms = {"hertz": dry.terms["hertz"], "bulk": 0.0, "surface": dry.terms["surface"],
                     "adhesion": dry.terms["adhesion"],
                     **({"gravity": dry.terms["gravity"]} if "gravity" in dry.terms else {})}
        dry.notes.append(f"dry cap: no foot (dV = 0); {note}")
        return dry


#: a predictor whose extrapolation weights sum (in absolute value) above this drops its
#: oldest point (cubic on equal steps: 15)
MAX_EXTRAPOLATION_GAIN = 20.0


def _extrapolation_weights(coords, target):
    """Lagrange weights of the polynomial through ``coords`` at ``target`` (None if two
    coincide)."""
    c = np.asarray(coords, dtype=float)
    diff = c[:, None] - c[None, :] + np.eye(c.size)
    if np.any(diff == 0):
        return None
    return np.prod(np.where(np.eye(c.size, dtype=bool), 1.0, (target - c[None, :]) / diff),
                   axis=1)


def _about_sphere(layout, x, inverse=False):
    """``x`` with the vertices ``1 .. n - 1`` as polar angle about the cap's centre (in the
    ``rho`` block) and log of their height above its sphere (in the ``z`` block), the
    contact-line vertex and the scalars as they are; ``inverse``: back."""
    blocks, y = layout.blocks, np.array(x, dtype=float)
    R = y[blocks["R"]][0]
    centre = y[blocks["h"]][0] - R
    first, second = y[blocks["rho"]][1:].copy(), y[blocks["z"]].copy()
    if inverse:
        radius = R + np.exp(second)
        y[blocks["rho"]][1:], y[blocks["z"]] = radius * np.sin(first), centre + radius * np.cos(first)
    else:
        second -= centre
        y[blocks["rho"]][1:] = np.arctan2(first, second)
        y[blocks["z"]] = np.log(np.maximum(np.hypot(first, second) - R, 1e-14 * R))
    return y


def _gel_angle(meniscus_profile, h, R, phi):
    """Angle between the meniscus arriving at the detach point and the cap's surface
    there (the last segment's chord turned by half its arc's turning)."""
    prof = np.asarray(meniscus_profile)
    (r1, z1), (r2, z2) = prof[-2], prof[-1]
    kappa = float(vertex_curvatures(prof[-3:, 0], prof[-3:, 1], end="free")[-1])
    length = math.hypot(r2 - r1, z2 - z1)
    chord = math.atan2(z2 - z1, r2 - r1)
    arriving = chord + 0.5 * kappa * length        # the arc's tangent at its end
    sphere = math.atan2(math.sin(phi), -math.cos(phi))   # towards the top, along the cap
    diff = (arriving - sphere + math.pi) % (2 * math.pi) - math.pi
    return abs(diff)
