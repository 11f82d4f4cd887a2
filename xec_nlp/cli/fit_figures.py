"""The figures of ``xec-fit``: an overlay per file, a stack's time series, the contact sheet.

Room: *CLI*.  Drawn from the fits of a run (:func:`draw`), and the contact sheet from
every fit in ``fits.csv``, the tiles of earlier runs kept in ``out/tiles``
(:func:`sheet_tiles`), so that a run resumed shows them all.
"""

from __future__ import annotations

import hashlib
import os

import numpy as np


def overlay_names(files) -> dict:
    """``{file: overlay PNG name}``, one name per file: ``<stem>_fit.png``, and for files
    of one stem in different folders (two ``e.csv``) the stem and a hash of the path."""
    from ..measure.batch import canonical
    stems = {}
    for f in files:        # (a folder's name: an OME-Zarr given as x.zarr/)
        stems.setdefault(os.path.splitext(os.path.basename(f.rstrip("/\\")))[0], set()).add(canonical(f))
    names = {}
    for f in files:
        stem = os.path.splitext(os.path.basename(f.rstrip("/\\")))[0]
        tag = "" if len(stems[stem]) == 1 else "-" + hashlib.sha1(canonical(f).encode()).hexdigest()[:8]
        names[f] = f"{stem}{tag}_fit.png"
    return names


def _pyplot():
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt
    return plt


#: spheres per contact-sheet page
SHEET_TILES = 48


def draw(res, out, overlays, tiles, selection=None):
    """The overlay of a file (its last frame's field), a stack's time series and the
    contact-sheet tiles of its spheres (``selection``: the scene, channel and z fitted)."""
    plt = _pyplot()
    from .. import plotting
    if not res.fits and not res.fields:
        return
    name = os.path.join(out, overlays[res.path])
    if res.fields:
        from ..measure.read.files import open_recording
        rec = open_recording(res.path, **(selection or {}))
        frame, ff = res.fields[-1]
        image = rec.frame(frame if frame != "" else 0)
        ax = plotting.plot_field(ff, image=image)
        where = f"scene {rec.scene}, channel {rec.channel}" if rec.scene is not None else ""
        if frame != "" or where:        # a stack's frame; a microscope file's scene and channel
            ax.set_title("; ".join(t for t in (f"frame {frame} of {rec.frames}" if frame != "" else "",
                                               where, ax.get_title()) if t), fontsize=7)
        _save(ax.figure, name)
        for fit in res.fits:
            f = fit.frame if fit.frame != "" else 0
            tile = plotting.sphere_tile(fit, rec.frame(f), os.path.basename(res.path))
            tiles[_tile_key(res.path, fit.frame, fit.sphere)] = tile
            _keep_tile(out, _tile_key(res.path, fit.frame, fit.sphere), tile)
        if rec.frames > 1 and res.fits:
            _save(plotting.plot_time_series(res.fits), name.replace("_fit.png", "_series.png"))
        rec.close()
        return
    fit = res.fits[0]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    e = fit.edge
    ax.plot(e.points[:, 0], e.points[:, 1], ".", ms=1.5, color="0.3", label="edge points (levelled)")
    curve = fit.model_curve()
    ax.plot(curve[:, 0], curve[:, 1], "-", color="tab:red", lw=1.2,
            label=f"XEC k={fit.k:.3g}±{fit.k_std:.2g}, w={fit.w:.4g}±{fit.w_std:.2g}")
    ax.set_xlim(e.points[:, 0].min(), e.points[:, 0].max())
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    _save(fig, name)


def _save(fig, path):
    plt = _pyplot()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: where the contact-sheet tiles of a run are kept (one small .npz per sphere), so that a
#: run with --resume draws the spheres of the runs before it too
TILES = "tiles"


def _tile_key(path, frame, sphere) -> str:
    """A tile's file name: a hash of the file (however its path is spelled), frame and sphere."""
    from ..measure.batch import canonical
    text = f"{canonical(path)}|{frame}|{sphere}"
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _keep_tile(out, key, tile):
    """Write ``tile`` to ``out/tiles/<key>.npz`` (aside, then renamed: a torn write leaves none)."""
    folder = os.path.join(out, TILES)
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".{key}.tmp.npz")
    np.savez_compressed(tmp, image=np.clip(tile["image"] * 255, 0, 255).astype(np.uint8),
                        curve=tile["curve"].astype(np.float32),
                        outline=np.asarray(tile["outline"], dtype=np.float32).reshape(-1, 2),
                        label=np.array(tile["label"]),
                        flagged=np.array(tile["flagged"]))
    os.replace(tmp, os.path.join(folder, f"{key}.npz"))


def sheet_tiles(csv_path, out, this_run) -> list:
    """The tiles of every sphere fitted in ``fits.csv``, in its order: this run's, and those
    an earlier run kept in ``out/tiles`` (a run resumed); rows without a tile are left out."""
    from ..records import read_table
    if not os.path.exists(csv_path):
        return list(this_run.values())
    tiles, seen = [], set()
    for row in read_table(csv_path):
        if not row.get("k") or row.get("k") == "nan":
            continue
        key = _tile_key(row["file"], row.get("frame", ""), int(float(row.get("sphere") or 1)))
        if key in seen:
            continue
        seen.add(key)
        tile = this_run.get(key)
        if tile is None:
            try:
                with np.load(os.path.join(out, TILES, f"{key}.npz")) as kept:
                    tile = {"image": kept["image"].astype(np.float32) / 255, "curve": kept["curve"],
                            "outline": kept["outline"] if "outline" in kept else np.zeros((0, 2)),
                            "label": str(kept["label"]), "flagged": bool(kept["flagged"])}
            except (OSError, ValueError, KeyError):
                continue
        tiles.append(tile)
    return tiles


def contact_sheets(tiles, out):
    """``contact_sheet.png`` (and ``contact_sheet-2.png``, ...) of every sphere fitted."""
    if not tiles:
        return
    from .. import plotting
    pages = [tiles[i:i + SHEET_TILES] for i in range(0, len(tiles), SHEET_TILES)]
    for number, page in enumerate(pages, start=1):
        title = (f"{len(tiles)} spheres fitted (every fit in fits.csv); flagged ones framed"
                 + (f" (page {number} of {len(pages)})" if len(pages) > 1 else ""))
        fig = plotting.plot_contact_sheet(page, title=title)
        suffix = "" if number == 1 else f"-{number}"
        _save(fig, os.path.join(out, f"contact_sheet{suffix}.png"))
