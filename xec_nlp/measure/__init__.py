"""Measurement: from side-view images and edge points to (k, w, R0), and to a material's gamma and W.

Data flows one way through the rooms: :mod:`~xec_nlp.measure.read.files` (files,
frames, pixel size) -> :mod:`~xec_nlp.measure.read.field` (a field of view: the glass
line, every object on it) and :mod:`~xec_nlp.measure.edge.edge_map` (image ->
edge points, contact angles; the pixel work is :mod:`~xec_nlp.measure.read.segment`, the
only user of scikit-image) ->
:mod:`~xec_nlp.measure.edge.levelled` (orientation, strays; the glass line from
:mod:`~xec_nlp.measure.edge.substrate`) -> :mod:`~xec_nlp.measure.fit.profile` (one
sphere, started from a :mod:`~xec_nlp.measure.fit.library` node by
:mod:`~xec_nlp.measure.fit.start`, its objective :mod:`~xec_nlp.measure.fit.objective`; every
sphere of a view: :mod:`~xec_nlp.measure.fit.field`) ->
:mod:`~xec_nlp.measure.population` (gamma and W of a material).
:mod:`~xec_nlp.testing.synthetic` makes test data.
"""

from .edge.levelled import LevelledEdge, level_edge
from .fit.profile import ProfileFit, fit_profile
from .fit.library import ProfileLibrary, build_library, default_library
from .population import PopulationFit, fit_population


def edges_from_image(image, pixel_size=1.0, **kwargs):
    """See :func:`xec_nlp.measure.edge.edge_map.edges_from_image` (needs the ``[image]`` extra)."""
    from .edge.edge_map import edges_from_image as run
    return run(image, pixel_size, **kwargs)


def fit_field(image, pixel_size, library=None, **kwargs):
    """See :func:`xec_nlp.measure.fit.field.fit_field` (needs the ``[image]`` extra)."""
    from .fit.field import fit_field as run
    return run(image, pixel_size, library, **kwargs)


def fit_image(image, pixel_size, library=None, **kwargs):
    """See :func:`xec_nlp.measure.fit.view.fit_image` (needs the ``[image]`` extra)."""
    from .fit.view import fit_image as run
    return run(image, pixel_size, library, **kwargs)


__all__ = ["LevelledEdge", "level_edge", "ProfileFit", "fit_profile", "ProfileLibrary",
           "build_library", "default_library", "PopulationFit", "fit_population",
           "edges_from_image", "fit_image", "fit_field"]
