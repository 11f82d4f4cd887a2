"""An IPOPT run turned into a :class:`~xec_nlp.model.solution.Solution`.

Room: *solver* (the reporting side).  Reads a transcription's layout and terms
function; knows nothing of start strategies (:mod:`xec_nlp.solve.xec_model`) or of
IPOPT's options (:mod:`xec_nlp.solve.ipopt`).
"""

from __future__ import annotations

import math

import numpy as np

from ..model import geometry
from ..model.geometry import SPHERE_VOLUME
from ..model.params import Params
from ..model.solution import DetachmentError, Solution, SolverError


def micro_angle(profile: np.ndarray) -> float:
    """Angle of the free surface at the contact line [rad], from the first
    segment's arc (chord angle plus half its turning)."""
    rho, z = profile[:, 0], profile[:, 1]
    kappa0 = float(geometry.vertex_curvatures(rho[:3], z[:3])[0]) if len(rho) > 2 else 0.0
    (r0, z0), (r1, z1) = profile[0], profile[1]
    return float(np.arctan2(z1 - z0, r0 - r1) + 0.5 * kappa0 * math.hypot(r1 - r0, z1 - z0))


#: fewer vertices off the cap than this, and the foot is not resolved (a note says so): with
#: 20 the free surface's angle at the contact line was 0.45-0.7 degree off Young's, with 30
#: within 0.3 (k = 1e4 and 1e5, w = 1.95 and 1.99, n = 200)
MIN_FOOT_VERTICES = 30


def foot_vertices(profile, h, R, tol=1e-6) -> int:
    """Vertices of a profile ``(n + 1, 2)`` off the cap's sphere (by more than ``tol`` R):
    the foot's resolution."""
    p = np.asarray(profile)
    gap = np.hypot(p[:, 0], p[:, 1] - (h - R)) / R - 1.0
    return int(np.sum(gap > tol))


def solution(model, params, compiled, res, n, wall_time, iterations, profile=None) -> Solution:
    """The :class:`Solution` of one IPOPT run ``res`` (:meth:`CompiledNLP.run`) of
    ``compiled``: terms, cap, profile, angles and Laplace pressure from ``x``
    and the multipliers."""
    nlp = compiled.nlp
    x, p = res["x"], param_vector(nlp, params)
    terms = {name: float(v) for name, v in zip(nlp.terms.name_out(), nlp.terms(x, p))}
    h, R, a = (nlp.scalar(x, name) for name in ("h", "R", "a"))
    if profile is None:
        profile = nlp.profile(x)
    macro = geometry.macro_contact_angle(h, R)
    is_xec = nlp.kind != "tea"
    sol = Solution(
        model=model, params=params, n=n, h=h, R=R, a=a,
        contact_radius=float(profile[0, 0]) if is_xec else a,
        foot_volume=nlp.scalar(x, "dV") if is_xec else 0.0,
        energy=res["f"], terms=terms, profile=profile,
        laplace_pressure=laplace_pressure(nlp, res["lam_g"]),
        contact_angle_macro=macro,
        contact_angle_micro=micro_angle(profile) if is_xec else macro,
        success=res["success"], status=res["status"], iterations=iterations,
        wall_time=wall_time, x=x, lam_g=res["lam_g"], lam_x=res["lam_x"],
        grading=nlp.layout.grading, contact_power=nlp.layout.contact_power,
        custom_terms=nlp.custom_terms,
        elastic=nlp.elastic,
    )
    if nlp.kind == "xec":                 # the full profile: is the foot resolved?
        feet = foot_vertices(profile, h, R)
        if 0 < sol.foot_volume and feet < MIN_FOOT_VERTICES:
            sol.notes.append(f"the foot spans only {feet} of the profile's {sol.n} segments: the "
                             "free surface's contact angle (contact_angle_micro) and the contact "
                             "radius are not resolved; solve with method='meniscus' (or 'auto'), "
                             "or a finer mesh")
    a_max = float(nlp.ubx[nlp.blocks["a"]][0])
    if np.isfinite(a_max) and a >= a_max - 1e-7:
        sol.notes.append(f"the cap's contact radius a = {a:.7g} R0 sits at the bound {a_max:.7g} R0 "
                         f"of its elastic law ({nlp.elastic}, defined for a < R0 only): the "
                         "sphere is too soft for that law, and the result is the bound's, not "
                         "an equilibrium of it")
    return sol


