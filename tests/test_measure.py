"""Measurement: edge ingestion, image edges, fits with honest errors, populations.

Test data come from two generators that share no code with the fit
(xec_nlp.testing.synthetic): edge points sampled the way detectors give them,
and rendered brightfield images.  Profiles are solved at n = 400; the fits
use n = 100 models, so the data are not the fit's own discretisation.
"""
import math
import os
import warnings

import numpy as np
import pytest

import xec_nlp
from xec_nlp.measure.edge import levelled as edges
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.testing import synthetic as syn
from xec_nlp.measure.fit.profile import fit_profile
from xec_nlp.measure.population import fit_population

pytest.importorskip("skimage")

B_OVER_K = lib_mod.b_over_k_from_poisson(lib_mod.PAPER_NU)


@pytest.fixture(scope="module")
def library():
    return lib_mod.build_library(np.geomspace(0.05, 500, 25), np.linspace(1.0, 1.98, 8), n=100)


@pytest.fixture(scope="module")
def model():
    return xec_nlp.XECModel(n=100)


def truth(k, w):
    return xec_nlp.solve_xec(k, w, b=B_OVER_K * k, n=400).profile


def within(fit, k, w, R0, k_tol=0.10, w_tol=0.02, R0_tol=0.01):
    """The issue's tolerances, or an error within 2.5 sigma with sigma at
    most 2.5 times the tolerance where the data cannot pin the value."""
    ok_k = abs(fit.k / k - 1) < k_tol or (abs(fit.k - k) <= 2.5 * fit.k_std and fit.k_std <= 2.5 * k_tol * k)
    ok_w = abs(fit.w - w) < w_tol or (abs(fit.w - w) <= 2.5 * fit.w_std and fit.w_std <= 2.5 * w_tol)
    ok_R0 = abs(fit.R0 / R0 - 1) < R0_tol or (abs(fit.R0 - R0) <= 2.5 * fit.R0_std
                                             and fit.R0_std <= 2.5 * R0_tol * R0)
    return ok_k and ok_w and ok_R0


# the table, and more ways of sampling an edge
EDGE_CASES = {
    "every vertex, 40 glass points a side": (7, 1.75, 22, dict(vertices=True, glass_points=40)),
    "0.3 R0 of glass each side": (2.2, 1.62, 20, dict(glass=(0.3, 0.3))),
    "glass on one side only": (15, 1.9, 20, dict(glass=(None, 1.0))),
    "one side of the sphere, its glass beside it": (3, 1.8, 20, dict(sides=("right",), glass=(None, 1.0))),
    "image rows, z down": (3, 1.8, 20, dict(z_down=True)),
    "3 % stray points": (3, 1.8, 20, dict(strays=0.03)),
    "sparse glass, stiff sphere": (100, 1.8, 20, dict(glass_points=8)),
    "tilt 5 deg, shifted": (1, 1.5, 40, dict(tilt_deg=5, shift=(100, -30))),
    "soft, little glass, left side only": (0.3, 1.5, 20, dict(sides=("left",), glass=(0.25, None))),
    "k = 200, w = 1.97": (200, 1.97, 30, dict(tilt_deg=-3, glass=(0.2, 1.5))),
    "k = 0.2, w = 1.3": (0.2, 1.3, 10, dict(z_down=True, tilt_deg=2)),
}


@pytest.mark.parametrize("name", list(EDGE_CASES))
def test_edge_sets_fit_within_tolerance(name, library, model):
    k, w, R0, kw = EDGE_CASES[name]
    x, z = syn.sample_edge(truth(k, w), R0, rng=11, **kw)
    fit = fit_profile(x, z, library, model=model)
    assert fit.success
    assert fit.edge.z_down == bool(kw.get("z_down", False))
    assert within(fit, k, w, R0), (name, fit.k, fit.k_std, fit.w, fit.w_std, fit.R0)


