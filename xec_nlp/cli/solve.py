"""``xec-solve``: one equilibrium from the shell.  Room: *CLI*.

Prints the solution as a table (or ``--json``), optionally draws it
(``--plot``).  Everything it prints comes from one :class:`~xec_nlp.Solution`.
"""

from __future__ import annotations

import json
import math
import os
import sys

from ..model.params import DEFAULT_B_OVER_K, STANDARD_GRAVITY, Params, b_over_k_from_poisson
from ..transcribe.nlp import MAX_SEGMENTS, MAX_SEGMENTS_WHY
from .common import (EXIT_FAILED, EXIT_OK, Parser, add_solver_options, add_physical_options,
                     command, finite, physical_scale, rigidity_from_young, usage_error)

PROG = "xec-solve"
DESCRIPTION = (
    "Solve the XEC (or TEA) model at one parameter set and print the equilibrium: cap height h, "
    "cap radius R, cap contact radius a, contact radius of the whole wetted disc, foot volume, "
    "the four energy terms and their sum, both contact angles and the Laplace pressure. "
    "Dimensionless (lengths in R0, energies in gamma R0^2, pressure in gamma/R0); with --R0 and "
    "--gamma also in SI. Example: xec-solve --k 3 --w 1.9; "
    "xec-solve --R0 20e-6 --gamma 0.02 --W 0.039 --K 3000 --json")

#: what the table shows: (Solution.as_row key, label, dimensionless unit, SI key, SI unit)
QUANTITIES = (
    ("h", "cap height h", "R0", "h_m", "m"),
    ("R", "cap radius R", "R0", "R_m", "m"),
    ("a", "cap contact radius a", "R0", "a_m", "m"),
    ("contact_radius", "contact radius rho(0)", "R0", "contact_radius_m", "m"),
    ("foot_volume", "foot volume dV", "R0^3", "foot_volume_m3", "m^3"),
    ("hertz", "Hertz energy", "gamma R0^2", "hertz_J", "J"),
    ("bulk", "bulk energy", "gamma R0^2", "bulk_J", "J"),
    ("surface", "surface energy", "gamma R0^2", "surface_J", "J"),
    ("adhesion", "adhesion energy", "gamma R0^2", "adhesion_J", "J"),
    ("gravity", "gravity energy Bo int z dV", "gamma R0^2", "gravity_J", "J"),
    ("energy", "total energy U", "gamma R0^2", "energy_J", "J"),
    ("contact_angle_macro", "contact angle, cap", "deg", None, None),
    ("contact_angle_micro", "contact angle, free surface", "deg", None, None),
    ("laplace_pressure", "Laplace pressure", "gamma/R0", "laplace_pressure_Pa", "Pa"),
)


