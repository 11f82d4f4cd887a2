"""Gravity (the Bond number ``Bo``): Bo = 0 is today's model exactly, the term's
derivatives, Hellmann-Feynman, mesh convergence, the transcriptions against each other,
TEA against an independent 1-D minimisation, the extremes and a hanging sphere's
detachment."""
import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

import xec_nlp
from xec_nlp.analyse.continuation import continuation
from xec_nlp.analyse.landscape import sensitivity
from xec_nlp.model import geometry
from xec_nlp.model.params import Params
from xec_nlp.model.solution import ROW_FIELDS, DetachmentError, SolverError
from xec_nlp.model.terms import with_gravity
from xec_nlp.solve.manifold import energy_on_manifold
from xec_nlp.transcribe import cap, meniscus, profile, starts

from test_derivatives import central_gradient

V0 = 4 * math.pi / 3

# recorded from the code before gravity existed (same machine, same calls):
# solve_xec(k, 1.95, n=100, method=...) -> (energy, IPOPT iterations)
BEFORE = {(0.5, "profile"): (-10.187095526056108, 31), (3.0, "profile"): (-8.403519956862219, 29),
          (50.0, "auto"): (-3.6993749375548273, 49), (1e4, "auto"): (-0.4312470272398089, 52),
          (3.0, "meniscus"): (-8.403516538481947, 70)}
BEFORE_TEA = {1.0: -5.22713428557231, 10.0: -3.2756484869071976}   # solve_tea(k, 1.5)


@pytest.mark.parametrize("k, method", sorted(BEFORE))
def test_bond_zero_is_the_old_model_exactly(k, method):
    energy, iterations = BEFORE[(k, method)]
    for kwargs in ({}, {"bond": 0.0}, {"bond": 0, "bond_fluid": None}):
        sol = xec_nlp.solve_xec(k, 1.95, n=100, method=method, **kwargs)
        assert sol.energy == pytest.approx(energy, rel=1e-13, abs=1e-13)
        assert sol.iterations == iterations and "gravity" not in sol.terms
        assert sol.gravity == 0.0 and sol.as_row()["gravity"] == 0.0


def test_bond_zero_tea_is_the_closed_form():
    for k, energy in BEFORE_TEA.items():
        sol = xec_nlp.solve_tea(k, 1.5, bond=0.0)
        assert sol.energy == pytest.approx(energy, rel=1e-14)
        assert xec_nlp.TEAModel().method == "manifold"


def test_parameters_rows_and_physical_units():
    p = Params(k=1.0, w=1.5)
    assert (p.bond, p.bond_fluid, p.gravity) == (0.0, 0.0, False)
    assert Params(k=1.0, w=1.5, bond=0.3).bond_fluid == 0.3
    assert Params(k=1.0, w=1.5, bond=0.3, bond_fluid=0.1).gravity
    assert p.as_vector() == [1.0, 1.5, 1.0, 3.0]             # the old order, untouched
    for bad, name in ((math.nan, "bond"), (math.inf, "bond"), ("1", "bond"), (True, "bond")):
        with pytest.raises(ValueError, match=name):
            Params(k=1.0, w=1.5, bond=bad)
    with pytest.raises(ValueError, match="bond_fluid"):
        Params(k=1.0, w=1.5, bond_fluid=math.nan)
    # a 1 mm bead of a water-like gel in air: Bo = 1000 g (1e-3)^2 / 0.072
    q = Params.from_physical(R0=1e-3, gamma=0.072, W=0.1, K=1e3, density_difference=1000.0)
    assert q.bond == pytest.approx(1000 * 9.80665 * 1e-6 / 0.072, rel=1e-14)
    assert q.bond_fluid == q.bond
    q = Params.from_physical(R0=50e-6, gamma=0.072, W=0.1, K=1e3, density_difference=50.0,
                             density_difference_fluid=-10.0, g=9.81)
    assert q.bond < 0.002 and q.bond_fluid == pytest.approx(-10 * 9.81 * 2.5e-9 / 0.072)
    with pytest.raises(ValueError, match="density_difference"):
        Params.from_physical(R0=1e-3, gamma=0.072, W=0.1, K=1e3, density_difference=math.nan)
    assert {"bond", "bond_fluid", "gravity"} <= set(ROW_FIELDS)


