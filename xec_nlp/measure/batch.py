"""Many spheres: fit a list of files on any executor, one result row per file as it finishes.

Room: *measurement* (batch).  Each file is an image (PNG, TIFF, BMP, JPEG)
or a CSV of edge points (columns ``x, z``).  Files are fitted on any
``concurrent.futures.Executor`` (a process pool, a Dask ``distributed``
client's ``client.get_executor()``, or none: in this process), and each
result is appended to a :class:`~xec_nlp.records.Table` as soon as it arrives,
so an interruption loses nothing already fitted and a torn last row is redone;
``resume=True`` skips the files already there (the same file however its path is
spelled).  A file that cannot be fitted, for whatever reason, is an error row
(one line), never the end of the batch.  Nothing here draws.
"""

from __future__ import annotations

import concurrent.futures
import csv
import os
from dataclasses import dataclass

import numpy as np

from ..progress import progress
from ..records import Interrupted, Table, one_line, read_table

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


def canonical(path) -> str:
    """One name for a file however it is spelled (``./x.png``, ``x.png``, an absolute path)."""
    return os.path.realpath(os.path.abspath(str(path)))


def read_edge_csv(path):
    """Edge points ``x, z`` from a CSV file with those columns."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "x" not in rows[0] or "z" not in rows[0]:
        raise ValueError(f"{path}: a CSV of edge points needs columns x and z")
    try:
        return np.array([float(r["x"]) for r in rows]), np.array([float(r["z"]) for r in rows])
    except (TypeError, ValueError):
        raise ValueError(f"{path}: its x and z columns must hold numbers") from None


def _error(path, err) -> FileResult:
    known = isinstance(err, (ValueError, OSError, KeyError))
    text = one_line(err) if known else f"internal error ({type(err).__name__}: {one_line(err)})"
    return FileResult(path, {"file": path, "success": False, "message": f"error: {text}"}, None,
                      text)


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
    except Exception as err:             # anything a file can do to a fit: its own row
        return _error(path, err)
    row = {"file": path, **fit.row()}
    if fit.edge_map is not None:
        row["contact_angle_left"], row["contact_angle_right"] = fit.edge_map.contact_angles
    return FileResult(path, row, fit)


def done_files(csv_path) -> set:
    """Files already in a results CSV (their :func:`canonical` names)."""
    if not os.path.exists(csv_path):
        return set()
    return {canonical(r["file"]) for r in read_table(csv_path)}


def unique_paths(paths) -> list:
    """``paths`` without repeats of one file under other spellings (the first spelling kept)."""
    seen, out = set(), []
    for p in paths:
        c = canonical(p)
        if c not in seen:
            seen.add(c)
            out.append(str(p))
    return out


def fit_files(paths, library, csv_path, *, executor: concurrent.futures.Executor | None = None,
              resume=False, on_result=None, show_progress=None, stop=None, **options) -> list:
    """Fit every file and append one row per file to ``csv_path`` as it finishes.

    Parameters
    ----------
    paths : sequence of path
        A file given twice (under any spelling) is fitted once.
    library : ProfileLibrary
    csv_path : path
        Results (columns :data:`FIELDS`); rewritten unless ``resume``.
    executor : concurrent.futures.Executor, optional
        Where the fits run (default: here, one after the other).
    resume : bool
        Skip files already in ``csv_path`` and append to it (a torn last row is
        dropped and its file fitted again).
    on_result : callable, optional
        Called with each :class:`FileResult` in this process (for overlays).
    stop : callable, optional
        Checked after each result is written: when it returns True, the fits not
        yet started are cancelled and :class:`~xec_nlp.records.Interrupted` is raised.
    **options
        ``pixel_size``, ``length_unit``, ``gamma``, ``z_down``, ``contact_mask_px`` of
        :func:`fit_file`.

    Returns
    -------
    list of FileResult, in the order they finished.
    """
    paths = unique_paths(paths)
    table = Table(csv_path, FIELDS, resume=resume)
    done = {canonical(r["file"]) for r in table.rows}
    todo = [p for p in paths if canonical(p) not in done]
    results, futures = [], []
    try:
        with progress(total=len(todo), desc="fits", enable=show_progress) as bar:
            if executor is None:
                stream = (fit_file(p, library, **options) for p in todo)
            else:
                futures = [executor.submit(fit_file, p, library, **options) for p in todo]
                stream = (f.result() for f in concurrent.futures.as_completed(futures))
            for res in stream:
                table.append(res.row)
                bar.update(1)
                results.append(res)
                if on_result is not None:
                    on_result(res)
                if stop is not None and stop():
                    raise Interrupted
    finally:
        for f in futures:
            f.cancel()                     # the fits not started; running ones finish
        table.close()
    return results
