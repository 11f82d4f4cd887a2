"""IPOPT itself: its options, and an NLP with its ``nlpsol`` built once.

Room: *solver* (the IPOPT side).  :class:`CompiledNLP` hands ``nlpsol`` the
derivatives the problem room assembles (:meth:`xec_nlp.transcribe.nlp.NLP.derivatives`)
and turns one IPOPT run into plain arrays and a status.  The options below were
chosen by measurement (README, "IPOPT options").  Knows nothing of the models'
start strategies (:mod:`xec_nlp.solve.xec_model`).
"""

from __future__ import annotations

import functools
import math
import threading

import casadi as ca
import numpy as np

from ..transcribe import kernels
from ..transcribe.nlp import NLP

#: IPOPT options of a cold solve.  A small initial barrier parameter and bound
#: push matter: the start lies on hundreds of exclusion constraints.  Chosen by
#: measurement on the 1296-case stability grid (README, "IPOPT options"):
#: ``bound_relax_factor = 0`` (IPOPT's default 1e-8 relaxes the exclusion
#: constraints, which the stiff cases exploit: energies up to 0.8 % too low at
#: k = 1e5, b = 1e10, same iterations without it), QAMD ordering in MUMPS
#: (``mumps_pivot_order = 6``: same iterations, 10-20 % less time at n >= 400)
#: and no MUMPS scaling (``mumps_permuting_scaling = 0``, ``mumps_scaling = 0``:
#: the same iterations on all 1296 cases, energies within 3e-11; 7-21 % less
#: time per solve at n = 200-800, ``scripts/bench/options.py``; 0-28 % on the
#: grid's totals at n = 400-1600, whose runs vary by 10 %).
COLD_OPTIONS = {"tol": 1e-10, "max_iter": 1000, "print_level": 0, "sb": "yes",
                "mu_init": 1e-4, "bound_push": 1e-8, "bound_frac": 1e-8,
                "bound_relax_factor": 0.0, "mumps_pivot_order": 6,
                "mumps_permuting_scaling": 0, "mumps_scaling": 0}
#: Extra IPOPT options of a warm-started solve (primal and dual start).  A warm
#: solve that needs more than ``max_iter`` iterations has wandered off (into the
#: badly regularised regime that costs MUMPS dearly); the cold path takes over.
#: ``mu_init = 1e-9`` with ``barrier_tol_factor = 100`` (from 1e-7 and 10):
#: 8 % fewer iterations on the default sweep at n = 200-3200 and 35x smaller
#: errors at n = 200 (measured, README).
WARM_OPTIONS = {"warm_start_init_point": "yes", "mu_init": 1e-9, "barrier_tol_factor": 100,
                "max_iter": 40, "warm_start_bound_push": 1e-6, "warm_start_bound_frac": 1e-6,
                "warm_start_mult_bound_push": 1e-3, "warm_start_slack_bound_push": 1e-9,
                "warm_start_slack_bound_frac": 1e-9}
#: Extra options of a step from another solution (a continuation step, a
#: landscape query started from a minimum), on top of :data:`WARM_OPTIONS`.
#: Such a start is a converged point of a neighbouring problem: IPOPT can start
#: at the final barrier parameter instead of spending two iterations lowering it
#: from 1e-9.  Measured on 40-point k-sweeps (``scripts/bench/predictor.py
#: --step-mu-init 1e-9 1e-12``, five (w, b/k) cases): 10-13 % fewer iterations
#: at n = 200, up to 22 % fewer at n = 800 (2 % more at w = 0.5), energies
#: within 1e-11; an iteration costs a few % more, a step 8-9 % less time in
#: the same run (the default sweep).  Not for the mesh-sequencing finish of a cold
#: solve (its start is an interpolated coarse mesh): there it changed which of
#: two nearby minima seven extreme cases of the stability grid (w = 1.999) end in.
STEP_OPTIONS = {"mu_init": 1e-12}
#: Extra options of a meniscus model's step from another meniscus solution (on top of
#: :data:`WARM_OPTIONS`), the meniscus's :data:`STEP_OPTIONS`: its continuation starts
#: from a cubic extrapolation about the cap's sphere
#: (:meth:`xec_nlp.solve.meniscus_model.MeniscusModel.predict`), so close that lowering
#: the barrier from 1e-9 was most of a step's work.  Measured with it on the paper's sweep
#: (w = 1.95, 50 segments at k = 35-200): 3 iterations a step against 10 from 1e-9 (the
#: secant and 1e-9 took 14-15); on 25-point meniscus walks over k = 0.5-50 (n = 50; w =
#: 1.95, 1, 0.5) 338, 481 and 362 iterations against 387, 538 and 651 from 1e-9 and
#: 1369, 576 and 802 with the secant and 1e-9, the same energies.
MENISCUS_STEP_OPTIONS = {"mu_init": 1e-12}
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def one_solve_at_a_time(solve):
    """Decorator of a model's ``solve``: calls from several threads take turns.  A
    model's CasADi solvers and their buffers are not reentrant (two threads solving
    on one ``XECModel`` crashed the process); models cached per thread
    (:func:`xec_nlp.solve.api.cached_xec_model`) still run in parallel."""
    @functools.wraps(solve)
    def serialised(self, *args, **kwargs):
        lock = self.__dict__.get("_solve_lock")
        if lock is None:                 # (not a new RLock on every call: setdefault's was)
            lock = self.__dict__.setdefault("_solve_lock", threading.RLock())
        with lock:
            return solve(self, *args, **kwargs)
    return serialised


