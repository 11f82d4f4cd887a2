"""Sessile and hanging drops on a flat plate by the Young-Laplace (Bashforth-Adams) ODE.

An independent reference: numpy and scipy only, nothing shared with :mod:`xec_nlp`.

Units and conventions
---------------------
Lengths in ``R0``, the radius of the sphere of the drop's volume (the default volume is
``4 pi / 3``); energies in ``gamma R0^2``.  The Bond number ``Bo = drho g R0^2 / gamma``:
``Bo > 0`` is a sessile drop (gravity pulls it onto the glass), ``Bo < 0`` a drop
hanging under the glass (gravity pulls it away), ``Bo = 0`` the spherical cap.  The
contact angle ``theta`` is measured inside the liquid (0 < theta < 180 deg).

The ODE
-------
Arc length ``s`` from the apex; ``x`` the distance from the axis; ``z`` the depth under
the apex measured *towards the glass* (downwards for a sessile drop, upwards for a hanging
one); ``phi`` the angle of the tangent to the horizontal (0 at the apex).  The pressure in
the liquid grows with ``drho g z`` towards the glass of a sessile drop and falls with it
towards the glass of a hanging one, so with ``Bo`` signed as above Laplace's law reads,
for both,

    dphi/ds + sin(phi) / x = 2 / b + Bo z,      dx/ds = cos(phi),   dz/ds = sin(phi),

``b`` the radius of curvature at the apex.  The contact line is where ``phi = theta``
(the liquid's angle with the glass).  The volume ``V = int pi x^2 dz``, the free area
``A = int 2 pi x ds`` and the moment ``M = int z dV`` are integrated with the profile
(states of the same ODE).  The apex (``x -> 0``, where ``sin(phi)/x`` is 0/0) is started
by its series ``phi = s/b + Bo s^3 / (8 b)``, ``x = s - s^3/(6 b^2)``, ``z = s^2/(2 b)``
at ``s0 = 1e-4 min(b, 1/sqrt|Bo|)`` (the next terms are ``O(s0^5)``, below 1e-16).
``b`` is found so that ``V`` is the drop's volume: :func:`scipy.optimize.brentq` on
``log b`` with a coarse integration (``COARSE``), then secant steps with the fine one
(``RTOL``, ``ATOL``) to ``|V - volume| <= 1e-12 volume`` (or 100 times that).

Hanging drops
-------------
Where ``phi`` passes ``theta`` more than once (hanging drops near their limit), the
drop returned is the one of the family continuous with the spherical cap as
``Bo -> 0-``: its contact line is the *first* crossing (``branch`` 1) up to where phi's
first maximum is theta, then the crossing where phi falls back through theta
(``branch`` 2, the drop bulging wider than its contact disc), up to the family's fold in
volume (:func:`hanging_limit`).  ``first_crossing=True`` keeps to the first crossing.
The family is computed in capillary units (``Bo = -1``), once per angle (cached).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

SPHERE_VOLUME = 4.0 * math.pi / 3.0
SPHERE_AREA = 4.0 * math.pi
#: the ODE's integrator (any of solve_ivp's) and tolerances
METHOD = "DOP853"
RTOL = 1e-11
ATOL = 1e-13
#: tolerances of the root finding's first pass (its root is then polished at RTOL, ATOL)
COARSE = (1e-8, 1e-10)

__all__ = ["sessile_drop", "hanging_limit", "drop_energy", "spherical_cap", "SPHERE_VOLUME"]


# ----------------------------------------------------------------------------- closed forms

def spherical_cap(theta_deg, volume=SPHERE_VOLUME) -> dict:
    """The Bo = 0 drop in closed form: ``R_cap = (3 V / (pi (1 - c)^2 (2 + c)))^(1/3)``
    (``c = cos theta``; ``(4 / ((1 - c)^2 (2 + c)))^(1/3)`` at V = 4 pi / 3), height
    ``R_cap (1 - c)``, contact radius ``R_cap sin theta``."""
    t = math.radians(theta_deg)
    c = math.cos(t)
    radius = (3.0 * volume / (math.pi * (1.0 - c) ** 2 * (2.0 + c))) ** (1.0 / 3.0)
    return {"apex_radius": radius, "height": radius * (1.0 - c),
            "contact_radius": radius * math.sin(t)}


# ----------------------------------------------------------------------------- the ODE

def _rhs(s, y, b, bond):
    x, z, phi = y[0], y[1], y[2]
    sp, cp = math.sin(phi), math.cos(phi)
    dv = math.pi * x * x * sp
    return [cp, sp, 2.0 / b + bond * z - sp / x, dv, 2.0 * math.pi * x, z * dv]


def _series(s, b, bond):
    """State at a small arc length ``s`` from the apex (its series)."""
    x = s - s ** 3 / (6.0 * b * b)
    z = s * s / (2.0 * b)
    phi = s / b + bond * s ** 3 / (8.0 * b)
    volume = math.pi * s ** 4 / (4.0 * b)          # int pi x^2 dz, x ~ s, dz ~ s ds / b
    area = math.pi * s * s
    moment = math.pi * s ** 6 / (12.0 * b * b)     # int z dV
    return np.array([x, z, phi, volume, area, moment])


def _start(b, bond):
    scale = b if bond == 0 else min(b, 1.0 / math.sqrt(abs(bond)))
    return 1e-4 * scale


def _arc_limit(b, bond):
    lc = math.inf if bond == 0 else 1.0 / math.sqrt(abs(bond))
    return 4.0 * (math.pi * min(b, lc) + (0.0 if bond == 0 else lc * (1.0 + math.log1p(b / lc))))


def _curvature_rate(s, y, b, bond):      # dphi/ds
    return 2.0 / b + bond * y[1] - math.sin(y[2]) / y[0]


def _atol(b, atol):
    """Absolute tolerances of the states: those of z and phi scaled with 1/b, which is
    how small they are over a puddle's flat top (b grows like exp(sqrt(Bo) rho0))."""
    m = min(1.0, 1.0 / b)
    return atol * np.array([1.0, m, m, 1.0, 1.0, 1.0])


