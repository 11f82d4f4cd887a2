"""Geometry of a spherical cap and of an axisymmetric polyline profile.

Room: *model* (geometry).  Every function here is plain arithmetic, so it accepts
NumPy arrays and CasADi expressions alike (no IPOPT, no energies).

All lengths are in units of the undeformed sphere radius ``R0``.  A profile is
a polyline ``(rho_i, z_i)``, ``i = 0 .. n``, from the contact line
``(rho_0, 0)`` to the top of the cap ``(0, h)``; revolving it about the z axis
gives the free surface of the adhered sphere.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

SPHERE_VOLUME = 4.0 * math.pi / 3.0  # volume of the undeformed unit sphere
SPHERE_AREA = 4.0 * math.pi


# --- spherical cap (h = cap height, R = cap radius) -------------------------

def cap_contact_radius_sq(h, R):
    """Squared contact radius ``a^2 = 2 R h - h^2`` of the cap on the substrate."""
    return 2.0 * R * h - h * h


def cap_volume(h, R):
    """Volume ``pi h^2 (3 R - h) / 3`` of the cap."""
    return math.pi * h * h * (3.0 * R - h) / 3.0


def cap_moment(h, R):
    """First moment ``int z dV = pi h^3 (4 R - h) / 12`` [R0^4] of the cap (base on the
    glass, ``z`` up from it): its volume times its centroid's height."""
    return math.pi * h * h * h * (4.0 * R - h) / 12.0


def ball_moment_below(h, R, z_top):
    """First moment ``int z dV`` [R0^4] of the cap's ball (centre at ``h - R``) between
    ``z = 0`` and ``z = z_top``: ``pi [a^2 z^2 / 2 + 2 c z^3 / 3 - z^4 / 4]``, ``c = h - R``,
    ``a^2 = R^2 - c^2``; ``z_top = h`` gives :func:`cap_moment`."""
    c = h - R
    return math.pi * z_top * z_top * ((2.0 * R * h - h * h) / 2.0 + z_top * (2.0 * c / 3.0
                                                                            - z_top / 4.0))


def cap_lateral_area(h, R):
    """Curved area ``2 pi R h`` of the cap."""
    return 2.0 * math.pi * R * h


def cap_center_height(h, R):
    """Height ``h - R`` of the cap's sphere centre ``X0`` above the substrate."""
    return h - R


def tea_radius(h):
    """Cap radius with the undeformed volume: ``R = 4 / (3 h^2) + h / 3``."""
    return 4.0 / (3.0 * h * h) + h / 3.0


def macro_contact_angle(h, R):
    """Angle [rad] at which the cap's sphere meets the substrate (pi for a tangent sphere).

    ``atan2(a, R - h)`` with ``a^2 = 2 R h - h^2``: the same as ``acos((R - h) / R)``
    but well conditioned near 0 and pi, where acos amplifies rounding in ``h``.
    """
    return float(math.atan2(math.sqrt(max(2.0 * R * h - h * h, 0.0)), R - h))


def cap_profile(h, R, n):
    """``n + 1`` points of the cap outline, equally spaced in arclength.

    Returns an array ``(n + 1, 2)`` of ``(rho, z)`` from the cap's contact line
    to its top ``(0, h)``.
    """
    theta = macro_contact_angle(h, R)
    phi = np.linspace(theta, 0.0, n + 1)  # polar angle measured from the top
    c = h - R
    return np.column_stack([R * np.sin(phi), c + R * np.cos(phi)])


# --- polyline profile -------------------------------------------------------

def _symbolic(x):
    return isinstance(x, (ca.SX, ca.MX, ca.DM))


def _sqrt(x):
    return ca.sqrt(x) if _symbolic(x) else np.sqrt(x)


def _cat(*parts):
    if any(_symbolic(p) for p in parts):
        return ca.vertcat(*parts)
    return np.concatenate([np.atleast_1d(np.asarray(p, dtype=float)) for p in parts])


def segment_lengths_sq(rho, z):
    """Squared lengths of the ``n`` segments of a polyline."""
    drho = rho[1:] - rho[:-1]
    dz = z[1:] - z[:-1]
    return drho * drho + dz * dz


def frustum_volumes(rho, z):
    """Volumes of revolution of the ``n`` segments (cone frustums), over pi.

    Positive when z increases along the profile.
    """
    r0, r1 = rho[:-1], rho[1:]
    return (z[1:] - z[:-1]) * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0


def frustum_moments(rho, z):
    """First moments ``int z dV`` of the ``n`` cone frustums of the segments, over pi:
    ``dz [z0 (3 r0^2 + 2 r0 r1 + r1^2) + z1 (r0^2 + 2 r0 r1 + 3 r1^2)] / 12``."""
    r0, r1 = rho[:-1], rho[1:]
    z0, z1 = z[:-1], z[1:]
    cross = 2.0 * r0 * r1
    return (z1 - z0) * (z0 * (3.0 * r0 * r0 + cross + r1 * r1)
                        + z1 * (r0 * r0 + cross + 3.0 * r1 * r1)) / 12.0


