"""Synthetic measurements of a solved profile, for tests and benchmarks.

Room: *measurement* (test data).  Two generators, neither of which shares
code with the fit: :func:`sample_edge` gives edge points the way detectors and
hand tracing give them (sides and glass sampled at their own densities, one
side cut off, rows pointing down, stray points), and :func:`render_side_view`
draws a brightfield image (dark glass and sphere on bright air, a Gaussian PSF,
noise, an illumination gradient, tilt, optionally inverted, with a needle,
dust, a bright spot inside the sphere or its reflection in the glass);
:func:`render_field` draws a microscope's field of view: several spheres on one
glass, any of them cut by a border, dust, tilt, uneven light.
Coordinates: the sphere's axis at ``x = 0``, the glass at ``z = 0`` before
tilting; lengths in the unit of ``R0``.
"""

from __future__ import annotations

import math

import numpy as np


def _sample_path(path, count, rng, regular=False):
    seg = np.hypot(np.diff(path[:, 0]), np.diff(path[:, 1]))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.linspace(0.0, s[-1], count) if regular else np.sort(rng.uniform(0.0, s[-1], count))
    return np.column_stack([np.interp(u, s, path[:, 0]), np.interp(u, s, path[:, 1])])


def sample_edge(profile, R0=20.0, *, sides=("left", "right"), glass=(1.0, 1.0), sphere_points=600,
                glass_points=40, noise=0.005, tilt_deg=0.0, shift=(0.0, 0.0), z_down=False,
                strays=0.0, vertices=False, rng=None):
    """Edge points ``(x, z)`` of the profile ``(rho, z)`` [R0] scaled by ``R0``.

    Parameters
    ----------
    sides : tuple of {"left", "right"}
        Which sides of the sphere are seen.
    glass : (float or None, float or None)
        Length of glass [R0] seen left and right of the contact line.
    sphere_points, glass_points : int
        Points per side of the sphere and per stretch of glass.
    noise : float
        Gaussian noise [R0] on both coordinates.
    vertices : bool
        Use the profile's own vertices for the sphere instead of random samples.
    strays : float
        Fraction of extra points drawn uniformly over the bounding box.
    z_down : bool
        Return image-like coordinates (z pointing down).
    """
    rng = np.random.default_rng(rng)
    rho0 = float(profile[0, 0])
    parts = []
    for name, sign in (("left", -1.0), ("right", 1.0)):
        length = glass[0] if name == "left" else glass[1]
        if length:
            line = np.array([[sign * (rho0 + length), 0.0], [sign * rho0, 0.0]])
            parts.append(_sample_path(line, glass_points, rng, regular=True))
        if name in sides:
            side = np.column_stack([sign * profile[:, 0], profile[:, 1]])
            parts.append(side.copy() if vertices else _sample_path(side, sphere_points, rng))
    pts = np.vstack(parts) * R0
    pts += rng.normal(scale=noise * R0, size=pts.shape)
    if strays > 0:
        m = int(round(strays * len(pts)))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pts = np.vstack([pts, rng.uniform(lo, hi, size=(m, 2))])
    t = math.radians(tilt_deg)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    pts = pts @ rot.T + np.asarray(shift, dtype=float)
    pts = pts[rng.permutation(len(pts))]
    if z_down:
        pts[:, 1] = -pts[:, 1]
    return pts[:, 0], pts[:, 1]


def _silhouette(profile, xm, zm):
    """Inside the sphere's side view: ``0 <= z <= h`` and ``|x| <= rho(z)``
    (the profile is a graph ``rho(z)``, z non-decreasing from the contact line)."""
    z, rho = profile[:, 1], profile[:, 0]
    z = np.maximum.accumulate(z)
    return (zm >= 0) & (zm <= z[-1]) & (np.abs(xm) <= np.interp(zm, z, rho))


