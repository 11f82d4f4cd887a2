"""Fitting measured side-view profiles: profile library, similarity, (k, w) fit.

Room: *analysis*.  The paper (Materials and Methods, last subsection) matches
each measured profile to a library of simulated ones with the similarity
``S = int_0^1 |X_i(u) - X_j(u)|^2 du``.  Here ``u`` is the normalised
arclength from the contact line (``u = 0``) to the apex (``u = 1``) and every
profile is in units of its own ``R0``.  After the library look-up, ``(log k,
w)`` are refined continuously by Levenberg–Marquardt on the same residual,
each evaluation an XEC solve warm-started from the last, and their
uncertainties come from the Gauss–Newton Hessian.
"""

from __future__ import annotations

import concurrent.futures
import math
import os
from dataclasses import dataclass

import numpy as np

from .params import b_over_k_from_poisson

U_POINTS = 101
PAPER_NU = 0.48


def resample(profile: np.ndarray, m: int = U_POINTS) -> np.ndarray:
    """Profile ``(N, 2)`` from contact line to apex, resampled at ``m`` points
    equally spaced in normalised arclength ``u``."""
    seg = np.hypot(np.diff(profile[:, 0]), np.diff(profile[:, 1]))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.linspace(0.0, 1.0, m) * s[-1]
    return np.column_stack([np.interp(u, s, profile[:, 0]), np.interp(u, s, profile[:, 1])])


