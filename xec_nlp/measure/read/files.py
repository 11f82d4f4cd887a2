"""Microscope files and videos: frames, pixel size and time stamps.

Room: *measurement* (images).  A microscope writes TIFF files that say what a pixel
is: ImageJ in its resolution tags (``XResolution``, pixels per ``unit`` of its
description) and frame interval (``finterval``), OME-TIFF in the XML of its first page
(``PhysicalSizeX`` and its unit, ``DeltaT`` of each plane or ``TimeIncrement``).  Both
are read with ``tifffile`` (the ``[image]`` extra).  A plain TIFF's resolution tags are
not trusted (cameras write 72 dpi into every file); nor is any other format's, which
carry none.  A multi-page file is a stack: a time-lapse (or any sequence) of one field,
one frame per page.

The microscopes' own formats (ND2, CZI, LIF, OME-Zarr, ...; an OME-TIFF of several
scenes or channels) are read through ``bioio`` and its reader plugins (the
``[microscope]`` extra, imported only when such a file is opened), one scene and one
channel at a time, frame by frame.  Videos (AVI, MP4, MOV) are stacks read frame by
frame through ``imageio-ffmpeg`` (the ``[video]`` extra), their times from the frame
rate; neither holds more than a frame in memory.  Nothing here finds edges.
"""

from __future__ import annotations

import importlib.util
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
#: files read through bioio (a folder for .zarr), and the plugin that reads each
MICROSCOPE_PLUGINS = {".nd2": "bioio-nd2", ".czi": "bioio-czi", ".lif": "bioio-lif",
                      ".zarr": "bioio-ome-zarr", ".dv": "bioio-dv", ".r3d": "bioio-dv",
                      ".sldy": "bioio-sldy", ".tif": "bioio-ome-tiff", ".tiff": "bioio-ome-tiff"}
