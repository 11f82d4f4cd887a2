"""Fitting measured side-view profiles (the names of the first release).

Room: *measurement*, re-exported.  The work is done in :mod:`xec_nlp.measure`:
:mod:`~xec_nlp.measure.edges` (substrate line, orientation, strays),
:mod:`~xec_nlp.measure.library` (profile library, cached default),
:mod:`~xec_nlp.measure.fit` (one sphere), :mod:`~xec_nlp.measure.image`
(edges from images) and :mod:`~xec_nlp.measure.population` (gamma and W of a
material).
"""

from .measure.edges import LevelledEdge, level_edge
from .measure.fit import ProfileFit, curve_distance, fit_profile
from .measure.library import (ProfileLibrary, build_library, default_library, resample,
                              similarity)
from .measure.synthetic import render_side_view, sample_edge, synthetic_edge

__all__ = ["LevelledEdge", "level_edge", "ProfileFit", "curve_distance", "fit_profile",
           "ProfileLibrary", "build_library", "default_library", "resample", "similarity",
           "render_side_view", "sample_edge", "synthetic_edge"]