def test_substrate_line_is_found_whatever_the_sampling():
    prof = truth(3.0, 1.8)
    for kw in (dict(glass=(0.3, 0.3)), dict(glass_points=8), dict(strays=0.03, tilt_deg=-4),
               dict(sides=("left",), glass=(0.4, None), z_down=True)):
        x, z = syn.sample_edge(prof, 20.0, rng=3, **kw)
        e = edges.level_edge(x, z)
        assert abs(math.degrees(e.tilt) * (-1 if e.z_down else 1) - kw.get("tilt_deg", 0)) < 0.5, kw
        assert abs(e.apex / 20.0 - prof[-1, 1]) < 0.02, kw


def test_z_down_can_be_forced_and_contradictions_are_refused():
    x, z = syn.sample_edge(truth(3.0, 1.8), 20.0, rng=2)
    assert edges.level_edge(x, -z, z_down=True).z_down
    with pytest.raises(ValueError, match="z points down"):
        edges.level_edge(x, -z, z_down=False)


def test_unfittable_input_says_what_is_missing(library):
    with pytest.raises(ValueError, match="too few points"):
        fit_profile(np.arange(10.0), np.zeros(10), library)
    with pytest.raises(ValueError, match="NaN"):
        fit_profile(np.r_[np.arange(50.0), np.nan], np.zeros(51), library)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="do not trace an edge"):
        fit_profile(rng.normal(size=300), rng.normal(size=300), library)
    t = np.linspace(0, 2 * np.pi, 400)   # a circle: no glass anywhere
    with pytest.raises(ValueError, match="substrate"):
        fit_profile(np.cos(t), np.sin(t) + 2, library)


def test_outside_the_library_is_fitted_and_said(library, model):
    """A library that stops short only changes the start: the answer is the
    one a library containing the truth gives."""
    small = lib_mod.build_library(np.geomspace(1, 10, 6), [1.6, 1.7], n=100)
    x, z = syn.sample_edge(truth(40.0, 1.9), 25.0, rng=5)
    fit = fit_profile(x, z, small, model=model)
    ref = fit_profile(x, z, library, model=model)
    assert "outside the library's edge" in fit.message and "library_edge" in fit.flags
    assert ref.message == "ok" and not ref.flags
    assert abs(fit.k - ref.k) < 0.05 * ref.k_std and abs(fit.w - ref.w) < 0.05 * ref.w_std


@pytest.mark.parametrize("k, w", [(0.5, 1.6), (30.0, 1.85)])
def test_uncertainties_cover_the_truth(k, w, library, model):
    """16 noise draws: |error| <= 2 sigma in >= 85 % of them, and the median
    sigma within 0.8-4x the observed spread, for k and for w."""
    prof = truth(k, w)
    errs, sds = [], []
    for seed in range(16):
        rng = np.random.default_rng(100 + seed)
        x, z = syn.sample_edge(prof, 25.0, rng=rng, tilt_deg=rng.uniform(-3, 3),
                               glass=(rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.5)))
        fit = fit_profile(x, z, library, model=model)
        errs.append((math.log(fit.k / k), fit.w - w))
        sds.append((fit.k_std / fit.k, fit.w_std))
    errs, sds = np.array(errs), np.array(sds)
    coverage = np.mean(np.abs(errs) <= 2 * sds, axis=0)
    ratio = np.median(sds, axis=0) / np.std(errs, axis=0)
    assert np.all(coverage >= 0.85), coverage
    assert np.all((ratio >= 0.8) & (ratio <= 4.0)), ratio


IMAGE_CASES = [
    # k, w, R0 [um], pixel size [um], renderer options
    (0.3, 1.6, 25, 0.2, dict(psf_px=1.5, tilt_deg=1.0, glass=(1.0, 1.0))),
    (3.0, 1.85, 40, 0.3, dict(psf_px=2.0, tilt_deg=-2.5, glass=(0.2, 1.5), gradient=0.4,
                              bright_spot=True, needle=True)),
    (30, 1.9, 12, 0.1, dict(psf_px=1.0, tilt_deg=3.0, glass=(1.5, 0.4), inverted=True, dust=5)),
    (150, 1.7, 60, 0.35, dict(psf_px=1.5, glass=(0.6, 0.6), bits=16)),
]


