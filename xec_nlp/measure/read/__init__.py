"""Stage 1 of a measurement, *reading pixels*: files and their metadata, grey levels and
phases, the objects on the glass, the traced outline.

:mod:`~xec_nlp.measure.read.files` opens images, TIFF stacks and microscope files (pixel
size, frame times); :mod:`~xec_nlp.measure.read.segment` turns a grey image into its
phases and the sub-pixel outline of the dark one (this stage is the only use of scikit-image;
:mod:`~xec_nlp.measure.read.orientation` decides the turns and the contrast,
:mod:`~xec_nlp.measure.read.pixels` computes each pixel operation only where it can differ);
:mod:`~xec_nlp.measure.read.field` reads a field of view: the glass band, every object
standing on it, which are cut, touching or dust.  Nothing here knows of levelling, the
glass line's fit or the model: the next stage is :mod:`xec_nlp.measure.edge`.
"""