#: where IPOPT's options are listed
OPTIONS_URL = "https://coin-or.github.io/Ipopt/OPTIONS.html"
#: IPOPT's integer options are C ints
MAX_INT_OPTION = 2**31 - 1


def check_option_value(key, value, what: str = "IPOPT option"):
    """``value`` as IPOPT takes it (a str, an int or a float; NumPy scalars become those),
    else a one-line ValueError naming ``key`` and what its value must be.  Cheap (no
    ``nlpsol``): :func:`xec_nlp.solve.api.solve_xec` calls it on every call, before its
    options go into a cache key."""
    if not isinstance(key, str):
        raise ValueError(f"{what} name {key!r} must be a string")
    if isinstance(value, np.generic) and not isinstance(value, np.bool_):
        value = value.item()
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float)):
        raise ValueError(f"{what} {key} = {value!r:.60} must be a number or a string (IPOPT's "
                         "options are integers, reals and strings, its yes/no ones 'yes' or "
                         f"'no': {OPTIONS_URL})")
    if isinstance(value, int) and not -MAX_INT_OPTION <= value <= MAX_INT_OPTION:
        raise ValueError(f"{what} {key} = {value} must lie within +-{MAX_INT_OPTION} (IPOPT's "
                         "integers are 32-bit; give a large real one as a float, 1e20)")
    if isinstance(value, float) and math.isnan(value):
        raise ValueError(f"{what} {key} = nan must be a number, not NaN")
    return value


def check_options(user: dict, what: str = "IPOPT option") -> None:
    """ValueError naming the first of ``user``'s IPOPT options that IPOPT refuses (an
    unknown name, a value of the wrong type or outside its range), with what it must be
    (IPOPT's range or settings of that option), found by building a one-variable
    ``nlpsol`` with each (a millisecond each; CasADi would only say so when the model's
    own solver is built, as a RuntimeError)."""
    for key, value in merged_options({}, user).items():
        value = check_option_value(key, value, what)
        try:
            _probe(key, value)
        except RuntimeError as err:
            raise ValueError(f"{what} {key} = {value!r}: {_refusal(key, value, str(err))} "
                             f"(IPOPT's options: {OPTIONS_URL})") from None


