"""``xec-fit``: fit the XEC model to side views of adhered spheres.  Room: *CLI*.

Reads CSV edge files or images (fields of view with any number of spheres, TIFF
stacks), fits each sphere (:mod:`xec_nlp.measure`), appends its row to ``fits.csv``
as it finishes, draws an overlay per file, a time series per stack and a contact
sheet of every sphere fitted, and, with ``--population``, the material's gamma and W.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import os
import sys

from ..records import FolderLock, check_folder, one_line
from ..workers import process_pool
from .common import EXIT_CODES, Parser, command, interruptible
from .fit_figures import contact_sheets, draw, overlay_names, sheet_tiles

PROG = "xec-fit"
#: how long --dask waits for a scheduler [s]
DASK_TIMEOUT_S = 10

#: metres per --unit; "px": a photograph without a scale (lengths in pixels, no SI values)
UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9, "px": None}


def _fit_parser():
    p = Parser(
        prog=PROG, epilog=EXIT_CODES + "; 1 also when some file could not be fitted",
        description="Fit the XEC model (k, w, R0) to side views of adhered spheres: CSV files of "
                    "edge points (columns x, z) or images (PNG, TIFF, BMP, JPEG; every sphere "
                    "on the glass of a field of view; a multi-page TIFF is a stack of frames, "
                    "each warm-started from the last), microscope files (ND2, CZI, LIF, "
                    "OME-Zarr, ...; the [microscope] extra) and videos (AVI, MP4, MOV; the "
                    "[video] extra), both stacks too. Writes fits.csv (one row per sphere and "
                    "frame, as each finishes), an overlay PNG per file, a time series per stack "
                    "and contact_sheet.png; with --population and --K, the material's surface "
                    "tension gamma and work of adhesion W.")
    p.add_argument("files", nargs="+", help="CSV edge files, images, microscope files or videos")
    p.add_argument("--unit", default="um", choices=tuple(UNITS),
                   help="length unit of CSV coordinates and of --pixel-size (default um; px: a "
                        "photograph without a scale, lengths in pixels, --pixel-size 1)")
    p.add_argument("--pixel-size", type=float,
                   help="pixel size of the images, in --unit (1 nm .. 1 mm); default: read from "
                        "a TIFF's ImageJ or OME metadata or a microscope file's (needed for "
                        "other images and videos)")
    p.add_argument("--contact-mask-px", type=float, default=None, metavar="PX",
                   help="images: leave out the edge within PX pixels of each contact, at most 5 %% "
                        "of R0 (default 2, 8 on a glass lighter than the sphere; 0 keeps all)")
    p.add_argument("--z-down", choices=("auto", "yes", "no"), default="auto",
                   help="CSV z points down (image rows)? default: detected")
    p.add_argument("--library", help="profile library .npz (default: the cached default library, "
                                     "k 0.05-500, w 0.1-1.98)")
    p.add_argument("--gamma", type=float, help="surface tension [N/m]: K [Pa] and W [N/m] per file")
    p.add_argument("--population", action="store_true",
                   help="fit gamma and W of the material from all files (needs --K)")
    p.add_argument("--K", type=float, help="rigidity K of the material [Pa] (with --population)")
    p.add_argument("--workers", type=int, default=1, help="processes for many files (default 1)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="fit on a Dask distributed scheduler at ADDRESS ('local': a local cluster "
                        "of --workers processes); needs the [dask] extra")
    g = p.add_argument_group("gravity (millimetre drops and beads; microspheres have Bo < 0.002)")
    g.add_argument("--bond", default="0", metavar="BO",
                   help="the Bond number drho g R0^2 / gamma: 'fit' fits it with its sigma (the "
                        "Young angle and Bo in fits.csv), a number holds it (default 0: no "
                        "gravity)")
    g.add_argument("--density-difference", type=float, metavar="KG_PER_M3",
                   help="with --bond fit and a length --unit: gamma = drho g R0^2 / Bo [N/m] "
                        "with its sigma (sessile-drop tensiometry)")
    p.add_argument("--resume", action="store_true", help="skip files already in fits.csv")
    p.add_argument("--out", default="fit_out", help="output folder")
    _recording_options(p)
    return p


def _recording_options(p):
    """The options of microscope files, stacks and videos: which scene, channel, plane, frames."""
    g = p.add_argument_group("microscope files, stacks and videos")
    g.add_argument("--scene", metavar="SCENE",
                   help="scene (position) of a microscope file to fit, by name or index from 0 "
                        "(default: the first)")
    g.add_argument("--channel", metavar="CHANNEL",
                   help="channel of a microscope file to fit, by name or index from 0 (needed "
                        "when it has several)")
    g.add_argument("--z", type=int, metavar="INDEX",
                   help="Z plane of a microscope file with both Z planes and time points")
    g.add_argument("--frames", metavar="START:STOP:STEP",
                   help="frames of each stack or video to fit, numbered from 0 (0:100:5 every "
                        "5th of the first 100; ::10 every 10th; default all)")


def _check_recordings(parser, args, images):
    """Exit 2 for a missing extra or a malformed --frames; the frames as a slice."""
    from ..measure.batch import frame_slice
    from ..measure.read.files import is_microscope, is_tiff, is_video
    for extra, module, kind, test in (("microscope", "bioio", "microscope files", is_microscope),
                                      ("video", "imageio_ffmpeg", "videos", is_video)):
        first = next((f for f in images if test(f)), None)
        if first is not None and importlib.util.find_spec(module) is None:
            parser.error(f"reading {kind} ({first}) needs the {extra} extra: "
                         f"pip install 'xec_nlp[{extra}]'")
    untagged = [f for f in images if not (is_tiff(f) or is_microscope(f))]
    if args.unit == "px" and args.pixel_size is None:
        args.pixel_size = 1.0                # lengths in pixels: one pixel a pixel
    if args.unit == "px" and args.pixel_size != 1.0:
        parser.error(f"--pixel-size = {args.pixel_size:g} with --unit px: a pixel is 1 px "
                     "(give --pixel-size 1, or a length unit)")
    if args.unit == "px" and (args.gamma is not None or args.population
                              or args.density_difference is not None):
        parser.error("--unit px has no length scale: --gamma, --population and "
                     "--density-difference need a pixel size in m, mm, um or nm")
    if args.pixel_size is None and untagged:
        parser.error(f"--pixel-size (in --unit) is needed for {untagged[0]} (only TIFF and "
                     "microscope files can state their pixel size)")
    if args.z is not None and args.z < 0:
        parser.error(f"--z = {args.z} must be >= 0")
    try:
        return frame_slice(args.frames) if args.frames is not None else None
    except ValueError as err:
        parser.error(f"--{err}")


def _library(parser, path):
    """The profile library to start from: ``path`` (checked) or the cached default."""
    from ..measure.fit import library as lib_mod
    if not path:
        return lib_mod.default_library()
    if not os.path.exists(path):
        parser.error(f"--library {path} does not exist")
    try:
        return lib_mod.ProfileLibrary.load(path)
    except Exception as err:             # not an .npz, or not one of ours: one line
        parser.error(f"--library {path} is not a profile library (an .npz written by "
                     f"ProfileLibrary.save): {one_line(err)[:160]}")


def _bond(parser, text):
    """``--bond``: ``"fit"`` or a Bond number (checked by the fit's own rule), else exit 2."""
    from ..measure.fit.gravity import bond_option
    value = "fit" if text.strip().lower() == "fit" else None
    if value is None:
        try:
            value = float(text)
        except ValueError:
            parser.error(f"--bond {text!r}: give 'fit' or a number (the Bond number)")
    try:
        bond_option(value)
    except ValueError as err:
        parser.error(f"--{one_line(err)}")
    return value


def _dask_client(parser, address, workers):
    """A Dask client, or exit 2 naming --dask when the address is malformed or unreachable."""
    from distributed import Client
    if address == "local":
        return Client(n_workers=workers, threads_per_worker=1, dashboard_address=None)
    try:
        return Client(address, timeout=DASK_TIMEOUT_S)
    except (OSError, ValueError, TypeError, TimeoutError) as err:
        parser.error(f"--dask {address}: cannot connect to a scheduler there within "
                     f"{DASK_TIMEOUT_S} s ({one_line(err)[:120]}); give host:port of a running "
                     "dask scheduler, or 'local'")


@command(PROG)
def main(argv=None) -> int:
    """``xec-fit``: see ``xec-fit --help``."""
    from ..measure.batch import fit_files, is_image, unique_paths
    from ..measure.population import fit_population
    parser = _fit_parser()
    args = parser.parse_args(argv)
    from ..measure.read import segment
    if importlib.util.find_spec("scipy") is None:       # edge ingestion (a KD-tree)
        parser.error("fitting needs the image extra: pip install 'xec_nlp[image]'")
    if any(is_image(f) for f in args.files) and not segment.available():
        parser.error("fitting images needs the image extra: pip install 'xec_nlp[image]'")
    from ..measure.read.files import is_microscope
    for path in args.files:
        if not (os.path.isfile(path) or (os.path.isdir(path) and is_microscope(path))):
            parser.error(f"file {path} does not exist" if not os.path.exists(path)
                         else f"{path} is not a file")
    files = unique_paths(args.files)
    images = [f for f in files if is_image(f)]
    frames = _check_recordings(parser, args, images)
    if args.pixel_size is not None and not (math.isfinite(args.pixel_size) and args.pixel_size > 0):
        parser.error(f"--pixel-size = {args.pixel_size} must be > 0 (in --unit)")
    if images and args.pixel_size is not None and UNITS[args.unit] is not None:
        from ..measure.fit.view import check_pixel_size
        try:                 # the fit's own check, said in CLI terms before any file is read
            check_pixel_size(args.pixel_size, UNITS[args.unit])
        except ValueError:
            parser.error(f"--pixel-size = {args.pixel_size:g} {args.unit} is "
                         f"{args.pixel_size * UNITS[args.unit]:.3g} m per pixel, outside "
                         f"1 nm .. 1 mm: is --unit right (default um)?")
    if args.contact_mask_px is not None and not (math.isfinite(args.contact_mask_px)
                                                 and args.contact_mask_px >= 0):
        parser.error(f"--contact-mask-px = {args.contact_mask_px} must be >= 0 [px]")
    if args.gamma is not None and not (math.isfinite(args.gamma) and args.gamma > 0):
        parser.error(f"--gamma = {args.gamma} must be > 0 [N/m]")
    if args.population and not (args.K and math.isfinite(args.K) and args.K > 0):
        parser.error("--population needs --K > 0 [Pa]")
    if args.workers < 1:
        parser.error("--workers must be >= 1")
    if args.dask and importlib.util.find_spec("distributed") is None:
        parser.error("--dask needs the dask extra: pip install 'xec_nlp[dask]'")
    bond = _bond(parser, args.bond)
    if args.density_difference is not None and bond != "fit":
        parser.error("--density-difference gives gamma from a fitted Bond number: add --bond fit")
    if args.density_difference is not None and not (math.isfinite(args.density_difference)
                                                    and args.density_difference > 0):
        parser.error(f"--density-difference = {args.density_difference} must be > 0 [kg/m^3]")
    out = check_folder(args.out)
    library = _library(parser, args.library)
    csv_path = os.path.join(out, "fits.csv")
    options = {"pixel_size": args.pixel_size, "length_unit": UNITS[args.unit], "gamma": args.gamma,
               "z_down": {"auto": None, "yes": True, "no": False}[args.z_down],
               "bond": bond,
               "density_difference": args.density_difference}
    if args.contact_mask_px is not None:
        options["contact_mask_px"] = args.contact_mask_px
    selection = {"scene": args.scene, "channel": args.channel, "z": args.z}
    options.update(selection, frames=frames)
    overlays = overlay_names(files)

    tiles = {}

    def report(res):
        for row in res.rows:
            if str(row.get("message", "")).startswith(("error", "refused")):
                print(f"| {res.path} | {row.get('frame', '')} | {row.get('sphere', '')} | - | - | - | - | "
                      f"{row['message']} |")
        for fit in res.fits:
            print(_table_line(res.path, fit))
        draw(res, out, overlays, tiles, selection)

    with FolderLock(out, PROG), interruptible(PROG) as stop:
        print(f"| file | frame | sphere | k | w | R0 [{args.unit}] | misfit | note |")
        print("|---|---|---|---|---|---|---|---|")
        run = functools.partial(fit_files, files, library, csv_path, resume=args.resume,
                                on_result=report, stop=stop, **options)
        if args.dask:
            with _dask_client(parser, args.dask, args.workers) as client:
                results = run(executor=client.get_executor())
        elif args.workers > 1:
            with process_pool(args.workers) as pool:
                results = run(executor=pool)
        else:
            results = run()
        contact_sheets(sheet_tiles(csv_path, out, tiles), out)
    fits = [f for r in results for f in r.fits]
    status = 1 if any(str(row.get("message", "")).startswith("error")
                      for r in results for row in r.rows) else 0
    if args.population:
        if not fits:
            print("xec-fit: no fit succeeded: no population fit", file=sys.stderr)
            return 1
        pop = fit_population(fits, args.K, length_unit=UNITS[args.unit])
        print(f"\npopulation of {len(fits)} spheres: gamma = {1e3 * pop.gamma:.2f} ± "
              f"{1e3 * pop.gamma_std:.2f} mN/m, W = {1e3 * pop.W:.2f} ± {1e3 * pop.W_std:.2f} mN/m "
              f"(Birge ratio {pop.birge_ratio:.2f})")
        from .. import plotting
        import matplotlib
        matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
        ax = plotting.plot_population(pop)
        ax.figure.tight_layout()
        ax.figure.savefig(os.path.join(out, "population.png"), dpi=120)
    print(f"wrote {csv_path}", file=sys.stderr)
    return status


def _table_line(path, fit):
    k = fit.k_text()
    note = "; ".join([fit.message] + fit.warnings)
    if fit.bond or fit.bond_std:
        note = (f"Bo = {fit.bond:.4g} ± {fit.bond_std:.2g}, Young angle {fit.young_angle:.2f} ± "
                f"{fit.young_angle_std:.2g} deg; " + note)
    line = (f"| {path} | {fit.frame} | {fit.sphere} | {k} | {fit.w:.4f} ± {fit.w_std:.2g} | "
            f"{fit.R0:.4g} ± {fit.R0_std:.2g} | {fit.misfit:.2f} | {note} |")
    if fit.physical:
        line += (f"\n|   |   |   | K = {fit.physical['K_Pa']:.4g} Pa | "
                 f"W = {fit.physical['W_N_per_m']:.4g} N/m | | | |")
    return line


if __name__ == "__main__":
    raise SystemExit(main())
