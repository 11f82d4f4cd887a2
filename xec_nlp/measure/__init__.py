"""Measurement: from side-view images and edge points to (k, w, R0), and to a material's gamma and W.

Data flows one way through the rooms: :mod:`~xec_nlp.measure.microscope` (files,
frames, pixel size) -> :mod:`~xec_nlp.measure.field` (a field of view: the glass
line, every object on it) and :mod:`~xec_nlp.measure.image` (image ->
edge points, contact angles; the pixel work is :mod:`~xec_nlp.measure.segment`, the
only user of scikit-image) ->
:mod:`~xec_nlp.measure.edges` (orientation, strays; the glass line from
:mod:`~xec_nlp.measure.substrate`) -> :mod:`~xec_nlp.measure.fit` (one
sphere, started from a :mod:`~xec_nlp.measure.library` node by
:mod:`~xec_nlp.measure.start`, its objective :mod:`~xec_nlp.measure.objective`; every
sphere of a view: :mod:`~xec_nlp.measure.field_fit`) ->
:mod:`~xec_nlp.measure.population` (gamma and W of a material).
:mod:`~xec_nlp.measure.synthetic` makes test data.
"""

from .edges import LevelledEdge, level_edge
from .fit import ProfileFit, fit_profile
from .library import ProfileLibrary, build_library, default_library
from .population import PopulationFit, fit_population


def edges_from_image(image, pixel_size=1.0, **kwargs):
    """See :func:`xec_nlp.measure.image.edges_from_image` (needs the ``[image]`` extra)."""
    from .image import edges_from_image as run
    return run(image, pixel_size, **kwargs)


def fit_field(image, pixel_size, library=None, **kwargs):
    """See :func:`xec_nlp.measure.field_fit.fit_field` (needs the ``[image]`` extra)."""
    from .field_fit import fit_field as run
    return run(image, pixel_size, library, **kwargs)


def fit_image(image, pixel_size, library=None, **kwargs):
    """See :func:`xec_nlp.measure.image.fit_image` (needs the ``[image]`` extra)."""
    from .image import fit_image as run
    return run(image, pixel_size, library, **kwargs)


__all__ = ["LevelledEdge", "level_edge", "ProfileFit", "fit_profile", "ProfileLibrary",
           "build_library", "default_library", "PopulationFit", "fit_population",
           "edges_from_image", "fit_image", "fit_field"]
