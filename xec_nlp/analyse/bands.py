"""Constrained energy profiles and eps-bands around equilibrium (the paper's
Fig. 3B-E), for TEA and XEC.

Room: *analysis*.  ``U*(h)`` is the minimum over every other variable with the
cap height held fixed (an NLP with ``h`` fixed, warm-started along ``h``);
likewise ``U*(R)``.  The band of ``eps`` is the range of h (of R) where that
profile stays within ``eps |U_min|`` of the minimum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import geometry
from ..model.solution import Solution
from ..solve.api import cached_tea_model, cached_xec_model
from ..solve.manifold import energy_on_manifold as _tea_energy_on_manifold
from ..solve.xec_model import XECModel
from .landscape import DegenerateActiveSetError, reduced_hessian


@dataclass
class EnergyBand:
    """Range of h and R over configurations with ``U <= U_min + eps |U_min|``.

    Attributes
    ----------
    h_range, R_range : tuple of float
        ``(low, high)`` limits.
    samples : dict
        ``"h"`` and ``"R"``: arrays ``(m, 2)`` of (held value, constrained
        minimum energy) along each profile, sorted.
    minimum : Solution
    eps : float
    """

    h_range: tuple
    R_range: tuple
    samples: dict
    minimum: Solution
    eps: float
    solves: int


def constrained_profile(model, params, name, values, start: Solution):
    """U*(value) = minimum over every other variable with ``name`` held at
    each of ``values`` (in order; each solve warm-started from the previous)."""
    out, warm = [], start
    gravity = {"bond": params.bond, "bond_fluid": params.bond_fluid} if params.gravity else {}
    for v in values:
        sol = model.solve(params.k, params.w, params.s, params.b, fix={name: float(v)},
                          warm_start=warm, **gravity) if isinstance(model, XECModel) else \
            model.solve(params.k, params.w, params.s, fix={name: float(v)}, **gravity)
        out.append(sol)
        warm = sol
    return out


def _tea_band(k, w, s, eps):
    sol = cached_tea_model(200).solve(k, w, s)
    threshold = sol.energy + eps * abs(sol.energy)
    f = lambda h: float(_tea_energy_on_manifold(np.array(h), k, w, s)) - threshold

    def root(lo, hi):
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if (f(mid) > 0) == (f(lo) > 0):
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)
    h_lo = root(1e-6, sol.h) if f(1e-6) > 0 else 1e-6
    h_hi = root(sol.h, 2.0) if f(2.0) > 0 else 2.0
    hs = np.linspace(h_lo, h_hi, 41)
    samples = np.column_stack([hs, _tea_energy_on_manifold(hs, k, w, s)])
    Rs = geometry.tea_radius(hs)
    return EnergyBand((h_lo, h_hi), (float(geometry.tea_radius(h_hi)), float(geometry.tea_radius(h_lo))),
                      {"h": samples, "R": np.column_stack([Rs, samples[:, 1]])[::-1]}, sol, eps, 0)


def energy_band(k, w, s=1.0, b=None, eps=0.01, model="xec", n=200, points=10) -> EnergyBand:
    """The eps-band of the model at ``(k, w, s, b)``: ranges of h and of R over
    configurations within ``eps |U_min|`` of the minimum.

    For TEA the energy on the volume manifold is one-dimensional and the band
    is exact (bisection).  For XEC the band limits are where the constrained
    profile ``U*(h)`` (``U*(R)``) crosses the threshold: ``points`` warm-started
    constrained solves walk out from the minimum on each side, then a secant
    refinement pins each crossing.
    """
    if not (0 < eps < 1):
        raise ValueError(f"eps = {eps} must lie in (0, 1)")
    if model == "tea":
        return _tea_band(k, w, s, eps)
    if model != "xec":
        raise ValueError(f"model = {model!r} must be 'xec' or 'tea'")
    xm = cached_xec_model(n)
    sol = xm.solve(k, w, s, b)
    params = sol.params
    threshold = sol.energy + eps * abs(sol.energy)
    try:
        quad = reduced_hessian(sol, xm).quadratic_band(eps)
    except (DegenerateActiveSetError, np.linalg.LinAlgError):
        quad = {"h": 0.1 * sol.h, "R": 0.1 * sol.R}
    ranges, samples, solves = {}, {}, 0
    for name in ("h", "R"):
        centre = getattr(sol, name)
        limits, pts = [], [(centre, sol.energy)]
        for sign in (-1, 1):
            step = 1.25 * quad[name] / points
            prev_v, prev_u, warm = centre, sol.energy, sol
            crossing = None
            for _ in range(4 * points):
                v = prev_v + sign * step
                if v <= 1e-6 or (name == "h" and v >= 2.0):
                    crossing = min(max(v, 1e-6), 2.0)
                    break
                trial = constrained_profile(xm, params, name, [v], warm)[0]
                solves += 1
                if not trial.success:
                    crossing = prev_v
                    break
                pts.append((v, trial.energy))
                if trial.energy >= threshold:
                    crossing = _secant(xm, params, name, (prev_v, prev_u, warm), (v, trial.energy, trial),
                                       threshold, pts)
                    solves += 3
                    break
                prev_v, prev_u, warm = v, trial.energy, trial
            limits.append(crossing if crossing is not None else prev_v)
        ranges[name] = tuple(sorted(limits))
        samples[name] = np.array(sorted(pts))
    return EnergyBand(ranges["h"], ranges["R"], samples, sol, eps, solves)


def _secant(model, params, name, inside, outside, threshold, pts, iters=3):
    (v0, u0, s0), (v1, u1, _) = inside, outside
    for _ in range(iters):
        v = v0 + (threshold - u0) * (v1 - v0) / (u1 - u0)
        sol = constrained_profile(model, params, name, [v], s0)[0]
        pts.append((v, sol.energy))
        if sol.energy < threshold:
            v0, u0, s0 = v, sol.energy, sol
        else:
            v1, u1 = v, sol.energy
    return v0 + (threshold - u0) * (v1 - v0) / (u1 - u0)


def tea_energy_map(k, w, s=1.0, h=None, R=None):
    """TEA energy over a grid of (h, R) (unconstrained, the paper's Fig. 3E).

    Returns ``(h_grid, R_grid, U)`` with ``U`` NaN where ``h > 2 R``.
    """
    h = np.linspace(0.2, 2.0, 181) if h is None else np.asarray(h, dtype=float)
    R = np.linspace(0.6, 4.0, 171) if R is None else np.asarray(R, dtype=float)
    H, RR = np.meshgrid(h, R, indexing="ij")
    a2 = geometry.cap_contact_radius_sq(H, RR)
    with np.errstate(invalid="ignore"):
        U = k / 15 * a2**2.5 + s * np.pi * (2 * RR * H + a2 - 4) - w * np.pi * a2
    U[a2 < 0] = np.nan
    return h, R, U
