"""The Hessian of the profile sums from one compiled per-segment kernel.

Room: *transcription* (derivatives of the full profile).  Knows the profile's
vertex layout and CasADi; never calls IPOPT.

The free-surface area and the volume of the XEC profile are sums over segments
(:func:`geometry.corrected_area_terms`, :func:`geometry.corrected_volume_terms`),
and segment ``i`` depends only on vertices ``i - 1 .. i + 2`` (its two ends and
the neighbours that set their Menger curvatures).  Their part of the
Lagrangian Hessian, ``c_area Hess(area_i) + c_volume Hess(volume_i)`` summed
over the segments, is therefore a sum of 8 x 8 blocks.  One symbolic kernel
per kind of segment (``"first"`` and ``"last"``, with 3 vertices, and
``"interior"``, with 4) gives that block; it does not depend on ``n``, so its C
code is generated and compiled once per machine (cached under
:func:`xec_nlp.cache.cache_dir` by a hash of the source) and mapped over the
segments; a constant sparse matrix scatters the blocks into the Hessian's
nonzeros.  The kernels are the same expressions as the whole-profile sums
(they call the same geometry functions on a 3- or 4-vertex polyline), so the
two Hessians agree to rounding.

A model with gravity adds the body's first moment
(:func:`geometry.corrected_moment_terms`, weighed by ``d f / d moment``, a function
of the Bond numbers in ``p``) to the same sums: its kernels take a third
coefficient, ``c_moment`` (:func:`segment_kernel` with ``moment=True``), and are
compiled apart, so the models without gravity keep theirs, unchanged.

Where no C compiler works, :func:`compiled_kernels` returns ``None`` and the
caller keeps the whole-profile SX Hessian.  ``XEC_NLP_HESSIAN=sx`` forces that
path, ``XEC_NLP_CC`` names the compiler.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading

import casadi as ca
import numpy as np

from ..cache import cache_dir
from ..model import geometry
from ..model.geometry import SPHERE_VOLUME

log = logging.getLogger("xec_nlp")

#: kind of segment -> (vertices of its polyline, index of the segment in it)
KINDS = {"first": (3, 0), "interior": (4, 1), "last": (3, 1)}
HESSIAN_MODES = ("auto", "compiled", "sx")

_LOCK = threading.Lock()
_LOADED: dict = {}


def segment_kernel(kind: str, moment: bool = False) -> ca.Function:
    """``(v, c_area, c_volume) -> upper triangle of Hess_v(c_area area_j + c_volume volume_j)``.

    ``v`` holds the polyline's coordinates ``(rho_0, z_0, rho_1, z_1, ...)``; the
    output is a column of the upper triangle, row by row (:func:`triu_pairs`).
    ``moment``: a fourth input ``c_moment`` weighs the segment's first moment
    ``moment_j`` (:func:`geometry.corrected_moment_terms`) too (models with gravity).
    """
    nv, j = KINDS[kind]
    v = ca.SX.sym("v", 2 * nv)
    rho, z = v[0::2], v[1::2]
    c_area, c_volume = ca.SX.sym("c_area"), ca.SX.sym("c_volume")
    value = (c_area * geometry.corrected_area_terms(rho, z)[j]
             + c_volume * geometry.corrected_volume_terms(rho, z)[j])
    inputs = [v, c_area, c_volume]
    if moment:
        c_moment = ca.SX.sym("c_moment")
        value = value + c_moment * geometry.corrected_moment_terms(rho, z)[j]
        inputs.append(c_moment)
    hess = ca.densify(ca.hessian(value, v)[0])
    rows, cols = triu_pairs(2 * nv)
    out = ca.vertcat(*[hess[int(r), int(c)] for r, c in zip(rows, cols)])
    name = f"xec_segment_hessian_{'moment_' if moment else ''}{kind}"
    return ca.Function(name, inputs, [out])


def triu_pairs(m):
    """Row and column of each entry of an ``m x m`` upper triangle, in kernel output order."""
    return np.triu_indices(m)


def hessian_mode(requested: str = "auto") -> str:
    """The Hessian path asked for: ``requested``, unless ``XEC_NLP_HESSIAN`` overrides ``"auto"``."""
    if requested not in HESSIAN_MODES:
        raise ValueError(f"hessian = {requested!r} must be one of {HESSIAN_MODES}")
    if requested == "auto":
        env = os.environ.get("XEC_NLP_HESSIAN", "auto")
        if env not in HESSIAN_MODES:
            raise ValueError(f"XEC_NLP_HESSIAN = {env!r} must be one of {HESSIAN_MODES}")
        return env
    return requested


def _compiler():
    return os.environ.get("XEC_NLP_CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


def compiled_kernels(moment: bool = False):
    """``{kind: casadi.Function}`` of the compiled kernels (``moment``: those with the
    first moment, for models with gravity), or ``None`` when no C compiler is found or
    compiling fails (said once in the ``xec_nlp`` log)."""
    key = "moment_kernels" if moment else "kernels"
    with _LOCK:
        if key in _LOADED:
            return _LOADED[key]
        _LOADED[key] = kernels = _build(moment)
        return kernels


def _build(moment=False):
    functions = {kind: segment_kernel(kind, moment) for kind in KINDS}
    stem = "xec_segment_kernels_moment" if moment else "xec_segment_kernels"
    gen = ca.CodeGenerator(f"{stem}.c", {"with_header": False})
    for f in functions.values():
        gen.add(f)
    source = gen.dump()
    tag = f"{ca.__version__}|{sys.platform}|{source}"
    key = hashlib.sha1(tag.encode()).hexdigest()[:16]
    folder = cache_dir()
    library = os.path.join(folder, f"{stem}-{key}.so")
    if not os.path.exists(library):
        cc = _compiler()
        if cc is None:
            log.info("no C compiler found: XEC Hessian from the whole-profile SX graph")
            return None
        try:
            os.makedirs(folder, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=folder) as tmp:
                c_file = os.path.join(tmp, "kernels.c")
                with open(c_file, "w") as fh:
                    fh.write(source)
                built = os.path.join(tmp, "kernels.so")
                done = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", built, c_file],
                                      capture_output=True, text=True, timeout=300)
                if done.returncode != 0:
                    raise RuntimeError(done.stderr.strip().splitlines()[-1:] or done.returncode)
                os.replace(built, library)     # atomic: other processes see all or nothing
        except (OSError, RuntimeError, subprocess.SubprocessError) as err:
            log.warning("compiling the segment kernels failed (%s): XEC Hessian from "
                        "the whole-profile SX graph", err)
            return None
    try:
        loaded = {kind: ca.external(f.name(), library) for kind, f in functions.items()}
    except RuntimeError as err:
        log.warning("loading %s failed (%s): XEC Hessian from the SX graph", library, err)
        return None
    log.info("XEC Hessian from the compiled segment kernels (%s)", library)
    return loaded


def _vertex_coordinates(layout, i, zero):
    """Indices in ``[x; 0]`` of vertex ``i``'s ``(rho, z)`` (``zero``: a fixed 0)."""
    n = layout.n
    rho = i if i < n else zero                       # the top vertex is on the axis
    if i == 0:
        z = zero                                     # the contact line is on the substrate
    elif i < n:
        z = layout.blocks["z"].start + i - 1
    else:
        z = layout.blocks["h"].start                 # the top vertex is at (0, h)
    return [rho, z]


