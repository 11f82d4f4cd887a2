"""Profile library: solved XEC profiles on a (w, k) grid, the start of every fit.

Room: *measurement* (library).  A library only supplies the starting point of
a fit (:mod:`xec_nlp.measure.fit.profile` refines (k, w) continuously and is not
bounded by the grid).  Building runs one continuation in k per w on any
``concurrent.futures.Executor``.  :func:`default_library` builds the library
``xec-fit`` uses once and caches it on disk (see :func:`cache_dir`).
Nothing here reads images or edge points.
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import os
from dataclasses import dataclass

import numpy as np

from ..._version import __version__
from ...analyse.continuation import continuation
from ...cache import cache_dir
from ...model.params import b_over_k_from_poisson
from ...progress import progress
from ...solve.api import cached_xec_model
from ...solve.ipopt import COLD_OPTIONS, STEP_OPTIONS, WARM_OPTIONS
from ...solve.xec_model import XECModel
from ...transcribe.profile import DEFAULT_CONTACT_POWER
from ...workers import process_pool

U_POINTS = 101
PAPER_NU = 0.48
#: Grid of the default library: covers k 0.05-500 and w 0.1-1.98 (contact angles of a
#: liquid 11-154 degrees: hydrophobic glass and liquid drops start near their truth).
DEFAULT_KS = tuple(np.geomspace(0.05, 500.0, 33))
DEFAULT_WS = tuple(np.round(np.concatenate([[0.1, 0.2, 0.35, 0.5, 0.65, 0.8, 0.9],
                                            np.linspace(1.0, 1.9, 10), [1.95, 1.98]]), 4))
DEFAULT_N = 100


def resample(profile: np.ndarray, m: int = U_POINTS) -> np.ndarray:
    """Profile ``(N, 2)`` from contact line to apex, resampled at ``m`` points
    equally spaced in normalised arclength ``u``."""
    seg = np.hypot(np.diff(profile[:, 0]), np.diff(profile[:, 1]))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.linspace(0.0, 1.0, m) * s[-1]
    return np.column_stack([np.interp(u, s, profile[:, 0]), np.interp(u, s, profile[:, 1])])


def similarity(library_curves: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """The paper's ``S = int_0^1 |X_lib(u) - X(u)|^2 du`` for every library
    curve (array ``(..., m, 2)``) against one curve ``(m, 2)`` (trapezoid rule)."""
    d2 = np.sum((library_curves - curve) ** 2, axis=-1)
    u = np.linspace(0.0, 1.0, curve.shape[0])
    return np.trapezoid(d2, u, axis=-1)


def _library_column(w, ks, n, b_over_k):
    """Continuation in k at one w (runs in a worker process), on the full profile: every
    node's profile has the same n + 1 points, and the fits solve on it too."""
    sweep = continuation(ks, w=w, b_over_k=b_over_k, n=n, solver=cached_xec_model(n))
    size = max(s.x.size + s.lam_g.size + s.lam_x.size for s in sweep)
    states = np.full((len(sweep), size), np.nan)
    for row, s in zip(states, sweep):
        if s.method == "profile" and s.x.size + s.lam_g.size + s.lam_x.size == size:
            row[:] = np.concatenate([s.x, s.lam_g, s.lam_x])
    return (np.array([s.profile for s in sweep]), np.array([s.energy for s in sweep]),
            np.array([s.success for s in sweep]), states)


@dataclass
class ProfileLibrary:
    """Solved XEC profiles on a ``(w, k)`` grid.

    Attributes
    ----------
    ks, ws : numpy.ndarray
        Grid axes (dimensionless rigidity and adhesion).
    profiles : numpy.ndarray
        ``(len(ws), len(ks), n + 1, 2)``, ``(rho, z)`` from the contact line
        to the apex, in units of R0.
    energies, success : numpy.ndarray
        ``(len(ws), len(ks))``.
    n : int
        Profile segments of the solves.
    b_over_k : float
        Bulk modulus over rigidity used for every solve.
    version : str
        Package version that built it.
    states : numpy.ndarray or None
        ``(len(ws), len(ks), nx + ng + nx)``: each node's solution vector and multipliers
        (``x, lam_g, lam_x`` of the model at ``n``; NaN where a node has none), from which a
        fit's first solve is warm-started (:meth:`node_solution`); None in a library saved
        without them.
    """

    ks: np.ndarray
    ws: np.ndarray
    profiles: np.ndarray
    energies: np.ndarray
    success: np.ndarray
    n: int
    b_over_k: float
    version: str
    states: np.ndarray | None = None

    def node_solution(self, k: float, w: float, model):
        """The node ``(k, w)``'s solution as ``model`` (an :class:`~xec_nlp.XECModel` of
        the library's mesh) reads it, to warm-start a solve near it; None when ``(k, w)``
        is not a node, the library keeps no states or the model is of another mesh."""
        if self.states is None or getattr(model, "n", None) != self.n:
            return None
        ik = np.flatnonzero(np.isclose(self.ks, k, rtol=1e-12, atol=0.0))
        iw = np.flatnonzero(np.isclose(self.ws, w, rtol=1e-12, atol=0.0))
        if not (ik.size and iw.size and self.success[iw[0], ik[0]]):
            return None
        state = self.states[iw[0], ik[0]]
        from_state = getattr(model, "solution_from_state", None)
        if from_state is None or not np.all(np.isfinite(state)):
            return None
        return from_state(float(self.ks[ik[0]]), float(self.ws[iw[0]]), self.b_over_k * k, state)

    def curves(self, m: int = U_POINTS) -> np.ndarray:
        """Resampled profiles ``(len(ws), len(ks), m, 2)`` (cached per m)."""
        cache = self.__dict__.setdefault("_curves", {})
        if m not in cache:
            cache[m] = np.array([[resample(p, m) for p in row] for row in self.profiles])
        return cache[m]

    def contains(self, k: float, w: float) -> bool:
        """Whether ``(k, w)`` lies inside the grid's rectangle."""
        return bool(self.ks.min() <= k <= self.ks.max() and self.ws.min() <= w <= self.ws.max())

    def describe(self) -> str:
        return (f"k {self.ks.min():g}..{self.ks.max():g} ({len(self.ks)}), "
                f"w {self.ws.min():g}..{self.ws.max():g} ({len(self.ws)}), n = {self.n}, "
                f"b/k = {self.b_over_k:.4g}")

    def save(self, path) -> None:
        """One ``.npz`` file with the grid, profiles, parameters and package version."""
        states = {} if self.states is None else {"states": self.states}
        np.savez_compressed(path, ks=self.ks, ws=self.ws, profiles=self.profiles,
                            energies=self.energies, success=self.success, n=self.n,
                            b_over_k=self.b_over_k, version=self.version, **states)

    @classmethod
    def load(cls, path) -> "ProfileLibrary":
        """Read a library written by :meth:`save`."""
        if not os.path.exists(path):
            raise FileNotFoundError(f"library file {path} does not exist")
        with np.load(path) as data:
            return cls(ks=data["ks"], ws=data["ws"], profiles=data["profiles"],
                       energies=data["energies"], success=data["success"], n=int(data["n"]),
                       b_over_k=float(data["b_over_k"]), version=str(data["version"]),
                       states=data["states"] if "states" in data.files else None)