def test_moments_of_the_cap_and_of_a_profile_on_it():
    h, R = 1.3, 1.1
    c = h - R
    numeric = quad(lambda z: math.pi * (R**2 - (z - c) ** 2) * z, 0.0, h, epsabs=1e-14)[0]
    assert geometry.cap_moment(h, R) == pytest.approx(numeric, rel=1e-13)
    part = quad(lambda z: math.pi * (R**2 - (z - c) ** 2) * z, 0.0, 0.7, epsabs=1e-14)[0]
    assert geometry.ball_moment_below(h, R, 0.7) == pytest.approx(part, rel=1e-13)
    whole = geometry.cap_moment(h, R)
    assert geometry.ball_moment_below(h, R, h) == pytest.approx(whole, rel=1e-14)
    assert geometry.cap_moment(2.0, 1.0) == pytest.approx(V0)       # the sphere: V0 * R0
    errors = []
    for n in (10, 20, 40):
        prof = geometry.cap_profile(h, R, n)
        errors.append(abs(geometry.profile_moment(prof[:, 0], prof[:, 1]) - whole))
    assert errors[0] / errors[1] > 14 and errors[1] / errors[2] > 14   # fourth order


def _check_derivatives(nlp, x, p, name="gravity"):
    index = list(nlp.terms.name_out()).index(name)
    expr = nlp.terms(nlp.x, nlp.p)[index]
    f = ca.Function("f", [nlp.x, nlp.p], [expr])
    grad = ca.Function("g", [nlp.x, nlp.p], [ca.gradient(expr, nlp.x)])
    hess = ca.Function("h", [nlp.x, nlp.p], [ca.hessian(expr, nlp.x)[0]])
    g_ad = np.asarray(grad(x, p)).ravel()
    g_fd = central_gradient(lambda v: float(f(v, p)), x, 1e-6)
    assert np.allclose(g_ad, g_fd, rtol=1e-6, atol=1e-7 * max(1.0, np.abs(g_ad).max()))
    H_ad = np.asarray(ca.densify(hess(x, p)))
    H_fd = np.column_stack([central_gradient(lambda v: float(np.asarray(grad(v, p)).ravel()[j]),
                                             x, 1e-5) for j in range(x.size)])
    assert np.allclose(H_ad, H_fd, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(H_ad).max()))


def test_gravity_term_derivatives_on_every_transcription():
    rng = np.random.default_rng(1)
    nlp = profile.xec_problem(16, terms=with_gravity(None))
    assert nlp.param_names == ("k", "w", "s", "b", "bond", "bond_fluid")
    x = starts.xec_guess_from_cap(nlp.layout, 1.1, 1.35) + 1e-3 * rng.standard_normal(nlp.nx)
    _check_derivatives(nlp, x, [2.0, 1.95, 1.0, 6.0, 0.7, -0.4])
    men = meniscus.meniscus_problem(12, terms=with_gravity(None))
    sol = xec_nlp.solve_xec(50.0, 1.95, n=48, method="meniscus")
    xm = meniscus.guess_from_profile(men.layout, sol.profile, sol.h, sol.R, sol.a, sol.foot_volume)
    _check_derivatives(men, xm + 1e-4 * rng.standard_normal(men.nx), [50, 1.95, 1, 150, 0.7, 1.3])
    tea = cap.tea_problem(terms=with_gravity(None))
    _check_derivatives(tea, np.array([1.1, 1.4, 1.3]), [5.0, 1.5, 1.0, 0.8, 0.8])


def test_compiled_hessian_with_the_moment_matches_sx():
    from xec_nlp.transcribe import kernels
    if kernels.compiled_kernels(moment=True) is None:
        pytest.skip("no working C compiler")
    rng = np.random.default_rng(2)
    for n in (8, 40):
        nlp = profile.xec_problem(n, terms=with_gravity(None))
        A, B = nlp.derivatives("compiled")["hess_lag"], nlp.derivatives("sx")["hess_lag"]
        assert nlp.hessian_path == {"compiled": "compiled", "sx": "sx"}
        x = starts.xec_guess_from_cap(nlp.layout, 1.1, 1.35) + 1e-2 * rng.standard_normal(nlp.nx)
        args = (x, [2.0, 1.9, 1.3, 6.0, 0.7, -0.3], 1.2, rng.standard_normal(nlp.ng))
        a, b = (np.array(ca.densify(f(*args))) for f in (A, B))
        assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, np.max(np.abs(b)))


