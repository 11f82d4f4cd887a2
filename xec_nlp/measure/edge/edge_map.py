"""One side view: its edge map (glass line, contact angles) and the fit of the model to it.

Room: *measurement* (images).  Input: a brightfield side view (glass and
sphere dark on bright air, or inverted), as a 2-D or colour array or a file
(PNG, TIFF, BMP, JPEG; 8 or 16 bit).  The pixel work (segmentation and the
sub-pixel outline, the only use of scikit-image) is :mod:`~xec_nlp.measure.segment`;
:func:`edges_from_image` levels that outline with
:func:`xec_nlp.measure.edges.level_edge` (which keeps only the edge above the
highest flat line: the glass's top, not its lower edge or a reflection inside
it), measures the contact angles (:mod:`~xec_nlp.measure.contact`) and returns
an :class:`EdgeMap` in the length unit of ``pixel_size`` with ``z`` up;
:func:`fit_image` fits the model to it.

The outline is the iso-contour half-way between air and the *sphere's* grey.
Moving the points to the maximum of the gradient magnitude instead (for all
points, or for the glass's only) was measured on rendered views and biased
stiff spheres (k = 150: w +0.04 to +0.05, k = 60: -0.05) where the iso-contour
is within 0.02; a grey glass with the sphere's reflection in it remains the
case the iso-contour gets wrong: the fit moves such a glass's points to its
own step (:mod:`xec_nlp.measure.glass`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace

import numpy as np

from .contact import contact_angles, side_angle
from .edges import LevelledEdge, level_edge
from .glass import glass_moved, glass_shift
from .segment import contour_points, load_image, quarter_turns, segment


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
        The levelled edge, ready for :func:`~xec_nlp.measure.fit.fit_profile`.
    warnings : list of str
        Reasons to doubt the result; empty when all is well.
    glass_shift : numpy.ndarray or None
        How far a grey glass's true edge lies above its traced one at each
        point of ``edge`` (0 where the glass is as dark as the sphere), see
        :func:`~xec_nlp.measure.glass.glass_shift`; the fit of :func:`fit_image` moves the glass points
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
    (:func:`~xec_nlp.measure.segment.quarter_turns`; ``EdgeMap.rotation`` says how).
    ``_phases`` (private): ``(turns, phases, traced)`` of this image computed already (by
    :func:`~xec_nlp.measure.field.read_field`, ``Field.first_phases``), not to segment
    and trace it twice.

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
    _positive_length("pixel_size", pixel_size)
    pixel_size = float(pixel_size)
    img = load_image(image)
    turns = quarter_turns(img) if _phases is None else _phases[0]
    img = np.rot90(img, turns) if turns else img
    warnings = image_warnings(img)
    known, traced = (None, None) if _phases is None else _phases[1:]
    if traced is None:
        g, obj, level, inv, needle, air_level, dark_level = segment(img, inverted, known)
    else:
        g, _, inv, needle, air_level, _ = known
        obj, level, dark_level, outline = traced
    if air_level - dark_level < 0.15 * air_level:
        warnings.append("low contrast between object and air")
    if turns:
        warnings.append(f"the glass runs along the {'left' if turns == 1 else 'right'} border: "
                        "the view is turned by 90 degrees to bring it to the bottom")
    pts = frame_points(contour_points(g, obj, level) if traced is None else outline,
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


#: edge points within this many pixels of each contact point are left out of an
#: image fit (:func:`~xec_nlp.measure.edges.near_contacts`).  Measured on
#: rendered views (README, "Blurred contact lines"): on spheres of 27-40 px
#: radius the blur-filled air wedge biased w by 3-10 of its sigmas, within 2
#: with the mask; on 100-170 px spheres the mask moves w by under 1.5 sigmas

#: (2 px; 8 px biased them by -1.5 to -3.1)
CONTACT_MASK_PX = 2.0
#: on a glass lighter than the sphere (with the sphere's reflection in it) the
#: junction of sphere and mirror image needs more (README, "Grey glass": with
#: 8 px the k = 150 views are within 1.3 sigmas)
CONTACT_MASK_GREY_PX = 8.0
#: ... and never more than this fraction of the sphere's radius: on a sphere of
#: 27 px radius an 8 px mask hid where the contact is (w off by -0.03 to -0.5)
CONTACT_MASK_R0 = 0.05
#: below this radius [px] a sphere on grey glass gets a warning (README)
SMALL_ON_GREY_GLASS_PX = 60.0
#: uncertainty (one sigma) of where a traced outline sits along its normal [px]: the
#: level half-way between air and the sphere's grey is a convention, and a PSF, a
#: diffraction fringe or a glass of another grey moves the true edge from it by a
#: fraction of a pixel; its effect on the parameters joins their covariance
EDGE_POSITION_PX = 0.35
#: the least noise an image's outline is taken to have [px] (the misfit's yardstick): a
#: sub-pixel contour of a blurred, quantised edge is not placed better than this (on
#: clean rendered views the glass's and the cap's scatter came out at 0.01-0.03 px, and
#: the model's own discretisation then read as a misfit of 2-3)
NOISE_FLOOR_PX = 0.05
#: pixel sizes [m] an image fit accepts (a microscope's 0.1-0.3 um, a macro lens's
#: 10 um): a size given in metres with the default unit um is 1e-13 m a pixel, and
#: the fit then runs at a scale its pixel-based thresholds do not hold at (a steel
#: ball photographed at 0.2 um a pixel fitted k = 8e11, w = 0.78 at 0.2e-6 um, against
#: k = 1394, w = 1.003)
PIXEL_RANGE_M = (1e-9, 1e-3)


def _positive_length(name, value):
    """ValueError unless ``value`` is a finite real number > 0 (NumPy scalars too)."""
    if not (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} must be a finite length > 0")


def check_pixel_size(pixel_size, length_unit):
    """ValueError unless ``pixel_size * length_unit`` is a length in :data:`PIXEL_RANGE_M`."""
    _positive_length("pixel_size", pixel_size)
    _positive_length("length_unit", length_unit)
    metres = float(pixel_size) * float(length_unit)
    if not PIXEL_RANGE_M[0] <= metres <= PIXEL_RANGE_M[1]:
        raise ValueError(f"pixel_size = {pixel_size:g} (length_unit = {length_unit:g} m) is "
                         f"{metres:.3g} m per pixel, outside 1 nm .. 1 mm: is the unit right?")


def _check_left_out(fit, edge, gone, pixel_size):
    """Warn when the points the contact mask left out (``gone``) miss the fitted
    model by more than blur explains (a reflection, a misplaced glass line, a
    foot the model lacks): without them the fit can be wrong and look good."""
    from .objective import residuals
    if not gone.any():
        return
    d = residuals(edge.points[gone], np.ones(int(gone.sum())), fit.theta, fit.solution.profile)[0]
    fit.left_out_rms = rms = float(np.sqrt(np.mean(d * d)))
    if rms > max(3.0 * fit.noise, 1.0 * pixel_size):
        fit.warnings.append(
            f"the edge near the contact line, left out of the fit, misses the model by {rms:.3g} "
            f"(rms; {rms / pixel_size:.2g} px): a reflection, a misplaced glass line or a foot the "
            "model lacks; w and k are doubtful (contact_mask_px=0 fits those points too)")


#: the fitted model's contact angle and the edge's own (circle fits at the same scale)
#: may differ by this much [deg] before the fit says so
ANGLE_DISAGREEMENT_DEG = 10.0


def _check_angles(fit, emap):
    """Warn (flag ``angle``) when the fitted model meets the glass at another angle than
    the edge does: both measured by :func:`~xec_nlp.measure.contact.side_angle` (a circle
    within a quarter of the base width of each contact), the model's on its own curve.
    A fit that reads the contact region wrong (a reflection taken for the sphere, a
    misplaced glass line) makes a shape whose angle the edge contradicts."""
    curve = fit.model_curve()
    model = replace(fit.edge, points=curve, weights=np.ones(len(curve)),
                    on_substrate=curve[:, 1] < 0.5 * emap.pixel_size)
    for side, (sign, seen) in enumerate(zip((-1, 1), emap.contact_angles)):
        made = side_angle(model, sign, 1.5 * emap.pixel_size)[1]
        if math.isfinite(made) and math.isfinite(seen) and abs(made - seen) > ANGLE_DISAGREEMENT_DEG:
            fit.flags.append("angle")
            fit.warnings.append(
                f"the model meets the glass at {made:.0f} deg on the {('left', 'right')[side]}, the "
                f"edge at {seen:.0f} deg: the contact region or the glass line is misread")
            return


def fit_image(image, pixel_size, library=None, *, gamma=None, length_unit=1e-6, inverted=None,
              z_down=None, model=None, contact_mask_px=CONTACT_MASK_PX, move_grey_glass=True):
    """Fit ``(k, w, R0)`` to a side view: :func:`edges_from_image`, then
    :func:`~xec_nlp.measure.fit.fit_profile`.  ``pixel_size`` in the length
    unit of ``length_unit`` metres (default um), together 1 nm .. 1 mm
    (:data:`PIXEL_RANGE_M`, else ValueError).  ``contact_mask_px``: edge
    points within this many pixels of each contact point (at least
    :data:`CONTACT_MASK_GREY_PX` on a grey glass), and within
    :data:`CONTACT_MASK_R0` of the sphere's radius, are left out (the blur fills
    the air wedge there, which reads as a foot; 0 keeps them).  ``move_grey_glass``:
    a glass lighter than the sphere has its points moved to its own step
    (:func:`~xec_nlp.measure.glass.glass_shift`; False keeps them where the outline level put them).
    Returns the fit with its ``edge_map`` attached; raises ValueError when the
    image shows no glass line or no object."""
    check_pixel_size(pixel_size, length_unit)
    emap = edges_from_image(image, pixel_size, inverted=inverted, z_down=z_down)
    return fit_edge_map(emap, library, gamma=gamma, length_unit=length_unit, model=model,
                        contact_mask_px=contact_mask_px, move_grey_glass=move_grey_glass)


def fit_edge_map(emap: EdgeMap, library=None, *, gamma=None, length_unit=1e-6, model=None,
                 contact_mask_px=CONTACT_MASK_PX, move_grey_glass=True, warm_start=None):
    """The fit of :func:`fit_image` to an edge map (one sphere's); ``warm_start``: a fit
    of the same sphere (the last frame of a stack) to start from instead of the library."""
    from .edges import near_contacts, subset
    from .fit import fit_profile
    if emap.edge is None:
        raise ValueError("; ".join(emap.warnings))
    if not (math.isfinite(contact_mask_px) and contact_mask_px >= 0):
        raise ValueError(f"contact_mask_px = {contact_mask_px} must be a finite number >= 0")
    pixel_size = emap.pixel_size
    full = emap.edge
    grey = emap.glass_shift is not None and bool(np.any(emap.glass_shift))
    if move_grey_glass and grey:
        full = glass_moved(full, emap.glass_shift)
    mask_px = max(contact_mask_px, CONTACT_MASK_GREY_PX) if grey and contact_mask_px else contact_mask_px
    radius = min(mask_px * pixel_size, CONTACT_MASK_R0 * full.R0_guess)
    gone = near_contacts(full, radius)
    fit = fit_profile(None, None, library, gamma=gamma, length_unit=length_unit, model=model,
                      edge=subset(full, ~gone), warm_start=warm_start,
                      edge_position=EDGE_POSITION_PX * pixel_size,
                      noise_floor=NOISE_FLOOR_PX * pixel_size)
    _check_left_out(fit, full, gone, pixel_size)
    _check_angles(fit, emap)
    if grey and full.R0_guess < SMALL_ON_GREY_GLASS_PX * pixel_size:
        fit.warnings.append(
            f"a sphere of {full.R0_guess / pixel_size:.0f} px radius on a glass lighter than the "
            f"sphere: the contact region is poorly resolved (on rendered views of such spheres in "
            "grey glass with their reflection, w off by 3-4 sigmas)")
    fit.edge_map = emap
    fit.warnings = list(dict.fromkeys(emap.warnings + fit.warnings))
    return fit
