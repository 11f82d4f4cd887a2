"""Fields of view, microscope files and error bars that hold when the model does not fit.

Test data: fields rendered by ``synthetic.render_field`` (no code shared with the fit)
from profiles solved at n = 400, fitted with an n = 100 library and model; analytic
spherical caps for liquid drops; TIFF files written with tifffile's own ImageJ and
OME writers.
"""
import csv
import math

import numpy as np
import pytest

import xec_nlp
from tolerances import within
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
pytest.importorskip("skimage")
tifffile = pytest.importorskip("tifffile")

B_OVER_K = lib_mod.b_over_k_from_poisson(lib_mod.PAPER_NU)
GAMMA, K_PA, W = 0.05, 6000.0, 1.8 * 0.05          # one material: k = K R0 / gamma


@pytest.fixture(scope="module")
def library(field_library):
    return field_library


@pytest.fixture(scope="module")
def model():
    return xec_nlp.XECModel(n=100)


def truth(k, w, **kw):
    return xec_nlp.solve_xec(k, w, b=B_OVER_K * k, n=400, **kw).profile


def layout(radii, gaps, first=None, px=0.4):
    """Spheres of the material in a row: ``(profile, R0, x)`` with ``gaps`` [R0 of the
    left one] between neighbouring feet; ``first``: the first axis' x."""
    spheres, x = [], first
    for i, R0 in enumerate(radii):
        prof = truth(K_PA * R0 * 1e-6 / GAMMA, W / GAMMA)
        half = float(prof[:, 0].max()) * R0
        if x is None:
            x = half + 30 * px
        elif i:
            prev_prof, prev_R0, prev_x = spheres[-1]
            x = prev_x + float(prev_prof[:, 0].max()) * prev_R0 + gaps[i - 1] * prev_R0 + half
        spheres.append((prof, R0, x))
    return spheres


FIELDS = {
    # radii [um], gaps [R0], first axis x [um] (None: whole), image (rows, cols), options
    "five, cut left and right, dust, tilt, 8 bit": (
        (10, 25, 15, 40, 12), (0.4, 2.0, 0.2, 1.0), -5.0, (300, 1400),
        dict(dust=8, tilt_deg=2.5, bits=8, glass_row=0.8)),
    # the top border 0.05 R0 under the 45 um sphere's apex (54.7 um high), 39 um under
    # the 70 um one's (91.8 um)
    "three, a clipped apex and one cut by the top, 16 bit, vignetting": (
        (20, 45, 70), (0.6, 0.5), None, (180, 1200),
        dict(bits=16, vignette=0.3, glass_row=(54.69 - 0.05 * 45) / 0.4 / 180)),
    "two small ones and one 60 um, uneven light": (
        (8, 12, 60), (1.5, 1.2), None, (360, 1300),
        dict(gradient=0.4, noise=0.03, glass_row=0.85)),
}


@pytest.mark.parametrize("name", list(FIELDS))
def test_every_whole_sphere_of_a_field_fits_and_every_cut_one_is_refused(name, library, model):
    from xec_nlp.measure.fit.field import fit_field
    radii, gaps, first, shape, opts = FIELDS[name]
    px = 0.4
    spheres = layout(radii, gaps, first, px)
    img, info = syn.render_field(spheres, px, shape, rng=3, **opts)
    result = fit_field(img, px, library, model=model)
    assert result.field is not None and len(result.spheres) == len(radii), \
        [(s.sphere, s.x_px, s.reason) for s in result.spheres]
    for (prof, R0, x), t, s in zip(spheres, info, result.spheres):    # both left to right
        if t["whole"] or (t["cut"] == "top" and R0 == 45):
            assert abs(s.x_px - t["axis_px"][0]) < 2.0 and abs(s.y_px - t["axis_px"][1]) < 2.0
            k = K_PA * R0 * 1e-6 / GAMMA
            assert s.fit is not None, s.reason
            assert within(s.fit, k, W / GAMMA, R0), (R0, s.fit.k, s.fit.k_std, s.fit.w,
                                                     s.fit.w_std, s.fit.R0, s.fit.R0_std)
        else:
            assert s.fit is None and f"cut by the {t['cut']} border" in s.reason, (t, s.reason)
    if "clipped" in name:
        clipped = min(result.spheres, key=lambda s: abs(s.x_px - info[1]["axis_px"][0]))
        assert any("clipped by the top border" in w for w in clipped.fit.warnings)


