"""Command-line entry points, one module per command.  Room: *CLI*.

* ``xec-sweep`` (:mod:`.sweep`): continuation sweeps in k, w, s or b, 2-D grids;
* ``xec-solve`` (:mod:`.solve`): one equilibrium, as a table or JSON;
* ``xec-fit`` (:mod:`.fit`): fits to side-view images or edge files.

:mod:`.common` holds what they share (one-line errors, exit codes, SI options).
Exit status of every command: 0 success, 1 a failed run, 2 bad usage.
"""



def sweep_main(argv=None) -> int:
    """``xec-sweep`` (imported on call, so ``python -m xec_nlp.cli.sweep`` runs cleanly)."""
    from .sweep import main
    return main(argv)


def solve_main(argv=None) -> int:
    """``xec-solve``."""
    from .solve import main
    return main(argv)


def fit_main(argv=None) -> int:
    """``xec-fit``."""
    from .fit import main
    return main(argv)


__all__ = ["sweep_main", "solve_main", "fit_main"]
