import math

import pytest

import xec_nlp
from xec_nlp import Params, b_over_k_from_poisson


@pytest.mark.parametrize("kwargs, words", [
    (dict(k=0.0, w=1.0), "k = 0.0 must be > 0"),
    (dict(k=-1.0, w=1.0), "rigidity k"),
    (dict(k=math.nan, w=1.0), "k is NaN"),
    (dict(k=math.inf, w=1.0), "must be finite"),
    (dict(k=1.0, w=0.0), "adhesion w"),
    (dict(k=1.0, w=2.0), "spreads without bound"),
    (dict(k=1.0, w=2.5, s=1.0), "< 2 s"),
    (dict(k=1.0, w=1.0, s=0.0), "surface tension s"),
    (dict(k=1.0, w=1.0, b=-1.0), "b = -1.0 must be >= 0"),
    (dict(k=1.0, w=1.0, b=math.nan), "b is NaN"),
    (dict(k="soft", w=1.0), "k must be a real number"),
])
def test_invalid_parameters_name_the_parameter(kwargs, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        Params(**kwargs)


def test_defaults_follow_the_paper():
    p = Params(k=2.0, w=1.95)
    assert p.s == 1.0 and p.b == 6.0 and not p.incompressible
    assert Params(k=2.0, w=1.95, b=math.inf).incompressible
    assert math.degrees(p.young_angle) == pytest.approx(18.1949, abs=1e-3)


def test_poisson_ratio_formula():
    assert b_over_k_from_poisson(0.48) == pytest.approx(0.7696 / 0.16)
    with pytest.raises(ValueError, match="nu"):
        b_over_k_from_poisson(0.5)


def test_physical_units_round_trip():
    # K = 1 kPa, R0 = 20 um, gamma = 20 mN/m -> k = K R0 / gamma = 1
    p = Params.from_physical(K=1e3, R0=20e-6, gamma=0.02, W=0.039, nu=0.48)
    assert p.k == pytest.approx(1.0)
    assert p.w == pytest.approx(1.95)
    assert p.b / p.k == pytest.approx(b_over_k_from_poisson(0.48))
    E = 3 * (1 - 0.48**2) * 1e3 / 4
    q = Params.from_physical(E=E, nu=0.48, R0=20e-6, gamma=0.02, W=0.039)
    assert q.k == pytest.approx(1.0)
    assert Params.from_physical(K=1e3, R0=20e-6, gamma=0.02, W=0.039).b == pytest.approx(3.0)
    with pytest.raises(ValueError, match="exactly one of K"):
        Params.from_physical(R0=1e-5, gamma=0.02, W=0.03)


def test_solution_in_physical_units():
    sol = xec_nlp.solve_tea(1.0, 1.95)
    phys = sol.to_physical(R0=20e-6, gamma=0.02)
    assert phys["h"] == pytest.approx(sol.h * 20e-6)
    assert phys["energy"] == pytest.approx(sol.energy * 0.02 * (20e-6) ** 2)
    assert phys["profile"].shape == sol.profile.shape


def test_mesh_size_is_validated():
    with pytest.raises(ValueError, match=r"n = 4 must be a whole number in 8 \.\. 10000"):
        xec_nlp.XECModel(n=4)
    with pytest.raises(ValueError, match="whole number"):
        xec_nlp.XECModel(n=100.5)


def test_non_integer_mesh_is_refused():
    import xec_nlp
    with pytest.raises(ValueError, match="n = 10.5 must be a whole number"):
        xec_nlp.solve_xec(1.0, 1.9, n=10.5)


def test_continuation_reuses_the_model_solve_xec_built():
    import xec_nlp
    from xec_nlp.solve.api import cached_auto_model
    xec_nlp.solve_xec(1.0, 1.9, n=48)
    model = cached_auto_model(48).profile          # k < 30: the full profile
    built = model.__dict__.get("_warm")
    xec_nlp.continuation([0.5, 1.0], w=1.9, n=48)
    assert built is not None and model.__dict__.get("_warm") is built


def test_cached_models_are_not_shared_between_threads():
    """Two threads get two models (CasADi solvers must not run concurrently);
    sweeps run on both at once agree; a thread reuses its own model."""
    import threading
    from xec_nlp.solve.api import cached_xec_model
    models, sweeps = {}, {}

    def work(name):
        models[name] = cached_xec_model(40)
        sweeps[name] = xec_nlp.continuation([0.5, 1.0, 2.0], w=1.8, n=40)
        assert cached_xec_model(40) is models[name]

    threads = [threading.Thread(target=work, args=(name,)) for name in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert set(models) == {"a", "b"} and models["a"] is not models["b"]
    assert all(x.energy == pytest.approx(y.energy, rel=1e-9) for x, y in zip(sweeps["a"], sweeps["b"]))


@pytest.mark.parametrize("options, words", [
    (dict(max_iter=[1]), "IPOPT option max_iter = [1] must be a number or a string"),
    (dict(max_iter={"a": 1}), "IPOPT option max_iter = {'a': 1} must be a number or a string"),
    (dict(tol=None), "IPOPT option tol = None must be a number or a string"),
    (dict(max_iter=True), "IPOPT option max_iter = True must be a number or a string"),
    (dict(tol=math.nan), "IPOPT option tol = nan must be a number, not NaN"),
    (dict(max_iter=10**20), "IPOPT option max_iter = 100000000000000000000 must lie within"),
    (dict(tol=-1.0), "IPOPT option tol = -1.0: must lie in 0 < tol <= +inf"),
    (dict(max_iter=-3), "IPOPT option max_iter = -3: must lie in 0 <= max_iter <= +inf"),
    (dict(mu_strategy="bogus"), "IPOPT option mu_strategy = 'bogus': must be one of "
                                "'monotone', 'adaptive'"),
    (dict(mu_strategy=3), "IPOPT option mu_strategy = 3: type mismatch, it must be a string"),
    (dict(tol="x"), "IPOPT option tol = 'x': type mismatch, it must be a number"),
    (dict(step_options={"mu_init": [1]}), "step option mu_init = [1] must be a number"),
    (dict(terms=[]), "terms = [] must be hashable"),
])
def test_bad_ipopt_options_are_one_line_value_errors_naming_them(options, words):
    """``max_iter=[1]`` had gone into the cached model's key and raised ``TypeError:
    unhashable type: 'list'``, naming nothing; every bad value is now a one-line ValueError
    that names the option and says what it must be."""
    for method in ("auto", "profile", "meniscus"):
        with pytest.raises(ValueError) as caught:
            xec_nlp.solve_xec(1.5, 1.9, n=24, method=method, **options)
        message = str(caught.value)
        assert words in message and "\n" not in message, message
    if "step_options" not in options and "terms" not in options:
        with pytest.raises(ValueError, match=re_escape(words)):
            xec_nlp.TEAModel(**options)


def test_good_ipopt_options_still_reach_the_model():
    """Numbers, strings, NumPy scalars and a step_options dict pass the checks and are the
    cached model's own options (one model per set of options)."""
    import numpy as np
    from xec_nlp.solve.api import cached_xec_model
    sol = xec_nlp.solve_xec(1.5, 1.9, n=24, method="profile", tol=np.float64(1e-9),
                            max_iter=np.int64(500), mu_strategy="monotone",
                            step_options={"mu_init": 1e-11})
    assert sol.success
    model = cached_xec_model(24, tol=np.float64(1e-9), max_iter=np.int64(500),
                             mu_strategy="monotone", step_options={"mu_init": 1e-11})
    assert model.options == {"tol": 1e-9, "max_iter": 500, "mu_strategy": "monotone"}
    assert model.step_options["mu_init"] == 1e-11
    assert cached_xec_model(24, tol=1e-9, max_iter=500, mu_strategy="monotone",
                            step_options={"mu_init": 1e-11}) is model


def test_solve_tea_checks_its_inputs_by_name():
    """The fast path of solve_tea still refuses bad input with the parameter's name and range."""
    for args, words in (((0.0, 1.0), "rigidity k = 0.0 must be > 0 (valid range 0 < k < inf)"),
                        ((1.0, -1.0), "adhesion w = -1.0 must be > 0"),
                        ((1.0, 1.0, 0.0), "surface tension s = 0.0 must be > 0"),
                        ((True, 1.0), "k must be a real number"),
                        ((1.0, "1"), "w must be a real number"),
                        ((math.nan, 1.0), "k is NaN")):
        with pytest.raises(ValueError, match=re_escape(words)):
            xec_nlp.solve_tea(*args)
    for n_profile in (1, 10.5, True, "200", 10**6):
        with pytest.raises(ValueError, match="n_profile = .* must be a whole number in 2 .. 10000"):
            xec_nlp.solve_tea(1.0, 1.9, n_profile=n_profile)
    with pytest.raises(ValueError, match=r"elastic = \[\] must be 'hertz', 'sneddon'"):
        xec_nlp.solve_tea(1.0, 1.9, elastic=[])
    assert xec_nlp.solve_tea(1.0, 1.9, n_profile=50.0).profile.shape == (51, 2)


def re_escape(text):
    import re
    return re.escape(text)
