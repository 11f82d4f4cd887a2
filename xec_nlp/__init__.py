"""xec_nlp: adhesion of soft gel microspheres (TEA and XEC models) as CasADi NLPs.

Quickstart::

    import xec_nlp
    sol = xec_nlp.solve_xec(k=1.0, w=1.95)      # b = 3k, s = 1, n = 200
    sol.h, sol.R, sol.contact_radius, sol.energy

Modules, one room each: :mod:`~xec_nlp.params` (parameters, units),
:mod:`~xec_nlp.geometry`, :mod:`~xec_nlp.energy`, :mod:`~xec_nlp.problems`
(NLP assembly), :mod:`~xec_nlp.solver` (IPOPT), :mod:`~xec_nlp.solution`,
:mod:`~xec_nlp.continuation` (sweeps in k, w, s or b; 2-D grids), :mod:`~xec_nlp.landscape`
(reduced Hessian, sensitivities), :mod:`~xec_nlp.bands` (eps-bands),
:mod:`~xec_nlp.measure` (images, edges, library, fits, populations), :mod:`~xec_nlp.reference`
(independent continuum solution), :mod:`~xec_nlp.store` (append-only profile files), :mod:`~xec_nlp.plotting` (figures),
:mod:`~xec_nlp.cli` (the commands).
"""

from .params import Params, Units, b_over_k_from_poisson
from .solution import Solution, SolverError
from .solver import TEAModel, XECModel, solve_tea, solve_xec
from .continuation import Sweep, continuation, grid as continuation_grid  # noqa: E402  (function shadows the module name)
from .landscape import DegenerateActiveSetError, reduced_hessian, sensitivity
from .bands import energy_band
from .store import ProfileStore, load_profiles
from .meniscus_model import GelLiftOffError, MeniscusModel
from .measure import (build_library, edges_from_image, fit_image, fit_population, fit_profile,
                      level_edge)

__version__ = "0.1.0"

__all__ = [
    "Params", "Units", "b_over_k_from_poisson", "Solution", "SolverError",
    "TEAModel", "XECModel", "solve_tea", "solve_xec", "continuation", "continuation_grid", "Sweep",
    "reduced_hessian", "sensitivity", "DegenerateActiveSetError", "energy_band",
    "build_library", "fit_profile", "fit_image", "edges_from_image", "fit_population",
    "level_edge", "ProfileStore", "load_profiles", "MeniscusModel", "GelLiftOffError",
    "__version__",
]
