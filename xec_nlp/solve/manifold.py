"""The TEA model solved on its volume manifold, without an NLP solver.

Room: *solver* (a closed-form method for the one scene that needs no IPOPT).

With the volume fixed, ``R(h) = 4 / (3 h^2) + h / 3`` and the squared contact
radius is ``A(h) = a^2 = 8 / (3 h) - h^2 / 3``, so the TEA energy is a function
of the cap height alone (units of ``R0`` and ``gamma R0^2``)::

    U(h) = k/15 A^(5/2) + s pi (16 / (3 h) + h^2 / 3 - 4) - w pi A.

Its derivative factors as ``U'(h) = -A'(h) F(h)`` with ``-A' > 0`` and

    F(h) = pi w + pi s q(h) - (k / 6) A^(3/2),   q(h) = (h^3 - 8) / (h^3 + 4).

``q`` increases with ``h`` and ``A`` decreases, so ``F`` is strictly
increasing: the minimiser is the unique root of ``F`` on ``(0, 2)``.  It lies
above the Young–Dupré height ``h_YD`` where ``q = -w / s`` (the ``k -> 0``
limit, ``F(h_YD) <= 0``) and below ``h = 2`` (``F(2) = pi w > 0``).

A stiff sphere's cap is nearly the whole sphere, ``h -> 2``, where ``A`` is the
difference of two nearly equal numbers: at ``k = 1e30`` every digit of
``8/(3h) - h^2/3`` is rounding, and the energy came out positive.  So the root is
sought in the cap's volume deficit ``u = 8 - h^3 = 3 h A`` instead, in which
``h = (8 - u)^(1/3)``, ``A = u / (3h)``, ``q = -u / (12 - u)`` and the surface
excess ``2Rh + A - 4 = eps^2 (6 - eps) / (3h)`` with ``eps = 2 - h = u / (4 + 2h + h^2)``
are all computed without cancellation.  ``F`` decreases in ``u``, from ``pi w``
at ``u = 0`` to ``<= 0`` at the Young-Dupré ``u = 12 r / (1 + r)``, ``r = w / s``;
Newton's method in ``log u`` (safeguarded by bisection on that bracket) finds it
from JKR's estimate to full relative precision, at ``k = 1e300`` as at ``k = 1e-12``.  The multipliers
of the NLP's two constraints follow from its stationarity conditions, so the
Solution can warm-start or feed the landscape queries like an IPOPT one.
:func:`nlp_start` is the global start of the three-variable NLP, which the
terms other than the paper's and the constrained queries need.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import geometry
from ..model.geometry import SPHERE_VOLUME
from ..model.limits import young_dupre_height  # noqa: F401  (the bracket's lower end)
from ..model.params import Params
from ..model.solution import Solution

PI = math.pi


def _G(t, k, w, s):
    """``F`` at ``u = e^t`` and its derivative in ``t`` (see the module docstring)."""
    u = math.exp(t)
    h = (8.0 - u) ** (1.0 / 3.0)
    A = u / (3.0 * h)
    sqA = math.sqrt(A)
    F = PI * w - PI * s * u / (12.0 - u) - k / 6.0 * A * sqA
    dF_du = -12.0 * PI * s / (12.0 - u) ** 2 - 0.25 * k * sqA * (1.0 / (3.0 * h) + u / (9.0 * h**4))
    return F, u * dF_du


def cap_deficit(k, w, s=1.0, max_iter=200):
    """The root ``u = 8 - h^3 = 3 h a^2`` of the TEA cap (see the module docstring) and
    the iterations spent: Newton's method in ``log u``, safeguarded by bisection, to a
    relative 1e-8, then Newton steps in ``u`` to rounding."""
    r = w / s
    # the Young-Dupre drop (F <= 0 there); for w >= 2 s there is none, and F -> -inf as the
    # cap flattens (u -> 8): the elastic energy alone holds it
    hi = math.log(min(12.0 * r / (1.0 + r), 8.0 * (1.0 - 1e-12)))
    # JKR's contact (u = 3 h a^2 ~ 6 a^2, a^3 = 6 pi w / k) as the first guess, inside
    # the bracket (at a flattened cap's end F and its slope are huge)
    t = min(hi - 1e-3, math.log(6.0 * (6.0 * PI * w / k) ** (2.0 / 3.0)))
    lo = t
    for _ in range(200):                         # a lower end with F > 0 (F -> pi w as u -> 0)
        if _G(lo, k, w, s)[0] > 0.0:
            break
        lo -= 2.0
    previous = hi - lo
    for it in range(1, max_iter + 1):
        F, dF = _G(t, k, w, s)
        if F > 0.0:
            lo = t
        else:
            hi = t
        step = F / dF
        if abs(step) <= 1e-8 or hi - lo <= 1e-15 * max(1.0, abs(t)):
            break
        new = t - step
        if lo < new < hi and abs(step) < 0.5 * previous:
            t, previous = new, abs(step)
        else:                                    # out of the bracket, or too slow: bisect
            t, previous = 0.5 * (lo + hi), 0.5 * (hi - lo)
    # polish in u itself (the spacing of doubles near t = log u ~ -460 is 6e-14 in u/u)
    u = math.exp(t - step)
    for polish in range(1, 4):
        F, dF = _G(math.log(u), k, w, s)
        step = F / dF * u                              # dF is dF/dt = u dF/du
        u -= step
        if abs(step) <= 1e-15 * u:
            break
    return u, it + polish


def cap_height(k, w, s=1.0, max_iter=200):
    """The TEA cap height ``h = (8 - u)^(1/3)`` (:func:`cap_deficit`) and the iterations spent."""
    u, iterations = cap_deficit(k, w, s, max_iter)
    return (8.0 - u) ** (1.0 / 3.0), iterations


def energy_on_manifold(h, k, w, s=1.0):
    """TEA energy at cap height ``h`` with ``R`` eliminated by the volume (NumPy)."""
    R = geometry.tea_radius(h)
    a_sq = np.maximum(geometry.cap_contact_radius_sq(h, R), 0.0)
    return k / 15.0 * a_sq**2.5 + s * np.pi * (2 * R * h + a_sq - 4.0) - w * np.pi * a_sq


def nlp_start(nlp, p) -> np.ndarray:
    """Global start of the TEA NLP: the best of a grid of h on the volume
    manifold, by the model's own terms, inside the variable bounds."""
    x, inside, mapped = _start_grid(nlp)
    energies = np.full(x.shape[1], np.inf)
    if mapped is not None:
        terms = mapped(x[:, inside], p)
        energies[inside] = np.sum(np.vstack([np.asarray(t).ravel() for t in terms]), axis=0)
    energies[~np.isfinite(energies)] = np.inf
    return x[:, int(np.argmin(energies))]


