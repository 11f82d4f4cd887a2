"""Stage 2 of a measurement, *the edge*: outline points -> a levelled edge.

:mod:`~xec_nlp.measure.edge.substrate` finds the glass line among the points,
:mod:`~xec_nlp.measure.edge.levelled` levels the edge on it (which side the sphere is on,
strays, the points in the sphere's frame: a :class:`~xec_nlp.measure.edge.levelled.LevelledEdge`),
:mod:`~xec_nlp.measure.edge.contact` measures contact angles,
:mod:`~xec_nlp.measure.edge.glass` reads a grey glass's own step, and
:mod:`~xec_nlp.measure.edge.edge_map` puts them together for one side view
(:func:`~xec_nlp.measure.edge.edge_map.edges_from_image`).  It reads pixels only through
:mod:`xec_nlp.measure.read`; nothing here solves the model: that is :mod:`xec_nlp.measure.fit`.
"""
