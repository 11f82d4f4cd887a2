"""Self-tests of tests/independent/transparent.py, the renderer of transparent spheres
(not of the package): where it puts the outline, the rim, the inside, the halo and the
spot, that a field's spheres stand apart, and that it is deterministic."""
import math

import numpy as np
import pytest
from scipy import ndimage

from independent import transparent as tr

CLEAN = dict(psf_px=0.0, snr=None, bits=None, light=0.0)


def _normals(truth, min_height_um=3.0, every=7):
    """Points of the truth outline (away from the glass) and their outward unit normals [px]."""
    out = truth["outline_px"]
    t = math.radians(truth["tilt_deg"])
    fc, fr = truth["foot_px"]
    height = (math.sin(t) * (out[:, 0] - fc) - math.cos(t) * (out[:, 1] - fr)) * truth["pixel_size"]
    tang = np.gradient(out, axis=0)
    nrm = np.column_stack([tang[:, 1], -tang[:, 0]])
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    flip = tr.signed_distance(truth, out[:, 0] + nrm[:, 0], out[:, 1] + nrm[:, 1]) < 0
    nrm[flip] *= -1
    keep = np.flatnonzero(height > min_height_um)[::every]
    return out[keep], nrm[keep]


def _profiles(img, pts, nrm, s):
    """Greys along each normal at signed offsets ``s`` [px] (outward positive)."""
    cols = pts[:, None, 0] + s[None, :] * nrm[:, None, 0]
    rows = pts[:, None, 1] + s[None, :] * nrm[:, None, 1]
    return ndimage.map_coordinates(img.astype(float), [rows, cols], order=1, mode="nearest")


def _crossing(s, g, level, start, step):
    """Where ``g`` first crosses ``level`` walking from index ``start`` by ``step`` (+-1)."""
    i = start
    while 0 <= i + step < len(s):
        a, b = g[i], g[i + step]
        if (a - level) * (b - level) <= 0 and a != b:
            return s[i] + (level - a) / (b - a) * (s[i + step] - s[i])
        i += step
    return math.nan


def _edges(img, truth, contrast, inside=1.0, span=None):
    """Per normal: the outer edge (half way from the rim's grey to the air) and the rim's
    inner edge (half way from its grey to the inside), both [px] from the truth outline."""
    px = truth["pixel_size"]
    span = span or (truth["look"]["rim_um"] / px * 1.6 + 4)
    s = np.arange(-span, 6.0, 0.02)
    pts, nrm = _normals(truth, min_height_um=3.0 + 1.2 * truth["look"]["rim_um"])
    g = _profiles(img, pts, nrm, s)
    rim = 1.0 - contrast
    outer, inner = [], []
    for row in g:
        i0 = int(np.argmin(np.abs(s + 0.5 * truth["look"]["rim_um"] / px)))   # mid-rim
        outer.append(_crossing(s, row, 0.5 * (rim + 1.0), i0, +1))
        inner.append(_crossing(s, row, 0.5 * (rim + inside), i0, -1))
    return np.array(outer), np.array(inner), g, s


@pytest.mark.parametrize("px, rim_um, contrast, tilt, psf, R0_um",
                         [(0.16, 1.6, 0.5, 0.0, 0.0, 12.0), (0.1, 1.0, 0.8, 1.5, 0.0, 12.0),
                          (0.25, 2.5, 0.2, -2.0, 1.0, 12.0), (0.2, 0.5, 0.25, 0.0, 0.0, 12.0),
                          (0.3, 3.0, 0.5, 0.0, 0.0, 6.0)])
def test_outline_and_rim_width_where_asked(px, rim_um, contrast, tilt, psf, R0_um):
    img, truth = tr.one_sphere(rim_um, k=0.4 * R0_um, w=1.7, R0_um=R0_um, pixel_size=px,
                               tilt_deg=tilt, rim_contrast=contrast, **{**CLEAN, "psf_px": psf})
    t = truth[0]
    outer, inner, g, s = _edges(img, t, contrast)
    assert np.all(np.isfinite(outer)) and len(outer) >= 5
    assert np.max(np.abs(outer)) < 0.3                      # the outline where the truth says
    assert np.max(np.abs(-inner - rim_um / px)) < 0.3       # the rim as wide as asked
    if not psf:                                             # its darkness as asked
        darkest = g[:, (s > -0.5 * rim_um / px) & (s < -0.5)].min(axis=1)
        assert np.all(np.abs(darkest - (1 - contrast)) < 0.01)


