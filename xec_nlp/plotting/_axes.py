"""What every figure function shares.  Room: *plots*."""

from __future__ import annotations


def axes(ax, **subplot_kw):
    """``ax``, or the axes of a new figure (``plt.subplots(**subplot_kw)``) when it is None."""
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(**subplot_kw)
    return ax
