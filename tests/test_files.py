"""Microscope files (through bioio) and videos (through imageio-ffmpeg) as stacks.

Test data: side views rendered by ``synthetic.render_side_view`` from profiles solved at
n = 200, written by bioio's own writers (``OMEZarrWriter``, ``OmeTiffWriter``) with a
physical pixel size and a time interval, and by imageio-ffmpeg (an MP4 at its highest
quality); read back and fitted by ``xec-fit`` with a small n = 100 library.
"""
import csv
import importlib.util
import tracemalloc

import numpy as np
import pytest

import xec_nlp
from xec_nlp.cli import fit as cli_fit
from xec_nlp.measure.batch import frame_slice
from xec_nlp.measure.fit import library as lib_mod
from xec_nlp.measure.read.files import open_recording
from xec_nlp.testing import synthetic as syn

pytest.importorskip("skimage")
pytestmark = pytest.mark.filterwarnings("ignore:As of version 0.4.0, the parser argument")  # bioio-ome-tiff's
PX, R0, K, W = 0.25, 10.0, 2.0, 1.7          # um per pixel, um, the sphere's k and w


def _bioio():
    pytest.importorskip("bioio")
    pytest.importorskip("bioio_ome_zarr")
    return pytest.importorskip("bioio_ome_tiff")


@pytest.fixture(scope="module")
def lib_path(tmp_path_factory):
    lib = lib_mod.build_library(np.geomspace(0.5, 8, 5), [1.3, 1.5, 1.7, 1.85], n=100)
    path = tmp_path_factory.mktemp("lib") / "lib.npz"
    lib.save(path)
    return str(path)


@pytest.fixture(scope="module")
def view():
    """One side view, 8 bit, its sides even (as H.264 wants)."""
    b = lib_mod.b_over_k_from_poisson(lib_mod.PAPER_NU) * K
    img, _ = syn.render_side_view(xec_nlp.solve_xec(K, W, b=b, n=200).profile, R0, PX, rng=1,
                                  bits=8)
    rows, cols = img.shape
    return np.pad(img, ((0, -rows % 16), (0, -cols % 16)), mode="edge")


def _zarr(path, data, px=PX, dt=0.5, channels=None):
    """An OME-Zarr of ``data`` (T, C, Z, Y, X) by bioio-ome-zarr's writer."""
    from bioio_ome_zarr.writers import Channel, OMEZarrWriter
    kw = {"channels": [Channel(label=c, color="FFFFFF") for c in channels]} if channels else {}
    writer = OMEZarrWriter(str(path), level_shapes=data.shape, dtype=data.dtype,
                           axes_names=list("tczyx"),
                           axes_types=["time", "channel", "space", "space", "space"],
                           axes_units=["second", None, "micrometer", "micrometer", "micrometer"],
                           physical_pixel_size=[dt, 1.0, 1.0, px, px], **kw)
    writer.write_full_volume(data)
    return str(path)


def _ome_tiff(path, data, px=PX, dt=0.5, channels=None):
    """An OME-TIFF of ``data`` (T, C, Z, Y, X) by bioio's OmeTiffWriter, with TimeIncrement."""
    from bioio.writers import OmeTiffWriter
    from bioio_base.types import PhysicalPixelSizes
    ome = OmeTiffWriter.build_ome([data.shape], [data.dtype], dimension_order=["TCZYX"],
                                  channel_names=[channels] if channels else None,
                                  physical_pixel_sizes=[PhysicalPixelSizes(1.0, px, px)])
    ome.images[0].pixels.time_increment = dt
    OmeTiffWriter.save(data, str(path), dim_order="TCZYX", ome_xml=ome)
    return str(path)


def _mp4(path, frames, fps):
    import imageio.v3 as iio
    iio.imwrite(str(path), np.asarray(frames), fps=fps, quality=10)
    return str(path)


def _fit(files, lib_path, out, *args):
    code = cli_fit.main([str(f) for f in files] + ["--library", lib_path, "--out", str(out), *args])
    return code, list(csv.DictReader(open(out / "fits.csv")))


