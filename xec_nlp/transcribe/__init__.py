"""Transcriptions: how the model becomes a symbolic NLP.

Room: *transcription*.  The shared container (:mod:`.nlp`: an :class:`~.nlp.NLP`
and its :class:`~.nlp.Layout`), the TEA cap (:mod:`.cap`), the whole free
surface meshed (:mod:`.profile`), only the foot meshed (:mod:`.meniscus`), the
compiled Hessian kernels of the profile sums (:mod:`.kernels`) and the starting
points and mesh-to-mesh transfers (:mod:`.starts`).  Knows CasADi, never IPOPT's
options or a solve.
"""

from .cap import tea_problem
from .meniscus import meniscus_problem
from .nlp import NLP, Layout
from .profile import mesh_fractions, xec_problem

__all__ = ["NLP", "Layout", "tea_problem", "xec_problem", "meniscus_problem", "mesh_fractions"]