def test_signed_distance_zero_on_the_outline_and_sign():
    img, truth = tr.one_sphere(1.0, k=10.0, w=1.6, R0_um=10.0, pixel_size=0.2, tilt_deg=1.0,
                               **CLEAN)
    t = truth[0]
    out = t["outline_px"]
    assert np.max(np.abs(tr.signed_distance(t, out[:, 0], out[:, 1]))) < 1e-6
    fc, fr = t["foot_px"]
    h = t["h_um"] / t["pixel_size"]
    tt = math.radians(t["tilt_deg"])
    mid = (fc + math.sin(tt) * 0.5 * h, fr - math.cos(tt) * 0.5 * h)
    assert tr.signed_distance(t, *mid) < -0.4 * h
    assert tr.signed_distance(t, mid[0], 2.0) > 0
    # the contacts lie on the glass line, the axis' foot half way
    (lc, lr), (rc, rr) = t["contacts_px"]
    assert math.degrees(math.atan2(rr - lr, rc - lc)) == pytest.approx(1.0, abs=1e-9)
    assert (0.5 * (lc + rc), 0.5 * (lr + rr)) == pytest.approx((fc, fr), abs=1e-9)
    chord_um = math.hypot(rc - lc, rr - lr) * t["pixel_size"]
    assert chord_um == pytest.approx(2 * t["contact_radius_um"])


def test_inside_as_bright_as_asked_and_glass_band():
    img, truth = tr.one_sphere(1.0, k=10.0, w=1.6, R0_um=10.0, pixel_size=0.2, inside=1.08,
                               glass_grey=0.4, **CLEAN)
    t = truth[0]
    rr, cc = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    d = tr.signed_distance(t, cc, rr)
    deep = d < -(1.0 * 1.25 / 0.2 + 2)
    above = rr < t["foot_px"][1] - 2
    assert np.median(img[deep & above]) == pytest.approx(1.08, abs=0.002)
    assert np.median(img[(d > 3) & above]) == pytest.approx(1.0, abs=1e-9)
    assert np.median(img[rr > t["foot_px"][1] + 2]) == pytest.approx(0.4, abs=1e-9)
    # the glass line at half way between air and glass, where the truth puts it
    col = int(t["foot_px"][0] + (0.5 * t["width_um"] + 3.0) / 0.2)
    colv = img[:, col]
    row = _crossing(np.arange(len(colv), dtype=float), colv, 0.7, 0, +1)
    assert row == pytest.approx(t["foot_px"][1], abs=0.05)


def test_halo_outside_and_fading():
    img, truth = tr.one_sphere(1.0, k=10.0, w=1.6, R0_um=10.0, pixel_size=0.15, halo=0.12,
                               halo_um=0.7, **CLEAN)
    t = truth[0]
    s = np.arange(-8, 40, 0.1)
    pts, nrm = _normals(t)
    g = _profiles(img, pts, nrm, s)
    peak = s[np.argmax(g, axis=1)]
    assert np.all(peak > 0) and np.all(peak < 2.0)          # just outside the outline
    assert np.median(g.max(axis=1)) > 1.09
    assert np.all(g[:, s < -0.5] < 1.0)                     # nothing bright inside (the rim)
    far = g[:, np.argmin(np.abs(s - 5 * 0.7 / 0.15))]        # five e-folds out: the air
    assert np.all(np.abs(far - 1.0) < 0.002)


def test_focal_spot_in_the_upper_middle():
    img, truth = tr.one_sphere(2.5, k=10.0, w=1.6, R0_um=12.0, pixel_size=0.2, spot=0.5, **CLEAN)
    t = truth[0]
    r, c = np.unravel_index(np.argmax(img), img.shape)
    assert img[r, c] == pytest.approx(1.5, abs=0.01)
    fc, fr = t["foot_px"]
    h = t["h_um"] / t["pixel_size"]
    assert abs(c - fc) <= 1 and abs((fr - r) - 0.7 * h) <= 1
    assert tr.signed_distance(t, c, r) < 0


def test_silhouette_and_lensing_controls():
    img, truth = tr.one_sphere(1.0, k=10.0, w=1.6, R0_um=10.0, pixel_size=0.2, kind="silhouette",
                               **CLEAN)
    rr, cc = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    d = tr.signed_distance(truth[0], cc, rr)
    assert np.all(img[(d < -1) & (rr < truth[0]["foot_px"][1] - 2)] == pytest.approx(0.3))
    img, truth = tr.one_sphere(1.0, k=10.0, w=1.6, R0_um=12.0, pixel_size=0.25, kind="lensing",
                               **CLEAN)
    assert truth[0]["look"]["rim_um"] == 5.0 and truth[0]["look"]["spot"] > 0
    outer, inner, _, _ = _edges(img, truth[0], 0.75)
    assert np.max(np.abs(outer)) < 0.3 and np.max(np.abs(-inner - 5.0 / 0.25)) < 0.3


