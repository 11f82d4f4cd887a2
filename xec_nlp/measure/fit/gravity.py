"""Gravity in a fit: the Bond number as a parameter, what it gives, and when a fit lacks it.

Room: *measurement*, stage *fit*.  A millimetre drop or bead is flattened by its weight
(Bond number ``Bo = drho g R0^2 / gamma`` of 0.05-3); a gel microsphere of the paper's
size is not (``Bo < 0.002``).  A fit holds ``Bo`` at a given value (0 by default) or frees
it (``bond="fit"``) as the seventh parameter of :mod:`~xec_nlp.measure.fit.objective`.
Here: reading that option (:func:`bond_option`), the Young angle a goniometer user reads
first (:func:`young_angle`), the surface tension from a fitted Bo and a density
difference (:func:`tension_from_bond`: the sessile-drop tensiometry OpenDrop does with
pendant drops), and the test of a misfit that gravity would explain
(:func:`gravity_explains`).
"""

from __future__ import annotations

import math

import numpy as np

from ...model.params import STANDARD_GRAVITY, real_number
from ..edge.contact import contact_angles
from .objective import BOND_RANGE, LOG_K_RANGE, MAX_STEP, W_RANGE

#: a misfit is gravity's when freeing Bo (one re-solve at the Gauss-Newton Bo) lowers the
#: squared residuals by at least this share
GRAVITY_SHARE = 0.5
#: the step in Bo of the one-sided difference that tests it
_BOND_PROBE = 0.02


def bond_option(bond) -> tuple:
    """``(start value, free)`` of a fit's ``bond`` option: ``"fit"`` frees it (from 0), a
    number in :data:`~xec_nlp.measure.fit.objective.BOND_RANGE` holds it; else a
    ValueError naming ``bond``."""
    if isinstance(bond, str):
        if bond.strip().lower() == "fit":
            return 0.0, True
        raise ValueError(f"bond = {bond!r}: give 'fit' (fit the Bond number) or a number "
                         f"in [{BOND_RANGE[0]:g}, {BOND_RANGE[1]:g}] to hold it")
    value = real_number("bond", 0.0 if bond is None else bond)
    if not BOND_RANGE[0] <= value <= BOND_RANGE[1]:
        raise ValueError(f"bond = {value:g} must lie in [{BOND_RANGE[0]:g}, {BOND_RANGE[1]:g}] "
                         "(the Bond number drho g R0^2 / gamma; negative: hanging), or be 'fit'")
    return value, False


def liquid_start(edge, library):
    """A drop's start ``(k, w, R0)``: the library's softest ``k``, the ``w`` of Young's law at
    the edge's own contact angles (``w = 1 + cos theta``), the radius of the edge's volume.

    A drop flattened by its weight looks much like a soft sphere flattened by adhesion,
    which the library (solved without gravity) offers instead: from there a fit with
    gravity ended in a minimum that missed the edge (a 110 degree drop of Bo = 0.6 fitted
    66 degrees, misfit 4.3); None when the edge shows no contact angle."""
    angles = [a for a in contact_angles(edge, 1e-9 * edge.R0_guess)[1] if math.isfinite(a)]
    if not angles:
        return None
    w = 1.0 + math.cos(math.radians(float(np.mean(angles))))
    return (float(library.ks.min()), min(max(w, W_RANGE[0]), W_RANGE[1]), float(edge.R0_guess))


def young_angle(w, w_std) -> dict:
    """Young's angle ``arccos(w - 1)`` [deg] of a fitted ``w`` (``s = 1``) and its sigma."""
    c = float(w) - 1.0
    if not -1.0 < c < 1.0:
        return {"young_angle": math.nan, "young_angle_std": math.nan}
    slope = 1.0 / math.sqrt(1.0 - c * c)                 # |d angle / d w| [rad]
    std = math.degrees(slope * w_std) if math.isfinite(w_std) else math.nan
    return {"young_angle": math.degrees(math.acos(c)), "young_angle_std": std}


def tension_from_bond(theta, cov, density_difference, length_unit) -> dict:
    """``gamma_N_per_m`` and ``gamma_std`` from a fitted Bond number: ``gamma = drho g R0^2
    / |Bo|``, its sigma from the covariance of ``(log R0, Bo)``; NaN when Bo is within two
    sigmas of 0 (the weight is not seen)."""
    bond, R0_m = float(theta[6]), math.exp(theta[2]) * length_unit
    var_b, var_r, cov_rb = cov[6, 6], cov[2, 2], cov[2, 6]
    if not abs(bond) > 2.0 * math.sqrt(max(var_b, 0.0)):
        return {"gamma_N_per_m": math.nan, "gamma_std": math.nan}
    gamma = density_difference * STANDARD_GRAVITY * R0_m**2 / abs(bond)
    var_log = 4.0 * var_r + var_b / bond**2 - 4.0 * cov_rb / bond
    return {"gamma_N_per_m": gamma, "gamma_std": gamma * math.sqrt(max(var_log, 0.0))}


def gravity_explains(obj, theta, r, J, free):
    """The Bond number that explains a misfit of a fit without gravity, or None.

    One solve at ``Bo + 0.02`` gives the residuals' derivative in Bo; the Gauss-Newton
    step with every free parameter and Bo predicts the Bond number; one solve there says
    whether the squared residuals fall by :data:`GRAVITY_SHARE` (a model that cannot take
    gravity, or a solve that fails, is None)."""
    probe = np.array(theta, dtype=float)
    probe[6] += _BOND_PROBE
    try:
        r_probe, sol, *_ = obj(probe)
    except (TypeError, ValueError):
        return None
    if not sol.success:
        return None
    cols = np.column_stack([J[:, free], (r_probe - r) / _BOND_PROBE])
    step, *_ = np.linalg.lstsq(cols, -r, rcond=None)
    if not np.all(np.isfinite(step)):
        return None
    if free[0] and abs(step[0]) > MAX_STEP[0]:
        # a liquid's k, which the shape hardly fixes: its step held at the Levenberg-
        # Marquardt's largest and the others taken for it (scaling them all by it froze them)
        held = math.copysign(MAX_STEP[0], step[0])
        rest, *_ = np.linalg.lstsq(cols[:, 1:], -r - cols[:, 0] * held, rcond=None)
        step = np.concatenate([[held], rest])
        if not np.all(np.isfinite(step)):
            return None
    full = np.zeros(len(theta))
    full[free] = step[:-1]
    # the Levenberg-Marquardt's own largest step in log R0
    full /= max(abs(full[2]) / MAX_STEP[1], 1.0)
    trial = np.array(theta, dtype=float) + full
    trial[0] = min(max(trial[0], LOG_K_RANGE[0]), LOG_K_RANGE[1])
    trial[1] = min(max(trial[1], W_RANGE[0]), W_RANGE[1])
    trial[6] = min(max(theta[6] + step[-1], BOND_RANGE[0]), BOND_RANGE[1])
    try:
        r_trial, sol, *_ = obj(trial)
    except (TypeError, ValueError, ArithmeticError):
        return None
    if not sol.success or not r_trial @ r_trial <= (1.0 - GRAVITY_SHARE) * (r @ r):
        return None
    return float(trial[6])
