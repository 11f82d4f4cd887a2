"""The objects of a field of view: the pieces of its dark phase above the glass line.

Room: *measurement* (images).  Step 3 of :mod:`~xec_nlp.measure.read.field`: each piece
is an object, or dust; an object is cut by a border, touching a neighbour, not on the
glass, or a sphere to fit; and each gets its territory of the frame's outline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import pixels as px
from .segment import _skimage

#: pieces of the dark phase above the glass lower than this [px] (or than 5 % of the
#: tallest object) are dust; a sphere that small (R0 of 4 px) holds no shape to fit
SPECK_HEIGHT_PX = 8.0
#: an object whose lowest point is this far above the glass line [px] does not stand on it
FLOATING_PX = 4.0
#: feet of two objects closer than this [px] at 2 px above the glass touch
TOUCH_PX = 3.0


@dataclass
class FieldObject:
    """One object on (or above) the glass of a field of view.

    Attributes
    ----------
    columns : tuple of int
        First and last column of its footprint 2 px above the glass (turned frame).
    territory : tuple of int
        The columns of the frame's outline that belong to it.
    apex_px : tuple of float
        ``(column, row)`` of its highest point (turned frame).
    height_px : float
        Height of its top above the glass line [px].
    refusal : str or None
        Why it is not fitted (cut by a border, touching a neighbour, not on the
        glass); None for a sphere to fit.
    warnings : list of str
    piece : int
        Its label among the pieces above the glass (the reading's own bookkeeping).
    """

    columns: tuple
    territory: tuple = (0, 0)
    apex_px: tuple = (math.nan, math.nan)
    height_px: float = 0.0
    refusal: str | None = None
    warnings: list = field(default_factory=list)
    piece: int = field(default=0, repr=False)


def _two_tops(heights):
    """Whether an object's height profile has two tops (two objects merged): a dip
    between higher columns on both sides of it, deeper than 5 px and 15 % of the height
    (the smaller top's prominence)."""
    h = np.convolve(heights, np.ones(5) / 5, mode="same")
    dip = np.minimum(np.maximum.accumulate(h), np.maximum.accumulate(h[::-1])[::-1]) - h
    return float(dip.max()) > max(5.0, 0.15 * float(h.max()))


def _objects(above, line, glass):
    """The objects above the glass (module docs, step 3) and the specks' columns."""
    ski = _skimage()
    rows, cols = above.shape
    held = px.pieces(above)
    labels, a = held[0], held[1]
    if held[2]:                                 # (filled bottom rows: the whole frame)
        labels, a = px.full_labels(held, above.shape), 0
    found = []
    for region in ski.measure.regionprops(labels) if labels.size else []:
        r0, c0, r1, c1 = region.bbox
        r0, r1 = r0 + a, r1 + a
        coords = region.coords + np.array([a, 0])
        rr, cc = coords[:, 0], coords[:, 1]
        lift = line[0] * cc + line[1] - rr                  # height of each pixel above the glass
        found.append((c0, c1 - 1, float(lift.max()), float(lift.min()), (coords, r1, region.label), r0))
    tallest = max((f[2] for f in found), default=0.0)
    objects, specks = [], []
    for c0, c1, height, lowest, region, r0 in sorted(found, key=lambda f: f[0]):
        small = max(SPECK_HEIGHT_PX, 0.05 * tallest)
        if height < small:
            specks.append((int(c0), int(c1 - 1)))
            continue
        coords, r1, label = region
        if lowest > FLOATING_PX and height - lowest < small:      # dirt floating in the air
            specks.append((int(c0), int(c1 - 1), int(r0), int(r1 - 1)))
            continue
        rr, cc = coords[:, 0], coords[:, 1]
        top = int(np.argmin(rr))
        obj = FieldObject(columns=(int(c0), int(c1)), apex_px=(float(cc[top]), float(rr[top])),
                          height_px=height, piece=int(label))
        heights = np.zeros(c1 - c0 + 1)
        np.maximum.at(heights, cc - c0, line[0] * cc + line[1] - rr)
        chord = int((rr == 0).sum())
        if c0 <= 1 or c1 >= cols - 2:
            obj.refusal = f"cut by the {'left' if c0 <= 1 else 'right'} border of the view: not whole"
        elif rr.max() >= rows - 2:
            obj.refusal = ("cut by the bottom border of the view: where it meets the glass is "
                           "out of the frame")
        elif chord > 0.5 * (c1 - c0 + 1):
            obj.refusal = (f"cut by the top border over {chord} px of its {c1 - c0 + 1} px width: "
                           "too little of it is seen")
        elif lowest > FLOATING_PX:
            obj.refusal = (f"not standing on the glass: its lowest point is {lowest:.0f} px above "
                           "the glass line")
        elif _two_tops(heights):
            obj.refusal = "touching a neighbour: two objects merged into one outline"
        elif chord:
            obj.warnings.append(f"its top is clipped by the top border over {chord} px: fitted "
                                "on the edge that is seen")
        objects.append(obj)
    for left, right in zip(objects[:-1], objects[1:]):
        if right.columns[0] - left.columns[1] < TOUCH_PX:
            for o in (left, right):
                o.refusal = o.refusal or "touching a neighbour at the glass: their feet meet"
    return objects, specks, px.full_labels(held, above.shape)


def _territories(objects, cols):
    """Each object's columns of the outline: to the midpoints between it and its
    neighbours, at most its own width beyond its foot."""
    for i, o in enumerate(objects):
        c0, c1 = o.columns
        width = c1 - c0 + 1
        lo = 0 if i == 0 else 0.5 * (objects[i - 1].columns[1] + c0)
        hi = cols - 1 if i == len(objects) - 1 else 0.5 * (c1 + objects[i + 1].columns[0])
        o.territory = (int(max(lo, c0 - width)), int(min(hi, c1 + width)))
