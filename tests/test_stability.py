"""The stability grid of issue #2, at n = 100: every case converges, no NaN,
XEC never above TEA, never on the spurious h -> 0 branch."""
import math

import numpy as np
import pytest

import xec_nlp

KS = [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5]
WS = [0.5, 1.0, 1.5, 1.95, 1.99]
B_OVER_K = [0.3, 3.0, 100.0, math.inf]


@pytest.fixture(scope="module")
def model():
    return xec_nlp.XECModel(n=100)


@pytest.mark.slow
@pytest.mark.parametrize("k", KS)
def test_grid(model, k):
    for w in WS:
        tea = xec_nlp.solve_tea(k, w)
        for bk in B_OVER_K:
            sol = model.solve(k, w, b=bk * k)
            case = (k, w, bk, sol.status, sol.h, sol.R, sol.energy)
            assert sol.success, case
            values = [sol.energy, sol.h, sol.R, sol.a, sol.contact_radius, sol.foot_volume,
                      sol.laplace_pressure, *sol.terms.values()]
            assert np.all(np.isfinite(values)) and np.all(np.isfinite(sol.profile)), case
            # the TEA state is feasible for XEC (to O(l^4) on this mesh)
            assert sol.energy <= tea.energy + 1e-9 * abs(tea.energy), (case, tea.energy)
            # not the spurious branch: the gel cap keeps a finite height and radius
            assert sol.h > 0.5 * tea.h and sol.R < 10 * tea.R, (case, tea.h, tea.R)
            assert sol.contact_radius >= sol.a - 1e-9
