"""Distinct gel and fluid surfaces (issue 12): s_gel, w_gel, s_gf on the meniscus
transcription, against the extended meniscus-shooting reference, Young's law at both
ends of the meniscus, the dry-cap regime, refusals and derivatives."""
import math

import casadi as ca
import numpy as np
import pytest

import xec_nlp
from xec_nlp.analyse.reference import solve_reference
from xec_nlp.solve.meniscus_model import MeniscusModel
from xec_nlp.transcribe import meniscus

CASES = [  # (k, split parameters): s_gf in [0, 0.25], s_gel/s in [0.8, 1.2], w_gel != w
    (3.0, {"s_gf": 0.1}),
    (30.0, {"s_gf": 0.2}),
    (3.0, {"s_gel": 0.9, "w_gel": 1.7}),
    (0.3, {"w_gel": 1.95, "s_gel": 1.1, "s_gf": 0.15}),
    (3.0, {"s_gel": 1.2, "s_gf": 0.25}),
    (30.0, {"s_gel": 0.8, "w_gel": 1.5}),
    (1.0, {"w_gel": 1.7, "s_gf": 0.05}),
]


@pytest.fixture(scope="module")
def split400():
    return MeniscusModel(n=400, split=True)


@pytest.mark.parametrize("k, split", CASES, ids=[f"k{k:g}-{s}" for k, s in CASES])
def test_split_model_matches_the_shooting_reference(split400, k, split):
    """The issue asks 3e-6 relative in U at n = 400; measured 3e-11 to 5e-10."""
    ref = solve_reference(k, 1.9, **split)
    sol = split400.solve(k, 1.9, **split)
    assert sol.foot_volume > 0 and sol.method == "meniscus"
    assert abs(sol.energy - ref.energy) / abs(ref.energy) < 1e-8
    assert sol.contact_radius == pytest.approx(ref.contact_radius, abs=1e-8)
    assert sol.h == pytest.approx(ref.h, abs=1e-8)


def test_young_angles_at_both_ends_and_the_areas():
    model = MeniscusModel(n=50, split=True)
    for k, split in CASES:
        sol = model.solve(k, 1.9, **split)
        p = sol.params
        assert sol.contact_angle_micro == pytest.approx(p.young_angle, abs=3e-3), (k, split)
        assert sol.contact_angle_gel == pytest.approx(p.gel_angle, abs=3e-3), (k, split)
        assert sol.exposed_area + sol.wetted_area == pytest.approx(2 * math.pi * sol.R * sol.h,
                                                                   rel=1e-12)
        assert sol.exposed_area == pytest.approx(
            2 * math.pi * sol.R**2 * (1 - math.cos(sol.detach_angle)), rel=1e-12)


def test_defaults_are_the_paper_model():
    plain, split = MeniscusModel(n=50), MeniscusModel(n=50, split=True)
    for k in (0.5, 5.0, 50.0):
        a, b = plain.solve(k, 1.9), split.solve(k, 1.9)
        assert b.energy == pytest.approx(a.energy, abs=1e-12)
        assert b.terms == pytest.approx(a.terms, abs=1e-12)
        assert a.contact_angle_gel == pytest.approx(0.0, abs=2e-3)     # tangent
    s = xec_nlp.solve_xec(5.0, 1.9, s_gel=1.0, w_gel=1.9, s_gf=0.0)  # explicit defaults
    assert s.method == "profile"


def test_dry_cap_when_theta_plus_theta_gel_exceeds_the_cap_angle():
    """A soft cap (k = 0.3) meets the glass at a low angle: with s_gf = 0.2,
    theta + theta_gel is above it, no foot can lower the energy, the dry cap
    (the TEA model with the gel's tensions) is the answer, said in the notes."""
    sol = xec_nlp.solve_xec(0.3, 1.9, s_gf=0.2, n=50)
    dry = xec_nlp.solve_tea(0.3, 1.9, 1.0)
    assert sol.foot_volume == 0 and sol.energy == pytest.approx(dry.energy, abs=1e-12)
    assert any("dry cap" in note for note in sol.notes)
    p = sol.params
    assert p.young_angle + p.gel_angle >= dry.contact_angle_macro
    wet = xec_nlp.solve_xec(3.0, 1.9, s_gf=0.2, n=50)      # a stiffer cap keeps its foot
    assert wet.foot_volume > 0.1 and wet.energy < xec_nlp.solve_tea(3.0, 1.9).energy


