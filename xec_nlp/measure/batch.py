"""Many spheres: fit a list of files on any executor, their rows written as they finish.

Room: *measurement* (batch).  Each file is an image (PNG, TIFF, BMP, JPEG; a
multi-page TIFF is a stack of frames), a microscope's file (ND2, CZI, LIF, OME-Zarr, ...:
one scene and channel of it), a video (AVI, MP4, MOV: a stack) or a CSV of edge points
(columns ``x, z``).  An image is a field of view: one row per object in it
(:func:`~xec_nlp.measure.fit.field.fit_field`), per frame for a stack (every frame, or
those of a ``frames`` slice), each frame warm-started from the last fitted.  Files are fitted on any ``concurrent.futures.Executor``
(a process pool, a Dask ``distributed`` client's ``client.get_executor()``, or none:
in this process, where a stack's rows are written frame by frame), and the rows are
appended to a :class:`~xec_nlp.records.Table` as soon as they arrive, so an interruption
loses nothing already fitted: ``resume=True`` keeps the frames whose rows are all there
(a frame cut off half-way is redone, however a file's path is spelled) and fits the
rest.  A file or frame that cannot be fitted, for whatever reason, is an error row
(one line), never the end of the batch.  Nothing here draws.
"""

from __future__ import annotations

import concurrent.futures
import csv
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..progress import progress
from ..records import Interrupted, Table, one_line, read_table

IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".bmp", ".jpg", ".jpeg")
FIELDS = ("file", "frame", "time_s", "sphere", "objects", "x_px", "y_px", "k", "k_std",
          "k_upper_95", "k_lower_95", "w", "w_std", "R0", "R0_std", "residual_rms", "noise", "misfit",
          "bond", "bond_std", "young_angle", "young_angle_std",
          "n_points", "dropped_fraction", "contact_angle_left", "contact_angle_right",
          "pixel_size", "pixel_size_from", "K_Pa", "K_Pa_std", "K_Pa_upper_95", "K_Pa_lower_95", "W_N_per_m",
          "W_std", "gamma_N_per_m", "gamma_std", "flags", "success", "message", "warnings")


@dataclass
class FileResult:
    """One file's outcome: its CSV ``rows`` (one per object and frame), the fits, the
    field fits of its frames (``(frame, FieldFit)``, for overlays) and the first error
    (the file's, or a frame's) as text."""

    path: str
    rows: list
    fits: list = field(default_factory=list)
    error: str | None = None
    fields: list = field(default_factory=list)

    @property
    def row(self) -> dict:
        """The first row (the only one of a CSV file or a one-sphere view)."""
        return self.rows[0]

    @property
    def fit(self):
        """The first fit, or None."""
        return self.fits[0] if self.fits else None


def is_image(path) -> bool:
    """An image, a microscope's file or a video (anything but a CSV of edge points)."""
    from .read.files import is_microscope, is_video
    return str(path).lower().endswith(IMAGE_SUFFIXES) or is_microscope(path) or is_video(path)


def frame_slice(text) -> slice:
    """The frames ``start:stop:step`` (Python's slice of the frame numbers, from 0; ``5``
    is frame 5 alone) as a slice; a ValueError says what is wrong."""
    parts = str(text).strip().split(":")
    try:
        if len(parts) == 1:
            index = int(parts[0])
            return slice(index, index + 1 if index != -1 else None)
        if len(parts) > 3:
            raise ValueError
        values = [int(p) if p.strip() else None for p in parts]
    except ValueError:
        raise ValueError(f"frames {text!r}: give start:stop:step (integers, any of them "
                         "left out: 0:100:5, ::10, 20:)") from None
    if len(values) == 3 and values[2] is not None and values[2] < 1:
        raise ValueError(f"frames {text!r}: the step must be >= 1")
    return slice(*values)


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


def _error_text(err) -> str:
    known = isinstance(err, (ValueError, OSError, KeyError, ImportError))
    return one_line(err) if known else f"internal error ({type(err).__name__}: {one_line(err)})"


def _error(path, err, frame="") -> FileResult:
    text = _error_text(err)
    return FileResult(path, [{"file": path, "frame": frame, "objects": 1, "success": False,
                              "message": f"error: {text}"}], [], text)