def parser():
    p = Parser(prog=PROG, description=DESCRIPTION)
    g = p.add_argument_group("model (dimensionless)")
    g.add_argument("--k", type=float, help="rigidity k = K R0 / gamma, > 0 (or --K [Pa])")
    g.add_argument("--w", type=float, help="adhesion w = W / gamma, 0 < w < 2 s (default 1.95, "
                                           "or --W [N/m])")
    g.add_argument("--s", type=float, default=1.0, help="surface tension, > 0 (1 in the paper's "
                                                        "scaling)")
    g.add_argument("--b", type=float, help="bulk modulus b = B R0 / gamma, >= 0, inf: no foot "
                                           f"(default {DEFAULT_B_OVER_K:g} k)")
    g.add_argument("--b-over-k", type=float, help="b / k instead of --b")
    g.add_argument("--nu", type=float, help="Poisson ratio, -1 < nu < 0.5: b/k = (1 - nu^2) / "
                                            "(4 (1 - 2 nu)); also converts --E")
    g.add_argument("--model", choices=("xec", "tea"), default="xec",
                   help="xec: gel cap with a fluid foot; tea: the cap alone (no foot)")
    add_solver_options(g)
    g = p.add_argument_group("distinct gel and fluid surfaces (meniscus method; default: the "
                             "paper's, s_gel = s, w_gel = w, s_gf = 0)")
    g.add_argument("--s-gel", type=float, help="gel surface tension / gamma, > 0")
    g.add_argument("--w-gel", type=float, help="gel work of adhesion / gamma, 0 < w_gel < 2 s_gel")
    g.add_argument("--s-gf", type=float, help="gel-fluid interfacial tension / gamma, >= 0; "
                                              "s_gel - s_gf <= s")
    g.add_argument("--gamma-gel", type=float, metavar="N_PER_M", help="gel surface tension [N/m]")
    g.add_argument("--W-gel", type=float, metavar="N_PER_M", help="gel work of adhesion [N/m]")
    g.add_argument("--gamma-gf", type=float, metavar="N_PER_M",
                   help="gel-fluid interfacial tension [N/m]")
    add_physical_options(p, many=False)
    g = p.add_argument_group("gravity (default none: Bo = 0, right for microspheres)")
    g.add_argument("--bond", type=float, help="Bond number Bo = drho g R0^2 / gamma of the sphere "
                                              "(negative: hanging under the glass)")
    g.add_argument("--bond-fluid", type=float, help="Bond number of the expelled fluid (default "
                                                    "--bond)")
    g.add_argument("--density-difference", type=float, metavar="KG_PER_M3",
                   help="density of the sphere less its surroundings' [kg/m^3], with --R0 and "
                        "--gamma (sets --bond)")
    g = p.add_argument_group("output")
    g.add_argument("--json", action="store_true", help="print JSON (parameters, solution, SI, "
                                                       "profile) instead of the table")
    g.add_argument("--plot", metavar="PNG", help="draw the profile over the cap into this file")
    return p


def resolve(args):
    """``(Params, scale)`` from the options; a ValueError names the option and its range."""
    scale = physical_scale(args)
    R0, gamma = scale if scale is not None else (None, None)
    if (args.k is not None) + (args.K is not None) + (args.E is not None) != 1:
        raise ValueError("give the rigidity by exactly one of --k, --K [Pa] or --E [Pa] (with --nu)")
    if args.k is not None:
        k = finite("--k", args.k, low=0)
    else:
        K = finite("--K", args.K, low=0, unit=" Pa") if args.K is not None else rigidity_from_young(args.E, args.nu)
        k = K * R0 / gamma
    if args.w is not None and args.W is not None:
        raise ValueError("give the adhesion by --w or --W [N/m], not both")
    s = finite("--s", args.s, low=0)
    if args.W is not None:
        w = finite("--W", args.W, low=0, high=2 * s * gamma, unit=" N/m") / gamma
    else:
        w = finite("--w", 1.95 if args.w is None else args.w, low=0, high=2 * s)
    setters = [name for name, v in (("--b", args.b), ("--B", args.B), ("--b-over-k", args.b_over_k))
               if v is not None] + (["--nu"] if args.nu is not None and args.E is None else [])
    if len(setters) > 1:
        raise ValueError(f"{' and '.join(setters)} each set b: give one")
    if args.b is not None:
        b = float(args.b)
        if not b >= 0:
            raise ValueError(f"--b = {b:g} must be >= 0 (inf allowed: no foot)")
    elif args.B is not None:
        b = finite("--B", args.B, low=0, low_open=False, unit=" Pa") * R0 / gamma
    elif args.b_over_k is not None:
        b = finite("--b-over-k", args.b_over_k, low=0, low_open=False) * k
    elif args.nu is not None:
        b = b_over_k_from_poisson(args.nu) * k
    else:
        b = DEFAULT_B_OVER_K * k
    if math.isinf(b) and not setters:
        raise ValueError(f"b = {DEFAULT_B_OVER_K:g} k overflows at --k {k:g}: give --b (inf for "
                         "an incompressible network) or --model tea")
    if not 8 <= args.n <= MAX_SEGMENTS:
        raise ValueError(f"--n = {args.n} must be an integer in 8 .. {MAX_SEGMENTS} (XEC profile "
                         f"segments){MAX_SEGMENTS_WHY}")
    split = {}
    for dim, si, key in (("s_gel", "gamma_gel", "s_gel"), ("w_gel", "W_gel", "w_gel"),
                         ("s_gf", "gamma_gf", "s_gf")):
        d, v = getattr(args, dim), getattr(args, si)
        if d is not None and v is not None:
            raise ValueError(f"--{dim.replace('_', '-')} and --{si.replace('_', '-')} both set "
                             f"{key}: give one")
        if v is not None:
            if scale is None:
                raise ValueError(f"--{si.replace('_', '-')} [N/m] needs --R0 and --gamma")
            d = finite(f"--{si.replace('_', '-')}", v, low=0, low_open=key != "s_gf",
                       unit=" N/m") / gamma
        if d is not None:
            split[key] = float(d)
    if split and args.model == "tea":
        raise ValueError("the gel/fluid split needs the XEC model (the dry cap is its TEA limit)")
    if args.model == "tea":                # what TEA has no use for: refused, not dropped
        dropped = [name for name, given in (("--b", args.b), ("--B", args.B),
                                             ("--b-over-k", args.b_over_k))
                   if given is not None]
        dropped += ["--nu"] if args.nu is not None and args.E is None else []
        dropped += [f"--method {args.method}"] if args.method not in ("auto", "profile") else []
        if dropped:
            raise ValueError(f"{' and '.join(dropped)}: the TEA model has no foot (no bulk "
                             "modulus, no meniscus); drop them or use --model xec")
    bond = _bond(args, scale)
    if args.model == "tea" and args.bond_fluid is not None:
        raise ValueError("--bond-fluid: the TEA model has no fluid foot; drop it or use --model xec")
    return Params(k=k, w=w, s=s, b=math.inf if args.model == "tea" else b, **split, **bond), scale


