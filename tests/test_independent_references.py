"""The independent references (tests/independent) checked on their own, against closed
forms and identities, so that the package can be checked against them.

Nothing here imports xec_nlp.
"""
import functools
import math

import numpy as np
import pytest
from scipy.integrate import quad, simpson

from independent import young_laplace as yl
from independent.young_laplace import drop_energy, hanging_limit, spherical_cap

V0 = 4.0 * math.pi / 3.0
#: the reference drops, each solved once for the module (tests do not modify them)
sessile_drop = functools.lru_cache(maxsize=None)(yl.sessile_drop)


# ----------------------------------------------------------------------------- helpers

def profile_volume(profile):
    """int pi rho^2 dz over the profile's points (z monotone along it), Simpson."""
    rho, z = profile[::-1, 0], profile[::-1, 1]          # apex first: z falls to 0
    return -simpson(math.pi * rho ** 2, x=z)


def profile_angle(profile, points=7):
    """The contact angle [deg] inside the liquid from the profile's first points: a
    polynomial through them in the point index (evenly spaced in arc length)."""
    t = np.arange(points, dtype=float)
    d_rho = np.polynomial.polynomial.polyfit(t, profile[:points, 0], points - 1)[1]
    d_z = np.polynomial.polynomial.polyfit(t, profile[:points, 1], points - 1)[1]
    return math.degrees(math.atan2(d_z, -d_rho))


def cap_energy(theta_deg, bond):
    """Closed-form energy of the spherical cap of volume 4 pi/3 (any Bo: a trial shape
    at Bo != 0), its int z dV by quadrature of the cap's discs."""
    cap = spherical_cap(theta_deg)
    radius, h, a = cap["apex_radius"], cap["height"], cap["contact_radius"]
    w = 1.0 + math.cos(math.radians(theta_deg))
    area = 2.0 * math.pi * radius * h
    moment = quad(lambda z: z * math.pi * (radius ** 2 - (z + radius - h) ** 2), 0.0, h,
                  epsabs=1e-14, epsrel=1e-13)[0]
    return area + math.pi * a * a * (1.0 - w) - 4.0 * math.pi + bond * moment


def first_order(theta_deg):
    """(dH/dBo, drho0/dBo) at Bo = 0, fixed volume 4 pi/3, derived by hand.

    With phi as the parameter and z measured from the apex towards the glass, the
    Bo = 0 profile is x0 = b sin(phi), z0 = b (1 - cos(phi)); to first order in Bo at
    fixed b, 1/(dphi/ds) = b - Bo (b^3 (1 - c) + X / sin(phi)) (c = cos phi), and
    dx/dphi = cos(phi)/(dphi/ds), dz/dphi = sin(phi)/(dphi/ds) give
        X = -b^3 (1 - c)^2 (1 + 2c) / (6 sin(phi)),
        Z = -b^3 [(1 - c)^2 / 2 - ((1 - c)(2 - c) - 2 ln(2 / (1 + c))) / 6].
    The contact line stays at phi = theta; the volume's first-order change
    V1 = int pi (2 x0 X dz0/dphi + x0^2 dZ/dphi) dphi is cancelled by b = b0 + Bo b1,
    b1 = -V1 b0 / (3 V) (V = pi b^3 (1 - c)^2 (2 + c) / 3).
    """
    t = math.radians(theta_deg)
    b = spherical_cap(theta_deg)["apex_radius"]

    def X(p):
        c = math.cos(p)
        return -b ** 3 * (1 - c) ** 2 * (1 + 2 * c) / (6 * math.sin(p))

    def Z(p):
        c = math.cos(p)
        return -b ** 3 * ((1 - c) ** 2 / 2 - ((1 - c) * (2 - c) - 2 * math.log(2 / (1 + c))) / 6)

    def dZ(p):
        c, s = math.cos(p), math.sin(p)
        return -b ** 3 * s * (1 - c) + b ** 3 * (1 - c) ** 2 * (1 + 2 * c) / (6 * s)

    v1 = quad(lambda p: math.pi * (2 * b * math.sin(p) * X(p) * b * math.sin(p)
                                   + (b * math.sin(p)) ** 2 * dZ(p)), 0.0, t,
              epsabs=1e-14, epsrel=1e-13)[0]
    b1 = -v1 * b / (3.0 * V0)
    return (1 - math.cos(t)) * b1 + Z(t), math.sin(t) * b1 + X(t)


