"""Transparent spheres: a dark rim of 0.5-3 um around an inside as bright as the air.

Test data: ``tests/independent/transparent.py``, a renderer that shares no code with the
reading or the fit (a signed distance to the solved outline, 4x supersampled; focal spot,
Becke halo, mirror image, Poisson or Gaussian noise, 8 or 16 bit), its shapes solved at
n = 400; fitted with an n = 100 library and model, as ``tests/test_field.py`` does.  Every
whole sphere must be within the issue's tolerances (``within``: k 10 %, w 0.02, R0 1 %,
or an error within 2.5 sigma with that sigma at most 2.5x the tolerance), every cut one
refused for being cut; the dark silhouette and the thick lensing rim still fit.
"""
import math

import numpy as np
import pytest

import xec_nlp
from tolerances import within
from independent import transparent as tr

pytest.importorskip("skimage")


@pytest.fixture(scope="module")
def library(field_library):
    return field_library


@pytest.fixture(scope="module")
def model():
    return xec_nlp.XECModel(n=100)


def fitted(image, truth, library, model, turned=0):
    """Fit the view (turned by ``turned`` quarter turns) and check every sphere of its truth:
    a whole one fitted within, a cut one refused as cut.  Returns the FieldFit."""
    from xec_nlp.measure.fit.field import fit_field
    px = truth[0]["pixel_size"]
    view = np.rot90(image, turned) if turned else image
    result = fit_field(view, px, library, model=model)
    rows, cols = image.shape
    for t in truth:
        fc, fr = t["foot_px"]
        near = []
        for s in result.spheres:                     # back to the rendered frame's pixels
            x, y = s.x_px, s.y_px
            if turned % 4 == 2:
                x, y = cols - 1 - x, rows - 1 - y
            near.append((math.hypot(x - fc, y - fr), s))
        dist, s = min(near, key=lambda p: p[0])
        # a cut sphere is placed at the middle of what is seen of it
        reach = (0.5 if t["whole"] else 1.0) * t["R0_um"] / px
        assert dist < reach, (t["R0_um"], dist, [(s.x_px, s.reason) for s in result.spheres])
        if not t["whole"]:
            assert s.fit is None and f"cut by the {t['cut']} border" in s.reason, (t["cut"], s.reason)
            continue
        assert s.fit is not None, (t["R0_um"], s.reason)
        f = s.fit
        assert within(f, t["k"], t["w"], t["R0_um"]), (t["R0_um"], t["k"], t["w"], f.k, f.k_std,
                                                       f.w, f.w_std, f.R0, f.R0_std, f.flags)
    assert len(result.spheres) == len(truth), [(s.x_px, s.reason) for s in result.spheres]
    return result


RIMS = {
    # rim [um], pixel size [um], options
    "0.5 um rim at 0.3 um/px": (0.5, 0.3, {}),
    "0.5 um rim at 0.1 um/px, halo": (0.5, 0.1, dict(halo=0.1)),
    "1 um rim, focal spot": (1.0, 0.16, dict(spot=0.5)),
    "2 um rim, focal spot and halo": (2.0, 0.2, dict(spot=0.5, halo=0.1)),
    "3 um rim, halo": (3.0, 0.3, dict(halo=0.08)),
}


@pytest.mark.parametrize("name", list(RIMS))
def test_a_sphere_with_a_thin_rim_fits(name, library, model):
    rim, px, opts = RIMS[name]
    image, truth = tr.one_sphere(rim, R0_um=15.0, k=5.0, w=1.8, pixel_size=px, seed=1, **opts)
    fitted(image, truth, library, model)


def test_a_polydisperse_field_of_four_rims(library, model):
    image, truth = tr.field(4, R0_um=(6.0, 30.0), rim_um=1.6, pixel_size=0.2, spot=0.4, halo=0.06,
                            seed=2)
    result = fitted(image, truth, library, model)
    assert len(result.fits) == 4


def test_five_spheres_of_three_materials_and_one_cut_by_the_border(library, model):
    image, truth = tr.field(5, R0_um=(6.0, 24.0), rim_um=1.0, pixel_size=0.2, shift_um=20.0,
                            w=[1.6, 1.8, 1.7, 1.6, 1.8], seed=3)
    assert not truth[0]["whole"] and all(t["whole"] for t in truth[1:])
    fitted(image, truth, library, model)


def test_half_contrast_rims_in_noise(library, model):
    image, truth = tr.one_sphere(1.0, R0_um=20.0, rim_contrast=0.25, snr=20, seed=0)
    fitted(image, truth, library, model)
    image, truth = tr.field(3, R0_um=(8.0, 24.0), rim_contrast=0.25, snr=30, psf_px=1.5,
                            pixel_size=0.2, seed=0)
    fitted(image, truth, library, model)


def test_a_small_tilt_and_a_brighter_inside_with_mirror_and_uneven_light(library, model):
    image, truth = tr.one_sphere(1.0, R0_um=20.0, tilt_deg=1.5, halo=0.1, pixel_size=0.2, seed=4)
    fitted(image, truth, library, model)
    image, truth = tr.one_sphere(1.5, R0_um=25.0, pixel_size=0.25, inside=1.1, spot=0.4,
                                 halo=0.08, mirror=0.3, light=0.2, bits=16, noise="gaussian",
                                 tilt_deg=-2.0, seed=5)
    fitted(image, truth, library, model)


def test_the_glass_side_comes_from_the_band_and_a_bright_rim_reads_inverted(library, model):
    """Turned by half a turn, the glass is brought back to the bottom by the band (the dark
    mass of a rim is no guide); a bright rim on dark air (the image inverted) is read as
    the dark one."""
    image, truth = tr.one_sphere(1.6, R0_um=15.0, k=5.0, w=1.8, pixel_size=0.2, seed=6)
    fitted(image, truth, library, model, turned=2)
    fitted(image.max() - image, truth, library, model)
    fitted(image.max() - image, truth, library, model, turned=2)
    image, truth = tr.one_sphere(1.0, R0_um=20.0, rim_contrast=0.25, snr=20, seed=0)
    result = fitted(image, truth, library, model, turned=2)       # half the contrast, too
    assert any("turned by 180 degrees" in w for w in result.fits[0].warnings), result.fits[0].warnings


@pytest.mark.parametrize("kind", ["silhouette", "lensing"])
def test_the_classic_looks_still_fit(kind, library, model):
    image, truth = tr.one_sphere(6.0 if kind == "lensing" else 1.0, R0_um=20.0, pixel_size=0.25,
                                 kind=kind, seed=7)
    fitted(image, truth, library, model)


def test_a_speck_of_dust_in_the_air_is_left_out_silently(library, model):
    """A small dark speck floating in the air is a speck, not an object "not standing on the
    glass"; its outline is left out; the sphere beside it fits."""
    image, truth = tr.field(3, R0_um=(8.0, 20.0), rim_um=1.2, pixel_size=0.25, seed=8)
    rows, cols = image.shape
    rr, cc = np.mgrid[0:rows, 0:cols]
    air = int(np.median(image[:5]))
    for r, c in ((8, cols // 3), (12, cols - 30)):                 # two specks high in the air
        image[(rr - r) ** 2 + (cc - c) ** 2 <= 4] = int(0.4 * air)
    result = fitted(image, truth, library, model)
    assert not any("not standing" in (s.reason or "") for s in result.spheres)
    assert any("speck" in w for w in result.warnings), result.warnings
    highest = max(float(f.edge_map.points[:, 1].max()) for f in result.fits)    # z up [um]
    assert highest < (rows - 1 - 18) * 0.25, highest       # nothing of the specks (rows 6-14)
