"""Helpers for tests and benchmarks, not a stage of any measurement.

:mod:`~xec_nlp.testing.synthetic` renders side views, fields and edge points of solved
profiles (the project's own renderer: tests of the fit also use renderers that share no
code with it, under ``tests/independent/``).
"""
