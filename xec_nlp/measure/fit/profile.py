"""Fit of the XEC model to one sphere's edge: (k, w, R0) with honest uncertainties.

Room: *measurement* (one fit).  Input: a :class:`~xec_nlp.measure.edge.levelled.LevelledEdge`
(or raw points, levelled first) and a profile library for the start.

Model of the data (:mod:`~xec_nlp.measure.fit.objective`): the solved profile scaled by
``R0``, its axis at ``x = axis``, plus the glass line, off by a small offset ``z0`` and
tilt of the glass; ``theta = (log k, w, log R0, axis, z0, tilt)`` minimises the
length-weighted squared distances by Levenberg–Marquardt, each new ``(k, w)`` an XEC
solve warm-started from the last.  The library only supplies the start
(:mod:`~xec_nlp.measure.fit.start`): any ``(k, w)`` the model accepts can come out.  Points
farther than ``6 sigma`` from the fitted curve (strays, dirt, the end of a needle) are
dropped and the fit repeated; when more than :data:`DROP_LIMIT` of them go, the misfit
exceeds :data:`MISFIT_LIMIT` or the fit leaves the library, the next-best starts are
tried and the fit with the lowest capped cost over *all* points kept.

Uncertainties (:mod:`~xec_nlp.measure.fit.uncertainty`): the HAC sandwich covariance
along the edge, plus the shift of the parameters that moving the whole edge along its
normal by ``edge_position`` gives (where an outline sits is uncertain by a fraction of
a pixel: the image fit uses :data:`~xec_nlp.measure.fit.view.EDGE_POSITION_PX`), widened
by the misfit when the residuals exceed the edge's clean noise.  A ``k`` that runs to
the liquid limit is reported as a 95 % upper bound.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ..._threads import on_one_blas_thread
from ...model.params import positive
from ...solve.api import cached_xec_model
from ..edge.levelled import LevelledEdge, level_edge, thinned
from .library import ProfileLibrary, default_library
from .attempt import (DROP_LIMIT, K_LIQUID, MISFIT_LIMIT, capped_cost, fit_from, misfit_of,
                      on_library_edge, predicted, troubles, unmoved_fit)
from .objective import W_RANGE, Objective, jacobian
from .start import library_starts
from .gravity import (GRAVITY_SHARE, bond_option, gravity_explains, liquid_start,
                      tension_from_bond, young_angle)
from .uncertainty import K_BOUND_RANGE, covariance, k_lower_bound, k_upper_bound


@dataclass
class ProfileFit:
    """Result of :func:`fit_profile`.

    ``k`` and ``w`` are dimensionless, ``R0`` (undeformed radius), ``axis``
    and ``z0`` are in the input's length unit; each ``*_std`` is one standard
    deviation (HAC, see module docs).  ``physical`` holds ``K_Pa``, ``W_N_per_m``
    and their std when ``gamma`` was given; ``edge_map`` the image's
    :class:`~xec_nlp.measure.edge.edge_map.EdgeMap` when the fit came from an image.
    """

    k: float
    w: float
    R0: float
    k_std: float
    w_std: float
    R0_std: float
    cov: np.ndarray                 # of (log k, w, log R0, axis, z0, tilt, bond)
    residual_rms: float             # length-weighted rms distance [input unit]
    noise: float                    # the edge's noise where it is clean (cap top, glass) [input unit]
    n_points: int
    n_dropped: int                  # points dropped as farther than 6 sigma from the model
    library_k: float
    library_w: float
    success: bool
    message: str
    iterations: int
    solution: object = field(repr=False)
    edge: LevelledEdge = field(repr=False)
    theta: np.ndarray = field(repr=False)
    warnings: list = field(default_factory=list)
    physical: dict | None = None
    edge_map: object = field(default=None, repr=False)   # EdgeMap, for fits of images
    #: rms distance [input unit] to the model of the edge points an image fit left
    #: out near the contacts (``fit_image(contact_mask_px=)``; NaN if none)
    left_out_rms: float = math.nan
    #: share of the points left out as farther than 6 sigma from the model
    dropped_fraction: float = 0.0
    #: rms distance of the points to the model over the noise of the edge where it is clean
    #: (the top of the sphere, the glass): about 1 when the model explains the edge
    misfit: float = math.nan
    #: 95 % upper bound of k when k runs to the model's liquid limit, lower bound when it
    #: runs to the rigid one (flag ``k_bound``; then ``k_std`` is NaN)
    k_upper_95: float = math.nan
    k_lower_95: float = math.nan
    #: short names of what to check: ``misfit``, ``dropped``, ``library_edge``, ``k_bound``,
    #: ``w_bound``, ``unmoved`` (a misfit that did not leave its start: then ``success`` is
    #: False and ``k_std``, ``w_std`` are NaN), ``angle`` (each explained in ``warnings``)
    flags: list = field(default_factory=list)
    #: which frame of a stack (``""`` for a single image) and which object of its field
    frame: object = ""
    sphere: int = 1
    #: time of the frame [s] from the stack's start, where its file states it
    time_s: float = math.nan
    #: change of ``(log k, w, log R0)`` from the fit it was warm-started from (None if cold)
    step: np.ndarray | None = field(default=None, repr=False)
    #: the Bond number ``drho g R0^2 / gamma`` of the fit (the value given, 0 by default;
    #: fitted with ``bond="fit"``, then with its sigma, else ``bond_std`` is 0)
    bond: float = 0.0
    bond_std: float = 0.0
    #: Young's contact angle of the fluid ``arccos(w - 1)`` [deg] (the liquid's angle on the
    #: glass, what a goniometer reads; from ``w`` with ``s = 1``) and its sigma
    young_angle: float = math.nan
    young_angle_std: float = math.nan

    @property
    def model_profile(self) -> np.ndarray:
        """The fitted profile [R0], contact line to apex."""
        return self.solution.profile

    def model_curve(self) -> np.ndarray:
        """The fitted sphere and glass in the levelled frame of ``edge`` (both
        sides, input units), for overlays."""
        R0 = math.exp(self.theta[2])
        prof = self.solution.profile * R0
        reach = max(np.ptp(self.edge.points[:, 0]), 1e-9)
        half = np.vstack([[prof[0, 0] + reach, 0.0], prof])
        both = np.vstack([np.column_stack([-half[:, 0], half[:, 1]]),
                          np.column_stack([half[::-1, 0], half[::-1, 1]])])
        axis, z0, tilt = self.theta[3:6]
        c, s = math.cos(tilt), math.sin(tilt)
        x, z = both[:, 0], both[:, 1]
        return np.column_stack([c * x - s * z + axis, s * x + c * z + z0])

    def k_text(self, digits=4) -> str:
        """k as a person should read it: ``"< 0.8 (95 %)"`` or ``"> 2e+03 (95 %)"`` when
        only a bound is measured, ``"not measured"`` when not even that, the start's k
        with ``"(its start: not fitted)"`` for an ``unmoved`` fit, ``"3.05 ± 0.02"``
        otherwise."""
        if math.isfinite(self.k_upper_95):
            return f"< {self.k_upper_95:.3g} (95 %)"
        if math.isfinite(self.k_lower_95):
            return f"> {self.k_lower_95:.3g} (95 %)"
        if "k_bound" in self.flags:
            return "not measured"
        if "unmoved" in self.flags:
            return f"{self.k:.{digits}g} (its start: not fitted)"
        return f"{self.k:.{digits}g} ± {self.k_std:.2g}"

    def row(self) -> dict:
        """A flat dict for a CSV row."""
        out = {"k": self.k, "k_std": self.k_std, "k_upper_95": self.k_upper_95,
               "k_lower_95": self.k_lower_95, "w": self.w, "w_std": self.w_std, "R0": self.R0,
               "R0_std": self.R0_std, "residual_rms": self.residual_rms, "noise": self.noise,
               "misfit": self.misfit, "bond": self.bond, "bond_std": self.bond_std,
               "young_angle": self.young_angle, "young_angle_std": self.young_angle_std,
               "n_points": self.n_points, "dropped_fraction": self.dropped_fraction,
               "flags": " ".join(self.flags), "success": self.success, "message": self.message,
               "warnings": "; ".join(self.warnings)}
        if self.physical:
            out.update(self.physical)
        return out


@on_one_blas_thread
def fit_profile(x, z=None, library: ProfileLibrary | None = None, *, gamma=None, length_unit=1e-6,
                z_down=None, max_iter=30, model=None, edge: LevelledEdge | None = None,
                edge_position=0.0, warm_start=None, noise_floor=0.0, bond=0.0,
                density_difference=None) -> ProfileFit:
    """Fit ``(k, w, R0)`` of the XEC model to one sphere's side-view edge.

    Parameters
    ----------
    x, z : array_like
        Edge points (any unit; ``length_unit`` converts it to metres for the
        physical values): the sphere (one or both sides) and some glass,
        sampled in any way (see :mod:`xec_nlp.measure.edge.levelled`).
    library : ProfileLibrary
        Supplies the start (default: :func:`~xec_nlp.measure.fit.library.default_library`).
    gamma : float, optional
        Surface tension [N/m]: gives ``K = k gamma / R0`` [Pa] and ``W = w gamma`` [N/m].
    length_unit : float
        Metres per input unit (default micrometres).
    z_down : bool, optional
        Force the orientation (see :func:`~xec_nlp.measure.edge.levelled.level_edge`).
    edge : LevelledEdge, optional
        An already levelled edge (then ``x, z`` are ignored).
    edge_position : float
        Uncertainty (one sigma, input unit) of where the edge sits along its normal;
        its effect on the parameters joins their covariance (module docs; 0: none).
    warm_start : ProfileFit, optional
        A fit of the same sphere (the previous frame of a stack): start from its
        ``(k, w, R0)``; the library's nodes only when that fit goes wrong.
    noise_floor : float
        The smallest noise the edge is taken to have (input unit): an outline traced
        to sub-pixel precision is not known better than a fraction of a pixel, and the
        misfit is measured against at least this.
    bond : float or "fit"
        The Bond number ``Bo = drho g R0^2 / gamma`` of the model (default 0: no gravity,
        right for microspheres, whose Bo is below 0.002); a number holds it there,
        ``"fit"`` fits it as a seventh parameter with its sigma (a millimetre drop or bead,
        flattened by its weight).  Negative: a sphere hanging under the glass.
    density_difference : float, optional
        ``drho`` [kg/m^3] of the sphere against the air: with ``bond="fit"`` and a length
        unit, the surface tension ``gamma = drho g R0^2 / Bo`` [N/m] and its sigma (the
        sessile-drop tensiometry of a goniometer) join ``physical``.

    Returns
    -------
    ProfileFit
    """
    if length_unit is not None:
        length_unit = positive("length_unit", length_unit, "metres per input unit, e.g. 1e-6 for um "
                               "(None: no scale, lengths in pixels)")
    bond, bond_free = bond_option(bond)
    if density_difference is not None:
        density_difference = positive("density_difference", density_difference,
                                      "drho of the sphere against its surroundings [kg/m^3]")
    if gamma is not None:
        gamma = positive("gamma", gamma, "surface tension [N/m]")
        if length_unit is None:
            raise ValueError("gamma needs a length scale: give length_unit (metres per input "
                             "unit); without one, K [Pa] cannot be had")
    if library is not None and not isinstance(library, ProfileLibrary):
        raise TypeError(f"library must be a ProfileLibrary (xec_nlp.build_library, "
                        f"ProfileLibrary.load) or None for the default, got "
                        f"{type(library).__name__} {library!r:.40}")
    if warm_start is not None and not isinstance(warm_start, ProfileFit):
        raise TypeError(f"warm_start must be a ProfileFit, got {type(warm_start).__name__}")
    if edge is None:
        edge = level_edge(x, z, z_down=z_down)
    elif not isinstance(edge, LevelledEdge):
        raise TypeError(f"edge must be a LevelledEdge (xec_nlp.level_edge), got {type(edge).__name__}")
    edge = thinned(edge)
    library = default_library() if library is None else library
    model = model or cached_xec_model(library.n)      # built once per process and thread
    pts, weights = edge.points, edge.weights
    sq_w = np.sqrt(weights / weights.mean())
    noise = max(edge.clean_noise, float(noise_floor))
    b_over_k = library.b_over_k
    free = np.array([True] * 6 + [bond_free])
    attempt = functools.partial(fit_from, model, b_over_k, edge, pts, sq_w, max_iter=max_iter,
                                free=free)
    if warm_start is not None:
        first = predicted(warm_start)
        best = attempt(first, last=warm_start.solution,
                       bond=warm_start.bond if bond_free else bond)
        others = 2
    else:
        starts = library_starts(edge, library, sq_w)
        liquid = liquid_start(edge, library) if bond_free or bond else None
        if liquid is not None:              # gravity: a drop first, the library's spheres after
            starts = [liquid] + starts
        best = attempt(starts[0], bond=bond, seed=_node(library, starts[0], model))
        others = None
    cap = max(6.0 * noise, 0.01 * edge.R0_guess)
    tried = 1
    if troubles(best, weights, noise, library):
        if others is not None:             # a warm start that went wrong: the library's best
            starts = [None] + library_starts(edge, library, sq_w, others)
        for start in starts[1:]:
            other = attempt(start, bond=bond, seed=_node(library, start, model))
            tried += 1
            if capped_cost(other, weights, cap) < capped_cost(best, weights, cap):
                best = other
    theta, keep, sol = best.theta, best.keep, best.solution
    obj = Objective(model, b_over_k, pts[keep], sq_w[keep])
    if np.array_equal(getattr(best.objective, "jacobian_at", None), theta):
        obj.cache.update(best.objective.cache)      # its last Jacobian was taken here
    obj.last = sol
    obj.seed(theta, sol)
    r, sol, s, side = obj(theta)
    J = jacobian(obj, theta, r, free)
    kept_w = weights[keep]
    rms = float(math.sqrt(np.sum(kept_w * (r / sq_w[keep]) ** 2) / np.sum(kept_w)))
    rms_all = float(math.sqrt(np.sum(weights * best.distances**2) / np.sum(weights)))
    misfit = misfit_of(best.distances, weights, noise)
    cov = np.zeros((len(theta), len(theta)))       # the fixed parameters: no variance
    cov[np.ix_(free, free)] = covariance(J[:, free], r, side, s, sq_w[keep],
                                         edge.on_substrate[keep], edge_position, misfit)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    k, w, R0 = math.exp(theta[0]), float(theta[1]), math.exp(theta[2])
    warnings, notes, flags = list(edge.warnings), [], []
    dropped = 1.0 - float(keep.mean())
    if dropped > DROP_LIMIT:
        flags.append("dropped")
        warnings.append(f"{int((~keep).sum())} of {len(keep)} points ({100 * dropped:.0f} %) lie "
                        f"farther than 6 sigma from the model and were left out (rms over all "
                        f"points {rms_all:.3g}): strays, dirt, or a shape the model does not make")
    if tried > 1:
        notes.append(f"{tried} library starts tried, the best kept")
    if on_library_edge(library, k, w, theta, best.start, misfit):
        flags.append("library_edge")
        notes.append(f"on or outside the library's edge ({library.describe()}): the fit is not "
                     f"bounded by it, but check the start; library start k={best.start[0]:g}, "
                     f"w={best.start[1]:g}")
    unmoved = unmoved_fit(theta, best.start, misfit)
    if unmoved:
        flags.append("unmoved")
        warnings.append(f"the fit did not leave its start (k = {best.start[0]:.4g}, w = "
                        f"{best.start[1]:.4g}) and misses the edge: k and w are that start's, not a "
                        "measurement (no error bars; a shape the model does not make, such as a "
                        "rigid ball's point contact)")
    if math.isfinite(misfit) and misfit > MISFIT_LIMIT:
        flags.append("misfit")
        warnings.append(f"the model misses the edge: its rms distance to all points is "
                        f"{misfit:.1f}x the noise of the edge where it is clean ({noise:.3g}); the "
                        "error bars are widened by it, but the shape is not the model's")
        if not bond_free:
            flattened = gravity_explains(obj, theta, r, J, free)
            if flattened is not None:
                flags.append("gravity")
                warnings.append(f"the residual is the flattening gravity makes: a Bond number "
                                f"near {flattened:.2g} explains {100 * GRAVITY_SHARE:.0f} % or "
                                "more of it (a millimetre drop or bead); fit it with "
                                "bond='fit' (xec-fit --bond fit)")
    if theta[1] >= W_RANGE[1] - 1e-6:
        flags.append("w_bound")
        warnings.append("w reached its upper bound 2 (complete wetting): the foot is not resolved")
    k_upper = k_lower = math.nan
    # beyond the range the bound walks look in, k is bounded, not measured (a rigid ball's
    # edge gave k = 1.7e7 +- 22 %, where the contact radius is one segment of an n = 100 mesh)
    if (k < K_LIQUID or k > K_BOUND_RANGE[1] or std[0] > 1.0) and not unmoved:
        flags.append("k_bound")
        if k < 1.0:         # towards the liquid: the shape bounds k from above
            k_upper = k_upper_bound(obj, theta, r, cov, free=free)
            what = f"the shape is a liquid's within the noise; k < {k_upper:.3g} at 95 %"
        else:               # towards the rigid sphere: from below
            k_lower = k_lower_bound(obj, theta, r, cov, free=free)
            what = f"the shape is a rigid sphere's within the noise; k > {k_lower:.3g} at 95 %"
        lo, hi = K_BOUND_RANGE
        if k_upper >= hi / 1.0001 or k_lower <= lo * 1.0001:     # the walk met its end
            k_upper = k_lower = math.nan          # the cost hardly changes over the whole range
            what = f"the cost hardly changes from k = {lo:g} to {hi:g}: no bound either"
        warnings.append(f"k is not measured: {what}")
    physical = None
    if gamma is not None:
        R0_m = R0 * length_unit
        K = k * gamma / R0_m
        var_logK = cov[0, 0] + cov[2, 2] - 2 * cov[0, 2]
        physical = {"R0_m": R0_m, "K_Pa": K, "K_Pa_std": K * math.sqrt(max(var_logK, 0.0)),
                    "W_N_per_m": w * gamma, "W_std": std[1] * gamma}
        if "k_bound" in flags:
            physical.update(K_Pa=math.nan, K_Pa_std=math.nan, K_Pa_upper_95=k_upper * gamma / R0_m,
                            K_Pa_lower_95=k_lower * gamma / R0_m)
    if density_difference is not None and bond_free and length_unit is not None:
        physical = dict(physical or {}, **tension_from_bond(theta, cov, density_difference,
                                                             length_unit))
    k_std = math.nan if "k_bound" in flags or unmoved else k * std[0]
    w_std = math.nan if unmoved else float(std[1])
    step = None
    if warm_start is not None and best.start is not None and best is not None and tried == 1:
        step = theta[:3] - np.array([math.log(warm_start.k), warm_start.w, math.log(warm_start.R0)])
    return ProfileFit(k=k, w=w, R0=R0, k_std=k_std, w_std=w_std, R0_std=R0 * std[2],
                      cov=cov, residual_rms=rms, noise=noise, n_points=int(keep.sum()),
                      n_dropped=int((~keep).sum()), library_k=best.start[0], library_w=best.start[1],
                      success=bool(sol.success) and not unmoved, message="; ".join(notes) or "ok",
                      iterations=best.iterations, solution=sol, edge=edge, theta=theta,
                      warnings=warnings, physical=physical, dropped_fraction=dropped,
                      misfit=misfit, k_upper_95=k_upper, k_lower_95=k_lower, flags=flags,
                      step=step, bond=float(theta[6]), bond_std=float(std[6]),
                      **young_angle(w, std[1]))


def _node(library, start, model):
    """The library's solution nearest to ``start`` ``(k, w, R0)``, to warm-start its first
    solve from (a cold solve is the mesh sequence, some 5x a warm one); None without one.
    A start off the grid (a drop's Young w) takes the node of the nearest w at its k."""
    if start is None:
        return None
    k, w = start[0], start[1]
    ks, ws = library.ks, library.ws
    k = ks[np.argmin(np.abs(np.log(ks / k)))]
    w = ws[np.argmin(np.abs(ws - w))]
    return library.node_solution(k, w, model)