def similarity(library_curves: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """``S = int_0^1 |X_lib(u) - X(u)|^2 du`` for every library curve
    (array ``(..., m, 2)``) against one curve ``(m, 2)`` (trapezoid rule)."""
    d2 = np.sum((library_curves - curve) ** 2, axis=-1)
    u = np.linspace(0.0, 1.0, curve.shape[0])
    return np.trapezoid(d2, u, axis=-1)


# --- library --------------------------------------------------------------

def _library_column(w, ks, n, b_over_k):
    """Continuation in k at one w (runs in a worker process)."""
    from .continuation import continuation
    sweep = continuation(ks, w=w, b_over_k=b_over_k, n=n)
    return (np.array([s.profile for s in sweep]), np.array([s.energy for s in sweep]),
            np.array([s.success for s in sweep]))


@dataclass
class ProfileLibrary:
    """Solved XEC profiles on a ``(w, k)`` grid.

    Attributes
    ----------
    ks, ws : numpy.ndarray
        Grid axes.
    profiles : numpy.ndarray
        ``(len(ws), len(ks), n + 1, 2)``, in units of R0.
    energies, success : numpy.ndarray
        ``(len(ws), len(ks))``.
    n : int
    b_over_k : float
    version : str
    """

    ks: np.ndarray
    ws: np.ndarray
    profiles: np.ndarray
    energies: np.ndarray
    success: np.ndarray
    n: int
    b_over_k: float
    version: str

    def curves(self, m: int = U_POINTS) -> np.ndarray:
        """Resampled profiles ``(len(ws), len(ks), m, 2)`` (cached per m)."""
        cache = self.__dict__.setdefault("_curves", {})
        if m not in cache:
            cache[m] = np.array([[resample(p, m) for p in row] for row in self.profiles])
        return cache[m]

    def save(self, path) -> None:
        """One ``.npz`` file with the grid, profiles, parameters and package version."""
        np.savez_compressed(path, ks=self.ks, ws=self.ws, profiles=self.profiles,
                            energies=self.energies, success=self.success, n=self.n,
                            b_over_k=self.b_over_k, version=self.version)

    @classmethod
    def load(cls, path) -> "ProfileLibrary":
        with np.load(path) as data:
            return cls(ks=data["ks"], ws=data["ws"], profiles=data["profiles"],
                       energies=data["energies"], success=data["success"], n=int(data["n"]),
                       b_over_k=float(data["b_over_k"]), version=str(data["version"]))


def build_library(ks, ws, n=200, b_over_k=None, executor: concurrent.futures.Executor | None = None):
    """Solve the XEC model on the grid ``ws x ks``: one continuation in k per w,
    the w values in parallel on ``executor``.

    Parameters
    ----------
    ks, ws : sequence of float
    n : int
        Profile segments.
    b_over_k : float, optional
        Default: the paper's ``nu = 0.48``, ``b/k = 4.81``.
    executor : concurrent.futures.Executor, optional
        Any executor, for example a Dask ``distributed`` client's
        ``client.get_executor()``.  Default: a process pool sized to the machine.
    """
    from . import __version__
    ks = np.asarray(ks, dtype=float)
    ws = np.asarray(ws, dtype=float)
    b_over_k = b_over_k_from_poisson(PAPER_NU) if b_over_k is None else float(b_over_k)
    own = executor is None
    if own:
        executor = concurrent.futures.ProcessPoolExecutor(max_workers=min(len(ws), os.cpu_count() or 1))
    try:
        futures = [executor.submit(_library_column, float(w), list(ks), int(n), b_over_k) for w in ws]
        columns = [f.result() for f in futures]
    finally:
        if own:
            executor.shutdown()
    return ProfileLibrary(ks=ks, ws=ws, profiles=np.array([c[0] for c in columns]),
                          energies=np.array([c[1] for c in columns]),
                          success=np.array([c[2] for c in columns]), n=int(n), b_over_k=b_over_k,
                          version=__version__)


# --- from raw edge points to a profile ------------------------------------

@dataclass
class MeasuredProfile:
    """A side-view edge, levelled, folded about its axis and scaled by R0."""

    profile: np.ndarray   # (m, 2) in units of R0, contact line to apex, resampled in u
    points: np.ndarray    # (N, 2) levelled edge points near the sphere, folded, units of R0
    R0: float             # in the input's length unit
    R0_spread: float      # half the difference of R0 from the two sides (nan if one side)
    axis: float           # x of the symmetry axis, input units
    tilt: float           # substrate angle removed [rad]


def _circle_fit(x, z):
    A = np.column_stack([x, z, np.ones_like(x)])
    sol, *_ = np.linalg.lstsq(A, x**2 + z**2, rcond=None)
    cx, cz = sol[0] / 2, sol[1] / 2
    return cx, cz, math.sqrt(sol[2] + cx**2 + cz**2)


def prepare_profile(x, z, substrate_fraction=0.12) -> MeasuredProfile:
    """Level, fold and scale raw edge points (any length unit).

    The flat substrate is fitted by a line through the outer ``substrate_fraction``
    of the points on each side (by x), and becomes ``z = 0``; the axis is the
    centre of a circle fitted to the upper half of the cap; each side is
    ordered from its contact line to the apex by the polar angle about that
    centre; ``V0`` is the volume of revolution of each side and
    ``R0 = (3 V0 / 4 pi)^(1/3)``.
    """
    x = np.asarray(x, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    if x.shape != z.shape:
        raise ValueError(f"x and z must have the same length, got {x.size} and {z.size}")
    if x.size < 30:
        raise ValueError(f"too few points ({x.size}): a profile needs at least 30 edge points")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
        raise ValueError("the profile contains NaN or infinite coordinates")
    order = np.argsort(x)
    x, z = x[order], z[order]
    m = max(int(substrate_fraction * x.size), 5)
    far = np.concatenate([np.arange(m), np.arange(x.size - m, x.size)])
    slope, intercept = np.polyfit(x[far], z[far], 1)
    resid = z[far] - (slope * x[far] + intercept)
    height = np.max(z - (slope * x + intercept))
    noise = float(np.std(resid))
    if not height > 10 * max(noise, 1e-12 * max(np.ptp(x), 1.0)):
        raise ValueError("no visible substrate: the outer points do not lie on a flat line "
                         "below the sphere (give edge points of the substrate on either side)")
    tilt = math.atan(slope)
    c, s_ = math.cos(tilt), math.sin(tilt)
    xr = c * x + s_ * (z - intercept)
    zr = -s_ * x + c * (z - intercept)
    above = zr > max(4 * noise, 0.01 * zr.max())
    xs, zs = xr[above], zr[above]
    top = zs > 0.5 * zs.max()
    if top.sum() < 5:
        raise ValueError("the cap is not resolved: fewer than 5 points in its upper half")
    cx, cz, radius = _circle_fit(xs[top], zs[top])
    sides, volumes = [], []
    for mask in (xs < cx, xs >= cx):
        if mask.sum() < 10:
            continue
        prof = _smooth_side(np.abs(xs[mask] - cx), zs[mask], cz, cz + radius)
        vol = math.pi * float(np.sum(np.diff(prof[:, 1]) * (prof[:-1, 0] ** 2 + prof[:-1, 0] * prof[1:, 0]
                                                            + prof[1:, 0] ** 2) / 3.0))
        sides.append(prof)
        volumes.append(vol)
    if not volumes or min(volumes) <= 0:
        raise ValueError("the profile encloses no positive volume: check the orientation "
                         "(z up, sphere above the substrate)")
    radii = [(3 * v / (4 * math.pi)) ** (1 / 3) for v in volumes]
    R0 = float(np.mean(radii))
    spread = 0.5 * abs(radii[0] - radii[1]) if len(radii) == 2 else float("nan")
    curves = [resample(p / R0) for p in sides]
    # every levelled point near the sphere, folded: the substrate next to the
    # contact line pins the foot's edge, which the binned sides smooth away
    reach = 1.3 * max(float(p[0, 0]) for p in sides)
    rho_all = np.abs(xr - cx)
    near = rho_all < reach
    points = np.column_stack([rho_all[near], zr[near]]) / R0
    return MeasuredProfile(profile=np.mean(curves, axis=0), points=points, R0=R0,
                           R0_spread=spread, axis=float(cx), tilt=tilt)


def curve_distance(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance from each point ``(N, 2)`` to the polyline ``(M, 2)`` (N x M
    matrix products, no (N, M, 2) temporaries)."""
    a, ab = polyline[:-1], np.diff(polyline, axis=0)
    ab2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    dot = points @ ab.T - np.sum(a * ab, axis=1)                      # (p - a) . ab
    pa2 = np.sum(points**2, axis=1)[:, None] - 2.0 * points @ a.T + np.sum(a * a, axis=1)
    t = np.clip(dot / ab2, 0.0, 1.0)
    d2 = pa2 - 2.0 * t * dot + t * t * ab2
    return np.sqrt(np.maximum(np.min(d2, axis=1), 0.0))


def _smooth_side(rho, z, cz, apex_z, per_bin=3):
    """One side's points, ordered from contact line to apex by polar angle about
    the cap centre and averaged in bins of equal count (noise would otherwise
    inflate the arclength); the contact line is the foot extrapolated to
    z = 0 and the apex the top of the fitted cap circle."""
    angle = np.arctan2(rho, z - cz)
    idx = np.argsort(-angle)
    nb = max(len(idx) // per_bin, 8)
    groups = np.array_split(idx, nb)
    prof = np.array([[rho[g].mean(), z[g].mean()] for g in groups])
    low = prof[:3]
    if np.ptp(low[:, 1]) > 0:
        slope, icpt = np.polyfit(low[:, 1], low[:, 0], 1)  # rho as a function of z near the foot
        rho_c = max(float(icpt), float(prof[0, 0]))
    else:
        rho_c = float(prof[0, 0])
    return np.vstack([[rho_c, 0.0], prof, [0.0, max(apex_z, prof[-1, 1])]])


# --- the fit ----------------------------------------------------------------

@dataclass
class ProfileFit:
    """Result of :func:`fit_profile` (k, w dimensionless; R0 in input units)."""

    k: float
    w: float
    R0: float
    k_std: float
    w_std: float
    R0_std: float
    similarity: float
    library_k: float
    library_w: float
    library_similarity: float
    model_profile: np.ndarray      # (m, 2) in units of R0
    data_profile: np.ndarray       # (m, 2) in units of R0
    success: bool
    message: str
    physical: dict | None = None   # K [Pa] and W [N/m] when gamma is given


def _levenberg_marquardt(residual, theta, max_iter, tol=1e-4):
    """Minimise |r(theta)|^2 over theta = (log k, w), Jacobian by forward differences."""
    r, sol = residual(theta, None)
    lam = 1e-3
    J = np.zeros((r.size, 2))
    for _ in range(max_iter):
        for j, step in enumerate((1e-3, 1e-4)):
            th = theta.copy()
            th[j] += step
            J[:, j] = (residual(th, sol)[0] - r) / step
        g, A = J.T @ r, J.T @ J
        improved, delta = False, np.zeros(2)
        for _ in range(8):
            delta = -np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), g)
            trial = theta + delta
            trial[1] = min(max(trial[1], 0.05), 1.999)
            r_new, sol_new = residual(trial, sol)
            if sol_new.success and r_new @ r_new < r @ r:
                theta, r, sol, lam, improved = trial, r_new, sol_new, max(lam / 3, 1e-7), True
                break
            lam *= 4
        if not improved or np.max(np.abs(delta)) < tol:
            break
    return theta, r, sol, J


def fit_profile(x, z, library: ProfileLibrary, *, gamma=None, length_unit=1e-6, max_iter=12,
                model=None, starts=1) -> ProfileFit:
    """Fit (k, w) of the XEC model to raw side-view edge points.

    Parameters
    ----------
    x, z : array_like
        Edge points (any unit; ``length_unit`` converts it to metres for the
        physical values), one or both sides of the sphere plus the substrate.
    library : ProfileLibrary
    gamma : float, optional
        Surface tension [N/m]; gives ``K = k gamma / R0`` and ``W = w gamma``.
    """
    from .solver import XECModel
    meas = prepare_profile(x, z)
    data = meas.profile
    curves = library.curves(data.shape[0])
    S = similarity(curves, data)
    S[~library.success] = np.inf
    iw, ik = np.unravel_index(int(np.argmin(S)), S.shape)
    lib_k, lib_w, lib_S = float(library.ks[ik]), float(library.ws[iw]), float(S[iw, ik])
    edge_k = ik in (0, len(library.ks) - 1) and len(library.ks) > 1
    edge_w = iw in (0, len(library.ws) - 1) and len(library.ws) > 1
    model = model or XECModel(n=library.n)
    pts = meas.points
    scale = 1.0 / math.sqrt(len(pts))

    def residual(th, warm):
        sol = model.solve(math.exp(th[0]), th[1], b=library.b_over_k * math.exp(th[0]),
                          warm_start=warm, raise_on_failure=False)
        extended = np.vstack([[sol.profile[0, 0] + 1.0, 0.0], sol.profile])  # plus the substrate
        return scale * curve_distance(pts, extended), sol

    # Levenberg-Marquardt from the best library node of each of the `starts` best w rows
    rows = np.argsort(np.min(S, axis=1))[:starts]
    best = None
    for row in rows:
        col = int(np.argmin(S[row]))
        result = _levenberg_marquardt(residual, np.array([math.log(library.ks[col]), library.ws[row]]),
                                      max_iter)
        if best is None or result[1] @ result[1] < best[1] @ best[1]:
            best = result
    theta, r, sol, J = best
    ok = sol.success
    dof = max(r.size - 2, 1)
    cov = (r @ r / dof) * np.linalg.pinv(J.T @ J)
    k, w = math.exp(theta[0]), float(theta[1])
    k_std, w_std = k * math.sqrt(max(cov[0, 0], 0.0)), math.sqrt(max(cov[1, 1], 0.0))
    notes = []
    if edge_k or edge_w or not (library.ks[0] <= k <= library.ks[-1] and library.ws[0] <= w <= library.ws[-1]):
        notes.append(f"outside the library range: nearest corner k={lib_k:g}, w={lib_w:g} "
                     f"(library k {library.ks[0]:g}..{library.ks[-1]:g}, w {library.ws[0]:g}..{library.ws[-1]:g})")
    physical = None
    if gamma is not None:
        R0_m = meas.R0 * length_unit
        physical = {"R0_m": R0_m, "K_Pa": k * gamma / R0_m, "W_N_per_m": w * gamma,
                    "K_Pa_std": k_std * gamma / R0_m, "W_std": w_std * gamma}
    return ProfileFit(k=k, w=w, R0=meas.R0, k_std=k_std, w_std=w_std,
                      R0_std=meas.R0_spread, similarity=float(np.trapezoid(
                          np.sum((resample(sol.profile, data.shape[0]) - data) ** 2, axis=1),
                          np.linspace(0, 1, data.shape[0]))),
                      library_k=lib_k, library_w=lib_w, library_similarity=lib_S,
                      model_profile=resample(sol.profile, data.shape[0]), data_profile=data,
                      success=bool(ok and sol.success), message="; ".join(notes) or "ok",
                      physical=physical)


def synthetic_edge(profile, R0=30.0, tilt_deg=0.0, shift=(0.0, 0.0), noise=0.005, points=2000,
                   substrate=1.0, rng=None):
    """Side-view edge points of a solved profile, as an edge detector would give
    them: both sides, flat substrate of length ``substrate`` (units of R0) on
    either side, uneven sampling, Gaussian noise of ``noise * R0``, tilted and
    shifted.  For tests and benchmarks of :func:`fit_profile`."""
    rng = np.random.default_rng(rng)
    rho0 = profile[0, 0]
    left_sub = np.column_stack([np.linspace(-rho0 - substrate, -rho0, 50), np.zeros(50)])
    right_sub = np.column_stack([np.linspace(rho0, rho0 + substrate, 50), np.zeros(50)])
    left = np.column_stack([-profile[:, 0], profile[:, 1]])
    right = np.column_stack([profile[::-1, 0], profile[::-1, 1]])
    path = np.vstack([left_sub, left, right, right_sub])
    seg = np.hypot(np.diff(path[:, 0]), np.diff(path[:, 1]))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.sort(rng.uniform(0, s[-1], points))
    pts = np.column_stack([np.interp(u, s, path[:, 0]), np.interp(u, s, path[:, 1])]) * R0
    pts += rng.normal(scale=noise * R0, size=pts.shape)
    t = math.radians(tilt_deg)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    pts = pts @ rot.T + np.asarray(shift)
    return pts[:, 0], pts[:, 1]
