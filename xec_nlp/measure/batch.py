"""Many spheres: fit a list of files on any executor, one result row per file as it finishes.

Room: *measurement* (batch).  Each file is an image (PNG, TIFF, BMP, JPEG)
or a CSV of edge points (columns ``x, z``).  Files are fitted on any
``concurrent.futures.Executor`` (a process pool, a Dask ``distributed``
client's ``client.get_executor()``, or none: in this process), and each
result is appended to a CSV and flushed as soon as it arrives, so an
interruption loses nothing already fitted; ``resume=True`` skips the files
already in that CSV.  Nothing here draws.
"""

from __future__ import annotations

import concurrent.futures
import csv
import math
import os
from dataclasses import dataclass

import numpy as np

from ..progress import progress

IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".bmp", ".jpg", ".jpeg")
FIELDS = ("file", "k", "k_std", "w", "w_std", "R0", "R0_std", "residual_rms", "noise",
          "n_points", "contact_angle_left", "contact_angle_right", "K_Pa", "K_Pa_std",
          "W_N_per_m", "W_std", "success", "message", "warnings")


@dataclass
class FileResult:
    """One file's outcome: its CSV ``row``, the fit (None on error) and the error text."""

    path: str
    row: dict
    fit: object = None
    error: str | None = None


def is_image(path) -> bool:
    return str(path).lower().endswith(IMAGE_SUFFIXES)


def read_edge_csv(path):
    """Edge points ``x, z`` from a CSV file with those columns."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "x" not in rows[0] or "z" not in rows[0]:
        raise ValueError(f"{path}: a CSV of edge points needs columns x and z")
    return np.array([float(r["x"]) for r in rows]), np.array([float(r["z"]) for r in rows])


def fit_file(path, library, *, pixel_size=None, length_unit=1e-6, gamma=None, z_down=None,
             contact_mask_px=None) -> FileResult:
    """Fit one file (an image needs ``pixel_size`` in units of ``length_unit``
    metres; CSV coordinates are in that unit; ``contact_mask_px``: see
    :func:`~xec_nlp.measure.image.fit_image`, None for its default).  Bad input
    becomes an error row, never an exception."""
    from .fit import fit_profile
    path = str(path)
    try:
        if is_image(path):
            from .image import fit_image
            mask = {} if contact_mask_px is None else {"contact_mask_px": contact_mask_px}
            fit = fit_image(path, pixel_size, library, gamma=gamma, length_unit=length_unit, **mask)
        else:
            x, z = read_edge_csv(path)
            fit = fit_profile(x, z, library, gamma=gamma, length_unit=length_unit, z_down=z_down)
    except (ValueError, KeyError, OSError) as err:
        return FileResult(path, {"file": path, "success": False, "message": f"error: {err}"}, None, str(err))
    row = {"file": path, **fit.row()}
    if fit.edge_map is not None:
        row["contact_angle_left"], row["contact_angle_right"] = fit.edge_map.contact_angles
    return FileResult(path, row, fit)


def done_files(csv_path) -> set:
    """Files already in a results CSV."""
    if not os.path.exists(csv_path):
        return set()
    with open(csv_path, newline="") as fh:
        return {r["file"] for r in csv.DictReader(fh)}


def fit_files(paths, library, csv_path, *, executor: concurrent.futures.Executor | None = None,
              resume=False, on_result=None, show_progress=None, **options) -> list:
    """Fit every file and append one row per file to ``csv_path`` as it finishes.

    Parameters
    ----------
    paths : sequence of path
    library : ProfileLibrary
    csv_path : path
        Results (columns :data:`FIELDS`); rewritten unless ``resume``.
    executor : concurrent.futures.Executor, optional
        Where the fits run (default: here, one after the other).
    resume : bool
        Skip files already in ``csv_path`` and append to it.
    on_result : callable, optional
        Called with each :class:`FileResult` in this process (for overlays).
    **options
        ``pixel_size``, ``length_unit``, ``gamma``, ``z_down``, ``contact_mask_px`` of
        :func:`fit_file`.

    Returns
    -------
    list of FileResult, in the order they finished.
    """
    paths = [str(p) for p in paths]
    done = done_files(csv_path) if resume else set()
    if not resume and os.path.exists(csv_path):
        os.remove(csv_path)
    todo = [p for p in paths if p not in done]
    new = not os.path.exists(csv_path)
    results = []
    with open(csv_path, "a", newline="") as fh, progress(total=len(todo), desc="fits",
                                                          enable=show_progress) as bar:
        writer = csv.DictWriter(fh, fieldnames=FIELDS, extrasaction="ignore")
        if new:
            writer.writeheader()
        if executor is None:
            stream = (fit_file(p, library, **options) for p in todo)
        else:
            futures = [executor.submit(fit_file, p, library, **options) for p in todo]
            stream = (f.result() for f in concurrent.futures.as_completed(futures))
        for res in stream:
            # float(v): a NumPy scalar's repr is "np.float64(...)" since NumPy 2
            writer.writerow({k: (repr(float(v)) if isinstance(v, float) and math.isfinite(v)
                                 else v) for k, v in res.row.items()})
            fh.flush()
            os.fsync(fh.fileno())
            bar.update(1)
            results.append(res)
            if on_result is not None:
                on_result(res)
    return results
