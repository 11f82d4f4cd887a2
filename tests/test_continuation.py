"""Continuation sweep and the xec-sweep command."""
import csv
import math

import numpy as np
import pytest

import xec_nlp
from xec_nlp.cli import sweep_main
from xec_nlp.analyse.continuation import _Axis, _predict, _secant_fraction, continuation
from xec_nlp.solve.ipopt import STEP_OPTIONS
from xec_nlp.model.solution import ROW_FIELDS
from xec_nlp.store import read_index

KS = list(np.geomspace(0.1, 200, 40))  # the paper's default sweep


@pytest.fixture(scope="module")
def sweeps():
    model = xec_nlp.XECModel(n=200)
    return continuation(KS, solver=model), continuation(KS, model="tea"), model


def test_sweep_equals_cold_solves(sweeps):
    xec, _, model = sweeps
    assert xec.all_succeeded and [s.params.k for s in xec] == pytest.approx(KS)
    for sol in list(xec)[::8]:
        cold = model.solve(sol.params.k, 1.95)
        # IPOPT stops at tol = 1e-10 on the scaled KKT error: energies of two
        # converged runs differ by a few 1e-9 (bench_sweep.py: 2.6e-9 at most)
        assert sol.energy == pytest.approx(cold.energy, abs=1e-8)
        assert sol.h == pytest.approx(cold.h, abs=1e-6)


def test_physics_of_default_sweep(sweeps):
    xec, tea, _ = sweeps
    t, tt = xec.table(), tea.table()
    assert np.all(np.diff(t["h"]) > 0) and np.all(np.diff(t["R"]) < 0)
    assert np.all(np.diff(tt["h"]) > 0) and np.all(np.diff(tt["R"]) < 0)
    assert np.all(t["energy"] <= tt["energy"])
    assert np.all(np.diff(t["foot_volume"]) < 0)
    # capillary end: h tends to the Young-Dupre height 0.40776 (h(0.1) = 0.525)
    low = continuation([1e-2, 1e-3, 1e-4], model="tea").table()
    assert np.all(np.diff(np.abs(low["h"] - 0.40776)) < 0)
    assert abs(low["h"][-1] - 0.40776) < 1e-3


def test_warm_steps_are_cheaper(sweeps):
    xec, _, _ = sweeps
    its = [s.iterations for s in xec]
    start = int(np.argmax(its))  # the cold start costs most
    assert start == xec.start  # and the sweep names it
    warm = its[:start] + its[start + 1:]
    assert max(warm) < its[start]


def test_predictor_fraction():
    """The model's own secant fraction is the default; every fraction finds the same minima."""
    ks = list(np.geomspace(0.5, 5, 6))
    model = xec_nlp.XECModel(n=50)
    assert _secant_fraction(True, model) == xec_nlp.XECModel.secant_fraction == 0.5
    assert _secant_fraction(True, xec_nlp.TEAModel()) == 1.0  # a model that does not say
    assert _secant_fraction(False, model) == 0.0
    # labels, not the values as keys: True == 1.0 and False == 0.0 in a dict
    choices = {"default": True, "half": 0.5, "full": 1.0, "none": 0.0, "off": False}
    runs = {name: continuation(ks, solver=model, predictor=f) for name, f in choices.items()}
    assert all(r.all_succeeded for r in runs.values())
    energies = {name: np.array([s.energy for s in r]) for name, r in runs.items()}
    for name in choices:
        assert np.max(np.abs(energies[name] - energies["default"])) < 1e-9
    its = {name: [s.iterations for s in r] for name, r in runs.items()}
    assert its["default"] == its["half"] and its["none"] == its["off"]  # same starts, same runs
    assert its["half"] != its["full"]  # the fraction reaches the start


def test_predictor_secant_step():
    """The predicted start lies the given fraction of the way along the secant."""
    model = xec_nlp.XECModel(n=50)
    s0, s1 = model.solve(1.0, 1.95), model.solve(2.0, 1.95)
    axis = _Axis("k")
    full = _predict([s0, s1], 4.0, lambda s: s.params.k, axis, 1.0)
    half = _predict([s0, s1], 4.0, lambda s: s.params.k, axis, 0.5)
    np.testing.assert_allclose(full.x, 2 * s1.x - s0.x, atol=1e-12)  # log 4 - log 2 = log 2 - log 1
    np.testing.assert_allclose(half.x, 1.5 * s1.x - 0.5 * s0.x, atol=1e-12)
    np.testing.assert_allclose(half.lam_g, 1.5 * s1.lam_g - 0.5 * s0.lam_g, atol=1e-12)
    assert _predict([s0, s1], 4.0, lambda s: s.params.k, axis, 0.0) is s1


