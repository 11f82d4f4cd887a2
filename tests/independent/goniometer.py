"""Synthetic photographs like a contact-angle goniometer takes: a back-lit side view of
drops on a dark slab, with the truth.

An independent reference: numpy, scipy.ndimage and the drop profiles of
:mod:`.young_laplace`; nothing shared with :mod:`xec_nlp`.

Coordinates
-----------
Pixel coordinates are ``(column, row)``, rows down, the *centre* of pixel ``(i, j)`` at
``(column, row) = (j, i)`` (a pixel covers ``j - 1/2 .. j + 1/2``).  The scene is laid out
untilted ("scene coordinates", the same pixel units): the slab's top, the baseline, is the
row ``baseline_row``; the drops stand on it; then the whole scene is turned by
``tilt_deg`` about the image's centre (positive: counter-clockwise as displayed, the
right end of the baseline goes up) and every point of the truth is given in the turned
image.  Lengths of a drop: ``R0_px`` pixels per R0 (the radius of the sphere of its
volume); ``pixel_mm`` is only passed through (mm per pixel), for physical units.

What is drawn, back to front: bright air (``air`` grey, an optional vignette); the
stage (a dark region from ``stage_row`` down to the bottom border, spanning
``stage_span`` columns); the slab standing on it (``baseline_row`` .. ``stage_row``,
spanning ``slab_span``; its top corners are visible where the span ends inside the
frame); a grey haze band where slab and stage meet; the drops' faint mirror images in
the slab (optional); a dispensing needle from the top border (optional, above or
touching a drop); the drops (dark bodies), each with an optional bright spot, the
back-light through the drop's lens.  Polygons are filled with ``supersample`` x
``supersample`` samples a pixel (antialiasing); then a Gaussian blur (the PSF), noise
(Poisson or Gaussian) and quantisation (8 or 16 bits, or float).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import ndimage

from .young_laplace import sessile_drop

__all__ = ["render", "fill_polygon", "drop_outline"]


# ----------------------------------------------------------------------------- rasteriser

def fill_polygon(vertices, shape, supersample=4):
    """Area fraction of each pixel inside the closed polygon ``vertices`` ((n, 2) array of
    (column, row), pixel centres at integers), by ``supersample^2`` samples a pixel
    (even-odd rule, a scanline fill on the bounding box)."""
    v = np.asarray(vertices, dtype=float)
    rows, cols = shape
    out = np.zeros(shape)
    ss = int(supersample)
    r0 = max(int(math.floor(v[:, 1].min() - 0.5)), 0)
    r1 = min(int(math.ceil(v[:, 1].max() + 0.5)), rows - 1)
    c0 = max(int(math.floor(v[:, 0].min() - 0.5)), 0)
    c1 = min(int(math.ceil(v[:, 0].max() + 0.5)), cols - 1)
    if r1 < r0 or c1 < c0:
        return out
    offsets = (np.arange(ss) + 0.5) / ss - 0.5
    ys = (np.arange(r0, r1 + 1)[:, None] + offsets[None, :]).ravel()
    xs = (np.arange(c0, c1 + 1)[:, None] + offsets[None, :]).ravel()
    x0, y0 = v[:, 0], v[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
    crosses = (ys[:, None] >= lo[None, :]) & (ys[:, None] < hi[None, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        xcross = x0[None, :] + (ys[:, None] - y0[None, :]) * ((x1 - x0) / (y1 - y0))[None, :]
    xcross = np.where(crosses, xcross, np.inf)
    xcross.sort(axis=1)
    n_cross = crosses.sum(axis=1)
    inside = np.zeros((len(ys), len(xs)), dtype=bool)
    for i in np.flatnonzero(n_cross):
        inside[i] = np.searchsorted(xcross[i, :n_cross[i]], xs, side="right") % 2 == 1
    cover = inside.reshape(r1 - r0 + 1, ss, c1 - c0 + 1, ss).mean(axis=(1, 3))
    out[r0:r1 + 1, c0:c1 + 1] = cover
    return out


def _line(p, q):
    """``(a, c)`` of the line ``row = a col + c`` through the points ``p``, ``q``."""
    a = (q[1] - p[1]) / (q[0] - p[0])
    return float(a), float(p[1] - a * p[0])


def _rectangle(left, right, top, bottom):
    return np.array([[left, top], [right, top], [right, bottom], [left, bottom]], dtype=float)


# ----------------------------------------------------------------------------- geometry

@lru_cache(maxsize=32)
def _drop(theta, bond, points):
    """The reference drop (cached: scenes are re-rendered with other options)."""
    ref = sessile_drop(theta, bond, points=points)
    ref["profile"].setflags(write=False)
    return ref


def drop_outline(profile, centre_col, baseline_row, r0_px, mirror=False):
    """The closed outline (scene coordinates) of a drop of ``profile`` ((rho, z), z from
    the glass into the drop, contact line first) standing on ``baseline_row`` at column
    ``centre_col``; ``mirror``: its mirror image in the glass (below the baseline)."""
    rho, z = profile[:, 0] * r0_px, profile[:, 1] * r0_px
    sign = 1.0 if mirror else -1.0
    right = np.column_stack([centre_col + rho, baseline_row + sign * z])   # contact -> apex
    # apex -> contact
    left = np.column_stack([centre_col - rho[::-1], baseline_row + sign * z[::-1]])
    return np.vstack([right, left[1:]])


class _Turn:
    """The scene's turn by ``tilt_deg`` about ``centre`` (column, row)."""

    def __init__(self, tilt_deg, centre):
        a = math.radians(tilt_deg)
        self.c, self.s = math.cos(a), math.sin(a)
        self.centre = np.asarray(centre, dtype=float)

    def __call__(self, points):          # scene -> image
        p = np.asarray(points, dtype=float) - self.centre
        x, y = p[..., 0], p[..., 1]
        return np.stack([x * self.c + y * self.s, -x * self.s + y * self.c], axis=-1) + self.centre

    def back(self, cols, rows):          # image -> scene
        x, y = cols - self.centre[0], rows - self.centre[1]
        return (x * self.c - y * self.s + self.centre[0], x * self.s + y * self.c + self.centre[1])


