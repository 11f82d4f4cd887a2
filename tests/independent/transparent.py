"""Brightfield side views of transparent adhered spheres, drawn here, with their truth.

A transparent bead in a liquid of near refractive index (or any weakly refracting
bead) does not look like a dark body on bright air: its inside is as bright as the air
(or brighter), a dark rim of 0.5-3 um runs along its outline, a bright focal spot sits
inside and a faint bright halo (the Becke line) just outside.  This module renders such
views, and the classic looks (a dark silhouette, a thick lensing rim around a bright
inside) for comparison, so that the package's reading of outlines can be tested on
images it did not make.

It shares no code with the package's reading or fitting (nothing of
``xec_nlp.measure``): numpy, scipy.ndimage, scipy.spatial and matplotlib.path only.  The
*shapes* are the truth a fit must recover, so they come from the physical model,
``xec_nlp.solve_xec(k, w, b=b_over_k * k).profile`` (imported when a sphere is given by
``k, w`` and no profile of its own).

Conventions
-----------
* Images are 2-D arrays, rows down, the glass band at the bottom.  Pixel ``(row, col)``
  has its centre at the coordinates ``(col, row)`` and covers ``col - 0.5 .. col + 0.5``
  (numpy's and scikit-image's convention); every position in the truth is in these
  coordinates, as ``(column, row)``.
* The glass line passes through ``(cols / 2 - 0.5, glass_row)`` with direction
  ``(cos t, sin t)`` in ``(column, row)``; a positive tilt ``t`` makes it run down
  (towards higher rows) to the right.  A sphere's up is ``(sin t, -cos t)``.  A sphere
  is placed by ``x_um``, the distance along the glass line from the frame's left edge
  (column -0.5 at the centre row) to its axis' foot.
* Greys are in units of the air's brightness (1.0) before the illumination, the noise
  and the conversion to counts; with ``bits`` the air reads ``AIR_FRACTION`` of full
  scale.
* A sphere's look is a dict (:data:`LOOK` lists its keys and defaults); lengths in um.
  The rim's width is the depth at which its darkness has fallen to half (its inner
  fall-off is a half-cosine over ``rim_soft`` x that width, centred there).

Functions: :func:`render` (any scene), :func:`one_sphere`, :func:`field`,
:func:`issue_cases` (the views of the issue, named), :func:`signed_distance` (of points
to a sphere's outline, for checks), :func:`profile_um` (a sphere's solved shape).
"""
from __future__ import annotations

import functools
import math

import numpy as np
from matplotlib.path import Path
from scipy import ndimage
from scipy.spatial import cKDTree

#: Poisson ratio of the package's default library (its b/k = (1 - nu^2) / (4 (1 - 2 nu)) = 4.81)
NU = 0.48
B_OVER_K = (1 - NU**2) / (4 * (1 - 2 * NU))

#: where the air reads in an image of integers (a focal spot of 1.5x the air under 20 %
#: more light stays below full scale)
AIR_FRACTION = 0.55

#: A sphere's look (greys in the air's units, lengths in um).
LOOK = {
    "inside": 1.0,          # grey of the inside away from rim and spot (1.0-1.1; silhouette ~0.3)
    "rim_um": 1.0,          # width of the dark rim inside the outline (0: none)
    "rim_contrast": 0.5,    # its darkness, 1 - grey at the outline
    "rim_soft": 0.5,        # its inner fall-off, a fraction of its width
    "spot": 0.0,            # a focal spot's peak over the air (0.5: 1.5x the air; 0: none)
    "spot_at": "upper",     # "upper" (0.7 of the height on the axis) or "centre" (half the height)
    "spot_um": None,        # its horizontal sigma (default 0.15 R0; vertical 0.4 of it)
    "halo": 0.0,            # Becke line: the excess over the air just outside the outline
    "halo_um": 0.7,         # its e-fold length outward
}


# ---------------------------------------------------------------------------------------
# shapes


