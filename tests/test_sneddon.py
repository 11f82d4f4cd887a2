"""The large-contact elastic law (energy.sneddon, elastic="sneddon"), at zero load like the
paper's: against an independent quadrature of Sneddon's load, against JKR's construction
(loaded work minus the flat punch's unloading), its series, its JKR limit, its derivatives
against finite differences, and where it parts from Hertz in the solved model."""
import casadi as ca
import numpy as np
import pytest

import xec_nlp
from xec_nlp.analyse import landscape
from xec_nlp.model import energy, terms
from xec_nlp.transcribe import cap, profile

_a = ca.SX.sym("a")
U = ca.Function("U", [_a], [energy.sneddon(1.0, _a)])           # k = 1
dU = ca.Function("dU", [_a], [ca.gradient(energy.sneddon(1.0, _a), _a)])
d2U = ca.Function("d2U", [_a], [ca.hessian(energy.sneddon(1.0, _a), _a)[0]])
E_STAR = 0.75                                                    # E* = 3 k / 4 at k = 1


def sneddon_load(a):
    """Sneddon's load, sphere of radius 1: E*/2 [(1 + a^2) L - 2 a]."""
    L = np.log((1 + a) / (1 - a))
    return 0.5 * E_STAR * ((1 + a * a) * L - 2 * a)


def sneddon_approach_rate(a):
    """d delta / d a for delta = a L / 2."""
    return 0.5 * np.log((1 + a) / (1 - a)) + a / (1 - a * a)


def simpson(f, a, n=200_000):
    t = np.linspace(0.0, a, n + 1)[1:]
    g = np.concatenate([[0.0], f(t)])
    return (a / n / 3) * (g[0] + g[-1] + 4 * g[1:-1:2].sum() + 2 * g[2:-1:2].sum())


@pytest.mark.parametrize("a", [0.1, 0.3, 0.6, 0.9, 0.99])
def test_energy_is_the_zero_load_energy_of_sneddons_load(a):
    """U0 = int P^2 / (4 E* a'^2) da' (a quadrature in a, not in artanh a as the law's), and
    the same as JKR builds it: the loaded work int P d delta minus P^2 / (2 x 2 E* a), the
    energy the flat punch's stiffness 2 E* a gives back on unloading at fixed a."""
    zero_load = simpson(lambda t: sneddon_load(t) ** 2 / (4 * E_STAR * t * t), a)
    assert float(U(a)) == pytest.approx(zero_load, rel=1e-10)
    loaded = simpson(lambda t: sneddon_load(t) * sneddon_approach_rate(t), a)
    assert float(U(a)) == pytest.approx(loaded - sneddon_load(a) ** 2 / (4 * E_STAR * a), rel=1e-9)
    assert float(dU(a)) == pytest.approx(sneddon_load(a) ** 2 / (4 * E_STAR * a * a), rel=1e-11)


def test_finite_at_the_spheres_radius():
    assert float(U(energy.SNEDDON_A_MAX)) == pytest.approx(0.26808, abs=1e-5)
    assert np.isfinite(float(dU(energy.SNEDDON_A_MAX)))


@pytest.mark.parametrize("a", [1e-3, 3e-3, 0.01, 0.03, 0.049, 0.051, 0.1])
def test_reduces_to_hertz_at_small_contact_radius(a):
    """U / (a^5/15) = 1 + 4 a^2 / 7 + O(a^4): the relative excess over Hertz follows the
    series on both sides of the branch to the cancellation-free series."""
    excess = float(U(a)) / (a**5 / 15) - 1
    assert excess == pytest.approx(4 / 7 * a * a, rel=2 * a * a + 1e-6)


def test_jkr_zero_load_radius_at_large_rigidity():
    """Both laws reach JKR's a^3 = 6 pi w / k as k grows (TEA, NLP path)."""
    for law in ("hertz", "sneddon"):
        model = xec_nlp.TEAModel(method="ipopt", elastic=law)
        for k in (1e6, 1e8):
            sol = model.solve(k, 1.95)
            a_jkr = (6 * np.pi * 1.95 / k) ** (1 / 3)
            assert sol.a / a_jkr == pytest.approx(1.0, abs=5 * a_jkr + 1e-6), (law, k)


def test_derivatives_against_finite_differences():
    for a in (0.02, 0.2, 0.5, 0.8, 0.95):
        eps = 1e-6 * a
        fd = (float(U(a + eps)) - float(U(a - eps))) / (2 * eps)
        assert float(dU(a)) == pytest.approx(fd, rel=1e-7)
        fd2 = (float(dU(a + eps)) - float(dU(a - eps))) / (2 * eps)
        assert float(d2U(a)) == pytest.approx(fd2, rel=1e-6)


def test_term_in_the_xec_nlp_has_finite_difference_derivatives():
    nlp = profile.xec_problem(16, terms=terms.model_terms(elastic="sneddon"))
    sol = xec_nlp.solve_xec(2.0, 1.95, n=16)
    x = sol.x.copy()
    x[nlp.blocks["a"]] = 0.7                   # inside the law's domain, off the optimum
    expr = nlp.terms(nlp.x, nlp.p)[0]
    p = [2.0, 1.95, 1.0, 6.0]
    f = ca.Function("f", [nlp.x, nlp.p], [expr])
    g = np.asarray(ca.Function("g", [nlp.x, nlp.p], [ca.gradient(expr, nlp.x)])(x, p)).ravel()
    i = nlp.blocks["a"].start
    e = np.zeros_like(x)
    e[i] = 1e-6
    assert g[i] == pytest.approx((float(f(x + e, p)) - float(f(x - e, p))) / 2e-6, rel=1e-7)
    assert np.count_nonzero(g) == 1            # a function of the contact radius alone