def _named(rows, name):
    return [r for r in rows if r["file"].rstrip("/").endswith(name)]


def test_bioio_files_give_their_pixel_size_frames_and_times(tmp_path):
    _bioio()
    data = np.zeros((3, 1, 1, 48, 64), np.uint8)
    zarr = open_recording(_zarr(tmp_path / "a.ome.zarr", data, px=0.2, dt=1.5))
    assert (zarr.frames, zarr.source) == (3, "bioio:OME-Zarr")
    assert zarr.pixel_size_m == pytest.approx(0.2e-6)
    assert zarr.times_s == pytest.approx([0.0, 1.5, 3.0])
    assert zarr.frame(2).shape == (48, 64)
    # an OME-TIFF of one channel stays with tifffile's reader, as before
    tiff = open_recording(_ome_tiff(tmp_path / "a.ome.tiff", data, px=0.2, dt=1.5))
    assert (tiff.frames, tiff.source, tiff.pixel_size_m) == (3, "OME-TIFF", pytest.approx(0.2e-6))
    assert tiff.times_s == pytest.approx([0.0, 1.5, 3.0])


def test_a_file_of_several_channels_is_refused_without_channel_and_read_with_it(tmp_path):
    _bioio()
    data = np.zeros((2, 2, 1, 48, 64), np.uint8)
    data[:, 1] = 200
    for path, source in ((_zarr(tmp_path / "two.ome.zarr", data, channels=["BF", "GFP"]),
                          "bioio:OME-Zarr"),
                         (_ome_tiff(tmp_path / "two.ome.tiff", data, channels=["BF", "GFP"]),
                          "bioio:OME-TIFF")):
        with pytest.raises(ValueError, match=r"has 2 channels \(0: BF, 1: GFP\): pass --channel"):
            open_recording(path)
        for channel, level in (("GFP", 200), (1, 200), ("0", 0), ("BF", 0)):
            rec = open_recording(path, channel=channel)
            assert (rec.frames, rec.source, int(rec.frame(1).max())) == (2, source, level)
        with pytest.raises(ValueError, match=r"no channel 'DIC': its channels are 0: BF, 1: GFP"):
            open_recording(path, channel="DIC")
        with pytest.raises(ValueError, match="no scene 3: its scenes are 0: "):
            open_recording(path, channel=0, scene=3)


def test_a_scene_is_picked_by_index_or_name(tmp_path):
    _bioio()
    from bioio.writers import OmeTiffWriter
    from bioio_base.types import PhysicalPixelSizes
    left, right = np.zeros((2, 1, 1, 32, 48), np.uint8), np.full((3, 1, 1, 32, 48), 9, np.uint8)
    path = str(tmp_path / "scenes.ome.tiff")
    OmeTiffWriter.save([left, right], path, dim_order=["TCZYX", "TCZYX"],
                       image_name=["left", "right"],
                       physical_pixel_sizes=[PhysicalPixelSizes(1, 0.2, 0.2),
                                             PhysicalPixelSizes(1, 0.4, 0.4)])
    first = open_recording(path)
    assert (first.scene, first.frames, first.pixel_size_m) == ("Image:0", 2, pytest.approx(0.2e-6))
    for scene in (1, "1", "Image:1", "right"):
        rec = open_recording(path, scene=scene)
        assert (rec.scene, rec.frames, rec.source, int(rec.frame(2).max())) == \
            ("Image:1", 3, "bioio:OME-TIFF", 9)
        assert rec.pixel_size_m == pytest.approx(0.4e-6)
    with pytest.raises(ValueError, match=r"no scene 'XY03': its scenes are 0: Image:0, 1: Image:1"):
        open_recording(path, scene="XY03")


