"""The XEC model's liquid limit under gravity against the independent Young-Laplace drop.

At ``k -> 0`` the elastic and bulk terms vanish (``b = 3 k``) and what is left - the
free surface, the adhesion ``w = s (1 + cos theta)`` (Young-Dupre) and the gravity
``Bo int z dV`` - is a liquid drop's energy: the solved shape must be the drop of
:func:`independent.young_laplace.sessile_drop` (an ODE integration sharing nothing with
xec_nlp, checked against closed forms in ``test_independent_references.py``).
Lengths in R0, energies in gamma R0^2.
"""
import functools
import math

import numpy as np
import pytest

import xec_nlp
from independent.young_laplace import drop_energy, sessile_drop

#: rigidity of the "liquid" gel (elastic and bulk energies ~ k: negligible)
K_LIQUID = 1e-4
#: profile segments of the package's solve
N = 200
#: the cases, (contact angle [deg], Bo): from a puddle (30, 3) to a near-sphere (150, 0.05)
CASES = [(30.0, 3.0), (30.0, 0.3), (60.0, 1.0), (90.0, 0.05), (90.0, 3.0), (120.0, 0.3),
         (150.0, 1.0), (150.0, 0.05)]
TOL = 1e-3


def case_id(case):
    return f"theta{case[0]:g}-Bo{case[1]:g}"


@functools.lru_cache(maxsize=None)
def reference(theta, bond):
    return sessile_drop(theta, bond, points=2001)


@functools.lru_cache(maxsize=None)
def solved(theta, bond):
    return xec_nlp.solve_xec(k=K_LIQUID, w=1.0 + math.cos(math.radians(theta)), bond=bond, n=N)


def distance_to_curve(points, curve):
    """Distance of each of ``points`` to the polyline ``curve`` (both (m, 2) arrays)."""
    a, b = curve[:-1], curve[1:]
    d = b - a
    out = np.empty(len(points))
    for i, p in enumerate(points):
        t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
        out[i] = np.min(np.hypot(*(a + t[:, None] * d - p).T))
    return out


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_liquid_limit_is_the_young_laplace_drop(case):
    theta, bond = case
    ref, sol = reference(theta, bond), solved(theta, bond)
    assert sol.h == pytest.approx(ref["height"], abs=TOL)
    assert sol.contact_radius == pytest.approx(ref["contact_radius"], abs=TOL)
    profile = np.asarray(sol.profile)
    assert profile.shape == (N + 1, 2)
    assert profile[-1] == pytest.approx([0.0, sol.h], abs=1e-9)   # the top vertex (0, h)
    # every vertex of the solved profile lies on the reference drop's outline
    assert np.max(distance_to_curve(profile, ref["profile"])) < 3 * TOL


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_liquid_energy_is_at_most_the_reference_drops(case):
    """The liquid drop is the energy's minimum: the solved (discretised) energy cannot lie
    far above it; its gravity term is the reference's ``Bo int z dV``."""
    theta, bond = case
    ref, sol = reference(theta, bond), solved(theta, bond)
    assert sol.energy <= drop_energy(ref, bond) + TOL
    assert sol.gravity == pytest.approx(bond * ref["z_moment"], abs=3 * TOL)


@pytest.mark.parametrize("theta", [30.0, 150.0])
def test_liquid_limit_without_gravity_is_the_cap(theta):
    """Bo = 0 through the API without gravity (runs before ``bond=`` exists): the same
    comparison against the reference's spherical cap."""
    ref = sessile_drop(theta, 0.0, points=2001)
    sol = xec_nlp.solve_xec(k=K_LIQUID, w=1.0 + math.cos(math.radians(theta)), n=N)
    assert sol.h == pytest.approx(ref["height"], abs=TOL)
    assert sol.contact_radius == pytest.approx(ref["contact_radius"], abs=TOL)
    assert np.max(distance_to_curve(np.asarray(sol.profile), ref["profile"])) < 3 * TOL
    assert sol.energy <= drop_energy(ref, 0.0) + TOL


def test_the_reference_cases_are_what_they_claim():
    """The references themselves (no xec_nlp): the puddle is flat, the near-sphere round,
    each holds the volume 4 pi/3 and meets the glass at its angle."""
    puddle, ball = reference(30.0, 3.0), reference(150.0, 0.05)
    assert puddle["height"] < 0.2 * puddle["contact_radius"]
    assert ball["height"] > 1.8 and ball["contact_radius"] < 0.6
    for theta, bond in CASES:
        ref = reference(theta, bond)
        assert ref["volume"] == pytest.approx(4.0 * math.pi / 3.0, abs=1e-9)
        p, t = ref["profile"][:7], np.arange(7.0)        # a polynomial through the first points
        d_rho = np.polynomial.polynomial.polyfit(t, p[:, 0], 6)[1]
        d_z = np.polynomial.polynomial.polyfit(t, p[:, 1], 6)[1]
        assert math.degrees(math.atan2(d_z, -d_rho)) == pytest.approx(theta, abs=1e-5)
