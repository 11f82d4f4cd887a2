"""Every energy term's gradient and Hessian (as assembled in the XEC and TEA
NLPs) against central finite differences."""
import casadi as ca
import numpy as np
import pytest

import xec_nlp
from xec_nlp.model.energy import TERMS
from xec_nlp.transcribe import cap, profile, starts


def central_gradient(f, x, eps):
    g = np.zeros_like(x)
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = eps
        g[i] = (f(x + e) - f(x - e)) / (2 * eps)
    return g


@pytest.fixture(scope="module")
def xec_point():
    sol = xec_nlp.solve_xec(2.0, 1.95, n=16)
    rng = np.random.default_rng(0)
    x = sol.x + 1e-3 * rng.standard_normal(sol.x.size)  # off the optimum and off the sphere
    return profile.xec_problem(16), x, [2.0, 1.95, 1.0, 6.0]


@pytest.mark.parametrize("term", ["hertz", "bulk", "surface", "adhesion"])
def test_xec_term_derivatives(xec_point, term):
    nlp, x, p = xec_point
    index = list(TERMS).index(term)
    expr = nlp.terms(nlp.x, nlp.p)[index]
    f = ca.Function("f", [nlp.x, nlp.p], [expr])
    grad = ca.Function("g", [nlp.x, nlp.p], [ca.gradient(expr, nlp.x)])
    hess = ca.Function("h", [nlp.x, nlp.p], [ca.hessian(expr, nlp.x)[0]])
    fx = lambda v: float(f(v, p))
    g_fd = central_gradient(fx, x, 1e-6)
    g_ad = np.asarray(grad(x, p)).ravel()
    assert np.allclose(g_ad, g_fd, rtol=1e-6, atol=1e-7 * max(1.0, np.abs(g_ad).max()))
    H_ad = np.asarray(ca.densify(hess(x, p)))
    H_fd = np.column_stack([
        central_gradient(lambda v: float(np.asarray(grad(v, p)).ravel()[j]), x, 1e-5)
        for j in range(x.size)])
    assert np.allclose(H_ad, H_fd, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(H_ad).max()))
    assert np.allclose(H_ad, H_ad.T)


def test_constraint_jacobian(xec_point):
    nlp, x, p = xec_point
    g = ca.Function("g", [nlp.x], [nlp.g])
    J = np.asarray(ca.densify(ca.Function("J", [nlp.x], [ca.jacobian(nlp.g, nlp.x)])(x)))
    J_fd = np.column_stack([
        (np.asarray(g(x + e)).ravel() - np.asarray(g(x - e)).ravel()) / 2e-6
        for e in np.eye(x.size) * 1e-6])
    assert np.allclose(J, J_fd, rtol=1e-6, atol=1e-7)


def test_tea_term_derivatives():
    nlp = cap.tea_problem()
    x, p = np.array([1.1, 1.4, 1.3]), [5.0, 1.5, 1.0]
    for index in range(4):
        expr = nlp.terms(nlp.x, nlp.p)[index]
        f = ca.Function("f", [nlp.x, nlp.p], [expr])
        grad = ca.Function("g", [nlp.x, nlp.p], [ca.gradient(expr, nlp.x)])
        H = np.asarray(ca.densify(ca.Function("h", [nlp.x, nlp.p], [ca.hessian(expr, nlp.x)[0]])(x, p)))
        assert np.allclose(np.asarray(grad(x, p)).ravel(),
                           central_gradient(lambda v: float(f(v, p)), x, 1e-6), rtol=1e-7, atol=1e-8)
        H_fd = np.column_stack([central_gradient(lambda v: float(np.asarray(grad(v, p)).ravel()[j]), x, 1e-5)
                                for j in range(3)])
        assert np.allclose(H, H_fd, rtol=1e-6, atol=1e-7)


def test_curvature_corrected_geometry_is_fourth_order():
    from xec_nlp.model import geometry
    h, R = 1.7, 1.3
    errors = []
    for n in (10, 20, 40):
        prof = geometry.cap_profile(h, R, n)
        errors.append((geometry.profile_area(prof[:, 0], prof[:, 1]) - 2 * np.pi * R * h,
                       geometry.profile_volume(prof[:, 0], prof[:, 1]) - geometry.cap_volume(h, R)))
    errors = np.abs(np.array(errors))
    assert np.all(errors[:-1] / errors[1:] > 14)  # ratio 16 for fourth order


def _dense(f, *args):
    return np.array(ca.densify(f(*args)))


def test_compiled_and_sx_hessians_agree():
    """The Lagrangian Hessian assembled from the compiled segment kernels against the
    whole-profile SX Hessian: at random points near a cap (random multipliers) and at a
    converged solution with its multipliers, on meshes from the smallest up."""
    from xec_nlp.transcribe import kernels
    if kernels.compiled_kernels() is None:
        pytest.skip("no working C compiler: only the SX Hessian exists here")
    rng = np.random.default_rng(3)
    for n in (8, 9, 40, 200):
        nlp = profile.xec_problem(n)
        compiled = nlp.derivatives("compiled")["hess_lag"]
        sx = nlp.derivatives("sx")["hess_lag"]
        assert nlp.hessian_path == {"compiled": "compiled", "sx": "sx"}
        base = starts.xec_guess_from_cap(nlp.layout, 1.1, 1.35)
        points = [(base + 1e-2 * rng.standard_normal(nlp.layout.nx), [2.0, 1.9, 1.3, 6.0],
                   rng.uniform(0.5, 2), rng.standard_normal(nlp.layout.ng)) for _ in range(3)]
        sol = xec_nlp.solve_xec(2.0, 1.9, n=n)
        points.append((sol.x, [2.0, 1.9, 1.0, 6.0], 1.0, sol.lam_g))
        for args in points:
            A, B = _dense(compiled, *args), _dense(sx, *args)
            assert np.max(np.abs(A - B)) <= 1e-12 * max(1.0, np.max(np.abs(B))), n


def test_compiled_hessian_solves_alike_and_falls_back_without_a_compiler(tmp_path, monkeypatch):
    from xec_nlp.transcribe import kernels
    if kernels.compiled_kernels() is None:
        pytest.skip("no working C compiler")
    a = xec_nlp.XECModel(n=60, hessian="compiled").solve(3.0, 1.9)
    b = xec_nlp.XECModel(n=60, hessian="sx").solve(3.0, 1.9)
    assert a.energy == pytest.approx(b.energy, abs=1e-12) and np.allclose(a.x, b.x, atol=1e-9)
    # a machine without a compiler: the SX path, said in the log; "compiled" is refused
    monkeypatch.setattr(kernels, "_LOADED", {})
    monkeypatch.setenv("XEC_NLP_CACHE", str(tmp_path))
    monkeypatch.setenv("XEC_NLP_CC", str(tmp_path / "no-such-cc"))
    model = xec_nlp.XECModel(n=30)
    assert model.solve(3.0, 1.9).success and model.hessian_path == "sx"
    with pytest.raises(RuntimeError, match="compiled"):
        xec_nlp.XECModel(n=30, hessian="compiled").solve(3.0, 1.9)
    with pytest.raises(ValueError, match="hessian"):
        xec_nlp.XECModel(n=30, hessian="fast")