@pytest.mark.parametrize("k, w, R0, ps, kw", IMAGE_CASES)
def test_rendered_images_fit_within_tolerance(k, w, R0, ps, kw, library, model, tmp_path):
    from xec_nlp.measure.fit.view import fit_image
    img, info = syn.render_side_view(truth(k, w), R0, ps, rng=7, **kw)
    path = tmp_path / "view.png"
    from skimage import io
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        io.imsave(path, img)
    fit = fit_image(path, ps, library, model=model)
    assert within(fit, k, w, R0), (fit.k, fit.k_std, fit.w, fit.w_std, fit.R0)
    emap = fit.edge_map
    assert emap.inverted == bool(kw.get("inverted", False))
    # the glass line against the renderer's truth, in pixels (rows down)
    slope, icpt = info["glass_row"]
    for (x, zc) in emap.contact_points:
        col, row = emap.to_pixels(np.array([[x, zc]]))[0]
        assert abs(row - (slope * col + icpt)) < 2.0


def test_edge_map_of_an_image_without_glass_says_so():
    from xec_nlp.measure.edge.edge_map import edges_from_image
    img = np.full((200, 300), 220, np.uint8)
    rr, cc = np.mgrid[0:200, 0:300]
    img[(rr - 100) ** 2 + (cc - 150) ** 2 < 60**2] = 20
    emap = edges_from_image(img, 0.2)
    assert emap.edge is None and any("no flat substrate" in s for s in emap.warnings)


def test_population_recovers_gamma_and_W(library, model):
    gamma, W = 0.05, 0.09
    rng = np.random.default_rng(4)
    K = 2000.0
    fits = []
    for R0 in np.geomspace(8, 80, 10):
        k = K * R0 * 1e-6 / gamma
        x, z = syn.sample_edge(truth(k, W / gamma), R0, rng=rng, tilt_deg=rng.uniform(-2, 2))
        fits.append(fit_profile(x, z, library, model=model))
    pop = fit_population(fits, K)
    assert abs(pop.gamma / gamma - 1) < 0.03 and abs(pop.W / W - 1) < 0.03, (pop.gamma, pop.W)
    assert pop.gamma_std > 0 and np.all(np.isfinite(pop.residual))
    from xec_nlp import plotting
    assert plotting.plot_population(pop).get_xscale() == "log"


REAL = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "real-images")


@pytest.mark.skipif(not os.path.isdir(REAL), reason="real photographs not beside the checkout")
def test_real_photographs():
    """The edge map reproduces the published angles within 3 degrees, and says
    so when a photo shows no flat substrate (read beside the checkout, never copied)."""
    from xec_nlp.measure.edge.edge_map import edges_from_image
    published = {"opendrop_drop_on_surface.png": (124.4, 127.2), "pydsa_core_image.bmp": (85.1, 85.9),
                 "opendropml_113.98.bmp": (113.98, 113.98)}
    for name, ref in published.items():
        emap = edges_from_image(os.path.join(REAL, name))
        assert all(abs(a - r) < 3 for a, r in zip(emap.contact_angles, ref)), (name, emap.contact_angles)
    hairy = edges_from_image(os.path.join(REAL, "opendropml_359_CA162.bmp"))
    assert any("no flat substrate" in s for s in hairy.warnings)


@pytest.mark.skipif(not os.path.isdir(REAL), reason="real photographs not beside the checkout")
def test_pydsas_drop_is_fitted_standing_on_its_grey_band(library, model):
    """The texture in pyDSA's substrate band outweighed the drop's edge, and the drop was
    levelled as hanging into the band (w = 0.34 +- 1.3, the model drawn upside down); the
    air above the band says which side the drop is on.  Its 85-degree angle (pyDSA's spline
    fit) is then within the fit's error bar, which the misfit (a drop flattened by its
    weight: no shape of this model) widens."""
    from xec_nlp.measure.fit.view import fit_image
    fit = fit_image(os.path.join(REAL, "pydsa_core_image.bmp"), 2.0, library, model=model)
    assert fit.edge.z_down is False and "misfit" in fit.flags
    assert abs(fit.w - (1 + math.cos(math.radians(85.5)))) <= 2.5 * fit.w_std < 0.3, (fit.w, fit.w_std)


