"""XEC model: reference values, an independent continuum method, mesh convergence,
the TEA limit, warm starts and failure reporting."""
import math

import numpy as np
import pytest

import xec_nlp
from xec_nlp.analyse.reference import solve_reference
from xec_nlp.model.solution import ROW_FIELDS

# continuum values agreed by two independent methods (issue #2)
PUBLISHED = {
    1.0: dict(energy=-9.6677689, h=0.798332, R=1.89684, contact_radius=2.11304),
    10.0: dict(energy=-6.437908, h=1.297586, R=1.15688, contact_radius=1.53550),
}


@pytest.fixture(scope="module")
def model400():
    return xec_nlp.XECModel(n=400)


@pytest.fixture(scope="module")
def references():
    return {k: solve_reference(k, 1.95) for k in (1.0, 10.0)}


@pytest.mark.parametrize("k", [1.0, 10.0])
def test_reference_method_reproduces_published_values(references, k):
    ref, pub = references[k], PUBLISHED[k]
    assert ref.energy == pytest.approx(pub["energy"], abs=1e-6)
    for name in ("h", "R", "contact_radius"):
        assert getattr(ref, name) == pytest.approx(pub[name], abs=1e-5)
    assert sum(ref.terms.values()) == pytest.approx(ref.energy, abs=1e-12)


@pytest.mark.parametrize("k", [1.0, 10.0])
def test_nlp_at_n400_matches_continuum(model400, references, k):
    sol = model400.solve(k, 1.95)
    assert sol.success and sol.n == 400
    for target in (PUBLISHED[k], vars(references[k])):
        assert abs(sol.energy - target["energy"]) <= 3e-6 * abs(target["energy"])
        for name in ("h", "R", "contact_radius"):
            assert abs(getattr(sol, name) - target[name]) <= 1e-4
    ref = references[k]
    assert sol.foot_volume == pytest.approx(ref.foot_volume, abs=1e-4)
    assert sol.laplace_pressure == pytest.approx(ref.curvature, abs=1e-3)
    # the foot meets the substrate at Young's angle, cos = w/s - 1
    assert math.degrees(sol.contact_angle_micro) == pytest.approx(18.1949, abs=0.05)


def test_observed_convergence_order(references):
    ns = np.array([50, 100, 200, 400])
    for k, ref in references.items():
        errors = np.array([abs(xec_nlp.solve_xec(k, 1.95, n=int(n)).energy - ref.energy) for n in ns])
        order = -np.polyfit(np.log(ns), np.log(errors), 1)[0]
        assert order >= 1.8, (k, errors)
        assert errors[-1] < errors[0] / 10


def test_tea_limit_is_approached_monotonically():
    k, w = 3.0, 1.95
    tea = xec_nlp.solve_tea(k, w)
    energies, feet = [], []
    for b_over_k in (1.0, 10.0, 1e2, 1e3, 1e4, 1e5):
        sol = xec_nlp.solve_xec(k, w, b=b_over_k * k, n=100)
        energies.append(sol.energy)
        feet.append(sol.foot_volume)
    assert all(e1 < e2 for e1, e2 in zip(energies, energies[1:]))
    assert all(f1 > f2 for f1, f2 in zip(feet, feet[1:]))
    assert energies[-1] <= tea.energy + 1e-9
    # the gap closes slowly (a small foot filling the wedge at the cap's edge
    # always pays), about a factor 2 per decade of b
    gaps = [tea.energy - e for e in energies]
    assert all(g2 < 0.6 * g1 for g1, g2 in zip(gaps, gaps[1:]))
    assert gaps[-1] < 0.05 * gaps[0]
    incompressible = xec_nlp.solve_xec(k, w, b=math.inf, n=100)
    assert incompressible.energy == pytest.approx(tea.energy, abs=1e-12)
    assert incompressible.foot_volume == 0.0 and incompressible.model == "xec"


def test_warm_start_gives_the_cold_answer_in_fewer_iterations():
    model = xec_nlp.XECModel(n=200)
    s1 = model.solve(1.0, 1.95)
    cold = model.solve(1.2, 1.95)
    warm = model.solve(1.2, 1.95, warm_start=s1)
    assert warm.energy == pytest.approx(cold.energy, abs=1e-9)
    assert warm.h == pytest.approx(cold.h, abs=1e-6)
    assert warm.iterations < cold.iterations
    other_mesh = model.solve(1.2, 1.95, warm_start=xec_nlp.solve_xec(1.0, 1.95, n=64))
    assert other_mesh.energy == pytest.approx(cold.energy, abs=1e-9)


def test_solution_fields_and_profile():
    sol = xec_nlp.solve_xec(1.0, 1.95, n=100)
    assert sol.profile.shape == (101, 2)
    assert sol.profile[0, 1] == 0.0 and sol.profile[-1, 0] == 0.0
    assert sol.profile[-1, 1] == pytest.approx(sol.h)
    assert np.all(np.diff(sol.profile[:, 1]) >= -1e-12)
    assert set(sol.terms) == {"hertz", "bulk", "surface", "adhesion"}
    assert sum(sol.terms.values()) == pytest.approx(sol.energy, abs=1e-10)
    assert sol.a == pytest.approx(math.sqrt(2 * sol.R * sol.h - sol.h**2), rel=1e-8)
    assert sol.contact_radius > sol.a
    cap_volume = math.pi * sol.h**2 * (3 * sol.R - sol.h) / 3
    assert cap_volume + sol.foot_volume == pytest.approx(4 * math.pi / 3, abs=1e-9)
    assert (sol.fun, sol.nit, sol.message) == (sol.energy, sol.iterations, sol.status)
    row = sol.as_row()
    assert list(row) == list(ROW_FIELDS)


