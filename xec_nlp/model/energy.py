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
``gravity``    ``Bo M_cap + Bo_f (M - M_cap)``             (not the paper's)
=============  ==========================================  ==================

``gravity`` is the body's potential energy (:func:`gravity`), zero in the paper's
model (``Bo = 0``); a model has it only when a solve asks for ``Bo != 0``.

:func:`sneddon` is an alternative to ``hertz`` for large contact radii (not
the paper's; ``XECModel(elastic="sneddon")``): the same zero-load energy with
the exact sphere's load.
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


def gravity(bond, bond_fluid, moment, cap_moment):
    """Potential energy of the body in gravity [gamma R0^2]: ``Bo`` times the gel cap's
    first moment ``M_cap = int_cap z dV`` plus ``Bo_f`` times the foot's, ``M - M_cap``
    (``M`` the whole body's, [R0^4]; ``z`` up from the glass).  ``Bo = drho g R0^2 /
    gamma`` (see :class:`xec_nlp.model.params.Params`); with ``Bo_f = Bo`` it is ``Bo M``."""
    return bond * cap_moment + bond_fluid * (moment - cap_moment)


#: Gauss-Legendre nodes of :func:`sneddon` (its integrand is analytic in ``u = artanh a``;
#: 32 nodes agree with an adaptive quadrature of the load to 4e-15 up to a = 1 - 1e-6)
SNEDDON_NODES = 32
_GL_X, _GL_W = np.polynomial.legendre.leggauss(SNEDDON_NODES)
#: the largest contact radius [R0] the Sneddon law is evaluated at (a model bounds ``a``
#: there): the law is a sphere's, defined for ``a < R0``; its slope grows like ``ln^2``
#: towards ``a = R0`` but is finite here, so IPOPT meets this bound cleanly
SNEDDON_A_MAX = 1.0 - 1e-6


def _sneddon_load(u):
    """Sneddon's dimensionless load ``(1 + t^2) artanh t - t`` at ``t = tanh u``,
    by its series where the difference cancels (``u < 0.05``, error < 1e-12)."""
    t = ca.tanh(u)
    series = u**3 * (4.0 / 3.0 + u**2 * (-4.0 / 5.0 + u**2 * (136.0 / 315.0 - 124.0 / 567.0 * u**2)))
    return ca.if_else(u < 0.05, series, (1.0 + t * t) * u - t)


def sneddon(k, a):
    """Elastic energy stored at zero load in a sphere of radius R0 in contact over a
    radius ``a`` [R0], with the exact spherical profile in place of Hertz's paraboloid.

    Sneddon's load for a sphere on an elastic half-space (I. N. Sneddon, Int. J.
    Eng. Sci. 3, 47-57 (1965)) is ``P = E*/2 [(1 + a^2) L - 2 a]``, ``L = ln((1 +
    a)/(1 - a))``.  As for :func:`hertz` (JKR's construction: load to contact radius
    ``a``, then unload at fixed ``a`` with the flat punch's stiffness ``2 E* a``),
    the energy a free sphere stores is ``int P d delta - P^2 / (4 E* a)``, whose
    derivative is ``P^2 / (4 E* a^2)`` since ``dP/d delta = 2 E* a``.  This is the
    Maugis large-radius form of JKR (D. Maugis, J. Adhesion Sci. Technol. 9,
    1439-1444 (1995)).  With ``E* = 3 k / 4`` (``K = 4 E*/3``), in ``u = artanh a'``:

        U = 3k/16 * int_0^artanh(a) [(1 + T^2) u - T]^2 (1 - T^2) / T^2 du,
        T = tanh u,

    ``= k a^5 / 15 (1 + 4 a^2 / 7 + O(a^4))``, and finite at ``a = R0``
    (``0.26812 k``), where its slope diverges like ``ln^2``.  The loaded work
    ``int P d delta``, whose series is ``k a^5 / 15 (1 + 16 a^2 / 21)`` once
    normalised like this, is the energy of a sphere held down by ``P``, not of one
    that merely adheres.  Defined for ``0 <= a < 1``; a model using it bounds ``a``
    at :data:`SNEDDON_A_MAX` (:attr:`xec_nlp.model.terms.SNEDDON` declares it).  A
    half-space solution: once ``a`` nears R0 it says nothing reliable about a finite
    elastic sphere (see the docs, "Extending the model").  CasADi expression (SX or MX)
    in ``k`` and ``a``.
    """
    upper = ca.atanh(a)
    total = 0.0
    for x, weight in zip(_GL_X, _GL_W):
        u = 0.5 * upper * (x + 1.0)
        t = ca.tanh(u)
        load = _sneddon_load(u)
        total += weight * load * load * (1.0 - t * t) / (t * t)
    return 3.0 * k / 16.0 * 0.5 * upper * total
