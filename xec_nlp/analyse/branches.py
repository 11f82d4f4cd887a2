"""Branch checks of a continuation: where a walk's step may sit on a higher minimum.

Room: *analysis*.  Near complete wetting the discretised problem has several minima,
and a walk can settle in another one than the lowest.  :func:`_doubt` says where a
step is in doubt (the rules: its contact radius misses the secant's prediction, or
its foot is unresolved and the step has no secant, few foot vertices or bounds that
changed); :func:`xec_nlp.analyse.continuation.continuation` then solves that point
cold and keeps the lower of the two (:func:`_lower`).
"""

from __future__ import annotations

import numpy as np

from ..solve.outcome import foot_vertices

#: a step whose contact radius misses the full secant's prediction by more than this
#: (relative), or whose foot the mesh does not resolve (a full profile's note) where that
#: is in doubt (:func:`_doubt`), is checked against a cold solve at the same point, and the
#: lower of the two is kept, with a note: near complete wetting the discretised problem has
#: several minima, and walks of the full profile at k = 30..3000, w = 1.99-1.999, n = 100
#: ended up to 1e-3 away from the cold solve
JUMP_TOLERANCE = 0.02


def _secant_radius(history, v_next, value_of, axis):
    """The contact radius the full secant of the last two solutions predicts at ``v_next``."""
    s0, s1 = history
    c0, c1 = axis.coord(value_of(s0)), axis.coord(value_of(s1))
    t = (axis.coord(v_next) - c1) / (c1 - c0)
    return s1.contact_radius + t * (s1.contact_radius - s0.contact_radius)


#: a full profile whose foot spans fewer vertices than this is checked at every step: the
#: walks of ``scripts/bench/branch_checks.py`` (n = 50-400, w = 1.99-1.999) end on a
#: higher minimum than the cold solve with no other sign (predictor, bounds) at 12
#: vertices, and at 13-28 only where a bound or the secant says so
FEW_FOOT_VERTICES = 13
#: a bound counts as active when its multiplier exceeds this (IPOPT's interior multipliers
#: of inactive bounds are ~1e-12 at the steps' barrier parameter)
ACTIVE_BOUND = 1e-6
#: why a step is checked against a cold solve (:func:`_doubt`), in the order tried
DOUBTS = ("jump", "no secant", "few foot vertices", "bounds changed")


def _unresolved(sol) -> bool:
    return any("the foot spans only" in note for note in sol.notes)


def _bounds_changed(sol, last) -> bool:
    """True when a bound became active or inactive since ``last`` (a vertex reached or left
    the glass: the contact line moved across the mesh)."""
    if last.x.size != sol.x.size or last.method != sol.method:
        return True
    return bool(np.any((np.abs(sol.lam_x) > ACTIVE_BOUND) != (np.abs(last.lam_x) > ACTIVE_BOUND)))


def _doubt(sol, history, v, value_of, axis, retried=False, few_foot_vertices=None) -> str | None:
    """Why a walk's step may sit on another minimum than the lowest (one of :data:`DOUBTS`),
    or None when nothing is in doubt.

    * ``"jump"``: the contact radius misses the full secant's prediction by more than
      :data:`JUMP_TOLERANCE` (predictor and corrector disagree), whatever the foot;
    * a step whose foot the full profile does not resolve (its note), where the
      discretised problem may have several minima, only when also
      ``"no secant"`` (the first step from a cold solve or across a change of method, or
      a step that failed and was redone: nothing to compare it with),
      ``"few foot vertices"`` (fewer than ``few_foot_vertices``, default
      :data:`FEW_FOOT_VERTICES`), or
      ``"bounds changed"`` (the active set of the bounds changed since the last step).

    A resolved foot whose radius follows the secant, and an unresolved one that moves
    smoothly across a well-meshed foot, are not checked (``Sweep.checks_skipped`` counts
    the latter)."""
    same = len(history) == 2 and all(h.method == sol.method for h in history)
    if same:
        predicted = _secant_radius(history, v, value_of, axis)
        if abs(predicted - sol.contact_radius) > JUMP_TOLERANCE * max(sol.contact_radius, 1e-9):
            return "jump"
    if not _unresolved(sol):
        return None
    if not same or retried:
        return "no secant"
    few = FEW_FOOT_VERTICES if few_foot_vertices is None else few_foot_vertices
    if foot_vertices(sol.profile, sol.h, sol.R) < few:
        return "few foot vertices"
    if _bounds_changed(sol, history[-1]):
        return "bounds changed"
    return None


def _lower(walk, cold, log):
    """The lower of a walk's step and a cold solve of the same point, with a note."""
    if not cold.success:
        return walk
    gap = walk.energy - cold.energy
    if abs(gap) <= 1e-9 * max(1.0, abs(cold.energy)):
        return walk
    radii = f"contact radius {walk.contact_radius:.4g} walked, {cold.contact_radius:.4g} cold"
    if gap > 0:
        cold.notes.append(f"the walk had settled in another minimum, U higher by {gap:.3g} "
                          f"({radii}): this cold solve's lower one is taken")
        log.append(f"k={cold.params.k:g}: walk {gap:.3g} above the cold solve; cold taken")
        return cold
    walk.notes.append(f"a cold solve here finds another minimum, U higher by {-gap:.3g} "
                      f"({radii}): the walk's lower one is kept; the mesh does not tell them "
                      "apart, refine it")
    return walk