def _start_grid(nlp):
    """The grid of :func:`nlp_start`, which of its points lie inside the bounds, and
    the terms mapped over those: built once per NLP (building the map anew cost
    about 0.4 ms of every solve)."""
    cache = nlp.__dict__.get("_tea_start_grid")
    if cache is None:
        h = np.linspace(1e-3, 2.0, 400)
        R = geometry.tea_radius(h)
        a = np.sqrt(np.maximum(geometry.cap_contact_radius_sq(h, R), 0.0))
        x = np.vstack([h, R, a])
        inside = np.all((x >= nlp.lbx[:, None]) & (x < nlp.ubx[:, None]), axis=0)
        mapped = nlp.terms.map(int(inside.sum())) if inside.any() else None
        cache = nlp.__dict__["_tea_start_grid"] = (x, inside, mapped)
    return cache


def solve_manifold(params: Params, n_profile: int, t0: float, clock) -> Solution:
    """The TEA Solution at ``params`` (``b`` ignored), as the IPOPT path reports it."""
    k, w, s = params.k, params.w, params.s
    u, iterations = cap_deficit(k, w, s)
    h = (8.0 - u) ** (1.0 / 3.0)
    R = 4.0 / (3.0 * h * h) + h / 3.0
    a_sq = u / (3.0 * h)                 # = 2 R h - h^2, without its cancellation near h = 2
    a = math.sqrt(a_sq)
    eps = u / (4.0 + 2.0 * h + h * h)    # = 2 - h
    terms = {"hertz": k * a_sq * a / 15.0 * a_sq, "bulk": 0.0,   # k a^3 first: no underflow
             "surface": s * PI * eps * eps * (6.0 - eps) / (3.0 * h),   # 2Rh + a^2 - 4, exactly
             "adhesion": -w * PI * a_sq}
    # multipliers of g = (cap volume / sphere volume - 1, a^2 - (2 R h - h^2)), from
    # d/da and d/dR of the Lagrangian f + lam . g
    lam_cap = -(k * a_sq * a / 6.0 + PI * s - PI * w)
    lam_volume = 8.0 / (3.0 * h) * (lam_cap - PI * s)
    macro = math.atan2(a, R - h)      # as geometry.macro_contact_angle
    energy = terms["hertz"] + terms["surface"] + terms["adhesion"]
    return Solution(
        model="tea", params=params, n=n_profile, h=h, R=R, a=a, contact_radius=a,
        foot_volume=0.0, energy=energy, terms=terms, profile=geometry.cap_profile(h, R, n_profile),
        laplace_pressure=-lam_volume / SPHERE_VOLUME, contact_angle_macro=macro,
        contact_angle_micro=macro, success=True, status="Solve_Succeeded",
        iterations=iterations, wall_time=clock() - t0, x=np.array([h, R, a]),
        lam_g=np.array([lam_volume, lam_cap]), lam_x=np.zeros(3))