def _run(b, bond, y0, span, events, dense=False, tol=None):
    rtol, atol = (RTOL, ATOL) if tol is None else tol
    return solve_ivp(_rhs, span, y0, method=METHOD, rtol=rtol, atol=_atol(b, atol),
                     args=(b, bond), events=events, dense_output=dense)


def _root_on(sol, lo, hi, theta):
    """Arc length in [lo, hi] where the dense solution's phi is theta (phi monotone there;
    ``hi`` itself, phi's extremum, when it is theta to the interpolant's accuracy)."""
    f_lo, f_hi = sol.sol(lo)[2] - theta, sol.sol(hi)[2] - theta
    if f_lo * f_hi > 0:
        return hi
    return brentq(lambda s: sol.sol(s)[2] - theta, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)


def _crossing(b, bond, theta, branch=1, tol=None):
    """``(s, state)`` at the contact line: where ``phi = theta``, on ``branch`` 1 (the first
    crossing, phi rising, before phi's first maximum) or 2 (phi falling back through
    theta after that maximum; hanging drops only).  None when there is no such crossing.

    A crossing near phi's maximum is nearly tangent and an ODE step can step over it, so
    the integration runs to phi's maximum (an event on dphi/ds) and the crossing is then
    found on the dense output when the event on phi did not see it."""
    s0 = _start(b, bond)
    y0 = _series(s0, b, bond)
    s_max = _arc_limit(b, bond)

    def hit(s, y, b, bond):
        return y[2] - theta
    hit.terminal, hit.direction = branch == 1, 1.0

    def turn(s, y, b, bond):
        return _curvature_rate(s, y, b, bond)
    turn.terminal, turn.direction = True, -1.0

    def axis(s, y, b, bond):                  # the profile closes onto the axis
        return y[0] - 1e-7 * s0 / 1e-4
    axis.terminal, axis.direction = True, -1.0

    sol = _run(b, bond, y0, (s0, s_max), (hit, turn, axis), tol=tol)
    if branch == 1:
        if len(sol.t_events[0]):
            return float(sol.t_events[0][0]), sol.y_events[0][0]
        if len(sol.t_events[1]) and sol.y_events[1][0][2] >= theta:
            # stepped over a nearly tangent crossing: again, with the dense output
            sol = _run(b, bond, y0, (s0, sol.t_events[1][0]), (), dense=True, tol=tol)
            s = _root_on(sol, s0, sol.t[-1], theta)
            return s, sol.sol(s)
        return None
    if not len(sol.t_events[1]) or sol.y_events[1][0][2] <= theta:
        return None
    s_top, y_top = float(sol.t_events[1][0]), sol.y_events[1][0]

    def down(s, y, b, bond):
        return y[2] - theta
    down.terminal, down.direction = True, -1.0

    def bottom(s, y, b, bond):
        return _curvature_rate(s, y, b, bond)
    bottom.terminal, bottom.direction = True, 1.0

    rest = _run(b, bond, y_top, (s_top, s_top + s_max), (down, bottom, axis), tol=tol)
    if len(rest.t_events[0]):
        return float(rest.t_events[0][0]), rest.y_events[0][0]
    if len(rest.t_events[1]) and rest.y_events[1][0][2] <= theta:
        rest = _run(b, bond, y_top, (s_top, rest.t_events[1][0]), (), dense=True, tol=tol)
        s = _root_on(rest, s_top, rest.t[-1], theta)
        return s, rest.sol(s)
    return None