def test_hellmann_feynman_and_continuity_at_zero():
    """dU/dBo (central difference of the optimal energy) is the gravity term / Bo."""
    model = xec_nlp.XECModel(n=100)
    base = model.solve(3.0, 1.7, bond=0.4)
    assert base.success and base.gravity == pytest.approx(base.terms["gravity"])
    d = 1e-3
    up = model.solve(3.0, 1.7, bond=0.4 + d, warm_start=base)
    down = model.solve(3.0, 1.7, bond=0.4 - d, warm_start=base)
    derivative = (up.energy - down.energy) / (2 * d)
    assert derivative == pytest.approx(base.gravity / 0.4, rel=1e-6)
    # with the fluid lighter: dU/dBo at fixed Bo_f is the cap's moment alone
    two = model.solve(3.0, 1.7, bond=0.4, bond_fluid=0.1)
    up = model.solve(3.0, 1.7, bond=0.4 + d, bond_fluid=0.1, warm_start=two)
    down = model.solve(3.0, 1.7, bond=0.4 - d, bond_fluid=0.1, warm_start=two)
    assert (up.energy - down.energy) / (2 * d) == pytest.approx(
        geometry.cap_moment(two.h, two.R), rel=1e-6)
    # the landscape's sensitivities see the Bond numbers too (the envelope theorem)
    dU = sensitivity(two)["energy"]
    assert dU["bond"] == pytest.approx(geometry.cap_moment(two.h, two.R), rel=1e-10)
    assert 0.4 * dU["bond"] + 0.1 * dU["bond_fluid"] == pytest.approx(two.gravity, rel=1e-10)
    # Bo -> 0 is continuous: U(1e-8) - U(0) = 1e-8 M(0)
    zero, tiny = model.solve(3.0, 1.7), model.solve(3.0, 1.7, bond=1e-8)
    moment = geometry.profile_moment(zero.profile[:, 0], zero.profile[:, 1])
    assert tiny.energy - zero.energy == pytest.approx(1e-8 * moment, rel=1e-4, abs=1e-14)
    assert abs(tiny.h - zero.h) < 1e-7 and abs(tiny.contact_radius - zero.contact_radius) < 1e-7


def test_mesh_convergence_with_gravity():
    """Errors against n = 800 at Bo = 1 (measured: 8.2e-6, 2.0e-6, 2.7e-7, 3.5e-8 at
    n = 50-400, orders 2.1, 2.9, 3.0 between them, 2.65 fitted)."""
    ns = [50, 100, 200, 400]
    model = xec_nlp.XECModel(n=800)
    reference = model.solve(1.0, 1.95, bond=1.0).energy
    errors = np.array([abs(xec_nlp.solve_xec(1.0, 1.95, bond=1.0, n=n, method="profile").energy
                           - reference) for n in ns])
    order = -np.polyfit(np.log(ns), np.log(errors), 1)[0]
    assert order >= 2.0 and np.all(np.log2(errors[:-1] / errors[1:]) > 1.9), errors
    assert errors[-1] < errors[0] / 30


def test_meniscus_and_profile_agree_with_gravity():
    fine = xec_nlp.solve_xec(50.0, 1.95, bond=0.5, n=400, method="profile")
    men = xec_nlp.solve_xec(50.0, 1.95, bond=0.5, n=100, method="meniscus")
    assert fine.method == "profile" and men.method == "meniscus"
    assert men.energy == pytest.approx(fine.energy, abs=2e-6)
    assert men.gravity == pytest.approx(fine.gravity, rel=1e-5)
    # (the full profile resolves a stiff sphere's small foot slowly: its contact radius and
    # foot are the last to converge, 2.6e-5 and 1.1e-5 off at n = 400; 1.4e-5 and 5e-6 at Bo = 0)
    for name, tol in (("h", 1e-5), ("R", 1e-5), ("contact_radius", 5e-5), ("foot_volume", 3e-5)):
        assert getattr(men, name) == pytest.approx(getattr(fine, name), abs=tol), name


def test_tea_with_gravity_against_a_one_dimensional_minimisation():
    k, w = 10.0, 1.0
    for bond in (0.8, -1.0, -1.45):
        sol = xec_nlp.solve_tea(k, w, bond=bond)
        assert sol.status == "Solve_Succeeded" and sol.iterations > 0   # the NLP, not the root

        def energy(h):
            R = geometry.tea_radius(h)
            return energy_on_manifold(h, k, w) + bond * geometry.cap_moment(h, R)

        best = minimize_scalar(energy, bounds=(0.3, 2.0), method="bounded",
                               options={"xatol": 1e-11})
        assert sol.energy == pytest.approx(best.fun, abs=1e-12)
        assert sol.h == pytest.approx(best.x, abs=1e-7)
        assert sol.gravity == pytest.approx(bond * geometry.cap_moment(sol.h, sol.R), rel=1e-12)
    # b = inf in solve_xec is the same TEA answer
    assert xec_nlp.solve_xec(k, w, b=math.inf, bond=0.8).energy == pytest.approx(
        xec_nlp.solve_tea(k, w, bond=0.8).energy, abs=1e-12)


