"""One start of a fit and the verdicts on it: where it ended, and what is doubtful.

Room: *measurement* (one fit).  :func:`fit_from` runs Levenberg–Marquardt
(:mod:`~xec_nlp.measure.fit.objective`) from one start ``(k, w, R0)``, dropping points
farther than 6 sigma from the curve and repeating until the kept points settle.
:func:`troubles` names what makes the result doubtful (too many points dropped, a
misfit, the library's edge, a start never left); :func:`capped_cost` compares two
starts' results on *all* points.  :func:`~xec_nlp.measure.fit.profile.fit_profile` chooses
among starts and reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .objective import W_RANGE, Objective, levenberg_marquardt, residuals, solve_at

#: more than this share of points dropped as outliers is said, and other starts are tried
DROP_LIMIT = 0.03
#: residuals more than this many times the clean noise are a misfit (said, and widened by)
MISFIT_LIMIT = 1.5
#: below this k the shape is a liquid's within any edge's noise: k is a bound
K_LIQUID = 1e-2
#: a misfit whose log k and w end closer than this to their start did not move from it (on
#: a steel ball's photo the steps crawled 0.001 in log k, 1e-4 in w in 20 iterations)
UNMOVED = (0.01, 1e-3)


@dataclass
class Attempt:
    """The result of :func:`fit_from`."""

    theta: np.ndarray
    keep: np.ndarray
    solution: object
    iterations: int
    distances: np.ndarray            # |d| of every point [input unit]
    start: tuple
    objective: Objective | None      # of the last minimisation (its solves, its last Jacobian)


def fit_from(model, b_over_k, edge, pts, sq_w, start, max_iter, last=None, bond=0.0,
             free=None, seed=None) -> Attempt:
    """Levenberg–Marquardt from one start, dropping points beyond 6 sigma (module docs);
    ``last``: a fit's solution to warm-start the first solve from (a stack's last frame:
    the edge is then taken to be close to it); ``seed``: a solution near the start to
    warm-start the first solve from, nothing else (the library's node); ``bond``: the
    Bond number to start from (held there unless ``free[6]``); ``free``: the parameters
    that move (default all but the Bond number)."""
    k0, w0, R00 = start
    theta = np.array([math.log(k0), w0, math.log(R00), edge.axis, 0.0, 0.0, float(bond)])
    sol = solve_at(model, k0, w0, b_over_k, bond, last if last is not None else seed)
    d = np.abs(residuals(pts, np.ones(len(pts)), theta, sol.profile)[0])
    keep = d <= max(0.03 * R00, 6.0 * edge.noise)   # strays would pull the first steps away
    if last is not None:                # a warm start is close: its own 6 sigma at once
        keep &= d <= 6.0 * max(1.4826 * float(np.median(d)), edge.clean_noise)
    total, obj = 0, None
    for _ in range(4):
        if keep.sum() < 10:
            break
        obj = Objective(model, b_over_k, pts[keep], sq_w[keep])
        obj.last = sol if sol.success else last
        obj.seed(theta, sol)
        theta, _, sol, _, it = levenberg_marquardt(obj, theta, max_iter, free=free)
        total += it
        d = np.abs(residuals(pts, np.ones(len(pts)), theta, sol.profile)[0])
        sigma = 1.4826 * float(np.median(d[keep]))     # median |d| = 0.6745 sigma
        near = d <= 6.0 * max(sigma, 1e-12)
        changed = int(np.sum(near != keep))
        keep = near
        if changed <= 0.002 * len(keep):       # a point or two at the 6 sigma line: settled
            break
    return Attempt(theta, keep, sol, total, d, start, obj)


def capped_cost(attempt, weights, cap):
    """Length-weighted squared distances of *all* points, each capped at ``cap``."""
    if not attempt.solution.success:
        return math.inf
    return float(np.sum(weights * np.minimum(attempt.distances, cap) ** 2))


def on_library_edge(library, k, w, theta, start, misfit):
    """Whether a fit ends outside the library's rectangle, on its boundary (where a start
    that could not move stays), or where it started (:func:`unmoved_fit`): the start was all
    it had."""
    if k < K_LIQUID:
        return False                   # the liquid limit, reported as a bound instead
    ks, ws = library.ks, library.ws
    return (not library.contains(k, w) or k >= 0.99 * ks.max() or k <= 1.01 * ks.min()
            or w <= 1.01 * ws.min() or unmoved_fit(theta, start, misfit))


def unmoved_fit(theta, start, misfit):
    """Whether ``(log k, w)`` ended where the start put them (within :data:`UNMOVED`) while
    the model misses the edge: the steps crawled (or none lowered the misfit) on a shape
    the model does not make.  A fit that explains its edge is a fit, near its start or not."""
    return (misfit > MISFIT_LIMIT and abs(theta[0] - math.log(start[0])) < UNMOVED[0]
            and abs(theta[1] - start[1]) < UNMOVED[1])


def predicted(previous):
    """The start after ``previous`` (a stack's last frame): its ``(k, w, R0)``, moved on
    by the change it made from its own warm start (a secant step, as in continuation;
    a time-lapse changes smoothly from frame to frame)."""
    log_k, w, log_R0 = math.log(previous.k), previous.w, math.log(previous.R0)
    if previous.step is not None:
        log_k, w, log_R0 = np.array([log_k, w, log_R0]) + previous.step
    return math.exp(log_k), float(min(max(w, W_RANGE[0]), W_RANGE[1])), math.exp(log_R0)


def misfit_of(distances, weights, noise):
    """rms distance of *all* points, each capped at 6 noise (a stray counts, but as one
    point of the edge far off, not as its distance), over the clean noise."""
    if not noise > 0:
        return math.nan
    d = np.minimum(distances, 6.0 * noise)
    return float(math.sqrt(np.sum(weights * d * d) / np.sum(weights)) / noise)


def troubles(attempt, weights, noise, library):
    """Why a fit from one start is doubtful (empty when it is not)."""
    out = []
    if 1.0 - attempt.keep.mean() > DROP_LIMIT:
        out.append("dropped")
    misfit = misfit_of(attempt.distances, weights, noise)
    if misfit > MISFIT_LIMIT:
        out.append("misfit")
    if on_library_edge(library, math.exp(attempt.theta[0]), attempt.theta[1], attempt.theta,
                        attempt.start, misfit):
        out.append("library_edge")
    return out
