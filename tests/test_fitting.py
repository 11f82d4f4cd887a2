"""Profile library and fitting of synthetic side-view data."""
import csv

import numpy as np
import pytest

import xec_nlp
from xec_nlp.measure.fit import attempt as attempt
from xec_nlp.measure.fit import profile as fitting_fit
from xec_nlp.measure.fit import library as fitting_lib
from xec_nlp.testing import synthetic as syn
@pytest.fixture(scope="module")
def library():
    return fitting_lib.build_library(np.geomspace(0.1, 100, 30), np.linspace(1.5, 1.95, 8), n=200)


@pytest.fixture(scope="module")
def model():
    return xec_nlp.XECModel(n=200)


CASES = [(0.37, 1.62, 1), (2.3, 1.81, 2), (13.0, 1.58, 3), (28.0, 1.7, 4)]


def synthetic(model, library, k, w, rng):
    sol = model.solve(k, w, b=library.b_over_k * k)
    R0 = rng.uniform(10, 60)
    x, z = syn.synthetic_edge(sol.profile, R0=R0, tilt_deg=rng.uniform(-2, 2),
                                  shift=rng.uniform(-50, 50, 2), noise=0.005, rng=rng)
    return x, z, R0


@pytest.mark.parametrize("k, w, seed", CASES)
def test_recovers_k_w_R0_from_synthetic_side_view(library, model, k, w, seed):
    x, z, R0 = synthetic(model, library, k, w, np.random.default_rng(seed))
    fit = fitting_fit.fit_profile(x, z, library, model=model, gamma=0.02)
    assert fit.success
    assert abs(fit.k - k) / k < 0.10, (fit.k, k)
    assert abs(fit.w - w) < 0.02, (fit.w, w)
    assert abs(fit.R0 - R0) / R0 < 0.01
    # the continuous refinement beats the nearest library node
    node_err = abs(np.log(fit.library_k / k)) + abs(fit.library_w - w)
    fit_err = abs(np.log(fit.k / k)) + abs(fit.w - w)
    assert fit_err < node_err
    assert fit.k_std > 0 and fit.w_std > 0
    assert fit.physical["K_Pa"] == pytest.approx(fit.k * 0.02 / (fit.R0 * 1e-6))


@pytest.mark.parametrize("k, w", [(45.0, 1.9), (48.0, 1.78)])
def test_large_k_over_noise_draws(library, model, k, w):
    """At k ~ 50 only a thin foot carries w, and single draws miss it by up to
    about 0.03 with 0.5 % noise: more than the issue's 0.02, so the reported
    w_std must say so (the issue's rule: error <= 2.5 sigma, sigma <= 2.5 x
    the tolerance).  k and R0 stay within 10 % and 1 %."""
    for seed in range(6):
        x, z, R0 = synthetic(model, library, k, w, np.random.default_rng(seed))
        fit = fitting_fit.fit_profile(x, z, library, model=model)
        assert abs(fit.w - w) < 0.02 or (abs(fit.w - w) <= 2.5 * fit.w_std and fit.w_std <= 0.05), \
            (seed, fit.w, fit.w_std)
        assert abs(fit.k - k) / k < 0.10, (fit.k, k, seed)
        assert abs(fit.R0 - R0) / R0 < 0.01


def test_library_round_trips(library, tmp_path):
    path = tmp_path / "lib.npz"
    library.save(path)
    back = fitting_lib.ProfileLibrary.load(path)
    assert np.array_equal(back.profiles, library.profiles) and np.array_equal(back.ks, library.ks)
    assert back.version == xec_nlp.__version__ and back.b_over_k == library.b_over_k
    assert back.success.all()


def test_similarity_is_zero_on_itself_and_vectorised(library):
    curves = library.curves()
    S = fitting_lib.similarity(curves, curves[2, 5])
    assert S.shape == curves.shape[:2]
    assert S[2, 5] == 0.0 and np.all(S >= 0)


def test_dask_executor_builds_the_same_library(library):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2,
                            dashboard_address=None) as client:
        lib = fitting_lib.build_library(library.ks[:6], library.ws[:2], n=200, executor=client.get_executor())
    assert np.allclose(lib.profiles, library.profiles[:2, :6], atol=1e-7)


def test_bad_profiles_get_clear_errors(library):
    with pytest.raises(ValueError, match="too few points"):
        fitting_fit.fit_profile(np.arange(10.0), np.zeros(10), library)
    with pytest.raises(ValueError, match="NaN"):
        fitting_fit.fit_profile(np.r_[np.arange(50.0), np.nan], np.zeros(51), library)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="do not trace an edge"):
        fitting_fit.fit_profile(rng.normal(size=100), rng.normal(size=100), library)
    sol = xec_nlp.solve_xec(2.0, 1.8, n=64)
    x, z = syn.synthetic_edge(sol.profile, noise=0.001, rng=1)
    with pytest.raises(ValueError, match="z points down"):
        fitting_fit.fit_profile(x, -z, library, z_down=False)


