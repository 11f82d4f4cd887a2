"""The model's limits in closed form: the soft drop, JKR, and the stiff sphere's fluid ring.

Room: *model* (limits).  Plain arithmetic in the model's units (lengths in R0,
energies in gamma R0^2, ``s`` the surface tension); the tests check the solvers
against these, and the docs' "Limits and checks" page derives them.

* ``k -> 0``: the Young–Dupré drop, :func:`young_dupre_height`.
* ``k -> inf`` with ``b = inf`` (TEA): JKR at zero load, :func:`jkr_contact_radius`,
  :func:`jkr_energy`.
* ``k -> inf`` with ``b / k`` finite (the paper's ``b = 3k``): the cap stays nearly
  rigid but a thin ring of fluid spreads around its contact, :func:`stiff_ring`; its
  energy falls like ``k^(-1/3)``, far slower than JKR's ``k^(-2/3)``, so it dominates.
"""

from __future__ import annotations

import math

from .geometry import SPHERE_VOLUME


def young_dupre_height(w, s=1.0) -> float:
    """Cap height of the free drop of volume ``4 pi / 3`` at Young's angle (``k -> 0``):
    ``((8 - 4 w/s) / (1 + w/s))^(1/3)``."""
    r = w / s
    return ((8.0 - 4.0 * r) / (1.0 + r)) ** (1.0 / 3.0)


def jkr_contact_radius(k, w) -> float:
    """JKR's zero-load contact radius ``a = (6 pi w / k)^(1/3)``: the minimum of
    ``k a^5 / 15 - pi w a^2``."""
    return (6.0 * math.pi * w / k) ** (1.0 / 3.0)


def jkr_energy(k, w) -> float:
    """JKR's energy at zero load, ``k a^5 / 15 - pi w a^2 = -0.6 pi w a^2``."""
    a = jkr_contact_radius(k, w)
    return -0.6 * math.pi * w * a * a


def stiff_ring(k, w, b) -> dict:
    """Leading order of the stiff sphere with a compressible network (``k, b -> inf``):
    ``{"foot_volume", "contact_radius", "energy"}`` of the fluid ring and the whole.

    Near the contact the gap between a nearly rigid sphere and the glass is ``r^2 / 2``,
    so a ring of fluid reaching out to ``rho0`` holds ``dV = pi rho0^4 / 4`` (for
    ``rho0 >> a``); it wets the glass under it in place of the sphere's surface, so
    the surface terms change by ``-w pi rho0^2`` to leading order (the meniscus is
    short), and the network pays ``b dV^2 / (2 V0)``.  In ``dV``:

        E(dV) = -2 w sqrt(pi dV) + b dV^2 / (2 V0),

    minimised at ``dV* = (w sqrt(pi) V0 / b)^(2/3)``, where ``E* = -(3/2) w sqrt(pi dV*)``
    and ``rho0* = (4 dV* / pi)^(1/4)``.  At ``b = 3k``: ``dV* ~ k^(-2/3)``,
    ``rho0* ~ k^(-1/6)`` and ``E* ~ k^(-1/3)``, against JKR's ``k^(-2/3)``.  The
    energy returned adds the cap's own JKR energy (of the next order).  The next
    corrections are of relative order ``rho0*`` (the ring's width against the
    sphere's radius): at ``b = 3k``, ``1 - dV / dV*`` is about ``0.36 rho0*`` from
    ``k = 1e2`` to ``1e7`` (``scripts/reports/stiff_ring.py``).
    """
    dv = (w * math.sqrt(math.pi) * SPHERE_VOLUME / b) ** (2.0 / 3.0)
    return {"foot_volume": dv, "contact_radius": (4.0 * dv / math.pi) ** 0.25,
            "energy": -1.5 * w * math.sqrt(math.pi * dv) + jkr_energy(k, w)}
