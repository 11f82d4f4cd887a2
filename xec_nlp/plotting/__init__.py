"""Figures.  Room: *plots*.

matplotlib is imported inside each function (it is an optional extra: ``pip
install xec_nlp[plot]``), so importing this package costs nothing.  Every
function takes ``ax=None`` (a new figure is made) and returns the axes (or the
figure, for the multi-panel ones).  Solutions and sweeps: :mod:`.solutions`;
the energy landscape: :mod:`.landscape`; measurements: :mod:`.measure`.
"""

from .landscape import plot_band_plane, plot_band_vs_k, plot_tea_landscape
from .measure import (plot_contact_sheet, plot_edge_map, plot_field, plot_population,
                      plot_time_series, sphere_tile)
from .solutions import (plot_cap_geometry, plot_energy_terms, plot_grid, plot_morphologies,
                        plot_morphology, plot_solution)

__all__ = ["plot_morphology", "plot_morphologies", "plot_energy_terms", "plot_cap_geometry",
           "plot_grid", "plot_solution", "plot_tea_landscape", "plot_band_vs_k",
           "plot_band_plane", "plot_edge_map", "plot_population", "plot_field", "plot_contact_sheet",
           "plot_time_series", "sphere_tile"]