def test_a_field_of_one_material_gives_its_gamma_and_W(library, model):
    from xec_nlp.measure.fit.field import fit_field
    from xec_nlp.measure.population import fit_population
    spheres = layout((10, 18, 30, 45), (0.5, 0.8, 0.4), None)
    img, _ = syn.render_field(spheres, 0.4, (260, 1250), rng=5, dust=4, tilt_deg=1.0)
    fits = fit_field(img, 0.4, library, model=model).fits
    assert len(fits) == 4
    pop = fit_population(fits, K_PA)
    assert abs(pop.gamma / GAMMA - 1) < 0.03 and abs(pop.W / W - 1) < 0.03, (pop.gamma, pop.W)


def test_touching_and_floating_objects_are_refused_in_their_rows(library, model):
    from xec_nlp.measure.fit.field import fit_field
    a, b = layout((20, 20), (0.0,), None)
    b = (b[0], b[1], b[2] - 4.0)                  # feet overlapping: one outline, two tops
    c = layout((15,), (), a[2] + 160.0)[0]
    img, _ = syn.render_field([a, b, c], 0.4, (220, 1100), rng=1)
    # a dark disc in the air above the glass: not standing on it
    rr, cc = np.mgrid[0:220, 0:1100]
    img[(rr - 60) ** 2 + (cc - 1000) ** 2 < 25**2] = img.min()
    result = fit_field(img, 0.4, library, model=model)
    reasons = [s.reason or "" for s in result.spheres]
    assert sum("touching a neighbour" in r for r in reasons) >= 1, reasons
    assert any("not standing on the glass" in r for r in reasons), reasons
    fitted = [s for s in result.spheres if s.fit is not None]
    assert len(fitted) == 1 and within(fitted[0].fit, K_PA * 15e-6 / GAMMA, W / GAMMA, 15)


def test_a_sphere_whose_foot_is_below_the_frame_is_cut_by_the_bottom_border(library, model):
    """A tilted glass that leaves the frame through its bottom border: the sphere standing
    there has its contact out of the frame, and says so (it had read as "not standing on
    the glass"); the whole one on the glass in the frame fits."""
    from xec_nlp.measure.fit.field import fit_field
    spheres = layout((20,), (), None) + layout((15,), (), 470.0)
    img, _ = syn.render_field(spheres, 0.4, (240, 1250), rng=4, tilt_deg=-4.0, glass_row=0.85)
    whole, cut = fit_field(img, 0.4, library, model=model).spheres
    assert cut.fit is None and "cut by the bottom border" in cut.reason, cut.reason
    assert within(whole.fit, K_PA * 20e-6 / GAMMA, W / GAMMA, 20)


@pytest.mark.parametrize("quarter_turns", [1, 3])
def test_a_turned_view_whose_tilted_glass_leaves_the_side_border(quarter_turns, library, model):
    """Glass along a side border, tilted so that it leaves the frame through a corner:
    that border is partly air, the view is not seen as turned, and no glass band lies
    along the bottom.  Read turned by a quarter, both spheres fit."""
    from xec_nlp.measure.fit.field import fit_field
    spheres = layout((20, 15), (1.0,), None)
    img, _ = syn.render_field(spheres, 0.4, (240, 1250), rng=4, tilt_deg=-4.0, glass_row=0.85)
    result = fit_field(np.rot90(img, quarter_turns), 0.4, library, model=model)
    assert any("turned by" in w for w in result.warnings), result.warnings
    assert len(result.spheres) == 2
    for s, R0 in zip(result.spheres, (20, 15)):
        assert s.fit is not None and within(s.fit, K_PA * R0 * 1e-6 / GAMMA, W / GAMMA, R0), s