def test_an_ambiguous_file_is_refused_saying_how_to_choose(tmp_path):
    """Z planes and time points: refused without --z, which picks the plane; no X and Y
    axes: refused."""
    _bioio()
    from bioio_ome_zarr.writers import OMEZarrWriter
    data = np.zeros((3, 1, 2, 48, 64), np.uint8)
    data[:, :, 1] = 7
    path = _zarr(tmp_path / "zt.ome.zarr", data)
    with pytest.raises(ValueError, match=r"3 time points of 2 Z planes: pass --z INDEX"):
        open_recording(path)
    rec = open_recording(path, z=1)
    assert (rec.frames, int(rec.frame(0).max())) == (3, 7)
    assert rec.times_s == pytest.approx([0.0, 0.5, 1.0])
    lines = np.zeros((3, 4, 40), np.uint8)                 # t, c, z: no image at all
    writer = OMEZarrWriter(str(tmp_path / "lines.ome.zarr"), level_shapes=lines.shape,
                           dtype=lines.dtype, axes_names=["t", "c", "z"],
                           axes_types=["time", "channel", "space"], physical_pixel_size=[1, 1, 1])
    writer.write_full_volume(lines)
    with pytest.raises(ValueError, match=r"its axes TCZ have no X and Y"):
        open_recording(tmp_path / "lines.ome.zarr")


def test_xec_fit_fits_a_channel_of_an_ome_zarr_and_an_ome_tiff(lib_path, view, tmp_path):
    _bioio()
    data = np.zeros((2, 2, 1) + view.shape, np.uint8)
    data[:, 0, 0] = view
    zarr = _zarr(tmp_path / "lapse.ome.zarr", data, channels=["BF", "GFP"])
    tiff = _ome_tiff(tmp_path / "lapse.ome.tiff", data[:, :1])
    out = tmp_path / "out"
    code, rows = _fit([zarr + "/", tiff], lib_path, out, "--channel", "BF")
    assert code == 0, rows
    for name, source in (("lapse.ome.zarr", "bioio:OME-Zarr"), ("lapse.ome.tiff", "OME-TIFF")):
        mine = _named(rows, name)
        assert [int(r["frame"]) for r in mine] == [0, 1]
        assert [float(r["time_s"]) for r in mine] == pytest.approx([0.0, 0.5])
        for r in mine:
            assert r["pixel_size_from"] == source and float(r["pixel_size"]) == pytest.approx(PX)
            assert abs(float(r["R0"]) / R0 - 1) < 0.01, r
    assert len(list(out.glob("lapse.ome*_fit.png"))) == 2          # one overlay per file
    # --pixel-size wins over the metadata, and the CSV says so
    code, rows = _fit([zarr], lib_path, tmp_path / "given", "--channel", "0", "--frames", "1",
                      "--pixel-size", str(2 * PX))
    assert [(r["frame"], r["pixel_size_from"]) for r in rows] == [("1", "given")]
    assert abs(float(rows[0]["R0"]) / (2 * R0) - 1) < 0.01
    # without --channel: one line listing the channels, the file's row an error
    code, rows = _fit([zarr], lib_path, tmp_path / "none")
    assert code == 1 and "2 channels (0: BF, 1: GFP): pass --channel" in rows[0]["message"]


