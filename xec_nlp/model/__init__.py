"""The model: what the physics is, with no solver in sight.

Room: *model*.  Parameters and their physical units (:mod:`.params`), the
geometry of a spherical cap and of an axisymmetric profile (:mod:`.geometry`),
the four energy terms (:mod:`.energy`) and the :class:`~.terms.Term` objects a
transcription sums (:mod:`.terms`), and the result of a solve (:mod:`.solution`).
Every expression here works on NumPy values and CasADi symbols alike; nothing
here knows of IPOPT, meshes or start strategies.
"""

from .params import Params, Units, b_over_k_from_poisson
from .solution import DetachmentError, Solution, SolverError
from .terms import Term, elastic_law, model_terms

__all__ = ["Params", "Units", "b_over_k_from_poisson", "Solution", "SolverError",
           "DetachmentError", "Term", "elastic_law", "model_terms"]