def render_side_view(profile, R0=20.0, pixel_size=0.2, *, glass=(1.0, 1.0), margin=0.35,
                     psf_px=1.5, noise=0.02, gradient=0.25, tilt_deg=0.0, inverted=False,
                     air=0.85, dark=0.12, reflection=False, needle=False, dust=0, bright_spot=False,
                     supersample=4, bits=8, rng=None):
    """A brightfield side view of the profile, as a 2-D integer array.

    Parameters
    ----------
    profile : numpy.ndarray
        ``(rho, z)`` from the contact line to the apex [R0].
    R0, pixel_size : float
        Sphere radius and pixel size (same unit, for example um).
    glass : (float, float)
        Glass seen left and right of the contact line [R0] (the crop).
    psf_px : float
        Standard deviation of the Gaussian PSF [px].
    noise : float
        Gaussian noise, as a fraction of the air level's full scale.
    gradient : float
        Relative change of illumination across the image (left to right and top to bottom).
    inverted : bool
        Bright object on dark background.
    reflection : bool
        The sphere's mirror image in a reflective glass below the contact line.
    needle, dust, bright_spot : bool, int, bool
        A pipette coming down over the sphere, ``dust`` specks in the air,
        a bright lensing spot inside the sphere.
    bits : {8, 16}

    Returns
    -------
    image : numpy.ndarray
        ``(rows, cols)`` uint8 or uint16.
    truth : dict
        ``contact_px`` (left and right contact points, columns and rows),
        ``tilt_deg``, ``pixel_size``, ``R0`` and the glass line ``row = a col + b``.
    """
    from scipy.ndimage import gaussian_filter

    rng = np.random.default_rng(rng)
    rho0 = float(profile[0, 0])
    h = float(profile[-1, 1])
    left, right = -(rho0 + glass[0]), rho0 + glass[1]
    top, bottom = h + margin, -margin
    scale = R0 / pixel_size                        # px per R0
    cols, rows = int(math.ceil((right - left) * scale)), int(math.ceil((top - bottom) * scale))
    ss = supersample
    cc, rr = np.meshgrid((np.arange(cols * ss) + 0.5) / ss, (np.arange(rows * ss) + 0.5) / ss)
    # pixel -> model coordinates [R0], undoing the tilt about the axis' foot
    # the glass on a boundary of the sub-samples: else the silhouette quantises it
    # to 1/ss px at a fixed phase, up to 1/(2 ss) px from the truth reported below
    # (that moved w by 4-5 of its sigmas on spheres of 500 px radius)
    col0, row0 = -left * scale, round(top * scale * ss) / ss
    t = math.radians(tilt_deg)
    X, Z = (cc - col0) / scale, (row0 - rr) / scale
    Xm = math.cos(t) * X + math.sin(t) * Z
    Zm = -math.sin(t) * X + math.cos(t) * Z
    glass_mask = Zm < 0
    obj = _silhouette(profile, Xm, Zm) | glass_mask
    obj_ref = _silhouette(profile, Xm, -Zm) & glass_mask if reflection else np.zeros_like(obj)
    if needle:
        obj |= (np.abs(Xm - 0.05) < 0.12) & (Zm > h + 0.12)
    if dust:
        for _ in range(int(dust)):
            cx, cz = rng.uniform(left, right), rng.uniform(h * 0.2, top)
            if cz < h + 0.05 and abs(cx) < rho0 + 0.1:
                continue
            obj |= (Xm - cx) ** 2 + (Zm - cz) ** 2 < (rng.uniform(2, 5) / scale) ** 2
    level = np.where(obj, dark, air)
    if reflection:  # glass a shade lighter than the sphere, its mirror image dark in it
        level = np.where(glass_mask & ~obj_ref, 0.35, level)
    if bright_spot:
        spot = (Xm ** 2 + (Zm - 0.45 * h) ** 2) < (0.15 * min(h, rho0)) ** 2
        level = np.where(spot, 0.7, level)
    img = level.reshape(rows, ss, cols, ss).mean(axis=(1, 3))
    img = gaussian_filter(img, psf_px)
    yy, xx = np.mgrid[0:rows, 0:cols]
    img = img * (1.0 - gradient / 2 + gradient * (0.6 * xx / cols + 0.4 * yy / rows))
    img = img + rng.normal(scale=noise, size=img.shape)
    if inverted:
        img = 1.0 - img
    full = 2**bits - 1
    out = np.clip(np.round(img * full), 0, full).astype(np.uint8 if bits == 8 else np.uint16)
    # truth: the contact points and the glass line in pixels (rows down)
    contacts = []
    for sign in (-1.0, 1.0):
        xm = sign * rho0
        xc, zc = math.cos(t) * xm, math.sin(t) * xm
        contacts.append((col0 + xc * scale, row0 - zc * scale))
    slope = -math.tan(t)
    truth = {"contact_px": contacts, "tilt_deg": tilt_deg, "pixel_size": pixel_size, "R0": R0,
             "glass_row": (slope, row0 - slope * col0)}
    return out, truth


