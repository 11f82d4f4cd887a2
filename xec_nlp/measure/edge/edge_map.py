"""One side view: its edge map (glass line, contact angles) and the fit of the model to it.

Room: *measurement* (images).  Input: a brightfield side view (glass and
sphere dark on bright air, or inverted), as a 2-D or colour array or a file
(PNG, TIFF, BMP, JPEG; 8 or 16 bit).  The pixel work (segmentation and the
sub-pixel outline, the only use of scikit-image) is :mod:`~xec_nlp.measure.read.segment`;
:func:`edges_from_image` levels that outline with
:func:`xec_nlp.measure.edge.levelled.level_edge` (which keeps only the edge above the
highest flat line: the glass's top, not its lower edge or a reflection inside
it), measures the contact angles (:mod:`~xec_nlp.measure.edge.contact`) and returns
an :class:`EdgeMap` in the length unit of ``pixel_size`` with ``z`` up;
:func:`fit_image` fits the model to it.

The outline is the iso-contour half-way between air and the *sphere's* grey.
Moving the points to the maximum of the gradient magnitude instead (for all
points, or for the glass's only) was measured on rendered views and biased
stiff spheres (k = 150: w +0.04 to +0.05, k = 60: -0.05) where the iso-contour
is within 0.02; a grey glass with the sphere's reflection in it remains the
case the iso-contour gets wrong: the fit moves such a glass's points to its
own step (:mod:`xec_nlp.measure.edge.glass`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ..read.outline import outline_points
from ..read.segment import load_image, quarter_turns, segment
from .contact import contact_angles, side_angle
from .glass import glass_shift
from .levelled import LevelledEdge, level_edge


@dataclass
class EdgeMap:
    """Edges of one side view (lengths in the unit of ``pixel_size``, z up).

    Attributes
    ----------
    points : numpy.ndarray
        ``(N, 2)`` sub-pixel edge points ``(x, z)`` of the object and glass
        outline, ``x = column * pixel_size``, ``z = (rows - 1 - row) * pixel_size``.
    pixel_size : float
    shape : tuple
        Image shape (rows, columns).
    substrate : tuple or None
        Glass line ``z = slope * x + intercept`` (None when none was found).
    contact_points : tuple
        Left and right contact points ``(x, z)`` (NaN when not found).
    contact_angles : tuple
        Left and right contact angles [deg], measured inside the object.
    angle_per_px : tuple
        Change of each angle when the glass line moves up by one pixel [deg].
    inverted : bool
        Whether the image was bright object on dark air.
    edge : LevelledEdge or None
        The levelled edge, ready for :func:`~xec_nlp.measure.fit.profile.fit_profile`.
    warnings : list of str
        Reasons to doubt the result; empty when all is well.
    glass_shift : numpy.ndarray or None
        How far a grey glass's true edge lies above its traced one at each
        point of ``edge`` (0 where the glass is as dark as the sphere), see
        :func:`~xec_nlp.measure.edge.glass.glass_shift`; the fit of :func:`fit_image` moves the glass points
        by it, the edge map does not.
    rotation : int
        Quarter turns (``numpy.rot90``'s ``k``) the image was given before its edges were
        traced (a glass along a side border is brought to the bottom); ``shape`` and the
        pixel coordinates are those of the turned image.
    """

    points: np.ndarray
    pixel_size: float
    shape: tuple
    substrate: tuple | None
    contact_points: tuple
    contact_angles: tuple
    angle_per_px: tuple
    inverted: bool
    edge: LevelledEdge | None = field(repr=False)
    warnings: list = field(default_factory=list)
    glass_shift: np.ndarray | None = field(default=None, repr=False)
    rotation: int = 0

    def to_pixels(self, points: np.ndarray) -> np.ndarray:
        """``(x, z)`` in length units -> ``(column, row)`` pixel coordinates."""
        return pixel_points(points, self.shape[0], self.pixel_size)



def edges_from_image(image, pixel_size=1.0, *, inverted=None, z_down=False, max_tilt_deg=8.0,
                     _phases=None) -> EdgeMap:
    """Edge map of a side view; see the module docs.

    A glass along the left or right border is turned to the bottom first
    (:func:`~xec_nlp.measure.read.segment.quarter_turns`; ``EdgeMap.rotation`` says how).
    ``_phases`` (private): ``(turns, phases, traced[, image])`` of this image computed
    already (by :func:`~xec_nlp.measure.read.field.read_field`, ``Field.first_phases``), not
    to read, segment and trace it twice.

    Parameters
    ----------
    image : array_like or path
    pixel_size : float
        Length of one pixel in the unit wanted (for example um); 1 gives pixels.
    inverted : bool, optional
        Bright object on dark air; default: detected from the top rows.
    z_down : bool or None
        ``False`` (default): the object sits on the glass, above it in the
        image; ``True``: it hangs under it; ``None``: detect it from the edge,
        and where the texture of a grey glass band outweighs the sphere's edge, from
        the side of the glass line the air is on (:func:`air_side`).
    max_tilt_deg : float
        The largest tilt of the glass line accepted [degrees].

    Returns
    -------
    EdgeMap
    """
    positive_length("pixel_size", pixel_size)
    pixel_size = float(pixel_size)
    # (the image as read_field was given it, when it comes with its phases)
    img = _phases[3] if _phases is not None and len(_phases) > 3 else load_image(image)
    turns = quarter_turns(img) if _phases is None else _phases[0]
    img = np.rot90(img, turns) if turns else img
    warnings = image_warnings(img)
    known, traced = (None, None) if _phases is None else _phases[1:3]
    if traced is None:
        g, obj, level, inv, needle, air_level, dark_level = segment(img, inverted, known)
    else:
        g, _, inv, needle, air_level, _ = known
        obj, level, dark_level, outline = traced
    if air_level - dark_level < 0.15 * air_level:
        warnings.append("low contrast between object and air")
    if turns:
        side = {1: "left", 2: "top", 3: "right"}[turns % 4]
        warnings.append(f"the glass runs along the {side} border: the view is turned by "
                        f"{180 if turns % 4 == 2 else 90} degrees to bring it to the bottom")
    pts = frame_points(outline_points(g, obj, level, air_level) if traced is None else outline,
                       img.shape[0], pixel_size)
    if obj[0].any() and not needle:
        warnings.append(f"the object is clipped by the top border over {int(obj[0].sum())} px: "
                        "fitted on the edge that is seen")
    try:
        edge = level_edge(pts[:, 0], pts[:, 1], z_down=z_down, max_tilt_deg=max_tilt_deg)
        if z_down is None:
            edge = _on_the_air_side(edge, g, pts, pixel_size, max_tilt_deg)
    except ValueError as err:
        warnings.append(f"no flat substrate: {err}")
        nan2 = (math.nan, math.nan)
        return EdgeMap(points=pts, pixel_size=float(pixel_size), shape=img.shape, substrate=None,
                       contact_points=(nan2, nan2), contact_angles=nan2, angle_per_px=nan2,
                       inverted=inv, edge=None, warnings=warnings, rotation=turns)
    if needle:
        warnings.append("a needle or pipette reaching down from the top border was cut off")
    return edge_map(g, pts, edge, level, (air_level, dark_level), pixel_size, inv, warnings,
                    rotation=turns)


#: the air beside the glass is brighter than the glass under its top by this much (grey of
#: the air 1) where the image, not the edge, tells which side of the line the sphere is on
AIR_STEP = 0.25


def air_side(g, edge, pixel_size):
    """Which side of ``edge``'s glass line the air is on, read off the grey image ``g`` (air
    1, bright): ``False`` above it (a sphere standing on the glass), ``True`` below (hanging
    under it), ``None`` when the grey 4-12 px either side of the line, beside the sphere,
    differs by less than :data:`AIR_STEP`."""
    rows, cols = g.shape
    reach = 1.5 * edge.cap_radius
    ends = edge.to_input_frame(np.array([[edge.axis - reach, 0.0], [edge.axis + reach, 0.0]]))
    (c0, r0), (c1, r1) = pixel_points(ends, rows, pixel_size)
    c = np.arange(0, cols, 2)
    c = c[(c < min(c0, c1)) | (c > max(c0, c1))]
    if c.size < 5 or c1 == c0:
        return None
    line = r0 + (r1 - r0) * (c - c0) / (c1 - c0)
    grey = []
    for sign in (-1, 1):              # above the line (rows up), then below it
        r = np.rint(line[:, None] + sign * np.arange(4, 13)[None, :]).astype(int)
        ok = (r >= 0) & (r < rows)
        grey.append(float(np.median(g[r[ok], np.broadcast_to(c[:, None], r.shape)[ok]]))
                    if ok.any() else math.nan)
    above, below = grey
    if not (abs(above - below) >= AIR_STEP):
        return None
    return bool(below > above)


def _on_the_air_side(edge, g, pts, pixel_size, max_tilt_deg):
    """``edge``, levelled with the side the sphere is on detected from the edge's own length
    (which the texture of a grey glass band can outweigh: pyDSA's photograph was read as a
    drop hanging into its band), unless the image does not confirm that side and does
    confirm the other (:func:`air_side` of each levelling)."""
    if air_side(g, edge, pixel_size) == edge.z_down:
        return edge
    try:
        other = level_edge(pts[:, 0], pts[:, 1], z_down=not edge.z_down, max_tilt_deg=max_tilt_deg)
    except ValueError:
        return edge
    return other if air_side(g, other, pixel_size) == other.z_down else edge


def image_warnings(img) -> list:
    """Warnings about the image as a whole (saturation)."""
    saturated = float(np.mean(img >= 0.999))
    return [f"{100 * saturated:.0f} % of the pixels are saturated"] if saturated > 0.9 else []


def frame_points(rc, rows, pixel_size) -> np.ndarray:
    """(row, col) pixel points -> ``(x, z)`` lengths, z up from the bottom row."""
    return np.column_stack([rc[:, 1] * pixel_size, (rows - 1 - rc[:, 0]) * pixel_size])


def pixel_points(points, rows, pixel_size) -> np.ndarray:
    """``(x, z)`` lengths, z up from the bottom row -> ``(column, row)`` pixels (the
    inverse of :func:`frame_points`)."""
    return np.column_stack([points[:, 0] / pixel_size, rows - 1 - points[:, 1] / pixel_size])


def edge_map(g, pts, edge, level, levels, pixel_size, inverted, warnings, rotation=0,
             line_given=False) -> EdgeMap:
    """The :class:`EdgeMap` of a levelled edge: its glass line, contact angles and grey-glass
    shift (``g``: the grey image; ``levels``: the air's and the sphere's grey;
    ``line_given``: the glass line was fitted to a whole field's glass, not to this edge's)."""
    air_level, dark_level = levels
    warnings = list(warnings) + list(edge.warnings)
    shift = glass_shift(g, edge, level, pixel_size, dark_level, air_level)
    (cl, cr), angles = contact_angles(edge, 1.5 * pixel_size)
    shifted = [side_angle(edge, s, 1.5 * pixel_size, shift=pixel_size)[1] for s in (-1, 1)]
    per_px = tuple(b - a for a, b in zip(angles, shifted))
    contact = tuple(tuple(edge.to_input_frame(np.array([c]))[0]) for c in (cl, cr))
    slope = math.tan(edge.tilt) * (-1 if edge.z_down else 1)
    z_at0 = edge.to_input_frame(np.array([[0.0, 0.0]]))[0]
    substrate = (slope, float(z_at0[1] - slope * z_at0[0]))
    gl = edge.on_substrate & (np.abs(edge.points[:, 0] - edge.axis) > edge.cap_radius)
    if not line_given and edge.weights[gl].sum() < 0.5 * edge.cap_radius:
        warnings.append("no flat substrate seen beside the object: the glass line found is a guess "
                        "and the contact angles are not to be trusted")
    if any(not math.isfinite(a) for a in angles):
        warnings.append("a contact angle could not be measured (the edge near the contact is not resolved)")
    elif abs(angles[0] - angles[1]) > 5.0:
        warnings.append(f"left and right contact angles differ by {abs(angles[0] - angles[1]):.1f} deg")
    if any(math.isfinite(a) and a > 160 for a in angles):
        warnings.append("contact angle near 180 deg: the contact line is hardly defined")
    if len(edge.sides) < 2:
        warnings.append(f"only the {edge.sides[0]} side of the object is seen")
    return EdgeMap(points=pts, pixel_size=float(pixel_size), shape=g.shape, substrate=substrate,
                   contact_points=contact, contact_angles=tuple(angles), angle_per_px=per_px,
                   inverted=inverted, edge=edge, warnings=warnings, glass_shift=shift,
                   rotation=rotation)


def positive_length(name, value):
    """ValueError unless ``value`` is a finite real number > 0 (NumPy scalars too)."""
    if not (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} must be a finite length > 0")