# the issue's table: views whose fits had gone wrong
def test_two_whole_spheres_of_two_materials(library, model):
    from xec_nlp.measure.fit.field import fit_field
    spheres = [(truth(3.0, 1.85), 25.0, 70.0), (truth(1.44, 1.85), 12.0, 200.0)]
    img, _ = syn.render_field(spheres, 0.2, (320, 1300), rng=2)
    result = fit_field(img, 0.2, library, model=model)
    assert [s.fit is not None for s in result.spheres] == [True, True]
    assert within(result.spheres[0].fit, 3.0, 1.85, 25.0)
    assert within(result.spheres[1].fit, 1.44, 1.85, 12.0)


def test_a_field_whose_glass_band_has_bright_streaks(library, model, textured_band):
    """Streaks reaching the side borders cut the glass band into layers: the one at the
    bottom was read as the glass, and every sphere as a layer across the frame, cut by
    its borders.  The band is what is not air (air reaches the top border)."""
    from xec_nlp.measure.fit.field import fit_field
    spheres = [(truth(0.12 * R0, 1.8), R0, x) for R0, x in ((15.0, 40.0), (20.0, 110.0), (12.0, 175.0))]
    img, true = syn.render_field(spheres, 0.2, (400, 1100), rng=2, glass_row=0.75)
    row = true[1]["axis_px"][1]
    for phase in (row, 0.0):
        result = fit_field(textured_band(img, row, np.random.default_rng(1), phase), 0.2, library,
                           model=model)
        assert [s.fit is not None for s in result.spheres] == [True] * 3, [s.reason for s in result.spheres]
        for s, (_, R0, _) in zip(result.spheres, spheres):
            assert within(s.fit, 0.12 * R0, 1.8, R0) and not s.fit.flags, (s.fit.k, s.fit.w, s.fit.flags)


def test_a_view_with_its_apex_clipped_by_the_top_border(library, model):
    from xec_nlp.measure.fit.view import fit_image
    prof = truth(3.0, 1.8)
    img, _ = syn.render_side_view(prof, 30.0, 0.25, rng=4, glass=(0.8, 0.8))
    margin_px = int(round(0.35 * 30.0 / 0.25))    # the renderer's margin above the apex
    cut = img[margin_px + int(round(0.05 * 30.0 / 0.25)):]
    fit = fit_image(cut, 0.25, library, model=model)
    assert within(fit, 3.0, 1.8, 30.0), (fit.k, fit.k_std, fit.w, fit.w_std, fit.R0, fit.R0_std)
    assert not any("needle" in w for w in fit.warnings)
    assert any("clipped by the top border" in w for w in fit.warnings)


def test_a_view_turned_by_90_degrees(library, model):
    from xec_nlp.measure.fit.view import fit_image
    img, _ = syn.render_side_view(truth(3.0, 1.8), 25.0, 0.2, rng=1, glass=(0.8, 0.8))
    for turns in (1, -1):
        fit = fit_image(np.rot90(img, turns), 0.2, library, model=model)
        assert within(fit, 3.0, 1.8, 25.0), (turns, fit.k, fit.w, fit.R0)
        assert any("turned by 90 degrees" in w for w in fit.warnings)


@pytest.mark.parametrize("angle", [30, 70, 110, 150])
def test_liquid_drops_fit_their_young_angle_and_k_is_a_bound(angle, library, model):
    from xec_nlp.measure.fit.view import fit_image
    img, _ = syn.render_side_view(syn.liquid_cap(angle), 20.0, 0.2, rng=angle, psf_px=1.5)
    fit = fit_image(img, 0.2, library, model=model)
    assert abs(math.degrees(math.acos(fit.w - 1)) - angle) < 1.0, fit.w
    assert "k_bound" in fit.flags and math.isnan(fit.k_std)
    assert math.isfinite(fit.k_upper_95) and fit.k_upper_95 > fit.k
    assert fit.row()["k_upper_95"] == fit.k_upper_95
    assert any(f"k < {fit.k_upper_95:.3g} at 95 %" in w for w in fit.warnings)


