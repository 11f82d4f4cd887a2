"""Energy terms as parts (xec_nlp.model.terms): a user's term or elastic law goes into the
model without touching the solver, and the paper's model is unchanged by the machinery."""
import math

import numpy as np
import pytest

import xec_nlp
from xec_nlp.analyse.landscape import kkt_residuals
from xec_nlp.model import terms
from xec_nlp.model.solution import ROW_FIELDS


def test_elastic_law_given_as_hertz_expression_is_the_default_model():
    default = xec_nlp.XECModel(n=60)
    same = xec_nlp.XECModel(n=60, elastic=lambda a, h, R, k: k / 15 * a**5)
    for k, w in ((0.5, 1.9), (5.0, 1.5)):
        a, b = default.solve(k, w), same.solve(k, w)
        assert b.energy == pytest.approx(a.energy, abs=1e-12) and np.allclose(a.x, b.x, atol=1e-9)
        assert b.terms == pytest.approx(a.terms, abs=1e-12)
    assert same.hessian_path == default.hessian_path   # still linear in the free area


def test_added_term_equals_a_shifted_parameter():
    """An extra adhesion -0.1 pi rho0^2 is the model at w + 0.1; a constant term
    shifts the energy and nothing else."""
    extra = terms.Term("extra_adhesion", ("w",), ("rho0_sq",),
                       lambda p, q: -0.1 * math.pi * q["rho0_sq"])
    model = xec_nlp.XECModel(n=60, terms=terms.DEFAULT_TERMS + (extra,))
    sol, ref = model.solve(2.0, 1.7), xec_nlp.solve_xec(2.0, 1.8, b=6.0, n=60)
    assert sol.energy == pytest.approx(ref.energy, abs=1e-9) and sol.h == pytest.approx(ref.h, abs=1e-8)
    assert sol.terms["extra_adhesion"] == pytest.approx(-0.1 * math.pi * sol.contact_radius**2, rel=1e-12)
    assert sol.custom_terms and set(sol.as_row()) == set(ROW_FIELDS)
    const = terms.Term("offset", (), ("a",), lambda p, q: 0.3 + 0 * q["a"])
    shifted = xec_nlp.XECModel(n=60, terms=terms.DEFAULT_TERMS + (const,)).solve(2.0, 1.8, b=6.0)
    assert shifted.energy == pytest.approx(ref.energy + 0.3, abs=1e-9)
    assert shifted.h == pytest.approx(ref.h, abs=1e-8)


def test_term_nonlinear_in_the_area_takes_the_sx_hessian_and_converges():
    sq = terms.Term("area_sq", ("s",), ("free_area",), lambda p, q: 1e-3 * p["s"] * q["free_area"] ** 2)
    model = xec_nlp.XECModel(n=40, terms=terms.DEFAULT_TERMS + (sq,))
    sol = model.solve(2.0, 1.8)
    assert sol.success and model.hessian_path == "sx"
    res = kkt_residuals(sol, model)
    assert res["stationarity"] < 1e-7 and res["constraint_violation"] < 1e-9
    plain = xec_nlp.solve_xec(2.0, 1.8, n=40)
    assert sol.energy > plain.energy           # a positive term costs energy
    with pytest.raises(ValueError, match="model="):
        kkt_residuals(sol)                     # the cached default model would be wrong


def test_tea_with_another_elastic_law_uses_the_nlp():
    """Twice Hertz is Hertz at 2k; the closed form is only for the paper's terms."""
    model = xec_nlp.TEAModel(elastic=lambda a, h, R, k: 2 * k / 15 * a**5)
    assert model.method == "ipopt"
    sol, ref = model.solve(3.0, 1.9), xec_nlp.solve_tea(6.0, 1.9)
    assert sol.h == pytest.approx(ref.h, abs=1e-8) and sol.energy == pytest.approx(ref.energy, abs=1e-9)


def test_bad_terms_are_refused():
    with pytest.raises(ValueError, match="unknown parameters"):
        terms.Term("x", ("gamma",), ("a",), lambda p, q: q["a"])
    with pytest.raises(ValueError, match="unknown quantities"):
        terms.Term("x", ("k",), ("volume",), lambda p, q: 0)
    with pytest.raises(ValueError, match="repeated"):
        terms.model_terms(terms.DEFAULT_TERMS + (terms.HERTZ,))
    with pytest.raises(ValueError, match="elastic law"):
        terms.elastic_law("neo-hookean")
    with pytest.raises(ValueError, match="needs parameters"):
        bad = terms.Term("bulk_like", ("b",), ("a",), lambda p, q: p["b"] * q["a"])
        xec_nlp.TEAModel(terms=terms.DEFAULT_TERMS + (bad,)).solve(1.0, 1.9)


def test_docs_terms_example_runs():
    """The docs' example of a user term and elastic law runs and does what it says."""
    import pathlib
    import re
    page = (pathlib.Path(__file__).parents[1] / "docs" / "physics" / "extensions.md").read_text()
    block = re.search(r"<!-- terms-example -->\s*```python\n(.*?)```", page, re.S).group(1)
    namespace = {}
    exec(compile(block, "docs terms example", "exec"), namespace)
    sol = namespace["sol"]
    assert sol.success and sol.terms["line_tension"] == pytest.approx(
        0.01 * 2 * math.pi * sol.contact_radius, rel=1e-6)
    plain = xec_nlp.solve_xec(2.0, 1.9, n=100)
    assert sol.contact_radius < plain.contact_radius     # line tension pulls the line in
    assert namespace["stiffer"].solve(2.0, 1.9).h > plain.h
