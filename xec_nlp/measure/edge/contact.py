"""Contact angles of a levelled side-view edge.  Room: *measurement* (images).

On either side, a circle fitted to the edge within a quarter of the base width
of the contact point, intersected with the glass line, the angle measured inside
the object (:func:`contact_angles`); :func:`~xec_nlp.measure.edge.edge_map.edges_from_image`
also reports their change for a one-pixel shift of the glass line.  Reads a
:class:`~xec_nlp.measure.edge.levelled.LevelledEdge` only: no pixels, no model.
"""

from __future__ import annotations

import math

import numpy as np

from .levelled import LevelledEdge, connected_components
from .substrate import circle_fit, kdtree


def side_angle(edge: LevelledEdge, sign, floor, shift=0.0):
    """Contact point and angle [deg] on one side (sign -1 left, +1 right) with
    the glass line moved up by ``shift``; ``floor`` is the lowest height
    above the glass that counts as object (a pixel or two)."""
    p = edge.points - np.array([0.0, shift])
    zmin = max(3.0 * edge.noise, floor)
    zmax = zmin + 0.3 * edge.apex
    p = p[((p[:, 0] - edge.axis) * sign > 0) & (p[:, 1] > zmin) & (p[:, 1] < zmax)]
    if len(p) < 6:
        return (math.nan, math.nan), math.nan
    # the object's own outline: the connected piece that reaches up into the
    # body (bumps of a ragged glass edge above zmin are pieces of their own)
    spacing = float(np.median(kdtree(p).query(p, k=2)[0][:, 1]))
    labels = connected_components(p, 4.0 * max(spacing, floor))
    p = p[labels == labels[np.argmax(p[:, 1])]]
    low = p[p[:, 1] < zmin + 0.1 * edge.apex]
    if len(low) < 3:
        return (math.nan, math.nan), math.nan
    xc = float(low[np.argmax((low[:, 0] - edge.axis) * sign), 0])
    reach = 0.5 * abs(xc - edge.axis)           # a quarter of the base width
    local = p[np.hypot(p[:, 0] - xc, p[:, 1]) < reach]
    if len(local) < 6:
        return (xc, 0.0), math.nan
    cx, cz, r = circle_fit(local[:, 0], local[:, 1])
    if r <= abs(cz):   # the circle does not reach the glass: a point contact
        return (cx, 0.0), 180.0
    roots = cx + np.array([-1.0, 1.0]) * math.sqrt(r * r - cz * cz)
    x0 = float(roots[np.argmin(np.abs(roots - xc))])
    # tangent of the circle at (x0, 0), pointing up along the edge
    tx, tz = cz, x0 - cx
    if tz < 0:
        tx, tz = -tx, -tz
    return (x0, 0.0), math.degrees(math.atan2(tz, -sign * tx))


def contact_angles(edge: LevelledEdge, floor=1.0):
    """Left and right contact points (levelled frame) and angles [deg]."""
    out = [side_angle(edge, s, floor) for s in (-1, 1)]
    return tuple(o[0] for o in out), tuple(o[1] for o in out)

