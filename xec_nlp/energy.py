"""The four energy terms of the XEC model, as functions of geometry.

Room: *energy*.  Each term is a plain expression (NumPy or CasADi) in units of
``gamma R0^2`` (with ``s = 1``); none of them knows how the geometry is
discretised or solved.  A new physical term (say a large-deformation elastic
energy) is one more function here and one switch in :mod:`xec_nlp.problems`.

=============  ==========================================  ==================
term           expression                                  paper
=============  ==========================================  ==================
``hertz``      ``k / 15 * a^5``                            ``K a^5 / 15 R0^2``
``bulk``       ``b / (2 V0) * dV^2``, ``V0 = 4 pi / 3``    ``B dV^2 / 2 V0``
``surface``    ``s * (A_free + pi rho0^2 - 4 pi)``         ``U_st``
``adhesion``   ``-w * pi * rho0^2``                        ``U_ad``
=============  ==========================================  ==================
"""

from __future__ import annotations

import math

from .geometry import SPHERE_AREA, SPHERE_VOLUME

TERMS = ("hertz", "bulk", "surface", "adhesion")


def hertz(k, a):
    """Elastic energy of flattening the sphere into a cap of contact radius ``a``.

    A polynomial in ``a``: defined and smooth for every iterate, where the
    paper's ``(2 R h - h^2)^{5/2}`` is NaN once ``h > 2 R``.
    """
    return k / 15.0 * a**5


def bulk(b, foot_volume):
    """Elastic energy of compressing the network to expel ``foot_volume`` of fluid."""
    return b / (2.0 * SPHERE_VOLUME) * foot_volume**2


def surface(s, free_area, contact_radius_sq):
    """Surface energy of the free surface plus the wetted disc, minus the sphere's."""
    return s * (free_area + math.pi * contact_radius_sq - SPHERE_AREA)


def adhesion(w, contact_radius_sq):
    """Adhesion energy released over the whole wetted disc."""
    return -w * math.pi * contact_radius_sq
