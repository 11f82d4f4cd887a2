"""A frame read once: the pixel operations of the reading equal the SciPy, scikit-image and
NumPy calls they stand for, and a stack's frame read with the previous frame's decisions
is read as a cold frame is."""
import numpy as np
import pytest

pytest.importorskip("skimage")
import skimage.filters
import skimage.measure
from scipy import ndimage

from xec_nlp.measure.read import edges, pixels
from xec_nlp.measure.read.field import read_field
from xec_nlp.measure.read.segment import load_image


def _masks(rng, count=150):
    """Smooth random masks, some with rows all False at the top or all True at the bottom
    (the air above and the glass band below a field), some all of one value."""
    for t in range(count):
        rows, cols = rng.integers(3, 60, 2)
        m = ndimage.gaussian_filter(rng.random((rows, cols)), rng.uniform(0.5, 3)) > rng.uniform(0.4, 0.6)
        case = t % 6
        if case in (0, 4, 5):
            m[:rng.integers(0, rows)] = False
        if case in (1, 4):
            m[rng.integers(0, rows):] = True
        if case == 2:
            m[:rng.integers(0, rows)] = True
            m[rng.integers(0, rows):] = False
        if case == 3:
            m[:] = t % 2 == 0
        if case == 5:
            m[rng.integers(0, rows):] = False
        yield m


def test_erosion_dilation_and_holes_are_scipys():
    rng = np.random.default_rng(1)
    for m in _masks(rng):
        for k in (1, 2, 3, 5, 10):
            assert (pixels.erode(m, k) == ndimage.binary_erosion(m, iterations=k)).all()
            assert (pixels.dilate(m, k) == ndimage.binary_dilation(m, iterations=k)).all()
        a, b = sorted(rng.integers(0, m.shape[0] + 1, 2))
        ref = ndimage.binary_erosion(m, iterations=3)
        ref[:a] = ref[b:] = False
        assert (pixels.erode(m, 3, rows=(a, b)) == ref).all()
        assert (pixels.fill_holes(m) == ndimage.binary_fill_holes(m)).all()


def test_pieces_are_skimages_labels():
    rng = np.random.default_rng(2)
    for m in _masks(rng):
        for connectivity in (1, 2):
            ref = skimage.measure.label(m, connectivity=connectivity)
            found = pixels.pieces(m, connectivity)
            assert (pixels.full_labels(found, m.shape) == ref).all()
            sizes = np.bincount(ref.ravel(), minlength=found[3].size)
            assert (sizes[1:] == found[3][1:]).all()
            keep = rng.random(found[3].size) < 0.5
            keep[0] = False
            assert (pixels.whole(found, m.shape, keep) == keep[ref]).all()
            reach = np.zeros(ref.max() + 1, dtype=bool)
            reach[ref[0]] = True
            reach[0] = False
            assert (pixels.reached_from_top(m, connectivity) == reach[ref]).all()


def test_local_minimum_medians_and_percentiles_are_scipys_and_numpys():
    rng = np.random.default_rng(3)
    for _ in range(20):
        rows, cols = rng.integers(20, 200, 2)
        g = ndimage.gaussian_filter(rng.random((rows, cols)), rng.uniform(1, 6))
        where = rng.random((rows, cols)) < rng.uniform(0, 0.05)
        assert (pixels.local_minimum(g, 11, where)[where] == ndimage.minimum_filter(g, 11)[where]).all()
        level, significant = edges.edge_levels(g, 0.6, 0.0, where=where, dark_only=True)
        m = ndimage.minimum_filter(g, 11)
        assert (significant == (where & (m < 0.6 - 0.03))).all()
        assert (level[significant] == (0.5 * (0.6 + m))[significant]).all()
    for n in (1000, 60_001, 400_000):
        for v in (rng.normal(size=n), rng.integers(0, 5, n).astype(float)):
            assert pixels.median(v) == float(np.median(v))
            assert np.allclose(pixels.percentiles(v, [0.5, 99.5]), np.percentile(v, [0.5, 99.5]),
                               rtol=1e-15, atol=0)


def test_the_box_mean_on_a_grid_is_scipys_uniform_filter():
    g = ndimage.gaussian_filter(np.random.default_rng(4).random((130, 170)), 1.0)
    assert np.allclose(edges._box_mean_on_grid(g, 7, 4), ndimage.uniform_filter(g, 7)[::4, ::4],
                       rtol=1e-12, atol=1e-14)


def test_otsu_of_the_smoothed_frame_is_skimages():
    from xec_nlp.measure.read.orientation import smoothed
    img = np.random.default_rng(5).random((80, 90))
    _, threshold = smoothed(img)
    assert threshold == skimage.filters.threshold_otsu(skimage.filters.gaussian(img, 1.0))


def _view():
    """A dark disc on a glass band, with noise: a small field of one sphere."""
    rng = np.random.default_rng(6)
    rr, cc = np.mgrid[:220, :320]
    img = np.full(rr.shape, 0.9)
    img[rr >= 160] = 0.25
    img[(rr - 110) ** 2 + (cc - 160) ** 2 < 55 ** 2] = 0.2
    img = ndimage.gaussian_filter(img, 1.5) + rng.normal(0, 0.01, img.shape)
    return load_image(img)


def test_a_frame_read_with_the_previous_frames_decisions_is_read_as_cold():
    img = _view()
    cold = read_field(img)
    warm = read_field(img, known=(cold.inverted, cold.turns))
    assert (warm.rotation, warm.inverted, warm.line) == (cold.rotation, cold.inverted, cold.line)
    assert np.array_equal(warm.outline, cold.outline)
    assert [(o.columns, o.refusal) for o in warm.objects] == [(o.columns, o.refusal) for o in cold.objects]
    assert len(cold.objects) == 1 and cold.objects[0].refusal is None
