"""A field of view: the glass line across the frame and every object standing on it.

Room: *measurement* (images).  A microscope's field shows several spheres on one
glass, some cut by the frame's border, dust, a neighbour touching another.  The
pixel work is :mod:`~xec_nlp.measure.read.segment`'s (the dark phase, its outline);
here the frame is read as a whole:

1. *Orientation.*  The glass is brought to the bottom (a glass along a side border
   by :func:`~xec_nlp.measure.read.segment.quarter_turns`, one along the top by half a turn;
   when no band is found so, or none with a sphere to fit, a quarter turn each way is
   tried: a tilted side glass that leaves the frame through a corner).
2. *One glass line for the frame.*  The dark component along the bottom border is
   the glass with every sphere on it (with what it encloses that is not air, the air
   being the bright pieces that reach the top border: bright streaks through the band
   belong to it); its upper envelope, column by column, is the
   glass where no sphere stands and bumps where one does.  A line through two
   envelope columns, within ``max_tilt_deg``, is scored by the columns it passes
   within 2 px of, less twice the columns whose envelope lies below it (glass has
   nothing under its top); the best is refined by least squares on those columns, then
   on the sub-pixel outline of the glass far from every object (its scatter there is
   the noise of the frame's edge).
3. *Objects.*  The dark phase more than 2 px above the line, with the edges darker
   than the air around them read at their own level there (the glass band and its blur
   not counted: a faint rim reaches down to the glass), falls apart into one
   piece per object.  Pieces lower than :data:`SPECK_HEIGHT_PX` (or 5 % of the
   tallest), and pieces in the air no taller than that, are dust, and their outline is
   left out of every sphere's edge.  Each
   other piece is an object: *cut* when it reaches the left or right border, the
   bottom one (the glass runs out of the frame under it) or the top one over more than
   half its width, *touching a neighbour* when its outline has two tops or its foot
   meets the next object's, *not on the glass* when its lowest point is more than 4 px
   above the line; these are reported, never fitted.  A top clipped over less than
   half the object's width is fitted on the edge that is seen, with a warning.
   When the tallest whole object is a rim around an inside as bright as the air (a
   transparent sphere), every object is closed against the glass band and filled, and
   the outline is traced at each edge's own level (:mod:`~xec_nlp.measure.read.outline`).
4. *Each sphere's edge* is the frame's outline between the midpoints to its
   neighbours (at most its own width beyond its foot), levelled on the frame's line
   (:func:`~xec_nlp.measure.edge.levelled.level_on_line`).

Fitting the objects is :mod:`~xec_nlp.measure.fit.field`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import pixels as px
from .edges import EDGE_SIGMAS, EDGE_STEP, air_noise, edge_levels, is_rim
from .objects import (  # noqa: F401
    FLOATING_PX,
    SPECK_HEIGHT_PX,
    TOUCH_PX,
    FieldObject,
    _objects,
    _territories,
)
from .outline import (
    SKIRT_PX,
    closed_on_glass,
    refined_line,
    rim_outline,
    standing,
    without_glass_blur,
    without_specks,
)
from .segment import (
    _skimage,
    consensus_line,
    contour_points,
    fill_holes,
    phases,
    quarter_turns,
    smoothed,
    sphere_level,
)


@dataclass
class Field:
    """A field of view read as a whole (the turned frame: glass at the bottom).

    Attributes
    ----------
    g : numpy.ndarray
        The smoothed, illumination-corrected grey image.
    rotation : int
        Quarter turns (``numpy.rot90``'s ``k``) given to the image.
    line : tuple
        The glass line ``row = slope * column + intercept`` [px].
    noise_px : float
        Scatter of the glass outline about the line, far from the objects [px].
    outline : numpy.ndarray
        ``(N, 2)`` sub-pixel outline ``(row, column)`` of the glass and everything on it.
    objects : list of FieldObject
        Left to right.
    level, levels, inverted :
        The outline level, the air's and the spheres' grey, whether the image was
        bright objects on dark air.
    specks : int
        Dust pieces left out.
    shape : tuple
        Rows and columns of the turned frame (``g`` may be dropped to save memory).
    first_phases : tuple or None
        ``(quarter turns, segment.phases output, traced, image)`` of the view before a half turn
        (the segmentation a single-sphere fit of the same image reuses); ``traced`` is
        ``(object mask, outline level, object grey, outline)`` when the glass component is
        the largest dark one (then :func:`~xec_nlp.measure.read.segment.segment` would trace
        the same), else None.
    banded : bool
        Whether the glass band holds bright layers a single view's segmentation leaves
        out (streaks reaching the side borders: the band falls apart into layers there);
        such a view is read as a field even with one sphere in it.
    turns : int
        The quarter turns read off the borders, before any half turn (``rotation``'s
        part that :func:`read_field` takes from a previous frame).
    """

    g: np.ndarray
    rotation: int
    line: tuple
    noise_px: float
    outline: np.ndarray
    objects: list
    level: float
    levels: tuple
    inverted: bool
    specks: int = 0
    warnings: list = field(default_factory=list)
    shape: tuple = ()
    first_phases: tuple | None = field(default=None, repr=False)
    banded: bool = False
    turns: int = 0

    def glass_row(self, col):
        slope, icpt = self.line
        return slope * np.asarray(col, dtype=float) + icpt

    def original_px(self, col, row) -> tuple:
        """``(column, row)`` of a turned-frame point in the image as given."""
        return original_px(col, row, self.rotation, self.shape)


def original_px(col, row, rotation, shape) -> tuple:
    """``(column, row)`` in the image as given of a point of the image turned by
    ``numpy.rot90(image, rotation)``, whose shape is ``shape``."""
    rows, cols = shape
    k = rotation % 4
    if k == 0:
        return float(col), float(row)
    if k == 1:                         # rot90(k=1) takes (r, c) of the original to (C-1-c, r)
        return float(rows - 1 - row), float(col)
    if k == 2:
        return float(cols - 1 - col), float(rows - 1 - row)
    return float(row), float(cols - 1 - col)


def _envelope(glass):
    """Row of the glass component's top in each column (NaN where it has none)."""
    has = glass.any(axis=0)
    top = np.argmax(glass, axis=0).astype(float)
    top[~has] = np.nan
    return top


def read_field(img, *, inverted=None, max_tilt_deg=8.0, rng=0, known=None) -> Field:
    """The glass line and the objects of a field of view (module docs); ``img`` is
    :func:`~xec_nlp.measure.read.segment.load_image`'s output.

    A glass along a side border that leaves the frame (tilted, through a corner) leaves
    that border partly air, and :func:`~xec_nlp.measure.read.segment.quarter_turns` sees no
    side glass; when no glass band is found at the bottom or the top, or the one found
    there has no sphere to fit on it (a sphere cut by the bottom border read as glass),
    the view is read turned by a quarter each way, and taken so if that shows a sphere
    to fit.  ``known``: ``(inverted, quarter turns)`` read off the previous frame of the
    same recording (``Field.inverted``, ``Field.turns``), taken instead of reading them
    again (``inverted`` given wins)."""
    decided, turns = known if known is not None else (None, None)
    decided = inverted if inverted is not None else decided
    seen = smoothed(img) if turns is None or decided is None else None
    if turns is None:
        turns = quarter_turns(img, seen)
    if seen is None and turns == 0:
        seen = (px.smooth(img), None)        # (no decision left that needs its threshold)
    try:
        fld, failure = _read_turned(img, turns, decided, max_tilt_deg, rng,
                                    seen if turns == 0 else None), None
    except ValueError as err:
        if turns or "no glass band" not in str(err):
            raise
        fld, failure = None, err
    if turns == 0 and (fld is None or all(o.refusal for o in fld.objects)):
        for side in (1, 3):
            try:
                other = _read_turned(img, side, inverted, max_tilt_deg, rng)
            except ValueError:
                continue
            if any(o.refusal is None for o in other.objects):
                return other
    if fld is None:
        raise failure
    return fld


def _read_turned(img, turns, inverted, max_tilt_deg, rng, smooth=None) -> Field:
    """:func:`read_field` with the image given ``turns`` quarter turns (half a turn more
    when the glass is then along the top); ``smooth``: the turned view's
    :func:`~xec_nlp.measure.read.segment.smoothed`, when computed already."""
    ski = _skimage()
    quarter = turns
    view = np.rot90(img, turns) if turns else img
    seen = phases(view, inverted, smooth)
    g, mask, inv, needle, air, dark = seen
    first = (turns, seen, None, img)
    depth = max(2, mask.shape[0] // 100)
    half_turned = mask[:depth].mean() > mask[-depth:].mean()     # the glass along the top
    if half_turned:
        turns = (turns + 2) % 4
        view = np.rot90(img, turns)
        turned = phases(view, inv)
        g, mask, inv, needle, air, dark = turned
    rows, cols = mask.shape
    found = px.pieces(mask)
    bottom = px.bottom_counts(found, mask.shape, depth)
    bottom[0] = 0
    if bottom.max() < 0.5 * depth * cols:
        raise ValueError("no glass band along the bottom of the view (nor along another border)")
    glass = fill_holes(px.whole(found, mask.shape, np.arange(bottom.size) == np.argmax(bottom)))
    # the air: the bright pieces that reach the top border (streaks through the glass band
    # reach the side borders only, a lensing spot or a pocket no border: neither is air)
    open_air = px.reached_from_top(~mask, connectivity=2)
    banded = bool((~open_air[:, [0, -1]] & ~mask[:, [0, -1]]).any())   # bright streaks in it
    if banded:
        solid = ski.measure.label(~open_air)
        glass = solid == np.bincount(solid[glass]).argmax()
    line = consensus_line(np.arange(cols, dtype=float), _envelope(glass),
                          math.radians(max_tilt_deg), np.random.default_rng(rng))
    rr = np.arange(rows)[:, None]
    glass_rows = (line[0] * np.arange(cols) + line[1])[None, :]
    # a faint rim's own level near the glass (the glass band's darker grey not counted):
    # the rim reaches down to the glass and closes the sphere's inside against it
    air_mask = ~mask & open_air
    noise = air_noise(g, air_mask if air_mask.any() else ~mask, floor=EDGE_STEP * air / EDGE_SIGMAS)
    clear = np.abs(_envelope(glass) - glass_rows[0]) <= 1.5         # the plain glass
    gs = without_glass_blur(g, line, clear, air)
    lifted = rr < glass_rows - SKIRT_PX
    own, significant = edge_levels(gs, air, noise, exclude=~lifted, where=lifted & ~mask,
                                   dark_only=True)
    edged = mask | (significant & (gs < own))
    # edges join the dark phase unless that finds fewer whole objects: a thin rim's sphere
    # needs them, a photograph's drop (haze, needle) they cut into pieces (all were refused)
    plain = _objects(fill_holes(mask) & (rr < glass_rows - 2.0), line, glass)
    with_edges = _objects(fill_holes(edged) & (rr < glass_rows - 2.0), line, glass)
    if sum(o.refusal is None for o in with_edges[0]) >= sum(o.refusal is None for o in plain[0]):
        mask, (objects, specks, pieces) = edged, with_edges
    else:
        objects, specks, pieces = plain
    whole = [o for o in objects if o.refusal is None] or objects
    tallest = max(whole, key=lambda o: o.height_px, default=None)
    closed = closed_on_glass(mask, line, objects, pieces)
    rim = tallest is not None and is_rim(g, standing(closed, line, pieces, tallest.piece), air)
    if rim:
        # rims around insides as bright as the air: each closed against the glass band,
        # every edge traced at its own level, the glass's grey as the dark one (no
        # grey-glass shift: the glass is traced at its own step)
        glass, outline, dark = rim_outline(g, gs, closed, line, air, noise)
        level = 0.5 * (air + dark)
    else:
        level, dark = sphere_level(g, glass, air, dark)
        outline = contour_points(g, glass, level)
    sizes = found[3].copy()
    sizes[0] = 0
    if not half_turned and not banded and np.argmax(sizes) == np.argmax(bottom):
        first = (turns, seen, (glass, level, dark, outline), img)  # as a single view reads it
    elif rim and not banded:    # a rim's outline, closed and traced here, in the turned view
        first = (turns, turned if half_turned else seen, (glass, level, dark, outline), img)
    line, sigma = refined_line(outline, line, [(o.columns[0], o.columns[1],
                                            6.0)
                                           for o in objects], cols)
    outline = without_specks(outline, line, specks)
    fld = Field(g=g, rotation=turns, line=line, noise_px=sigma, outline=outline, objects=objects,
                level=level, levels=(air, dark), inverted=inv, specks=len(specks), shape=g.shape,
                first_phases=first, banded=banded, turns=quarter)
    if needle:
        fld.warnings.append("a needle or pipette reaching down from the top border was cut off")
    if specks:
        fld.warnings.append(f"{len(specks)} speck(s) of dust on the glass or in the air left out")
    if turns:
        fld.warnings.append(f"the view was turned by {90 * (turns if turns != 3 else -1)} degrees "
                            "to bring the glass to the bottom")
    _territories(objects, cols)
    return fld


def object_points(fld: Field, obj: FieldObject) -> np.ndarray:
    """The frame's outline points ``(row, column)`` in ``obj``'s territory."""
    c = fld.outline[:, 1]
    lo, hi = obj.territory
    return fld.outline[(c >= lo) & (c <= hi)]
