"""Solvers: each NLP with its IPOPT ``nlpsol`` built once, and the runs turned into Solutions.

Room: *solver*.  IPOPT's options and the compiled ``nlpsol`` (:mod:`.ipopt`),
a run read into a :class:`~xec_nlp.model.solution.Solution` (:mod:`.outcome`),
the TEA model on its volume manifold (:mod:`.manifold`, :mod:`.tea_model`), the
full-profile XEC model (:mod:`.xec_model`), the meniscus model
(:mod:`.meniscus_model`) and the function API with its per-thread model caches
(:mod:`.api`).  Knows nothing of sweeps, fits or figures.
"""

from .api import (cached_auto_model, cached_meniscus_model, cached_tea_model, cached_xec_model,
                  solve_tea, solve_xec)
from .auto_model import AutoXECModel
from .meniscus_model import GelLiftOffError, MeniscusModel
from .tea_model import TEAModel
from .xec_model import XECModel

__all__ = ["TEAModel", "XECModel", "MeniscusModel", "AutoXECModel", "GelLiftOffError", "solve_tea",
           "solve_xec", "cached_xec_model", "cached_auto_model", "cached_tea_model",
           "cached_meniscus_model"]
