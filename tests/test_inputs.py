"""Every mistake a user can make gets a ValueError or TypeError naming the argument and its
range; where the solver loses precision it says so or refuses, never calls a wrong
answer a success."""
import math

import numpy as np
import pytest

import xec_nlp


@pytest.mark.parametrize("kwargs, words", [
    (dict(k=True), "k must be a real number, got True"),
    (dict(k="1.5"), "k must be a real number, got '1.5'"),
    (dict(b="inf"), "b must be a real number"),
    (dict(w=None), "w must be a real number"),
    (dict(k=1e308), "b = 3 k overflows"),
])
def test_parameters_must_be_numbers(kwargs, words):
    args = {"k": 1.0, "w": 1.9, **kwargs}
    with pytest.raises(ValueError, match=words):
        xec_nlp.solve_xec(**args)


def test_numpy_scalars_and_zero_d_arrays_are_numbers():
    p = xec_nlp.Params(k=np.float32(2.0), w=np.array(1.9), b=np.inf)
    assert p.k == 2.0 and p.w == pytest.approx(1.9) and p.incompressible


@pytest.mark.parametrize("n", [1_000_000, 10_001, 7, 7.5, True, "200"])
def test_mesh_size_has_a_range(n):
    with pytest.raises(ValueError, match=r"n = .* must be a whole number in 8 \.\. 10000"):
        xec_nlp.solve_xec(1.0, 1.9, n=n)


@pytest.mark.parametrize("options, words", [
    (dict(tol="x"), "IPOPT option tol = 'x': type mismatch"),
    (dict(no_such_option=1), "No such IPOPT option: no_such_option"),
    (dict(max_iter=-3), "IPOPT option max_iter = -3"),
])
def test_ipopt_options_are_checked_when_the_model_is_made(options, words):
    with pytest.raises(ValueError, match=words):
        xec_nlp.XECModel(n=20, **options)
    with pytest.raises(ValueError, match=words):
        xec_nlp.solve_xec(1.0, 1.9, n=24, **options)


def test_warm_start_must_be_a_solution():
    with pytest.raises(TypeError, match="warm_start must be a Solution"):
        xec_nlp.solve_xec(1.0, 1.9, warm_start="x")
    with pytest.raises(TypeError, match="warm_start"):
        xec_nlp.MeniscusModel(20).solve(1.0, 1.9, warm_start=3)
    with pytest.raises(TypeError, match="warm_start must be the FieldFit"):
        xec_nlp.fit_field(np.zeros((50, 50)), 0.2, warm_start="x")


@pytest.mark.parametrize("k", [1e30, 1e100, 1e300])
def test_tea_at_huge_rigidity_is_jkr_to_rounding(k):
    """a^2 = 2Rh - h^2 near h = 2 had lost every digit: U > 0 was reported as a success.
    JKR at zero load: a^3 = 6 pi w / k, U = k a^5/15 - pi w a^2 = -0.6 pi w a^2."""
    for w in (0.3, 1.95):
        sol = xec_nlp.solve_tea(k, w)
        a = (6 * math.pi * w / k) ** (1 / 3)
        assert sol.success and sol.energy < 0
        assert sol.a == pytest.approx(a, rel=1e-12)
        assert sol.energy == pytest.approx(-0.6 * math.pi * w * a * a, rel=1e-10)


def test_a_positive_energy_is_never_a_success():
    """The undeformed sphere on a point contact has U = 0: a 'minimum' above it has lost
    its digits (the three-variable NLP does at k = 1e30)."""
    sol = xec_nlp.TEAModel(method="ipopt").solve(1e30, 1.95, raise_on_failure=False)
    assert sol.energy > 0                       # the NLP's lost digits, as the issue measured
    assert not sol.success and sol.status == "Energy_Above_Undeformed_Sphere"
    assert "above the undeformed sphere" in sol.notes[-1]
    with pytest.raises(xec_nlp.SolverError, match="Energy_Above_Undeformed_Sphere"):
        xec_nlp.TEAModel(method="ipopt").solve(1e30, 1.95)


