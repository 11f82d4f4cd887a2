import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def field_library():
    """The profile library of the field and transparent-sphere tests (25 k x 11 w at n = 100),
    built once per test process."""
    from xec_nlp.measure.fit import library as lib_mod
    return lib_mod.build_library(np.geomspace(0.05, 500, 25),
                                 [0.1, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.7, 1.85, 1.98], n=100)


@pytest.fixture
def textured_band():
    """A function: a rendered view with bright streaks in its glass band (test_measure's
    single view, test_field's field)."""
    return _textured_band


def _textured_band(img, glass_row, rng, phase=0.0):
    """``img`` with four wavy bright streaks in its glass band, 10 px under its top and
    on (+-4 px, the waves' phase shifted by ``phase``), reaching both borders (the look of
    pyDSA's band: not holes in the glass)."""
    out = img.astype(float)
    rows, cols = out.shape
    air = float(np.median(out[:20]))
    c = np.arange(cols)
    r = np.arange(rows)[:, None]
    for top, depth, lo, hi in ((10, 6, 0, cols), (22, 7, 0, 0.63 * cols), (25, 6, 0.45 * cols, cols),
                               (36, 5, 0, cols)):
        wave = glass_row + top + 2.5 * np.sin(c / 37.0 + top + phase) + 1.5 * np.sin(c / 11.0)
        band = (r >= wave) & (r < wave + depth) & (c >= lo) & (c < hi)
        out[band] = 0.8 * air + rng.normal(0, 3, band.sum())
    return np.clip(out, 0, 255).astype(np.uint8)
