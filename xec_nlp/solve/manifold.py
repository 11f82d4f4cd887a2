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
at ``u = 0``, and is concave (:func:`cap_root`): Newton's method in ``u`` from the
smaller of the Young–Dupré deficit ``u = 12 r / (1 + r)`` (``r = w / s``) and JKR's
``u = 6 a^2`` falls monotonically onto the root, to full relative precision in 2-10
steps, at ``k = 1e300`` as at ``k = 1e-12`` (a third of the time the earlier Newton in
``log u``, safeguarded by bisection, took).  A flattened cap (``w`` near or above ``2 s``
with a soft sphere, ``h < 0.2``) is sought in ``log h`` instead, where ``8 - u`` would
have lost ``h``'s digits.  The multipliers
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


def cap_root(k, w, s=1.0, max_iter=200):
    """The TEA cap's volume deficit ``u = 8 - h^3 = 3 h a^2``, its height ``h`` and the
    iterations spent (see the module docstring).

    ``F`` is concave in ``u`` (``q`` and ``A^(3/2)`` are convex and increasing), and the
    root lies below the smaller of the Young–Dupré deficit and JKR's ``u = 6 a^2``
    (each alone balances ``pi w``), where ``F <= 0``: Newton's method in ``u`` from there
    falls monotonically onto the root, to rounding in a few steps, at ``k = 1e300`` as at
    ``k = 1e-12``.  When that start is a flattened cap (``h < 0.2``: ``w`` near or beyond
    ``2 s``, where ``h`` would be lost in ``8 - u``) the root is sought in ``log h``
    instead (:func:`_flat_root`)."""
    r = w / s
    u = 6.0 * (6.0 * PI * w / k) ** (2.0 / 3.0)            # JKR, a^3 = 6 pi w / k
    if r < 2.0:
        u = min(u, 12.0 * r / (1.0 + r))                     # the Young-Dupre drop
    if not u < FLAT_DEFICIT:
        return _flat_root(k, w, s, max_iter)
    pw, ps, k6, k4 = PI * w, PI * s, k / 6.0, 0.25 * k
    for it in range(1, max_iter + 1):
        h = (8.0 - u) ** (1.0 / 3.0)
        A = u / (3.0 * h)
        sqA = math.sqrt(A)
        g = 12.0 - u
        F = pw - ps * u / g - k6 * A * sqA
        dF = -12.0 * ps / (g * g) - k4 * sqA * (1.0 / (3.0 * h) + u / (9.0 * h**4))
        step = F / dF
        u -= step
        if abs(step) <= 1e-15 * u:
            break
    return u, (8.0 - u) ** (1.0 / 3.0), it


#: the deficit ``u = 8 - h^3`` above which :func:`cap_root` seeks ``log h`` (``h < 0.2``,
#: where ``u``'s rounding would cost ``h`` more than 4e-14 of its digits)
FLAT_DEFICIT = 8.0 - 0.2**3