def test_continuation_over_huge_ranges_does_not_overflow():
    walk = xec_nlp.continuation([1.0, 1e100, 1e200], model="tea")
    assert walk.all_succeeded and all(s.energy < 0 for s in walk)
    with pytest.raises(ValueError, match=r"values\[1\] \(k\) must be a real number"):
        xec_nlp.continuation([1.0, "2"])


# --- measurement: edge points in any unit, density and strays; bad arguments ----------

@pytest.fixture(scope="module")
def small_library():
    from xec_nlp.measure.fit import library as lib_mod
    return lib_mod.build_library(np.geomspace(1, 30, 6), [1.7, 1.8, 1.9], n=60)


@pytest.fixture(scope="module")
def sphere_edge():
    from xec_nlp.testing import synthetic as syn
    sol = xec_nlp.solve_xec(3.0, 1.8, b=4.81 * 3.0, n=200)
    return sol, syn.synthetic_edge(sol.profile, R0=25.0, noise=0.003, rng=1)


def test_a_fit_does_not_depend_on_the_length_unit(small_library, sphere_edge):
    """In nanometre-scaled units the covariance had taken a pinv of an unscaled J^T J:
    k's sigma came out 1e-20."""
    _, (x, z) = sphere_edge
    model = xec_nlp.XECModel(n=60)
    factors = (1e-9, 1e6, 1e80)   # the cap circle had lost its digits from 1e20 on
    fits = [xec_nlp.fit_profile(x * f, z * f, small_library, model=model) for f in (1.0,) + factors]
    for fit, f in zip(fits[1:], factors):
        assert fit.k == pytest.approx(fits[0].k, rel=1e-4)       # 1e-3 of its sigma
        assert fit.k_std == pytest.approx(fits[0].k_std, rel=1e-3)
        assert fit.w_std == pytest.approx(fits[0].w_std, rel=1e-3)
        assert fit.R0 == pytest.approx(fits[0].R0 * f, rel=1e-5)
        assert fit.R0_std == pytest.approx(fits[0].R0_std * f, rel=1e-3)


@pytest.mark.parametrize("factor", [1e-150, 1e120])
def test_coordinates_beyond_the_float_range_are_refused(sphere_edge, factor):
    _, (x, z) = sphere_edge
    with pytest.raises(ValueError, match="length unit in which they lie within 1e-100"):
        xec_nlp.fit_profile(x * factor, z * factor)


def test_a_far_stray_point_is_dropped_not_read_as_the_scale(small_library, sphere_edge):
    _, (x, z) = sphere_edge
    model = xec_nlp.XECModel(n=60)
    plain = xec_nlp.fit_profile(x, z, small_library, model=model)
    strayed = xec_nlp.fit_profile(np.append(x, x.mean() + 1000.0), np.append(z, 3.0),
                                  small_library, model=model)
    assert strayed.k == pytest.approx(plain.k, rel=1e-6)
    assert any("far from the edge" in w for w in strayed.warnings)


def test_dense_and_huge_point_sets_are_thinned_to_what_the_fit_needs(small_library):
    """41,666 points of a good edge had read as 'points fill an area'; 1e6 took 15 minutes
    and 5 GB."""
    import time

    from xec_nlp.testing import synthetic as syn
    sol = xec_nlp.solve_xec(3.0, 1.8, b=4.81 * 3.0, n=200)
    model = xec_nlp.XECModel(n=60)
    x, z = syn.sample_edge(sol.profile, 25.0, sphere_points=20000, glass_points=833, rng=1)
    assert len(x) == 41666
    dense = xec_nlp.fit_profile(x, z, small_library, model=model)
    assert dense.k == pytest.approx(3.0, rel=0.05) and dense.w == pytest.approx(1.8, abs=0.01)
    x, z = syn.synthetic_edge(sol.profile, R0=25.0, noise=0.003, rng=3, points=1_000_000)
    t0 = time.perf_counter()
    huge = xec_nlp.fit_profile(x, z, small_library, model=model)
    assert time.perf_counter() - t0 < 60        # seconds, not minutes (not a benchmark)
    assert huge.n_points <= 4000
    assert abs(huge.k - 3.0) < 3 * huge.k_std + 0.03 and abs(huge.w - 1.8) < 3 * huge.w_std + 0.005


