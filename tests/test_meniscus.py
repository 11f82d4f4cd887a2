"""The meniscus-only transcription (xec_nlp.transcribe.meniscus): against the continuum reference,
against the full-profile method, its mesh convergence, warm starts and derivatives."""
import math

import casadi as ca
import numpy as np
import pytest

import xec_nlp
from xec_nlp.analyse.reference import solve_reference
from xec_nlp.solve.meniscus_model import MeniscusModel
from xec_nlp.transcribe import meniscus


@pytest.fixture(scope="module")
def references():
    return {k: solve_reference(k, 1.95, tol=1e-13) for k in (1.0, 10.0, 100.0)}


def test_converges_to_the_continuum_reference(references):
    """Relative error in U below 1e-8 from n = 50 at k = 1, 10, 100, and falling with n
    (the full profile needs n = 800-1600 for that at k = 100)."""
    for k, ref in references.items():
        errors = {}
        for n in (25, 50, 100):
            sol = xec_nlp.solve_xec(k, 1.95, n=n, method="meniscus")
            assert sol.method == "meniscus" and sol.success
            errors[n] = abs(sol.energy - ref.energy) / abs(ref.energy)
            if n >= 50:
                assert errors[n] < 1e-8, (k, n, errors)
                assert sol.h == pytest.approx(ref.h, abs=1e-8)
                assert sol.contact_radius == pytest.approx(ref.contact_radius, abs=1e-7)
                assert sol.foot_volume == pytest.approx(ref.foot_volume, rel=1e-6)
        assert errors[100] < errors[25] / 10, (k, errors)


def test_agrees_with_the_full_profile_and_is_consistent(references):
    for k, ref in references.items():
        men = xec_nlp.solve_xec(k, 1.95, n=100, method="meniscus")
        full = xec_nlp.solve_xec(k, 1.95, n=400)
        full_err = abs(full.energy - ref.energy)
        assert abs(men.energy - full.energy) <= 2 * full_err + 1e-9
        assert men.laplace_pressure == pytest.approx(full.laplace_pressure, rel=1e-4, abs=1e-5)
        # the detach point lies on the cap's sphere, above the substrate; the meniscus
        # leaves the substrate at Young's angle (cos = w/s - 1)
        rho_d, z_d = meniscus.detach_point(men.h, men.R, men.detach_angle)
        assert math.hypot(rho_d, z_d - (men.h - men.R)) == pytest.approx(men.R, rel=1e-12)
        assert 0 < z_d < men.h
        assert men.contact_angle_micro == pytest.approx(math.acos(0.95), abs=2e-3)
        prof = men.profile       # meniscus then exposed cap, ending at the top (0, h)
        assert prof[0, 1] == 0 and prof[-1] == pytest.approx([0.0, men.h], abs=1e-12)
        assert men.terms["surface"] + men.terms["adhesion"] + men.terms["hertz"] + \
            men.terms["bulk"] == pytest.approx(men.energy, abs=1e-12)


def test_continuation_warm_starts_the_meniscus():
    ks = list(np.geomspace(0.5, 50, 8))
    model = MeniscusModel(n=40)
    sweep = xec_nlp.continuation(ks, solver=model)
    assert sweep.all_succeeded and not sweep.extra_solves
    cold_iterations = 0
    for sol in sweep:    # a warm step that lands on the spurious hugging minimum is redone cold
        cold = MeniscusModel(n=40).solve(sol.params.k, 1.95)
        assert sol.energy == pytest.approx(cold.energy, abs=1e-9)
        cold_iterations += cold.iterations
    assert sum(s.iterations for s in sweep) < 0.8 * cold_iterations


