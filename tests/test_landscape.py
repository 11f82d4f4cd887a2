"""Landscape queries: reduced Hessian, IFT sensitivities, bands."""
import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import xec_nlp
from xec_nlp.analyse import bands
from xec_nlp.analyse import landscape as L
from xec_nlp.solve.manifold import energy_on_manifold as _tea_energy_on_manifold


def test_tea_reduced_hessian_is_second_derivative_on_manifold():
    for k in (0.3, 1.0, 30.0):
        sol = xec_nlp.solve_tea(k, 1.95)
        rh = L.reduced_hessian(sol)
        assert rh.basis.shape == (3, 1)
        d = 1e-4
        U = lambda h: float(_tea_energy_on_manifold(np.array(h), k, 1.95, 1.0))
        d2 = (U(sol.h + d) - 2 * U(sol.h) + U(sol.h - d)) / d**2
        # the basis vector has unit norm in (h, R, a); rescale to dh = 1
        assert rh.matrix[0, 0] / rh.basis[0, 0] ** 2 == pytest.approx(d2, rel=1e-5)
        assert rh.eigenvalues[0] > 0


@pytest.fixture(scope="module")
def tight():
    return xec_nlp.XECModel(n=100, tol=1e-12)


@pytest.mark.parametrize("k", [0.3, 3.0, 30.0])
def test_xec_sensitivities_match_finite_differences(tight, k):
    base = dict(k=k, w=1.95, s=1.0, b=3 * k)
    sol = tight.solve(**base)
    sens = L.sensitivity(sol, tight)
    for name in ("k", "w", "s", "b"):
        eps = 1e-5 * base[name]
        up, down = dict(base), dict(base)
        up[name] += eps
        down[name] -= eps
        sp = tight.solve(**up, warm_start=sol)
        sm = tight.solve(**down, warm_start=sol)
        for out in L.OUTPUTS:
            fd = (getattr(sp, out) - getattr(sm, out)) / (2 * eps)
            assert sens[out][name] == pytest.approx(fd, rel=1e-4, abs=1e-7), (out, name, k)
    # envelope theorem: dU/dk is the partial derivative, the Hertz energy / k
    assert sens["energy"]["k"] == pytest.approx(sol.terms["hertz"] / k, rel=1e-9)
    assert sens["energy"]["b"] == pytest.approx(sol.terms["bulk"] / sol.params.b, rel=1e-9)


def test_sensitivity_refuses_a_degenerate_active_set(tight):
    sol = tight.solve(3.0, 1.95)
    nlp = tight.nlp
    rows = np.arange(nlp.g_blocks["exclusion"].start, nlp.g_blocks["exclusion"].stop)
    active = rows[np.abs(sol.lam_g[rows]) > 1e-3]
    lam = sol.lam_g.copy()
    lam[active[0]] = 0.0  # an active constraint with no force: weakly active
    broken = dataclasses.replace(sol, lam_g=lam)
    with pytest.raises(L.DegenerateActiveSetError, match="weakly active"):
        L.sensitivity(broken, tight)


@pytest.mark.parametrize("model", ["tea", "xec"])
def test_quadratic_band_matches_exact_band(model):
    band = bands.energy_band(1.0, 1.95, eps=1e-3, model=model, n=100)
    quad = L.reduced_hessian(band.minimum).quadratic_band(1e-3)
    for name, (lo, hi) in (("h", band.h_range), ("R", band.R_range)):
        assert (hi - lo) / (2 * quad[name]) == pytest.approx(1.0, rel=0.1)
        assert lo < getattr(band.minimum, name) < hi
    if model == "xec":
        assert band.solves >= 40
        threshold = band.minimum.energy * (1 - 1e-3)
        assert np.all(band.samples["h"][:, 1] >= band.minimum.energy - 1e-9)
        assert band.samples["h"][:, 1].max() >= threshold


def test_band_script_runs(tmp_path):
    out = tmp_path / "land"
    cmd = [sys.executable, "-m", "scripts.figures.landscape", "--out", str(out), "--nk", "2", "--kmin", "1",
           "--kmax", "10", "--eps", "0.01", "--n", "50"]
    subprocess.run(cmd, check=True, capture_output=True, env={**__import__("os").environ, "MPLBACKEND": "Agg"},
                   cwd=__import__("pathlib").Path(__file__).parents[1])
    for name in ("bands.csv", "tea_landscape.png", "band_plane.png", "h_bands.png", "R_bands.png"):
        assert (out / name).stat().st_size > 0
    assert len((out / "bands.csv").read_text().splitlines()) == 1 + 2 * 2


def test_fixing_an_unknown_variable_is_refused():
    model = xec_nlp.XECModel(n=32)
    with pytest.raises(ValueError, match="not a scalar variable"):
        model.solve(1.0, 1.95, fix={"rho": 1.0})
    with pytest.raises(ValueError, match="must be finite and > 0"):
        model.solve(1.0, 1.95, fix={"h": float("nan")})
    held = model.solve(1.0, 1.95, fix={"h": 0.9})
    assert held.h == 0.9 and held.success