def _pixel_size(recording, pixel_size, length_unit):
    """The pixel size [length unit] and where it came from: given, or the file's metadata."""
    if pixel_size is not None:
        return float(pixel_size), "given"
    if recording.pixel_size_m:
        return recording.pixel_size_m / length_unit, recording.source
    raise ValueError(f"{recording.path} states no pixel size (no ImageJ, OME or microscope "
                     "metadata; videos state none): give pixel_size (xec-fit --pixel-size)")


def _fit_recording(path, library, pixel_size, length_unit, options, done_frames, on_rows,
                   selection, frames):
    from .read.files import open_recording
    rec = open_recording(path, **selection)
    try:
        return _fit_frames(rec, path, library, pixel_size, length_unit, options, done_frames,
                           on_rows, frames)
    finally:
        rec.close()


def _fit_frames(rec, path, library, pixel_size, length_unit, options, done_frames, on_rows,
                frames):
    from .fit.field import fit_field
    px, source = _pixel_size(rec, pixel_size, length_unit)
    todo = range(rec.frames) if frames is None else range(rec.frames)[frames]
    if not todo:
        text = ":".join("" if v is None else str(v) for v in (frames.start, frames.stop, frames.step))
        raise ValueError(f"frames {text} select none of the {rec.frames} frame(s) of {path}")
    out = FileResult(path, [])
    previous = None
    for i in todo:
        if i in done_frames:
            previous = None
            continue
        frame = i if rec.frames > 1 else ""
        common = {"file": path, "frame": frame, "pixel_size": px, "pixel_size_from": source,
                  "time_s": rec.times_s[i] if rec.times_s else ""}
        try:
            ff = fit_field(rec.frame(i), px, library, length_unit=length_unit, warm_start=previous,
                           **options)
        except Interrupted:
            raise
        except Exception as err:          # anything a frame can do to a fit: its own row
            text = _error_text(err)
            rows = [{**common, "objects": 1, "success": False, "message": f"error: {text}"}]
            out.error = out.error or (text if rec.frames == 1 else f"frame {i}: {text}")
            previous = None
        else:
            rows = [{**common, "objects": len(ff.spheres), **r} for r in ff.rows()]
            for sphere in ff.spheres:
                if sphere.fit is not None:
                    sphere.fit.frame, sphere.fit.sphere = frame, sphere.sphere
                    sphere.fit.time_s = float(rec.times_s[i]) if rec.times_s else math.nan
                    out.fits.append(sphere.fit)
            if ff.field is not None:          # its pixels are the file's: not carried back
                ff.field.g, ff.field.outline = None, None
            out.fields.append((frame, ff))
            previous = ff
        out.rows.extend(rows)
        if on_rows is not None:
            on_rows(rows)
    return out


def fit_file(path, library, *, pixel_size=None, length_unit=1e-6, gamma=None, z_down=None,
             contact_mask_px=None, done_frames=(), on_rows=None, scene=None, channel=None,
             z=None, frames=None, bond=0.0, density_difference=None) -> FileResult:
    """Fit one file: an image (every object of every frame; ``pixel_size`` in units of
    ``length_unit`` metres, default: the file's ImageJ, OME or microscope metadata) or a
    CSV of edge points in that unit.  ``contact_mask_px``: see
    :func:`~xec_nlp.measure.fit.view.fit_image` (None for its default); ``done_frames``:
    frames of a stack to skip; ``on_rows``: called with each frame's rows as they come;
    ``scene``, ``channel``, ``z``: of a microscope file (see
    :func:`~xec_nlp.measure.read.files.open_recording`); ``frames``: the frames of a stack
    to fit (a slice, or text ``start:stop:step``; default all); ``bond``,
    ``density_difference``: gravity (see :func:`~xec_nlp.measure.fit.profile.fit_profile`;
    ``bond="fit"`` fits the Bond number).  ``length_unit`` None: no scale, lengths in
    pixels.  Bad input becomes an error row, never an exception."""
    from .fit.profile import fit_profile
    path = str(path)
    options = {"gamma": gamma, "bond": bond, "density_difference": density_difference}
    if contact_mask_px is not None:
        options["contact_mask_px"] = contact_mask_px
    try:
        if is_image(path):
            frames = frame_slice(frames) if isinstance(frames, (str, int)) else frames
            return _fit_recording(path, library, pixel_size, length_unit, options,
                                  set(done_frames), on_rows,
                                  {"scene": scene, "channel": channel, "z": z}, frames)
        x, z = read_edge_csv(path)
        fit = fit_profile(x, z, library, gamma=gamma, length_unit=length_unit, z_down=z_down,
                          bond=bond, density_difference=density_difference)
    except Interrupted:
        raise
    except Exception as err:             # anything a file can do to a fit: its own row
        res = _error(path, err)
        if on_rows is not None:
            on_rows(res.rows)
        return res
    fit.frame, fit.sphere = "", 1
    rows = [{"file": path, "frame": "", "sphere": 1, "objects": 1, **fit.row()}]
    if on_rows is not None:
        on_rows(rows)
    return FileResult(path, rows, [fit])


