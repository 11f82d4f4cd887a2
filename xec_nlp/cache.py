"""Where xec_nlp keeps what it builds once per machine.  Room: *utilities*.

Profile libraries (:mod:`xec_nlp.measure.fit.library`) and compiled derivative
kernels (:mod:`xec_nlp.transcribe.kernels`) live in ``$XEC_NLP_CACHE``, else
``$XDG_CACHE_HOME/xec_nlp``, else ``~/.cache/xec_nlp``.
"""

from __future__ import annotations

import os


def cache_dir() -> str:
    """The cache folder (not created here)."""
    env = os.environ.get("XEC_NLP_CACHE")
    if env:
        return env
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "xec_nlp")
