"""The limits as the model really has them, and the default solve's accuracy across k.

* At the paper's b = 3k a stiff sphere is not JKR: a thin fluid ring spreads around a
  nearly rigid cap (xec_nlp.model.limits.stiff_ring), its energy falls like k^(-1/3).
* The free surface meets the glass at Young's angle, arccos(w/s - 1), not at zero.
* The default mesh (method "auto") resolves the foot at every k: >= 30 vertices in it,
  1e-6 in U at n = 200, Young's angle within 0.5 degree.
"""
import math

import numpy as np
import pytest

import xec_nlp
from xec_nlp.model import limits
from xec_nlp.solve.outcome import foot_vertices

W = 1.95


@pytest.fixture(scope="module")
def stiff():
    return {k: xec_nlp.solve_xec(k, W, b=3 * k) for k in (1e3, 1e4, 1e5)}


def test_stiff_spheres_at_b_3k_grow_a_fluid_ring(stiff):
    """dV -> dV* = (w sqrt(pi) V0 / b)^(2/3) with a correction of relative order rho0*;
    U -> -(3/2) w sqrt(pi dV*) + U_JKR; the scalings k^(-2/3), k^(-1/6), k^(-1/3)."""
    gaps = []
    for k, sol in stiff.items():
        ring = limits.stiff_ring(k, W, 3 * k)
        gap = 1 - sol.foot_volume / ring["foot_volume"]
        assert 0.25 < gap / ring["contact_radius"] < 0.45, (k, gap)   # the first correction
        assert abs(1 - sol.energy / ring["energy"]) < 0.7 * ring["contact_radius"], k
        assert abs(sol.contact_radius / ring["contact_radius"] - 1) < 0.3, k
        gaps.append(gap)
    assert gaps[0] > gaps[1] > gaps[2]                       # approaching the asymptote
    ks = np.array(list(stiff))
    for name, power in (("foot_volume", -2 / 3), ("contact_radius", -1 / 6), ("energy", -1 / 3)):
        values = np.abs([getattr(s, name) for s in stiff.values()])
        slope = np.polyfit(np.log(ks[1:]), np.log(values[1:]), 1)[0]
        assert slope == pytest.approx(power, abs=0.04), name


def test_the_ring_dominates_jkr(stiff):
    """U_XEC / U_TEA = 2.67, 4.95, 9.99 at k = 1e3, 1e4, 1e5: not the JKR limit; the cap
    itself is within 4 % of JKR's contact radius."""
    ratios = [sol.energy / xec_nlp.solve_tea(k, W).energy for k, sol in stiff.items()]
    assert ratios == pytest.approx([2.67, 4.95, 9.99], abs=0.02)
    for k, sol in stiff.items():
        assert sol.a / limits.jkr_contact_radius(k, W) == pytest.approx(1, abs=0.04)


@pytest.mark.parametrize("w", [1.95, 1.99])
@pytest.mark.parametrize("k", [1e4, 1e5])
def test_the_foot_meets_the_glass_at_youngs_angle(k, w):
    """cos theta = w/s - 1 (18.19 degrees at w = 1.95, 8.11 at 1.99); the paper's
    'vanishing' angle only as w -> 2s.  With the full profile at n = 200, where the
    foot is not resolved, a note says so instead."""
    young = math.degrees(math.acos(w - 1))
    sol = xec_nlp.solve_xec(k, w)
    assert math.degrees(sol.contact_angle_micro) == pytest.approx(young, abs=0.5)
    profile = xec_nlp.solve_xec(k, w, method="profile")
    off = abs(math.degrees(profile.contact_angle_micro) - young)
    resolved = not any("the foot spans only" in n for n in profile.notes)
    assert off < 0.5 or not resolved, (off, profile.notes)


def test_the_default_solve_resolves_the_foot_at_every_k():
    """>= 30 vertices off the cap and 1e-6 relative in U at n = 200, k = 1e-3 .. 1e5
    (w = 1.95, b = 3k), against the meniscus method at 200 segments (1e-10)."""
    meniscus = xec_nlp.MeniscusModel(n=200)
    for k in (1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5):
        sol = xec_nlp.solve_xec(k, W)
        ref = meniscus.solve(k, W)
        assert foot_vertices(sol.profile, sol.h, sol.R) >= 30, (k, sol.method)
        assert abs(sol.energy - ref.energy) <= 1e-6 * abs(ref.energy), (k, sol.method)


def test_young_dupre_and_jkr_closed_forms():
    assert limits.young_dupre_height(1.95) == pytest.approx(0.40776, abs=1e-5)
    assert limits.jkr_energy(1e6, 1.95) == pytest.approx(
        xec_nlp.solve_tea(1e6, 1.95).energy, rel=5 * limits.jkr_contact_radius(1e6, 1.95))
