"""The options of ``xec-sweep``: what each parameter is called, its defaults, the parser.

Room: *CLI*.  :func:`_values` and :func:`_physical_values` read a parameter's values off
the parsed options; :mod:`xec_nlp.cli.sweep` checks them into a plan and runs it.
"""

from __future__ import annotations

import numpy as np

from ..analyse.continuation import VARIABLES
from ..model.params import DEFAULT_B_OVER_K, STANDARD_GRAVITY
from .common import Parser, add_physical_options, add_solver_options, finite, rigidity_from_young

PROG = "xec-sweep"
DESCRIPTION = (
    "Continuation sweeps of the XEC and TEA models in k, w, s or b (or the gel's own surface "
    "values s_gel, w_gel, s_gf, by the meniscus method), warm-started point to point. "
    "Dimensionless by default (lengths in R0, energies in gamma R0^2, k = K R0/gamma, "
    "w = W/gamma, b = B R0/gamma, s = 1), or SI with --R0 and --gamma. Without options: the "
    "paper's sweep, 40 values of k log-spaced over 0.1-200 at w = 1.95, s = 1, b = 3k, both "
    "models. Writes to --out: sweep.csv (one row per point, appended as each is solved; SI "
    "columns with their units in the names when --R0 and --gamma are given), profiles.f8 with "
    "profiles_index.csv (every profile; read them with xec_nlp.load_profiles), and PNG figures "
    "against the varied parameter.")

#: the parameters this command sweeps; the last three split the gel's surface from
#: the fluid's (they need the meniscus method, used when any is given)
SWEPT = ("k", "w", "s", "b", "s_gel", "w_gel", "s_gf", "bond")
SPLIT = ("s_gel", "w_gel", "s_gf")
#: (min, max, count) of a parameter's range when it is varied without values
RANGE_DEFAULTS = {"k": (0.1, 200.0, 40), "w": (1.0, 1.95, 20), "s": (1.0, 2.0, 11),
                  "b": (0.1, 1000.0, 21), "s_gel": (0.8, 1.2, 9), "w_gel": (1.0, 1.95, 9),
                  "s_gf": (0.0, 0.3, 7), "bond": (0.0, 1.0, 11)}
LABELS = {"k": "rigidity k = K R0/gamma", "w": "adhesion w = W/gamma",
          "s": "surface tension s (gamma = 1)", "b": "bulk modulus b = B R0/gamma",
          "s_gel": "gel surface tension / gamma (default s)",
          "w_gel": "gel work of adhesion / gamma (default w)",
          "s_gf": "gel-fluid interfacial tension / gamma (default 0)",
          "bond": "Bond number Bo = drho g R0^2 / gamma (gravity; negative: hanging under the "
                  "glass)"}
FIXED_DEFAULTS = {"w": 1.95, "s": 1.0, "bond": 0.0}


#: the columns ``sweep.csv`` adds to a solution's own (``ROW_FIELDS``, whose ``n`` and
#: ``elastic`` say what solved the point): ``method``, the transcription that solved it
#: (``profile`` or ``meniscus``; ``--method auto`` picks one by k), and the options the
#: run was given, ``option_n`` (``--n``; the auto method solves k >= 30 on the meniscus
#: with n // 4 segments, which the row's ``n`` records) and ``option_method``
#: (``--method``).  ``--resume`` compares these with its own options.
RUN_FIELDS = ("method", "option_n", "option_method")
#: the text columns among them
RUN_TEXT_FIELDS = ("method", "option_method")


def _flags(name):
    """Option strings of a parameter: ``--k --kmin --kmax --nk``; ``--s-gel --s-gel-min
    --s-gel-max --n-s-gel`` for the split ones."""
    if name in SPLIT:
        dash = name.replace("_", "-")
        return f"--{dash}", f"--{dash}-min", f"--{dash}-max", f"--n-{dash}"
    return f"--{name}", f"--{name}min", f"--{name}max", f"--n{name}"