def _probe(key, value):
    x = ca.SX.sym("x")
    ca.nlpsol("xec_nlp_option_check", "ipopt", {"x": x, "f": x * x},
              {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", key: value}})


def _refusal(key, value, error: str) -> str:
    """What IPOPT's refusal of ``key = value`` means, in a line: an unknown name, the wrong
    type, or the range / settings IPOPT prints for the option (read by probing it again
    with the process's standard output captured)."""
    if "type mismatch" in error:
        return ("type mismatch, it must be a number" if isinstance(value, str)
                else "type mismatch, it must be a string (one of the option's settings)")
    if "No such IPOPT option" in error:
        return f"No such IPOPT option: {key}"
    doc = _printed_by(lambda: _probe(key, value))
    lines = [line.strip() for line in doc.splitlines() if line.strip()]
    settings = []
    if "Valid Settings:" in lines:
        for line in lines[lines.index("Valid Settings:") + 1:]:
            if line.startswith("Default:"):
                break
            settings.append(line.split(" ", 1)[0])
    if settings:
        return "must be one of " + ", ".join(repr(v) for v in settings)
    for line in lines:
        if "<" in line and "(" in line:        # IPOPT's "0 < (1e-08) <= +inf"
            low, _, high = line.partition(")")
            low, default = low.split("(")
            return f"must lie in {low.strip()} {key} {high.strip()} (IPOPT's default {default})"
    lines = [line.split(": ", 1)[-1] for line in error.splitlines() if line.strip()]
    return lines[-1] if lines else "refused"


def _printed_by(func) -> str:
    """What ``func`` prints, ``func``'s exceptions swallowed: through Python's ``sys.stdout``
    (where CasADi sends IPOPT's messages) and to file descriptor 1 (where a C library
    prints)."""
    import contextlib
    import io
    import os
    import sys
    import tempfile
    sys.stdout.flush()
    text = io.StringIO()
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        saved = os.dup(1)
        try:
            os.dup2(tmp.fileno(), 1)
            with contextlib.redirect_stdout(text):
                try:
                    func()
                except Exception:       # noqa: BLE001  (the refusal itself)
                    pass
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        tmp.seek(0)
        return text.getvalue() + tmp.read().decode(errors="replace")


def merged_options(base: dict, user: dict) -> dict:
    """``base`` updated by ``user`` (keys may carry CasADi's ``ipopt.`` prefix)."""
    opts = dict(base)
    for key, value in user.items():
        opts[key[len("ipopt."):] if key.startswith("ipopt.") else key] = value
    return opts


class CompiledNLP:
    """An :class:`~xec_nlp.transcribe.nlp.NLP` with its IPOPT ``nlpsol``, built once."""

    def __init__(self, nlp: NLP, ipopt_options: dict, name: str, hessian: str = "auto"):
        self.nlp = nlp
        # our own grad_f, and no NLP gradient function (it would only serve lam_p,
        # which nothing here reads): nlpsol builds 5x faster at n = 3200
        opts = {"print_time": False, "ipopt": ipopt_options, "no_nlp_grad": True,
                "calc_lam_p": False}
        derivatives = nlp.derivatives(hessian)
        if ipopt_options.get("hessian_approximation", "exact") == "exact":
            opts.update(derivatives)
        else:
            opts.update({key: derivatives[key] for key in ("grad_f", "jac_g")})
        #: ``"compiled"`` (segment kernels, :mod:`xec_nlp.transcribe.kernels`) or ``"sx"``
        self.hessian_path = nlp.hessian_path[kernels.hessian_mode(hessian)]
        self.solver = ca.nlpsol(name, "ipopt", {"x": nlp.x, "p": nlp.p, "f": nlp.f, "g": nlp.g}, opts)

    @functools.cached_property
    def _io(self):
        """The solver's inputs and outputs as NumPy arrays bound to a CasADi
        ``FunctionBuffer``: a run copies into and out of them instead of converting
        eight arrays to ``DM`` and back (0.36 of the 1.03 ms a run that does no
        iteration took at n = 200, ``scripts/bench/call.py``).  The buffer's ``stats()`` give each run's own
        ``iter_count`` and ``return_status``; its ``n_call_*`` counters add up over runs."""
        solver = self.solver
        buffer, evaluate = solver.buffer()
        args = {name: np.zeros(solver.nnz_in(i)) for i, name in enumerate(solver.name_in())}
        res = {name: np.zeros(solver.nnz_out(i)) for i, name in enumerate(solver.name_out())}
        for i, name in enumerate(solver.name_in()):
            buffer.set_arg(i, memoryview(args[name]))
        for i, name in enumerate(solver.name_out()):
            buffer.set_res(i, memoryview(res[name]))
        return args, res, buffer, evaluate

    def run(self, x0, p, lam_g0=None, lam_x0=None, fixed=None) -> dict:
        """Solve once; returns primal, multipliers and IPOPT's outcome.

        ``fixed`` maps scalar variable names (``"h"``, ``"R"``) to values held
        fixed (by equal bounds) for a constrained minimisation.
        """
        nlp = self.nlp
        lbx, ubx = nlp.lbx, nlp.ubx
        if fixed:
            lbx, ubx, x0 = lbx.copy(), ubx.copy(), np.array(x0, dtype=float)
            scalars = [name for name, sl in nlp.blocks.items() if sl.stop - sl.start == 1]
            for name, value in fixed.items():
                if name not in scalars:
                    raise ValueError(f"fix: {name!r} is not a scalar variable of the "
                                     f"{nlp.kind.upper()} problem; use one of {scalars}")
                value = float(value)
                if not (np.isfinite(value) and value > 0):
                    raise ValueError(f"fix: {name} = {value} must be finite and > 0")
                lbx[nlp.blocks[name]] = ubx[nlp.blocks[name]] = x0[nlp.blocks[name]] = value
        # a start on or beyond a finite upper bound (a term's domain ends there, e.g.
        # Sneddon's a < 1) moves just inside: IPOPT evaluates gradients at the start
        x0 = np.array(x0, dtype=float)
        over = np.isfinite(ubx) & (ubx > lbx) & (x0 >= ubx)
        x0[over] = ubx[over] - 1e-6 * np.maximum(1.0, np.abs(ubx[over]))
        args, res, buffer, evaluate = self._io
        for name, value in (("x0", x0), ("p", p), ("lbx", lbx), ("ubx", ubx), ("lbg", nlp.lbg),
                            ("ubg", nlp.ubg), ("lam_g0", lam_g0), ("lam_x0", lam_x0)):
            args[name][:] = 0.0 if value is None else np.ravel(value)
        try:
            evaluate()
        except SystemError as err:      # Ctrl-C inside CasADi surfaces as a SystemError
            if isinstance(err.__cause__ or err.__context__, KeyboardInterrupt):
                raise KeyboardInterrupt from None
            raise
        stats = buffer.stats()
        out = {key: res[key].copy() for key in ("x", "lam_g", "lam_x")}
        out["f"] = float(res["f"][0])
        status = stats.get("return_status", "unknown")
        finite = np.isfinite(out["f"]) and np.all(np.isfinite(out["x"]))
        # IPOPT's own failure (say Invalid_Option: a linear solver it cannot load) wins
        # over the NaN it leaves in x; before its first iteration iter_count is garbage
        out["status"] = status if finite or status not in SUCCESS_STATUSES else "NaN_in_result"
        out["success"] = bool(status in SUCCESS_STATUSES and finite)
        iterations = int(stats.get("iter_count", 0))
        out["iterations"] = iterations if 0 <= iterations <= 10**7 else 0
        return out