MISFITS = {
    # name: (image maker, true k, w, R0, pixel size)
    "another elastic law (Sneddon), k = 3": (
        lambda: syn.render_side_view(truth(3.0, 1.8, elastic="sneddon"), 25.0, 0.2, rng=1)[0], 3.0, 1.8, 25.0, 0.2),
    "another elastic law (Sneddon), k = 30": (
        lambda: syn.render_side_view(truth(30.0, 1.8, elastic="sneddon"), 25.0, 0.2, rng=1)[0], 30.0, 1.8, 25.0, 0.2),
    "the edge 1 px out, k = 3": (
        lambda: syn.render_side_view(syn.offset_profile(truth(3.0, 1.8), 0.2 / 25), 25.0, 0.2, rng=1)[0],
        3.0, 1.8, 25.0, 0.2),
    "the edge 1 px out, k = 30": (
        lambda: syn.render_side_view(syn.offset_profile(truth(30.0, 1.8), 0.2 / 25), 25.0, 0.2, rng=1)[0],
        30.0, 1.8, 25.0, 0.2),
    "1 % pixel-aspect stretch": (
        lambda: syn.stretched(syn.render_side_view(truth(3.0, 1.8), 25.0, 0.2, rng=1)[0], 1.01),
        3.0, 1.8, 25.0, 0.2),
    "a 120-degree drop": (
        lambda: syn.render_side_view(syn.liquid_cap(120), 20.0, 0.2, rng=1)[0], None, 0.5, 20.0, 0.2),
}


@pytest.mark.parametrize("name", list(MISFITS))
def test_shapes_the_model_does_not_make_are_within_3_sigma_or_warned(name, library, model):
    from xec_nlp.measure.fit.view import fit_image
    make, k, w, R0, px = MISFITS[name]
    fit = fit_image(make(), px, library, model=model)
    errors = [abs(fit.w - w) / fit.w_std, abs(fit.R0 - R0) / fit.R0_std]
    if k is not None:
        errors.append(abs(fit.k - k) / fit.k_std)
    warned = bool({"misfit", "dropped"} & set(fit.flags))
    assert max(errors) <= 3.0 or warned, (name, errors, fit.flags, fit.misfit)
    if warned:
        assert any("the model misses the edge" in s or "were left out" in s for s in fit.warnings)


def test_stiff_sphere_is_within_its_sigmas_over_noise_draws(library, model):
    """The issue's k = 150, w = 1.8, R0 = 20 um at 0.16 um/px, PSF 1 px: w had come out
    1.826-1.829 +- 0.005-0.008 (4-5 sigma) without a word."""
    from xec_nlp.measure.fit.view import fit_image
    prof = truth(150.0, 1.8)
    for seed in range(3):
        img, _ = syn.render_side_view(prof, 20.0, 0.16, rng=seed, psf_px=1.0, glass=(0.8, 0.8))
        fit = fit_image(img, 0.16, library, model=model)
        assert abs(fit.w - 1.8) <= 3 * fit.w_std and abs(fit.k - 150) <= 3 * fit.k_std, \
            (seed, fit.k, fit.k_std, fit.w, fit.w_std)
        assert abs(fit.w - 1.8) < 0.02 and abs(fit.k / 150 - 1) < 0.1


def _ome(path, frames, px, dt=None):
    meta = {"axes": "TYX" if frames.ndim == 3 else "YX", "PhysicalSizeX": px,
            "PhysicalSizeXUnit": "µm", "PhysicalSizeY": px, "PhysicalSizeYUnit": "µm"}
    if dt:
        meta.update(TimeIncrement=dt, TimeIncrementUnit="s")
    tifffile.imwrite(path, frames, ome=True, metadata=meta)


def _imagej(path, frames, px, dt=None):
    meta = {"unit": "um", "axes": "TYX" if frames.ndim == 3 else "YX"}
    if dt:
        meta["finterval"] = dt
    tifffile.imwrite(path, frames, imagej=True, resolution=(1 / px, 1 / px), metadata=meta)