@functools.lru_cache(maxsize=64)
def _solved(k, w, b_over_k, n):
    import xec_nlp                      # the physical model only: the truth of the shapes
    return np.array(xec_nlp.solve_xec(float(k), float(w), b=b_over_k * float(k), n=int(n)).profile)


def profile_um(k, w, R0_um, b_over_k=B_OVER_K, n=400):
    """The solved profile ``(rho, z)`` [um], contact line ``(rho0, 0)`` to top ``(0, h)``."""
    return _solved(float(k), float(w), float(b_over_k), int(n)) * float(R0_um)


def _outline(prof):
    """The closed outline of a profile in the sphere's frame ``(X, Z)``: left contact, over
    the top, to the right contact (the chord along the glass not included)."""
    left = np.column_stack([-prof[:, 0], prof[:, 1]])
    right = prof[::-1]
    return np.vstack([left, right[1:]])


def _dense(curve, step):
    """``curve`` resampled every ``step`` of its arc length (its vertices kept)."""
    seg = np.linalg.norm(np.diff(curve, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    t = np.union1d(np.arange(0.0, s[-1], step), s)
    return np.column_stack([np.interp(t, s, curve[:, 0]), np.interp(t, s, curve[:, 1])])


class _Polyline:
    """Exact distances of points to a polyline (resampled every ``step``): the segments
    near the few vertices nearest to a guide point (a pixel's centre for its sub-points)."""

    def __init__(self, curve, step=0.5):
        self.v = _dense(curve, step)
        self.tree = cKDTree(self.v)

    def near(self, pts, reach):
        """Whether each point lies within ``reach`` of the curve's vertices."""
        return self.tree.query(pts, distance_upper_bound=reach)[0] < np.inf

    def segments(self, guides, k=2, window=8):
        """The candidate segments of points near ``guides`` (their starts, ends - starts
        and squared lengths, ``(N, S, ...)``): those next to the guides' k nearest vertices."""
        m = len(self.v)
        idx = self.tree.query(guides, k=min(k, m))[1].reshape(len(guides), -1)
        seg = idx[:, :, None] + np.arange(-window, window + 1)[None, None, :]
        seg = np.clip(seg.reshape(len(guides), -1), 0, m - 2)
        a = self.v[seg]
        ab = self.v[seg + 1] - a
        return a, ab, np.maximum(np.sum(ab * ab, axis=2), 1e-300)

    def distance(self, pts, seg=None):
        pts = np.asarray(pts, float).reshape(-1, 2)
        if len(pts) == 0:
            return np.zeros(0)
        a, ab, ab2 = self.segments(pts) if seg is None else seg
        apx = pts[:, None, 0] - a[..., 0]
        apy = pts[:, None, 1] - a[..., 1]
        t = np.clip((apx * ab[..., 0] + apy * ab[..., 1]) / ab2, 0.0, 1.0)
        gx = apx - t * ab[..., 0]
        gy = apy - t * ab[..., 1]
        return np.sqrt(np.min(gx * gx + gy * gy, axis=1))


def _inside(X, Z, prof):
    """Whether the points ``(X, Z)`` of the sphere's frame lie inside the sphere."""
    rho, z = prof[:, 0], prof[:, 1]
    if np.all(np.diff(z) > 0):            # one interval |X| <= rho(Z) a height
        return (Z >= 0) & (Z <= z[-1]) & (np.abs(X) <= np.interp(Z, z, rho))
    poly = np.vstack([_outline(prof), [[-rho[0], 0.0]]])
    return Path(poly).contains_points(np.column_stack([X.ravel(), Z.ravel()])).reshape(X.shape)


# ---------------------------------------------------------------------------------------
# the scene


class _Frame:
    """The scene's geometry: the glass line and the sphere frames on it (pixels)."""

    def __init__(self, shape, px, glass_row, tilt_deg):
        self.rows, self.cols = shape
        self.px = px
        self.t = math.radians(tilt_deg)
        self.c, self.s = math.cos(self.t), math.sin(self.t)
        self.xc, self.yc = self.cols / 2 - 0.5, float(glass_row)

    def glass_row(self, col):
        return self.yc + math.tan(self.t) * (np.asarray(col, float) - self.xc)

    def foot(self, x_um):
        """The image point ``(col, row)`` of the glass line at ``x_um`` from the frame's left."""
        d = x_um / self.px - 0.5 - self.xc         # along the line from its centre point [px]
        return self.xc + self.c * d, self.yc + self.s * d

    def to_image(self, foot, X, Z):
        return foot[0] + self.c * X + self.s * Z, foot[1] + self.s * X - self.c * Z

    def to_sphere(self, foot, col, row):
        dc, dr = col - foot[0], row - foot[1]
        return self.c * dc + self.s * dr, self.s * dc - self.c * dr


def _look_of(d_px, X, Z, inside, look, px, R0_px, h_px):
    """Grey (air = 1) of sphere points at signed distance ``d_px`` (outside > 0)."""
    grey = np.ones_like(d_px)
    out = ~inside
    if look["halo"]:
        grey[out] += look["halo"] * np.exp(-d_px[out] * px / look["halo_um"])
    base = np.full(int(inside.sum()), float(look["inside"]))
    if look["spot"]:
        sx = (look["spot_um"] / px) if look["spot_um"] else 0.15 * R0_px
        sz = 0.4 * sx
        zc = (0.7 if look["spot_at"] == "upper" else 0.5) * h_px
        g = np.exp(-0.5 * ((X[inside] / sx) ** 2 + ((Z[inside] - zc) / sz) ** 2))
        base = base + (1.0 + look["spot"] - base) * g
    if look["rim_um"] > 0:
        W = look["rim_um"] / px
        f = max(look["rim_soft"] * W, 1e-9)
        u = -d_px[inside]                                  # depth under the outline
        m = np.clip((u - (W - f / 2)) / f, 0.0, 1.0)
        m = 0.5 * (1 + np.cos(math.pi * m))                # 1 at the outline .. 0 past the rim
        base = base * (1 - m) + (1.0 - look["rim_contrast"]) * m
    grey[inside] = base
    return grey


def _band_px(look, px):
    """How far from the outline a look differs from the plain inside or air [px]."""
    rim = look["rim_um"] * (1 + look["rim_soft"] / 2) if look["rim_um"] > 0 else 0.0
    halo = 5 * look["halo_um"] if look["halo"] else 0.0
    return max(rim, halo) / px + 2.0


def _draw_sphere(img, frame, sph, look, glass_grey, mirror, ss):
    """Add one sphere's departure from the plain scene to ``img`` (pixels); its truth."""
    px = frame.px
    prof = sph["profile_um"] / px                          # (rho, z) [px]
    R0_px, h_px = sph["R0_um"] / px, prof[-1, 1]
    foot = frame.foot(sph["x_um"])
    curve = _outline(prof)
    band = _band_px(look, px)
    line = _Polyline(curve)
    # the pixels the sphere (and its mirror image) can touch
    lo_z = -h_px - band if mirror else -band
    box = np.array([[X, Z] for X in (-prof[:, 0].max() - band, prof[:, 0].max() + band)
                    for Z in (lo_z, h_px + band)])
    bc, br = frame.to_image(foot, box[:, 0], box[:, 1])
    c0, c1 = max(int(math.floor(bc.min())) - 1, 0), min(int(math.ceil(bc.max())) + 2, frame.cols)
    r0, r1 = max(int(math.floor(br.min())) - 1, 0), min(int(math.ceil(br.max())) + 2, frame.rows)
    if c1 > c0 and r1 > r0:
        cc, rr = np.meshgrid(np.arange(c0, c1, dtype=float), np.arange(r0, r1, dtype=float))
        Xp, Zp = frame.to_sphere(foot, cc, rr)
        Zp = np.abs(Zp) if mirror else Zp
        # pixels within reach of the outline: their sub-points get exact distances
        near = line.near(np.column_stack([Xp.ravel(), Zp.ravel()]), band + 1.5).reshape(cc.shape)
        seg = line.segments(np.column_stack([Xp[near], Zp[near]]))
        sub = (np.arange(ss) + 0.5) / ss - 0.5
        dev = np.zeros((r1 - r0, c1 - c0))
        for a in sub:
            for b in sub:
                X, Z = frame.to_sphere(foot, cc + b, rr + a)
                below = Z < 0
                Zm = np.abs(Z) if mirror else Z
                ins = _inside(X, Zm, prof)
                d = np.full(X.shape, np.inf)
                d[ins] = -np.inf
                if near.any():
                    dist = line.distance(np.column_stack([X[near], Zm[near]]), seg)
                    d[near] = np.where(ins[near], -dist, dist)
                far_in = np.isneginf(d)
                d[far_in] = -1e9
                d[np.isposinf(d)] = 1e9
                grey = _look_of(d, X, Zm, ins, look, px, R0_px, h_px) - 1.0
                grey[below] = grey[below] * glass_grey * mirror if mirror else 0.0
                dev += grey
        img[r0:r1, c0:c1] += dev / ss**2
    # truth
    left = frame.to_image(foot, -prof[0, 0], 0.0)
    right = frame.to_image(foot, prof[0, 0], 0.0)
    oc, orow = frame.to_image(foot, curve[:, 0], curve[:, 1])
    cut = ("left" if oc.min() < 0 else "right" if oc.max() > frame.cols - 1
           else "top" if orow.min() < 0 else "bottom" if max(left[1], right[1]) > frame.rows - 1
           else None)
    return {"k": sph.get("k"), "w": sph.get("w"), "b": sph.get("b"), "R0_um": sph["R0_um"],
            "h_um": float(sph["profile_um"][-1, 1]),
            "contact_radius_um": float(sph["profile_um"][0, 0]),
            "width_um": 2 * float(sph["profile_um"][:, 0].max()),
            "x_um": sph["x_um"], "foot_px": (float(foot[0]), float(foot[1])),
            "contacts_px": ((float(left[0]), float(left[1])), (float(right[0]), float(right[1]))),
            "outline_px": np.column_stack([oc, orow]),
            "whole": cut is None, "cut": cut, "look": dict(look),
            "tilt_deg": math.degrees(frame.t), "pixel_size": px}


def render(spheres, *, shape, pixel_size, glass_row=None, tilt_deg=0.0, glass_grey=0.45,
           mirror=0.0, look=None, psf_px=1.0, snr=50.0, noise="poisson", light=0.0,
           light_angle_deg=None, bits=8, seed=0, ss=4):
    """Render a scene of spheres on a glass.

    Parameters
    ----------
    spheres : list of dict
        Each with ``R0_um``, ``x_um`` (see the conventions) and either ``k, w`` (and
        optionally ``b_over_k``, default :data:`B_OVER_K`; the shape solved) or
        ``profile_um`` (``(n+1, 2)`` ``(rho, z)`` [um]); optionally ``look``, a dict
        overriding the scene's look for that sphere.
    shape : (rows, cols)
    pixel_size : float
        um a pixel.
    glass_row : float, optional
        Row of the glass line at the frame's centre column (default 0.85 of the rows).
    tilt_deg : float
        The whole scene's tilt (positive: the glass runs down to the right).
    glass_grey : float
        The glass band's grey (air = 1).
    mirror : float
        Strength of the spheres' mirror images in the glass (0: none; 0.3: faint).
    look : dict, optional
        Keys of :data:`LOOK` to change, for every sphere.
    psf_px : float
        Gaussian PSF sigma [px] (0: none).
    snr : float or None
        Air level over the noise's sigma there (None: no noise).
    noise : {"poisson", "gaussian"}
    light : float
        Uneven illumination: a linear ramp of the light by this fraction over the frame.
    light_angle_deg : float, optional
        The ramp's direction (default: drawn from the seed).
    bits : {8, 16} or None
        Output integers with the air at :data:`AIR_FRACTION` of full scale, or floats
        (air = 1 before the illumination) for None.
    seed : int
        Seeds the noise and the ramp's direction: equal calls give equal images.
    ss : int
        Supersampling per pixel side.

    Returns
    -------
    image : ndarray
    truth : list of dict
        Per sphere, left to right as given: ``k, w, b, R0_um, h_um, contact_radius_um,
        width_um, x_um``, ``foot_px`` (axis' foot, ``(col, row)``), ``contacts_px``
        (left and right contact points, ``(col, row)`` each), ``outline_px`` (the outline
        from the left contact over the top to the right one, ``(N, 2)`` ``(col, row)``),
        ``whole`` and ``cut`` (the border crossing the outline or holding a contact:
        "left", "right", "top", "bottom", or None), ``look``, ``tilt_deg``,
        ``pixel_size``, ``number`` (1, 2, ...), and the scene's ``air_level`` (the air's
        grey in the output's units, before the illumination).
    """
    rows, cols = int(shape[0]), int(shape[1])
    rng = np.random.default_rng(seed)
    px = float(pixel_size)
    frame = _Frame((rows, cols), px, 0.85 * rows if glass_row is None else glass_row, tilt_deg)
    base_look = {**LOOK, **(look or {})}
    unknown = set(base_look) - set(LOOK)
    if unknown:
        raise ValueError(f"unknown look keys {sorted(unknown)}")
    # air above the glass line, glass below: exact area per sub-column of each pixel
    img = np.zeros((rows, cols))
    sub = (np.arange(ss) + 0.5) / ss - 0.5
    r = np.arange(rows, dtype=float)[:, None]
    for b in sub:
        line = frame.glass_row(np.arange(cols) + b)[None, :]
        img += np.clip(r + 0.5 - line, 0.0, 1.0)
    glass = img / ss
    img = 1.0 - glass + glass_grey * glass
    truth = []
    for number, sph in enumerate(spheres, start=1):
        sph = dict(sph)
        if "profile_um" not in sph:
            sph["b"] = sph.get("b_over_k", B_OVER_K) * sph["k"]
            sph["profile_um"] = profile_um(sph["k"], sph["w"], sph["R0_um"],
                                           sph.get("b_over_k", B_OVER_K))
        sph_look = {**base_look, **sph.get("look", {})}
        t = _draw_sphere(img, frame, sph, sph_look, glass_grey, mirror, ss)
        t["number"] = number
        truth.append(t)
    if psf_px:
        img = ndimage.gaussian_filter(img, psf_px, mode="nearest")
    angle = math.radians(rng.uniform(0, 360) if light_angle_deg is None else light_angle_deg)
    if light:
        yy, xx = np.mgrid[0:rows, 0:cols]
        ramp = math.cos(angle) * xx / max(cols - 1, 1) + math.sin(angle) * yy / max(rows - 1, 1)
        ramp = (ramp - ramp.min()) / max(np.ptp(ramp), 1e-12)
        img = img * (1 + light * (ramp - 0.5))
    if snr:
        if noise == "poisson":
            img = rng.poisson(np.clip(img, 0, None) * snr**2) / snr**2
        elif noise == "gaussian":
            img = img + rng.normal(0.0, 1.0 / snr, img.shape)
        else:
            raise ValueError(f"noise must be 'poisson' or 'gaussian', got {noise!r}")
    air = 1.0
    if bits:
        if bits not in (8, 16):
            raise ValueError(f"bits must be 8, 16 or None, got {bits!r}")
        full = 2**bits - 1
        air = AIR_FRACTION * full
        img = np.clip(np.round(img * air), 0, full).astype(np.uint8 if bits == 8 else np.uint16)
    for t in truth:
        t["air_level"] = air
    return img, truth


def signed_distance(sphere_truth, col, row):
    """Signed distance [px] of image points to a sphere's outline (from its truth), before
    any blur: negative inside, positive outside (the chord along the glass not counted as
    outline; points under the glass are measured to their mirror image's outline)."""
    t = math.radians(sphere_truth["tilt_deg"])
    c, s = math.cos(t), math.sin(t)
    fc, fr = sphere_truth["foot_px"]
    col, row = np.asarray(col, float), np.asarray(row, float)
    X = c * (col - fc) + s * (row - fr)
    Z = np.abs(s * (col - fc) - c * (row - fr))
    oc, orow = sphere_truth["outline_px"][:, 0], sphere_truth["outline_px"][:, 1]
    curve = np.column_stack([c * (oc - fc) + s * (orow - fr), s * (oc - fc) - c * (orow - fr)])
    prof = curve[len(curve) // 2:][::-1]                  # (rho, z): right contact .. top
    dist = _Polyline(curve).distance(np.column_stack([X.ravel(), Z.ravel()]))
    ins = _inside(X.ravel(), Z.ravel(), prof)
    return np.where(ins, -dist, dist).reshape(X.shape)


# ---------------------------------------------------------------------------------------
# presets


_RENDER_KEYS = {"glass_row", "tilt_deg", "glass_grey", "mirror", "psf_px", "snr", "noise", "light",
                "light_angle_deg", "bits", "seed", "ss"}


def _scene(spheres, px, margin_um, band_um, look, options):
    """Render spheres (with ``half_um`` and ``h_um``) in a frame that holds them with
    ``margin_um`` on each side and above, and a glass band of ``band_um`` below."""
    width = max(s["x_um"] + s["half_um"] for s in spheres) + margin_um
    top = max(s["h_um"] for s in spheres) + margin_um
    shape = (int(math.ceil((top + band_um) / px)), int(math.ceil(width / px)))
    extra = {key: options.pop(key) for key in list(options) if key in _RENDER_KEYS}
    look = {**look, **options}                       # the rest: keys of LOOK
    spheres = [{key: v for key, v in s.items() if key not in ("half_um", "h_um")} for s in spheres]
    extra.setdefault("glass_row", top / px - 0.5)
    return render(spheres, shape=shape, pixel_size=px, look=look, **extra)


def _placed(k, w, R0_um, x_um):
    prof = profile_um(k, w, R0_um)
    return {"k": float(k), "w": float(w), "R0_um": float(R0_um), "x_um": float(x_um),
            "profile_um": prof, "b": B_OVER_K * float(k), "half_um": float(prof[:, 0].max()),
            "h_um": float(prof[-1, 1])}


def one_sphere(rim_um=1.0, *, k=10.0, w=1.6, R0_um=20.0, pixel_size=0.16, rim_contrast=0.5,
               inside=1.0, spot=0.0, spot_at="upper", halo=0.0, kind="transparent",
               margin_um=None, tilt_deg=0.0, glass_grey=0.45, mirror=0.0, psf_px=1.0,
               snr=50.0, noise="poisson", light=0.0, bits=8, seed=0, **options):
    """One sphere in the middle of its frame (margins of ``margin_um``, default 0.6 R0, on
    each side and above; a glass band of 0.3 R0, at least 6 um, below).

    ``kind``: ``"transparent"`` (the look from the arguments), ``"silhouette"`` (the
    whole inside dark: grey ``1 - max(rim_contrast, 0.7)``, no rim, no spot) or
    ``"lensing"`` (the classic look: a rim of at least 5 um, contrast 0.75, around a
    bright inside with a focal spot at the centre).  Other keyword arguments: keys of
    :data:`LOOK`, or ``glass_row``, ``light_angle_deg``, ``ss`` of :func:`render`.
    Returns ``(image, truth)`` as :func:`render`.
    """
    look = dict(inside=inside, rim_um=rim_um, rim_contrast=rim_contrast, spot=spot,
                spot_at=spot_at, halo=halo)
    if kind == "silhouette":
        look.update(inside=1 - max(rim_contrast, 0.7), rim_um=0.0, spot=0.0)
    elif kind == "lensing":
        look.update(rim_um=max(rim_um, 5.0), rim_contrast=0.75, spot=spot or 0.4, spot_at="centre")
    elif kind != "transparent":
        raise ValueError(f"kind must be 'transparent', 'silhouette' or 'lensing', got {kind!r}")
    margin = 0.6 * R0_um if margin_um is None else margin_um
    sph = _placed(k, w, R0_um, 0.0)
    sph["x_um"] = margin + sph["half_um"]
    return _scene([sph], pixel_size, margin, max(0.3 * R0_um, 6.0), look,
                  dict(options, tilt_deg=tilt_deg, glass_grey=glass_grey, mirror=mirror,
                       psf_px=psf_px, snr=snr, noise=noise, light=light, bits=bits, seed=seed))


def field(n_spheres=4, *, R0_um=(6.0, 45.0), k=None, k_per_um=0.4, w=1.7, pixel_size=0.16,
          rim_um=1.6, rim_contrast=0.5, inside=1.0, spot=0.0, halo=0.0, gap_R0=(0.3, 1.2),
          looks=None, shift_um=0.0, tilt_deg=0.0, glass_grey=0.45, mirror=0.0, psf_px=1.0,
          snr=50.0, noise="poisson", light=0.0, bits=8, seed=0, **options):
    """A polydisperse field: ``n_spheres`` (3-5) on one glass, with gaps, left to right.

    ``R0_um``: a tuple ``(smallest, largest)`` (the radii spread geometrically between
    them, in an order drawn from ``seed``) or a list of radii (then ``n_spheres`` is its
    length).  The material: ``k`` a number (the same k for all) or a list (one per
    sphere; so may ``w`` be), else ``k = k_per_um x R0`` (one material: the same K /
    gamma).  The gap between neighbours: ``gap_R0`` (a range drawn from) x the larger
    radius.  ``looks``: per-sphere dicts of :data:`LOOK` keys (or None) over the common
    look.  ``shift_um`` moves every sphere left (beyond the margin, 0.4 of the largest
    radius and at least 8 um, the first one is cut by the left border).  Other keyword
    arguments as for :func:`one_sphere`.  Returns ``(image, truth)`` as :func:`render`.
    """
    rng = np.random.default_rng(10_000 + seed)
    if isinstance(R0_um, tuple) and len(R0_um) == 2:
        radii = np.geomspace(R0_um[0], R0_um[1], n_spheres)[rng.permutation(n_spheres)]
    else:
        radii = np.asarray(R0_um, float)
    n = len(radii)
    ks = k_per_um * radii if k is None else np.broadcast_to(np.asarray(k, float), (n,))
    ws = np.broadcast_to(np.asarray(w, float), (n,))
    margin = max(0.4 * radii.max(), 8.0)
    spheres, x = [], margin - shift_um
    for j in range(n):
        sph = _placed(ks[j], ws[j], radii[j], 0.0)
        if spheres:
            x += rng.uniform(*gap_R0) * max(radii[j], radii[j - 1])
        sph["x_um"] = x + sph["half_um"]
        x = sph["x_um"] + sph["half_um"]
        if looks is not None and looks[j]:
            sph["look"] = dict(looks[j])
        spheres.append(sph)
    look = dict(inside=inside, rim_um=rim_um, rim_contrast=rim_contrast, spot=spot, halo=halo)
    return _scene(spheres, pixel_size, margin, max(0.25 * radii.max(), 6.0), look,
                  dict(options, tilt_deg=tilt_deg, glass_grey=glass_grey, mirror=mirror,
                       psf_px=psf_px, snr=snr, noise=noise, light=light, bits=bits, seed=seed))


def issue_cases():
    """The issue's views, as ``[(name, draw)]`` with ``draw(seed) -> (image, truth)``: a
    field of four spheres R0 6-45 um with a 1.6 um rim at 0.16 um a pixel; one sphere R0
    20 um with a 1 um rim; a 2.5 um rim with and without a focal spot; rims of 0.5, 1, 2
    and 3 um; half-contrast rims in noise; a small tilt with a halo; a brighter inside
    with spot, halo, mirror image and uneven light; three materials; a sphere cut by the
    left border; and the controls (lensing rims of 6 and 8 um, a dark silhouette)."""
    one = one_sphere
    return [
        ("four spheres R0 6-45 um, 1.6 um rim, 0.16 um/px",
         lambda s: field(4, R0_um=(6.0, 45.0), rim_um=1.6, pixel_size=0.16, seed=s)),
        ("one sphere R0 20 um, 1 um rim", lambda s: one(1.0, R0_um=20.0, seed=s)),
        ("2.5 um rim, no spot", lambda s: one(2.5, R0_um=20.0, pixel_size=0.2, seed=s)),
        ("2.5 um rim, focal spot 1.5x the air",
         lambda s: one(2.5, R0_um=20.0, pixel_size=0.2, spot=0.5, seed=s)),
        ("rim 0.5 um", lambda s: one(0.5, R0_um=15.0, k=5.0, w=1.8, seed=s)),
        ("rim 1 um", lambda s: one(1.0, R0_um=15.0, k=5.0, w=1.8, seed=s)),
        ("rim 2 um", lambda s: one(2.0, R0_um=15.0, k=5.0, w=1.8, seed=s)),
        ("rim 3 um", lambda s: one(3.0, R0_um=15.0, k=5.0, w=1.8, seed=s)),
        ("half-contrast 1 um rim, SNR 20",
         lambda s: one(1.0, R0_um=20.0, rim_contrast=0.25, snr=20, seed=s)),
        ("half-contrast 1.6 um rims, three spheres, SNR 30, PSF 1.5 px",
         lambda s: field(3, R0_um=(8.0, 30.0), rim_contrast=0.25, snr=30, psf_px=1.5, seed=s)),
        ("tilt 1.5 deg, 1 um rim, halo +10 %",
         lambda s: one(1.0, R0_um=20.0, tilt_deg=1.5, halo=0.1, seed=s)),
        ("inside +10 %, 1.5 um rim, spot, halo, mirror, light 20 %, 16 bit",
         lambda s: one(1.5, R0_um=25.0, pixel_size=0.25, inside=1.1, spot=0.4, halo=0.08,
                       mirror=0.3, light=0.2, bits=16, noise="gaussian", seed=s)),
        ("three materials, 1.2 um rims, 0.3 um/px",
         lambda s: field(3, R0_um=[12.0, 30.0, 18.0], k=[3.0, 20.0, 8.0], w=[1.9, 1.5, 1.7],
                         rim_um=1.2, pixel_size=0.3, seed=s)),
        ("three spheres, the first cut by the left border",
         lambda s: field(3, R0_um=[20.0, 15.0, 10.0], rim_um=1.0, pixel_size=0.2, shift_um=25.0,
                         seed=s)),
        ("control: lensing, 6 um rim around a bright inside",
         lambda s: one(6.0, R0_um=25.0, pixel_size=0.25, kind="lensing", seed=s)),
        ("control: lensing, 8 um rim", lambda s: one(8.0, R0_um=30.0, pixel_size=0.3,
                                                     kind="lensing", seed=s)),
        ("control: dark silhouette", lambda s: one(1.0, R0_um=20.0, kind="silhouette", seed=s)),
    ]
