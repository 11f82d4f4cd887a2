"""Analyses: what one does with many solutions.

Room: *analysis*.  Continuation in one parameter and 2-D grids
(:mod:`.continuation`), the energy landscape at an equilibrium (:mod:`.landscape`:
reduced Hessian, sensitivities, KKT residuals), constrained energy profiles and
eps-bands (:mod:`.bands`) and an independent continuum solution by meniscus
shooting (:mod:`.reference`).  Builds on :mod:`xec_nlp.solve`; draws nothing.
The continuation function itself is ``xec_nlp.analyse.continuation`` (its module keeps
the name here).
"""

from .bands import energy_band
from .continuation import Sweep
from .landscape import DegenerateActiveSetError, reduced_hessian, sensitivity
from .reference import solve_reference

__all__ = ["Sweep", "energy_band", "reduced_hessian", "sensitivity", "DegenerateActiveSetError",
           "solve_reference"]