def test_far_outside_the_library_says_so(library, model):
    sol = model.solve(0.02, 1.3, b=library.b_over_k * 0.02)
    x, z = syn.synthetic_edge(sol.profile, noise=0.002, rng=3)
    fit = fitting_fit.fit_profile(x, z, library, model=model)
    assert "outside the library's edge" in fit.message and "library start" in fit.message
    assert "library_edge" in fit.flags
    assert abs(fit.k / 0.02 - 1) < 0.10 and abs(fit.w - 1.3) < 0.02   # not bounded by the library


def test_xec_fit_command(library, model, tmp_path, capsys):
    from xec_nlp.cli import fit_main
    lib_path = tmp_path / "lib.npz"
    library.save(lib_path)
    paths = []
    for i, (k, w) in enumerate([(3.0, 1.8), (6.0, 1.85)]):
        sol = model.solve(k, w, b=library.b_over_k * k)
        x, z = syn.synthetic_edge(sol.profile, R0=25.0, noise=0.003, rng=5 + i)
        path = tmp_path / f"drop{i}.csv"
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["x", "z"])
            writer.writerows(zip(x, z))
        paths.append(str(path))
    out = tmp_path / "out"
    assert fit_main(paths + ["--library", str(lib_path), "--out", str(out), "--population",
                             "--K", "2000"]) == 0
    text = capsys.readouterr().out
    assert "drop0.csv" in text and "| file | frame | sphere | k | w |" in text and "gamma =" in text
    assert (out / "drop0_fit.png").stat().st_size > 0 and (out / "population.png").exists()
    with open(out / "fits.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and abs(float(rows[0]["k"]) / 3.0 - 1) < 0.1
    for row in rows:          # every number a plain number (NumPy 2 reprs were "np.float64(...)")
        for name, text in row.items():
            if name not in ("file", "success", "message", "warnings") and text:
                float(text)
    # --resume skips what is done; a missing file is a usage error before any work
    assert fit_main(paths + ["--library", str(lib_path), "--out", str(out), "--resume"]) == 0
    with pytest.raises(SystemExit) as exc:
        fit_main([str(tmp_path / "missing.csv"), "--library", str(lib_path)])
    assert exc.value.code == 2


def test_a_fit_that_cannot_leave_its_start_is_no_measurement(library, model, monkeypatch):
    """When no Levenberg-Marquardt step lowers the misfit (as on a steel ball's photo),
    k and w are the start's: success False, no error bars, left out of a population."""
    sol = model.solve(3.0, 1.8, b=library.b_over_k * 3.0)
    x, z = syn.synthetic_edge(sol.profile, R0=25.0, noise=0.003, rng=7)
    good = fitting_fit.fit_profile(x, z, library, model=model)

    def stuck(obj, theta, max_iter, free=None):
        r, sol, *_ = obj(theta)
        return theta, r, sol, None, 1

    monkeypatch.setattr(attempt, "levenberg_marquardt", stuck)
    fit = fitting_fit.fit_profile(x, z, library, model=model)
    assert "unmoved" in fit.flags and not fit.success
    assert np.isnan(fit.k_std) and np.isnan(fit.w_std)
    assert (fit.k, fit.w) == (fit.library_k, fit.library_w)
    assert any("not a measurement" in w for w in fit.warnings) and "not fitted" in fit.k_text()
    pop = xec_nlp.fit_population([good, fit], 2000.0)
    alone = xec_nlp.fit_population([good], 2000.0)
    assert pop.gamma == pytest.approx(alone.gamma, rel=1e-12) and pop.w == pytest.approx(alone.w)


def test_a_misfit_crawling_near_its_start_is_unmoved_and_a_good_fit_there_is_a_fit(
        library, model, monkeypatch):
    """On a steel ball's photo the steps crawled 0.001 in log k and 1e-4 in w from the
    library's corner: that is no measurement either.  A fit that explains its edge and
    ends near its start (a start at the answer) is a fit."""
    sol = model.solve(3.0, 1.8, b=library.b_over_k * 3.0)
    x, z = syn.synthetic_edge(sol.profile, R0=25.0, noise=0.003, rng=7)
    good = fitting_fit.fit_profile(x, z, library, model=model)
    again = fitting_fit.fit_profile(x, z, library, model=model, warm_start=good)
    assert again.success and "unmoved" not in again.flags and np.isfinite(again.k_std)
    assert abs(np.log(again.k / good.k)) < 0.01 and abs(again.w - good.w) < 1e-3

    def crawl(obj, theta, max_iter, free=None):
        moved = theta.copy()
        moved[:2] += [1e-3, 1e-4]             # log k and w crawl, the rest stays
        r, sol, *_ = obj(moved)
        return moved, r, sol, None, 20

    monkeypatch.setattr(attempt, "levenberg_marquardt", crawl)
    fit = fitting_fit.fit_profile(x, z, library, model=model)
    assert "misfit" in fit.flags and "unmoved" in fit.flags and not fit.success


def test_geometric_jacobian_matches_central_differences(model):
    """The four geometric columns of the fit's Jacobian (log R0, axis, z0, tilt) are
    analytic (distance gradient times the point's motion); checked against central
    differences of the residuals on a tilted, shifted, noisy edge.  Points whose nearest
    segment switches within the step (the fold at the axis, the contact corner) are
    non-smooth and may differ: at most 2 % of them."""
    from xec_nlp.measure.fit import objective as objective
    sol = model.solve(3.0, 1.8, b=9.0)
    x, z = syn.synthetic_edge(sol.profile, R0=25.0, noise=0.05, rng=3)
    pts = np.column_stack([x + 0.7, z + 0.1])
    sq_w = np.random.default_rng(1).uniform(0.5, 1.5, len(pts))
    theta = np.array([np.log(3.0), 1.8, np.log(25.3), 0.6, 0.05, 0.01])
    G = objective.geometric_jacobian(pts, sq_w, theta, sol.profile)
    for j in range(2, 6):
        h = 1e-5 * (25.0 if j in (3, 4) else 1.0)
        up, down = theta.copy(), theta.copy()
        up[j] += h
        down[j] -= h
        fd = (objective.residuals(pts, sq_w, up, sol.profile)[0]
              - objective.residuals(pts, sq_w, down, sol.profile)[0]) / (2 * h)
        close = np.abs(fd - G[:, j - 2]) <= 1e-5 * np.max(np.abs(fd))
        assert close.mean() > 0.98, (objective.PARAMS[j], close.mean())
        assert np.max(np.abs(G[:, j - 2])) <= 1.01 * np.max(np.abs(fd))


def test_points_whose_nearest_point_is_the_contact_are_inside(model):
    """Under a drop of contact angle > 90 degrees, inside the glass, the model curve's
    nearest point is the contact, where the glass meets the profile: a vertex two
    segments share.  Those points are inside the object (negative distance) whichever
    segment the tie picks; by one segment's direction the sign had flipped between two
    solves 1e-8 apart (a Jacobian column of 1e5 on pyDSA's photo for one near 0)."""
    from xec_nlp.measure.fit import objective as objective
    curve = objective.extended(model.solve(1e-3, 0.35, b=3e-3).profile)
    rho0 = curve[1, 0]
    assert curve[2, 0] > rho0                     # the profile leaves the glass outwards
    x, z = np.meshgrid(np.linspace(rho0 - 0.3, rho0 - 0.01, 30), np.linspace(-0.3, -0.01, 30))
    pts = np.column_stack([x.ravel(), z.ravel()])
    d, s = objective.project(pts, curve)
    at_contact = np.isclose(s, np.linalg.norm(curve[1] - curve[0]))
    assert at_contact.mean() > 0.5 and np.all(d[at_contact] < 0), (at_contact.mean(), d.max())
    d_up, _ = objective.project(pts + 1e-9, curve)
    assert np.all(np.sign(d_up) == np.sign(d))


def test_a_densely_sampled_edge_has_its_own_noise_and_no_misfit(library, model):
    """An edge traced every 0.03 um with 0.05 um of noise (an edge detector's sub-pixel
    output): the noise is the points' own scatter, not that of the substrate grid's cell
    means (which average a few points: 0.58x the noise), so the misfit of the right
    model is about 1, not a flag."""
    sol = model.solve(2.0, 1.8, b=library.b_over_k * 2.0)
    R0, sigma = 25.0, 0.05
    prof = sol.profile * R0
    arc = np.r_[0, np.cumsum(np.linalg.norm(np.diff(prof, axis=0), axis=1))]
    s = np.arange(0, arc[-1], 0.03)
    rho, z = np.interp(s, arc, prof[:, 0]), np.interp(s, arc, prof[:, 1])
    glass = np.arange(prof[0, 0], prof[0, 0] + 30.0, 1.0)
    x = np.concatenate([-rho, rho, -glass, glass])
    z = np.concatenate([z, z, 0 * glass, 0 * glass])
    rng = np.random.default_rng(5)
    fit = fitting_fit.fit_profile(x + rng.normal(0, sigma, x.size), z + rng.normal(0, sigma, x.size),
                                  library, model=model)
    assert 0.8 * sigma < fit.noise < 1.25 * sigma, fit.noise
    assert fit.misfit < 1.3 and "misfit" not in fit.flags, (fit.misfit, fit.flags)