def test_field_spheres_apart_whole_and_polydisperse():
    img, truth = tr.field(4, R0_um=(6.0, 30.0), pixel_size=0.3, rim_um=1.6, **CLEAN)
    assert len(truth) == 4 and all(t["whole"] and t["cut"] is None for t in truth)
    assert sorted(round(t["R0_um"], 6) for t in truth)[::3] == [6.0, 30.0]
    assert all(t["k"] == pytest.approx(0.4 * t["R0_um"]) for t in truth)   # one material
    foot = sorted(t["foot_px"][0] for t in truth)
    assert foot == [t["foot_px"][0] for t in truth]          # numbered left to right
    for i, a in enumerate(truth):
        for b in truth[i + 1:]:
            gap = tr.signed_distance(a, b["outline_px"][:, 0], b["outline_px"][:, 1]).min()
            assert gap * a["pixel_size"] > 0.3 * min(a["R0_um"], b["R0_um"])
    # different materials
    img, truth = tr.field(3, R0_um=[8.0, 14.0, 10.0], k=[2.0, 12.0, 6.0], w=[1.9, 1.5, 1.7],
                          pixel_size=0.3, **CLEAN)
    assert [(t["k"], t["w"], t["R0_um"]) for t in truth] == [(2.0, 1.9, 8.0), (12.0, 1.5, 14.0),
                                                             (6.0, 1.7, 10.0)]
    assert all(t["b"] == pytest.approx(tr.B_OVER_K * t["k"]) for t in truth)
    # shifted left beyond its margin, the first sphere is cut by the left border
    img, truth = tr.field(3, R0_um=[8.0, 14.0, 10.0], k=[2.0, 12.0, 6.0], w=[1.9, 1.5, 1.7],
                          pixel_size=0.3, shift_um=12.0, **CLEAN)
    assert [t["cut"] for t in truth] == ["left", None, None] and not truth[0]["whole"]


def test_faint_mirror_image_in_the_glass():
    img, truth = tr.one_sphere(2.0, k=10.0, w=1.6, R0_um=10.0, pixel_size=0.2, mirror=0.3,
                               glass_grey=0.4, rim_contrast=0.5, **CLEAN)
    t = truth[0]
    rr, cc = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    d = tr.signed_distance(t, cc, rr)                       # under the glass: to the mirror image
    under = rr > t["foot_px"][1] + 2
    rim = under & (d < -3) & (d > -7)                       # the rim is 10 px wide
    assert rim.sum() > 50
    assert np.allclose(img[rim], 0.4 * (1 - 0.3 * 0.5), atol=1e-9)
    assert np.allclose(img[under & (d > 2)], 0.4, atol=1e-9)
    assert np.allclose(img[under & (d < -16)], 0.4, atol=1e-9)   # the inside as bright as the air


def test_deterministic_with_its_seed_and_integer_output():
    kw = dict(k=10.0, w=1.6, R0_um=8.0, pixel_size=0.25, spot=0.4, halo=0.08, light=0.2, snr=30,
              mirror=0.3, tilt_deg=0.7)
    a, ta = tr.one_sphere(1.0, seed=3, **kw)
    b, tb = tr.one_sphere(1.0, seed=3, **kw)
    c, _ = tr.one_sphere(1.0, seed=4, **kw)
    assert a.dtype == np.uint8 and np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.array_equal(ta[0]["outline_px"], tb[0]["outline_px"])
    d, td = tr.one_sphere(1.0, seed=3, bits=16, noise="gaussian", **{**kw, "light": 0.0})
    assert d.dtype == np.uint16
    air = np.median(d[:10])
    assert air == pytest.approx(td[0]["air_level"], rel=0.01)
    assert np.std(d[:10].astype(float)) / air == pytest.approx(1 / 30, rel=0.15)   # its SNR


def test_shares_no_code_with_the_reader():
    """Imports: numpy, scipy, matplotlib and the standard library; of xec_nlp only
    solve_xec (the physical shapes, the truth), nothing of xec_nlp.measure."""
    import ast
    import inspect
    tree = ast.parse(inspect.getsource(tr))
    roots, used = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
            assert not any(a.name.startswith("xec_nlp.") for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            roots.add((node.module or "").split(".")[0])
            assert not (node.module or "").startswith("xec_nlp")
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id == "xec_nlp":
            used.add(node.attr)
    assert roots <= {"__future__", "functools", "math", "numpy", "scipy", "matplotlib", "xec_nlp"}
    assert used == {"solve_xec"}
