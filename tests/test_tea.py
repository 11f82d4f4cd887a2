"""TEA model: exact 1-D reduction and the two analytic limits."""
import math

import numpy as np
import pytest

import xec_nlp
from xec_nlp.model import geometry


def tea_energy_1d(h, k, w, s=1.0):
    R = geometry.tea_radius(h)
    a2 = 2 * R * h - h * h
    return k / 15 * a2**2.5 + s * math.pi * (2 * R * h + a2 - 4) - w * math.pi * a2


def golden_min(f, lo, hi, tol=1e-13):
    g = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    while b - a > tol:
        if f(c) < f(d):
            b, d = d, c
            c = b - g * (b - a)
        else:
            a, c = c, d
            d = a + g * (b - a)
    return 0.5 * (a + b)


@pytest.mark.parametrize("k", [0.01, 0.3, 1.0, 10.0, 200.0, 1e4])
@pytest.mark.parametrize("w", [0.7, 1.95])
def test_tea_matches_exact_reduction(k, w):
    # bracket the 1-D minimum on a grid, then golden section
    grid = np.linspace(1e-3, 2.0, 20001)
    i = int(np.argmin([tea_energy_1d(h, k, w) for h in grid]))
    h_star = golden_min(lambda h: tea_energy_1d(h, k, w), grid[max(i - 1, 0)], grid[min(i + 1, 20000)])
    sol = xec_nlp.solve_tea(k, w)
    assert sol.success
    assert sol.energy == pytest.approx(tea_energy_1d(h_star, k, w), abs=1e-9)
    assert sol.h == pytest.approx(h_star, abs=1e-6)
    assert sol.R == pytest.approx(geometry.tea_radius(sol.h), rel=1e-9)
    assert sum(sol.terms.values()) == pytest.approx(sol.energy, abs=1e-12)
    assert sol.foot_volume == 0.0 and sol.contact_radius == sol.a


def young_dupre_height(w, s=1.0):
    """Height of the sessile drop of volume 4 pi / 3 with cos(theta) = w/s - 1."""
    c = w / s - 1
    # h = R (1 - c) and pi h^2 (3R - h) / 3 = 4 pi / 3
    shape = (1 - c) ** 2 * (3 - (1 - c))
    R = (4.0 / shape) ** (1.0 / 3.0)
    return R * (1 - c)


def test_young_dupre_height_value():
    assert young_dupre_height(1.95) == pytest.approx(0.40776, abs=1e-5)


@pytest.mark.parametrize("solve", ["tea", "xec_inf"])
def test_young_dupre_limit(solve):
    k = 1e-4
    sol = xec_nlp.solve_tea(k, 1.95) if solve == "tea" else xec_nlp.solve_xec(k, 1.95, b=math.inf, n=64)
    assert sol.h == pytest.approx(young_dupre_height(1.95), abs=1e-3)


@pytest.mark.parametrize("solve", ["tea", "xec_inf"])
def test_jkr_limit(solve):
    w = 1.95
    ratios = []
    for k in (1e2, 1e3, 1e4):
        sol = xec_nlp.solve_tea(k, w) if solve == "tea" else xec_nlp.solve_xec(k, w, b=math.inf, n=64)
        ratios.append(k * sol.a**3 / (6 * math.pi * w))
    assert ratios[-1] == pytest.approx(1.0, rel=1e-2)
    errors = [abs(r - 1) for r in ratios]
    assert errors[0] > errors[1] > errors[2]  # approaches JKR as k grows


IPOPT_TIGHT = {"tol": 1e-14, "acceptable_tol": 1e-14}


@pytest.mark.parametrize("s", [1.0, 2.0])
def test_manifold_root_is_the_ipopt_answer(s):
    """The closed-form TEA (default) against the three-variable NLP at a tight tolerance:
    h, energy, profile, multipliers and Laplace pressure agree to 1e-12 over 12 decades of k."""
    fast = xec_nlp.TEAModel()
    slow = xec_nlp.TEAModel(method="ipopt", **IPOPT_TIGHT)
    for k in np.geomspace(1e-4, 1e5, 10):
        for w in (0.01, 0.5, 1.5, 1.95, 1.999):
            a, b = fast.solve(k, w, s), slow.solve(k, w, s)
            assert a.success and a.status == b.status
            assert a.h == pytest.approx(b.h, abs=1e-12) and a.R == pytest.approx(b.R, rel=1e-12)
            assert a.energy == pytest.approx(b.energy, abs=1e-12 * max(1, abs(b.energy)))
            for name in ("hertz", "surface", "adhesion"):
                assert a.terms[name] == pytest.approx(b.terms[name], abs=1e-12 * max(1, abs(b.terms[name])))
            assert np.allclose(a.profile, b.profile, rtol=0, atol=1e-11)
            assert a.laplace_pressure == pytest.approx(b.laplace_pressure,
                                                       abs=1e-10 * max(1, abs(b.laplace_pressure)))
            assert np.allclose(a.lam_g, b.lam_g, rtol=1e-9, atol=1e-9)
            # near 180 degrees (w = 0.01) the angle amplifies h's last digits by R / a ~ 100
            assert a.contact_angle_macro == pytest.approx(b.contact_angle_macro, abs=1e-12 * b.R / b.a)


def test_manifold_solution_satisfies_kkt_independently():
    """KKT residuals of the NLP evaluated (by CasADi, not by the root finder) at the
    closed-form solution and its analytic multipliers."""
    from xec_nlp.analyse.landscape import kkt_residuals
    for k in (1e-3, 0.3, 7.0, 300.0, 2e4):
        for w in (0.2, 1.0, 1.95):
            sol = xec_nlp.solve_tea(k, w)
            res = kkt_residuals(sol)
            scale = max(1.0, k * sol.a**4)
            assert res["constraint_violation"] < 1e-13 and res["stationarity"] < 1e-12 * scale, res


def test_manifold_bracket_and_method_choice():
    from xec_nlp.solve import manifold as tea
    for w in (0.01, 1.0, 1.999):       # the root lies between the Young-Dupre height and 2
        for k in (1e-8, 1.0, 1e8):
            h, iterations = tea.cap_height(k, w)
            assert tea.young_dupre_height(w) <= h < 2.0 and iterations <= 20
    assert xec_nlp.TEAModel(method="ipopt").solve(1.0, 1.9).iterations > 0
    held = xec_nlp.TEAModel().solve(1.0, 1.9, fix={"h": 1.2})   # constrained: the NLP path
    assert held.h == pytest.approx(1.2) and held.energy > xec_nlp.solve_tea(1.0, 1.9).energy
    with pytest.raises(ValueError, match="method"):
        xec_nlp.TEAModel(method="newton")