# ----------------------------------------------------------------------------- Bo = 0

@pytest.mark.parametrize("theta", [20.0, 60.0, 90.0, 135.0, 170.0])
def test_zero_bond_is_the_spherical_cap(theta):
    drop, cap = sessile_drop(theta, 0.0), spherical_cap(theta)
    c = math.cos(math.radians(theta))
    radius = (4.0 / ((1 - c) ** 2 * (2 + c))) ** (1.0 / 3.0)
    assert cap["apex_radius"] == pytest.approx(radius, rel=1e-14)
    assert drop["apex_radius"] == pytest.approx(radius, abs=1e-8)
    assert drop["height"] == pytest.approx(radius * (1 - c), abs=1e-8)
    assert drop["contact_radius"] == pytest.approx(radius * math.sin(math.radians(theta)), abs=1e-8)
    assert drop["volume"] == pytest.approx(V0, abs=1e-9)
    assert drop["free_area"] == pytest.approx(2 * math.pi * radius ** 2 * (1 - c), abs=1e-8)
    # every point of the profile on the cap's sphere, centre on the axis at height -R c
    r = np.hypot(drop["profile"][:, 0], drop["profile"][:, 1] + radius * c)
    assert np.max(np.abs(r - radius)) < 1e-8
    assert drop_energy(drop, 0.0) == pytest.approx(cap_energy(theta, 0.0), abs=1e-8)


def test_tiny_bond_is_the_cap_to_first_order():
    cap = spherical_cap(60.0)
    drop = sessile_drop(60.0, 1e-9)
    assert drop["height"] == pytest.approx(cap["height"], abs=1e-8)
    assert drop["contact_radius"] == pytest.approx(cap["contact_radius"], abs=1e-8)


# ----------------------------------------------------------------------------- small Bo

@pytest.mark.parametrize("theta", [40.0, 90.0, 150.0])
def test_small_bond_matches_the_first_order_perturbation(theta):
    """The height's and contact radius's slopes in Bo at 0, derived by hand
    (first_order), against the ODE's: one-sided differences, Richardson-extrapolated (O(eps^2))"""
    eps = 1e-3
    cap = spherical_cap(theta)
    h1, r1 = first_order(theta)
    d = {}
    for e in (eps, eps / 2):
        drop = sessile_drop(theta, e)
        d[e] = ((drop["height"] - cap["height"]) / e,
                (drop["contact_radius"] - cap["contact_radius"]) / e)
    dh = 2 * d[eps / 2][0] - d[eps][0]
    dr = 2 * d[eps / 2][1] - d[eps][1]
    assert dh == pytest.approx(h1, rel=1e-5)
    assert dr == pytest.approx(r1, rel=1e-5)
    assert h1 < 0 < r1                                     # gravity flattens the drop


# ----------------------------------------------------------------------------- large Bo

def test_large_bond_tends_to_the_puddle():
    """The puddle's height tends to 2 sin(theta/2) / sqrt(Bo) (the 2-D meniscus), with
    the first correction derived by hand: in capillary units d(-cos phi)/dz = z -
    sin(phi)/x along the edge, x ~ rho0 there, so H^2/2 = 1 - cos(theta) + int sin(phi)
    dz / rho0 with the 2-D edge's int_0^theta sin(phi)^2 / (2 sin(phi/2)) dphi =
    4/3 (1 - cos^3(theta/2)):  H = H_2D (1 + (1 - cos^3(theta/2)) / (3 sqrt(Bo) rho0
    sin^2(theta/2))) + O(1/(sqrt(Bo) rho0)^2).  The 2-D error falls with Bo like
    1/(sqrt(Bo) rho0) (past a maximum near Bo ~ 5); the corrected one is far smaller."""
    for theta in (30.0, 90.0):
        half = math.radians(theta) / 2
        plain, corrected = [], []
        for bond in (12.0, 30.0):
            drop = sessile_drop(theta, bond)
            h2d = 2 * math.sin(half) / math.sqrt(bond)
            edge = math.sqrt(bond) * drop["contact_radius"]
            plain.append(drop["height"] / h2d - 1)
            corrected.append(drop["height"] / (h2d * (1 + (1 - math.cos(half) ** 3)
                                                     / (3 * edge * math.sin(half) ** 2))) - 1)
            first = (1 - math.cos(half) ** 3) / (3 * math.sin(half) ** 2)
            assert abs(plain[-1] * edge - first) < 0.05
        assert all(a > b > 0 for a, b in zip(plain, plain[1:])), plain
        assert abs(corrected[-1]) < 2e-3 and abs(corrected[-1]) < 0.05 * plain[-1], corrected


