"""The fit of the model to one side view's edge map: :func:`fit_image`, :func:`fit_edge_map`.

Room: *measurement*, stage *fit* (one view).  Input: an
:class:`~xec_nlp.measure.edge.edge_map.EdgeMap` (or an image, read and levelled by
:func:`~xec_nlp.measure.edge.edge_map.edges_from_image`).  It leaves the edge points near
the contact points out (the blur fills the air wedge there), moves a grey glass's points
to its own step, fits :func:`~xec_nlp.measure.fit.profile.fit_profile` and checks the fit
against what was left out and against the edge's own contact angles.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..edge.contact import side_angle
from ..edge.edge_map import EdgeMap, edges_from_image, positive_length
from ..edge.glass import glass_moved
from ..edge.levelled import near_contacts, subset
from ..read.field import read_field
from ..read.segment import load_image
from .objective import residuals
from .profile import fit_profile


#: edge points within this many pixels of each contact point are left out of an
#: image fit (:func:`~xec_nlp.measure.edge.levelled.near_contacts`).  Measured on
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
#: how far beyond its contact points the glass of a fit with gravity is kept [R0]: a
#: goniometer's drop stands on a slab whose top is flat only near it (haze, texture, the
#: slab's end); on OpenDrop's photograph the glass far off scattered by +-2 px
GLASS_REACH_R0 = 0.5
#: pixel sizes [m] an image fit accepts (a microscope's 0.1-0.3 um, a macro lens's
#: 10 um): a size given in metres with the default unit um is 1e-13 m a pixel, and
#: the fit then runs at a scale its pixel-based thresholds do not hold at (a steel
#: ball photographed at 0.2 um a pixel fitted k = 8e11, w = 0.78 at 0.2e-6 um, against
#: k = 1394, w = 1.003)
PIXEL_RANGE_M = (1e-9, 1e-3)


def check_pixel_size(pixel_size, length_unit):
    """ValueError unless ``pixel_size * length_unit`` is a length in :data:`PIXEL_RANGE_M`
    (``length_unit`` None: a photograph without a scale, lengths in pixels; then only
    ``pixel_size > 0`` is checked)."""
    positive_length("pixel_size", pixel_size)
    if length_unit is None:
        return
    positive_length("length_unit", length_unit)
    metres = float(pixel_size) * float(length_unit)
    if not PIXEL_RANGE_M[0] <= metres <= PIXEL_RANGE_M[1]:
        raise ValueError(f"pixel_size = {pixel_size:g} (length_unit = {length_unit:g} m) is "
                         f"{metres:.3g} m per pixel, outside 1 nm .. 1 mm: is the unit right?")


def _check_left_out(fit, edge, gone, pixel_size):
    """Warn when the points the contact mask left out (``gone``) miss the fitted
    model by more than blur explains (a reflection, a misplaced glass line, a
    foot the model lacks): without them the fit can be wrong and look good."""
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
    the edge does: both measured by :func:`~xec_nlp.measure.edge.contact.side_angle` (a circle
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
              z_down=None, model=None, contact_mask_px=CONTACT_MASK_PX, move_grey_glass=True,
              bond=0.0, density_difference=None):
    """Fit ``(k, w, R0)`` to a side view: :func:`edges_from_image`, then
    :func:`~xec_nlp.measure.fit.profile.fit_profile`.  ``pixel_size`` in the length
    unit of ``length_unit`` metres (default um), together 1 nm .. 1 mm
    (:data:`PIXEL_RANGE_M`, else ValueError).  ``contact_mask_px``: edge
    points within this many pixels of each contact point (at least
    :data:`CONTACT_MASK_GREY_PX` on a grey glass), and within
    :data:`CONTACT_MASK_R0` of the sphere's radius, are left out (the blur fills
    the air wedge there, which reads as a foot; 0 keeps them).  ``move_grey_glass``:
    a glass lighter than the sphere has its points moved to its own step
    (:func:`~xec_nlp.measure.edge.glass.glass_shift`; False keeps them where the outline level put them).
    ``bond``, ``density_difference``: gravity, as for
    :func:`~xec_nlp.measure.fit.profile.fit_profile` (``bond="fit"`` fits the Bond number;
    ``length_unit=None`` with ``pixel_size=1`` fits a photograph without a scale, in pixels).
    Returns the fit with its ``edge_map`` attached; raises ValueError when the
    image shows no glass line or no object."""
    check_pixel_size(pixel_size, length_unit)
    img = load_image(image)
    try:                     # read as a field first: a view of several spheres is refused
        fld = read_field(img, inverted=inverted)
    except ValueError:
        fld = None
    several = "" if fld is None or len(fld.objects) < 2 else (
        f"this view holds {len(fld.objects)} objects on the glass "
        f"({sum(obj.refusal is None for obj in fld.objects)} whole): fit_image fits a view of "
        "one sphere; fit every sphere of a field with fit_field (xec_nlp.fit_field)")
    if several and sum(obj.refusal is None for obj in fld.objects) > 1:
        raise ValueError(several)
    known = fld.first_phases if fld is not None and not fld.banded else None
    try:
        emap = edges_from_image(img, pixel_size, inverted=inverted, z_down=z_down, _phases=known)
    except ValueError as err:
        if several:
            raise ValueError(f"{several} [{err}]") from None
        raise
    return fit_edge_map(emap, library, gamma=gamma, length_unit=length_unit, model=model,
                        contact_mask_px=contact_mask_px, move_grey_glass=move_grey_glass,
                        bond=bond, density_difference=density_difference)


def fit_edge_map(emap: EdgeMap, library=None, *, gamma=None, length_unit=1e-6, model=None,
                 contact_mask_px=CONTACT_MASK_PX, move_grey_glass=True, warm_start=None,
                 bond=0.0, density_difference=None):
    """The fit of :func:`fit_image` to an edge map (one sphere's); ``warm_start``: a fit
    of the same sphere (the last frame of a stack) to start from instead of the library."""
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
    if bond == "fit" or bond:              # a drop on a slab: the glass beside it, not far off
        far = full.on_substrate & (np.abs(full.points[:, 0] - full.axis)
                                   > full.cap_radius + GLASS_REACH_R0 * full.R0_guess)
        if (full.on_substrate & ~far).sum() >= 10:
            gone |= far
    fit = fit_profile(None, None, library, gamma=gamma, length_unit=length_unit, model=model,
                      edge=subset(full, ~gone), warm_start=warm_start, bond=bond,
                      density_difference=density_difference,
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