def build_library(ks, ws, n=200, b_over_k=None, executor: concurrent.futures.Executor | None = None,
                  show_progress: bool | None = None) -> ProfileLibrary:
    """Solve the XEC model on the grid ``ws x ks``: one continuation in k per w,
    the w values in parallel on ``executor``.

    Parameters
    ----------
    ks, ws : sequence of float
        Rigidities ``k > 0`` and adhesions ``0 < w < 2``.
    n : int
        Profile segments.
    b_over_k : float, optional
        Default: the paper's ``nu = 0.48``, ``b/k = 4.81``.
    executor : concurrent.futures.Executor, optional
        Any executor, for example a Dask ``distributed`` client's
        ``client.get_executor()``.  Default: a process pool sized to the machine.
    show_progress : bool, optional
        Progress bar with time remaining (default: only on a terminal).
    """
    ks = np.asarray(ks, dtype=float)
    ws = np.asarray(ws, dtype=float)
    if ks.size == 0 or ws.size == 0:
        raise ValueError("build_library needs at least one k and one w")
    b_over_k = b_over_k_from_poisson(PAPER_NU) if b_over_k is None else float(b_over_k)
    own = executor is None
    if own:
        executor = process_pool(min(len(ws), os.cpu_count() or 1))
    try:
        futures = {executor.submit(_library_column, float(w), list(ks), int(n), b_over_k): i
                   for i, w in enumerate(ws)}
        columns = [None] * len(ws)
        with progress(total=len(ws), desc="library (w columns)", enable=show_progress) as bar:
            for fut in concurrent.futures.as_completed(futures):
                columns[futures[fut]] = fut.result()
                bar.update(1)
    finally:
        if own:
            executor.shutdown()
    return ProfileLibrary(ks=ks, ws=ws, profiles=np.array([c[0] for c in columns]),
                          energies=np.array([c[1] for c in columns]),
                          success=np.array([c[2] for c in columns]), n=int(n), b_over_k=b_over_k,
                          version=__version__, states=_stacked([c[3] for c in columns]))


def _stacked(states):
    """The columns' states as one array (padded with NaN where a column's vectors are
    shorter: a column solved on another method)."""
    size = max(s.shape[1] for s in states)
    out = np.full((len(states), states[0].shape[0], size), np.nan)
    for i, s in enumerate(states):
        out[i, :, :s.shape[1]] = s
    return out


def default_library(ks=DEFAULT_KS, ws=DEFAULT_WS, n=DEFAULT_N, b_over_k=None, *,
                    executor=None, show_progress=None, verbose=True) -> ProfileLibrary:
    """The library ``xec-fit`` uses (k 0.05-500, w 0.1-1.98, n = 100), built
    once and cached as ``<cache_dir()>/library-<hash>.npz`` (the hash covers
    the grid, ``n``, ``b/k``, the package version, the solver's IPOPT options and
    the continuation's secant fraction)."""
    b_over_k = b_over_k_from_poisson(PAPER_NU) if b_over_k is None else float(b_over_k)
    key = repr((tuple(np.round(ks, 10)), tuple(np.round(ws, 10)), int(n), round(b_over_k, 12),
                __version__, sorted(COLD_OPTIONS.items()), sorted(WARM_OPTIONS.items()),
                sorted(STEP_OPTIONS.items()), XECModel.secant_fraction, DEFAULT_CONTACT_POWER,
                "states"))
    path = os.path.join(cache_dir(), f"library-{hashlib.sha1(key.encode()).hexdigest()[:12]}.npz")
    if os.path.exists(path):
        try:
            return ProfileLibrary.load(path)
        except (OSError, KeyError, ValueError):
            pass  # a broken cache file: build anew
    if verbose:
        import sys
        print(f"building the default profile library once ({len(ks)} k x {len(ws)} w, n = {n}); "
              f"cached in {path}", file=sys.stderr)
    lib = build_library(ks, ws, n=n, b_over_k=b_over_k, executor=executor, show_progress=show_progress)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp.npz"
    lib.save(tmp)
    os.replace(tmp, path)
    return lib