def _volume(log_b, bond, theta, branch=1, tol=None):
    out = _crossing(math.exp(log_b), bond, theta, branch, tol)
    return None if out is None else float(out[1][3])


def _phi_max(log_b, bond):
    """phi at its first maximum (pi when the profile closes onto the axis first)."""
    b = math.exp(log_b)
    s0 = _start(b, bond)

    def turn(s, y, b, bond):
        return _curvature_rate(s, y, b, bond)
    turn.terminal, turn.direction = True, -1.0

    def axis(s, y, b, bond):
        return y[0] - 1e-7 * s0 / 1e-4
    axis.terminal, axis.direction = True, -1.0
    sol = _run(b, bond, _series(s0, b, bond), (s0, _arc_limit(b, bond)), (turn, axis))
    return float(sol.y_events[0][0][2]) if len(sol.t_events[0]) else math.pi


# ----------------------------------------------------------------------------- hanging drops

@lru_cache(maxsize=64)
def _hanging_family(theta):
    """The family of hanging drops of angle ``theta`` continuous with the cap, in
    capillary units (``Bo = -1``, lengths in ``l_c = R0 / sqrt|Bo|``).

    Along it the apex radius ``b`` grows from 0 with the contact line on branch 1 (the
    first crossing of ``phi = theta``) up to ``b_end``, where phi's first maximum is
    ``theta`` (the crossing is tangent: branches 1 and 2 join), then falls back with the
    contact line on branch 2 (phi falling back through theta after its maximum: the drop
    bulges wider than its contact disc).  The volume grows along the family up to its
    maximum ``V_max`` (at ``b_peak`` on branch 2, or at ``b_end``): the fold, beyond which
    no drop of the family exists.  Returns ``(log b_end, V_end, log b_peak, V_peak)``.
    """
    grid = np.linspace(math.log(1e-2), math.log(100.0), 23)
    phis = np.array([_phi_max(lb, -1.0) for lb in grid])
    above = phis > theta
    i = int(np.flatnonzero(above)[-1])
    if i + 1 >= len(grid):
        raise RuntimeError(f"phi's first maximum stays above {math.degrees(theta)} deg")
    lb_end = brentq(lambda lb: _phi_max(lb, -1.0) - theta, grid[i], grid[i + 1],
                    xtol=1e-13, rtol=1e-15)
    v_end, step = None, 1e-13
    while v_end is None:          # just inside branch 1 (brentq's root is within xtol)
        lb_end -= step
        step *= 2.0
        v_end = _volume(lb_end, -1.0, theta, 1)

    def v2(lb):
        v = _volume(lb, -1.0, theta, 2)
        return 0.0 if v is None else v          # no crossing on branch 2: no drop
    # branch 2 leaves the joint with the volume still rising (along the family the
    # volume's slope is pi x^2 sin(phi) > 0 where b turns back), so its peak is inside;
    # it can sit very near the joint (large theta): a grid dense towards it
    fine = lb_end + np.log1p(-np.geomspace(0.95, 1e-7, 24))
    vals = np.array([v2(lb) for lb in fine])
    j = int(np.argmax(vals))
    if vals[j] <= 0.0:
        return lb_end, v_end, lb_end, v_end
    lo, hi = fine[max(j - 1, 0)], (fine[j + 1] if j + 1 < len(fine) else lb_end)
    res = minimize_scalar(lambda lb: -v2(lb), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    lb_peak, v_peak = ((float(res.x), -float(res.fun)) if -res.fun >= vals[j]
                       else (float(fine[j]), float(vals[j])))
    if v_peak <= v_end:           # the peak is the joint, to the accuracy reached
        return lb_end, v_end, lb_end, v_end
    return lb_end, v_end, lb_peak, v_peak


def hanging_limit(theta_deg, volume=SPHERE_VOLUME, first_crossing=False) -> float:
    """The most negative Bond number at which a drop of angle ``theta_deg`` and volume
    ``volume`` still hangs in equilibrium under the glass.

    The volume of a hanging drop in capillary units, ``V |Bo|^(3/2)``, has a maximum
    ``V_max(theta)`` along the family of drops continuous with the spherical cap (see
    :func:`sessile_drop`: it runs through the first crossing of ``phi = theta`` and then
    the second); the limit is ``-(V_max / volume)^(2/3)``.  This is where the family
    folds (no equilibrium of it beyond); families with more undulations are not
    considered, and no stability analysis is made (for a drop at fixed volume the fold
    is also where the family's stability changes).

    ``first_crossing=True``: the end of branch 1 alone (where phi's first maximum is
    theta), the limit of drops whose contact line is the first crossing; it is not a
    fold (the family goes on, on branch 2, with more volume).
    """
    theta = math.radians(theta_deg)
    v_max = _hanging_family(theta)[1 if first_crossing else 3]
    return -(v_max / volume) ** (2.0 / 3.0)


# ----------------------------------------------------------------------------- the drop

def _root(f, lo, hi, ftol):
    """The root of ``f(x, tol)`` in the bracket ``[lo, hi]``: Brent's method on the coarse
    integration (COARSE), then secant steps on the fine one (RTOL, ATOL) from there (its
    root is within ~1e-8 of the coarse one, so one or two steps reach ``|f| <= ftol``)."""
    x0 = brentq(lambda x: f(x, COARSE), lo, hi, xtol=1e-10, rtol=1e-12, maxiter=200)
    xa, xb = x0, x0 + 1e-7
    fa, fb = f(xa, None), f(xb, None)
    best = min((abs(fa), xa), (abs(fb), xb))
    for _ in range(6):
        if best[0] <= ftol or fb == fa:
            break
        xc = xb - fb * (xb - xa) / (fb - fa)
        if abs(xc - x0) > 1e-5:                  # not the nearby fine root
            break
        xa, fa, xb, fb = xb, fb, xc, f(xc, None)
        best = min(best, (abs(fb), xb))
    if best[0] <= 100.0 * ftol:
        return best[1]
    # the secant strayed (near a fold the volume's slope vanishes): bracket the fine
    # root around the coarse one, then Brent
    step = 1e-7
    while step < 1.0:
        a, b = x0 - step, x0 + step
        fa, fb = f(a, None), f(b, None)
        if fa * fb <= 0:
            return brentq(lambda x: f(x, None), a, b, xtol=1e-14, rtol=1e-14, maxiter=200)
        step *= 4.0
    raise RuntimeError("the fine root was not found near the coarse one")


def _apex_radius(theta, bond, volume, first_crossing=False):
    """``(b, branch)`` of the drop of the family continuous with the cap."""
    cap = spherical_cap(math.degrees(theta), volume)["apex_radius"]
    if bond >= 0:
        def f(lb, tol=COARSE):
            v = _volume(lb, bond, theta, 1, tol)
            if v is None:
                raise RuntimeError(f"no contact line at b = {math.exp(lb)}, Bo = {bond}")
            return v - volume
        lo = hi = math.log(cap)
        f_lo = f_hi = f(lo)
        step = math.log(2.0)
        while f_lo > 0:
            lo -= step
            f_lo = f(lo)
        while f_hi < 0:             # puddles: b grows like exp(sqrt(Bo) rho0)
            lo, hi = hi, hi + step
            step *= 2.0
            f_hi = f(hi)
        if lo == hi:
            return cap, 1
        return math.exp(_root(f, lo, hi, 1e-12 * volume)), 1
    # hanging: solve in capillary units along the family, below its fold
    lc = 1.0 / math.sqrt(-bond)
    target = volume / lc ** 3
    lb_end, v_end, lb_peak, v_peak = _hanging_family(theta)
    if first_crossing and target > v_end:
        raise ValueError(
            f"no hanging drop of angle {math.degrees(theta):g} deg and volume {volume:g} at "
            f"Bo = {bond:g} whose contact line is the first crossing of phi = theta: that "
            f"branch ends at Bo = {-(v_end / volume) ** (2.0 / 3.0):.6g} (hanging_limit("
            f"first_crossing=True)); the family goes on with the second crossing")
    if target > v_peak:
        raise ValueError(
            f"no hanging drop of angle {math.degrees(theta):g} deg and volume {volume:g} at "
            f"Bo = {bond:g}: the most negative Bo with an equilibrium is "
            f"{-(v_peak / volume) ** (2.0 / 3.0):.6g} (hanging_limit)")
    if target <= v_end:
        def g(lb, tol=None):
            v = _volume(lb, -1.0, theta, 1, tol)   # None: at the branch's end, tangent
            return (v_end if v is None else v) - target
        lo = min(math.log(cap / lc), lb_end)
        while g(lo, COARSE) > 0:
            lo -= math.log(2.0)
        if g(lb_end) == 0.0:
            return math.exp(lb_end) * lc, 1
        return math.exp(_root(g, lo, lb_end, 1e-12 * target)) * lc, 1

    def g2(lb, tol=None):
        v = _volume(lb, -1.0, theta, 2, tol)       # None: at the branch's end, tangent
        return (v_end if v is None else v) - target
    if g2(lb_peak) == 0.0:
        return math.exp(lb_peak) * lc, 2
    return math.exp(_root(g2, lb_peak, lb_end, 1e-12 * target)) * lc, 2


def sessile_drop(theta_deg, bond, volume=SPHERE_VOLUME, points=400, first_crossing=False) -> dict:
    """A drop of contact angle ``theta_deg`` (inside the liquid) and volume ``volume``
    [R0^3] on a flat glass at Bond number ``bond`` (> 0 sessile, < 0 hanging).

    Returns a dict:

    ``height``
        apex distance from the glass [R0];
    ``contact_radius``
        radius of the wetted disc;
    ``apex_radius``
        ``b``, the radius of curvature at the apex;
    ``profile``
        ``(points, 2)`` array of ``(rho, z)``, ``z`` measured from the glass *into the
        drop* (up for a sessile drop, down for a hanging one), from the contact line
        ``(contact_radius, 0)`` to the apex ``(0, height)``, evenly spaced in arc length
        (``rho`` is not monotone for theta > 90 deg);
    ``volume``, ``free_area``, ``z_moment``
        the volume, the free surface's area and ``int z dV`` (``z`` from the glass), each
        integrated with the ODE;
    ``arc_length``
        of the profile from the apex to the contact line;
    ``theta_deg``, ``bond``
        as given;
    ``branch``
        1 when the contact line is the first crossing of ``phi = theta`` (every sessile
        drop, and hanging drops up to where phi's first maximum is theta), 2 when it is
        where phi falls back through theta after that maximum (hanging drops nearer
        their limit, wider at their bulge than at their contact disc; see
        :func:`hanging_limit`).  Along the family continuous with the cap the volume
        grows monotonically, so the drop returned is unique.  ``first_crossing=True``
        keeps to branch 1 (a ValueError beyond its end).

    Raises ValueError when no equilibrium exists (a hanging drop beyond
    :func:`hanging_limit`, or theta outside (0, 180)).
    """
    if not 0.0 < theta_deg < 180.0:
        raise ValueError(f"theta_deg = {theta_deg} must be in (0, 180)")
    if volume <= 0:
        raise ValueError(f"volume = {volume} must be positive")
    bond = float(bond)
    theta = math.radians(theta_deg)
    b, branch = _apex_radius(theta, bond, volume, first_crossing)
    s_end = _crossing(b, bond, theta, branch)[0]
    s0 = _start(b, bond)
    s = np.linspace(s_end, 0.0, points)
    far = s >= s0
    # one integration from the apex to the contact line, the profile's points on the way
    sol = solve_ivp(_rhs, (s0, s_end), _series(s0, b, bond), method=METHOD, rtol=RTOL,
                    atol=_atol(b, ATOL), args=(b, bond), t_eval=s[far][::-1])
    y_end = sol.y[:, -1]
    height = float(y_end[1])
    states = np.empty((points, 2))
    states[far] = sol.y[:2, ::-1].T
    for i in np.flatnonzero(~far):
        states[i] = _series(s[i], b, bond)[:2]
    states[0] = y_end[:2]                       # the contact line exactly
    profile = np.column_stack([states[:, 0], height - states[:, 1]])
    profile[0, 1] = 0.0
    vol, moment = float(y_end[3]), float(y_end[5])
    return {"height": height, "contact_radius": float(y_end[0]), "apex_radius": b,
            "profile": profile, "volume": vol, "free_area": float(y_end[4]),
            "z_moment": height * vol - moment, "arc_length": float(s_end),
            "theta_deg": float(theta_deg), "bond": bond, "branch": branch}


def drop_energy(result, bond=None, w=None) -> float:
    """Energy [gamma R0^2] of a drop (s = 1): ``A_free + pi rho0^2 (1 - w) - 4 pi +
    Bo int z dV``, ``z`` from the glass into the drop, the undeformed sphere's area
    ``4 pi`` the reference.  ``bond`` defaults to the drop's, ``w`` (the adhesion) to
    Young-Dupre's ``1 + cos theta`` of the drop's angle; pass another ``w`` to price a
    drop of another angle (a trial shape) against the same glass."""
    bond = result["bond"] if bond is None else bond
    w = 1.0 + math.cos(math.radians(result["theta_deg"])) if w is None else w
    r0 = result["contact_radius"]
    return (result["free_area"] + math.pi * r0 * r0 * (1.0 - w) - SPHERE_AREA
            + bond * result["z_moment"])
