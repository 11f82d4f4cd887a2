"""TEA model: exact 1-D reduction and the two analytic limits."""
import math

import numpy as np
import pytest

import xec_nlp
from xec_nlp import geometry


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