def test_meniscus_nlp_derivatives_against_finite_differences():
    """Gradient of the objective and Jacobian of every constraint block (foot volume
    between meniscus and sphere, exposed cap, detach point) at a random point."""
    nlp = meniscus.meniscus_problem(12)
    sol = MeniscusModel(n=12).solve(2.0, 1.9)
    rng = np.random.default_rng(1)
    x = sol.x + 1e-3 * rng.standard_normal(sol.x.size)
    p = [2.0, 1.9, 1.0, 6.0]
    f = ca.Function("f", [nlp.x, nlp.p], [nlp.f, ca.gradient(nlp.f, nlp.x)])
    g = ca.Function("g", [nlp.x, nlp.p], [nlp.g, ca.jacobian(nlp.g, nlp.x)])
    grad = np.asarray(f(x, p)[1]).ravel()
    jac = np.asarray(ca.densify(g(x, p)[1]))
    eps = 1e-6
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = eps
        fd_f = (float(f(x + e, p)[0]) - float(f(x - e, p)[0])) / (2 * eps)
        fd_g = (np.asarray(g(x + e, p)[0]).ravel() - np.asarray(g(x - e, p)[0]).ravel()) / (2 * eps)
        assert grad[i] == pytest.approx(fd_f, rel=1e-6, abs=1e-7), i
        assert np.allclose(jac[:, i], fd_g, rtol=1e-6, atol=1e-7), i


def test_meniscus_refuses_what_it_cannot_do():
    with pytest.raises(ValueError, match="no foot"):
        MeniscusModel(n=20).solve(1.0, 1.9, b=math.inf)
    tea_like = xec_nlp.solve_xec(1.0, 1.9, b=math.inf, method="meniscus")
    assert tea_like.foot_volume == 0 and tea_like.success
    with pytest.raises(ValueError, match="method"):
        xec_nlp.solve_xec(1.0, 1.9, method="spline")
    from xec_nlp.analyse.landscape import kkt_residuals    # its model is found (the cached one)
    res = kkt_residuals(xec_nlp.solve_xec(1.0, 1.9, n=20, method="meniscus"))
    assert res["constraint_violation"] < 1e-8 and res["stationarity"] < 1e-6


def test_the_predictor_extrapolates_about_the_sphere_and_a_walk_switches_method_warm():
    """MeniscusModel.predict: the cubic through four meniscus solutions, about the cap's
    sphere, keeps every vertex outside it and lands near the next solution; the walk of
    the default model (auto: the meniscus from k = 30) starts its first meniscus point
    from the last profile point, at the cold solve's minimum."""
    from xec_nlp.solve.meniscus_model import _about_sphere
    ks = list(np.geomspace(10, 200, 10))
    sweep = xec_nlp.continuation(ks, w=1.95, n=100, start=10)
    men = [s for s in sweep if s.method == "meniscus"]
    assert sweep.all_succeeded and len(men) >= 6
    model = xec_nlp.solve.api.cached_auto_model(100).meniscus
    layout = model.nlp.layout
    back = _about_sphere(layout, _about_sphere(layout, men[0].x), inverse=True)
    assert np.allclose(back, men[0].x, rtol=0, atol=1e-12)
    coords = [math.log(s.params.k) for s in men[:4]]
    start = model.predict(men[:4], coords, math.log(men[4].params.k))
    blocks = layout.blocks
    phi = blocks["phi"]
    assert abs(start.x[phi][0] - men[4].x[phi][0]) < 0.1 * abs(men[3].x[phi][0] - men[4].x[phi][0])
    rho, z = start.x[blocks["rho"]][1:], start.x[blocks["z"]]
    centre = start.x[blocks["h"]][0] - start.x[blocks["R"]][0]
    assert np.all(np.hypot(rho, z - centre) > start.x[blocks["R"]][0])
    assert model.predict(men[:1], coords[:1], coords[1]) is None
    for sol in men:
        cold = MeniscusModel(n=model.n).solve(sol.params.k, 1.95, 1.0, sol.params.b)
        assert sol.energy == pytest.approx(cold.energy, abs=1e-9)
        if sol is men[0]:
            assert sol.iterations < cold.iterations     # started from the profile point
