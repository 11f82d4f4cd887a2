"""Independent references for the package's checks.

Nothing here imports :mod:`xec_nlp` or shares code with it (numpy, scipy and
matplotlib only): these modules are what the package's gravity model and image
reading are checked against, so they are verified on their own against closed forms
(``tests/test_independent_references.py``).

* :mod:`.young_laplace`: sessile and hanging drops by the Young-Laplace
  (Bashforth-Adams) ODE, their energy.
* :mod:`.goniometer`: rendered back-lit side views of drops on a slab, with the truth.
"""