def test_an_extreme_puddle_holds_its_volume():
    """theta = 5 deg at Bo = 20: the apex radius is ~1e16 (the flat top's z and phi that
    small), yet the volume is held and the height is near the 2-D puddle's."""
    drop = sessile_drop(5.0, 20.0)
    assert drop["apex_radius"] > 1e12
    assert drop["volume"] == pytest.approx(V0, abs=1e-9)
    assert drop["height"] * math.sqrt(20.0) / (2 * math.sin(math.radians(2.5))) == pytest.approx(
        1.0, abs=0.03)


# ----------------------------------------------------------------------------- consistency

@pytest.mark.parametrize("theta, bond", [(30.0, 3.0), (120.0, 1.0), (150.0, 0.05), (90.0, -0.5)])
def test_profile_volume_angle_and_force_balance(theta, bond):
    """The returned profile's volume and contact angle recomputed from its points; the
    vertical force balance 2 pi rho0 sin(theta) = pi rho0^2 (2/b + Bo H) - Bo V (the
    pressure on the wetted disc, the line's pull and the weight)."""
    drop = sessile_drop(theta, bond, points=2001)
    p = drop["profile"]
    assert p.shape == (2001, 2)
    assert p[0, 0] == drop["contact_radius"] and p[0, 1] == 0.0
    assert p[-1, 0] == 0.0 and p[-1, 1] == pytest.approx(drop["height"], abs=1e-14)
    assert np.all(np.diff(p[:, 1]) > 0)                    # z rises to the apex
    assert profile_volume(p) == pytest.approx(V0, abs=1e-7)
    assert profile_angle(p) == pytest.approx(theta, abs=1e-6)
    assert drop["volume"] == pytest.approx(V0, abs=1e-9)
    r0, b, h = drop["contact_radius"], drop["apex_radius"], drop["height"]
    lhs = 2 * math.pi * r0 * math.sin(math.radians(theta))
    rhs = math.pi * r0 ** 2 * (2 / b + bond * h) - bond * drop["volume"]
    assert lhs == pytest.approx(rhs, abs=1e-9)
    # area and int z dV from the points too
    seg = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
    area = np.sum(math.pi * (p[1:, 0] + p[:-1, 0]) * seg)
    assert area == pytest.approx(drop["free_area"], rel=1e-5)
    moment = -simpson(math.pi * p[::-1, 0] ** 2 * p[::-1, 1], x=p[::-1, 1])
    assert moment == pytest.approx(drop["z_moment"], abs=1e-7)


@pytest.mark.parametrize("theta, bond", [(45.0, 2.0), (135.0, 0.5)])
def test_a_second_integration_in_phi_agrees(theta, bond):
    """The same physics integrated another way: phi as the variable (monotone on a
    sessile drop), LSODA via odeint, from the apex's series to phi = theta exactly (no
    event), with the b found: height, contact radius and volume agree."""
    from scipy.integrate import odeint
    drop = sessile_drop(theta, bond)
    b = drop["apex_radius"]

    def rhs(y, phi):
        x, z = y[0], y[1]
        kappa = 2.0 / b + bond * z - math.sin(phi) / x
        ds = 1.0 / kappa
        return [math.cos(phi) * ds, math.sin(phi) * ds, math.pi * x * x * math.sin(phi) * ds]

    phi0 = 1e-5
    s0 = b * phi0                              # to leading order; the next term is O(phi0^3)
    y0 = [b * math.sin(phi0), b * (1 - math.cos(phi0)), math.pi * s0 ** 4 / (4 * b)]
    x, z, v = odeint(rhs, y0, [phi0, math.radians(theta)], rtol=1e-12, atol=1e-14,
                     mxstep=100000)[-1]
    assert z == pytest.approx(drop["height"], abs=1e-8)
    assert x == pytest.approx(drop["contact_radius"], abs=1e-8)
    assert v == pytest.approx(V0, abs=1e-8)


