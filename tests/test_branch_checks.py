"""Continuation's branch checks: a cold solve only where a step is in doubt, and what it costs.

The walk of tests/test_continuation.py's ``test_a_walk_on_another_minimum_is_checked_and_said``
(the full profile at n = 100 near complete wetting, where the discretised problem has
several minima) taken to w = 1.999: there the unchecked walk really settles on a higher
minimum in mid-walk, with a secant behind it.
"""
import numpy as np

import xec_nlp
from xec_nlp.analyse.continuation import DOUBTS, continuation

KS = list(np.geomspace(0.1, 200, 40))  # the paper's default sweep


def test_a_walk_that_crosses_to_a_higher_minimum_is_still_caught():
    ks = list(np.geomspace(30, 3000, 11))
    model = xec_nlp.XECModel(n=100)
    cold = {k: model.solve(k, 1.999) for k in ks}

    def above(walk):
        return [sol.params.k for sol in walk
                if sol.energy > cold[sol.params.k].energy + 1e-9 * abs(cold[sol.params.k].energy)]

    unchecked = continuation(ks, w=1.999, solver=model, check_branches=False)
    crossed = above(unchecked)
    assert crossed                       # the walk does end on a higher minimum somewhere
    assert all(unchecked.start != ks.index(k) for k in crossed)  # not at its cold start
    walk = continuation(ks, w=1.999, solver=model)
    assert walk.all_succeeded and not above(walk)
    for k in crossed:
        sol = walk[ks.index(k)]
        assert any("this cold solve's lower one is taken" in note for note in sol.notes), k
    # only some steps were in doubt; the rest were skipped, and the count adds up
    assert 0 < walk.cold_checks < len(ks) - 1
    assert walk.checks_skipped >= 1
    assert sum(walk.check_reasons.values()) == walk.cold_checks
    assert set(walk.check_reasons) <= set(DOUBTS)
    assert walk.check_time > 0 and walk.check_iterations > 0
    line = walk.summary()
    assert f"branch checks: {walk.cold_checks} run" in line
    assert f"{walk.checks_skipped} skipped" in line


def test_the_paper_sweep_on_the_full_profile_runs_no_check():
    """k >= 62 has an unresolved foot at n = 200, w = 1.95, but every step follows its
    secant on an unchanged active set with 18 or more foot vertices: nothing in doubt, no
    cold solve, the same answers and iterations as without the checks."""
    model = xec_nlp.XECModel(n=200)
    checked = continuation(KS, w=1.95, solver=model)
    unchecked = continuation(KS, w=1.95, solver=model, check_branches=False)
    assert checked.cold_checks == 0 and checked.check_time == 0.0
    assert checked.checks_skipped >= 5     # the unresolved steps the rule before checked
    assert unchecked.checks_skipped == 0
    assert [s.energy for s in checked] == [s.energy for s in unchecked]
    assert [s.iterations for s in checked] == [s.iterations for s in unchecked]
    assert "branch checks: 0 run (0.000 s, 0 iterations)" in checked.summary()


def test_the_default_sweep_reports_its_checks():
    """As users call it (method auto: the meniscus at k >= 30 resolves the foot)."""
    sweep = xec_nlp.continuation(KS, w=1.95, n=200)
    assert sweep.all_succeeded
    assert sweep.cold_checks == 0 and sweep.checks_skipped == 0
    assert sweep.summary().startswith("40 points (40 converged), ")
    assert "branch checks: 0 run" in sweep.summary()
    off = xec_nlp.continuation(KS[:3], w=1.95, n=200, check_branches=False)
    assert off.summary().endswith("branch checks: off")
