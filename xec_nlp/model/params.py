"""Material parameters of the model: validation and physical units.

Room: *model* (parameters).  Nothing here knows about CasADi or IPOPT.

The paper's scaling (Materials and Methods of the source paper) uses a
pressure scale ``kappa`` with ``kappa * R0 = gamma``, so that

========  ===========================  =====================================
symbol    dimensionless                physical meaning
========  ===========================  =====================================
``k``     ``K R0 / gamma``             rigidity ``K = 4E / (3 (1 - nu^2))``
``b``     ``B R0 / gamma``             bulk modulus of the gel network
``s``     ``1``                        surface tension ``gamma``
``w``     ``W / gamma``                adhesion energy ``W``
========  ===========================  =====================================

Lengths are in units of the undeformed sphere radius ``R0`` and energies in
units of ``gamma R0^2``.  The bulk modulus follows the paper,
``B = (1 - nu^2) K / (4 (1 - 2 nu))``, so ``b / k = (1 - nu^2) / (4 (1 - 2 nu))``.
The paper's figures use ``b / k = 3``; note that its quoted Poisson ratio
``nu = 0.48`` in that formula gives ``b / k = 4.81`` instead.  The default here
is the figures' ``b = 3 k``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

DEFAULT_B_OVER_K = 3.0
#: standard gravity [m/s^2]
STANDARD_GRAVITY = 9.80665


def real_number(name: str, value, allow_inf: bool = False) -> float:
    """``value`` as a float when it is a real number (int, float, a NumPy scalar; not a
    bool, not a string), not NaN, and finite unless ``allow_inf`` (then ``+inf`` is
    allowed); else a ValueError naming ``name``."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r} "
                         f"({type(value).__name__})")
    value = float(value)
    if math.isnan(value):
        raise ValueError(f"{name} is NaN; it must be a real number")
    if math.isinf(value) and not (allow_inf and value > 0):
        raise ValueError(f"{name} = {value} is not allowed; it must be finite")
    return value


def positive(name, value, what) -> float:
    """``value`` as a float when it is a finite real number > 0, else a ValueError naming it
    and saying ``what`` it is."""
    value = real_number(name, value)
    if not value > 0:
        raise ValueError(f"{name} = {value:g} must be > 0 ({what})")
    return value



def whole_number(name: str, value, minimum: int, maximum: int | None = None, why: str = "") -> int:
    """``value`` as an int when it is a whole number in ``[minimum, maximum]`` (10.0 is
    10; 10.5, True and "10" are not), else a ValueError naming it and the range
    (``why``: a reason for the maximum, appended)."""
    try:
        ok = (isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
              and int(value) == value and value >= minimum
              and (maximum is None or value <= maximum))
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        span = f">= {minimum}" if maximum is None else f"in {minimum} .. {maximum}"
        raise ValueError(f"{name} = {value!r} must be a whole number {span}{why}")
    return int(value)


def bond_number(density_difference, R0, gamma, g=STANDARD_GRAVITY,
                name="density_difference") -> float:
    """Bond number ``Bo = drho g R0^2 / gamma`` (dimensionless) from the density difference
    ``drho`` [kg/m^3] (any sign), the radius ``R0`` [m], the surface tension ``gamma``
    [N/m] and the gravitational acceleration ``g`` [m/s^2] (> 0)."""
    drho = real_number(name, density_difference)
    R0, gamma, g = (positive(n, v, "a length, a tension and an acceleration")
                    for n, v in (("R0", R0), ("gamma", gamma), ("g", g)))
    return drho * g * R0 * R0 / gamma


def b_over_k_from_poisson(nu: float) -> float:
    """Ratio ``b / k = (1 - nu^2) / (4 (1 - 2 nu))`` of the paper, for ``-1 < nu < 0.5``."""
    nu = real_number("nu", nu)
    if not -1.0 < nu < 0.5:
        raise ValueError(f"Poisson ratio nu = {nu} must lie in (-1, 0.5); nu -> 0.5 means b = inf")
    return (1.0 - nu**2) / (4.0 * (1.0 - 2.0 * nu))


def rigidity_from_young(E: float, nu: float) -> float:
    """Rigidity ``K = 4 E / (3 (1 - nu^2))`` [Pa] from Young's modulus [Pa] and ``|nu| < 1``."""
    nu = real_number("nu", nu)
    if not -1.0 < nu < 1.0:
        raise ValueError(f"Poisson ratio nu = {nu} must lie in (-1, 1) for K = 4E / (3 (1 - nu^2))")
    return 4.0 * real_number("E", E) / (3.0 * (1.0 - nu**2))