def _bond(args, scale) -> dict:
    """``{"bond": ..., "bond_fluid": ...}`` from ``--bond``, ``--bond-fluid`` and
    ``--density-difference`` (with ``--R0 --gamma``)."""
    out = {}
    if args.bond is not None and args.density_difference is not None:
        raise ValueError("--bond and --density-difference both set the Bond number: give one")
    if args.density_difference is not None:
        if scale is None:
            raise ValueError("--density-difference [kg/m^3] needs --R0 [m] and --gamma [N/m]")
        R0, gamma = scale
        out["bond"] = finite("--density-difference", args.density_difference,
                             unit=" kg/m^3") * STANDARD_GRAVITY * R0**2 / gamma
    elif args.bond is not None:
        out["bond"] = finite("--bond", args.bond)
    if args.bond_fluid is not None:
        out["bond_fluid"] = finite("--bond-fluid", args.bond_fluid)
    return out


def _jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)          # JSON has no inf: "inf" (float("inf") reads it back)
    return value


def report(sol, scale) -> dict:
    """Everything ``xec-solve`` prints, as one dict (what ``--json`` writes)."""
    p = sol.params
    names = (("k", "w", "s", "b") + (("s_gel", "w_gel", "s_gf") if p.split else ())
             + (("bond", "bond_fluid") if p.bond or p.bond_fluid else ()))
    out = {"model": sol.model, "elastic": sol.elastic,
           "params": {name: _jsonable(getattr(p, name)) for name in names},
           "method": sol.method, "notes": list(sol.notes),
           "n": sol.n, "solution": {key: _jsonable(v) for key, v in sol.as_row().items()
                                    if key not in ("model", "k", "w", "s", "b", "n")},
           "units": {q[0]: q[2] for q in QUANTITIES},
           "meniscus": {name: _jsonable(float(getattr(sol, name))) for name in
                        ("contact_angle_gel", "detach_angle", "exposed_area", "meniscus_area",
                         "wetted_area")},
           "profile": sol.profile.tolist()}
    if scale is not None:
        out["si"] = {key: _jsonable(v) for key, v in sol.physical_row(*scale).items()}
    return out