def test_extremes_are_stable():
    # a puddle: theta = 30 degrees, Bo = 3, a nearly liquid sphere
    w30 = 1 + math.cos(math.radians(30))
    flat = xec_nlp.solve_xec(1e-3, w30, bond=3.0, n=100)
    rest = xec_nlp.solve_xec(1e-3, w30, n=100)
    assert flat.success and flat.h < rest.h and flat.contact_radius > rest.contact_radius
    assert flat.energy < 3.0 * V0                                # below the resting sphere's
    # a near-sphere: 150 degrees, Bo = 0.05
    w150 = 1 + math.cos(math.radians(150))
    ball = xec_nlp.solve_xec(1e-3, w150, bond=0.05, n=100)
    assert ball.success and 0 < xec_nlp.solve_xec(1e-3, w150, n=100).h - ball.h < 0.05
    # a stiff bead barely deforms: its potential energy is its cap's, nearly Bo V0 (h - R)
    stiff = xec_nlp.solve_xec(1e4, 1.95, bond=1.0)
    assert stiff.success and stiff.method == "meniscus" and stiff.foot_volume < 0.01
    assert stiff.gravity == pytest.approx(geometry.cap_moment(stiff.h, stiff.R), rel=1e-3)
    assert stiff.gravity == pytest.approx(V0 * (stiff.h - stiff.R), rel=2e-3)
    # U(1) - U(0) is the integral of M(Bo) over 0..1, and M falls as Bo flattens the bead
    rest = xec_nlp.solve_xec(1e4, 1.95)
    moment = geometry.profile_moment(rest.profile[:, 0], rest.profile[:, 1])
    assert stiff.gravity < stiff.energy - rest.energy < moment


def test_hanging_near_its_limit_and_beyond():
    # TEA: near a -> 0 the energy is -pi a^2 (w + 2 Bo / 3) + O(a^4): it comes off at Bo = -1.5 w
    near = xec_nlp.solve_tea(10.0, 1.0, bond=-1.49)
    assert near.success and 0.05 < near.a < 0.5
    with pytest.raises(DetachmentError, match="bond = -1.6"):
        xec_nlp.solve_tea(10.0, 1.0, bond=-1.6)
    last = xec_nlp.solve_tea(10.0, 1.0, bond=-1.6, raise_on_failure=False)
    assert not last.success and last.status == "Detached" and last.a < 1e-3
    # a liquid-like sphere at 90 degrees: attached at Bo = -0.8, off at -1
    held = xec_nlp.solve_xec(1e-3, 1.0, bond=-0.8, n=100)
    assert held.success and held.a > 0.1 and held.h > xec_nlp.solve_xec(1e-3, 1.0, n=100).h
    with pytest.raises(DetachmentError) as err:
        xec_nlp.solve_xec(1e-3, 1.0, bond=-1.0, n=100)
    assert isinstance(err.value, SolverError) and "detaches" in str(err.value)


def test_continuation_along_bond_and_with_a_fixed_bond():
    walk = continuation([0.0, 0.25, 0.5, 0.75, 1.0], vary="bond", k=2.0, w=1.8, n=60)
    assert walk.all_succeeded and [s.params.bond for s in walk] == [0.0, 0.25, 0.5, 0.75, 1.0]
    gravity = walk.table()["gravity"]
    assert gravity[0] == 0.0 and np.all(np.diff(gravity) > 0)
    for sol in walk.solutions[1:]:
        cold = xec_nlp.solve_xec(2.0, 1.8, bond=sol.params.bond, n=60)
        assert sol.energy == pytest.approx(cold.energy, abs=1e-9)
    along_k = continuation([1.0, 2.0], w=1.8, n=60, bond=0.5)
    assert along_k.all_succeeded and all(s.params.bond == 0.5 for s in along_k)
    assert along_k[1].energy == pytest.approx(walk[2].energy, abs=1e-9)