def test_theta_above_90_profile_is_not_monotone_in_rho():
    p = sessile_drop(150.0, 0.3)["profile"]
    assert p[:, 0].max() > p[0, 0] + 0.1                   # the belly overhangs the contact line


def test_tolerance_refinement(monkeypatch):
    ref = sessile_drop(90.0, 1.0)
    monkeypatch.setattr(yl, "RTOL", 1e-9)
    monkeypatch.setattr(yl, "ATOL", 1e-11)
    loose = yl.sessile_drop(90.0, 1.0)
    for key in ("height", "contact_radius", "apex_radius", "free_area", "z_moment"):
        assert loose[key] == pytest.approx(ref[key], abs=1e-8), key


@pytest.mark.parametrize("theta", [0.0, 180.0, -5.0])
def test_bad_angles(theta):
    with pytest.raises(ValueError, match="theta_deg"):
        yl.sessile_drop(theta, 0.1)


# ----------------------------------------------------------------------------- energy

@pytest.mark.parametrize("theta, bond", [(60.0, 1.0), (120.0, 0.3)])
def test_the_drop_minimises_its_energy(theta, bond):
    """Perturbing b at fixed volume (the Young-Laplace drops of nearby angles, priced
    against the same glass w = 1 + cos theta) raises the energy, to second order; the
    spherical cap of the same volume and angle (not an equilibrium at Bo > 0) costs more."""
    drop = sessile_drop(theta, bond)
    w = 1.0 + math.cos(math.radians(theta))
    e0 = drop_energy(drop, bond)
    d = 2.0
    e_lo = drop_energy(sessile_drop(theta - d, bond), bond, w=w)
    e_hi = drop_energy(sessile_drop(theta + d, bond), bond, w=w)
    assert e_lo > e0 and e_hi > e0
    # stationary: the first-order change (e_hi - e_lo) / 2 is third order, far below the
    # second-order rise
    assert abs(e_hi - e_lo) / 2 < 0.1 * (e_lo + e_hi - 2 * e0)
    assert cap_energy(theta, bond) > e0 + 1e-4


def test_energy_slope_in_bond_is_the_moment():
    """dE/dBo = int z dV at equilibrium (the shape's change costs nothing to first order)."""
    d = 1e-3
    e = [drop_energy(sessile_drop(90.0, 1.0 + s), 1.0 + s) for s in (-d, d)]
    assert (e[1] - e[0]) / (2 * d) == pytest.approx(sessile_drop(90.0, 1.0)["z_moment"], rel=1e-5)


# ----------------------------------------------------------------------------- hanging drops