def test_collapsed_gel_is_flagged():
    sol = xec_nlp.solve_xec(0.3, 1.9, w_gel=1.7, n=50)
    assert sol.success and sol.a > 0.5 and sol.foot_volume > 0.5 * 4 * math.pi / 3
    assert any("collapsed gel" in note for note in sol.notes)


def test_split_parameters_are_validated():
    with pytest.raises(ValueError, match="film"):
        xec_nlp.Params(k=1, w=1.9, s_gel=1.3, s_gf=0.1)
    # w_gel = w = 1.9 >= 2 s_gel: a valid region, the elastic cap holds it (issue 21)
    assert xec_nlp.Params(k=1, w=1.9, s_gel=0.9).w_gel == 1.9
    with pytest.raises(ValueError, match="w_gel"):
        xec_nlp.Params(k=1, w=1.9, s_gel=0.9, w_gel=-1.0)
    with pytest.raises(ValueError, match="s_gf"):
        xec_nlp.Params(k=1, w=1.9, s_gf=-0.1)
    with pytest.raises(ValueError, match="split=True"):
        MeniscusModel(n=20).solve(1.0, 1.9, s_gf=0.1)
    with pytest.raises(ValueError, match="no fluid foot"):
        xec_nlp.solve_xec(1.0, 1.9, b=math.inf, s_gf=0.1)
    p = xec_nlp.Params.from_physical(R0=2e-5, gamma=0.02, W=0.038, K=3000, gamma_gel=0.022,
                                     W_gel=0.036, gamma_gf=0.002)
    assert (p.s_gel, p.w_gel, p.s_gf) == pytest.approx((1.1, 1.8, 0.1))


def test_continuation_along_s_gf_matches_independent_solves():
    values = [0.0, 0.05, 0.1, 0.15]
    sweep = xec_nlp.continuation(values, vary="s_gf", k=3.0, w=1.9, n=40)
    model = MeniscusModel(n=40, split=True)
    for sol, v in zip(sweep, values):
        assert sol.params.s_gf == v
        assert sol.energy == pytest.approx(model.solve(3.0, 1.9, s_gf=v).energy, abs=1e-9)
    assert [s.energy for s in sweep] == sorted(s.energy for s in sweep)   # s_gf costs energy


def test_split_terms_gradient_and_hessian_against_finite_differences():
    nlp = meniscus.meniscus_problem(10, split=True)
    sol = MeniscusModel(n=10, split=True).solve(3.0, 1.9, s_gel=1.1, w_gel=1.7, s_gf=0.15)
    rng = np.random.default_rng(4)
    x = sol.x + 1e-3 * rng.standard_normal(sol.x.size)
    p = [3.0, 1.9, 1.0, 9.0, 1.1, 1.7, 0.15]
    grad = ca.Function("g", [nlp.x, nlp.p], [ca.gradient(nlp.f, nlp.x)])
    hess = ca.Function("h", [nlp.x, nlp.p], [ca.hessian(nlp.f, nlp.x)[0]])
    f = ca.Function("f", [nlp.x, nlp.p], [nlp.f])
    g0, H = np.asarray(grad(x, p)).ravel(), np.asarray(ca.densify(hess(x, p)))
    eps = 1e-6
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = eps
        fd = (float(f(x + e, p)) - float(f(x - e, p))) / (2 * eps)
        assert g0[i] == pytest.approx(fd, rel=1e-6, abs=1e-7), i
        fd_h = (np.asarray(grad(x + e, p)).ravel() - np.asarray(grad(x - e, p)).ravel()) / (2 * eps)
        assert np.allclose(H[:, i], fd_h, rtol=1e-5, atol=1e-6), i


