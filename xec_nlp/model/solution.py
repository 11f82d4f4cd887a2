"""The result of one solve, and the error raised when a solve fails.

Room: *model* (results).  A :class:`Solution` is plain data (floats and NumPy arrays)
with scipy-like aliases (``x``, ``fun``, ``success``, ``status``,
``message``, ``nit``); it can be turned into a table row or into physical
units.  Nothing here builds or runs a solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .params import Params, Units

# columns of a table row, in order (see Solution.as_row)
ROW_FIELDS = (
    "model", "k", "w", "s", "b", "s_gel", "w_gel", "s_gf", "bond", "bond_fluid", "n", "h", "R",
    "a", "contact_radius", "foot_volume",
    "hertz", "bulk", "surface", "adhesion", "gravity", "energy", "contact_angle_macro",
    "contact_angle_micro", "laplace_pressure", "iterations", "wall_time", "success", "status",
    "elastic", "notes",
)

#: the columns of ROW_FIELDS that are text, not numbers (``notes``: the solution's
#: notes joined by "; ", empty when there are none)
TEXT_FIELDS = ("model", "success", "status", "elastic", "notes")

# the same point in SI units, units in the names (see Solution.physical_row)
SI_FIELDS = (
    "R0_m", "gamma_N_per_m", "K_Pa", "W_N_per_m", "B_Pa", "gamma_gel_N_per_m", "W_gel_N_per_m",
    "gamma_gf_N_per_m", "h_m", "R_m", "a_m",
    "contact_radius_m", "foot_volume_m3", "hertz_J", "bulk_J", "surface_J", "adhesion_J",
    "gravity_J", "energy_J", "laplace_pressure_Pa",
)


@dataclass
class Solution:
    """Equilibrium of one model at one parameter set (dimensionless units).

    Attributes
    ----------
    model : str
        ``"tea"`` or ``"xec"``.
    params : Params
        The ``(k, w, s, b)`` it was solved for.
    n : int
        Number of profile segments (for TEA: points of the reported outline).
    h, R, a : float
        Cap height, cap radius and cap contact radius ``a = sqrt(2 R h - h^2)``
        [R0].
    contact_radius : float
        Radius ``rho(0)`` of the whole wetted disc, foot included [R0].
    foot_volume : float
        Volume ``dV`` of fluid expelled into the foot [R0^3].
    energy : float
        Total energy ``U`` [gamma R0^2].
    terms : dict
        ``"hertz"``, ``"bulk"``, ``"surface"``, ``"adhesion"`` [gamma R0^2], and
        ``"gravity"`` when solved with a Bond number (see :attr:`gravity`).
    profile : numpy.ndarray
        ``(n + 1, 2)`` array of ``(rho, z)`` from the contact line to the top.
    laplace_pressure : float
        Multiplier of the total-volume constraint, ``-dU/dV`` [gamma / R0].
    contact_angle_macro, contact_angle_micro : float
        Angle [rad] where the cap's sphere meets the substrate, and angle of
        the free surface at the contact line (Young's angle when a foot forms).
    success, status, iterations, wall_time
        Solver outcome: IPOPT's return status, its iteration count (all
        stages of the solve) and the wall time [s] of the whole solve.  A TEA
        solve on the volume manifold (:mod:`xec_nlp.solve.manifold`, the default) reports
        ``"Solve_Succeeded"`` and its Newton iterations.
    x, lam_g, lam_x : numpy.ndarray
        Primal vector and multipliers, reused as a warm start.
    """

    model: str
    params: Params
    n: int
    h: float
    R: float
    a: float
    contact_radius: float
    foot_volume: float
    energy: float
    terms: dict
    profile: np.ndarray
    laplace_pressure: float
    contact_angle_macro: float
    contact_angle_micro: float
    success: bool
    status: str
    iterations: int
    wall_time: float
    x: np.ndarray = field(repr=False)
    lam_g: np.ndarray = field(repr=False)
    lam_x: np.ndarray = field(repr=False)
    grading: float = 0.0
    #: the power of the mesh's grading towards the contact line (1: uniform; see
    #: :func:`xec_nlp.transcribe.profile.mesh_fractions`)
    contact_power: float = 1.0
    #: solved with energy terms other than the paper's (:mod:`xec_nlp.model.terms`);
    #: landscape queries then need the model (``model=``)
    custom_terms: bool = False
    #: elastic law of the model (``"hertz"``: the paper's; see :mod:`xec_nlp.model.terms`)
    elastic: str = "hertz"
    #: the transcription that solved it: ``"profile"`` (the whole free surface
    #: meshed) or ``"meniscus"`` (:mod:`xec_nlp.transcribe.meniscus`, only the foot meshed)
    method: str = "profile"
    #: polar angle [rad] from the top of the cap's sphere where the meniscus leaves
    #: it (meniscus method only; NaN otherwise)
    detach_angle: float = math.nan
    #: angle [rad] between the meniscus and the cap where they meet (0: tangent);
    #: the areas [R0^2] of the cap above the detach point, of the meniscus and of
    #: the cap under the foot (meniscus method only; NaN otherwise)
    contact_angle_gel: float = math.nan
    exposed_area: float = math.nan
    meniscus_area: float = math.nan
    wetted_area: float = math.nan
    #: what the solver wants the reader to know (another minimum, a dry cap, ...)
    notes: list = field(default_factory=list)

    # scipy.optimize.OptimizeResult-style aliases
    @property
    def fun(self) -> float:
        return self.energy

    @property
    def nit(self) -> int:
        return self.iterations

    @property
    def message(self) -> str:
        return self.status

    @property
    def gravity(self) -> float:
        """The body's potential energy ``Bo M_cap + Bo_f (M - M_cap)`` [gamma R0^2] (0 when
        solved without gravity); ``/ Bo`` it is ``dU/dBo`` at fixed ``Bo_f / Bo``."""
        return float(self.terms.get("gravity", 0.0))

    @property
    def cap_height(self) -> float:
        return self.h

    @property
    def cap_radius(self) -> float:
        return self.R

    def as_row(self) -> dict:
        """A flat dict with the columns of :data:`ROW_FIELDS` (angles in degrees; a term
        the model does not have is 0, terms beyond the paper's four are left out)."""
        p = self.params
        row = {"model": self.model, "k": p.k, "w": p.w, "s": p.s, "b": p.b, "s_gel": p.s_gel,
               "w_gel": p.w_gel, "s_gf": p.s_gf, "bond": p.bond, "bond_fluid": p.bond_fluid,
               "n": self.n,
               "h": self.h, "R": self.R, "a": self.a, "contact_radius": self.contact_radius,
               "foot_volume": self.foot_volume, "hertz": 0.0, "bulk": 0.0, "surface": 0.0,
               "adhesion": 0.0, "gravity": 0.0, **self.terms, "energy": self.energy,
               "contact_angle_macro": math.degrees(self.contact_angle_macro),
               "contact_angle_micro": math.degrees(self.contact_angle_micro),
               "laplace_pressure": self.laplace_pressure, "iterations": self.iterations,
               "wall_time": self.wall_time, "success": self.success, "status": self.status,
               "elastic": self.elastic, "notes": "; ".join(self.notes)}
        return {key: row[key] for key in ROW_FIELDS}

    def to_physical(self, R0: float, gamma: float) -> dict:
        """Lengths [m], volumes [m^3], energies [J] and pressure [Pa] of this solution.

        Parameters
        ----------
        R0 : float
            Undeformed sphere radius [m].
        gamma : float
            Surface tension [N/m] (the paper's scaling, ``s = 1``).
        """
        u = Units(R0=R0, gamma=gamma)
        out = {name: getattr(self, name) * u.length
               for name in ("h", "R", "a", "contact_radius")}
        out["foot_volume"] = self.foot_volume * u.volume
        out["energy"] = self.energy * u.energy
        out.update({name: value * u.energy for name, value in self.terms.items()})
        out["laplace_pressure"] = self.laplace_pressure * u.pressure
        out["profile"] = self.profile * u.length
        return out

    def physical_row(self, R0: float, gamma: float) -> dict:
        """The columns of :data:`SI_FIELDS`: material parameters (``K = k gamma / R0``
        [Pa], ``W = w gamma`` [N/m], ``B = b gamma / R0`` [Pa], the gel's tensions
        ``s_gel gamma``, ``w_gel gamma``, ``s_gf gamma`` [N/m]) and the results of
        :meth:`to_physical`, with their units in the names."""
        u = Units(R0=R0, gamma=gamma)
        phys = self.to_physical(R0, gamma)
        p = self.params
        row = {"R0_m": u.R0, "gamma_N_per_m": u.gamma, "K_Pa": p.k * u.pressure,
               "W_N_per_m": p.w * u.gamma, "B_Pa": p.b * u.pressure,
               "gamma_gel_N_per_m": p.s_gel * u.gamma, "W_gel_N_per_m": p.w_gel * u.gamma,
               "gamma_gf_N_per_m": p.s_gf * u.gamma}
        for name in ("h", "R", "a", "contact_radius"):
            row[f"{name}_m"] = phys[name]
        row["foot_volume_m3"] = phys["foot_volume"]
        for name in ("hertz", "bulk", "surface", "adhesion", "energy"):
            row[f"{name}_J"] = phys[name]
        row["gravity_J"] = phys.get("gravity", 0.0)
        row["laplace_pressure_Pa"] = phys["laplace_pressure"]
        return {key: row[key] for key in SI_FIELDS}


class SolverError(RuntimeError):
    """IPOPT did not converge.

    Attributes
    ----------
    status : str
        IPOPT's return status (for example ``"Maximum_Iterations_Exceeded"``).
    iterations : int
        Iterations spent.
    solution : Solution
        The last iterate, with ``success=False``.
    """

    def __init__(self, solution: Solution):
        self.status = solution.status
        self.iterations = solution.iterations
        self.solution = solution
        p = solution.params
        bond = f", bond={p.bond:g}, bond_fluid={p.bond_fluid:g}" if p.gravity else ""
        super().__init__(
            f"{solution.model.upper()} solve failed at k={p.k:g}, w={p.w:g}, s={p.s:g}, "
            f"b={p.b:g}{bond}, n={solution.n}: IPOPT status {solution.status} after "
            f"{solution.iterations} iterations (last iterate: h={solution.h:.6g}, "
            f"R={solution.R:.6g}, U={solution.energy:.8g}); pass raise_on_failure=False "
            "to get the unconverged Solution instead"
        )


class DetachmentError(SolverError):
    """A sphere hanging under the glass (``bond < 0``) has no equilibrium attached to it:
    its weight pulls it off (the contact shrinks to nothing, or no attached minimum is
    found).  ``.solution`` is the last state (``success=False``), ``.reason`` why."""

    def __init__(self, solution: Solution, reason: str):
        self.status = solution.status
        self.iterations = solution.iterations
        self.solution = solution
        self.reason = reason
        p = solution.params
        RuntimeError.__init__(
            self, f"no hanging equilibrium at bond = {p.bond:g} (bond_fluid = {p.bond_fluid:g}, "
            f"k = {p.k:g}, w = {p.w:g}, b = {p.b:g}): the sphere detaches from the glass "
            f"({reason}); pass raise_on_failure=False for the last state")