def test_xec_fit_fits_every_third_frame_of_an_mp4(lib_path, view, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    path = _mp4(tmp_path / "lapse.mp4", [view] * 11, fps=4)
    rec = open_recording(path)
    assert (rec.frames, rec.pixel_size_m, rec.frame(3).shape) == (11, None, view.shape + (3,))
    assert rec.times_s[:3] == pytest.approx([0.0, 0.25, 0.5])
    rec.close()
    out = tmp_path / "out"
    code, rows = _fit([path], lib_path, out, "--pixel-size", str(PX), "--frames", "0:10:3")
    assert code == 0, rows
    assert [int(r["frame"]) for r in rows] == [0, 3, 6, 9]
    assert [float(r["time_s"]) for r in rows] == pytest.approx([0.0, 0.75, 1.5, 2.25])
    for r in rows:
        assert r["pixel_size_from"] == "given" and abs(float(r["R0"]) / R0 - 1) < 0.01, r
    assert (out / "lapse_series.png").exists()


def test_a_long_video_is_read_one_frame_at_a_time(tmp_path):
    """3000 frames of 64 x 96 (55 MB as RGB): reading them all holds a few frames at most."""
    pytest.importorskip("imageio_ffmpeg")
    import imageio_ffmpeg
    rows, cols, n = 64, 96, 3000
    writer = imageio_ffmpeg.write_frames(str(tmp_path / "long.avi"), (cols, rows), fps=25,
                                         pix_fmt_in="gray", codec="mjpeg", quality=8)
    writer.send(None)
    ramp = np.tile(np.arange(cols, dtype=np.uint8), (rows, 1))
    for i in range(n):
        writer.send(np.ascontiguousarray(ramp + np.uint8(i % 100)))
    writer.close()
    frame_bytes = rows * cols * 3
    tracemalloc.start()
    try:
        rec = open_recording(tmp_path / "long.avi")
        means = [float(rec.frame(i).mean()) for i in range(rec.frames)]
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert rec.frames == n and rec.times_s[-1] == pytest.approx((n - 1) / 25)
    assert peak < 8 * frame_bytes + 1_000_000, peak      # not n frames: ~55 MB
    assert abs(means[150] - means[50]) < 3 and abs(means[99] - means[0] - 99) < 3
    assert abs(float(rec.frame(7).mean()) - means[7]) < 1e-9       # going back: reopened
    rec.close()


@pytest.mark.parametrize("name, extra", [("x.nd2", "microscope"), ("x.mp4", "video")])
def test_a_missing_extra_is_one_line_naming_it(tmp_path, monkeypatch, capsys, name, extra):
    path = tmp_path / name
    path.write_bytes(b"\0" * 64)
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda mod, *a: None if mod in ("bioio", "imageio_ffmpeg") else real(mod, *a))
    with pytest.raises(ImportError, match=rf"^reading {name} needs the {extra} extra: "
                                          rf"pip install 'xec_nlp\[{extra}\]'$"):
        open_recording(path)
    with pytest.raises(SystemExit) as exit_:
        cli_fit.main([str(path), "--pixel-size", "0.2", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2 and len(err) == 1
    assert f"needs the {extra} extra: pip install 'xec_nlp[{extra}]'" in err[0]


def test_frames_are_a_slice_and_a_bad_one_is_refused(tmp_path, capsys):
    assert range(20)[frame_slice("0:10:3")] == range(0, 10, 3)
    assert range(20)[frame_slice("::5")] == range(0, 20, 5)
    assert range(20)[frame_slice("7")] == range(7, 8) and range(20)[frame_slice("-1")] == range(19, 20)
    for bad in ("a:b", "1:2:3:4", "0:10:0"):
        with pytest.raises(ValueError, match="frames"):
            frame_slice(bad)
    image = tmp_path / "x.png"
    image.write_bytes(b"")
    with pytest.raises(SystemExit):
        cli_fit.main([str(image), "--pixel-size", "0.2", "--frames", "1:x",
                      "--out", str(tmp_path / "out")])
    assert "--frames '1:x': give start:stop:step" in capsys.readouterr().err


def test_bioio_and_ffmpeg_are_imported_only_for_their_files(tmp_path):
    """A TIFF stack and a PNG are read as before, without importing bioio or imageio-ffmpeg."""
    import subprocess
    import sys
    code = ("import sys, numpy as np, tifffile, skimage.io\n"
            "from xec_nlp.cli import fit\n"
            "from xec_nlp.measure.read.files import open_recording\n"
            f"tifffile.imwrite({str(tmp_path / 'a.tif')!r}, np.zeros((2, 8, 8), np.uint8))\n"
            f"skimage.io.imsave({str(tmp_path / 'a.png')!r}, np.zeros((8, 8), np.uint8), check_contrast=False)\n"
            f"assert open_recording({str(tmp_path / 'a.tif')!r}).frames == 2\n"
            f"assert open_recording({str(tmp_path / 'a.png')!r}).frames == 1\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('bioio', 'imageio_ffmpeg', 'av')))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
