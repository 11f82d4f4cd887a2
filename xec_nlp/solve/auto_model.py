"""The XEC model on the transcription that wins for each parameter set: ``method="auto"``.

Room: *solver*.  The full profile meshes the whole free surface; the meniscus
meshes only the foot.  Where the foot is small (a stiff sphere) the full profile
spends almost all its vertices on the cap and converges slowly (3rd order: at
``n = 200`` its energy is off by 9e-6 at ``k = 1e4``, 3e-5 at ``1e5``), while the
meniscus reaches 1e-9 with 50 segments; below ``k`` of about 30 the profile is as
good (under 5e-7 at ``n = 200``) and converges everywhere on the stability grid,
where the meniscus does not (a vanishing foot at small ``k`` and ``w``).  So
:class:`AutoXECModel` solves ``k >= MENISCUS_FROM_K`` (with a finite bulk modulus)
by the meniscus, with a quarter of the segments (:data:`MENISCUS_SHARE`), and the
rest by the full profile; a meniscus solve that fails is done again on the full
profile, with a note.  Split gel and fluid surfaces always take the meniscus.
"""

from __future__ import annotations

import functools
import math

from ..model.params import Params
from ..model.solution import Solution
from ..transcribe.nlp import MIN_SEGMENTS
from ..transcribe.profile import DEFAULT_CONTACT_POWER
from .meniscus_model import MeniscusModel
from .xec_model import XECModel

#: from this rigidity on (and with a finite b) the meniscus method is used (docs: accuracy)
MENISCUS_FROM_K = 30.0
#: the meniscus gets ``n // MENISCUS_SHARE`` segments (at least 25): 50 for the default
#: ``n = 200`` reach 1e-9 at every k from 1 to 1e5, where 200 of the full profile reach
#: 5e-7 at k = 100 and 3e-5 at 1e5
MENISCUS_SHARE = 4


class AutoXECModel:
    """The XEC model, solved by the full profile or the meniscus, whichever wins (see the
    module docs).  Same ``solve`` as :class:`~xec_nlp.solve.xec_model.XECModel`; the
    Solution's ``method`` says which solved it.

    Parameters
    ----------
    n : int
        Profile segments; the meniscus gets ``max(25, n // 4)``.
    contact_power, terms, elastic, **options
        As for :class:`~xec_nlp.solve.xec_model.XECModel` (the meniscus takes the terms,
        the elastic law and the IPOPT options).
    """

    def __init__(self, n: int = 200, *, contact_power: float = DEFAULT_CONTACT_POWER,
                 terms=None, elastic=None, **options):
        self.profile = XECModel(n=n, contact_power=contact_power, terms=terms, elastic=elastic,
                                **options)
        self.n = self.profile.n
        self.meniscus_n = max(MIN_SEGMENTS, 25, self.n // MENISCUS_SHARE)
        self._meniscus_args = dict(terms=terms, elastic=elastic, **options)

    @functools.cached_property
    def meniscus(self) -> MeniscusModel:
        return MeniscusModel(n=self.meniscus_n, **self._meniscus_args)

    def method_for(self, params: Params) -> str:
        """``"meniscus"`` or ``"profile"``: the transcription this model uses at ``params``."""
        if math.isinf(params.b):
            return "profile"                      # no foot: the TEA answer, by the profile model
        return "meniscus" if params.k >= MENISCUS_FROM_K else "profile"

    def secant_fraction_for(self, solution: Solution) -> float:
        """The secant fraction of a continuation step from ``solution`` (its method's)."""
        return (XECModel if solution.method == "profile" else MeniscusModel).secant_fraction

    #: solutions a continuation keeps for :meth:`predict` (the meniscus model's)
    predictor_points = MeniscusModel.predictor_points

    def predict(self, history, coords, target) -> Solution | None:
        """A continuation step's start from the last solutions (oldest first, at walk
        coordinates ``coords``): the meniscus model's extrapolation
        (:meth:`MeniscusModel.predict`) after a meniscus solution, else None (the walk's
        own secant)."""
        if not history or history[-1].method != "meniscus":
            return None
        return self.meniscus.predict(history, coords, target)

    @property
    def hessian_path(self) -> str:
        return self.profile.hessian_path

    def for_params(self, params: Params):
        """The model whose NLP solves ``params`` (:meth:`XECModel.for_params` or
        :meth:`MeniscusModel.for_params` of the method it takes)."""
        chosen = self.profile if self.method_for(params) == "profile" else self.meniscus
        return chosen.for_params(params)

    def solve(self, k, w, s=1.0, b=None, *, bond=0.0, bond_fluid=None,
              warm_start: Solution | None = None, raise_on_failure: bool = True,
              fix: dict | None = None) -> Solution:
        """Minimise the XEC energy at ``(k, w, s, b)`` with the Bond numbers ``bond``,
        ``bond_fluid`` on the winning transcription; ``fix`` (a constrained landscape
        query) always takes the full profile."""
        params = Params(k=k, w=w, s=s, b=b, bond=bond, bond_fluid=bond_fluid)
        gravity = {"bond": bond, "bond_fluid": bond_fluid}
        if fix is not None or self.method_for(params) == "profile":
            return self.profile.solve(k, w, s, b, warm_start=warm_start, fix=fix,
                                      raise_on_failure=raise_on_failure, **gravity)
        sol = self.meniscus.solve(k, w, s, params.b, warm_start=warm_start, raise_on_failure=False,
                                  **gravity)
        if sol.success:
            return sol
        profile = self.profile.solve(k, w, s, params.b, raise_on_failure=raise_on_failure,
                                     **gravity)
        profile.notes.append(f"the meniscus method did not converge here ({sol.status}): solved "
                             "on the full profile instead")
        return profile