def test_a_glass_band_with_bright_streaks_is_levelled_on_its_top(library, model, textured_band):
    """The dark layer at the glass's top ends on a wavy line that runs under the sphere
    too: that line outscored the glass's top, whose candidates were never refined (the
    first 400 places held the wavy line's variants), and the top, 11 px higher, lay
    within three of the wavy line's 7.5 px bands: k = 0.46 (k_bound, misfit) for 3.
    Waves that come within 4 px of the top (their line's band 12 px) are still taken
    for the glass: that fit is wrong, and flagged so."""
    from xec_nlp.measure.fit.view import fit_image
    img, true = syn.render_side_view(truth(3.0, 1.85), 25, 0.2, rng=3, psf_px=1.5)
    row = true["glass_row"][1]
    view = textured_band(img, row, np.random.default_rng(1), phase=row)
    for seen in (view, np.flipud(view)):
        fit = fit_image(seen, 0.2, library, model=model)
        assert fit.edge.z_down == (seen is not view) and not fit.flags, fit.flags
        assert within(fit, 3.0, 1.85, 25.0), (fit.k, fit.k_std, fit.w, fit.w_std, fit.R0)
    closer = fit_image(textured_band(img, row, np.random.default_rng(1)), 0.2, library, model=model)
    assert within(closer, 3.0, 1.85, 25.0) or {"misfit", "angle"} <= set(closer.flags), closer.flags


def test_the_air_side_of_the_glass_line_is_read_off_the_image():
    """Standing, hanging, and no step in grey across the line: False, True, None."""
    from xec_nlp.measure.edge.edge_map import air_side, edges_from_image
    from xec_nlp.measure.read.segment import load_image, phases
    img, _ = syn.render_side_view(truth(3.0, 1.85), 25, 0.2, rng=3, psf_px=1.5)
    for view, hanging in ((img, False), (np.flipud(img), True)):
        emap = edges_from_image(view, 0.2, z_down=None)
        g = phases(load_image(view), None)[0]
        assert emap.edge.z_down is hanging and air_side(g, emap.edge, 0.2) is hanging
        assert air_side(np.ones_like(g), emap.edge, 0.2) is None


def test_default_library_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("XEC_NLP_CACHE", str(tmp_path))
    a = lib_mod.default_library(ks=(1.0, 2.0), ws=(1.5,), n=32, verbose=False)
    files = list(tmp_path.glob("library-*"))     # (compiled kernels may be cached there too)
    assert len(files) == 1 and files[0].suffix == ".npz"
    b = lib_mod.default_library(ks=(1.0, 2.0), ws=(1.5,), n=32, verbose=False)
    assert np.array_equal(a.profiles, b.profiles)


def test_batch_on_a_dask_executor_writes_a_row_per_file_and_resumes(library, tmp_path):
    """Images and CSVs fitted on Dask's executor unchanged; each row written as
    it finishes; resume skips what is there; a bad file is an error row."""
    distributed = pytest.importorskip("distributed")
    from skimage import io
    from xec_nlp.measure.batch import fit_files
    files = []
    for i, (k, w) in enumerate([(2.0, 1.8), (8.0, 1.7)]):
        img, _ = syn.render_side_view(truth(k, w), 20.0, 0.25, rng=i)
        path = tmp_path / f"s{i}.png"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            io.imsave(path, img)
        files.append(str(path))
    bad = tmp_path / "bad.csv"
    bad.write_text("x,z\n1,2\n")
    out = tmp_path / "fits.csv"
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2,
                            dashboard_address=None) as client:
        res = fit_files(files + [str(bad)], library, out, executor=client.get_executor(),
                        pixel_size=0.25)
    assert len(res) == 3 and sum(r.error is not None for r in res) == 1
    import csv as csv_mod
    with open(out, newline="") as fh:
        rows = {r["file"]: r for r in csv_mod.DictReader(fh)}
    assert set(rows) == set(files + [str(bad)])
    assert abs(float(rows[files[0]]["k"]) / 2.0 - 1) < 0.1 and rows[str(bad)]["success"] == "False"
    again = fit_files(files + [str(bad)], library, out, resume=True, pixel_size=0.25)
    assert again == []