def parser():
    p = Parser(prog=PROG, description=DESCRIPTION)
    p.add_argument("--vary", action="append", choices=SWEPT,
                   help="parameter walked by continuation (default k); give it twice for a 2-D "
                        "grid (--vary k --vary w): rows along the first, one per value of the "
                        "second")
    for name, (lo, hi, count) in RANGE_DEFAULTS.items():
        scale = "log" if VARIABLES[name] else "linear"
        g = p.add_argument_group(f"{name}: {LABELS[name]}")
        fixed = FIXED_DEFAULTS.get(name)
        values, fmin, fmax, fcount = _flags(name)
        g.add_argument(values, dest=name, type=float, nargs="+", metavar=name.upper(),
                       help="values (a list); " + (f"default {fixed:g} when not varied"
                                                    if fixed is not None else
                                                    "b = b/k * k when not given" if name == "b"
                                                    else "needs the meniscus method (used)"
                                                    if name in SPLIT
                                                    else "needed when k is not varied"))
        g.add_argument(fmin, dest=f"{name}min", type=float,
                       help=f"range start when varied (default {lo:g})")
        g.add_argument(fmax, dest=f"{name}max", type=float,
                       help=f"range end when varied (default {hi:g})")
        g.add_argument(fcount, dest=f"n{name}", type=int,
                       help=f"range count, {scale}-spaced (default {count})")
    g = p.add_argument_group("bulk modulus as a multiple of k (when b is not given)")
    g.add_argument("--b-over-k", type=float, help=f"b / k (default {DEFAULT_B_OVER_K:g}, the paper's)")
    g.add_argument("--nu", type=float, help="Poisson ratio: b/k = (1 - nu^2) / (4 (1 - 2 nu)), "
                                             "-1 < nu < 0.5 (also converts --E)")
    phys = add_physical_options(p, many=True)
    phys.add_argument("--K-range", type=float, nargs=2, metavar=("KMIN", "KMAX"),
                      help="rigidity range [Pa], --nk values log-spaced (sets k)")
    phys.add_argument("--gamma-gel", type=float, nargs="+", metavar="N_PER_M",
                      help="gel surface tension [N/m] (sets s_gel)")
    phys.add_argument("--W-gel", type=float, nargs="+", metavar="N_PER_M",
                      help="gel work of adhesion [N/m] (sets w_gel)")
    phys.add_argument("--gamma-gf", type=float, nargs="+", metavar="N_PER_M",
                      help="gel-fluid interfacial tension [N/m] (sets s_gf)")
    phys.add_argument("--E-range", type=float, nargs=2, metavar=("EMIN", "EMAX"),
                      help="Young's modulus range [Pa] with --nu, --nk values (sets k)")
    phys.add_argument("--density-difference", type=float, nargs="+", metavar="KG_PER_M3",
                      help="density of the sphere less that of its surroundings [kg/m^3] "
                           "(sets bond = drho g R0^2 / gamma; negative: lighter, it hangs)")
    g = p.add_argument_group("run")
    add_solver_options(g)
    g.add_argument("--model", choices=("both", "xec", "tea"), default="both",
                   help="xec: gel cap with a fluid foot; tea: the cap alone (no foot); both")
    g.add_argument("--out", default="sweep_out", help="output folder")
    g.add_argument("--resume", action="store_true", help="keep --out and skip points already "
                                                         "in its sweep.csv")
    g.add_argument("--no-figures", action="store_true", help="write no PNG")
    g.add_argument("--quiet", action="store_true", help="no line per point on stderr")
    return p


def _spaced(name, lo, hi, count):
    lo = finite(f"--{name}min", lo, low=0 if VARIABLES[name] else None)
    hi = finite(f"--{name}max", hi, low=lo)
    if count < 1:
        raise ValueError(f"--n{name} = {count} must be >= 1")
    return list(np.geomspace(lo, hi, count) if VARIABLES[name] else np.linspace(lo, hi, count))