@pytest.mark.parametrize("bad", [1.5, -0.1, float("nan"), "half"])
def test_bad_predictor_is_refused(bad):
    with pytest.raises(ValueError, match="predictor"):
        continuation([1.0, 2.0], n=50, predictor=bad)


class FailingAt(xec_nlp.XECModel):
    """A model that fails at one k, however it is approached."""

    def __init__(self, bad_k, **kw):
        super().__init__(**kw)
        self.bad_k = bad_k
        self.calls = []

    def solve(self, k, w, s=1.0, b=None, **kw):
        self.calls.append(k)
        sol = super().solve(k, w, s, b, **kw)
        if math.isclose(k, self.bad_k):
            sol.success, sol.status = False, "Forced_Failure"
        return sol


def test_forced_failure_is_recorded_and_sweep_goes_on():
    ks = list(np.geomspace(0.5, 20, 6))
    model = FailingAt(ks[4], n=50)
    sweep = continuation(ks, solver=model)
    flags = [s.success for s in sweep]
    assert flags == [True, True, True, True, False, True]
    assert sweep[4].status == "Forced_Failure"
    assert sweep.extra_solves >= 1  # the failed step was halved
    assert any("failed" in line for line in sweep.log)


def test_script_writes_every_file(tmp_path):
    out = tmp_path / "out"
    rc = sweep_main(["--nk", "4", "--kmin", "0.5", "--kmax", "20", "--n", "50", "--out", str(out)])
    assert rc == 0
    for name in ("sweep.csv", "profiles.f8", "profiles_index.csv", "morphologies.png",
                 "energy_terms.png", "cap_geometry.png"):
        assert (out / name).stat().st_size > 0, name
    with open(out / "sweep.csv") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
    # a solution's columns, then the sweep's own (cli.sweep_options.RUN_FIELDS)
    assert tuple(reader.fieldnames[:len(ROW_FIELDS)]) == ROW_FIELDS
    assert len(rows) == 8 and {r["model"] for r in rows} == {"xec", "tea"}
    profiles = xec_nlp.load_profiles(out)
    assert len(profiles) == 8 and all(p.shape == (51, 2) for p in profiles.values())


def test_interrupted_sweep_resumes_without_resolving(tmp_path, monkeypatch):
    out = tmp_path / "out"
    args = ["--nk", "5", "--kmin", "0.5", "--kmax", "20", "--n", "50", "--model", "xec",
            "--out", str(out), "--no-figures"]
    import xec_nlp.cli.sweep as cli
    real = cli.continuation
    calls = {"n": 0}

    def interrupted(values, **kw):
        user = kw["on_solution"]

        def stop_after_three(sol):
            user(sol)
            calls["n"] += 1
            if calls["n"] == 3:
                raise KeyboardInterrupt
        kw["on_solution"] = stop_after_three
        return real(values, **kw)

    monkeypatch.setattr(cli, "continuation", interrupted)
    assert sweep_main(args) == 130             # Ctrl-C: the shell's code, no traceback
    with open(out / "sweep.csv") as fh:
        first = list(csv.DictReader(fh))
    assert len(first) == 3
    monkeypatch.setattr(cli, "continuation", real)
    solved = []
    original = xec_nlp.XECModel.solve

    def counting(self, k, *a, **kw):
        solved.append(k)
        return original(self, k, *a, **kw)
    monkeypatch.setattr(xec_nlp.XECModel, "solve", counting)
    assert sweep_main(args + ["--resume"]) == 0
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 5
    done_first = {float(r["k"]) for r in first}
    assert not any(any(math.isclose(k, d) for d in done_first) for k in solved)
    profiles = xec_nlp.load_profiles(out)
    assert len(profiles) == 5
    index = read_index(out)
    for key, k in zip(index["key"], index["k"]):   # each stored profile is its row's solution
        row = next(r for r in rows if float(r["k"]) == k)
        assert profiles[key][-1, 1] == pytest.approx(float(row["h"]), rel=1e-12)


def test_bad_arguments_are_refused(capsys):
    assert sweep_main(["--w", "2.5"]) == 2
    assert "spreads without bound" in capsys.readouterr().err
    with pytest.raises(ValueError, match="model"):
        continuation([1.0], model="jkr")
    with pytest.raises(ValueError, match="> 0"):
        continuation([1.0, -2.0])