def test_sensitivities_with_respect_to_the_split_parameters():
    """landscape.sensitivity(sol, model) on a split solution: dh/dp and dU/dp for
    s_gel, w_gel, s_gf (and k) against central differences of re-solves."""
    from xec_nlp.analyse.landscape import sensitivity
    model = MeniscusModel(n=60, split=True)
    base = {"k": 3.0, "s_gel": 1.05, "w_gel": 1.9, "s_gf": 0.1}

    def solve(**change):
        p = {**base, **change}
        return model.solve(p.pop("k"), 1.9, b=9.0, **p)

    sens = sensitivity(solve(), model)
    d = 1e-5
    for name in ("s_gf", "s_gel", "w_gel", "k"):
        a, b = solve(**{name: base[name] + d}), solve(**{name: base[name] - d})
        assert sens["h"][name] == pytest.approx((a.h - b.h) / (2 * d), rel=1e-5, abs=1e-8), name
        assert sens["energy"][name] == pytest.approx((a.energy - b.energy) / (2 * d), rel=1e-6), name


def test_lift_off_is_an_error_not_a_number():
    from xec_nlp.solve.meniscus_model import GelLiftOffError
    with pytest.raises(GelLiftOffError, match="lifts off"):
        xec_nlp.solve_xec(3.0, 1.9, w_gel=0.5, n=50)
    sol = xec_nlp.solve_xec(3.0, 1.9, w_gel=0.5, n=50, raise_on_failure=False)
    assert not sol.success and sol.status == "Gel_Lift_Off" and sol.a < 1e-3
    held = xec_nlp.solve_xec(3.0, 1.9, w_gel=1.3, n=50)       # a weaker gel adhesion that holds
    assert held.success and held.a > 0.5


def test_si_row_carries_the_gel_tensions():
    sol = xec_nlp.solve_xec(3.0, 1.9, s_gel=1.1, w_gel=1.8, s_gf=0.1, n=40)
    row = sol.physical_row(2e-5, 0.02)
    assert row["gamma_gel_N_per_m"] == pytest.approx(0.022)
    assert row["W_gel_N_per_m"] == pytest.approx(0.036)
    assert row["gamma_gf_N_per_m"] == pytest.approx(0.002)


def test_full_profile_model_refuses_split_values():
    with pytest.raises(ValueError, match="MeniscusModel"):
        xec_nlp.XECModel(n=20).solve(1.0, 1.9, s_gf=0.1)
    assert xec_nlp.XECModel(n=20).solve(1.0, 1.9, s_gel=1.0, w_gel=1.9).success  # the defaults


@pytest.mark.parametrize("k", [3.0, 30.0])
@pytest.mark.parametrize("s_gf", [0.0, 0.05])
def test_a_gel_adhesion_beyond_twice_its_tension_is_a_valid_region(k, s_gf):
    """w_gel >= 2 s_gel would be complete wetting for a liquid, but the gel is elastic: its
    Hertz energy holds the cap.  s_gel = 0.8, w_gel = 1.95 (refused before): the NLP and the
    meniscus shooting agree to 1e-9, and the dry cap (TEA at w_gel > 2 s_gel) solves too."""
    sol = xec_nlp.solve_xec(k, 1.95, s_gel=0.8, w_gel=1.95, s_gf=s_gf, n=100)
    ref = solve_reference(k, 1.95, s_gel=0.8, w_gel=1.95, s_gf=s_gf, tol=1e-13)
    assert sol.energy == pytest.approx(ref.energy, rel=1e-9)
    assert sol.h == pytest.approx(ref.h, rel=1e-5)
    dry = xec_nlp.solve_tea(k, 1.95, 0.8)
    assert dry.success and dry.energy == pytest.approx(
        xec_nlp.TEAModel(method="ipopt").solve(k, 1.95, 0.8).energy, rel=1e-10)
    with pytest.raises(ValueError, match="w_gel = 0.0 must be > 0"):
        xec_nlp.Params(k=k, w=1.95, s_gel=0.8, w_gel=0.0)