def complete_frames(rows) -> list:
    """The rows of the frames (of a file) whose rows are all there: as many as the
    ``objects`` each of them names (a frame cut off half-way is left out, to be redone)."""
    groups = {}
    for r in rows:
        groups.setdefault((canonical(r["file"]), r.get("frame", "")), []).append(r)
    out = []
    for group in groups.values():
        try:
            whole = len(group) >= int(float(group[0].get("objects") or 1))
        except ValueError:
            whole = True
        if whole:
            out.extend(group)
    return out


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


def _done(rows) -> dict:
    """``{canonical file: set of frames done}`` (``""`` for a file of one frame)."""
    done = {}
    for r in rows:
        done.setdefault(canonical(r["file"]), set()).add(r.get("frame", ""))
    return done


def fit_files(paths, library, csv_path, *, executor: concurrent.futures.Executor | None = None,
              resume=False, on_result=None, show_progress=None, stop=None, **options) -> list:
    """Fit every file and append its rows to ``csv_path`` as they come.

    Parameters
    ----------
    paths : sequence of path
        A file given twice (under any spelling) is fitted once.
    library : ProfileLibrary
    csv_path : path
        Results (columns :data:`FIELDS`); rewritten unless ``resume``.
    executor : concurrent.futures.Executor, optional
        Where the fits run (default: here, one after the other, a stack's rows written
        frame by frame; on an executor, a file's rows come when the file is done).
    resume : bool
        Keep the frames whose rows are all in ``csv_path`` and fit the rest (a torn last
        row, or a frame cut off half-way, is fitted again).
    on_result : callable, optional
        Called with each :class:`FileResult` in this process (for overlays).
    stop : callable, optional
        Checked after each file (and each frame, here): when it returns True, the fits not
        yet started are cancelled and :class:`~xec_nlp.records.Interrupted` is raised.
    **options
        ``pixel_size``, ``length_unit``, ``gamma``, ``z_down``, ``contact_mask_px``,
        ``scene``, ``channel``, ``z``, ``frames`` of :func:`fit_file`.

    Returns
    -------
    list of FileResult, in the order they finished.
    """
    paths = unique_paths(paths)
    table = Table(csv_path, FIELDS, resume=resume, keep=complete_frames)
    done = _done(table.rows)
    todo = [(p, sorted(int(float(f)) for f in done.get(canonical(p), ()) if f != ""))
            for p in paths if "" not in done.get(canonical(p), ())]
    results, futures = [], []

    def write(rows):
        for row in rows:
            table.append(row)
        if executor is None and stop is not None and stop():
            raise Interrupted

    try:
        with progress(total=len(todo), desc="files", enable=show_progress) as bar:
            if executor is None:
                stream = (fit_file(p, library, done_frames=d, on_rows=write, **options)
                          for p, d in todo)
            else:
                futures = [executor.submit(fit_file, p, library, done_frames=d, **options)
                           for p, d in todo]
                stream = (f.result() for f in concurrent.futures.as_completed(futures))
            for res in stream:
                if executor is not None:
                    write(res.rows)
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
