"""One BLAS thread for the small dense algebra of a fit or a landscape query.

OpenBLAS splits even a 400 x 400 solve over its threads; on a machine whose cores are
busy (a batch on every core, a second process) each such call then waits for the
others: a KKT solve of the fit's Jacobian took 47 ms instead of 1.5 ms on a loaded
two-core machine.  Parallel work here is one process per image or sphere, not threads
inside one small matrix.  Uses ``threadpoolctl`` when it is installed (the ``[image]``
and ``[test]`` extras); without it, nothing changes.
"""

from __future__ import annotations

import contextlib
import functools


@functools.lru_cache(maxsize=None)
def _controller():
    """threadpoolctl's view of the loaded BLAS libraries (None without it), read once:
    reading it walks the process's shared libraries (some ms)."""
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:
        return None
    return ThreadpoolController()


def warm() -> None:
    """Read the BLAS libraries now (a model's build calls it, so a first query does not)."""
    _controller()


def single_blas():
    """A context in which the BLAS libraries NumPy loaded run on one thread (a no-op
    without ``threadpoolctl``)."""
    controller = _controller()
    if controller is None:
        return contextlib.nullcontext()
    return controller.limit(limits=1, user_api="blas")


def on_one_blas_thread(func):
    """Decorator: ``func`` runs inside :func:`single_blas`."""
    @functools.wraps(func)
    def limited(*args, **kwargs):
        with single_blas():
            return func(*args, **kwargs)
    return limited
