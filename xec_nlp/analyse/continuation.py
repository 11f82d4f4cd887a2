"""Continuation in one parameter: each point warm-started from its neighbour.

Room: *analysis*.  Walks a list of values of one parameter (``k`` by default,
or ``w``, ``s``, ``b``) outward from a starting point in both directions,
passing each converged solution (primal values and multipliers) as the warm
start of the next.  A failed step is retried through intermediate points
(halving the step); a point that still fails is recorded with
``success=False`` and the walk goes on from the last good solution.
Grids in two parameters are rows of such walks (:func:`grid`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..model.params import Params, real_number
from ..model.solution import ROW_FIELDS, Solution
from ..solve.api import cached_auto_model, cached_meniscus_model, cached_tea_model
# the branch checks' rules, named here too (scripts set FEW_FOOT_VERTICES on this module)
from .branches import ACTIVE_BOUND, DOUBTS, FEW_FOOT_VERTICES, JUMP_TOLERANCE  # noqa: F401
from .branches import _bounds_changed, _doubt, _lower, _secant_radius, _unresolved  # noqa: F401

MODELS = ("xec", "tea")
#: parameters a continuation can walk along, and whether its steps are taken in log scale
VARIABLES = {"k": True, "w": False, "s": True, "b": True, "s_gel": True, "w_gel": False,
             "s_gf": False, "bond": False, "bond_fluid": False}


@dataclass
class Sweep:
    """Solutions of a continuation, one per value of ``vary`` in the order given.

    ``Sweep.table()`` is a dict of columns, ready for ``pandas.DataFrame`` or
    for plotting with matplotlib.
    """

    values: list
    solutions: list
    model: str
    vary: str = "k"
    extra_solves: int = 0  # intermediate points solved by step halving
    cold_checks: int = 0   # steps checked against a cold solve (the branch checks run)
    #: steps whose foot the mesh does not resolve but where nothing was in doubt, so no
    #: cold solve was made (:func:`_doubt`; ``check_branches=True`` before checked them all)
    checks_skipped: int = 0
    check_time: float = 0.0    # wall time [s] of the branch checks' cold solves
    check_iterations: int = 0  # their IPOPT iterations (not in any Solution's)
    #: why each check ran: ``{reason: count}`` (the keys of :data:`DOUBTS`)
    check_reasons: dict = field(default_factory=dict)
    checked: bool = False      # whether the branch checks were on (``check_branches``, XEC)
    log: list = field(default_factory=list)
    start: int = -1  # index (into ``values``) of the point solved cold, where the walk began

    @property
    def ks(self) -> list:
        """The rigidity of every point (the varied values when ``vary == "k"``)."""
        return [sol.params.k for sol in self.solutions] if self.solutions else list(self.values)

    def table(self) -> dict:
        rows = [sol.as_row() for sol in self.solutions]
        return {key: np.array([row[key] for row in rows]) for key in ROW_FIELDS}

    def __len__(self):
        return len(self.solutions)

    def __iter__(self):
        return iter(self.solutions)

    def __getitem__(self, index):
        return self.solutions[index]

    @property
    def all_succeeded(self) -> bool:
        return all(sol.success for sol in self.solutions)

    def summary(self) -> str:
        """One line: the points, their iterations and solver time, and what the branch
        checks cost (run, skipped, their cold solves' time and iterations, why they ran)."""
        sols = self.solutions
        ok = sum(sol.success for sol in sols)
        why = ", ".join(f"{count} {reason}" for reason, count in self.check_reasons.items())
        checks = (f"{self.cold_checks} run ({self.check_time:.3f} s, {self.check_iterations} "
                  f"iterations{': ' + why if why else ''}), {self.checks_skipped} skipped "
                  "(nothing in doubt)") if self.checked else "off"
        return (f"{len(sols)} points ({ok} converged), "
                f"{sum(sol.iterations for sol in sols)} iterations, "
                f"{sum(sol.wall_time for sol in sols):.3f} s in the solver, "
                f"{self.extra_solves} intermediate points; branch checks: {checks}")


class _Axis:
    """Coordinates of the walk: ``log v`` for the positive scale parameters, ``v`` for ``w``."""

    def __init__(self, vary):
        self.log = VARIABLES[vary]

    def coord(self, v):
        return math.log(v) if self.log else float(v)

    def mid(self, a, b):
        """The point half-way in the walk's coordinate (in logs: no overflow of a * b)."""
        return math.exp(0.5 * (math.log(a) + math.log(b))) if self.log else 0.5 * a + 0.5 * b


def _start_index(values: np.ndarray, start, axis: _Axis) -> int:
    coords = np.array([axis.coord(v) for v in values])
    target = 0.5 * (coords.min() + coords.max()) if start is None else axis.coord(float(start))
    return int(np.argmin(np.abs(coords - target)))


def _predict(history, v_next, value_of, axis: _Axis, fraction=1.0):
    """Secant predictor from the last two solutions (same mesh), in the walk's
    coordinate: the last solution moved ``fraction`` of the way to the secant
    extrapolation (primal and dual); ``fraction`` may be a function of the last
    solution (a model that switches methods along a walk)."""
    if callable(fraction) and history:
        fraction = fraction(history[-1])
    if (fraction == 0.0 or len(history) < 2 or history[0].x.size != history[1].x.size
            or history[0].method != history[1].method or history[1].x.size <= 3):
        return history[-1] if history else None
    s0, s1 = history
    c0, c1 = axis.coord(value_of(s0)), axis.coord(value_of(s1))
    t = fraction * (axis.coord(v_next) - c1) / (c1 - c0)
    return dataclasses.replace(
        s1, x=s1.x + t * (s1.x - s0.x), lam_g=s1.lam_g + t * (s1.lam_g - s0.lam_g),
        lam_x=s1.lam_x + t * (s1.lam_x - s0.lam_x))


def _secant_fraction(predictor, solver) -> float:
    """The predictor's secant fraction (``True``: the solver's own, 1 if it has none)."""
    if predictor is None or isinstance(predictor, (bool, np.bool_)):
        if predictor and hasattr(solver, "secant_fraction_for"):
            return solver.secant_fraction_for
        return float(getattr(solver, "secant_fraction", 1.0)) if predictor else 0.0
    try:
        fraction = float(predictor)
    except (TypeError, ValueError):
        fraction = math.nan
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"predictor = {predictor!r} must be True, False or a fraction in [0, 1]")
    return fraction