def test_hanging_drops_limit_and_consistency():
    theta = 90.0
    limit = hanging_limit(theta)
    assert -1.5 < limit < -0.5
    # Bo -> 0-: the cap, from the other side than Bo -> 0+ and continuous through 0
    cap = spherical_cap(theta)
    h_minus = sessile_drop(theta, -1e-4)["height"]
    h_plus = sessile_drop(theta, 1e-4)["height"]
    assert h_minus == pytest.approx(cap["height"], abs=1e-4)
    assert (h_minus - cap["height"]) == pytest.approx(-(h_plus - cap["height"]), rel=1e-3)
    assert h_minus > cap["height"]                         # hanging: gravity stretches it
    # inside the limit: an equilibrium of the right volume and angle, on either branch
    drops = [sessile_drop(theta, f * limit, points=2001) for f in (0.4, 0.95, 0.999)]
    for drop, f in zip(drops, (0.4, 0.95, 0.999)):
        r0, b, h = drop["contact_radius"], drop["apex_radius"], drop["height"]
        # the force balance
        assert 2 * math.pi * r0 * math.sin(math.radians(theta)) == pytest.approx(
            math.pi * r0 ** 2 * (2 / b + f * limit * h) - f * limit * V0, abs=1e-9)
        assert drop["volume"] == pytest.approx(V0, abs=1e-8)
        assert profile_volume(drop["profile"]) == pytest.approx(V0, abs=1e-6)
        assert profile_angle(drop["profile"]) == pytest.approx(theta, abs=1e-5)
    assert [d["branch"] for d in drops] == [1, 2, 2]
    # on branch 2 the drop bulges wider than its contact disc
    assert drops[2]["profile"][:, 0].max() > drops[2]["contact_radius"] + 0.01
    # the height grows towards the limit
    heights = [h_minus] + [d["height"] for d in drops]
    assert all(a < b for a, b in zip(heights, heights[1:]))
    with pytest.raises(ValueError, match="hanging_limit"):
        yl.sessile_drop(theta, 1.001 * limit)
    # the first crossing alone ends before the family's fold
    first = hanging_limit(theta, first_crossing=True)
    assert 0.95 * limit < first < 0.4 * limit               # between the drops of branches 1 and 2
    assert yl.sessile_drop(theta, 0.99 * first, first_crossing=True)["branch"] == 1
    with pytest.raises(ValueError, match="first crossing"):
        yl.sessile_drop(theta, 1.01 * first, first_crossing=True)


# ----------------------------------------------------------------------------- goniometer

from independent.goniometer import fill_polygon, render  # noqa: E402


def crossings(values, level):
    """Sub-pixel positions where ``values`` (a row or column) crosses ``level``."""
    v = np.asarray(values, dtype=float) - level
    above = v > 0
    i = np.flatnonzero(above[:-1] != above[1:])
    return i + v[i] / (v[i] - v[i + 1])


def test_fill_polygon_area_and_antialiasing():
    square = np.array([[10.3, 5.2], [30.3, 5.2], [30.3, 17.7], [10.3, 17.7]])
    cover = fill_polygon(square, (30, 40))
    assert cover.sum() == pytest.approx(20.0 * 12.5, abs=0.5)
    assert set(np.unique(cover)) <= set(np.arange(17) / 16)        # 4 x 4 samples a pixel
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    disc = np.column_stack([20 + 9.5 * np.cos(t), 15 + 9.5 * np.sin(t)])
    assert fill_polygon(disc, (30, 40)).sum() == pytest.approx(math.pi * 9.5 ** 2, rel=3e-3)


@pytest.mark.parametrize("theta, bond, r0_px", [(60.0, 0.3, 120.0), (120.0, 1.0, 90.0)])
def test_rendered_drop_meets_the_slab_at_the_truth_contact_points(theta, bond, r0_px):
    """In the rows just above the baseline the dark run's ends (the half-grey crossings)
    follow the profile; extrapolated to the baseline they land on the truth's contact
    points within 0.5 px."""
    img, truth = render([{"theta": theta, "bond": bond}], R0_px=r0_px, psf=0.0, noise=None,
                        bits=None, baseline_row=300.4)
    drop = truth["drops"][0]
    g = truth["greys"]
    base = truth["baseline_row"]
    left, right, heights = [], [], []
    for row in range(int(math.floor(base)) - 8, int(math.floor(base - 1.0)) + 1):
        xs = crossings(img[row], 0.5 * (g["air"] + g["drop"]))
        assert len(xs) == 2, (row, xs)
        left.append(xs[0]), right.append(xs[1]), heights.append(base - row)
        # the profile's half-width at this height
        p = drop["profile"]
        k = np.argmin(np.abs(p[:20, 1] * r0_px - (base - row)))
        assert xs[1] - drop["centre"][0] == pytest.approx(p[k, 0] * r0_px, abs=0.35)
    for side, truth_point in ((left, drop["contact_left"]), (right, drop["contact_right"])):
        fit = np.polynomial.polynomial.polyfit(heights, side, 2)
        assert fit[0] == pytest.approx(truth_point[0], abs=0.5)
    assert drop["contact_left"][1] == drop["contact_right"][1] == pytest.approx(base)