def _flat_root(k, w, s, max_iter):
    """:func:`cap_root` for a flattened cap: Newton's method in ``t = log h``, safeguarded
    by bisection.  ``F = pi (w - 2 s) + 3 pi s h^3 / (h^3 + 4) - (k / 6) A^(3/2)``, its
    two surface terms summed without their cancellation as ``h -> 0``; the bracket runs
    from a height where the elastic term alone outweighs the others (``F < 0``) to one
    where it is below ``pi (w - 2 s)`` (``F > 0``; or ``h = 2``, ``F = pi w``)."""
    excess, k6, k4 = PI * (w - 2.0 * s), k / 6.0, 0.25 * k

    def G(t):                     # F at h = e^t and its derivative in t
        h = math.exp(t)
        h3 = h * h * h
        A = (8.0 - h3) / (3.0 * h)
        sqA = math.sqrt(A)
        c = h3 + 4.0
        F = excess + 3.0 * PI * s * h3 / c - k6 * A * sqA
        h_dF = 36.0 * PI * s * h3 / (c * c) + k4 * sqA * (8.0 / (3.0 * h) + 2.0 * h * h / 3.0)
        return F, h_dF
    # (k / 6) A^(3/2) <= (k / 6) (8 / (3 h))^(3/2) = c at h = (8 / 3) (k / (6 c))^(2/3)
    def balance(c):
        return math.log(8.0 / 3.0) + 2.0 / 3.0 * (math.log(k6) - math.log(c))
    hi = min(math.log(2.0), balance(excess)) if excess > 0.0 else math.log(2.0)
    lo = max(min(balance(max(excess, 0.0) + 3.0 * PI * s), math.log(0.2)), -340.0)
    while G(lo)[0] >= 0.0 and lo > -340.0:     # (h^2 underflows near e^-372)
        lo -= 2.0
    if G(lo)[0] >= 0.0:         # the root lies below h = e^-340: beyond floating point
        return 8.0, math.nan, 0
    hi = max(hi, lo)
    t, previous = hi, hi - lo
    for it in range(1, max_iter + 1):
        F, dF = G(t)
        if F > 0.0:
            hi = t
        else:
            lo = t
        step = F / dF
        if abs(step) <= 1e-15 * max(1.0, abs(t)):
            t -= step
            break
        new = t - step
        if lo < new < hi and abs(step) < 0.5 * previous:
            t, previous = new, abs(step)
        else:                                    # out of the bracket, or too slow: bisect
            t, previous = 0.5 * (lo + hi), 0.5 * (hi - lo)
        if hi - lo <= 1e-15 * max(1.0, abs(t)):
            break
    h = math.exp(t)
    return 8.0 - h * h * h, h, it


def cap_deficit(k, w, s=1.0, max_iter=200):
    """The root ``u = 8 - h^3 = 3 h a^2`` of the TEA cap and the iterations spent
    (:func:`cap_root`)."""
    u, _, iterations = cap_root(k, w, s, max_iter)
    return u, iterations


def cap_height(k, w, s=1.0, max_iter=200):
    """The TEA cap height ``h`` (:func:`cap_root`) and the iterations spent."""
    _, h, iterations = cap_root(k, w, s, max_iter)
    return h, iterations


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
    u, h, iterations = cap_root(k, w, s)
    R = 4.0 / (3.0 * h) / h + h / 3.0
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
    macro = math.atan2(a, R - h)      # as geometry.macro_contact_angle, without its cancellation
    energy = terms["hertz"] + terms["surface"] + terms["adhesion"]
    finite = math.isfinite(R) and math.isfinite(energy)     # a cap flattened past h ~ 1e-148
    sol = Solution(
        model="tea", params=params, n=n_profile, h=h, R=R, a=a, contact_radius=a,
        foot_volume=0.0, energy=energy, terms=terms, profile=cap_outline(h, R, macro, n_profile),
        laplace_pressure=-lam_volume / SPHERE_VOLUME, contact_angle_macro=macro,
        contact_angle_micro=macro, success=finite,
        status="Solve_Succeeded" if finite else "NaN_in_result",
        iterations=iterations, wall_time=clock() - t0, x=np.array([h, R, a]),
        lam_g=np.array([lam_volume, lam_cap]), lam_x=np.zeros(3))
    if not finite:
        sol.notes.append("the cap flattens below h = 1e-148 R0, its radius beyond floating "
                         "point: k is far too small for this w")
    return sol


def cap_outline(h, R, theta, n):
    """:func:`xec_nlp.model.geometry.cap_profile` of the cap with contact angle ``theta``
    (``atan2(a, R - h)``): the same points, ``np.linspace``'s own arithmetic, without its
    and ``np.column_stack``'s overhead (about 40 % of that function's time, a quarter of
    a manifold solve's)."""
    phi = np.arange(n + 1.0)
    phi *= -theta / n
    phi += theta
    phi[-1] = 0.0
    out = np.empty((n + 1, 2))
    out[:, 0] = np.sin(phi)
    out[:, 0] *= R
    np.cos(phi, out=phi)
    phi *= R
    phi += h - R
    out[:, 1] = phi
    return out
