"""Fits of every sphere in a field of view: one result per object, fitted or refused.

Room: *measurement* (images).  :func:`fit_field` reads the frame as a whole
(:func:`~xec_nlp.measure.read.field.read_field`: one glass line, the objects on it) and
fits each sphere on its own edge with the fit of a single view
(:func:`~xec_nlp.measure.fit.view.fit_edge_map`).  An object cut by a border, touching
a neighbour or not standing on the glass gets its row with the reason, never a fit.
A view with one sphere and nothing else is fitted exactly as
:func:`~xec_nlp.measure.fit.view.fit_image` fits it, and so is a view whose glass
does not reach a border (no band to read the frame by), unless bright streaks through
its glass band make the frame's reading of the glass the better one
(``Field.banded``).
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass

import numpy as np

from ..read.field import Field, object_points, original_px, read_field
from ..read.segment import load_image
from ..edge.edge_map import edge_map, edges_from_image, frame_points, image_warnings
from ..edge.levelled import level_on_line
from .view import CONTACT_MASK_PX, check_pixel_size, fit_edge_map


@dataclass
class SphereResult:
    """One object of a field of view.

    Attributes
    ----------
    sphere : int
        Its number, 1, 2, ... from left to right (glass at the bottom).
    x_px, y_px : float
        Where its axis meets the glass, in pixels of the image as given (column, row).
    fit : ProfileFit or None
        The fit (None when refused or failed).
    reason : str or None
        Why there is no fit: a refusal (cut by a border, touching a neighbour, not on
        the glass) or the fit's error.
    """

    sphere: int
    x_px: float
    y_px: float
    fit: object = None
    reason: str | None = None

    def row(self) -> dict:
        """A flat dict for a CSV row (the fit's :meth:`~xec_nlp.measure.fit.profile.ProfileFit.row`)."""
        out = {"sphere": self.sphere, "x_px": self.x_px, "y_px": self.y_px}
        if self.fit is None:
            out.update(success=False, message=f"refused: {self.reason}")
            return out
        out.update(self.fit.row())
        emap = self.fit.edge_map
        if emap is not None:
            out["contact_angle_left"], out["contact_angle_right"] = emap.contact_angles
        return out


@dataclass
class FieldFit:
    """Result of :func:`fit_field`: every object of the view, left to right.

    Attributes
    ----------
    spheres : list of SphereResult
    pixel_size : float
    field : Field or None
        The frame as read (None when the view was fitted as a single sphere).
    warnings : list of str
        About the view as a whole.
    """

    spheres: list
    pixel_size: float
    field: Field | None = None
    warnings: list = dataclasses.field(default_factory=list)

    @property
    def fits(self) -> list:
        """The spheres' fits, without the refused ones."""
        return [s.fit for s in self.spheres if s.fit is not None]

    def rows(self) -> list:
        return [s.row() for s in self.spheres]


def _position(fit):
    """Where a fit's axis meets its glass, in pixels of the image as given."""
    emap = fit.edge_map
    foot = fit.edge.to_input_frame(np.array([[fit.theta[3], 0.0]]))[0]
    col, row = emap.to_pixels(foot[None, :])[0]
    return original_px(col, row, emap.rotation, emap.shape)


def fit_field(image, pixel_size, library=None, *, gamma=None, length_unit=1e-6, inverted=None,
              model=None, contact_mask_px=CONTACT_MASK_PX, move_grey_glass=True,
              warm_start=None, bond=0.0, density_difference=None) -> FieldFit:
    """Fit every sphere of a field of view (see the module docs).

    Parameters
    ----------
    image : array_like or path
    pixel_size : float
        In the unit of ``length_unit`` metres (default um), together 1 nm .. 1 mm.
    library, gamma, length_unit, inverted, model, contact_mask_px, move_grey_glass :
        As for :func:`~xec_nlp.measure.fit.view.fit_image`.
    bond, density_difference :
        Gravity, as for :func:`~xec_nlp.measure.fit.profile.fit_profile`: ``bond="fit"``
        fits every sphere's Bond number.
    warm_start : FieldFit, optional
        The fit of the previous frame of a stack: each sphere starts from the fit of
        the sphere nearest to it there (within that one's radius; else from the library),
        and the frame is read with that frame's contrast and turns (not read again).

    Returns
    -------
    FieldFit
        One :class:`SphereResult` per object; a sphere whose fit fails has its error as
        its ``reason``.
    """
    check_pixel_size(pixel_size, length_unit)
    pixel_size = float(pixel_size)
    if warm_start is not None and not isinstance(warm_start, FieldFit):
        raise TypeError(f"warm_start must be the FieldFit of the previous frame (fit_field), "
                        f"got {type(warm_start).__name__}")
    img = load_image(image)
    options = dict(gamma=gamma, length_unit=length_unit, model=model,
                   contact_mask_px=contact_mask_px, move_grey_glass=move_grey_glass, bond=bond,
                   density_difference=density_difference)
    decided = _decisions(warm_start)        # the previous frame's (inverted, quarter turns)
    try:
        fld = read_field(img, inverted=inverted, known=decided)
    except ValueError as err:
        fld, why = None, str(err)
    single = (fld is not None and len(fld.objects) == 1 and fld.objects[0].refusal is None
              and not fld.banded)
    if fld is None or single:
        known = fld.first_phases if fld is not None else None
        emap = edges_from_image(image if known is None else img, pixel_size, z_down=None,
                                _phases=known,
                                inverted=inverted if inverted is not None or decided is None
                                else decided[0])
        if fld is not None:
            emap.warnings.extend(w for w in fld.objects[0].warnings if w not in emap.warnings)
        fit = fit_edge_map(emap, library, warm_start=_nearest(warm_start, None), **options)
        x, y = _position(fit)
        notes = [] if fld is not None else [f"read as a view of one sphere ({why})"]
        return FieldFit([SphereResult(1, x, y, fit)], pixel_size, None, notes)
    if not fld.objects:
        raise ValueError("no object stands on the glass of this view")
    fld.first_phases = None                  # (its arrays: not kept with the result)
    out = FieldFit([], pixel_size, fld, list(fld.warnings))
    rows = fld.g.shape[0]
    a, b = fld.line
    sigma = (fld.noise_px if math.isfinite(fld.noise_px) else 0.5) * pixel_size
    whole_view = image_warnings(img)
    for number, obj in enumerate(fld.objects, start=1):
        mid = 0.5 * (obj.columns[0] + obj.columns[1])
        x, y = fld.original_px(mid, fld.glass_row(mid))
        result = SphereResult(number, x, y)
        out.spheres.append(result)
        if obj.refusal:
            result.reason = obj.refusal
            continue
        pts = frame_points(object_points(fld, obj), rows, pixel_size)
        try:
            offset = (mid * pixel_size, (rows - 1 - (a * mid + b)) * pixel_size)
            edge = level_on_line(pts[:, 0], pts[:, 1], math.atan(-a), offset, sigma)
            emap = edge_map(fld.g, pts, edge, fld.level, fld.levels, pixel_size, fld.inverted,
                            whole_view + obj.warnings, rotation=fld.rotation,
                            line_given=True)
            fit = fit_edge_map(emap, library, warm_start=_nearest(warm_start, (x, y)), **options)
        except ValueError as err:
            result.reason = f"not fitted: {err}"
            continue
        result.fit = fit
        result.x_px, result.y_px = _position(fit)
    return out


def _decisions(previous: FieldFit | None):
    """``(inverted, quarter turns)`` of the previous frame's reading (its field's, or its
    one sphere's edge map's), for :func:`~xec_nlp.measure.read.field.read_field` to take
    instead of reading them again; None without one."""
    if previous is None:
        return None
    if previous.field is not None:
        return previous.field.inverted, previous.field.turns
    emaps = [f.edge_map for f in previous.fits if getattr(f, "edge_map", None) is not None]
    return (emaps[0].inverted, emaps[0].rotation) if emaps else None


def _nearest(previous: FieldFit | None, at):
    """The fit of ``previous`` nearest to ``at`` (x, y) [px] (any, for a single view), if
    its axis lies within its own radius R0 of ``at``: farther, it is another sphere (one
    that came into view, say), whose fit is no start for this one."""
    if previous is None:
        return None
    fitted = [s for s in previous.spheres if s.fit is not None]
    if not fitted:
        return None
    if at is None:
        return fitted[0].fit if len(fitted) == 1 else None
    best = min(fitted, key=lambda s: math.hypot(s.x_px - at[0], s.y_px - at[1]))
    far = math.hypot(best.x_px - at[0], best.y_px - at[1]) > best.fit.R0 / previous.pixel_size
    return None if far else best.fit