def table(sol, scale) -> str:
    row = sol.as_row()
    si = sol.physical_row(*scale) if scale is not None else None
    p = sol.params
    law = "" if sol.elastic == "hertz" else f", elastic law {sol.elastic}"
    if p.bond or p.bond_fluid:
        law += f", Bo = {p.bond:.6g}" + ("" if p.bond_fluid == p.bond else
                                         f" (fluid {p.bond_fluid:.6g})")
    lines = [f"{sol.model.upper()} equilibrium, k = {p.k:.6g}, w = {p.w:.6g}, s = {p.s:g}, "
             f"b = {p.b:.6g}, n = {sol.n}{law}: {sol.status}, {sol.iterations} iterations, "
             f"{1e3 * sol.wall_time:.1f} ms", ""]
    head = "| quantity | value | unit |" + (" SI | unit |" if si else "")
    lines += [head, "|" + "---|" * (5 if si else 3)]
    for key, label, unit, si_key, si_unit in QUANTITIES:
        line = f"| {label} | {row[key]:.8g} | {unit} |"
        if si:
            line += f" {si[si_key]:.6g} | {si_unit} |" if si_key else " | |"
        lines.append(line)
    if math.isfinite(sol.contact_angle_gel):      # the meniscus method: where foot meets gel
        pad = " | |" if si else ""
        lines.append(f"| contact angle, fluid on gel | {math.degrees(sol.contact_angle_gel):.8g} "
                     f"| deg |{pad}")
        lines.append(f"| detach angle (from the top) | {math.degrees(sol.detach_angle):.8g} "
                     f"| deg |{pad}")
    if si:
        lines.append(f"| K = k gamma/R0 | {p.k:.6g} | - | {si['K_Pa']:.6g} | Pa |")
        lines.append(f"| W = w gamma | {p.w:.6g} | - | {si['W_N_per_m']:.6g} | N/m |")
    return "\n".join(lines)


#: what ``--plot`` can write (matplotlib's raster and vector formats)
PLOT_FORMATS = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")


def check_plot(path):
    """ValueError unless ``path`` is a figure file matplotlib writes, in a folder that exists,
    and can be opened for writing (tried, and the file removed again if it was new)."""
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise ValueError(f"--plot {path}: its folder does not exist")
    if os.path.isdir(path):
        raise ValueError(f"--plot {path} is a folder: give a file name such as profile.png")
    if not path.lower().endswith(PLOT_FORMATS):
        raise ValueError(f"--plot {path}: give a file ending in one of {' '.join(PLOT_FORMATS)}")
    existed = os.path.exists(path)
    try:                                  # can it be written? (before the solve, not after)
        with open(path, "ab"):
            pass
        if not existed:
            os.remove(path)
    except OSError as err:
        raise ValueError(f"--plot {path} cannot be written: {err.strerror or err}") from None


@command(PROG)
def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        params, scale = resolve(args)
        if args.plot:
            check_plot(args.plot)
    except ValueError as err:
        return usage_error(PROG, err)
    from ..solve.api import solve_tea, solve_xec
    if args.model == "tea":
        sol = solve_tea(params.k, params.w, params.s, n_profile=args.n, elastic=args.elastic,
                        bond=params.bond, raise_on_failure=False)
    else:
        sol = solve_xec(params.k, params.w, params.s, params.b, n=args.n, method=args.method,
                        s_gel=params.s_gel, w_gel=params.w_gel, s_gf=params.s_gf,
                        bond=params.bond, bond_fluid=params.bond_fluid,
                        elastic=args.elastic, raise_on_failure=False)
    print(json.dumps(report(sol, scale), indent=1) if args.json else table(sol, scale))
    for note in sol.notes:
        print(f"{PROG}: note: {note}", file=sys.stderr)
    if args.plot:
        import matplotlib
        matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
        import matplotlib.pyplot as plt

        from ..plotting import plot_solution
        ax = plot_solution(sol)
        ax.figure.tight_layout()
        try:
            ax.figure.savefig(args.plot, dpi=130)
        except OSError as err:            # a full disk, a folder gone since the check
            return usage_error(PROG, f"--plot {args.plot} cannot be written: "
                                     f"{err.strerror or err}")
        finally:
            plt.close(ax.figure)
    if not sol.success:
        print(f"{PROG}: the solve did not converge: IPOPT status {sol.status} after "
              f"{sol.iterations} iterations (the values shown are the last iterate)", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
