"""Stage 3 of a measurement, *the fit*: levelled edges -> ``(k, w, R0)`` with honest sigmas.

The objective (:mod:`~xec_nlp.measure.fit.objective`: distances of the edge points to the
model's curve), the library of solved profiles that starts a fit
(:mod:`~xec_nlp.measure.fit.library`, :mod:`~xec_nlp.measure.fit.start`), one
Levenberg-Marquardt attempt and its troubles (:mod:`~xec_nlp.measure.fit.attempt`), the
covariance and the bounds on ``k`` (:mod:`~xec_nlp.measure.fit.uncertainty`); then the
fits themselves, from the smallest to the largest input: one profile
(:mod:`~xec_nlp.measure.fit.profile`, :func:`fit_profile`), one view
(:mod:`~xec_nlp.measure.fit.view`), one field of view (:mod:`~xec_nlp.measure.fit.field`).
It imports the earlier stages (:mod:`xec_nlp.measure.read`, :mod:`xec_nlp.measure.edge`),
never the later ones (:mod:`xec_nlp.measure.population`, :mod:`xec_nlp.measure.batch`).
"""

from .profile import ProfileFit, fit_profile

__all__ = ["ProfileFit", "fit_profile"]
