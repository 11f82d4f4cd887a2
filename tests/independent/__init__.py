"""Independent references for the package's checks.

* :mod:`.young_laplace`: sessile and hanging drops by the Young-Laplace
  (Bashforth-Adams) ODE, their energy.
* :mod:`.goniometer`: rendered back-lit side views of those drops on a slab, with the
  truth.

These two import nothing of :mod:`xec_nlp` and share no code with it (numpy and scipy
only): they are what the package's gravity model and image reading are checked
against, so they are verified on their own, against closed forms
(``tests/test_independent_references.py``).  Other modules here say what they use.
"""