def test_microscope_metadata_give_the_pixel_size_and_the_times():
    from xec_nlp.measure.read.files import open_recording
    import tempfile
    import os
    with tempfile.TemporaryDirectory() as tmp:
        data = np.zeros((3, 40, 50), np.uint16)
        for writer, source in ((_imagej, "ImageJ"), (_ome, "OME-TIFF")):
            path = os.path.join(tmp, f"{source}.tif")
            writer(path, data, 0.25, dt=1.5)
            rec = open_recording(path)
            assert (rec.frames, rec.source) == (3, source)
            assert rec.pixel_size_m == pytest.approx(0.25e-6)
            assert rec.times_s == pytest.approx([0.0, 1.5, 3.0])
        plain = os.path.join(tmp, "plain.tif")
        tifffile.imwrite(plain, data[0], resolution=(72.0, 72.0))       # a camera's 72 dpi
        assert open_recording(plain).pixel_size_m is None


def test_xec_fit_reads_the_pixel_size_of_imagej_and_ome_tiffs(library, tmp_path):
    from xec_nlp.cli import fit as cli_fit
    lib_path = tmp_path / "lib.npz"
    library.save(lib_path)
    img, _ = syn.render_side_view(truth(2.0, 1.7), 10.0, 0.25, rng=2, bits=16)
    _imagej(str(tmp_path / "ij.tif"), img, 0.25)
    _ome(str(tmp_path / "ome.tif"), img, 0.25)
    tifffile.imwrite(tmp_path / "bare.tif", img)
    out = tmp_path / "out"
    code = cli_fit.main([str(tmp_path / n) for n in ("ij.tif", "ome.tif", "bare.tif")]
                        + ["--library", str(lib_path), "--out", str(out)])
    rows = {r["file"].rsplit("/", 1)[-1]: r for r in csv.DictReader(open(out / "fits.csv"))}
    assert code == 1                               # the bare TIFF states no pixel size
    for name, source in (("ij.tif", "ImageJ"), ("ome.tif", "OME-TIFF")):
        assert rows[name]["pixel_size_from"] == source and float(rows[name]["pixel_size"]) == 0.25
        assert abs(float(rows[name]["R0"]) / 10.0 - 1) < 0.01
    assert "states no pixel size" in rows["bare.tif"]["message"]
    # an explicit --pixel-size wins, and the CSV says so
    cli_fit.main([str(tmp_path / "ij.tif"), "--pixel-size", "0.5", "--library", str(lib_path),
                  "--out", str(tmp_path / "given")])
    row = next(csv.DictReader(open(tmp_path / "given" / "fits.csv")))
    assert row["pixel_size_from"] == "given" and abs(float(row["R0"]) / 20.0 - 1) < 0.01


def test_a_contact_sheet_tile_draws_the_outline_that_was_fitted(library, model, tmp_path):
    """The tile shows the traced edge points under the model's curve: they lie on it (a
    right reading) within a pixel of the crop for most points."""
    from xec_nlp import plotting
    img, _ = syn.render_side_view(truth(3.0, 1.8), 20.0, 0.25, rng=4)
    fit = xec_nlp.fit_image(img, 0.25, library, model=model)
    tile = plotting.sphere_tile(fit, img, "view")
    outline, curve = tile["outline"], tile["curve"][np.isfinite(tile["curve"][:, 0])]
    assert len(outline) > 100
    cap = outline[outline[:, 1] < curve[:, 1].max() - 3]      # above the glass (rows down)
    near = np.min(np.hypot(cap[:, None, 0] - curve[None, :, 0],
                           cap[:, None, 1] - curve[None, :, 1]), axis=1)
    assert len(cap) > 50 and np.mean(near < 1.0) > 0.95, np.percentile(near, [50, 90])
    fig = plotting.plot_contact_sheet([tile, tile])
    fig.savefig(tmp_path / "sheet.png")
    assert any(len(line.get_xydata()) == len(outline) for line in fig.axes[0].lines)


