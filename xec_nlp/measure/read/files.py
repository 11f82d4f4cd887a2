"""Microscope files: frames, pixel size and time stamps from TIFF metadata.

Room: *measurement* (images).  A microscope writes TIFF files that say what a pixel
is: ImageJ in its resolution tags (``XResolution``, pixels per ``unit`` of its
description) and frame interval (``finterval``), OME-TIFF in the XML of its first page
(``PhysicalSizeX`` and its unit, ``DeltaT`` of each plane or ``TimeIncrement``).  Both
are read with ``tifffile`` (the ``[image]`` extra).  A plain TIFF's resolution tags are
not trusted (cameras write 72 dpi into every file); nor is any other format's, which
carry none.  A multi-page file is a stack: a time-lapse (or any sequence) of one field,
one frame per page.  Nothing here finds edges.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

#: metres per unit, for the unit names ImageJ and OME write
UNITS_M = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "micron": 1e-6,
           "microns": 1e-6, "micrometer": 1e-6, "micrometre": 1e-6, "\\u00b5m": 1e-6,
           "nm": 1e-9, "nanometer": 1e-9, "å": 1e-10, "angstrom": 1e-10}
#: seconds per unit of a time stamp
TIME_S = {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0, "h": 3600.0}
#: axes of a stack's frames (the first of them that is longer than 1)
FRAME_AXES = "TZIQ"


@dataclass
class Recording:
    """One image file: its frames and what its metadata say.

    Attributes
    ----------
    path : str
    frames : int
        Number of frames (1 for a single image).
    pixel_size_m : float or None
        Pixel size [m] from the metadata (None when the file states none).
    source : str or None
        Where it came from: ``"ImageJ"`` or ``"OME-TIFF"``.
    times_s : list of float or None
        Time of each frame [s] from the start, when the file states it.
    """

    path: str
    frames: int
    pixel_size_m: float | None
    source: str | None
    times_s: list | None
    _data: np.ndarray | None = None          # (frames, rows, cols[, samples])

    def frame(self, index) -> np.ndarray:
        """Frame ``index`` (0-based) as an array (grey, or colour rows x cols x 3|4)."""
        if not 0 <= index < self.frames:
            raise IndexError(f"{self.path} has {self.frames} frame(s), not frame {index}")
        return self._data[index]


def is_tiff(path) -> bool:
    return str(path).lower().endswith((".tif", ".tiff"))


def _tifffile():
    try:
        import tifffile
    except ImportError as err:
        raise ImportError("reading TIFF metadata needs tifffile: pip install 'xec_nlp[image]'") from err
    return tifffile


def _imagej(tif):
    meta = tif.imagej_metadata or {}
    unit = str(meta.get("unit", "")).strip().lower()
    size = None
    if unit in UNITS_M:
        num, den = tif.pages[0].tags["XResolution"].value if "XResolution" in tif.pages[0].tags else (0, 1)
        if num > 0 and den > 0:
            size = UNITS_M[unit] * den / num
    interval = meta.get("finterval")
    return size, (float(interval) if interval else None)


def _ome(tif, frames):
    try:
        root = ET.fromstring(tif.ome_metadata)
    except ET.ParseError:
        return None, None
    pixels = next((el for el in root.iter() if el.tag.endswith("}Pixels")), None)
    if pixels is None:
        return None, None
    size = None
    value, unit = pixels.get("PhysicalSizeX"), pixels.get("PhysicalSizeXUnit", "µm").strip().lower()
    if value is not None and unit in UNITS_M and float(value) > 0:
        size = float(value) * UNITS_M[unit]
    planes = [el for el in pixels if el.tag.endswith("}Plane") and el.get("DeltaT") is not None]
    times = None
    if len(planes) >= frames > 1:
        scale = TIME_S.get(planes[0].get("DeltaTUnit", "s").strip().lower(), 1.0)
        times = sorted(float(p.get("DeltaT")) * scale for p in planes)[:frames]
        times = [t - times[0] for t in times]
    elif pixels.get("TimeIncrement") is not None and frames > 1:
        scale = TIME_S.get(pixels.get("TimeIncrementUnit", "s").strip().lower(), 1.0)
        times = [i * float(pixels.get("TimeIncrement")) * scale for i in range(frames)]
    return size, times


def _frames_of(series, path):
    """The series' data as (frames, rows, cols[, samples]) and the frame count."""
    data, axes = series.asarray(), series.axes
    keep = [i for i, a in enumerate(axes) if data.shape[i] > 1 or a in "YXS"]
    data = data.reshape([data.shape[i] for i in keep])
    axes = "".join(axes[i] for i in keep).replace("S", "") if data.shape[-1] in (3, 4) else \
        "".join(axes[i] for i in keep)
    others = axes.replace("Y", "").replace("X", "").replace("S", "")
    if not others:
        return data, 1
    if len(others) > 1 or others not in FRAME_AXES:
        hint = ""
        if others == "C":
            hint = (f" (if these {data.shape[0]} channels are frames of a time-lapse, label them: "
                    "in ImageJ Image > Hyperstacks > Re-order Hyperstack, channels to frames; "
                    "tifffile.imwrite(..., imagej=True, metadata={'axes': 'TYX'}))")
        raise ValueError(f"{path}: a stack with axes {series.axes} of shape {series.shape}: give "
                         "one field as a sequence of grey frames (one channel, one axis of frames)"
                         + hint)
    return data, data.shape[0]


def open_recording(path) -> Recording:
    """A :class:`Recording` of an image file (a TIFF stack's frames and metadata; any
    other file is one frame without metadata)."""
    path = str(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"image file {path} does not exist")
    if not is_tiff(path):
        from .segment import _skimage
        try:
            data = _skimage().io.imread(path)
        except Exception as err:           # the imaging backends' messages run over many lines
            lines = [line.strip() for line in str(err).splitlines() if line.strip()]
            raise ValueError(f"cannot read {path} as an image: "
                             f"{lines[0][:160] if lines else type(err).__name__}") from None
        return Recording(path, 1, None, None, None, data[None])
    tifffile = _tifffile()
    try:
        with tifffile.TiffFile(path) as tif:
            data, frames = _frames_of(tif.series[0], path)
            size, times, source = None, None, None
            if tif.is_ome:
                size, times = _ome(tif, frames)
                source = "OME-TIFF" if size else None
            if size is None and tif.is_imagej:
                size, interval = _imagej(tif)
                source = "ImageJ" if size else None
                if interval and frames > 1:
                    times = [i * interval for i in range(frames)]
    except (tifffile.TiffFileError, ValueError, KeyError, IndexError) as err:
        if isinstance(err, ValueError) and str(err).startswith(path):
            raise
        raise ValueError(f"cannot read {path} as a TIFF: {str(err).splitlines()[0][:160]}") from None
    if size is not None and not (math.isfinite(size) and size > 0):
        size, source = None, None
    return Recording(path, frames, size, source, times, data if frames > 1 else data[None])