@pytest.mark.parametrize("kwargs, error, words", [
    (dict(gamma=-1.0), ValueError, "gamma = -1 must be > 0"),
    (dict(gamma=math.nan), ValueError, "gamma is NaN"),
    (dict(length_unit=-1e-6), ValueError, "length_unit = -1e-06 must be > 0"),
    (dict(length_unit=0), ValueError, "length_unit = 0 must be > 0"),
    (dict(library="x"), TypeError, "library must be a ProfileLibrary"),
])
def test_fit_arguments_are_checked(sphere_edge, kwargs, error, words):
    _, (x, z) = sphere_edge
    with pytest.raises(error, match=words):
        xec_nlp.fit_profile(x, z, **kwargs)


def test_population_arguments_are_checked(small_library, sphere_edge):
    _, (x, z) = sphere_edge
    fit = xec_nlp.fit_profile(x, z, small_library, model=xec_nlp.XECModel(n=60))
    with pytest.raises(TypeError, match=r"fits\[1\] must be a ProfileFit"):
        xec_nlp.fit_population([fit, None], 3000.0)
    with pytest.raises(ValueError, match="length_unit = 0 must be > 0"):
        xec_nlp.fit_population([fit], 3000.0, length_unit=0)


def test_a_sphere_hanging_under_the_glass_is_fitted_like_one_standing_on_it():
    """The contrast had been read off the top rows: a dark glass at the top made the view
    'inverted' and biased k by 7 sigmas."""
    pytest.importorskip("skimage")
    from xec_nlp.measure.fit import library as lib_mod
    from xec_nlp.testing import synthetic as syn
    from xec_nlp.measure.fit.view import fit_image
    lib = lib_mod.build_library(np.geomspace(1, 30, 6), [1.7, 1.8, 1.9], n=100)
    model = xec_nlp.XECModel(n=100)
    sol = xec_nlp.solve_xec(3.0, 1.85, b=lib.b_over_k * 3.0, n=400)
    img, _ = syn.render_side_view(sol.profile, 25, 0.2, rng=3, psf_px=1.5)
    for view, inverted in ((img, False), (np.flipud(img), False), (np.flipud(img.max() - img), True)):
        fit = fit_image(view, 0.2, lib, model=model)
        assert fit.edge_map.inverted == inverted
        assert abs(fit.k - 3.0) <= 2.5 * fit.k_std + 0.01 and abs(fit.w - 1.85) <= 2.5 * fit.w_std


# --- the commands: what TEA has no use for, figure names, a closed pipe ---------------

@pytest.mark.parametrize("argv, words", [
    (["--model", "tea", "--k", "3", "--b", "5"], "--b: the TEA model has no foot"),
    (["--model", "tea", "--k", "3", "--method", "meniscus"], "--method meniscus: the TEA model"),
    (["--k", "3", "--plot", "x.xyz"], "give a file ending in one of .png"),
    (["--k", "1e308"], "b = 3 k overflows"),
    (["--k", "3", "--n", "1000000"], "--n = 1000000 must be an integer in 8 .. 10000"),
])
def test_xec_solve_refuses_what_it_would_drop_or_fail_on(argv, words, capsys):
    from xec_nlp.cli import solve_main
    assert solve_main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1, err


def test_a_closed_pipe_ends_a_command_quietly():
    import subprocess
    import sys
    proc = subprocess.Popen([sys.executable, "-m", "xec_nlp.cli.solve", "--k", "3", "--n", "2500",
                             "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.read(100)                     # `xec-solve ... | head -c 100`
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert proc.returncode == 1