# ----------------------------------------------------------------------------- the picture

def render(drops=({"theta": 60.0, "bond": 0.3},), *, shape=(480, 640), R0_px=100.0,
           pixel_mm=0.01, baseline_row=None, slab_span=None, slab_thickness=70.0,
           stage_span=None, tilt_deg=0.0, air=0.92, slab_grey=0.22, stage_grey=0.3,
           drop_grey=0.12, haze=0.55, haze_width=6.0, reflection=0.0, reflection_grey=0.06,
           needle=None, needle_width=None, needle_grey=0.15, needle_gap=None, spot=0.0,
           spot_size=0.25, vignette=0.0, psf=1.2, noise="poisson", photons=4000.0,
           noise_sigma=0.01, bits=8, supersample=4, seed=0, points=400):
    """A back-lit side view of ``drops`` on a slab: ``(image, truth)``.

    Parameters
    ----------
    drops : sequence of dict
        Each ``{"theta": deg, "bond": Bo}`` (Bo >= 0, a sessile drop of
        :func:`~.young_laplace.sessile_drop`), optionally ``"col"`` (its axis's column in
        scene coordinates; default: the drops spread evenly across the frame) and
        ``"R0_px"`` (its own scale).  One or two drops (any number works).
    shape : (rows, cols)
    R0_px : float
        Pixels per R0 (80-250 look like the instrument's).
    baseline_row : float
        The slab's top (scene coordinates); default 62 % down the frame.
    slab_span, stage_span : (left, right) columns
        Extents of the slab's top and of the stage (scene coordinates); a value beyond the
        frame runs off it.  Default: the slab from 8 % of the width to beyond the right
        border (its left corner visible), the stage 5 % wider on each side of it, so the
        stage's top line shows left of the slab too.
    slab_thickness : float
        Pixels from the baseline down to the stage's top.
    tilt_deg : float
        Turn of the whole scene (counter-clockwise as displayed).
    air, slab_grey, stage_grey, drop_grey : float
        Greys on a 0..1 scale (the back-light's air ~0.85-1; the slab ~0.1-0.35 of it).
    haze, haze_width : float
        Grey and half-width [px] of the haze band along the slab's foot (0 width: none).
    reflection, reflection_grey : float
        Weight (0: none; ~0.2-0.4 faint) and grey of the drops' mirror images in the slab.
    needle : None, "above" or "touching"
        A dark vertical bar from the top border over the first drop: ending
        ``needle_gap`` (default 0.4 R0) above its apex, or reaching 2 px into it (its
        bottom meets the drop's top).  ``needle_width`` default 0.35 R0.
    spot, spot_size : float
        Amplitude (0: none) and size [in units of the drop's height] of a bright
        Gaussian blob at the drop's centre.
    vignette : float
        Relative darkening of the air towards the corners.
    psf : float
        Gaussian blur's sigma [px] (0: none).
    noise : None, "poisson" or "gaussian"
        Poisson: ``photons`` per unit grey; Gaussian: ``noise_sigma``.
    bits : 8, 16 or None
        uint8 / uint16 output, or None for the float image (0..1 scale).
    supersample : int
        Samples per pixel side when filling polygons.
    seed : int
        Of the noise (the image is deterministic with it).
    points : int
        Points of each drop's profile (per side).

    Returns
    -------
    image : numpy.ndarray
        ``shape``, float (0..1) or uint8 / uint16 (full scale = grey 1).
    truth : dict
        ``"drops"``: per drop ``contact_left``, ``contact_right`` (column, row), ``apex``,
        ``baseline`` (the line of the slab's top under the drop: its two contact points),
        ``baseline_line`` (``(a, c)``: that line is ``row = a col + c``; ``a = -tan(tilt)``),
        ``centre`` (the axis's foot on the baseline), ``theta_deg``, ``bond``, ``R0_px``,
        ``height_px``, ``contact_radius_px``, ``profile`` (the reference's (rho, z) in R0);
        ``"slab_top"``, ``"stage_top"``: each line's two ends (where it ends inside the frame,
        a corner; else where it leaves the frame), ``"slab_corners"`` (those visible),
        ``"baseline_row"`` (at the image's centre column), ``"tilt_deg"``, ``"pixel_mm"``,
        ``"needle"`` (``left``, ``right`` bottom corners, or None), ``"shape"``, ``"greys"``.
    """
    rows, cols = shape
    rng = np.random.default_rng(seed)
    base = 0.62 * rows if baseline_row is None else float(baseline_row)
    slab_l, slab_r = (0.08 * cols, cols + 50.0) if slab_span is None else map(float, slab_span)
    if stage_span is None:
        stage_l, stage_r = slab_l - 0.05 * cols, slab_r + 0.05 * cols
    else:
        stage_l, stage_r = map(float, stage_span)
    stage_top = base + slab_thickness
    far = 10.0 * (rows + cols)                    # beyond every border
    turn = _Turn(tilt_deg, ((cols - 1) / 2.0, (rows - 1) / 2.0))

    def cover(poly):
        return fill_polygon(turn(poly), shape, supersample)

    img = np.full(shape, float(air))
    if vignette:
        rr, cc = np.mgrid[0:rows, 0:cols]
        r2 = ((cc - (cols - 1) / 2) / (cols / 2)) ** 2 + ((rr - (rows - 1) / 2) / (rows / 2)) ** 2
        img *= 1.0 - vignette * r2 / 2.0

    def paint(weight, grey):
        nonlocal img
        img = img * (1.0 - weight) + grey * weight

    paint(cover(_rectangle(stage_l, stage_r, stage_top, far)), stage_grey)
    slab_cover = cover(_rectangle(slab_l, slab_r, base, stage_top))
    paint(slab_cover, slab_grey)
    if haze_width > 0:
        cc, rr = np.meshgrid(np.arange(cols, dtype=float), np.arange(rows, dtype=float))
        xs, ys = turn.back(cc, rr)
        band = np.exp(-0.5 * ((ys - stage_top) / haze_width) ** 2)
        span = ((xs > min(slab_l, stage_l)) & (xs < max(slab_r, stage_r))).astype(float)
        paint(0.8 * band * ndimage.gaussian_filter(span, 2.0), haze)

    # the drops' geometry
    n = len(drops)
    layout = []
    for i, spec in enumerate(drops):
        bond = float(spec.get("bond", 0.0))
        if bond < 0:
            raise ValueError("the goniometer draws sessile drops only (Bo >= 0)")
        ref = _drop(float(spec["theta"]), bond, int(points))
        scale = float(spec.get("R0_px", R0_px))
        col = float(spec["col"]) if "col" in spec else (i + 1) * cols / (n + 1)
        r0 = ref["contact_radius"] * scale
        if col - r0 < slab_l or col + r0 > slab_r:
            raise ValueError(f"drop {i} ({col - r0:.1f} .. {col + r0:.1f} px) does not stand "
                             f"on the slab ({slab_l:.1f} .. {slab_r:.1f} px)")
        layout.append((spec, ref, scale, col))

    if reflection > 0:
        for spec, ref, scale, col in layout:
            mirror = cover(drop_outline(ref["profile"], col, base, scale, mirror=True))
            paint(reflection * mirror * slab_cover, reflection_grey)

    needle_truth = None
    if needle is not None:
        if needle not in ("above", "touching"):
            raise ValueError(f"needle = {needle!r}: None, 'above' or 'touching'")
        spec, ref, scale, col = layout[0]
        width = 0.35 * scale if needle_width is None else float(needle_width)
        apex_row = base - ref["height"] * scale
        gap = 0.4 * scale if needle_gap is None else float(needle_gap)
        bottom = apex_row + 2.0 if needle == "touching" else apex_row - gap
        paint(cover(_rectangle(col - width / 2, col + width / 2, -far, bottom)), needle_grey)
        corners = turn(np.array([[col - width / 2, bottom], [col + width / 2, bottom]]))
        needle_truth = {"left": tuple(corners[0]), "right": tuple(corners[1]),
                        "bottom_row_scene": bottom, "width_px": width,
                        "touching": needle == "touching"}

    truth_drops = []
    for spec, ref, scale, col in layout:
        outline = drop_outline(ref["profile"], col, base, scale)
        body = cover(outline)
        if spot > 0:
            h = ref["height"] * scale
            centre = turn(np.array([col, base - 0.5 * h]))
            cc, rr = np.meshgrid(np.arange(cols, dtype=float), np.arange(rows, dtype=float))
            sigma = spot_size * h
            blob = np.exp(-0.5 * ((cc - centre[0]) ** 2 + (rr - centre[1]) ** 2) / sigma ** 2)
            value = drop_grey + spot * (air - drop_grey) * blob
            img = img * (1.0 - body) + value * body
        else:
            paint(body, drop_grey)
        r0 = ref["contact_radius"] * scale
        pts = turn(np.array([[col - r0, base], [col + r0, base],
                             [col, base - ref["height"] * scale], [col, base]]))
        truth_drops.append({
            "contact_left": tuple(pts[0]), "contact_right": tuple(pts[1]), "apex": tuple(pts[2]),
            "centre": tuple(pts[3]), "baseline": (tuple(pts[0]), tuple(pts[1])),
            "baseline_line": _line(pts[0], pts[1]),
            "theta_deg": ref["theta_deg"], "bond": ref["bond"], "R0_px": scale,
            "R0_mm": scale * pixel_mm, "height_px": ref["height"] * scale,
            "contact_radius_px": r0, "profile": ref["profile"], "col_scene": col,
        })

    if psf > 0:
        img = ndimage.gaussian_filter(img, psf, mode="nearest")
    if noise == "poisson":
        img = rng.poisson(np.clip(img, 0, None) * photons) / photons
    elif noise == "gaussian":
        img = img + rng.normal(0.0, noise_sigma, img.shape)
    elif noise is not None:
        raise ValueError(f"noise = {noise!r}: None, 'poisson' or 'gaussian'")
    if bits == 8:
        image = np.clip(np.round(img * 255.0), 0, 255).astype(np.uint8)
    elif bits == 16:
        image = np.clip(np.round(img * 65535.0), 0, 65535).astype(np.uint16)
    elif bits is None:
        image = img
    else:
        raise ValueError(f"bits = {bits!r}: 8, 16 or None")

    def line_ends(left, right, row):
        """The ends of the scene line ``row`` from ``left`` to ``right`` in the image,
        clipped to the frame (Liang-Barsky): an end inside the frame is a corner."""
        a, b = turn(np.array([[left, row], [right, row]]))
        d = b - a
        t0, t1 = 0.0, 1.0
        for k, size in ((0, cols), (1, rows)):
            for p, q in ((-d[k], a[k] + 0.5), (d[k], size - 0.5 - a[k])):
                if p == 0:
                    if q < 0:
                        return None, (False, False)
                elif p < 0:
                    t0 = max(t0, q / p)
                else:
                    t1 = min(t1, q / p)
        if t0 > t1:
            return None, (False, False)
        return (tuple(a + t0 * d), tuple(a + t1 * d)), (t0 == 0.0, t1 == 1.0)

    slab_top, slab_inside = line_ends(slab_l, slab_r, base)
    stage_line, _ = line_ends(stage_l, stage_r, stage_top)
    corners = [] if slab_top is None else [c for c, ok in zip(slab_top, slab_inside) if ok]
    truth = {
        "drops": truth_drops, "slab_top": slab_top, "stage_top": stage_line,
        "slab_corners": corners, "baseline_row": float(turn(np.array([(cols - 1) / 2, base]))[1]),
        "stage_row": float(turn(np.array([(cols - 1) / 2, stage_top]))[1]),
        "tilt_deg": float(tilt_deg), "pixel_mm": float(pixel_mm), "needle": needle_truth,
        "shape": (rows, cols), "scene": {"baseline_row": base, "stage_row": stage_top,
                                         "slab_span": (slab_l, slab_r),
                                         "stage_span": (stage_l, stage_r)},
        "greys": {"air": air, "slab": slab_grey, "stage": stage_grey, "drop": drop_grey,
                  "haze": haze, "needle": needle_grey},
    }
    return image, truth