def test_fit_image_on_a_field_says_how_many_objects_and_names_fit_field(library, model):
    """A view of four spheres given to fit_image (one sphere) is refused with the count and
    the call to use; fit_field fits its whole spheres."""
    spheres = layout((10, 25, 15, 12), (0.6, 1.0, 0.8), None)
    img, _ = syn.render_field(spheres, 0.4, (300, 1300), rng=5, glass_row=0.8)
    with pytest.raises(ValueError, match=r"holds 4 objects on the glass \(4 whole\).*fit_field"):
        xec_nlp.fit_image(img, 0.4, library, model=model)
    view = xec_nlp.fit_field(img, 0.4, library, model=model)
    assert sum(s.fit is not None for s in view.spheres) == 4


def test_the_contact_sheet_after_resume_shows_every_fit_of_fits_csv(library, tmp_path,
                                                                       monkeypatch):
    """A run resumed with one more file draws the first run's sphere too (its tile was
    kept), in the order of fits.csv; a tile lost is left out, not drawn wrong."""
    from xec_nlp.cli import fit as cli_fit
    lib_path = tmp_path / "lib.npz"
    library.save(lib_path)
    for name, (k, R0) in {"a.tif": (2.0, 10.0), "b.tif": (8.0, 12.0)}.items():
        img, _ = syn.render_side_view(truth(k, 1.7), R0, 0.25, rng=3, bits=16)
        _imagej(str(tmp_path / name), img, 0.25)
    sheets = []
    real = cli_fit.contact_sheets
    monkeypatch.setattr(cli_fit, "contact_sheets",
                        lambda tiles, out: (sheets.append([t["label"] for t in tiles]),
                                            real(tiles, out)))
    out = tmp_path / "out"
    args = ["--library", str(lib_path), "--out", str(out)]
    assert cli_fit.main([str(tmp_path / "a.tif")] + args) == 0
    assert cli_fit.main([str(tmp_path / "a.tif"), str(tmp_path / "b.tif"), "--resume"] + args) == 0
    rows = list(csv.DictReader(open(out / "fits.csv")))
    assert [r["file"].rsplit("/", 1)[-1] for r in rows] == ["a.tif", "b.tif"]
    assert len(sheets[-1]) == 2 and sheets[-1][0].startswith("a.tif") \
        and sheets[-1][1].startswith("b.tif")
    assert (out / "contact_sheet.png").exists()
    for tile in (out / "tiles").glob("*.npz"):
        tile.unlink()
    assert cli_fit.main([str(tmp_path / "a.tif"), str(tmp_path / "b.tif"), "--resume"] + args) == 0
    assert sheets[-1] == []          # nothing fitted in this run, no tile kept: none drawn


def test_a_stack_labelled_as_channels_is_refused_with_the_fix(tmp_path):
    """tifffile.imwrite(..., imagej=True) of a (frames, rows, cols) array without axes
    labels it channels: the file is refused, saying how to label the frames."""
    from xec_nlp.measure.read.files import open_recording
    frames = np.zeros((3, 40, 60), dtype=np.uint8)
    tifffile.imwrite(tmp_path / "channels.tif", frames, imagej=True)
    with pytest.raises(ValueError, match=r"axes CYX .* 3 channels are frames .*'axes': 'TYX'"):
        open_recording(tmp_path / "channels.tif")
    tifffile.imwrite(tmp_path / "frames.tif", frames, imagej=True, metadata={"axes": "TYX"})
    assert open_recording(tmp_path / "frames.tif").frames == 3


def _stack(frames=20, spheres=1):
    """A time-lapse: spheres of k = 2 (R0 8 um) and 1 (6 um) adhering, w from 1.4 to 1.8."""
    out = []
    for i, w in enumerate(np.linspace(1.4, 1.8, frames)):
        field = [(truth(2.0, w), 8.0, 16.0), (truth(1.0, w), 6.0, 48.0)][:spheres]
        out.append(syn.render_field(field, 0.2, (130, 160 if spheres == 1 else 320), rng=i,
                                    bits=16)[0])
    return np.array(out)