#: A profile turning by more than this at a vertex [rad] is folded (:func:`folded`):
#: 90 degrees.  A cap on 8 segments turns by about 25 at a vertex; where a tiny
#: foot meets a stiff cap the cold solves of the stability grid turn by up to 87
#: (n = 25 to 1600, ``scripts/reports/stability.py``'s ``largest_turn_deg``), none by more.
FOLD_TURN = math.pi / 2


def folded(profile) -> bool:
    """True when the profile ``(n + 1, 2)`` folds (:func:`geometry.largest_turn`
    above :data:`FOLD_TURN`), which the XEC model treats as a mesh artefact: walks
    along k at k >= 1000 with w >= 1.95 or b/k >= 1000 used to drift into profiles
    whose first segments double back on the glass, lower than the cold solve and
    than the mesh-converged energy (up to 4x at n = 100), with contact radii up to
    twice too large (``scripts/reports/walk_stability.py --per-decade 10``)."""
    return geometry.largest_turn(profile) > FOLD_TURN


def fold_text() -> str:
    return f"a vertex turns by more than {math.degrees(FOLD_TURN):.0f} degrees, a mesh artefact"


def laplace_pressure(nlp, lam_g) -> float:
    """``-dU/dV`` of the volume the free surface encloses, from its constraint's multiplier
    (the meniscus transcription has it, with the opposite sign, in its ``dv`` row)."""
    if "volume" in nlp.g_blocks:
        return -float(lam_g[nlp.g_blocks["volume"]][0]) / SPHERE_VOLUME
    return float(lam_g[nlp.g_blocks["dv"]][0]) / SPHERE_VOLUME


def check_warm_start(warm_start) -> None:
    """TypeError unless ``warm_start`` is a :class:`~xec_nlp.model.solution.Solution` or None."""
    if warm_start is not None and not isinstance(warm_start, Solution):
        raise TypeError(f"warm_start must be a Solution of an earlier solve (or None), got "
                        f"{type(warm_start).__name__} {warm_start!r:.60}")


def param_vector(nlp, params: Params) -> list:
    """``p`` of ``nlp``: the values of ``params`` in the order of its parameter names."""
    return [getattr(params, name) for name in nlp.param_names]


def sphere_energy(params: Params) -> float:
    """Energy [gamma R0^2] of the undeformed sphere touching the glass at one point: 0, plus
    its potential energy ``bond * 4 pi / 3`` in gravity (its centre at ``z = R0``)."""
    return params.bond * SPHERE_VOLUME


def above_the_sphere(sol: Solution) -> bool:
    """True when ``U`` lies above the undeformed sphere's (:func:`sphere_energy`) beyond
    rounding: that sphere, touching the glass at one point (``a = 0``, no foot), is always
    admissible, so no minimum lies above it; a solve that reports one has lost its digits.
    (A sphere hanging under the glass, ``bond < 0``, is not held there at ``a = 0``; the
    check still holds, the attached minimum lies below the sphere's energy.)"""
    reference = sphere_energy(sol.params) if "gravity" in sol.terms else 0.0
    scale = sum(abs(v) for v in sol.terms.values()) + abs(reference)
    return bool(sol.energy - reference > 1e-12 * max(scale, 1e-300))


#: a sphere hanging under the glass whose gel contact radius falls below this [R0] has
#: detached (:func:`finish`): the cap's sphere touches the glass at a point and hangs by
#: its fluid alone, or not at all
DETACHED = 1e-3