def point_params(vary, value, *, k=None, w=1.95, s=1.0, b=None, b_over_k=3.0, s_gel=None,
                 w_gel=None, s_gf=0.0, bond=0.0, bond_fluid=None) -> Params:
    """The parameters of one point of a walk along ``vary``: the fixed values with
    ``vary`` set to ``value``; ``b = b_over_k * k`` unless ``b`` is given (``bond_fluid``
    None: equal to ``bond``, walked with it)."""
    fixed = {"k": k, "w": w, "s": s, "b": b, "s_gel": s_gel, "w_gel": w_gel, "s_gf": s_gf,
             "bond": bond, "bond_fluid": bond_fluid}
    fixed[vary] = value
    if fixed["k"] is None:
        raise ValueError(f"a walk along {vary} needs the rigidity k (k=...)")
    if fixed["b"] is None:
        fixed["b"] = b_over_k * float(fixed["k"])
        if math.isinf(fixed["b"]) and math.isfinite(b_over_k):
            raise ValueError(f"b = {b_over_k:g} k overflows at k = {float(fixed['k']):g}: give b "
                             "itself (inf for an incompressible network)")
    return Params(**fixed)


def continuation(values, w=1.95, s=1.0, b_over_k=3.0, n=200, model="xec", start=None, *,
                 vary="k", k=None, b=None, s_gel=None, w_gel=None, s_gf=0.0, bond=0.0,
                 bond_fluid=None, solver=None, max_halvings=4, predictor=True, check_branches=True,
                 on_solution: Callable[[Solution], None] | None = None) -> Sweep:
    """Solve the model at every value of one parameter by continuation.

    Parameters
    ----------
    values : sequence of float
        Values of the parameter ``vary`` (distinct), in any order; results keep
        this order.  With the default ``vary="k"`` these are the rigidities.
    w, s : float
        Adhesion ``W/gamma`` and surface tension (fixed unless varied).
    b_over_k : float
        Bulk modulus as a multiple of ``k`` (``inf``: no foot), used when ``b``
        is neither given nor varied.
    n : int
        Profile segments (XEC).
    model : {"xec", "tea"}
    start : float, optional
        The value to start from (cold); default: the middle of ``values``
        (geometric for ``k``, ``s``, ``b``; arithmetic for ``w``).
    vary : {"k", "w", "s", "b", "s_gel", "w_gel", "s_gf", "bond", "bond_fluid"}
        The parameter walked along.  Steps, step halving and the predictor use
        ``log`` of it for ``k``, ``s``, ``b``, ``s_gel`` and the value itself for
        ``w``, ``w_gel``, ``s_gf``, ``bond``, ``bond_fluid`` (see :data:`VARIABLES`).
    k : float, optional
        Fixed rigidity, needed when ``vary`` is not ``"k"``.
    s_gel, w_gel, s_gf : float, optional
        Split gel / fluid surfaces (fixed, or walked along with ``vary``); they
        need ``solver=MeniscusModel(n, split=True)`` (made for you when not given).
    b : float, optional
        Fixed bulk modulus (instead of ``b_over_k * k``).
    bond, bond_fluid : float, optional
        Fixed Bond numbers of the gel and of the fluid (default 0, and ``bond``:
        see :class:`~xec_nlp.model.params.Params`), unless walked along.  A walk along
        ``bond`` into a hanging sphere's detachment records the points past it as
        failed (status ``"Detached"``).
    solver : AutoXECModel, XECModel, MeniscusModel or TEAModel, optional
        A model to reuse (its ``n`` wins over ``n``); default: the cached model of
        :func:`~xec_nlp.solve.api.solve_xec` for ``n`` (``method="auto"``: the full
        profile below k = 30, the meniscus above) or of ``solve_tea``.
    max_halvings : int
        How many times a failed step is halved before giving up.
    predictor : bool or float
        Start each step from the secant extrapolation of the last two
        solutions, primal and dual, rather than from the last one.  A number
        in ``[0, 1]`` is the fraction of the secant step taken (0: the last
        solution itself); ``True`` takes the model's measured choice,
        ``solver.secant_fraction`` (1 where a model does not say; 0.5 for the
        full-profile XEC model, see :attr:`XECModel.secant_fraction`); with ``True``
        a model with a ``predict`` method of its own (the meniscus model and the
        default ``method="auto"`` one after a meniscus point:
        :meth:`~xec_nlp.solve.meniscus_model.MeniscusModel.predict`, a cubic through the
        last four solutions) starts the step from that instead.
    check_branches : bool
        Check a step against a cold solve of the same point where it is in doubt
        (:func:`~xec_nlp.analyse.branches._doubt`: its contact radius misses the
        secant's prediction by more than :data:`~xec_nlp.analyse.branches.JUMP_TOLERANCE`,
        or its foot is not resolved and the step has no secant, few foot vertices or a
        change of active bounds), and keep the lower of the two, with a note.  ``Sweep.summary()`` says what the checks cost.
    on_solution : callable, optional
        Called with each requested point's Solution as soon as it is solved
        (for incremental output).
    """
    if model not in MODELS:
        raise ValueError(f"model = {model!r} must be one of {MODELS}")
    if vary not in VARIABLES:
        raise ValueError(f"vary = {vary!r} must be one of {tuple(VARIABLES)}")
    if model == "tea" and vary == "b":
        raise ValueError("the TEA model has no bulk modulus b: vary k, w or s")
    values_in = [real_number(f"values[{i}] ({vary})", v) for i, v in enumerate(values)]
    if not values_in:
        raise ValueError(f"no values of {vary} given: give at least one")
    arr = np.array(values_in)
    if not np.all(np.isfinite(arr)) or (VARIABLES[vary] and np.any(arr <= 0)):
        raise ValueError(f"every {vary} must be finite" + (" and > 0" if VARIABLES[vary] else ""))
    if len(set(values_in)) != len(values_in):
        raise ValueError(f"the values of {vary} repeat")
    b_over_k = float(b_over_k)
    if math.isnan(b_over_k) or b_over_k < 0:
        raise ValueError(f"b_over_k = {b_over_k} must be >= 0 (inf allowed)")
    fixed = {"k": k, "w": w, "s": s, "b": b, "b_over_k": b_over_k, "s_gel": s_gel,
             "w_gel": w_gel, "s_gf": s_gf, "bond": bond, "bond_fluid": bond_fluid}
    params_of = {v: point_params(vary, v, **fixed) for v in values_in}  # every point checked first
    split = any(p.split for p in params_of.values())
    if split and model == "tea":
        raise ValueError("split gel / fluid surfaces: use model='xec' (the dry cap is compared)")
    if solver is None and split:
        solver = cached_meniscus_model(n, split=True)
    if solver is None:   # the model solve_xec / solve_tea use: built once per process
        solver = cached_auto_model(n) if model == "xec" else cached_tea_model(n)
    fraction = _secant_fraction(predictor, solver)
    # a model's own predictor (``predictor=True``): it sees up to ``predictor_points`` solutions
    own = (getattr(solver, "predict", None)
           if isinstance(predictor, (bool, np.bool_)) and predictor else None)
    kept = max(2, int(getattr(solver, "predictor_points", 2))) if own is not None else 2
    axis = _Axis(vary)
    order = np.argsort(arr)
    sorted_values = arr[order]
    i0 = _start_index(sorted_values, start, axis)
    results: dict[int, Solution] = {}
    sweep = Sweep(values=values_in, solutions=[], model=model, vary=vary, start=int(order[i0]),
                  checked=bool(check_branches) and model == "xec")

    def value_of(sol):
        return getattr(sol.params, vary)

    def solve(v, warm):
        p = params_of[v] if v in params_of else point_params(vary, v, **fixed)
        gravity = {"bond": p.bond, "bond_fluid": p.bond_fluid} if p.gravity else {}
        if model == "tea":
            return solver.solve(p.k, p.w, p.s, raise_on_failure=False, **gravity)
        extra = {"s_gel": p.s_gel, "w_gel": p.w_gel, "s_gf": p.s_gf} if split else {}
        extra.update(gravity)
        return solver.solve(p.k, p.w, p.s, p.b, warm_start=warm, raise_on_failure=False, **extra)

    def step(v_from, v_to, warm, depth):
        sol = solve(v_to, warm)
        if sol.success or depth >= max_halvings or warm is None:
            return sol
        v_mid = axis.mid(v_from, v_to)
        sweep.extra_solves += 1
        sweep.log.append(f"step {vary} {v_from:g} -> {v_to:g} failed ({sol.status}); "
                         f"trying via {v_mid:g}")
        mid = step(v_from, v_mid, warm, depth + 1)
        if not mid.success:
            return sol
        return step(v_mid, v_to, mid, depth + 1)

    def record(j, sol):
        results[int(order[j])] = sol
        if on_solution is not None:
            on_solution(sol)

    first = solve(float(sorted_values[i0]), None)
    record(i0, first)
    for direction in (1, -1):
        history = [first] if first.success else []
        j = i0 + direction
        while 0 <= j < len(sorted_values):
            v = float(sorted_values[j])
            last_good = history[-1] if history else None
            v_prev = float(sorted_values[j - direction]) if last_good is None else value_of(last_good)
            warm = None if own is None or not history else own(
                history, [axis.coord(value_of(h)) for h in history], axis.coord(v))
            if warm is None:
                warm = _predict(history[-2:], v, value_of, axis, fraction)
            halved = sweep.extra_solves
            sol = step(v_prev, v, warm, 0)
            retried = sweep.extra_solves > halved
            if not sol.success and warm is not last_good:
                sol = step(v_prev, v, last_good, 0)  # predictor overshot
                retried = True
            if sweep.checked and sol.success:
                reason = _doubt(sol, history[-2:], v, value_of, axis, retried,
                                FEW_FOOT_VERTICES)
                if reason is not None:
                    t0 = time.perf_counter()
                    cold = solve(v, None)
                    sweep.check_time += time.perf_counter() - t0
                    sweep.cold_checks += 1
                    sweep.check_iterations += cold.iterations
                    sweep.check_reasons[reason] = sweep.check_reasons.get(reason, 0) + 1
                    sol = _lower(sol, cold, sweep.log)
                elif _unresolved(sol):
                    sweep.checks_skipped += 1
            record(j, sol)
            if sol.success:
                history = (history + [sol])[-kept:]
            j += direction
    sweep.solutions = [results[i] for i in range(len(values_in))]
    return sweep


def grid(along, values, across, across_values, **fixed) -> list:
    """A 2-D grid walked as continuations along ``along``, one row per value of ``across``.

    Parameters
    ----------
    along, across : str
        Two different parameters of :data:`VARIABLES`.
    values, across_values : sequence of float
        The values of each.
    **fixed
        Everything else :func:`continuation` takes (``w``, ``k``, ``model``,
        ``solver``, ``on_solution``, ...).

    Returns
    -------
    list of Sweep
        One per value of ``across``, in order.
    """
    if along == across or across not in VARIABLES:
        raise ValueError(f"a grid needs two different parameters of {tuple(VARIABLES)}, "
                         f"got {along!r} and {across!r}")
    rows = []
    for v in across_values:
        kwargs = dict(fixed)
        kwargs[across] = float(v)
        rows.append(continuation(values, vary=along, **kwargs))
    return rows