MICROSCOPE_SUFFIXES = tuple(s for s in MICROSCOPE_PLUGINS if not s.startswith(".tif"))
#: videos, read frame by frame with imageio-ffmpeg
VIDEO_SUFFIXES = (".avi", ".mp4", ".mov", ".m4v", ".mkv")
#: format names of bioio's reader plugins (``pixel_size_from`` is ``bioio:<name>``)
FORMATS = {"ome_zarr": "OME-Zarr", "ome_tiff": "OME-TIFF", "nd2": "ND2", "czi": "CZI",
           "lif": "LIF", "tifffile": "TIFF", "dv": "DV", "sldy": "SLDY"}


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
        Where it came from: ``"ImageJ"``, ``"OME-TIFF"`` or ``"bioio:<format>"``.
    times_s : list of float or None
        Time of each frame [s] from the start, when the file states it.
    scene, channel : str or None
        The scene and channel of a microscope file read (None for other files).
    """

    path: str
    frames: int
    pixel_size_m: float | None
    source: str | None
    times_s: list | None
    _data: np.ndarray | None = None          # (frames, rows, cols[, samples])
    scene: str | None = None
    channel: str | None = None
    _read: object = None                     # frame index -> array, for a file read lazily

    def frame(self, index) -> np.ndarray:
        """Frame ``index`` (0-based) as an array (grey, or colour rows x cols x 3|4)."""
        if not 0 <= index < self.frames:
            raise IndexError(f"{self.path} has {self.frames} frame(s), not frame {index}")
        return self._read(index) if self._read is not None else self._data[index]

    def close(self):
        """Let go of the file (a video's decoder)."""
        getattr(self._read, "close", lambda: None)()


def is_video(path) -> bool:
    return str(path).lower().endswith(VIDEO_SUFFIXES)


def is_microscope(path) -> bool:
    """A microscope's own format, read through bioio (not a TIFF: those are read here)."""
    return str(path).lower().rstrip("/\\").endswith(MICROSCOPE_SUFFIXES)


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


def open_recording(path, *, scene=None, channel=None, z=None) -> Recording:
    """A :class:`Recording` of an image, microscope or video file.

    Parameters
    ----------
    path : path
        A TIFF (a stack's frames and its ImageJ or OME metadata), a microscope's file
        (ND2, CZI, LIF, OME-Zarr, ...: through bioio), a video (AVI, MP4, MOV), or any
        other image (one frame without metadata).
    scene, channel : int or str, optional
        The scene (default: the first) and channel (default: the only one; a file of
        several refuses without) of a microscope file or an OME-TIFF of several: an
        index or a name.  Other files have one of each and ignore them.
    z : int, optional
        The Z plane of a microscope file with both Z planes and time points.
    """
    path = str(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"image file {path} does not exist")
    if is_video(path):
        return _open_video(path)
    if is_microscope(path):
        return _open_bioio(path, scene, channel, z)
    if not is_tiff(path):
        from .segment import _skimage
        try:
            data = _skimage().io.imread(path)
        except Exception as err:           # the imaging backends' messages run over many lines
            raise ValueError(f"cannot read {path} as an image: {_line(err)}") from None
        return Recording(path, 1, None, None, None, data[None])
    tifffile = _tifffile()
    try:
        with tifffile.TiffFile(path) as tif:
            sizes = dict(zip(tif.series[0].axes, tif.series[0].shape))
            several = len(tif.series) > 1 or sizes.get("C", 1) > 1 or min(sizes.get("Z", 1),
                                                                           sizes.get("T", 1)) > 1
            if tif.is_ome and several:      # scenes, channels, planes to choose: bioio's
                data = None
            else:
                data, frames = _frames_of(tif.series[0], path)
                size, times, source = None, None, None
            if data is not None and tif.is_ome:
                size, times = _ome(tif, frames)
                source = "OME-TIFF" if size else None
            if data is not None and size is None and tif.is_imagej:
                size, interval = _imagej(tif)
                source = "ImageJ" if size else None
                if interval and frames > 1:
                    times = [i * interval for i in range(frames)]
    except (tifffile.TiffFileError, ValueError, KeyError, IndexError) as err:
        if isinstance(err, ValueError) and str(err).startswith(path):
            raise
        raise ValueError(f"cannot read {path} as a TIFF: {str(err).splitlines()[0][:160]}") from None
    if data is None:
        return _open_bioio(path, scene, channel, z)
    if size is not None and not (math.isfinite(size) and size > 0):
        size, source = None, None
    return Recording(path, frames, size, source, times, data if frames > 1 else data[None])


def _line(err, which=0):
    """One line of an error's message (the first, or ``which``), at most 160 characters."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return lines[which][:160] if lines else type(err).__name__


def _extra(module, extra, path):
    """``module`` imported, or a one-line ImportError naming the extra to install."""
    if importlib.util.find_spec(module) is None:
        raise ImportError(f"reading {os.path.basename(path.rstrip('/')) or path} needs the "
                          f"{extra} extra: pip install 'xec_nlp[{extra}]'")
    return importlib.import_module(module)


def _pick(wanted, names, what, path, flag):
    """The index of ``wanted`` (an index or a name) among ``names``."""
    if str(wanted).strip().lstrip("-").isdigit() and str(wanted) not in names:
        index = int(wanted)
        if 0 <= index < len(names):
            return index
    elif str(wanted) in names:
        return names.index(str(wanted))
    raise ValueError(f"{path} has no {what} {wanted!r}: its {what}s are "
                     f"{_listed(names)} (pass {flag} NAME or INDEX)")


def _listed(names):
    return ", ".join(f"{i}: {n}" for i, n in enumerate(names))


def _in(unit, to, default):
    """Metres (``to='m'``) or seconds per ``unit`` (a pint unit or OME's name), or ``default``."""
    if hasattr(unit, "_REGISTRY"):         # pint's
        try:
            return float((1 * unit).to(to).magnitude)
        except Exception:                  # a unit that is no length or time
            return default
    name = str(getattr(unit, "value", unit)).strip().lower()          # None: the default
    return (UNITS_M if to == "m" else TIME_S).get(name, default)


def _ome_images(img):
    """The OME metadata's images (one a scene), or none."""
    try:
        return list(img.ome_metadata.images)
    except Exception:                      # a reader without OME metadata
        return []


def _bioio_ome(img):
    """The OME metadata's pixels of the current scene, or None."""
    images = _ome_images(img)
    return images[img.current_scene_index].pixels if images else None


def _bioio_times(img, frames, c, z):
    """Each time point's time [s] from the start: the file's interval, or the planes' DeltaT."""
    interval = getattr(img.standard_metadata, "timelapse_interval", None)
    if interval:
        return [i * interval.total_seconds() for i in range(frames)]
    pixels = _bioio_ome(img)
    if pixels is None:
        return None
    planes = sorted((p.the_t, p.delta_t * _in(p.delta_t_unit, "s", 1.0)) for p in pixels.planes
                    if p.delta_t is not None and p.the_c == c and p.the_z == z)
    if len(planes) >= frames:
        return [t - planes[0][1] for _, t in planes[:frames]]
    if pixels.time_increment:
        step = pixels.time_increment * _in(pixels.time_increment_unit, "s", 1.0)
        return [i * step for i in range(frames)]
    return None


def _open_bioio(path, scene, channel, z):
    """A microscope file's scene and channel through bioio, frame by frame."""
    bioio = _extra("bioio", "microscope", path)
    try:
        img = bioio.BioImage(path)
        scenes = [str(s) for s in img.scenes]
    except Exception as err:               # no plugin for it, or a broken file
        plugin = MICROSCOPE_PLUGINS.get(os.path.splitext(path.rstrip("/\\"))[1].lower())
        hint = f" (its reader plugin: pip install {plugin})" if plugin else ""
        raise ValueError(f"cannot read {path} with bioio: {_line(err)}{hint}") from None
    if scene is not None:           # bioio's scene id, its index, or the OME name of the image
        named = [str(i.name) for i in _ome_images(img)]
        pick = named.index(str(scene)) if str(scene) in named and str(scene) not in scenes else None
        img.set_scene(pick if pick is not None else _pick(scene, scenes, "scene", path, "--scene"))
    native = "".join(img.reader.dims.order)
    if "X" not in native or "Y" not in native:
        raise ValueError(f"{path} (scene {img.current_scene}): its axes {native} have no X and Y "
                         "(rows and columns): save the views as images of Y and X")
    sizes = dict(zip(img.dims.order, img.dims.shape))
    names = [str(n) for n in (img.channel_names or range(sizes.get("C", 1)))]
    if channel is None and sizes.get("C", 1) > 1:
        raise ValueError(f"{path} has {sizes['C']} channels ({_listed(names)}): pass --channel "
                         "NAME or INDEX for the one to fit")
    c = 0 if channel is None else _pick(channel, names, "channel", path, "--channel")
    T, Z = sizes.get("T", 1), sizes.get("Z", 1)
    if T > 1 and Z > 1 and z is None:
        raise ValueError(f"{path} has {T} time points of {Z} Z planes: pass --z INDEX for the "
                         "plane to fit through time (or save one Z plane, or one time point)")
    if z is not None and not 0 <= int(z) < Z:
        raise ValueError(f"{path} has {Z} Z plane(s), not --z {z}")
    axis = "Z" if Z > 1 and z is None else "T"
    frames = sizes.get(axis, 1)
    order = "YXS" if sizes.get("S", 1) > 1 else "YX"
    fixed = {a: i for a, i in (("C", c), ("Z", int(z or 0)), ("T", 0)) if a in sizes}

    def read(i):
        return np.asarray(img.get_image_dask_data(order, **{**fixed, axis: i}).compute())

    size, props = img.physical_pixel_sizes.X, getattr(img, "dimension_properties", None)
    unit = getattr(getattr(props, "X", None), "unit", None) or \
        getattr(_bioio_ome(img), "physical_size_x_unit", None)      # bioio's default: um
    size = size * _in(unit, "m", 1e-6) if size else None
    size = size if size is not None and math.isfinite(size) and size > 0 else None
    module = type(img.reader).__module__.split(".")[0].removeprefix("bioio_")
    source = f"bioio:{FORMATS.get(module, module)}" if size else None
    times = _bioio_times(img, frames, c, int(z or 0)) if axis == "T" and frames > 1 else None
    return Recording(path, frames, size, source, times, scene=scenes[img.current_scene_index],
                     channel=names[c], _read=read)


class _Video:
    """A video's frames in order through one ffmpeg pipe (reopened to go back): one frame
    held at a time."""

    def __init__(self, path, ffmpeg, size):
        self.path, self.ffmpeg, self.size = path, ffmpeg, size
        self.frames, self.next, self.last = None, 0, (None, None)

    def __call__(self, index):
        if self.last[0] == index:
            return self.last[1]
        if self.frames is None or index < self.next:
            self.close()
            self.frames, self.next = self.ffmpeg.read_frames(self.path, pix_fmt="rgb24"), 0
            next(self.frames)              # the metadata
        while self.next <= index:
            raw = next(self.frames, None)
            if raw is None:
                raise ValueError(f"{self.path} ends before frame {index}")
            self.next += 1
        cols, rows = self.size
        frame = np.frombuffer(raw, np.uint8).reshape(rows, cols, 3).copy()   # writable
        self.last = (index, frame)
        return frame

    def close(self):
        if self.frames is not None:
            self.frames.close()            # ends the ffmpeg process
            self.frames = None


def _open_video(path):
    """A video as a stack: its frames (colour, rows x cols x 3) one at a time, its times
    from the frame rate; no pixel size (videos state none)."""
    ffmpeg = _extra("imageio_ffmpeg", "video", path)
    try:
        reader = ffmpeg.read_frames(path)
        meta = next(reader)
        reader.close()
        frames, _ = ffmpeg.count_frames_and_secs(path)
    except Exception as err:               # not a video ffmpeg reads
        raise ValueError(f"cannot read {path} as a video: {_line(err, -1)}") from None
    if frames < 1:
        raise ValueError(f"{path} holds no video frame")
    fps = float(meta.get("fps") or 0)
    times = [i / fps for i in range(frames)] if fps > 0 and frames > 1 else None
    return Recording(path, frames, None, None, times, _read=_Video(path, ffmpeg, meta["size"]))