def test_a_stack_gives_one_row_per_frame_and_sphere_in_order(library, tmp_path):
    from xec_nlp.cli import fit as cli_fit
    lib_path = tmp_path / "lib.npz"
    library.save(lib_path)
    _imagej(str(tmp_path / "lapse.tif"), _stack(), 0.2, dt=30.0)
    out = tmp_path / "out"
    assert cli_fit.main([str(tmp_path / "lapse.tif"), "--library", str(lib_path),
                         "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out / "fits.csv")))
    assert [(int(r["frame"]), int(r["sphere"])) for r in rows] == [(f, 1) for f in range(20)]
    assert [float(r["time_s"]) for r in rows] == [30.0 * f for f in range(20)]
    for r, w in zip(rows, np.linspace(1.4, 1.8, 20)):
        fit = type("Fit", (), {key: float(r[key]) for key in ("k", "k_std", "w", "w_std", "R0", "R0_std")})
        assert within(fit, 2.0, w, 8.0), r
    for name in ("lapse_fit.png", "lapse_series.png", "contact_sheet.png"):
        assert (out / name).stat().st_size > 1000


def test_a_sphere_starts_only_from_a_fit_near_it_in_the_last_frame():
    """Warm starts in a stack: from the previous frame's sphere nearest to this one, and
    only if it lies within its own radius; a sphere that came into view far from every
    fitted one starts from the library (it had started from its neighbour's fit)."""
    from xec_nlp.measure.fit.field import FieldFit, SphereResult, _nearest
    fit = type("Fit", (), {"R0": 10.0})()               # 10 um at 0.2 um/px: 50 px
    previous = FieldFit([SphereResult(1, 100.0, 50.0, fit)], 0.2)
    assert _nearest(previous, (130.0, 52.0)) is fit
    assert _nearest(previous, (400.0, 50.0)) is None
    assert _nearest(previous, None) is fit                # a single view: its one sphere


def test_a_stack_cut_off_mid_frame_resumes_from_the_frames_it_lacks(library, tmp_path):
    from xec_nlp.measure.batch import fit_files
    path = str(tmp_path / "lapse.tif")
    _imagej(path, _stack(frames=4, spheres=2), 0.2, dt=2.0)
    csv_path = str(tmp_path / "fits.csv")
    fit_files([path], library, csv_path)
    whole = open(csv_path).read().splitlines()
    # a crash after the first sphere of frame 2, half-way through its second row
    torn = "\n".join(whole[:6]) + "\n" + whole[6][: len(whole[6]) // 2]
    open(csv_path, "w").write(torn)
    results = fit_files([path], library, csv_path, resume=True)
    assert [r["frame"] for r in results[0].rows] == [2, 2, 3, 3]
    rows = list(csv.DictReader(open(csv_path)))
    assert [(r["frame"], r["sphere"]) for r in rows] == \
        [(str(f), str(s)) for f in range(4) for s in (1, 2)]
    again = fit_files([path], library, csv_path, resume=True)     # opened, nothing left to fit
    assert [r.rows for r in again] == [[]] and len(list(csv.DictReader(open(csv_path)))) == 8


def _rigid_ball(R=20.0, noise=0.02, rng=0):
    """A rigid ball on the glass: a circle touching the line at one point (no
    contact region), glass on both sides; a shape the model makes only as k -> inf."""
    rng = np.random.default_rng(rng)
    t = np.linspace(-0.95 * np.pi, 0.95 * np.pi, 300)
    gx = np.concatenate([np.linspace(-3 * R, -0.1 * R, 80), np.linspace(0.1 * R, 3 * R, 80)])
    x = np.concatenate([R * np.sin(t), gx])
    z = np.concatenate([R - R * np.cos(t), np.zeros_like(gx)])
    return x, z + rng.normal(0, noise, x.size)


def test_a_rigid_ball_gives_a_lower_bound_of_k_not_a_liquid(library, model):
    """k running to the rigid limit had been reported as a liquid's bound ("k < 1e4" for a
    fitted 6e7): a stiff shape bounds k from below."""
    fit = xec_nlp.fit_profile(*_rigid_ball(), library, model=model)
    assert "k_bound" in fit.flags and np.isnan(fit.k_std) and np.isnan(fit.k_upper_95)
    assert 1e3 < fit.k_lower_95 <= fit.k
    assert fit.k_text().startswith(">") and fit.row()["k_lower_95"] == fit.k_lower_95
    assert any("rigid sphere's" in w for w in fit.warnings)
    assert not any("liquid" in w for w in fit.warnings)



def test_a_sphere_cut_at_one_side_of_a_tilted_view_does_not_invert_it():
    """The object phase had been told by the counts at the frame's two sides: with a
    large sphere cut by the left border and the glass tilted, the air's count there and
    the tilt made dark spheres on dark glass read as bright objects on dark air, and the
    air between the spheres was fitted (k 5.55, w 1.99 for 5.02, 1.72)."""
    from xec_nlp.measure.read import segment as segment
    px = 0.298
    big, small = truth(5.92, 1.72), truth(5.02, 1.72)
    img, _ = syn.render_field([(big, 29.89, -8.41), (small, 25.37, 117.18)], px, (400, 718),
                              rng=201, tilt_deg=3.66, psf_px=1.51, noise=0.0246, gradient=0.062,
                              dust=3, bits=16)
    g = segment._skimage().filters.gaussian(segment.load_image(img), segment.SMOOTH_PX)
    assert not segment.is_inverted(g, segment._skimage().filters.threshold_otsu(g))
    view = xec_nlp.fit_field(img, px)
    fitted = [s for s in view.spheres if s.fit is not None]
    assert len(fitted) == 1 and not fitted[0].fit.flags
    fit = fitted[0].fit
    assert abs(fit.k / 5.02 - 1) < 0.1 and abs(fit.w - 1.72) < 0.02 and abs(fit.R0 / 25.37 - 1) < 0.01
    assert any("left border" in (s.reason or "") for s in view.spheres)


def test_spheres_cut_at_both_sides_of_a_field_do_not_invert_it():
    """With spheres cut by both side borders the frame's sides show no plain band; the
    glass between the spheres (two stretches on one line) tells the phases apart."""
    from xec_nlp.measure.read import segment as segment
    spheres = [(truth(k, 1.8635), R0, x) for k, R0, x in
               ((4.041, 34.1, 20.49), (4.128, 34.84, 153.65), (2.095, 17.69, 256.03),
                (1.751, 14.78, 340.56))]
    img, tr = syn.render_field(spheres, 0.1429, (633, 2400), rng=303, tilt_deg=0.457,
                               psf_px=1.98, noise=0.0237, gradient=0.099, vignette=0.079,
                               dust=2, bits=16)
    assert [t["cut"] for t in tr] == ["left", None, None, "right"]
    g = segment._skimage().filters.gaussian(segment.load_image(img), segment.SMOOTH_PX)
    assert not segment.is_inverted(g, segment._skimage().filters.threshold_otsu(g))


def test_the_labels_of_neighbouring_spheres_do_not_overlap():
    """Long labels (flags) of spheres close together had run into each other."""
    import matplotlib.pyplot as plt
    from xec_nlp.plotting.measure import _stacked_labels
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.set_xlim(0, 1100)
    ax.set_ylim(500, 0)
    ax.set_aspect("equal")
    ax.apply_aspect()
    text = "k not measured, w 0.020 [dropped, library_edge, misfit, k_bound, angle]"
    _stacked_labels(ax, [((x, y), f"{i}: {text}", "k")
                         for i, (x, y) in enumerate([(380, 215), (610, 250), (860, 300), (150, 285)])])
    fig.canvas.draw()
    boxes = [a.get_window_extent() for a in ax.texts]
    assert len(boxes) == 4
    assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:])
    plt.close(fig)
