"""Where a fit starts: the library nodes nearest to the edge, at the edge's own scale.

Room: *measurement* (one fit).  Each solved profile of a
:class:`~xec_nlp.measure.library.ProfileLibrary` is laid over the edge at two scales,
its apex on the measured apex and its volume that of the measured cap
(``LevelledEdge.R0_guess``), and scored by the length-weighted squared distance of
(a subset of) the points to it, each distance capped at 5 % of the *edge's* R0 so that
strays and a clipped top do not vote (a cap relative to each node's own R0 favoured
the smallest nodes, and a clipped apex then started a fit in the library's corner).
:func:`library_starts` returns the best few nodes at their best scale; the fit tries
the next ones when the first ends badly (:mod:`~xec_nlp.measure.fit`).
"""

from __future__ import annotations

import numpy as np

from .objective import curve_distance, extended, to_model_frame

#: distances are capped at this fraction of the edge's R0 in the score
CAP = 0.05


def library_starts(edge, library, sq_w, count=3, max_points=400) -> list:
    """The ``count`` best ``(k, w, R0)`` starts, best first, from distinct nodes
    that are not grid neighbours of a better one."""
    pts, ww = edge.points, sq_w
    if len(pts) > max_points:
        idx = np.linspace(0, len(pts) - 1, max_points).astype(int)
        pts, ww = pts[idx], ww[idx]
    theta = np.array([0.0, 0.0, 0.0, edge.axis, 0.0, 0.0])
    local = to_model_frame(pts, theta)
    folded = np.column_stack([np.abs(local[:, 0]), local[:, 1]])
    cap = CAP * edge.R0_guess
    scored = []
    for iw in range(len(library.ws)):
        for ik in range(len(library.ks)):
            if not library.success[iw, ik]:
                continue
            prof = library.profiles[iw, ik]
            step = max(len(prof) // 60, 1)
            prof = extended(np.vstack([prof[::step], prof[-1:]]))
            for R0 in {edge.apex / max(float(prof[-1, 1]), 1e-9), edge.R0_guess}:
                d = np.minimum(curve_distance(folded / R0, prof) * R0, cap)
                scored.append((float(np.sum((ww * d) ** 2)), iw, ik, R0))
    scored.sort()
    out, taken = [], []
    for cost, iw, ik, R0 in scored:
        if any(abs(iw - a) <= 1 and abs(ik - b) <= 1 for a, b in taken):
            continue
        taken.append((iw, ik))
        out.append((float(library.ks[ik]), float(library.ws[iw]), float(R0)))
        if len(out) == count:
            break
    return out
