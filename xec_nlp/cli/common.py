"""What every command shares: one-line errors, exit codes, SI options.

Room: *CLI*.  Nothing here solves anything.  Exit status of every command:
0 success, 1 a run that failed (a solve or a fit did not converge, a file
could not be read), 2 bad usage (an option out of its range, a missing file, an
output folder that cannot be used), 130 stopped by Ctrl-C.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import math
import os
import signal
import sys
import threading
import time

from ..model import params
from ..records import Interrupted, OutputError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

EXIT_CODES = ("exit status: 0 success; 1 a run failed (a solve or fit did not converge); "
              "2 bad usage (the message names the option and its valid range); 130 stopped by "
              "Ctrl-C (what was written is whole)")


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        kwargs.setdefault("epilog", EXIT_CODES)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


def usage_error(prog, err) -> int:
    """Print a ValueError from option checking as one line; the usage exit status."""
    print(f"{prog}: {err}", file=sys.stderr)
    return EXIT_USAGE


def finite(name, value, *, low=None, high=None, low_open=True, high_open=True, unit=""):
    """``value`` as a float inside the given range, else a ValueError naming ``name``."""
    value = float(value)
    inside = math.isfinite(value)
    if inside and low is not None:
        inside = value > low if low_open else value >= low
    if inside and high is not None:
        inside = value < high if high_open else value <= high
    if not inside:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        brackets = ("(" if low_open or low is None else "[") + f"{lo}, {hi}" + (
            ")" if high_open or high is None else "]")
        raise ValueError(f"{name} = {value:g}{unit} is outside its valid range {brackets}{unit}")
    return value


def add_solver_options(group):
    """``--n --method --elastic``: the mesh, the transcription and the elastic law
    (:data:`xec_nlp.model.terms.ELASTIC_LAWS`), for ``xec-solve`` and ``xec-sweep``."""
    group.add_argument("--n", type=int, default=200, help="XEC profile segments (>= 8)")
    group.add_argument("--method", choices=("auto", "profile", "meniscus"), default="auto",
                       help="XEC transcription: auto (the default: the full profile below k = 30, "
                            "the meniscus with n/4 segments above, where the foot is small), "
                            "profile (the whole free surface meshed) or meniscus (only the foot; "
                            "n counts its segments)")
    group.add_argument("--elastic", choices=("hertz", "sneddon"), default="hertz",
                       help="elastic law: hertz (the paper's k a^5/15) or sneddon (Sneddon's exact "
                            "sphere at zero load, for large contact radii; a stays below R0)")


def add_physical_options(parser, many: bool):
    """``--R0 --gamma --W --K --E --nu --B`` (SI).  ``many``: lists of W, K, E, B."""
    nargs = "+" if many else None
    g = parser.add_argument_group(
        "physical units (SI; instead of the dimensionless k, w, b; need --R0 and --gamma)")
    g.add_argument("--R0", type=float, metavar="M", help="undeformed sphere radius [m]")
    g.add_argument("--gamma", type=float, metavar="N_PER_M", help="surface tension [N/m]")
    g.add_argument("--W", type=float, nargs=nargs, metavar="N_PER_M",
                   help="work of adhesion [N/m], 0 < W < 2 gamma (sets w = W / gamma)")
    g.add_argument("--K", type=float, nargs=nargs, metavar="PA",
                   help="rigidity K = 4E / (3 (1 - nu^2)) [Pa] (sets k = K R0 / gamma)")
    g.add_argument("--E", type=float, nargs=nargs, metavar="PA",
                   help="Young's modulus [Pa], with --nu (sets K)")
    g.add_argument("--B", type=float, nargs=nargs, metavar="PA",
                   help="bulk modulus of the gel network [Pa] (sets b = B R0 / gamma)")
    return g


def physical_scale(args):
    """``(R0, gamma)`` from the SI options, or ``None`` when none is given."""
    si = [args.W, args.K, args.E, args.B] + [getattr(args, name, None) for name in
                                              ("K_range", "E_range", "gamma_gel", "W_gel",
                                               "gamma_gf", "density_difference")]
    if args.R0 is None and args.gamma is None:
        if any(v is not None for v in si):
            raise ValueError("SI options (--W --K --E --B --density-difference ...) need --R0 [m] "
                             "and --gamma [N/m]")
        return None
    if args.R0 is None or args.gamma is None:
        raise ValueError("physical units need both --R0 [m] and --gamma [N/m]")
    R0 = finite("--R0", args.R0, low=0, unit=" m")
    gamma = finite("--gamma", args.gamma, low=0, unit=" N/m")
    return R0, gamma


def rigidity_from_young(E, nu, name="--E"):
    """``K`` [Pa] from the option ``name`` (Young's modulus [Pa]) and ``--nu``
    (:func:`xec_nlp.model.params.rigidity_from_young`)."""
    if nu is None:
        raise ValueError(f"{name} needs --nu (K = 4E / (3 (1 - nu^2)))")
    return params.rigidity_from_young(finite(name, E, low=0, unit=" Pa"), nu)


EXIT_INTERRUPTED = 130      # the shell's code for a run stopped by SIGINT (128 + 2)


@contextlib.contextmanager
def interruptible(prog):
    """SIGINT handled between results: the first Ctrl-C lets the solve or fit in progress
    finish, after which :func:`stop_requested` is true (the writers then raise
    :class:`Interrupted`: everything written so far stays, whole); a second Ctrl-C stops
    at once (KeyboardInterrupt).  Yields the ``stop_requested`` callable.

    A Python SIGINT handler is needed because IPOPT runs in C: the default handler's
    KeyboardInterrupt surfaced inside CasADi's call as a SystemError, or was lost and
    the run went on to its end."""
    pressed = []

    def handler(signum, frame):
        pressed.append(time.time())
        if len(pressed) > 1:
            raise KeyboardInterrupt
        print(f"{prog}: interrupted: stopping after the one in progress (Ctrl-C again to "
              "stop at once)", file=sys.stderr, flush=True)

    main_thread = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, handler) if main_thread else None
    try:
        yield lambda: bool(pressed)
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, old)


def command(prog):
    """Decorator of a command's ``main``: what no command may show a user as a traceback.

    An output that cannot be used (:class:`~xec_nlp.records.OutputError`) is bad usage
    (exit 2, one line); Ctrl-C is exit 130 with one line saying what was kept; a closed
    pipe (``xec-solve ... | head -1``) ends the command quietly."""
    def wrap(main):
        @functools.wraps(main)
        def run(argv=None):
            try:
                return main(argv)
            except OutputError as err:
                return usage_error(prog, err)
            except (Interrupted, KeyboardInterrupt):
                print(f"{prog}: stopped by Ctrl-C; what was written is whole (--resume "
                      "continues where it stopped)", file=sys.stderr)
                return EXIT_INTERRUPTED
            except BrokenPipeError:
                # the reader went away: no traceback, and none when Python flushes stdout
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
                return EXIT_FAILED
        return run
    return wrap


@contextlib.contextmanager
def output_errors(out):
    """An OSError while the outputs are written (a full disk, a file made read-only, a
    folder removed) as an OutputError naming the file: one line, exit 2."""
    try:
        yield
    except BrokenPipeError:
        raise                             # stderr's reader went away: the command's own case
    except OSError as err:
        where = f" {err.filename}" if err.filename else f" in {out}"
        raise OutputError(f"cannot write{where}: {err.strerror or err}; what was written is "
                          "whole (--resume continues once the cause is fixed)") from None
