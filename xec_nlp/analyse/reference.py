"""An independent continuum solution of the XEC model (meniscus shooting).

Room: *analysis* (an independent reference).  This does not use the NLP discretisation at all.  At
equilibrium the fluid foot is a surface of constant mean curvature: its
profile obeys the Young–Laplace equation

    d(phi)/d(sigma) = P - sin(phi) / rho,   d(rho, z)/d(sigma) = (cos phi, sin phi),

leaves the substrate at Young's angle (``cos theta = w/s - 1``) and meets the
cap's sphere tangentially (the free boundary of the obstacle problem).  For a
given cap ``(h, R)`` the contact radius ``rho0``, the curvature ``P`` and the
meniscus length ``sigma_T`` follow from three equations (on the sphere,
tangent to it, total volume ``4 pi / 3``), solved by CasADi's Newton
``rootfinder`` around a CVODES ``integrator``.  The energy of that
configuration is then minimised over ``(h, R)`` by a damped Newton method
whose gradient and Hessian are differentiated through the rootfinder
(implicit function theorem) and the integrator's sensitivities.

Used by the tests and the accuracy reports; it needs a start close to the
answer (for example a coarse NLP solution), which :func:`solve_reference`
takes from :func:`xec_nlp.solve_xec` at ``n = 64`` unless given one.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.energy import TERMS
from ..model.params import Params
from ..solve.api import solve_xec
from ..solve.meniscus_model import MeniscusModel


@dataclass(frozen=True)
class ReferenceSolution:
    """Continuum XEC equilibrium (dimensionless units, see :mod:`xec_nlp.model.params`)."""

    params: Params
    energy: float
    h: float
    R: float
    contact_radius: float
    foot_volume: float
    curvature: float       # total curvature P of the foot (Laplace pressure / s)
    meniscus_length: float  # arclength from the contact line to the tangent point
    tangent_height: float   # z of the tangent point on the cap
    terms: dict


#: a gradient in (h, R) below which a line search that finds no decrease means the start
#: already sat at the minimum, to the shooting's own noise (started from a near-exact
#: solution, k = 30, w = 1.97, the Newton had raised "stalled")
NOISE_GRADIENT = 1e-6


@functools.lru_cache(maxsize=4)
def _shooting(tol: float):
    """Functions of the meniscus: residuals and energy given (rho0, P, sigma_T; h, R, theta)."""
    rho, z, phi, area, vol = (ca.MX.sym(nm) for nm in ("rho", "z", "phi", "A", "V"))
    P, sig = ca.MX.sym("P"), ca.MX.sym("sigT")
    state = ca.vertcat(rho, z, phi, area, vol)
    rhs = sig * ca.vertcat(ca.cos(phi), ca.sin(phi), P - ca.sin(phi) / rho, rho,
                           rho**2 * ca.sin(phi))
    integ = ca.integrator("meniscus", "cvodes", {"x": state, "p": ca.vertcat(P, sig), "ode": rhs},
                          0.0, 1.0, {"abstol": tol, "reltol": tol, "max_num_steps": 100000})
    unknown = ca.MX.sym("u", 3)          # rho0, P, sigma_T
    cap = ca.MX.sym("cap", 4)            # h, R, theta_Young, theta_gel
    h, R, theta, theta_gel = cap[0], cap[1], cap[2], cap[3]
    x0 = ca.vertcat(unknown[0], 0.0, math.pi - theta, 0.0, 0.0)
    end = integ(x0=x0, p=unknown[1:])["xf"]
    rT, zT, phiT, areaT, volT = (end[i] for i in range(5))
    c = h - R
    top = h - zT  # height of the cap above the tangent point
    volume = volT + top**2 * (3 * R - top) / 3.0  # total volume over pi
    residual = ca.vertcat(
        (rT**2 + (zT - c) ** 2 - R**2) / R,
        # arriving at the cap at theta_gel (0: tangent), heading into it
        (rT * ca.cos(phiT) + (zT - c) * ca.sin(phiT)) / R + ca.sin(theta_gel),
        volume - 4.0 / 3.0,
    )
    G = ca.Function("G", [unknown, cap], [residual])
    # residuals to 10x the integrator's tolerance (at 1e-10 they left noise of about 1e-9
    # in U, above the last decreases of the Newton on (h, R), whose answer then depended on
    # its start by 1e-9; finer than the integrator's, the rootfinder cannot converge)
    rf = ca.rootfinder("rf", "newton", G, {"abstol": 10.0 * tol, "abstolStep": 0.1 * tol,
                                           "max_iter": 60, "error_on_fail": True})
    shape = ca.Function("shape", [unknown, cap], [areaT, zT, top])
    return rf, shape


@functools.lru_cache(maxsize=4)
def _evaluator(tol: float) -> ca.Function:
    """(h R, meniscus guess, k w s b theta) -> energy, gradient, Hessian in (h, R),
    meniscus unknowns, foot volume, tangent height and the four terms."""
    rf, shape = _shooting(tol)
    hr, guess, par = ca.MX.sym("hr", 2), ca.MX.sym("guess", 3), ca.MX.sym("par", 9)
    h, R = hr[0], hr[1]
    k, w, s, b, theta, s_gel, w_gel, s_gf, theta_gel = (par[i] for i in range(9))
    cap = ca.vertcat(h, R, theta, theta_gel)
    u = rf(guess, cap)
    area, zT, top = shape(u, cap)
    rho0_sq = u[0] ** 2
    a_sq = 2 * R * h - h**2
    dV = 4.0 * math.pi / 3.0 - math.pi * h**2 * (3 * R - h) / 3.0
    exposed = 2 * math.pi * R * top                 # the cap above the detach point
    wetted = 2 * math.pi * R * h - exposed          # the cap under the foot
    terms = [
        k / 15.0 * a_sq**2.5,
        b / (2 * 4.0 * math.pi / 3.0) * dV**2,
        s_gel * exposed + s * 2 * math.pi * area + s_gf * wetted + s_gel * math.pi * a_sq
        + s * math.pi * (rho0_sq - a_sq) - 4.0 * math.pi * s_gel,
        -w_gel * math.pi * a_sq - w * math.pi * (rho0_sq - a_sq),
    ]
    total = terms[0] + terms[1] + terms[2] + terms[3]
    hess, grad = ca.hessian(total, hr)
    return ca.Function("reference_energy", [hr, guess, par],
                       [total, grad, hess, u, dV, zT] + terms)


def solve_reference(k, w, s=1.0, b=None, *, s_gel=None, w_gel=None, s_gf=0.0, start=None,
                    tol=1e-12, gtol=1e-8, max_newton=50) -> ReferenceSolution:
    """Continuum XEC equilibrium by meniscus shooting (see module docs).

    Parameters
    ----------
    k, w, s, b : float
        Parameters as in :func:`xec_nlp.solve_xec` (``b`` finite).
    s_gel, w_gel, s_gf : float, optional
        Split gel / fluid surfaces (see :class:`~xec_nlp.model.params.Params`): the
        meniscus then leaves the cap at ``theta_gel`` instead of tangentially.
    start : Solution, optional
        An XEC solution to start from; default: ``solve_xec(..., n=64)`` (for a
        split model, the meniscus method at n = 50).
    tol : float
        Integrator tolerance.
    gtol : float
        Newton stops when ``max |dU/d(h, R)| < gtol``.
    max_newton : int
        Newton steps allowed on ``(h, R)``.
    """
    params = Params(k=k, w=w, s=s, b=b, s_gel=s_gel, w_gel=w_gel, s_gf=s_gf)
    if params.incompressible:
        raise ValueError("the reference method needs a finite b (b = inf has no foot)")
    if start is None and params.split:
        start = MeniscusModel(n=50, split=True).solve(k, w, s, params.b, s_gel=params.s_gel,
                                                      w_gel=params.w_gel, s_gf=params.s_gf)
        if start.foot_volume == 0:
            raise ValueError("no foot at these parameters (the dry cap wins): nothing to shoot")
    elif start is None:
        start = solve_xec(k, w, s, params.b, n=64)
    guess = np.asarray(_meniscus_guess(start), dtype=float)
    par = [params.k, params.w, params.s, params.b, params.young_angle, params.s_gel,
           params.w_gel, params.s_gf, params.gel_angle]
    ev = _evaluator(float(tol))

    def evaluate(hr, guess):
        return ev(hr, guess, par)

    x = np.array([start.h, start.R], dtype=float)
    try:
        out = evaluate(x, guess)
    except RuntimeError:
        if start.method == "meniscus":
            raise
        # a start whose foot the mesh does not resolve can put the shooting out of reach
        # (k = 1e5 from a 64-segment profile: the integrator ran out of steps)
        start = MeniscusModel(n=50).solve(k, w, s, params.b)
        guess = np.asarray(_meniscus_guess(start), dtype=float)
        x = np.array([start.h, start.R], dtype=float)
        out = evaluate(x, guess)
    for _ in range(max_newton):
        energy, g, H = float(out[0]), np.asarray(out[1]).ravel(), np.asarray(out[2])
        guess = np.asarray(out[3]).ravel()
        if np.max(np.abs(g)) < gtol:
            break
        w_eig, V = np.linalg.eigh(0.5 * (H + H.T))
        step = -V @ ((V.T @ g) / np.maximum(np.abs(w_eig), 1e-8))  # Newton, made a descent step
        for _ in range(30):  # backtracking on the energy
            try:
                trial = evaluate(x + step, guess)
                if float(trial[0]) <= energy + 1e-4 * float(g @ step):
                    break
            except RuntimeError:
                pass  # meniscus not found there: shorten the step
            step *= 0.5
        else:
            if np.max(np.abs(g)) < NOISE_GRADIENT:
                break        # no decrease left above the shooting's noise: converged to it
            raise RuntimeError(f"reference Newton stalled at h={x[0]}, R={x[1]}, |grad|={np.max(np.abs(g))}")
        x, out = x + step, trial
        if np.max(np.abs(step)) < 1e-13:  # at the integrator's noise floor
            break
    else:
        raise RuntimeError(f"reference Newton did not converge in {max_newton} steps")
    u_opt = np.asarray(out[3]).ravel()
    return ReferenceSolution(
        params=params, energy=float(out[0]), h=float(x[0]), R=float(x[1]),
        contact_radius=float(u_opt[0]), foot_volume=float(out[4]), curvature=float(u_opt[1]),
        meniscus_length=float(u_opt[2]), tangent_height=float(out[5]),
        terms={name: float(out[6 + i]) for i, name in enumerate(TERMS)},
    )


def _meniscus_guess(sol) -> list:
    """(rho0, P, sigma_T) from a discrete solution: the foot is the part of the
    profile off the cap's sphere."""
    prof = sol.profile
    c = sol.h - sol.R
    off = np.hypot(prof[:, 0], prof[:, 1] - c) - sol.R
    seg = np.hypot(np.diff(prof[:, 0]), np.diff(prof[:, 1]))
    tol = 1e-3 * max(float(np.max(off)), 1e-12)
    detached = np.nonzero(off > tol)[0]
    last = int(detached[-1]) + 1 if detached.size else 1
    return [float(prof[0, 0]), float(sol.laplace_pressure / sol.params.s), float(np.sum(seg[:last]))]
