"""Starting points of the XEC NLP and solutions moved between meshes.

Room: *transcription* (starts and mesh sequencing).  Reads a :class:`~xec_nlp.transcribe.nlp.Layout`
only: no symbols, no IPOPT.  The cold path of :class:`~xec_nlp.solve.xec_model.XECModel`
starts from :func:`xec_guess_from_cap` (the TEA cap laid out on a mesh) and
climbs to finer meshes with :func:`xec_transfer`.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import geometry
from .nlp import Layout


def pack_xec(layout: Layout, rho, z, h, R, a, dV) -> np.ndarray:
    """The XEC decision vector of a profile ``(rho, z)`` (vertices 0 .. n) and the cap."""
    x = np.zeros(layout.nx)
    x[layout.blocks["rho"]] = rho[:-1]
    x[layout.blocks["z"]] = z[1:-1]
    for name, value in (("h", h), ("R", R), ("a", a), ("dV", dV)):
        x[layout.blocks[name]] = value
    return x


def node_positions(fractions) -> np.ndarray:
    """Arc-length positions (0 .. 1) of the vertices of a mesh with these segment fractions."""
    return np.concatenate([[0.0], np.cumsum(fractions)])


def lay_on_sphere(rho, z, h, R):
    """Push vertices that lie inside the cap's sphere radially onto it."""
    c = h - R
    r = np.hypot(rho, z - c)
    scale = np.maximum(R / np.maximum(r, 1e-300), 1.0)
    scale[-1] = 1.0
    rho, z = rho * scale, c + (z - c) * scale
    z[0], z[-1], rho[-1] = 0.0, h, 0.0
    return rho, np.maximum.accumulate(np.clip(z, 0.0, h))


def xec_guess_from_cap(layout: Layout, h: float, R: float) -> np.ndarray:
    """Initial XEC vector: the profile laid on the cap ``(h, R)`` at the mesh
    fractions, no foot."""
    phi = geometry.macro_contact_angle(h, R) * (1.0 - node_positions(layout.fractions))
    c = h - R
    rho, z = lay_on_sphere(R * np.sin(phi), c + R * np.cos(phi), h, R)
    a = math.sqrt(max(geometry.cap_contact_radius_sq(h, R), 0.0))
    return pack_xec(layout, rho, z, h, R, a, 0.0)


def xec_transfer(coarse: Layout, x_coarse, lam_g_coarse, fine: Layout):
    """Map a solution of one XEC mesh onto another (mesh sequencing).

    Vertices are interpolated along the profile at the fine mesh's node
    positions and laid back onto the cap where interpolation cut inside it.
    Multipliers of the scalar constraints carry over; exclusion multipliers
    (forces per vertex) are interpolated and rescaled by the segment count.

    Returns
    -------
    x0, lam_g0 : numpy.ndarray
        Primal and constraint-multiplier guesses for ``fine``.
    """
    x_coarse = np.asarray(x_coarse, dtype=float).ravel()
    lam_g_coarse = np.asarray(lam_g_coarse, dtype=float).ravel()
    prof = coarse.profile(x_coarse)
    s_c, s_f = node_positions(coarse.fractions), node_positions(fine.fractions)
    h, R, a, dV = (coarse.scalar(x_coarse, name) for name in ("h", "R", "a", "dV"))
    rho, z = lay_on_sphere(np.interp(s_f, s_c, prof[:, 0]), np.interp(s_f, s_c, prof[:, 1]), h, R)
    x0 = pack_xec(fine, rho, z, h, R, a, dV)
    lam = np.zeros(fine.ng)
    for name in ("volume", "foot", "cap"):
        lam[fine.g_blocks[name]] = lam_g_coarse[coarse.g_blocks[name]]
    ex_c = lam_g_coarse[coarse.g_blocks["exclusion"]]
    lam[fine.g_blocks["exclusion"]] = np.interp(s_f[:-1], s_c[:-1], ex_c) * coarse.n / fine.n
    return x0, lam
