"""The project's scripts, run from the checkout's root as modules (``python -m scripts.bench.core``).

* ``scripts/sweep.py``: the paper's default sweep (same as ``xec-sweep``);
* ``scripts/bench_against.py``: a benchmark on an older commit and on this checkout, same run;
* :mod:`scripts.bench`: speed (single solves, sweeps, fits, images, the store);
* :mod:`scripts.reports`: accuracy, stability and model studies, written into ``docs/``;
* :mod:`scripts.figures`: the figures of the docs;
* :mod:`scripts.tools`: maintenance (the command reference);
* :mod:`scripts._shared`: timing and ``--md`` output, shared by all of them.
"""
