"""Continuation in the rigidity k: each point warm-started from its neighbour.

Room: *analysis*.  Walks a list of ``k`` values outward from a starting point
in both directions, passing each converged solution (primal values and
multipliers) as the warm start of the next.  A failed step is retried through
intermediate points (halving the step in ``log k``); a point that still fails
is recorded with ``success=False`` and the walk goes on from the last good
solution.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .solution import ROW_FIELDS, Solution
from .solver import TEAModel, XECModel, cached_tea_model, cached_xec_model

MODELS = ("xec", "tea")


@dataclass
class Sweep:
    """Solutions of a continuation, one per ``k`` in the order given.

    ``Sweep.table()`` is a dict of columns, ready for ``pandas.DataFrame`` or
    for plotting with matplotlib.
    """

    ks: list
    solutions: list
    model: str
    extra_solves: int = 0  # intermediate points solved by step halving
    log: list = field(default_factory=list)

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


def _start_index(ks: np.ndarray, start) -> int:
    target = math.sqrt(ks.min() * ks.max()) if start is None else float(start)
    return int(np.argmin(np.abs(np.log(ks) - math.log(target))))


def _predict(history, k_next):
    """Secant predictor in log k from the last two solutions (same mesh)."""
    if len(history) < 2 or history[0].x.size != history[1].x.size or history[1].x.size <= 3:
        return history[-1] if history else None
    s0, s1 = history
    t = (math.log(k_next) - math.log(s1.params.k)) / (math.log(s1.params.k) - math.log(s0.params.k))
    return dataclasses.replace(
        s1, x=s1.x + t * (s1.x - s0.x), lam_g=s1.lam_g + t * (s1.lam_g - s0.lam_g),
        lam_x=s1.lam_x + t * (s1.lam_x - s0.lam_x))


def continuation(ks, w=1.95, s=1.0, b_over_k=3.0, n=200, model="xec", start=None, *,
                 solver: XECModel | TEAModel | None = None, max_halvings=4, predictor=True,
                 on_solution: Callable[[Solution], None] | None = None) -> Sweep:
    """Solve the model at every ``k`` of ``ks`` by continuation.

    Parameters
    ----------
    ks : sequence of float
        Rigidities (distinct, > 0), in any order; results keep this order.
    w, s : float
        Adhesion and surface tension.
    b_over_k : float
        Bulk modulus as a multiple of ``k`` (``inf``: no foot).
    n : int
        Profile segments (XEC).
    model : {"xec", "tea"}
    start : float, optional
        The ``k`` to start from (cold); default: the geometric middle of ``ks``.
    solver : XECModel or TEAModel, optional
        A model to reuse (its ``n`` wins over ``n``); default: the cached
        model of :func:`~xec_nlp.solver.solve_xec` for ``n``.
    max_halvings : int
        How many times a failed step is halved in ``log k`` before giving up.
    predictor : bool
        Start each step from the secant extrapolation (in ``log k``) of the
        last two solutions, primal and dual, rather than from the last one.
    on_solution : callable, optional
        Called with each requested point's Solution as soon as it is solved
        (for incremental output).
    """
    if model not in MODELS:
        raise ValueError(f"model = {model!r} must be one of {MODELS}")
    ks_in = [float(k) for k in ks]
    if not ks_in:
        raise ValueError("ks is empty: give at least one rigidity k")
    arr = np.array(ks_in)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError("every k must be finite and > 0")
    if len(set(ks_in)) != len(ks_in):
        raise ValueError("ks has repeated values")
    b_over_k = float(b_over_k)
    if math.isnan(b_over_k) or b_over_k < 0:
        raise ValueError(f"b_over_k = {b_over_k} must be >= 0 (inf allowed)")
    if solver is None:   # the model solve_xec / solve_tea use: built once per process
        solver = cached_xec_model(n) if model == "xec" else cached_tea_model(n)
    order = np.argsort(arr)
    ks_sorted = arr[order]
    i0 = _start_index(ks_sorted, start)
    results: dict[int, Solution] = {}
    sweep = Sweep(ks=ks_in, solutions=[], model=model)

    def solve(k, warm):
        if model == "tea":
            return solver.solve(k, w, s, raise_on_failure=False)
        return solver.solve(k, w, s, b_over_k * k, warm_start=warm, raise_on_failure=False)

    def step(k_from, k_to, warm, depth):
        sol = solve(k_to, warm)
        if sol.success or depth >= max_halvings or warm is None:
            return sol
        k_mid = math.sqrt(k_from * k_to)
        sweep.extra_solves += 1
        sweep.log.append(f"step {k_from:g} -> {k_to:g} failed ({sol.status}); trying via {k_mid:g}")
        mid = step(k_from, k_mid, warm, depth + 1)
        if not mid.success:
            return sol
        return step(k_mid, k_to, mid, depth + 1)

    def record(j, sol):
        results[int(order[j])] = sol
        if on_solution is not None:
            on_solution(sol)

    first = solve(ks_sorted[i0], None)
    record(i0, first)
    for direction in (1, -1):
        history = [first] if first.success else []
        j = i0 + direction
        while 0 <= j < len(ks_sorted):
            last_good = history[-1] if history else None
            k_prev = ks_sorted[j - direction] if last_good is None else last_good.params.k
            warm = _predict(history, ks_sorted[j]) if predictor else last_good
            sol = step(k_prev, ks_sorted[j], warm, 0)
            if not sol.success and warm is not last_good:
                sol = step(k_prev, ks_sorted[j], last_good, 0)  # predictor overshot
            record(j, sol)
            if sol.success:
                history = (history + [sol])[-2:]
            j += direction
    sweep.solutions = [results[i] for i in range(len(ks_in))]
    return sweep
