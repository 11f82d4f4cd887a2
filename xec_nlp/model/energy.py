"""The four energy terms of the XEC model, as functions of geometry.

Room: *model* (energy).  Each term is a plain expression (NumPy or CasADi) in units of
``gamma R0^2`` (with ``s = 1``); none of them knows how the geometry is
discretised or solved.  A new physical term (say a large-deformation elastic
energy) is one more function here and one :class:`xec_nlp.model.terms.Term`.

=============  ==========================================  ==================
term           expression                                  paper
=============  ==========================================  ==================
``hertz``      ``k / 15 * a^5``                            ``K a^5 / 15 R0^2``
``bulk``       ``b / (2 V0) * dV^2``, ``V0 = 4 pi / 3``    ``B dV^2 / 2 V0``
``surface``    ``s * (A_free + pi rho0^2 - 4 pi)``         ``U_st``
``adhesion``   ``-w * pi * rho0^2``                        ``U_ad``
=============  ==========================================  ==================

:func:`sneddon` is an alternative to ``hertz`` for large contact radii (not
the paper's; ``XECModel(elastic="sneddon")``).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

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


#: Gauss-Legendre nodes of :func:`sneddon` (its integrand is analytic in
#: ``u = artanh a``; 24 nodes agree with 400 to 1e-13 up to a = 1 - 1e-6)
SNEDDON_NODES = 24
_GL_X, _GL_W = np.polynomial.legendre.leggauss(SNEDDON_NODES)


def _sneddon_load(u):
    """Sneddon's dimensionless load ``(1 + t^2) artanh t - t`` at ``t = tanh u``,
    by its series where the difference cancels (``u < 0.05``, error < 1e-12)."""
    t = ca.tanh(u)
    series = u**3 * (4.0 / 3.0 + u**2 * (-4.0 / 5.0 + u**2 * (136.0 / 315.0 - 124.0 / 567.0 * u**2)))
    return ca.if_else(u < 0.05, series, (1.0 + t * t) * u - t)


def sneddon(k, a):
    """Elastic energy of a sphere pressed on a rigid flat to contact radius ``a``
    [R0], with the exact spherical profile in place of Hertz's paraboloid.

    Sneddon's solution for a sphere of radius R0 on an elastic half-space
    (I. N. Sneddon, Int. J. Eng. Sci. 3, 47-57 (1965)), the form Maugis used to
    extend JKR to large contact radii (D. Maugis, J. Adhesion Sci. Technol. 9,
    1439-1444 (1995)): with ``L = ln((1 + a)/(1 - a))``, load
    ``P = E*/2 [(1 + a^2) L - 2 a]`` and approach ``delta = a L / 2``, and the
    elastic energy is ``int P d delta``.  It is normalised here so that it
    reduces to the paper's ``k a^5 / 15`` (:func:`hertz`) at small ``a``:

        U = k/8 * int_0^artanh(a) [(1 + T^2) u - T] [(1 - T^2) u + T] du,
        T = tanh u,

    ``= k a^5 / 15 (1 + 16 a^2 / 21 + O(a^4))`` (1 % above Hertz at a = 0.11,
    10 % at a = 0.34).  Defined for ``0 <= a < 1`` only: it diverges (as
    ``ln^2``) when the contact radius reaches the sphere's radius, so a model
    using it bounds ``a < 1`` (:attr:`xec_nlp.model.terms.SNEDDON` declares it).  A
    half-space solution, it says nothing reliable once ``a`` nears R0 either;
    it is a test of how much the paraboloid approximation matters, not a
    finite-strain law.  CasADi expression (SX or MX) in ``k`` and ``a``.
    """
    upper = ca.atanh(a)
    total = 0.0
    for x, weight in zip(_GL_X, _GL_W):
        u = 0.5 * upper * (x + 1.0)
        t = ca.tanh(u)
        total += weight * _sneddon_load(u) * ((1.0 - t * t) * u + t)
    return k / 8.0 * 0.5 * upper * total