def vertex_curvatures(rho, z, end="axis"):
    """Menger curvature at every vertex ``0 .. n`` of the profile.

    The curvature of the circle through vertices ``i - 1, i, i + 1``, positive
    where the profile turns towards the liquid (convex, like a sphere).  It is
    exact for points on a circle, whatever their spacing.  At the contact
    vertex the value of vertex 1 is used; at the last vertex, with
    ``end="axis"`` (a profile ending on the axis) the profile's mirror image
    across the axis supplies the missing neighbour, with ``end="free"`` (a
    meniscus ending on the cap) the value of vertex ``n - 1`` is used.
    """
    drho = rho[1:] - rho[:-1]
    dz = z[1:] - z[:-1]
    seg = _sqrt(drho * drho + dz * dz)
    cross = drho[:-1] * dz[1:] - dz[:-1] * drho[1:]
    span = _sqrt((drho[:-1] + drho[1:]) ** 2 + (dz[:-1] + dz[1:]) ** 2)
    inner = 2.0 * cross / (seg[:-1] * seg[1:] * span)
    top = 2.0 * dz[-1] / seg[-1] ** 2 if end == "axis" else inner[-1]
    return _cat(inner[0], inner, top)


def _segment_terms(rho, z, end="axis"):
    drho = rho[1:] - rho[:-1]
    dz = z[1:] - z[:-1]
    seg_sq = drho * drho + dz * dz
    kappa_v = vertex_curvatures(rho, z, end)
    kappa = 0.5 * (kappa_v[:-1] + kappa_v[1:])
    return dz, seg_sq, _sqrt(seg_sq), kappa, 0.5 * (rho[:-1] + rho[1:])


def corrected_area_terms(rho, z, end="axis"):
    """Per-segment area of revolution over ``2 pi``, to fourth order.

    Each segment stands for the circular arc through its ends with the mean
    curvature ``kappa`` of its two vertices: its area is
    ``2 pi [l rho_mid (1 + kappa^2 l^2 / 24) + kappa l^2 dz / 12]``.  The plain
    frustum area (the first term alone) is only second order.  ``end``: see
    :func:`vertex_curvatures`.
    """
    dz, seg_sq, seg, kappa, rho_mid = _segment_terms(rho, z, end)
    return seg * rho_mid * (1.0 + kappa * kappa * seg_sq / 24.0) + kappa * seg_sq * dz / 12.0


def corrected_volume_terms(rho, z, end="axis"):
    """Per-segment volume of revolution over ``pi``, to fourth order: the cone
    frustum plus the lens between chord and arc, ``kappa l^3 rho_mid / 6``."""
    dz, seg_sq, seg, kappa, rho_mid = _segment_terms(rho, z, end)
    return frustum_volumes(rho, z) + kappa * seg_sq * seg * rho_mid / 6.0


def corrected_moment_terms(rho, z, end="axis"):
    """Per-segment first moment ``int z dV`` over ``pi``, to fourth order: the cone
    frustum's (:func:`frustum_moments`) plus the lens between chord and arc of
    :func:`corrected_volume_terms`, ``kappa l^3 rho_mid z_mid / 6`` (its volume at the
    chord's middle; the lens's centroid lies ``O(kappa l^2)`` off it, an ``O(l^5)``
    term per segment).  A profile lying on a sphere has its ball's moment to ``O(l^4)``."""
    dz, seg_sq, seg, kappa, rho_mid = _segment_terms(rho, z, end)
    z_mid = 0.5 * (z[:-1] + z[1:])
    return frustum_moments(rho, z) + kappa * seg_sq * seg * rho_mid * z_mid / 6.0


def profile_area(rho, z):
    """Area of the surface of revolution of the profile (curvature-corrected)."""
    return 2.0 * math.pi * float(np.sum(corrected_area_terms(rho, z)))


def profile_volume(rho, z):
    """Volume enclosed by the profile's surface of revolution and the substrate
    (curvature-corrected)."""
    return math.pi * float(np.sum(corrected_volume_terms(rho, z)))


def profile_moment(rho, z):
    """First moment ``int z dV`` [R0^4] of the body the profile encloses (curvature-corrected)."""
    return math.pi * float(np.sum(corrected_moment_terms(rho, z)))


def largest_turn(profile) -> float:
    """The largest angle [rad] by which a polyline profile ``(n + 1, 2)`` turns at
    a vertex (NumPy).  A smooth free surface on a mesh of >= 8 segments turns by
    well under 90 degrees at every vertex; a turn beyond it is a fold (the
    profile doubles back on itself), which the curvature-corrected sums price
    wrongly, so a folded state is an artefact of the mesh, not an equilibrium."""
    d = np.diff(np.asarray(profile, dtype=float), axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    ok = (lengths[1:] > 0) & (lengths[:-1] > 0)
    if not ok.any():
        return 0.0
    cos = np.sum(d[1:] * d[:-1], axis=1)[ok] / (lengths[1:] * lengths[:-1])[ok]
    return float(np.arccos(np.clip(cos, -1.0, 1.0)).max())