def synthetic_edge(profile, R0=30.0, tilt_deg=0.0, shift=(0.0, 0.0), noise=0.005, points=2000,
                   substrate=1.0, rng=None):
    """Side-view edge points of a solved profile, as an edge detector would give
    them: both sides, flat substrate of length ``substrate`` (units of R0) on
    either side, uneven sampling, Gaussian noise of ``noise * R0``, tilted and
    shifted.  The simple generator (uniform sampling along the whole
    edge); :func:`sample_edge` samples the parts the way detectors do."""
    rng = np.random.default_rng(rng)
    rho0 = profile[0, 0]
    left_sub = np.column_stack([np.linspace(-rho0 - substrate, -rho0, 50), np.zeros(50)])
    right_sub = np.column_stack([np.linspace(rho0, rho0 + substrate, 50), np.zeros(50)])
    left = np.column_stack([-profile[:, 0], profile[:, 1]])
    right = np.column_stack([profile[::-1, 0], profile[::-1, 1]])
    path = np.vstack([left_sub, left, right, right_sub])
    seg = np.hypot(np.diff(path[:, 0]), np.diff(path[:, 1]))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.sort(rng.uniform(0, s[-1], points))
    pts = np.column_stack([np.interp(u, s, path[:, 0]), np.interp(u, s, path[:, 1])]) * R0
    pts += rng.normal(scale=noise * R0, size=pts.shape)
    t = math.radians(tilt_deg)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    pts = pts @ rot.T + np.asarray(shift)
    return pts[:, 0], pts[:, 1]