def test_step_solver_is_built_only_for_steps_and_agrees():
    """A start from another solution runs on the step solver (STEP_OPTIONS), built on
    first use; with the warm finish's own barrier it finds the same minimum."""
    model = xec_nlp.XECModel(n=50)
    assert model.step_options == STEP_OPTIONS == {"mu_init": 1e-12}
    first = model.solve(1.0, 1.95)
    assert "_step" not in model.__dict__  # a cold solve does not build it
    step = model.solve(1.3, 1.95, warm_start=first)
    assert "_step" in model.__dict__ and step.success
    other = xec_nlp.XECModel(n=50, step_options={"mu_init": 1e-9})
    assert other.step_options == {"mu_init": 1e-9}
    again = other.solve(1.3, 1.95, warm_start=first)
    cold = model.solve(1.3, 1.95)
    assert step.energy == pytest.approx(cold.energy, abs=1e-9)
    assert again.energy == pytest.approx(cold.energy, abs=1e-9)


def test_largest_turn():
    from xec_nlp.model.geometry import largest_turn
    assert largest_turn([[0, 0], [1, 0], [2, 0]]) == pytest.approx(0.0)
    assert largest_turn([[0, 0], [1, 0], [1, 1]]) == pytest.approx(math.pi / 2)
    assert largest_turn([[0, 0], [1, 0], [0.5, 0.0]]) == pytest.approx(math.pi)
    assert largest_turn([[0, 0], [1, 0], [1, 0], [1, 1]]) == pytest.approx(0.0)  # no angle at a repeat


def _stiff_wetting_walk(model):
    """A walk up to k = 1e5 near complete wetting with a thin foot: on 100 segments it
    used to drift into folded profiles far below the cold solves."""
    return continuation(list(np.geomspace(1e-3, 1e5, 81)), w=1.999, b_over_k=1e5, solver=model)


def test_folded_warm_steps_are_solved_cold(monkeypatch):
    from xec_nlp.model import geometry
    from xec_nlp.solve import outcome
    model = xec_nlp.XECModel(n=100)
    walk = _stiff_wetting_walk(model)
    assert walk.all_succeeded
    assert any(any("folded" in note for note in s.notes) for s in walk)
    assert max(geometry.largest_turn(s.profile) for s in walk) <= outcome.FOLD_TURN
    for sol in walk:
        if sol.params.k >= 100:
            cold = model.solve(sol.params.k, 1.999, b=sol.params.b)
            assert sol.energy == pytest.approx(cold.energy, rel=1e-6)
    # without the check the same walk ends 4x below the cold solve at k = 1e5
    monkeypatch.setattr(outcome, "FOLD_TURN", 10.0)
    unchecked = _stiff_wetting_walk(model)[-1]
    cold = model.solve(1e5, 1.999, b=1e10)
    assert unchecked.energy < 2 * cold.energy < 0


def test_a_folded_final_state_is_named(monkeypatch):
    from xec_nlp.solve import outcome
    monkeypatch.setattr(outcome, "FOLD_TURN", 0.0)  # every profile "folds"
    sol = xec_nlp.XECModel(n=50).solve(1.0, 1.95)
    assert sol.success and any("profile folds" in note for note in sol.notes)


def test_walks_near_complete_wetting_end_on_the_cold_solve():
    """Walks in k from 30 to 3000 at w = 1.99-1.999, b = 3k: the default (auto: the
    meniscus at these k) ends on the cold solve at n = 100 and 400."""
    ks = list(np.geomspace(30, 3000, 11))
    for n in (100, 400):
        for w in (1.99, 1.999):
            walk = continuation(ks, w=w, n=n)
            assert walk.all_succeeded
            for sol in walk:
                cold = xec_nlp.solve_xec(sol.params.k, w, n=n)
                assert sol.energy == pytest.approx(cold.energy, rel=1e-8), (n, w, sol.params.k)


def test_a_walk_on_another_minimum_is_checked_and_said():
    """On a full profile that does not resolve the foot (n = 100, k >= 100, w = 1.995) the
    discretised problem has several minima: each step in doubt there (a foot of few
    vertices, the walk's first steps) is checked against a cold solve, the lower kept, and
    the other named in the notes; without the check nothing is said (the cheap rule against
    a walk that crosses to a higher minimum: tests/test_branch_checks.py)."""
    ks = list(np.geomspace(100, 3000, 8))
    model = xec_nlp.XECModel(n=100)
    walk = continuation(ks, w=1.995, solver=model)
    assert walk.cold_checks >= 1
    for sol in walk:
        cold = model.solve(sol.params.k, 1.995)
        assert sol.energy <= cold.energy + 1e-9 * abs(cold.energy)
        if abs(sol.energy - cold.energy) > 1e-6 * abs(cold.energy):
            assert any("another minimum" in note for note in sol.notes), sol.params.k
    unchecked = continuation(ks, w=1.995, solver=model, check_branches=False)
    assert unchecked.cold_checks == 0
    assert not any("another minimum" in n for s in unchecked for n in s.notes)