def test_stiff_sphere_images_over_noise_draws(library, model):
    """k = 150 from images, six noise draws: within the tolerances every time,
    and the mean w error within 2 of the median sigma (with the default contact
    mask of 2 px; an 8 px one biased it by -2.5 sigmas, README)."""
    from xec_nlp.measure.fit.view import fit_image
    prof = truth(150.0, 1.7)
    errors, sigmas = [], []
    for seed in range(6):
        img, _ = syn.render_side_view(prof, 60.0, 0.35, rng=seed, psf_px=1.5, glass=(0.6, 0.6), bits=16)
        fit = fit_image(img, 0.35, library, model=model)
        assert abs(fit.k / 150.0 - 1) < 0.10 and abs(fit.w - 1.7) < 0.02, (seed, fit.k, fit.w)
        assert abs(fit.R0 / 60.0 - 1) < 0.01
        errors.append(fit.w - 1.7)
        sigmas.append(fit.w_std)
    assert abs(np.mean(errors)) < 2.0 * np.median(sigmas), (errors, sigmas)


def test_reflection_in_the_glass_is_fitted(library, model):
    """The sphere's mirror image in grey glass (k = 150 and 3): the traced glass
    edge sits a pixel low (the outline level is the sphere's half-way grey, not
    the glass's); with the glass points moved to the glass's own step the fit is
    within the tolerances (it was w +0.14 at k = 150 without, -0.41 with the
    contact mask alone)."""
    from xec_nlp.measure.fit.view import fit_image
    for k, w in ((150.0, 1.7), (3.0, 1.85)):
        img, _ = syn.render_side_view(truth(k, w), 40.0, 0.2, rng=1, psf_px=1.5, reflection=True,
                                      bits=16)
        fit = fit_image(img, 0.2, library, model=model)
        assert abs(fit.k / k - 1) < 0.10 and abs(fit.w - w) < 0.02 and abs(fit.R0 / 40 - 1) < 0.01, \
            (k, fit.k, fit.w, fit.warnings)
        assert abs(fit.w - w) < 3 * fit.w_std and not fit.warnings
    # a small sphere (33 px) in the same glass is still biased (README): it must say so
    img, _ = syn.render_side_view(truth(30.0, 1.9), 10.0, 0.3, rng=0, psf_px=1.5, reflection=True,
                                  bits=16)
    fit = fit_image(img, 0.3, library, model=model)
    good = abs(fit.w - 1.9) < 0.02 and abs(fit.w - 1.9) < 2.5 * fit.w_std
    assert good or any("poorly resolved" in msg for msg in fit.warnings), (fit.w, fit.warnings)


def test_grey_glass_edge_is_moved_to_its_own_step():
    """Traced glass line against the rendered one: 1.2 px low in grey glass (with
    the reflection), within 0.25 px once moved by glass_shift; a glass as dark as
    the sphere is not moved."""
    from xec_nlp.measure.edge.edge_map import edges_from_image
    prof = truth(30.0, 1.85)
    for reflection in (False, True):
        img, tr = syn.render_side_view(prof, 40.0, 0.2, rng=3, psf_px=1.5, reflection=reflection,
                                       bits=16)
        em = edges_from_image(img, 0.2)
        # the renderer's rows are pixel edges; the outline's are pixel centres
        true_z = (img.shape[0] - 1 - (tr["glass_row"][1] - 0.5)) * 0.2
        shift = em.glass_shift[em.edge.on_substrate]
        far = np.abs(em.edge.points[em.edge.on_substrate, 0] - em.edge.axis) > 1.3 * em.edge.cap_radius
        if not reflection:
            assert not np.any(em.glass_shift)
            assert abs(em.substrate[1] - true_z) < 0.25 * 0.2
        else:
            assert em.substrate[1] - true_z < -0.8 * 0.2          # traced a pixel low
            assert abs(em.substrate[1] + np.median(shift[far]) - true_z) < 0.25 * 0.2


