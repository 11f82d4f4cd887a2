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


def decimal_root(k, w, s, flat):
    """The TEA root by bisection in 60-digit decimal arithmetic: in log u = log(8 - h^3),
    or in log h for a flattened cap (``flat``); the floats' exact values."""
    from decimal import Decimal as D, getcontext
    getcontext().prec = 60
    pi = D("3.14159265358979323846264338327950288419716939937510582097494")
    k, w, s = D(k), D(w), D(s)

    def F(h):             # F(h) = pi (w - 2s) + 3 pi s h^3 / (h^3 + 4) - k/6 A^(3/2)
        h3 = h * h * h
        A = (8 - h3) / (3 * h)
        return pi * (w - 2 * s) + 3 * pi * s * h3 / (h3 + 4) - k / 6 * A * A.sqrt()

    def F_of_u(u):
        h = (8 - u) ** (D(1) / 3)
        A = u / (3 * h)
        return pi * w - pi * s * u / (12 - u) - k / 6 * A * A.sqrt()
    if flat:              # F increases with h
        lo, hi = (D(10) ** -40).ln(), D(2).ln()
        f, sign = (lambda t: F(t.exp())), 1
    else:                 # F decreases with u
        lo, hi = (D(10) ** -400).ln(), (8 - D(10) ** -6).ln()
        f, sign = (lambda t: F_of_u(t.exp())), -1
    for _ in range(300):
        mid = (lo + hi) / 2
        if sign * f(mid) > 0:
            hi = mid
        else:
            lo = mid
    t = ((lo + hi) / 2).exp()
    return float(t) if flat else float((8 - t) ** (D(1) / 3))


@pytest.mark.parametrize("k, w, s, flat", [
    (1e-4, 2.5, 1.0, True), (1e-12, 5.0, 2.0, True), (1e-8, 2.0, 1.0, True),
    (3.0, 4.0, 1.0, True), (1e-6, 1.9999, 1.0, True), (1e-6, 1.95, 1.0, False),
    (0.3, 1.0, 1.0, False), (1e5, 0.01, 1.0, False), (1e200, 1.95, 0.5, False),
])
def test_manifold_root_to_rounding(k, w, s, flat):
    """The root against a 60-digit bisection, flattened caps (w near or above 2 s, where
    TEA alone has an answer) included: solve_tea(1e-4, 2.5) had raised a TypeError (the
    cube root of a negative 8 - u, a complex number), and near h = 0 the old F lost its
    digits in w + s q.  The Newton iterations stay few."""
    sol = xec_nlp.solve_tea(k, w, s)
    assert sol.success and sol.energy < 0
    assert sol.h == pytest.approx(decimal_root(k, w, s, flat), rel=5e-14)
    assert sol.iterations <= (20 if flat else 10)
    assert sum(sol.terms.values()) == pytest.approx(sol.energy, rel=1e-14)
    assert sol.profile[0, 0] == pytest.approx(sol.a, rel=1e-12)   # the outline meets a


def test_a_cap_flattened_past_floating_point_is_a_failure():
    sol = xec_nlp.solve_tea(1e-250, 3.0, raise_on_failure=False)
    assert not sol.success and sol.status == "NaN_in_result"
    assert "beyond floating point" in sol.notes[-1]
    with pytest.raises(xec_nlp.SolverError):
        xec_nlp.solve_tea(1e-250, 3.0)


def test_manifold_outline_is_the_cap_profile():
    """The manifold's own outline (without np.linspace's overhead) is geometry.cap_profile's."""
    from xec_nlp.solve.manifold import cap_outline
    for k, w, n in ((0.1, 1.95, 200), (30.0, 0.5, 7), (1e4, 1.0, 1)):
        sol = xec_nlp.solve_tea(k, w, n_profile=max(n, 2))
        theta = geometry.macro_contact_angle(sol.h, sol.R)
        assert np.array_equal(cap_outline(sol.h, sol.R, theta, n), geometry.cap_profile(sol.h, sol.R, n))
        assert np.allclose(sol.profile, geometry.cap_profile(sol.h, sol.R, max(n, 2)), rtol=0, atol=1e-14)