def detachment(sol: Solution) -> str | None:
    """Why a solve of a sphere hanging under the glass (``bond < 0``) found no attached
    equilibrium (None when it did, or when it does not hang).  Measured on the full
    profile (k = 1e-4, w = 1 + cos theta): while the gel's contact radius stays finite
    the solution follows the Young-Laplace pendant drop (height within 3e-3 R0); past
    the point where it falls to 0 the cap becomes a whole sphere touching the glass at a
    point, held by its fluid: the gel has come off (before the pendant drop's own limit,
    -0.35 against -0.39 at 120 degrees)."""
    if sol.params.bond >= 0.0:
        return None
    if sol.a < DETACHED:
        return (f"the gel's contact radius fell to a = {sol.a:.2g} R0 < {DETACHED:g} R0: its "
                "weight pulls the cap off the glass")
    if not sol.success:
        return f"no attached minimum found: IPOPT status {sol.status}"
    return None


#: A gel that has expelled more than this fraction of its volume into the foot is
#: collapsed, far outside the small-deformation model (:func:`finish` notes it).
COLLAPSED_FOOT = 0.5


#: The full-profile model's parameters checked case by case (the stability grid,
#: ``scripts/reports/stability.py``: every case converged, none on a spurious branch);
#: a solve outside gets a note.  ``w`` in units of ``s``.
CHECKED = {"k": (1e-3, 1e5), "w/s": (0.2, 1.999), "b/k": (0.1, 1e5)}


def _unchecked(sol) -> list:
    p = sol.params
    if sol.model != "xec" or sol.method != "profile" or p.incompressible:
        return []
    values = {"k": p.k, "w/s": p.w / p.s, "b/k": p.b / p.k}
    return [f"{name} = {values[name]:g} lies outside {lo:g} .. {hi:g}, the range of the "
            f"stability grid on which every solve was checked (scripts/reports/stability.py): check "
            f"the answer on a finer mesh or by a continuation from inside"
            for name, (lo, hi) in CHECKED.items()
            if not lo * (1 - 1e-12) <= values[name] <= hi * (1 + 1e-12)]   # b/k = 1e5 (1 + eps)


def finish(sol: Solution, raise_on_failure: bool) -> Solution:
    """``sol``, or :class:`SolverError` when it failed and ``raise_on_failure`` (a
    :class:`~xec_nlp.model.solution.DetachmentError` when it hangs, ``bond < 0``, and has
    come off the glass: :func:`detachment`); a collapsed gel (:data:`COLLAPSED_FOOT`) and
    parameters outside :data:`CHECKED` get a note; an energy above the undeformed sphere's is
    a failure (:func:`above_the_sphere`)."""
    sol.notes.extend(_unchecked(sol))
    if sol.success and above_the_sphere(sol):
        sol.success, sol.status = False, "Energy_Above_Undeformed_Sphere"
        if "gravity" in sol.terms:
            sphere = sphere_energy(sol.params)
            sol.notes.append(f"U = {sol.energy:.6g} > {sphere:.6g}: above the undeformed sphere "
                             "resting on the glass at one point (U = bond 4 pi / 3), so this is "
                             "no minimum; the solve lost precision (parameters far outside the "
                             "checked range?)")
        else:
            sol.notes.append(f"U = {sol.energy:.6g} > 0: above the undeformed sphere touching the "
                             "glass at one point (U = 0), so this is no minimum; the solve lost "
                             "precision (parameters far outside the checked range?)")
    if sol.foot_volume > COLLAPSED_FOOT * SPHERE_VOLUME:
        sol.notes.append(f"the gel has expelled {sol.foot_volume / SPHERE_VOLUME:.0%} of its "
                         "volume: a collapsed gel, far outside the small-deformation model (a "
                         "small bulk modulus b, or a costly gel surface); do not read it as a "
                         "prediction")
    reason = detachment(sol) if sol.params.bond < 0.0 else None
    if reason is not None:
        previous = "" if sol.success else f" (the solve's own status: {sol.status})"
        sol.success, sol.status = False, "Detached"
        sol.notes.append(f"no hanging equilibrium at bond = {sol.params.bond:g}: {reason}"
                         f"{previous}")
        if raise_on_failure:
            raise DetachmentError(sol, reason)
    if not sol.success and raise_on_failure:
        raise SolverError(sol)
    return sol
