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