def test_model_bounds_the_contact_radius_and_solves_soft_spheres():
    """The law is defined for a < 1 only: the NLPs bound a just below it; the softest
    spheres, whose Hertz contact radius is well above R0, solve inside it (XEC) or end on
    the bound with a note saying so (TEA at k = 0.1)."""
    for nlp in (cap.tea_problem(terms=terms.model_terms(elastic="sneddon")),
                profile.xec_problem(16, terms=terms.model_terms(elastic="sneddon"))):
        assert nlp.ubx[nlp.blocks["a"]][0] == energy.SNEDDON_A_MAX
    assert profile.xec_problem(16).ubx[profile.xec_problem(16).blocks["a"]][0] == np.inf
    model = xec_nlp.XECModel(n=60, elastic="sneddon")
    for k in (0.1, 1.0, 10.0):
        sol = model.solve(k, 1.95)
        hertz = xec_nlp.solve_xec(k, 1.95, n=60)
        assert sol.success and 0.0 < sol.a < 1.0 and np.isfinite(sol.energy)
        assert sol.terms["hertz"] == pytest.approx(float(U(sol.a)) * k, rel=1e-12)
        assert sol.a < hertz.a                 # stiffer at large contact radius
        assert sol.energy > hertz.energy       # the same shapes cost more: a higher minimum
    soft = xec_nlp.TEAModel(elastic="sneddon").solve(0.1, 1.95)
    assert soft.success and soft.a == pytest.approx(energy.SNEDDON_A_MAX, abs=1e-9)
    assert any("sits at the bound" in note for note in soft.notes)
    assert not any("sits at the bound" in n for n in xec_nlp.TEAModel(elastic="sneddon").solve(10, 1.95).notes)


def test_where_the_two_laws_part():
    """TEA with each law: the contact radii agree to 0.1 % at k = 1e6 (a = 0.033) and
    part by more than 10 % at k = 10 (a = 1.23 with Hertz, 0.914 at zero load with
    Sneddon), the gap growing like a^2 at small a."""
    hertz, sneddon = xec_nlp.TEAModel(method="ipopt"), xec_nlp.TEAModel(elastic="sneddon")
    gaps = {}
    for k in (1e2, 1e4, 1e6):
        h, s = hertz.solve(k, 1.95), sneddon.solve(k, 1.95)
        gaps[k] = (1 - s.a / h.a, h.a)
    assert gaps[1e6][0] < 1e-3 and gaps[1e2][0] > 0.05
    # relative gap over a^2 of the Hertz solution is about constant at small a
    ratio = [gap / a**2 for gap, a in gaps.values()]
    assert ratio[1] == pytest.approx(ratio[2], rel=0.1)


def test_meniscus_method_takes_the_law():
    sol = xec_nlp.MeniscusModel(n=100, elastic="sneddon").solve(3.0, 1.95)
    ref = xec_nlp.XECModel(n=400, elastic="sneddon").solve(3.0, 1.95)
    assert sol.a < 1.0 and sol.energy == pytest.approx(ref.energy, rel=1e-5)


def test_commands_take_the_law(tmp_path):
    import csv
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "xec_nlp.cli.solve", "--k", "3", "--elastic",
                          "sneddon", "--json"], capture_output=True, text=True, check=True).stdout
    report = json.loads(out)
    api = xec_nlp.solve_xec(3.0, 1.95, elastic="sneddon")
    assert report["elastic"] == "sneddon" and report["solution"]["h"] == pytest.approx(api.h, abs=1e-8)
    subprocess.run([sys.executable, "-m", "xec_nlp.cli.sweep", "--k", "2", "5", "--elastic",
                    "sneddon", "--model", "xec", "--no-figures", "--quiet", "--out", str(tmp_path)],
                   check=True, capture_output=True)
    with open(tmp_path / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["elastic"] for r in rows] == ["sneddon", "sneddon"]
    for r in rows:
        ref = xec_nlp.solve_xec(float(r["k"]), 1.95, elastic="sneddon")
        assert float(r["h"]) == pytest.approx(ref.h, abs=1e-7) and float(r["a"]) < 1.0


def test_sensitivity_of_a_sneddon_solution_against_finite_differences():
    model = xec_nlp.XECModel(n=60, elastic="sneddon")
    sol = model.solve(3.0, 1.95)
    dh = landscape.sensitivity(sol, model)["h"]
    e = 1e-4
    fd_w = (model.solve(3.0, 1.95 + e).h - model.solve(3.0, 1.95 - e).h) / (2 * e)
    fd_k = (model.solve(3.0 + e, 1.95, b=9.0).h - model.solve(3.0 - e, 1.95, b=9.0).h) / (2 * e)
    assert dh["w"] == pytest.approx(fd_w, rel=1e-5) and dh["k"] == pytest.approx(fd_k, rel=1e-4)