def test_solver_failure_is_reported():
    model = xec_nlp.XECModel(n=64, max_iter=2)
    with pytest.raises(xec_nlp.SolverError) as info:
        model.solve(1.0, 1.95)
    err = info.value
    assert err.status == "Maximum_Iterations_Exceeded"
    assert err.solution.success is False and err.solution.x.size > 3
    assert "Maximum_Iterations_Exceeded" in str(err)
    sol = model.solve(1.0, 1.95, raise_on_failure=False)
    assert not sol.success and sol.status == "Maximum_Iterations_Exceeded"


def test_guide_quickstart_runs():
    import pathlib
    import re
    guide = (pathlib.Path(__file__).parents[1] / "docs" / "guide" / "python.md").read_text()
    block = re.search(r"<!-- quickstart -->\s*```python\n(.*?)```", guide, re.S).group(1)
    assert len(block.strip().splitlines()) <= 10
    namespace = {}
    exec(compile(block, "guide quickstart", "exec"), namespace)
    assert namespace["sol"].success and namespace["warm"].success


def test_ipopt_failure_is_reported_with_its_own_status():
    """A linear solver IPOPT cannot load: its status (not a NaN stand-in) and no
    garbage iteration count."""
    model = xec_nlp.XECModel(n=20, linear_solver="ma27")
    sol = model.solve(2.0, 1.95, raise_on_failure=False)
    if sol.success:
        pytest.skip("this IPOPT build has HSL ma27")
    assert sol.status == "Invalid_Option" and 0 <= sol.iterations <= 1000
    with pytest.raises(xec_nlp.SolverError, match="Invalid_Option"):
        model.solve(2.0, 1.95)


def test_solutions_of_one_model_do_not_share_arrays():
    """The solver runs through a buffer of NumPy arrays reused by every run: a
    Solution keeps its own copies, and a run reports its own iterations."""
    model = xec_nlp.XECModel(n=30)
    first = model.solve(1.0, 1.95)
    kept = first.x.copy(), first.lam_g.copy(), first.lam_x.copy()
    step = model.solve(1.5, 1.95, warm_start=first)
    step_kept = step.x.copy()
    second = model.solve(20.0, 1.95)                      # the same solvers again
    model.solve(25.0, 1.95, warm_start=second)
    assert not np.allclose(second.x, kept[0])
    for now, before in zip((first.x, first.lam_g, first.lam_x, step.x), kept + (step_kept,)):
        assert np.array_equal(now, before)
    again = model.solve(1.0, 1.95)
    assert again.iterations == first.iterations and again.energy == first.energy


def test_one_model_shared_by_threads_solves_in_turn():
    """Two threads solving on one model take turns (before, they crashed the process:
    a model's CasADi solvers are not reentrant); answers as from one thread."""
    import concurrent.futures
    model = xec_nlp.XECModel(n=40)
    ks = list(np.geomspace(0.3, 30, 6)) * 2
    alone = {k: model.solve(k, 1.9).energy for k in ks}
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        shared = list(pool.map(lambda k: model.solve(k, 1.9).energy, ks))
        tea = list(pool.map(lambda k: model.tea.solve(k, 1.9).energy, ks))
    assert shared == pytest.approx([alone[k] for k in ks], abs=1e-12)
    assert tea == pytest.approx([model.tea.solve(k, 1.9).energy for k in ks], abs=1e-14)


def test_a_collapsed_gel_is_flagged_by_the_profile_model_too():
    """b = 0 (no bulk stiffness): the network expels 98 % of its volume; the full-profile
    model says so, as the meniscus model does, instead of reporting it as a prediction."""
    collapsed = xec_nlp.solve_xec(1.0, 1.9, b=0.0, n=50)
    assert collapsed.success and collapsed.foot_volume > 0.9 * 4 * math.pi / 3
    assert any("collapsed gel" in note for note in collapsed.notes)
    paper = xec_nlp.solve_xec(0.1, 1.95, n=50)           # the paper's softest point: 39 %
    assert not any("collapsed" in note for note in paper.notes)


def test_parameters_outside_the_checked_range_get_a_note():
    """The stability grid's box (k 1e-3..1e5, w/s 0.2..1.999, b/k 0.1..1e5) is where
    every solve was checked; outside it a solution says so, inside it does not."""
    from xec_nlp.solve.outcome import CHECKED
    assert CHECKED["k"] == (1e-3, 1e5)
    for args, name in (((1e-5, 1.9), "k = 1e-05"), ((1.0, 0.1), "w/s = 0.1"),
                       ((1.0, 1.9, 1.0, 0.01), "b/k = 0.01")):
        sol = xec_nlp.solve_xec(*args, n=40)
        assert sol.success and any(note.startswith(name) and "stability grid" in note
                                   for note in sol.notes), sol.notes
    inside = xec_nlp.solve_xec(1e-3, 0.2, 1.0, 1e-4, n=40)
    assert not [note for note in inside.notes if "stability grid" in note]
    assert not xec_nlp.solve_xec(1.0, 1.9, b=math.inf, n=40).notes   # the TEA answer


def test_the_reference_does_not_depend_on_its_start():
    """Started at a near-exact solution (the meniscus at 200 segments) the shooting had
    stalled (k = 30, w = 1.97); from a coarse profile at k = 1e5 its integrator ran out of
    steps.  At tol = 1e-13 the three starts agree to 1e-11."""
    meniscus = xec_nlp.MeniscusModel(n=200)
    for k, w in ((30.0, 1.97), (1e5, 1.95)):
        starts = [None, meniscus.solve(k, w),
                  xec_nlp.solve_xec(k, w, n=64, method="profile")]
        energies = [solve_reference(k, w, start=s, tol=1e-13).energy for s in starts]
        assert max(energies) - min(energies) <= 1e-11 * abs(energies[0]), (k, energies)