def _values(args, name, varied, physical):
    """The values of one parameter from its list, its range or its SI options."""
    listed = getattr(args, name)
    lo, hi, count = (getattr(args, f"{name}min"), getattr(args, f"{name}max"),
                     getattr(args, f"n{name}"))
    ranged = any(v is not None for v in (lo, hi, count))
    flags = _flags(name)
    given = [flags[0]] if listed is not None else []
    given += ["/".join(flags[1:])] if ranged and name not in physical else []
    given += list(physical.get(name, {}))
    if len(given) > 1:
        raise ValueError(f"{' and '.join(given)} both set {name}: give one")
    if name in physical:
        return next(iter(physical[name].values()))
    if listed is not None:
        return [float(v) for v in listed]
    if ranged or varied:
        d_lo, d_hi, d_count = RANGE_DEFAULTS[name]
        return _spaced(name, d_lo if lo is None else lo, d_hi if hi is None else hi,
                       d_count if count is None else count)
    if name in FIXED_DEFAULTS:
        return [FIXED_DEFAULTS[name]]
    if name == "k":
        raise ValueError("k is not varied: give its value(s) by --k (or --K [Pa] with --R0 --gamma)")
    return None


def _physical_values(args, scale):
    """Dimensionless values of k, w, b from the SI options: ``{name: {option: values}}``."""
    out = {}
    if scale is None:
        return out
    R0, gamma = scale
    nk = args.nk if args.nk is not None else RANGE_DEFAULTS["k"][2]
    sources = {"k": [], "w": [], "b": [], "s_gel": [], "w_gel": [], "s_gf": [], "bond": []}
    for option, dest, name in (("--gamma-gel", "gamma_gel", "s_gel"), ("--W-gel", "W_gel", "w_gel"),
                               ("--gamma-gf", "gamma_gf", "s_gf")):
        if getattr(args, dest) is not None:
            sources[name].append((option, [finite(option, v, low=0, low_open=name != "s_gf",
                                                  unit=" N/m") / gamma
                                           for v in getattr(args, dest)]))
    if args.K is not None:
        sources["k"].append(("--K", [finite("--K", K, low=0, unit=" Pa") for K in args.K]))
    if args.K_range is not None:
        lo, hi = (finite("--K-range", K, low=0, unit=" Pa") for K in args.K_range)
        sources["k"].append(("--K-range", _spaced("k", lo, hi, nk) if lo < hi else
                             _raise(f"--K-range {lo:g} {hi:g}: need KMIN < KMAX [Pa]")))
    if args.E is not None:
        sources["k"].append(("--E", [rigidity_from_young(E, args.nu) for E in args.E]))
    if args.E_range is not None:
        lo, hi = (rigidity_from_young(E, args.nu, "--E-range") for E in args.E_range)
        sources["k"].append(("--E-range", _spaced("k", lo, hi, nk) if lo < hi else
                             _raise("--E-range: need EMIN < EMAX [Pa]")))
    if args.W is not None:
        sources["w"].append(("--W", [finite("--W", W, low=0, high=2 * gamma, unit=" N/m") / gamma
                                     for W in args.W]))
    if args.B is not None:
        sources["b"].append(("--B", [finite("--B", B, low=0, low_open=False, unit=" Pa")
                                     for B in args.B]))
    if args.density_difference is not None:
        sources["bond"].append(("--density-difference",
                                [finite("--density-difference", d, unit=" kg/m^3") for d in
                                 args.density_difference]))
    to_dimless = {"k": R0 / gamma, "b": R0 / gamma,     # the tensions are converted above
                  "bond": STANDARD_GRAVITY * R0**2 / gamma}
    for name, found in sources.items():
        if len(found) > 1:
            raise ValueError(f"{' and '.join(o for o, _ in found)} both set {name}: give one")
        if found:
            option, values = found[0]
            out[name] = {option: [v * to_dimless.get(name, 1.0) for v in values]}
    return out


def _raise(message):
    raise ValueError(message)
