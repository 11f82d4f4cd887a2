"""xec_nlp: adhesion of soft gel microspheres (TEA and XEC models) as CasADi NLPs.

Quickstart::

    import xec_nlp
    sol = xec_nlp.solve_xec(k=1.0, w=1.95)      # b = 3k, s = 1, n = 200
    sol.h, sol.R, sol.contact_radius, sol.energy

The package is laid out as the data flows (each room's opening lines say what it
owns and what it never does):

* :mod:`xec_nlp.model`: parameters and units, geometry, energy terms, the Solution;
* :mod:`xec_nlp.transcribe`: how the model becomes a symbolic NLP (full profile,
  TEA cap, meniscus, Hessian kernels, starts);
* :mod:`xec_nlp.solve`: IPOPT, built once and re-solved (models, ``solve_xec``);
* :mod:`xec_nlp.analyse`: continuation, landscape, eps-bands, the continuum reference;
* :mod:`xec_nlp.measure`: images and edge points in, fits and populations out;
* :mod:`xec_nlp.cli`: the commands; :mod:`xec_nlp.plotting`: figures;
  :mod:`xec_nlp.store`, :mod:`xec_nlp.cache`, :mod:`xec_nlp.progress`: outputs,
  built-once files, progress bars.

The flat module paths of earlier releases (``xec_nlp.solver``,
``xec_nlp.fitting``, ...) still work with a deprecation warning
(:mod:`xec_nlp._compat`).
"""

from . import _compat
from ._version import __version__
from .analyse.bands import energy_band
from .analyse.continuation import Sweep, continuation, grid as continuation_grid
from .analyse.landscape import DegenerateActiveSetError, reduced_hessian, sensitivity
from .measure import (build_library, edges_from_image, fit_field, fit_image, fit_population,
                      fit_profile, level_edge)
from .model.params import Params, Units, b_over_k_from_poisson
from .model.solution import Solution, SolverError
from .solve.api import solve_tea, solve_xec
from .solve.meniscus_model import GelLiftOffError, MeniscusModel
from .solve.tea_model import TEAModel
from .solve.xec_model import XECModel
from .store import ProfileStore, load_profiles

_MOVED = _compat.install(__name__)

__all__ = [
    "Params", "Units", "b_over_k_from_poisson", "Solution", "SolverError",
    "TEAModel", "XECModel", "solve_tea", "solve_xec", "continuation", "continuation_grid", "Sweep",
    "reduced_hessian", "sensitivity", "DegenerateActiveSetError", "energy_band",
    "build_library", "fit_profile", "fit_image", "fit_field", "edges_from_image", "fit_population",
    "level_edge", "ProfileStore", "load_profiles", "MeniscusModel", "GelLiftOffError",
    "__version__",
]


def __getattr__(name):
    """``xec_nlp.solver`` and the other old module paths (deprecated aliases)."""
    if name in _MOVED:
        return _MOVED[name]
    raise AttributeError(f"module 'xec_nlp' has no attribute {name!r}")
