"""Where a fit starts: the library nodes nearest to the edge, at the edge's own scale.

Room: *measurement* (one fit).  Each solved profile of a
:class:`~xec_nlp.measure.fit.library.ProfileLibrary` is laid over the edge at two scales,
its apex on the measured apex and its volume that of the measured cap
(``LevelledEdge.R0_guess``), and scored by the length-weighted squared distance of
(a subset of) the points to it, each distance capped at 5 % of the *edge's* R0 so that
strays and a clipped top do not vote (a cap relative to each node's own R0 favoured
the smallest nodes, and a clipped apex then started a fit in the library's corner).
:func:`library_starts` returns the best few nodes at their best scale; the fit tries
the next ones when the first ends badly (:mod:`~xec_nlp.measure.fit.profile`).  All nodes are
scored in blocks, on their profiles resampled to :data:`NODE_POINTS` points: first on
every fourth edge point, then the best tenth (at least :data:`KEEP`) on all of them.
"""

from __future__ import annotations

import numpy as np

from .objective import SUBSTRATE_REACH, to_model_frame

#: distances are capped at this fraction of the edge's R0 in the score
CAP = 0.05
#: points of each node's profile in the score, and edge points scored
NODE_POINTS = 48
#: ... in the rough pass over every node (chords of 1/24 of the profile depart from it by
#: a sagitta under 0.004 R0, a tenth of the distance cap)
ROUGH_NODE_POINTS = 24
EDGE_POINTS = 200
BLOCK = 16
#: at least this many (node, scale) pairs are scored on all points after the rough pass
KEEP = 24


def _distances(points, curves):
    """Distance of each point to each curve: ``points`` ``(C, N, 2)``, ``curves``
    ``(C, M, 2)`` -> ``(C, N)`` (batched matrix products, as
    :func:`~xec_nlp.measure.fit.objective.project`: no ``(C, N, M, 2)`` temporaries)."""
    a, ab = curves[:, :-1], np.diff(curves, axis=1)                    # (C, M-1, 2)
    ab2 = np.maximum(np.sum(ab * ab, axis=2), 1e-300)[:, None, :]       # (C, 1, M-1)
    dot = points @ ab.transpose(0, 2, 1) - np.sum(a * ab, axis=2)[:, None, :]
    pa2 = (np.sum(points**2, axis=2)[:, :, None] - 2.0 * points @ a.transpose(0, 2, 1)
           + np.sum(a * a, axis=2)[:, None, :])
    t = np.clip(dot / ab2, 0.0, 1.0)
    d2 = pa2 - 2.0 * t * dot + t * t * ab2
    return np.sqrt(np.maximum(d2.min(axis=2), 0.0))


def _scores(candidates, prof, folded, ww, cap):
    """Capped, weighted squared distances of the points to each ``(node, R0)``."""
    out = []
    for c0 in range(0, len(candidates), BLOCK):          # blocks of nodes: cache-sized arrays
        block = candidates[c0:c0 + BLOCK]
        c = np.array([i for i, _ in block])
        R0 = np.array([r for _, r in block])
        d = np.minimum(_distances(folded[None] / R0[:, None, None], prof[c]) * R0[:, None], cap)
        out.extend(np.sum((ww[None] * d) ** 2, axis=1))
    return out


def _with_glass(curves, nodes):
    """The nodes' resampled profiles ``(C, m + 1, 2)``, each led by the glass."""
    prof = np.array([curves[iw, ik] for iw, ik in nodes])              # (C, m, 2)
    glass = prof[:, :1] + np.array([SUBSTRATE_REACH, 0.0])
    return np.concatenate([glass, prof], axis=1)


def library_starts(edge, library, sq_w, count=3, max_points=EDGE_POINTS) -> list:
    """The ``count`` best ``(k, w, R0)`` starts, best first, from distinct nodes
    that are not grid neighbours of a better one."""
    pts, ww = edge.points, sq_w
    if len(pts) > max_points:
        idx = np.linspace(0, len(pts) - 1, max_points).astype(int)
        pts, ww = pts[idx], ww[idx]
    local = to_model_frame(pts, np.array([0.0, 0.0, 0.0, edge.axis, 0.0, 0.0]))
    folded = np.column_stack([np.abs(local[:, 0]), local[:, 1]])
    nodes = [(iw, ik) for iw in range(len(library.ws)) for ik in range(len(library.ks))
             if library.success[iw, ik]]
    if not nodes:
        raise ValueError("the profile library has no solved node to start from")
    prof, rough_prof = (_with_glass(library.curves(m), nodes) for m in (NODE_POINTS,
                                                                        ROUGH_NODE_POINTS))
    cap = CAP * edge.R0_guess
    scales = (edge.apex / np.maximum(prof[:, -1, 1], 1e-9), np.full(len(nodes), edge.R0_guess))
    candidates = [(c, float(R0[c])) for R0 in scales for c in range(len(nodes))]
    # every node at both scales on every fourth point (and its coarser curve), then the
    # best tenth on all of them
    rough = _scores(candidates, rough_prof, folded[::4], ww[::4], cap)
    best = sorted(range(len(rough)), key=rough.__getitem__)[:max(KEEP, len(rough) // 10)]
    fine = [candidates[i] for i in best]
    scored = sorted(zip(_scores(fine, prof, folded, ww, cap), [c for c, _ in fine],
                        [R0 for _, R0 in fine]))
    out, taken = [], []
    for cost, c, R0 in scored:
        iw, ik = nodes[c]
        if any(abs(iw - a) <= 1 and abs(ik - b) <= 1 for a, b in taken):
            continue
        taken.append((iw, ik))
        out.append((float(library.ks[ik]), float(library.ws[iw]), float(R0)))
        if len(out) == count:
            break
    return out