def test_small_spheres_in_pixels(library, model):
    """Spheres of 27 px radius (R0 = 8 um at 0.3 um per pixel): within the
    tolerances and 2.5 sigmas.  With every edge point in the fit w is off by
    +0.06 at k = 30 (3.8 sigmas, README); the contact mask, capped at 5 % of
    R0, removes it."""
    from xec_nlp.measure.fit.view import fit_image
    for k, w in ((30.0, 1.9), (3.0, 1.85)):
        prof = truth(k, w)
        for seed in range(2):
            img, _ = syn.render_side_view(prof, 8.0, 0.3, rng=seed, psf_px=1.5, glass=(0.6, 0.6),
                                          bits=16)
            fit = fit_image(img, 0.3, library, model=model)
            assert abs(fit.k / k - 1) < 0.10 and abs(fit.w - w) < 0.02, (k, seed, fit.k, fit.w)
            assert abs(fit.R0 / 8.0 - 1) < 0.01 and abs(fit.w - w) < 2.5 * fit.w_std


def test_moving_the_glass_keeps_the_sphere_where_it_is():
    """glass_moved shifts the levelled frame with the glass: the sphere's points
    map back to the same input positions, the glass points up by the shift."""
    from xec_nlp.measure.edge.glass import glass_moved
    x, z = syn.synthetic_edge(truth(3.0, 1.85), R0=30.0, tilt_deg=2.0, rng=0)
    edge = edges.level_edge(x, z)
    shift = np.where(edge.on_substrate, 0.3, 0.0)
    moved = glass_moved(edge, shift)
    body = ~edge.on_substrate
    assert np.allclose(moved.to_input_frame(moved.points[body]), edge.to_input_frame(edge.points[body]),
                       atol=1e-12)
    lifted = moved.to_input_frame(moved.points[~body]) - edge.to_input_frame(edge.points[~body])
    assert np.allclose(np.hypot(*lifted.T), 0.3, atol=1e-12)
    assert moved.apex == pytest.approx(edge.apex - 0.3)


def test_batch_passes_the_contact_mask(library, model, tmp_path):
    """fit_file(contact_mask_px=0) is fit_image(contact_mask_px=0), not the default."""
    from skimage import io
    from xec_nlp.measure.batch import fit_file
    from xec_nlp.measure.fit.view import fit_image
    img, _ = syn.render_side_view(truth(30.0, 1.9), 8.0, 0.3, rng=0, psf_px=1.5, bits=16)
    path = str(tmp_path / "small.png")
    io.imsave(path, img)
    raw = fit_file(path, library, pixel_size=0.3, contact_mask_px=0).fit
    assert raw.w == pytest.approx(fit_image(img, 0.3, library, model=model, contact_mask_px=0).w,
                                  abs=1e-6)
    assert raw.w != pytest.approx(fit_file(path, library, pixel_size=0.3).fit.w, abs=1e-4)


def test_fit_image_refuses_a_pixel_size_outside_1nm_to_1mm(library, tmp_path):
    """0.2e-6 meant as metres with the default unit um (2e-13 m a pixel) is refused by
    the Python API as by xec-fit, naming the parameter and the range; 0.2 um is not."""
    pytest.importorskip("skimage")
    from skimage import io
    from xec_nlp.measure.batch import fit_file
    from xec_nlp.measure.fit.view import check_pixel_size, fit_image
    img, _ = syn.render_side_view(truth(30.0, 1.9), 8.0, 0.3, rng=0, psf_px=1.5, bits=16)
    for size, unit in ((0.2e-6, 1e-6), (2e3, 1e-6), (0.3, 1e-12)):
        with pytest.raises(ValueError, match=r"pixel_size = .* outside 1 nm \.\. 1 mm"):
            fit_image(img, size, library, length_unit=unit)
    with pytest.raises(ValueError, match="length_unit"):
        fit_image(img, 0.3, library, length_unit=float("nan"))
    path = str(tmp_path / "view.png")
    io.imsave(path, img)
    assert "outside 1 nm" in fit_file(path, library, pixel_size=0.2e-6).error
    check_pixel_size(0.2, 1e-6)          # a microscope's pixel passes
    check_pixel_size(10e-6, 1.0)         # a macro lens's, in metres
    check_pixel_size(np.float32(0.2), 1e-6)   # as read from image metadata
    with pytest.raises(ValueError, match="pixel_size"):
        check_pixel_size(True, 1e-6)