@pytest.mark.parametrize("tilt", [0.0, 1.5])
def test_slab_and_stage_lines_where_the_truth_says(tilt):
    img, truth = render([{"theta": 90.0, "bond": 0.3}], R0_px=80.0, tilt_deg=tilt, psf=1.0,
                        noise=None, bits=None, haze_width=0.0)
    g = truth["greys"]
    rows, cols = img.shape

    def line_row(line, col):
        (c0, r0), (c1, r1) = line
        return r0 + (col - c0) * (r1 - r0) / (c1 - c0)

    (corner,) = truth["slab_corners"]                    # the slab runs off the right border
    assert truth["slab_top"][1][0] == pytest.approx(cols - 0.5)
    found = []
    for col in range(int(corner[0]) + 10, cols - 5, 7):  # slab, away from the drop
        if abs(col - truth["drops"][0]["centre"][0]) < 110:
            continue
        xs = crossings(img[:, col], 0.5 * (g["air"] + g["slab"]))
        found.append(xs[0] - line_row(truth["slab_top"], col))
    assert len(found) > 20 and np.max(np.abs(found)) < 0.3, found
    # the stage's top line shows where the slab does not stand on it
    stage_end = truth["stage_top"][0]
    for col in range(int(stage_end[0]) + 3, int(corner[0]) - 3):
        xs = crossings(img[:, col], 0.5 * (g["air"] + g["stage"]))
        assert xs[0] == pytest.approx(line_row(truth["stage_top"], col), abs=0.3)
    (c0, r0), (c1, r1) = truth["slab_top"]
    slope = (r1 - r0) / (c1 - c0)
    assert slope == pytest.approx(-math.tan(math.radians(tilt)), abs=1e-12)


def test_render_is_deterministic_with_a_seed():
    kw = dict(drops=[{"theta": 45.0, "bond": 0.5}, {"theta": 100.0, "bond": 0.5, "R0_px": 60}],
              R0_px=70.0, tilt_deg=0.7, reflection=0.3, spot=0.4, noise="poisson",
              slab_span=(60.0, 600.0), stage_span=(90.0, 630.0))
    a, ta = render(seed=3, **kw)
    assert len(ta["slab_corners"]) == 2                   # the slab ends inside the frame
    b, _ = render(seed=3, **kw)
    c, _ = render(seed=4, **kw)
    assert a.dtype == np.uint8 and np.array_equal(a, b) and not np.array_equal(a, c)
    assert len(ta["drops"]) == 2
    kw["noise"] = "gaussian"
    d16, _ = render(seed=3, bits=16, **kw)
    assert d16.dtype == np.uint16 and d16.max() > 255


def test_needle_spot_reflection_and_border():
    common = dict(drops=[{"theta": 70.0, "bond": 0.2, "col": 250.0}], R0_px=90.0, psf=0.8,
                  noise=None, bits=None, haze_width=0.0)
    touching, t = render(needle="touching", spot=0.5, reflection=0.35, **common)
    above, _ = render(needle="above", **common)
    plain, _ = render(**common)
    drop, g = t["drops"][0], t["greys"]
    col = int(round(drop["apex"][0]))
    apex_row = int(round(drop["apex"][1]))
    mid = 0.5 * (g["air"] + g["needle"])
    assert touching[: apex_row + 5, col].max() < mid          # needle into the drop: no air
    assert above[: apex_row + 5, col].max() > mid             # an air gap under the needle
    assert t["needle"]["touching"]
    assert t["needle"]["left"][1] == pytest.approx(apex_row + 2, abs=1.0)
    centre_row = int(round(drop["apex"][1] + drop["height_px"] / 2))
    assert touching[centre_row, col] > plain[centre_row, col] + 0.2   # the bright spot
    below = int(round(t["baseline_row"] + 10))
    assert touching[below, col] < plain[below, col] - 0.02            # the mirror image
    # a drop near the border: its contact points close to the frame's edge, still on the slab
    img, tb = render([{"theta": 60.0, "bond": 0.3, "col": 500.0}], R0_px=80.0)
    assert 639.5 - tb["drops"][0]["contact_right"][0] < 10
    with pytest.raises(ValueError, match="slab"):
        render([{"theta": 60.0, "bond": 0.3, "col": 60.0}], R0_px=80.0)