def profile_hessian(layout, area_weight: ca.Function, volume_row: int, kernels) -> ca.Function:
    """``(x, p, lam_f, lam_g) -> upper triangle of the profile sums' Lagrangian Hessian``.

    The profile sums enter the Lagrangian as ``lam_f c(p) 2 pi sum(area_i)`` (the
    energy's free-area part, ``c = area_weight(p)``: ``s`` for the paper's surface
    term) and ``lam_g[volume_row] pi sum(volume_i) / V_sphere`` (volume constraint).
    An ``area_weight`` with a second output ``d f / d moment`` (a model with gravity:
    ``bond_fluid``) adds ``lam_f d pi sum(moment_i)``, with the kernels of
    ``compiled_kernels(moment=True)``.
    """
    n, nx = layout.n, layout.nx
    zero = nx
    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", area_weight.size1_in(0))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", layout.ng)
    x_ext = ca.vertcat(x, 0.0)
    weights = area_weight.call([p])
    c_area = lam_f * weights[0] * 2.0 * math.pi
    c_volume = lam_g[volume_row] * math.pi / SPHERE_VOLUME
    # gravity: the first moment's weight too
    extra = [lam_f * weights[1] * math.pi] if area_weight.n_out() > 1 else []

    def coords(vertices):
        return sum((_vertex_coordinates(layout, i, zero) for i in vertices), [])

    interior = np.array([coords(range(i - 1, i + 3)) for i in range(1, n - 1)]).T   # 8 x (n - 2)
    first, last = coords((0, 1, 2)), coords((n - 2, n - 1, n))
    m = interior.shape[1]
    blocks = kernels["interior"].map(m, "serial")(
        ca.reshape(x_ext[interior.ravel(order="F").tolist()], 8, m), c_area, c_volume, *extra)
    values = ca.vertcat(ca.vec(blocks), kernels["first"](x_ext[first], c_area, c_volume, *extra),
                        kernels["last"](x_ext[last], c_area, c_volume, *extra))
    # where each kernel entry goes: (row, column) of x, upper triangle
    r8, c8 = triu_pairs(8)
    r6, c6 = triu_pairs(6)
    rows = np.concatenate([interior[r8, j] for j in range(m)] + [np.array(first)[r6], np.array(last)[r6]])
    cols = np.concatenate([interior[c8, j] for j in range(m)] + [np.array(first)[c6], np.array(last)[c6]])
    keep = (rows != zero) & (cols != zero)
    lo, hi = np.minimum(rows, cols)[keep], np.maximum(rows, cols)[keep]
    pairs = sorted(set(zip(lo.tolist(), hi.tolist())), key=lambda rc: (rc[1], rc[0]))
    sparsity = ca.Sparsity.triplet(nx, nx, [r for r, _ in pairs], [c for _, c in pairs])
    position = _nonzero_positions(sparsity)
    target = [position[(a, b)] for a, b in zip(lo.tolist(), hi.tolist())]
    scatter = ca.DM(ca.Sparsity.triplet(sparsity.nnz(), rows.size, target,
                                        np.flatnonzero(keep).tolist()), 1.0)
    hess = ca.MX(sparsity, ca.mtimes(scatter, values))
    return ca.Function("profile_hessian", [x, p, lam_f, lam_g], [hess])


def _nonzero_positions(sparsity):
    colind, row = sparsity.colind(), sparsity.row()
    return {(row[k], c): k for c in range(sparsity.size2()) for k in range(colind[c], colind[c + 1])}
