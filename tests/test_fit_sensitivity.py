"""The fit's Jacobian from the model's own sensitivities, and a fit that builds nothing.

``XECModel.profile_derivatives`` (the implicit function theorem on the KKT system the
solve ends on, :mod:`xec_nlp.solve.sensitivity`) is checked against central differences of
solves; the fit's Jacobian columns in ``log k, w, bond`` built from it against central
differences of the residuals; and a fit, once its model exists, is shown to construct no
CasADi Function, ``nlpsol`` or derivative (counted at CasADi's Python entry points).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import xec_nlp
from xec_nlp.measure.fit import objective
from xec_nlp.testing import synthetic as syn


@pytest.fixture(scope="module")
def model():
    return xec_nlp.XECModel(n=100)


@pytest.fixture(scope="module")
def tight():
    """Solves to 1e-12 (IPOPT's tol; the default is 1e-10): central differences 1e-5
    apart are then good to about 1e-7 (at 1e-10 their noise was 1e-5 of the derivative)."""
    return xec_nlp.XECModel(n=100, tol=1e-12)


def _central(model, sol, name, step, base):
    up, down = dict(base), dict(base)
    up[name] += step
    down[name] -= step
    p_up = model.solve(**up, warm_start=sol).profile
    p_down = model.solve(**down, warm_start=sol).profile
    return (p_up - p_down) / (2 * step)


@pytest.mark.parametrize("k, w", [(0.3, 1.5), (3.0, 1.8), (40.0, 1.95)])
def test_profile_derivatives_match_central_differences(tight, k, w):
    """Each parameter's column of d profile / d p, against central differences of warm
    solves 1e-5 apart (relative): within 1e-6 of the largest entry."""
    model = tight
    base = {"k": k, "w": w, "b": 3.0 * k}
    sol = model.solve(**base)
    D = model.profile_derivatives(sol)
    assert set(D) == {"k", "w", "s", "b"}
    for name in ("k", "w", "b"):
        fd = _central(model, sol, name, 1e-5 * max(abs(base[name]), 1.0), base)
        scale = np.max(np.abs(fd))
        assert scale > 0
        assert np.max(np.abs(D[name] - fd)) <= 1e-6 * scale, name


@pytest.mark.parametrize("bond", [0.0, 0.4])
def test_profile_derivatives_in_the_bond_number(tight, bond):
    """At Bo = 0 (on the twin model with gravity, asked for with ``gravity=True``) and at
    Bo = 0.4: d profile / d Bo (gel and fluid together, as a fit moves them) against
    central differences."""
    model = tight
    base = {"k": 2.0, "w": 1.7, "b": 6.0, "bond": bond}
    sol = model.solve(**base)
    D = model.profile_derivatives(sol, gravity=True)
    fd = _central(model, sol, "bond", 1e-5, base)
    assert np.max(np.abs(D["bond"] + D["bond_fluid"] - fd)) <= 1e-6 * np.max(np.abs(fd))


def test_profile_derivatives_refuse_another_mesh(model):
    for other in (xec_nlp.XECModel(n=60), xec_nlp.XECModel(n=100, grading=0.5)):
        with pytest.raises(ValueError, match="mesh"):
            model.profile_derivatives(other.solve(1.0, 1.8))


def _edge(model, k=3.0, w=1.8, R0=25.0):
    sol = model.solve(k, w, b=3.0 * k)
    x, z = syn.synthetic_edge(sol.profile, R0=R0, noise=0.05, rng=3)
    return np.column_stack([x + 0.7, z + 0.1]), sol


@pytest.mark.parametrize("bond", [0.0, 0.3])
def test_fit_jacobian_matches_central_differences(model, bond):
    """The fit's Jacobian columns in log k, w and (freed) bond, from the sensitivities,
    against central differences of the residuals (a solve each side, 1e-5 apart).  Points
    whose nearest segment switches within the step (the fold at the axis, the contact
    corner) are not smooth: at most 2 % may differ."""
    pts, _ = _edge(model)
    sq_w = np.random.default_rng(1).uniform(0.5, 1.5, len(pts))
    theta = np.array([math.log(2.5), 1.75, math.log(25.3), 0.6, 0.05, 0.01, bond])
    free = np.ones(7, dtype=bool)
    obj = objective.Objective(model, 3.0, pts, sq_w)
    r, sol, *_ = obj(theta)
    assert objective.profile_moves(model, sol, theta, 3.0, [0, 1, 6]) is not None
    J = objective.jacobian(obj, theta, r, free)
    for j, h in ((0, 1e-5), (1, 1e-5), (6, 1e-5)):
        up, down = theta.copy(), theta.copy()
        up[j] += h
        down[j] -= h
        fd = (obj(up)[0] - obj(down)[0]) / (2 * h)
        close = np.abs(fd - J[:, j]) <= 1e-4 * np.max(np.abs(fd))
        assert close.mean() > 0.98, (objective.PARAMS[j], close.mean())


def test_fit_jacobian_falls_back_to_differences(model):
    """A model without sensitivities (any object with ``solve`` only) still gets a
    Jacobian: forward differences, as close to the sensitivities' as their step allows."""
    class Plain:
        def __init__(self, inner):
            self.inner = inner

        def solve(self, *args, **kwargs):
            return self.inner.solve(*args, **kwargs)

    pts, _ = _edge(model)
    sq_w = np.ones(len(pts))
    theta = np.array([math.log(2.5), 1.75, math.log(25.3), 0.6, 0.05, 0.01])
    exact = objective.Objective(model, 3.0, pts, sq_w)
    plain = objective.Objective(Plain(model), 3.0, pts, sq_w)
    r = exact(theta)[0]
    J1 = objective.jacobian(exact, theta, r)
    J2 = objective.jacobian(plain, theta, plain(theta)[0])
    for j in (0, 1):
        assert np.linalg.norm(J1[:, j] - J2[:, j]) <= 0.05 * np.linalg.norm(J1[:, j])
    assert np.allclose(J1[:, 2:6], J2[:, 2:6])


class _Counter:
    """Counts calls of CasADi's constructors of Functions, solvers and derivatives."""

    NAMES = ("Function", "nlpsol", "qpsol", "rootfinder", "integrator", "jacobian", "hessian",
             "gradient", "jtimes", "Linsol", "external")

    def __init__(self, monkeypatch):
        self.calls = {}
        for name in self.NAMES:
            original = getattr(ca, name)

            def counted(*args, _original=original, _name=name, **kwargs):
                self.calls[_name] = self.calls.get(_name, 0) + 1
                return _original(*args, **kwargs)
            monkeypatch.setattr(ca, name, counted)


def test_a_fit_builds_nothing_once_its_model_exists(monkeypatch, field_library):
    """After one fit has built what the fits of a model need (the model, its gravity twin,
    their KKT blocks), fits of other spheres (edges of k 0.8 and 12, Bo held and freed, a
    stack's warm start; two rendered frames of a stack through ``fit_field``) construct no
    CasADi Function, ``nlpsol`` or symbolic derivative."""
    library = field_library
    model = xec_nlp.XECModel(n=library.n)
    bk = library.b_over_k

    def edge(k, w, R0, rng):
        prof = model.solve(k, w, b=bk * k).profile
        return syn.synthetic_edge(prof, R0=R0, noise=0.002, rng=rng)

    def view(k, w, rng):
        prof = model.solve(k, w, b=bk * k).profile
        return syn.render_field([(prof, 15.0, 40.0)], 0.2, (300, 400), rng=rng)[0]

    x, z = edge(3.0, 1.8, 25.0, 0)
    xec_nlp.fit_profile(x, z, library, model=model)
    xec_nlp.fit_profile(x, z, library, model=model, bond="fit")
    xec_nlp.fit_field(view(3.0, 1.8, 0), 0.2, library, model=model)
    frames = [view(2.0, w, i) for i, w in enumerate((1.7, 1.75))]
    counter = _Counter(monkeypatch)
    fits = []
    for k, w, R0, rng in ((0.8, 1.6, 20.0, 1), (12.0, 1.9, 30.0, 2)):
        x, z = edge(k, w, R0, rng)
        fits.append(xec_nlp.fit_profile(x, z, library, model=model))
        fits.append(xec_nlp.fit_profile(x, z, library, model=model, bond="fit"))
        fits.append(xec_nlp.fit_profile(x, z, library, model=model, warm_start=fits[-2]))
    first = xec_nlp.fit_field(frames[0], 0.2, library, model=model)
    second = xec_nlp.fit_field(frames[1], 0.2, library, model=model, warm_start=first)
    fits += [first.spheres[0].fit, second.spheres[0].fit]
    assert all(fit.success for fit in fits)
    assert counter.calls == {}, counter.calls


def test_the_counter_sees_a_build(monkeypatch):
    """The counter of the test above is not blind: a new model's first solve counts."""
    counter = _Counter(monkeypatch)
    xec_nlp.XECModel(n=24).solve(1.0, 1.8)
    assert counter.calls.get("nlpsol", 0) >= 1 and counter.calls.get("Function", 0) >= 1


def test_profile_derivatives_from_several_threads_agree(model):
    """The KKT blocks' buffer is shared by a model's callers: calls from four threads at
    once give what one thread alone gives."""
    import concurrent.futures
    sols = [model.solve(k, 1.8, b=3.0 * k) for k in (0.5, 2.0, 8.0, 30.0)]
    alone = [model.profile_derivatives(sol)["k"] for sol in sols]
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        for _ in range(5):
            together = list(pool.map(lambda sol: model.profile_derivatives(sol)["k"], sols))
            for a, b in zip(alone, together):
                assert np.array_equal(a, b)