def render_field(spheres, pixel_size=0.2, shape=(600, 1600), *, glass_row=0.8, psf_px=1.5,
                 noise=0.02, gradient=0.25, vignette=0.0, tilt_deg=0.0, air=0.85, dark=0.12,
                 dust=0, bits=8, supersample=3, rng=None):
    """A field of view with several spheres on one glass, as a 2-D integer array.

    Parameters
    ----------
    spheres : sequence of (profile, R0, x)
        Each sphere's solved profile ``(rho, z)`` [R0], its radius and the column
        of its axis, all lengths in the unit of ``pixel_size`` (``x`` from the
        image's left edge; a sphere may reach beyond a border).
    shape : (int, int)
        Rows and columns.
    glass_row : float
        Height of the glass's top at the image's centre, as a fraction of the rows
        from the top (spheres taller than that are clipped by the top border).
    vignette : float
        Relative darkening at the image's corners (a bright centre).
    dust : int
        Dark specks of 2-5 px radius in the air and on the glass.
    tilt_deg, psf_px, noise, gradient, air, dark, bits :
        As in :func:`render_side_view`.

    Returns
    -------
    image : numpy.ndarray
    truth : list of dict
        One per sphere, left to right as given: ``axis_px`` (the axis' column and
        the glass row under it), ``contact_px`` (left and right contacts, columns
        and rows), ``R0``, ``whole`` (inside the frame) and ``cut`` (which border
        cuts it: ``"left"``, ``"right"``, ``"top"`` or None).
    """
    from scipy.ndimage import gaussian_filter

    rng = np.random.default_rng(rng)
    rows, cols = shape
    ss = supersample
    t = math.radians(tilt_deg)
    col_c, row_c = cols / 2.0, glass_row * rows
    specks = [(rng.uniform(0, cols), rng.uniform(0.05 * rows, row_c + 0.1 * rows),
               rng.uniform(2.0, 5.0)) for _ in range(int(dust))]
    img = np.empty((rows, cols))
    for r0 in range(0, rows, 64):                  # strips: a full supersampled grid is GBs
        r1 = min(r0 + 64, rows)
        cc, rr = np.meshgrid((np.arange(cols * ss) + 0.5) / ss,
                             r0 + (np.arange((r1 - r0) * ss) + 0.5) / ss)
        X, Z = (cc - col_c) * pixel_size, (row_c - rr) * pixel_size
        Xm = math.cos(t) * X + math.sin(t) * Z + col_c * pixel_size   # along the glass
        Zm = -math.sin(t) * X + math.cos(t) * Z                       # up from it
        obj = Zm < 0
        for profile, R0, x in spheres:
            obj |= _silhouette(profile, (Xm - x) / R0, Zm / R0)
        for sc, sr, rad in specks:
            obj |= (cc - sc) ** 2 + (rr - sr) ** 2 < rad**2
        level = np.where(obj, dark, air)
        img[r0:r1] = level.reshape(r1 - r0, ss, cols, ss).mean(axis=(1, 3))
    img = gaussian_filter(img, psf_px)
    yy, xx = np.mgrid[0:rows, 0:cols]
    img = img * (1.0 - gradient / 2 + gradient * (0.6 * xx / cols + 0.4 * yy / rows))
    if vignette:
        rad2 = ((xx - cols / 2) / (cols / 2)) ** 2 + ((yy - rows / 2) / (rows / 2)) ** 2
        img = img * (1.0 - vignette * rad2 / 2)
    img = img + rng.normal(scale=noise, size=img.shape)
    full = 2**bits - 1
    out = np.clip(np.round(img * full), 0, full).astype(np.uint8 if bits == 8 else np.uint16)

    def to_px(x_along, z_up):
        X = x_along - col_c * pixel_size
        return (col_c + (math.cos(t) * X - math.sin(t) * z_up) / pixel_size,
                row_c - (math.sin(t) * X + math.cos(t) * z_up) / pixel_size)

    truth = []
    for profile, R0, x in spheres:
        half = float(np.max(profile[:, 0])) * R0
        ends = [to_px(x + s * half, z) for s in (-1, 1) for z in (0.0, float(profile[-1, 1]) * R0)]
        apex = to_px(x, float(profile[-1, 1]) * R0)
        cut = ("left" if min(e[0] for e in ends) < 1 else "right" if max(e[0] for e in ends) > cols - 2
               else "top" if apex[1] < 1 else None)
        truth.append({"axis_px": to_px(x, 0.0), "R0": R0, "whole": cut is None, "cut": cut,
                      "contact_px": [to_px(x + s * float(profile[0, 0]) * R0, 0.0) for s in (-1, 1)]})
    return out, truth


def liquid_cap(theta_deg, points=400):
    """A liquid's spherical cap of volume ``4 pi / 3`` with contact angle ``theta_deg``
    (exact), as ``(rho, z)`` from the contact line to the apex [R0]."""
    th = math.radians(theta_deg)
    R = (4 / (2 - 3 * math.cos(th) + math.cos(th) ** 3)) ** (1 / 3)
    t = np.linspace(th, 0, points)
    return np.column_stack([R * np.sin(t), R * (np.cos(t) - math.cos(th))])


def offset_profile(profile, distance):
    """``profile`` moved out along its normal by ``distance`` [R0] (an outline traced
    that far out), kept above the glass."""
    t = np.gradient(profile, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    out = profile + distance * np.column_stack([t[:, 1], -t[:, 0]])
    out[:, 1] = np.maximum(out[:, 1], 0.0)
    return out


def stretched(image, factor):
    """``image`` stretched along its columns by ``factor`` (a pixel-aspect error)."""
    from skimage.transform import resize
    rows, cols = image.shape
    out = resize(image.astype(float), (rows, int(round(cols * factor))), order=1,
                 preserve_range=True)
    return out.astype(image.dtype)