@dataclass(frozen=True)
class Params:
    """Dimensionless material parameters ``(k, w, s, b)``.

    Parameters
    ----------
    k : float
        Rigidity ``K R0 / gamma`` (> 0).
    w : float
        Adhesion energy ``W / gamma`` (0 < w < 2 s; any w > 0 with ``b = inf``, where the
        elastic cap alone holds it).
    s : float, default 1
        Surface tension (> 0); 1 in the paper's scaling.
    b : float or None, default None
        Bulk modulus of the gel network (>= 0, may be ``inf`` for an
        incompressible network, which forbids a fluid foot).  ``None`` means
        ``b = 3 k``, the paper's choice.
    s_gel, w_gel : float or None, default None
        Surface tension of the gel and its work of adhesion on the substrate
        (``None``: equal to ``s`` and ``w``, the paper's assumption).
    s_gf : float, default 0
        Interfacial tension between the gel and its own fluid (>= 0; ``None``: 0).  The split
        values need the meniscus transcription (:mod:`xec_nlp.transcribe.meniscus`).  The
        fluid meets the gel at ``cos(theta_gel) = (s_gel - s_gf) / s``, which must
        not exceed 1 (else a film would wet the whole cap: outside this model).
    bond : float, default 0
        Bond number ``Bo = drho g R0^2 / gamma`` of the gel (finite, any sign): the body's
        potential energy ``Bo * int z dV`` [gamma R0^2], ``z`` [R0] measured from the
        glass.  ``Bo > 0``: the sphere rests on the glass; ``Bo < 0``: it hangs under it
        (``z`` then points down, away from the glass).  0: no gravity (the paper's model).
    bond_fluid : float or None, default None
        Bond number of the expelled fluid (the foot), for a fluid of another density
        than the gel's (``None``: equal to ``bond``).
    """

    k: float
    w: float
    s: float = 1.0
    b: float | None = None
    s_gel: float | None = None
    w_gel: float | None = None
    s_gf: float = 0.0
    bond: float = 0.0
    bond_fluid: float | None = None

    def __post_init__(self):
        k = real_number("k", self.k)
        if k <= 0:
            raise ValueError(f"rigidity k = {k} must be > 0 (valid range 0 < k < inf)")
        s = real_number("s", self.s)
        if s <= 0:
            raise ValueError(f"surface tension s = {s} must be > 0")
        w = real_number("w", self.w)
        if w <= 0:
            raise ValueError(f"adhesion w = {w} must be > 0 (valid range 0 < w < 2 s = {2 * s})")
        b = DEFAULT_B_OVER_K * k if self.b is None else real_number("b", self.b, allow_inf=True)
        if w >= 2 * s and not math.isinf(b):
            raise ValueError(
                f"adhesion w = {w} must be < 2 s = {2 * s}: for w >= 2 s the free fluid "
                "wets completely (cos(theta) = w/s - 1 >= 1) and spreads without bound, "
                "so there is no equilibrium (with b = inf, no fluid leaves the gel and its "
                "elasticity holds the cap: TEA allows any w > 0)"
            )
        if self.b is None and math.isinf(b):
            raise ValueError(f"b = {DEFAULT_B_OVER_K:g} k overflows at k = {k:g}: give b yourself "
                             "(b = inf for an incompressible network)")
        if b < 0:
            raise ValueError(f"bulk modulus b = {b} must be >= 0 (inf allowed: no foot)")
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "w", w)
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "b", b)
        s_gel = s if self.s_gel is None else real_number("s_gel", self.s_gel)
        w_gel = w if self.w_gel is None else real_number("w_gel", self.w_gel)
        s_gf = 0.0 if self.s_gf is None else real_number("s_gf", self.s_gf)
        if s_gel <= 0:
            raise ValueError(f"gel surface tension s_gel = {s_gel} must be > 0")
        if w_gel <= 0:
            # no upper bound: for a liquid w >= 2 s means complete wetting, but the gel is
            # elastic and its Hertz energy holds the cap at any w_gel (a minimum exists for
            # every k > 0; the meniscus shooting and a zone NLP agree at w_gel = 1.95 with
            # s_gel = 0.8)
            raise ValueError(f"gel adhesion w_gel = {w_gel} must be > 0")
        if s_gf < 0:
            raise ValueError(f"gel-fluid tension s_gf = {s_gf} must be >= 0")
        if s_gel - s_gf > s + 1e-15:
            raise ValueError(
                f"s_gel - s_gf = {s_gel - s_gf:g} > s = {s:g}: the fluid would spread over the "
                "whole cap as a film (cos theta_gel > 1), which this model does not describe")
        object.__setattr__(self, "s_gel", s_gel)
        object.__setattr__(self, "w_gel", w_gel)
        object.__setattr__(self, "s_gf", s_gf)
        bond = real_number("bond", self.bond)
        bond_fluid = bond if self.bond_fluid is None else real_number("bond_fluid", self.bond_fluid)
        object.__setattr__(self, "bond", bond)
        object.__setattr__(self, "bond_fluid", bond_fluid)

    @property
    def gravity(self) -> bool:
        """True when gravity acts (``bond`` or ``bond_fluid`` not 0)."""
        return self.bond != 0.0 or self.bond_fluid != 0.0

    @property
    def split(self) -> bool:
        """True when the gel's surface values differ from the fluid's (or ``s_gf > 0``)."""
        return self.s_gel != self.s or self.w_gel != self.w or self.s_gf != 0.0

    @property
    def gel_angle(self) -> float:
        """Angle [rad] at which the fluid meets the gel, ``cos = (s_gel - s_gf) / s``."""
        return math.acos(min(1.0, (self.s_gel - self.s_gf) / self.s))

    @property
    def incompressible(self) -> bool:
        """True when ``b = inf``: no fluid can leave the network (the TEA model)."""
        return math.isinf(self.b)

    @property
    def young_angle(self) -> float:
        """Young–Dupré contact angle of the free fluid [rad], ``cos = w/s - 1`` (0 where
        ``w >= 2 s``: complete wetting, possible only without a foot, ``b = inf``)."""
        return math.acos(min(self.w / self.s - 1.0, 1.0))

    def as_vector(self) -> list[float]:
        """``[k, w, s, b]``: the order of the NLP parameter vector ``p``."""
        return [self.k, self.w, self.s, self.b]

    @classmethod
    def from_physical(cls, *, R0, gamma, W, K=None, E=None, nu=None, B=None, gamma_gel=None,
                      W_gel=None, gamma_gf=0.0, density_difference=0.0,
                      density_difference_fluid=None, g=STANDARD_GRAVITY) -> "Params":
        """Build dimensionless parameters from physical ones (SI units).

        Parameters
        ----------
        R0 : float
            Undeformed sphere radius [m].
        gamma : float
            Surface tension [N/m].
        W : float
            Adhesion energy (work of adhesion) [N/m].
        K : float, optional
            Rigidity [Pa].  Give either ``K`` or ``E`` (with ``nu``).
        E : float, optional
            Young's modulus [Pa]; ``K = 4 E / (3 (1 - nu^2))``.
        nu : float, optional
            Poisson ratio; sets ``B`` by the paper's formula when ``B`` is not given.
        B : float, optional
            Bulk modulus [Pa]; default from ``nu``, else ``3 K``.
        gamma_gel, W_gel, gamma_gf : float, optional
            Gel surface tension, gel work of adhesion and gel-fluid tension [N/m]
            (default: ``gamma``, ``W`` and 0).
        density_difference : float, default 0
            Density of the gel minus that of the medium around it [kg/m^3]; gives
            ``bond = drho g R0^2 / gamma`` (:func:`bond_number`).  Negative for a sphere
            hanging under the glass (or lighter than its medium and pressed up against it).
        density_difference_fluid : float, optional
            The same for the expelled fluid [kg/m^3] (default: ``density_difference``).
        g : float, default 9.80665
            Gravitational acceleration [m/s^2].
        """
        R0 = real_number("R0", R0)
        gamma = real_number("gamma", gamma)
        W = real_number("W", W)
        for name, v in (("R0", R0), ("gamma", gamma), ("W", W)):
            if v <= 0:
                raise ValueError(f"{name} = {v} must be > 0")
        if (K is None) == (E is None):
            raise ValueError("give exactly one of K (rigidity, Pa) or E (Young's modulus, Pa)")
        if E is not None:
            if nu is None:
                raise ValueError("E needs nu: K = 4 E / (3 (1 - nu^2))")
            E = real_number("E", E)
            if E <= 0:
                raise ValueError(f"E = {E} must be > 0")
            K = rigidity_from_young(E, nu)
        K = real_number("K", K)
        if K <= 0:
            raise ValueError(f"K = {K} must be > 0")
        if B is None:
            B = K * (b_over_k_from_poisson(nu) if nu is not None else DEFAULT_B_OVER_K)
        kappa = gamma / R0
        return cls(k=K / kappa, w=W / gamma, s=1.0, b=real_number("B", B, allow_inf=True) / kappa,
                   s_gel=None if gamma_gel is None else real_number("gamma_gel", gamma_gel) / gamma,
                   w_gel=None if W_gel is None else real_number("W_gel", W_gel) / gamma,
                   s_gf=real_number("gamma_gf", gamma_gf) / gamma,
                   bond=bond_number(density_difference, R0, gamma, g, "density_difference"),
                   bond_fluid=None if density_difference_fluid is None else
                   bond_number(density_difference_fluid, R0, gamma, g, "density_difference_fluid"))


@dataclass(frozen=True)
class Units:
    """Physical units for converting dimensionless results back.

    ``length`` is ``R0`` [m], ``energy`` is ``gamma R0^2`` [J] and ``pressure`` is
    ``gamma / R0`` [Pa].
    """

    R0: float
    gamma: float

    def __post_init__(self):
        for name in ("R0", "gamma"):
            v = real_number(name, getattr(self, name))
            if v <= 0:
                raise ValueError(f"{name} = {v} must be > 0")

    @property
    def length(self) -> float:
        return self.R0

    @property
    def energy(self) -> float:
        return self.gamma * self.R0**2

    @property
    def pressure(self) -> float:
        return self.gamma / self.R0

    @property
    def volume(self) -> float:
        return self.R0**3
