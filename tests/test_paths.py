"""Tests of usvlos.paths: geometry, projection, progress tracking, validation."""

import dataclasses
import doctest
import math
import time

import numba
import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import usvlos.paths as P
from usvlos.paths import (
    ARC,
    G0,
    G1,
    KAPPA,
    KIND,
    LAM,
    LEN,
    LINE,
    NCOL,
    RAD,
    S0,
    X0,
    X1,
    Y0,
    Y1,
    Circle,
    Line,
    SampledCurve,
    Waypoints,
    _point_at,
    _project_global,
    _project_window,
    lawnmower,
    project,
    ssa,
)

PROPS = settings(max_examples=60, deadline=None, derandomize=True,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

# ----------------------------------------------------------------------------
# strategies and helpers
# ----------------------------------------------------------------------------
coord = st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False, allow_infinity=False)


@st.composite
def lines(draw):
    start = (draw(coord), draw(coord))
    return Line.from_heading(start, draw(angle), draw(st.floats(1.0, 200.0)))


@st.composite
def circles(draw):
    return Circle(center=(draw(coord), draw(coord)), radius=draw(st.floats(0.5, 100.0)),
                  clockwise=draw(st.booleans()), start_angle=draw(st.floats(-10.0, 10.0)))


def _corner_angles(pts):
    d = np.diff(pts, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    th = np.concatenate([[0.0], ssa(h[1:] - h[:-1]), [0.0]])
    return np.hypot(d[:, 0], d[:, 1]), np.where(np.abs(th) < 1e-12, 0.0, th)  # collinear: no fillet


def _max_fit_radius(pts):
    L, th = _corner_angles(pts)
    t = np.tan(np.abs(th) / 2.0)
    den = t[:-1] + t[1:]
    return float(np.min(np.where(den > 0, L / np.where(den > 0, den, 1.0), np.inf)))


@st.composite
def waypoint_points(draw):
    nlegs = draw(st.integers(2, 5))
    h = draw(angle)
    p = np.array([draw(coord), draw(coord)])
    pts = [p.copy()]
    for k in range(nlegs):
        if k:
            turn = draw(st.one_of(st.just(0.0), st.floats(5.0, 150.0), st.floats(-150.0, -5.0)))
            h += math.radians(turn)
        p = p + draw(st.floats(20.0, 100.0)) * np.array([math.cos(h), math.sin(h)])
        pts.append(p.copy())
    return np.array(pts)


@st.composite
def filleted(draw):
    pts = draw(waypoint_points())
    rmax = _max_fit_radius(pts)
    assume(np.isfinite(rmax))          # at least one real corner
    r = min(draw(st.floats(0.05, 0.95)) * rmax, 200.0)
    assume(r >= 0.5)
    return Waypoints(pts, turn_radius=r)


@st.composite
def sharp(draw):
    return Waypoints(draw(waypoint_points()))


smooth_paths = st.one_of(lines(), circles(), filleted())
all_paths = st.one_of(lines(), circles(), filleted(), sharp())


def dense(path, n=2000):
    s = np.linspace(0.0, path.length, n, endpoint=not path.closed)
    x, y, g, k, i = path.point_at(s)
    return s, x, y, g, k


def min_radius(path):
    k = np.abs(path.segments[:, KAPPA])
    return 1.0 / k.max() if k.max() > 0 else np.inf


def _qpoint(path, u, v):
    _, x, y, _, _ = dense(path, 200)
    return x.min() - 20 + u * (np.ptp(x) + 40), y.min() - 20 + v * (np.ptp(y) + 40)


unit = st.floats(0.0, 1.0)


# ----------------------------------------------------------------------------
# ssa
# ----------------------------------------------------------------------------
@PROPS
@given(st.floats(-1e8, 1e8, allow_nan=False))
def test_ssa_range_and_equivalence(a):
    r = ssa(a)
    assert isinstance(r, float)
    assert -math.pi <= r < math.pi
    k = (a - r) / (2 * math.pi)
    assert abs(k - round(k)) * 2 * math.pi <= 8 * np.spacing(abs(a) + math.pi) + 1e-15
    assert ssa(np.array([a, a]))[1] == r


def test_ssa_edges_arrays_and_njit():
    for a in (math.pi, -math.pi, np.nextafter(-math.pi, -10.0), np.nextafter(math.pi, 10.0),
              3 * math.pi, -3 * math.pi, 0.0, 1e-300, -1e-300):
        r = ssa(a)
        assert -math.pi <= r < math.pi
        assert abs(math.sin(r) - math.sin(a)) < 1e-12 and abs(math.cos(r) - math.cos(a)) < 1e-12
    assert ssa(math.pi) == -math.pi
    a = np.linspace(-50, 50, 1001).reshape(7, 11, 13)
    assert ssa(a).shape == a.shape
    np.testing.assert_array_equal(ssa(a).ravel(), [ssa(v) for v in a.ravel()])

    @numba.njit
    def f(x, arr):
        return ssa(x), ssa(arr)

    v = np.linspace(-20, 20, 401)
    rs, ra = f(7.0, v)
    assert abs(rs - ssa(7.0)) < 1e-15
    np.testing.assert_allclose(ra, ssa(v), atol=1e-14, rtol=0)
    assert np.all((ra >= -math.pi) & (ra < math.pi))


# ----------------------------------------------------------------------------
# segment-table invariants
# ----------------------------------------------------------------------------
@numba.njit
def _nb_sin_cos(g):
    return np.sin(g), np.cos(g)            # as the projection kernels compute them


@PROPS
@given(all_paths)
def test_segment_table_invariants(path):
    seg = path.segments
    assert seg.dtype == np.float64 and seg.ndim == 2 and seg.shape[1] == NCOL == 19
    assert not seg.flags.writeable
    # the derived columns: the kernels' own formulas, to the bit
    line = seg[:, KIND] == LINE
    np.testing.assert_array_equal(seg[line, P.UX], (seg[line, X1] - seg[line, X0]) / seg[line, LEN])
    np.testing.assert_array_equal(seg[line, P.UY], (seg[line, Y1] - seg[line, Y0]) / seg[line, LEN])
    for i in range(seg.shape[0]):
        if seg[i, KIND] == LINE and seg[i, G0] == seg[i, G1]:
            g = P._eval_segment(seg, i, 0.5 * seg[i, LEN])[2]
            assert (seg[i, P.SG], seg[i, P.CG]) == _nb_sin_cos(g)
        else:
            assert np.isnan(seg[i, P.SG]) and np.isnan(seg[i, P.CG])
    assert seg[0, S0] == 0.0
    np.testing.assert_array_equal(seg[1:, S0], seg[:-1, S0] + seg[:-1, LEN])
    assert path.length == seg[-1, S0] + seg[-1, LEN]
    assert np.all(seg[:, LEN] > 0)
    arc = seg[:, KIND] == ARC
    assert np.all(arc | (seg[:, KIND] == LINE))
    np.testing.assert_allclose(seg[arc, KAPPA], seg[arc, LAM] / seg[arc, RAD])
    # the table's start/end columns match the evaluated geometry
    for i in range(seg.shape[0]):
        xa, ya, ga, _, ia = _point_at(seg, path.closed, path.length, seg[i, S0])
        assert ia == i
        s_end = seg[i, S0] + seg[i, LEN]
        if path.closed:
            s_end *= 1 - 1e-15            # s = length wraps to s = 0
        xb, yb, gb, _, _ = path.point_at(s_end)
        assert math.hypot(xa - seg[i, X0], ya - seg[i, Y0]) < 1e-9 * max(1.0, path.length)
        assert abs(ssa(ga - seg[i, G0])) < 1e-9
        assert math.hypot(xb - seg[i, X1], yb - seg[i, Y1]) < 1e-7 * max(1.0, path.length)
    # filleted paths are G1-continuous: position and tangent
    if isinstance(path, Waypoints) and path.turn_radius is not None:
        gap = np.hypot(seg[1:, X0] - seg[:-1, X1], seg[1:, Y0] - seg[:-1, Y1])
        assert np.all(gap < 1e-9 * max(1.0, path.length))
        assert np.all(np.abs(ssa(seg[1:, G0] - seg[:-1, G1])) < 1e-9)


# ----------------------------------------------------------------------------
# global projection
# ----------------------------------------------------------------------------
@PROPS
@given(all_paths, unit, unit)
def test_global_projection_is_closest(path, u, v):
    x, y = _qpoint(path, u, v)
    s, xp, yp, gp, kp, ye, i = _project_global(path.segments, path.closed, path.length, x, y)
    d = math.hypot(x - xp, y - yp)
    _, xs, ys, _, _ = dense(path)
    dmin = np.min(np.hypot(xs - x, ys - y))
    res = path.length / 1999
    assert d <= dmin + 1e-6
    assert d >= dmin - res / 2 - 1e-6
    # the returned point is the path point at s
    x2, y2, g2, k2, _ = path.point_at(s)
    assert math.hypot(x2 - xp, y2 - yp) < 1e-9 * max(1.0, path.length)
    at_sharp_corner = (isinstance(path, Waypoints) and path.turn_radius is None
                       and np.any(np.abs(path.segments[1:, S0] - s) < 1e-9))
    if at_sharp_corner:   # the tangent there is that of the outgoing leg (the row returned)
        assert abs(ssa(gp - path.segments[i, G0])) < 1e-12 and i > 0
    else:
        assert abs(ssa(g2 - gp)) < 1e-9 and abs(k2 - kp) < 1e-12
    assert 0.0 <= s <= path.length and (s < path.length or not path.closed)
    # the y_e formula with the returned tangent
    assert abs(ye - (-(x - xp) * math.sin(gp) + (y - yp) * math.cos(gp))) < 1e-12 * (1 + d)


@PROPS
@given(smooth_paths, unit, unit)
def test_abs_cross_track_error_is_distance(path, u, v):
    x, y = _qpoint(path, u, v)
    p = path.project(x, y, track=False)
    d = math.hypot(x - p.x_p, y - p.y_p)
    clamped = (not path.closed) and (p.s <= 0.0 or p.s >= path.length)
    if not clamped:
        assert abs(abs(p.y_e) - d) <= 1e-7 * (1.0 + d)
    else:  # past an end: y_e uses the end tangent, |y_e| <= distance
        assert abs(p.y_e) <= d + 1e-9


@PROPS
@given(smooth_paths, st.floats(0.02, 0.98), st.floats(-1.0, 1.0))
def test_cross_track_sign_right_hand_normal(path, frac, f):
    s0 = frac * path.length
    x, y, g, k, _ = path.point_at(s0)
    d = f * min(2.0, 0.5 * min_radius(path))
    qx, qy = x + d * math.cos(g + math.pi / 2), y + d * math.sin(g + math.pi / 2)
    w = min(1.0, 0.5 * min_radius(path))
    p = path.project(qx, qy, s_prev=s0, back=w, ahead=w)
    assert abs(p.y_e - d) <= 1e-9 * (1 + abs(d)) + 1e-12 * path.length
    assert abs(p.s - s0) <= 1e-7 * max(1.0, path.length)
    if isinstance(path, (Line, Circle)):  # here the local closest point is also the global one
        q = path.project(qx, qy, track=False)
        assert abs(q.y_e - d) <= 1e-9 * (1 + abs(d)) + 1e-12 * path.length


def test_cross_track_sign_examples():
    north = Line((0.0, 0.0), (100.0, 0.0))
    assert north.project(10.0, 3.0).y_e == pytest.approx(3.0)      # east of a northbound line
    assert north.project(10.0, -3.0).y_e == pytest.approx(-3.0)
    east = Line((0.0, 0.0), (0.0, 100.0))
    assert east.project(-2.0, 10.0).y_e == pytest.approx(2.0)      # south of an eastbound line
    cw = Circle(center=(0.0, 0.0), radius=10.0, clockwise=True)
    ccw = Circle(center=(0.0, 0.0), radius=10.0, clockwise=False)
    assert cw.project(5.0, 0.0).y_e == pytest.approx(5.0)          # inside a cw circle: starboard
    assert ccw.project(5.0, 0.0).y_e == pytest.approx(-5.0)        # inside a ccw circle: port
    assert cw.project(12.0, 0.0).y_e == pytest.approx(-2.0)


# ----------------------------------------------------------------------------
# curvature and tangent
# ----------------------------------------------------------------------------
@PROPS
@given(circles())
def test_circle_curvature_and_tangent(c):
    s, x, y, g, k = dense(c, 500)
    expected = (1.0 if c.clockwise else -1.0) / c.radius
    np.testing.assert_allclose(k, expected, rtol=1e-14)
    assert c.max_curvature == pytest.approx(1.0 / c.radius)
    np.testing.assert_allclose(c.arc_curvatures(), [expected])
    np.testing.assert_allclose(np.hypot(x - c.center[0], y - c.center[1]), c.radius, rtol=1e-12)
    az = np.arctan2(y - c.center[1], x - c.center[0])
    lam = 1.0 if c.clockwise else -1.0
    np.testing.assert_allclose(ssa(g - az - lam * math.pi / 2), 0.0, atol=1e-9)
    # clockwise in NED: azimuth increases with s
    daz = ssa(np.diff(az))
    assert np.all(np.sign(daz) == lam)
    x0, y0, _, _, _ = c.point_at(0.0)
    assert ssa(math.atan2(y0 - c.center[1], x0 - c.center[0]) - c.start_angle) == pytest.approx(0.0, abs=1e-9)


@PROPS
@given(st.one_of(circles(), filleted(), lines()), st.floats(0.0, 1.0))
def test_kappa_is_dgamma_ds_and_gamma_is_direction(path, frac):
    """Finite differences inside one row: kappa = dgamma/ds, gamma = atan2(dy/ds, dx/ds)."""
    seg = path.segments
    i = min(int(frac * seg.shape[0]), seg.shape[0] - 1)
    h = min(1e-4, 0.1 * seg[i, LEN])
    s = seg[i, S0] + 0.5 * seg[i, LEN]
    xa, ya, ga, _, _ = path.point_at(s - h)
    xb, yb, gb, _, _ = path.point_at(s + h)
    _, _, g, k, j = path.point_at(s)
    assert j == i
    assert abs(ssa(gb - ga) / (2 * h) - k) <= 1e-6 * max(1.0, abs(k)) + 1e-7
    assert abs(ssa(math.atan2(yb - ya, xb - xa) - g)) <= 1e-6


@PROPS
@given(filleted())
def test_fillet_curvature_signs(wp):
    seg = wp.segments
    _, th = _corner_angles(wp.points)
    corners = th[th != 0.0]
    arcs = seg[seg[:, KIND] == ARC]
    assert arcs.shape[0] == corners.size
    np.testing.assert_array_equal(np.sign(arcs[:, KAPPA]), np.sign(corners))
    np.testing.assert_allclose(np.abs(arcs[:, KAPPA]), 1.0 / wp.turn_radius, rtol=1e-14)
    np.testing.assert_allclose(arcs[:, LEN], wp.turn_radius * np.abs(corners), rtol=1e-12)
    np.testing.assert_array_equal(seg[seg[:, KIND] == LINE, KAPPA], 0.0)
    assert wp.max_curvature == pytest.approx(1.0 / wp.turn_radius)
    # sampled curvature: >0 exactly on starboard fillets, <0 on port ones, 0 on straight legs
    df = wp.sample(wp.length / 997)
    x, y, g, k, i = wp.point_at(df["s"].to_numpy())
    kind = seg[i, KIND]
    assert np.all(k[kind == LINE] == 0.0)
    np.testing.assert_array_equal(np.sign(k[kind == ARC]), seg[i[kind == ARC], LAM])


def test_starboard_and_port_fillets():
    star = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)   # north then east
    port = Waypoints([(0, 0), (100, 0), (100, -100)], turn_radius=10.0)  # north then west
    assert star.segments[1, KIND] == ARC and star.segments[1, LAM] == 1.0
    assert star.segments[1, KAPPA] == pytest.approx(0.1)
    assert port.segments[1, LAM] == -1.0 and port.segments[1, KAPPA] == pytest.approx(-0.1)
    # centre of the starboard fillet is on the starboard (east) side of the first leg
    assert (star.segments[1, P.CX], star.segments[1, P.CY]) == pytest.approx((90.0, 10.0))
    assert (port.segments[1, P.CX], port.segments[1, P.CY]) == pytest.approx((90.0, -10.0))
    sharp_wp = Waypoints([(0, 0), (100, 0), (100, 100)])
    assert sharp_wp.max_curvature == 0.0 and sharp_wp.arc_curvatures().size == 0
    np.testing.assert_array_equal(sharp_wp.segments[:, KAPPA], 0.0)


def test_collinear_corner_gets_no_fillet():
    wp = Waypoints([(0, 0), (50, 0), (100, 0), (100, 50)], turn_radius=5.0)
    kinds = wp.segments[:, KIND].tolist()
    assert kinds == [LINE, LINE, ARC, LINE]
    assert wp.length == pytest.approx(150 - 10 + 5 * math.pi / 2)


# ----------------------------------------------------------------------------
# lengths and sampling
# ----------------------------------------------------------------------------
def test_l_shape_length_and_sampling():
    wp = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)
    assert wp.length == pytest.approx(200 - 20 + 5 * math.pi, rel=1e-14)
    np.testing.assert_array_equal(wp.points, [[0, 0], [100, 0], [100, 100]])
    ds = 0.5
    df = wp.sample(ds)
    assert list(df.columns) == ["s", "x", "y", "gamma", "kappa"]
    s = df["s"].to_numpy()
    assert s[0] == 0.0 and s[-1] == wp.length
    np.testing.assert_allclose(np.diff(s)[:-1], ds, rtol=1e-12)
    assert 0 < s[-1] - s[-2] <= ds
    assert (df.x.iloc[0], df.y.iloc[0]) == (0.0, 0.0)
    assert (df.x.iloc[-1], df.y.iloc[-1]) == pytest.approx((100.0, 100.0), abs=1e-12)
    step = np.hypot(np.diff(df.x), np.diff(df.y))[:-1]
    # chord of ds on a straight part is ds, on the R=10 arc 2 R sin(ds / 2R)
    assert np.all(step <= ds + 1e-12)
    assert np.all(step >= 2 * 10 * math.sin(ds / 20) - 1e-12)
    fine = wp.sample(0.01)
    assert np.sum(np.hypot(np.diff(fine.x), np.diff(fine.y))) == pytest.approx(wp.length, rel=1e-8)
    kap = df["kappa"].to_numpy()
    assert set(np.unique(kap)) <= {0.0, 0.1}
    on_arc = (s > 90 + 1e-9) & (s < 90 + 5 * math.pi - 1e-9)
    assert np.all(kap[on_arc] == 0.1) and np.all(kap[~on_arc & ((s < 90 - 1e-9) | (s > 90 + 5 * math.pi + 1e-9))] == 0.0)


@PROPS
@given(all_paths, st.floats(0.05, 20.0))
def test_sample_spacing_and_ends(path, ds):
    df = path.sample(ds)
    s = df["s"].to_numpy()
    assert s[0] == 0.0
    d = np.diff(s)
    if path.closed:
        np.testing.assert_allclose(d, ds, rtol=1e-9)
        assert s[-1] < path.length and path.length - s[-1] <= ds * (1 + 1e-9)
    else:
        assert s[-1] == path.length
        if d.size:
            np.testing.assert_allclose(d[:-1], ds, rtol=1e-9)
            assert 0 < d[-1] <= ds * (1 + 1e-9)
    step = np.hypot(np.diff(df.x), np.diff(df.y))
    assert np.all(step <= d * (1 + 1e-9) + 1e-9)


def test_circle_and_line_lengths():
    assert Circle(center=(1.0, 2.0), radius=3.0).length == pytest.approx(6 * math.pi)
    assert Line((0.0, 0.0), (3.0, 4.0)).length == 5.0
    line = Line.from_heading((1.0, 1.0), math.radians(30.0), 10.0)
    assert line.end == pytest.approx((1 + 10 * math.cos(math.radians(30)), 1 + 10 * math.sin(math.radians(30))))
    assert line.segments[0, G0] == line.segments[0, G1] == pytest.approx(math.radians(30))
    c = Circle(center=(0.0, 0.0), radius=2.0)
    df = c.sample(0.1)
    assert len(df) == math.ceil(c.length / 0.1)


def test_lawnmower_geometry():
    # Lenes 2019: 5 m swath, 1.5 m turns
    lm = lawnmower(20.0, 80.0, 5.0, 1.5)
    n = 5
    assert lm.points.shape == (2 * n, 2)
    np.testing.assert_allclose(lm.points[:4], [[0, 0], [80, 0], [80, 5], [0, 5]])
    R = 1.5
    expected = n * 80 + (n - 1) * 5 - (n - 1) * 4 * R + (n - 1) * 2 * (math.pi / 2) * R
    assert lm.length == pytest.approx(expected, rel=1e-12)
    lam = lm.segments[lm.segments[:, KIND] == ARC, LAM]
    np.testing.assert_array_equal(lam, [1, 1, -1, -1, 1, 1, -1, -1])   # starboard first
    port = lawnmower(20.0, 80.0, 5.0, 1.5, first_turn="port")
    assert port.points[2, 1] == pytest.approx(-5.0)
    rot = lawnmower(10.0, 50.0, 5.0, 1.0, origin=(10.0, 20.0), heading=math.pi / 2)
    # heading east: starboard is south (-x)
    np.testing.assert_allclose(rot.points[:3], [[10, 20], [10, 70], [5, 70]], atol=1e-12)
    assert rot.segments[0, G0] == pytest.approx(math.pi / 2)


def test_lawnmower_semicircle_merges_fillets():
    lm = lawnmower(20.0, 80.0, 5.0, 2.5)
    seg = lm.segments
    assert np.all(seg[:, LEN] > 1e-6)                        # no zero-length rows
    arcs = seg[seg[:, KIND] == ARC]
    assert arcs.shape[0] == 4                               # one ARC row per U-turn
    np.testing.assert_allclose(arcs[:, LEN], math.pi * 2.5, rtol=1e-12)
    np.testing.assert_allclose(np.abs(ssa(arcs[:, G1] - arcs[:, G0])), math.pi, atol=1e-12)
    assert seg.shape[0] == 9
    n = 5
    assert lm.length == pytest.approx(n * 80 - 2 * 2.5 * (n - 1) + (n - 1) * math.pi * 2.5, rel=1e-12)
    gap = np.hypot(seg[1:, X0] - seg[:-1, X1], seg[1:, Y0] - seg[:-1, Y1])
    assert np.all(gap < 1e-9)


# ----------------------------------------------------------------------------
# progress tracking (windowed projection)
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("offset", [1.0, 3.0])
def test_lawnmower_track_stays_on_leg_one(offset):
    lm = lawnmower(10.0, 50.0, 5.0, 1.5)          # leg 1 on y = 0 northwards, leg 2 on y = 5
    x = np.linspace(0.0, 48.0 if offset == 1.0 else 45.0, 600)
    y = np.full_like(x, offset)                     # towards leg 2
    p = lm.project(x, y, s_prev=0.0)
    np.testing.assert_array_equal(p.segment, 0)
    np.testing.assert_allclose(p.s, x, atol=1e-12)
    np.testing.assert_allclose(p.y_e, offset, atol=1e-12)
    assert not p.end.any()
    if offset == 3.0:   # a global projection would have jumped to leg 2 (2 m away)
        g = lm.project(x, y, track=False)
        assert np.any(g.segment >= 4)


@pytest.mark.parametrize("radius,spacing,offset", [(1.5, 5.0, 0.5), (1.5, 5.0, -1.0),
                                                   (1.5, 5.0, 1.0), (1.0, 2.0, 0.9),
                                                   (1.0, 2.0, -0.9), (0.5, 5.0, 0.4)])
def test_track_through_u_turn_and_back_is_monotone(radius, spacing, offset):
    lm = lawnmower(3 * spacing, 40.0, spacing, radius)
    # from the start of leg 1, through the U-turn, to 10 m before the end of leg 2
    s_end = 2 * 40.0 + spacing - 4 * radius + math.pi * radius - 10.0
    s_true = np.linspace(0.0, s_end, 4000)
    x, y, g, k, _ = lm.point_at(s_true)
    qx, qy = x + offset * np.cos(g + np.pi / 2), y + offset * np.sin(g + np.pi / 2)
    p = lm.project(qx, qy)
    assert np.all(np.diff(p.s) >= 0.0)
    np.testing.assert_allclose(p.s, s_true, atol=1e-7)
    np.testing.assert_allclose(p.y_e, offset, atol=1e-7)
    # and the sign of kappa along the way: + on the starboard U-turn, 0 on legs
    assert set(np.unique(np.sign(p.kappa))) <= {0.0, 1.0}
    assert np.any(p.kappa > 0)


def test_corner_cutting_self_corrects():
    lm = lawnmower(10.0, 50.0, 5.0, 1.5)
    # along leg 1 at y=1, straight across the U-turn at x=47 (cutting it), then back south
    # along y=4, i.e. 1 m west of leg 2 (leg 2 runs south, so that is its starboard side)
    xa = np.linspace(0.0, 47.0, 471)
    leg1 = np.c_[xa, np.ones_like(xa)]
    cut = np.c_[np.full(31, 47.0), np.linspace(1.0, 4.0, 31)]
    leg2 = np.c_[np.linspace(47.0, 10.0, 371), np.full(371, 4.0)]
    track = np.vstack([leg1, cut[1:], leg2[1:]])
    p = lm.project(track[:, 0], track[:, 1])
    assert np.all(np.diff(p.s) >= -1e-12)
    assert np.max(np.diff(p.s)) <= 5.0 + 1e-12                 # at most `ahead` per call
    tail = slice(-300, None)
    np.testing.assert_allclose(p.y_e[tail], 1.0, atol=1e-9)
    np.testing.assert_allclose(p.gamma_p[tail], -math.pi, atol=1e-9)
    np.testing.assert_allclose(p.s[-1], 48.5 + 2 * 0.75 * math.pi + 2.0 + (48.5 - 10.0), atol=1e-9)
    assert np.all(p.segment[tail] == 4)


def test_track_leaving_the_window_does_not_jump_to_another_leg():
    # crossing over to leg 2 far (13.7 m of path) from the turn: the window keeps leg 1
    lm = lawnmower(10.0, 50.0, 5.0, 1.5)
    cut = np.c_[np.full(31, 45.0), np.linspace(1.0, 4.0, 31)]
    p = lm.project(cut[:, 0], cut[:, 1], s_prev=45.0)
    np.testing.assert_array_equal(p.segment, 0)
    np.testing.assert_allclose(p.s, 45.0)
    np.testing.assert_allclose(p.y_e, cut[:, 1])


def test_window_lets_s_advance_by_ahead_when_cutting_a_corner():
    wp = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)
    # previous projection at s=80 on leg 1; the vessel is suddenly on leg 2 near (100, 20)
    r = _project_window(wp.segments, False, wp.length, 100.0, 20.0, 80.0, 0, 5.0, 5.0)
    assert r[0] == pytest.approx(85.0)                         # advanced by exactly `ahead`
    r = _project_window(wp.segments, False, wp.length, 100.0, 20.0, 80.0, 0, 5.0, 40.0)
    assert r[0] == pytest.approx(90 + 5 * math.pi + 10.0)      # the true closest point once in reach
    assert r[5] == pytest.approx(0.0, abs=1e-12)


def test_circle_centre_crossing_does_not_jump():
    R = 10.0
    c = Circle(center=(0.0, 0.0), radius=R, clockwise=True)
    x = np.round(np.linspace(12.0, -12.0, 241), 10)              # includes x = 0 exactly
    y = np.zeros_like(x)
    p = c.project(x, y)
    ds = np.diff(p.s)
    assert np.max(np.abs(ds)) <= 5.0 + 1e-12
    assert not p.end.any()
    j = int(np.flatnonzero(x == 0.0)[0])
    assert p.s[j] == pytest.approx(p.s[j - 1] - 5.0)            # centre: smallest admissible s
    assert p.y_e[j] == pytest.approx(R)
    # exactly at the centre globally: the smallest s, i.e. 0
    assert _project_global(c.segments, True, c.length, 0.0, 0.0)[0] == 0.0
    # the global projection jumps by about pi R there
    g = c.project(x, y, track=False)
    jumps = np.abs(ssa(np.diff(g.s) / R)) * R
    assert np.max(jumps) == pytest.approx(math.pi * R, rel=0.05)


def test_closed_path_laps_unwrap():
    c = Circle(center=(0.0, 0.0), radius=3.0, clockwise=False, start_angle=1.0)
    s_true = np.linspace(0.0, 3.2 * c.length, 3000)
    x, y, g, _, _ = c.point_at(s_true)
    p = c.project(x + 0.5 * np.cos(g + np.pi / 2), y + 0.5 * np.sin(g + np.pi / 2))
    np.testing.assert_allclose(p.s, s_true, atol=1e-9)
    np.testing.assert_allclose(p.y_e, 0.5, atol=1e-12)
    np.testing.assert_allclose(p.kappa, -1 / 3.0)
    assert not p.end.any()
    # tiny circle: the window is capped at half a lap, s never skips a lap
    tiny = Circle(center=(0.0, 0.0), radius=0.5)
    s_true = np.linspace(0.0, 3 * tiny.length, 600)
    x, y, _, _, _ = tiny.point_at(s_true)
    q = tiny.project(x, y)
    np.testing.assert_allclose(q.s, s_true, atol=1e-9)


def test_end_flag_only_at_end():
    line = Line((0.0, 0.0), (10.0, 0.0))
    x = np.linspace(-3.0, 15.0, 181)
    p = line.project(x, np.full_like(x, 1.0))
    np.testing.assert_array_equal(p.end, x >= 10.0)
    np.testing.assert_allclose(p.s, np.clip(x, 0.0, 10.0), atol=1e-12)
    np.testing.assert_allclose(p.y_e, 1.0)                      # end/start tangents
    assert p.s[-1] == line.length
    wp = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)
    s_true = np.linspace(0.0, wp.length, 500)
    xs, ys, _, _, _ = wp.point_at(s_true)
    q = wp.project(np.r_[xs, 100.0, 100.0], np.r_[ys, 105.0, 110.0])
    assert not q.end[:-3].any() and q.end[-3:].all()
    np.testing.assert_allclose(q.y_e[-2:], 0.0, atol=1e-12)
    assert Circle(center=(0.0, 0.0), radius=2.0).project(5.0, 5.0).end == False  # noqa: E712


@PROPS
@given(st.one_of(lines(), filleted(), sharp()), unit, unit, unit)
def test_large_window_equals_global(path, u, v, frac):
    x, y = _qpoint(path, u, v)
    sp = frac * path.length
    w = _project_window(path.segments, False, path.length, x, y, sp,
                        -1, 2 * path.length, 2 * path.length)
    # a sharp corner at or behind s_prev latches: the window starts there
    i0 = P._find_segment(path.segments, sp)
    lo = path.segments[i0, S0] if P._sharp_start(path.segments, False, i0) else 0.0
    if lo == 0.0:
        g = _project_global(path.segments, False, path.length, x, y)
        assert w[0] == pytest.approx(g[0], abs=1e-6 * path.length)
        dmin = math.hypot(x - g[1], y - g[2])
    else:
        ss = np.linspace(lo, path.length, 20001)
        xs, ys, _, _, _ = path.point_at(ss)
        dmin = np.min(np.hypot(xs - x, ys - y))
        assert w[0] >= lo
    assert math.hypot(x - w[1], y - w[2]) == pytest.approx(dmin, abs=1e-6 * (1 + dmin))


@PROPS
@given(st.one_of(filleted(), circles()), unit, unit, st.floats(0.0, 1.0), st.floats(0.0, 8.0),
       st.floats(0.0, 8.0))
def test_window_result_is_closest_in_window(path, u, v, frac, back, ahead):
    x, y = _qpoint(path, u, v)
    sp = frac * path.length
    s, xp, yp, gp, kp, ye, i = _project_window(path.segments, path.closed, path.length, x, y,
                                               sp, 0, back, ahead)
    if path.closed:
        back, ahead = min(back, path.length / 2), min(ahead, path.length / 2)
        lo, hi = sp - back, sp + ahead
    else:
        lo, hi = max(sp - back, 0.0), min(sp + ahead, path.length)
    assert lo - 1e-9 <= s <= hi + 1e-9
    ss = np.linspace(lo, hi, 2000)
    xs, ys, _, _, _ = path.point_at(np.mod(ss, path.length) if path.closed else ss)
    dmin = np.min(np.hypot(xs - x, ys - y))
    assert math.hypot(x - xp, y - yp) <= dmin + 1e-6


@pytest.mark.parametrize("turn_deg", [90.0, 150.0, 160.0, 170.0, 179.0, 180.0])
def test_track_past_a_sharp_corner_keeps_the_outgoing_leg(turn_deg):
    # a vessel that overshoots a sharp corner by 8 m, loops round to port and comes back
    # between the legs: once on the outgoing leg the projection never falls back
    t = math.radians(turn_deg)
    out = np.array([math.cos(t), math.sin(t)])
    wp = Waypoints([(0, 0), (50, 0), (50 + 60 * out[0], 60 * out[1])])
    a = np.linspace(0.0, 2 * math.pi, 400)
    loop = np.c_[58.0 + 6.0 * np.sin(a), -6.0 + 6.0 * np.cos(a)]      # a circle past the corner
    back = np.c_[np.linspace(58.0, 45.0, 50), np.linspace(0.0, 1.0, 50)]
    track = np.vstack([np.c_[np.linspace(0.0, 58.0, 300), np.zeros(300)], loop, back])
    p = wp.project(track[:, 0], track[:, 1])
    k = int(np.argmax(p.s >= 50.0))                                    # first on the corner
    assert np.all(p.segment[k:] == 1)
    assert np.all(p.s[k:] >= 50.0)
    np.testing.assert_allclose(p.gamma_p[k:], ssa(t), atol=1e-12)


@pytest.mark.parametrize("turn_deg", [150.0, 160.0, 180.0])
@pytest.mark.parametrize("law", ["tlos", "alos", "vfalos"])
def test_otter_completes_a_sharp_corner(turn_deg, law):
    # issue 11: at 150 deg and more every law stayed at s = 50 for ever
    import usvlos as ul
    t = math.radians(turn_deg)
    wp = Waypoints([(0, 0), (50, 0), (50 + 60 * math.cos(t), 60 * math.sin(t))])
    res = ul.simulate(ul.vessels.Otter(), wp, ul.guidance.make_law(law), duration=200.0,
                      speed=1.5)
    end = res.end_time[0]
    assert 70.0 < end < 100.0                 # 110 m at 1.5 m/s is 73 s, plus the turn
    assert np.nanmax(np.abs(res["y_e"])) < 6.0
    assert np.nanmax(res["s"]) == pytest.approx(wp.length)


def test_two_row_open_path_tie_prefers_the_outgoing_row():
    # the tie rule at a junction: the row after, never the first row of an open path
    wp = Waypoints([(0, 0), (50, 0), (0, 1)])
    r = _project_window(wp.segments, False, wp.length, 51.0, 0.0, 50.0, 1, 5.0, 5.0)
    assert r[6] == 1 and r[0] == 50.0
    r = _project_window(wp.segments, False, wp.length, 51.0, 0.0, 49.0, 0, 5.0, 5.0)
    assert r[6] == 1 and r[0] == 50.0


def test_window_cost_does_not_grow_with_path_size():
    # tracking 20 000 positions on the first 2 turns of a sampled spiral (10 000 chords a
    # turn) costs about the same whether the spiral has 2 turns or 20 (200 000 chords): the
    # window does not scan all rows (a full scan per call would cost 10 times more); the best
    # of three of each, side by side
    def spiral(turns):
        t = np.linspace(0.0, 2 * np.pi * turns, 10_000 * turns + 1)
        r = 50.0 + 2.0 * t
        return SampledCurve(np.c_[r * np.cos(t), r * np.sin(t)])

    s_true = np.linspace(100.0, 700.0, 20_000)
    best = {}
    for turns in (2, 20):
        curve = spiral(turns)
        x, y, g, _, _ = curve.point_at(s_true)
        curve.project(x[:10], y[:10], s_prev=100.0)            # compile
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            p = curve.project(x, y, s_prev=100.0)
            times.append(time.perf_counter() - t0)
        np.testing.assert_allclose(p.s, s_true, atol=1e-6)
        best[turns] = min(times)
    assert best[20] < 3.0 * best[2] + 0.02, best


def test_kernels_callable_from_njit():
    wp = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)

    @numba.njit
    def run(seg, closed, length, xs, ys):
        out = np.empty(xs.shape[0])
        r = _project_global(seg, closed, length, xs[0], ys[0])
        out[0] = r[0]
        for k in range(1, xs.shape[0]):
            r = _project_window(seg, closed, length, xs[k], ys[k], r[0], r[6], 5.0, 5.0)
            out[k] = r[0]
        x, y, g, kap, i = _point_at(seg, closed, length, out[-1])
        return out, x, y, ssa(g + 2 * np.pi)

    s_true = np.linspace(0, wp.length, 300)
    xs, ys, _, _, _ = wp.point_at(s_true)
    out, x, y, g = run(wp.segments, wp.closed, wp.length, xs, ys)
    np.testing.assert_allclose(out, s_true, atol=1e-9)
    assert (x, y) == pytest.approx((100.0, 100.0))
    assert g == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(wp.project(xs, ys).s, out)


def test_projection_shapes_and_module_function():
    wp = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)
    p = project(wp, 50.0, 2.0)
    assert np.ndim(p.s) == 0 and float(p.y_e) == pytest.approx(2.0) and int(p.segment) == 0
    xy = np.array([[10.0, 20.0], [30.0, 40.0]])
    q = wp.project(xy, np.zeros_like(xy), track=False)
    assert q.s.shape == (2, 2) and q.end.dtype == bool and q.segment.dtype.kind == "i"
    np.testing.assert_allclose(q.s, xy)
    assert dataclasses.is_dataclass(q)
    with pytest.raises(dataclasses.FrozenInstanceError):
        q.s = None
    with pytest.raises(dataclasses.FrozenInstanceError):
        wp.turn_radius = 3.0
    with pytest.raises(ValueError):
        wp.segments[0, 0] = 1.0
    for obj, name in ((wp, "Waypoints"), (Line((0, 0), (1, 1)), "Line"),
                      (Circle(center=(0.0, 0.0), radius=2.0), "Circle"), (SampledCurve([(0, 0), (1, 0), (2, 1)]), "SampledCurve")):
        assert repr(obj).startswith(name + "(")


# ----------------------------------------------------------------------------
# sampled curves
# ----------------------------------------------------------------------------
@PROPS
@given(st.floats(2.0, 200.0), st.booleans(), st.floats(0.3, 2 * math.pi - 0.3), st.integers(20, 400),
       angle, coord, coord)
def test_sampled_circle_curvature(R, clockwise, sweep, n, th0, cx, cy):
    lam = 1.0 if clockwise else -1.0
    th = th0 + lam * np.linspace(0.0, sweep, n)
    pts = np.c_[cx + R * np.cos(th), cy + R * np.sin(th)]
    curve = SampledCurve(pts)
    np.testing.assert_allclose(curve.segments[:, KAPPA], lam / R, rtol=1e-6)
    # tangents at the vertices are the circle's tangents (ends included)
    np.testing.assert_allclose(ssa(curve.segments[:, G0] - (th[:-1] + lam * np.pi / 2)), 0.0, atol=1e-9)
    np.testing.assert_allclose(ssa(curve.segments[:, G1] - (th[1:] + lam * np.pi / 2)), 0.0, atol=1e-9)
    np.testing.assert_allclose(curve.arc_curvatures(), [lam / R], rtol=1e-6)
    assert curve.max_curvature == pytest.approx(1 / R, rel=1e-6)


@pytest.mark.parametrize("clockwise", [True, False])
def test_sampled_closed_circle(clockwise):
    R, n = 15.0, 360
    lam = 1.0 if clockwise else -1.0
    th = lam * np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    pts = np.c_[R * np.cos(th), R * np.sin(th)]
    curve = SampledCurve(pts, closed=True)
    assert curve.closed and curve.nseg == n
    np.testing.assert_allclose(curve.segments[:, KAPPA], lam / R, rtol=1e-6)
    assert curve.length == pytest.approx(2 * R * n * math.sin(math.pi / n), rel=1e-12)
    again = SampledCurve(np.vstack([pts, pts[:1]]), closed=True)   # explicit closing point
    np.testing.assert_allclose(again.segments, curve.segments, atol=1e-12)
    # laps, and y_e against the true circle (chord sag is R (1 - cos(pi/n)))
    s = np.linspace(0, 2.5 * curve.length, 2000)
    x, y, g, _, _ = curve.point_at(s)
    p = curve.project(0.9 * x, 0.9 * y)
    np.testing.assert_allclose(p.s, s, atol=0.5)
    assert np.all(np.diff(p.s) > 0)
    sag = R * (1 - math.cos(math.pi / n))
    np.testing.assert_allclose(lam * p.y_e, 0.1 * np.hypot(x, y), atol=sag + 1e-9)


def test_sampled_straight_line_has_exactly_zero_curvature():
    rng = np.random.default_rng(3)
    s = np.cumsum(rng.uniform(0.1, 2.0, 300))
    h = 0.3
    pts = np.c_[7.0 + s * math.cos(h), -3.0 + s * math.sin(h)]
    curve = SampledCurve(pts)
    assert np.all(curve.segments[:, KAPPA] == 0.0)
    assert curve.max_curvature == 0.0 and curve.arc_curvatures().size == 0
    np.testing.assert_allclose(curve.segments[:, G0], h, atol=1e-12)
    p = curve.project(pts[100, 0] - 2 * math.sin(h), pts[100, 1] + 2 * math.cos(h), track=False)
    assert p.y_e == pytest.approx(2.0)


def test_sampled_two_points_and_s_curve_signs():
    two = SampledCurve([(0.0, 0.0), (3.0, 4.0)])
    assert two.length == 5.0 and two.segments[0, KAPPA] == 0.0
    # starboard then port
    t = np.linspace(0, np.pi / 2, 50)
    a = np.c_[10 * np.sin(t), 10 - 10 * np.cos(t)]                   # clockwise quarter circle
    b = np.c_[a[-1, 0] + 10 * (1 - np.cos(t)), a[-1, 1] + 10 * np.sin(t)]   # ccw quarter
    curve = SampledCurve(np.vstack([a, b[1:]]))
    k = curve.segments[:, KAPPA]
    np.testing.assert_allclose(k[:40], 0.1, rtol=1e-6)
    np.testing.assert_allclose(k[-40:], -0.1, rtol=1e-6)


def test_from_csv_round_trip(tmp_path):
    th = np.linspace(0, np.pi, 40)
    pts = np.c_[20 * np.cos(th), 20 * np.sin(th)]
    f = tmp_path / "curve.csv"
    pd.DataFrame({"t": th, "north": pts[:, 0], "east": pts[:, 1]}).to_csv(f, index=False)
    c = SampledCurve.from_csv(f, x="north", y="east")
    direct = SampledCurve(pts)
    np.testing.assert_allclose(c.points, pts, rtol=1e-15, atol=1e-13)
    np.testing.assert_allclose(c.segments, direct.segments, rtol=1e-12, atol=1e-12)
    g = tmp_path / "xy.csv"
    g.write_text("x,y\n0,0\n1,0\n2,0.5\n")
    assert SampledCurve.from_csv(str(g)).points.tolist() == [[0, 0], [1, 0], [2, 0.5]]


@pytest.mark.parametrize("text,kwargs,parts", [
    ("a,b\n0,0\n1,1\n", {}, ["column", "x='x'", "['a', 'b']"]),
    ("x,b\n0,0\n1,1\n", {}, ["y='y'"]),
    ("x,y\n0,0\n1,0\n2,\n3,0\n", {}, ["line 4", "'y'", "''"]),
    ("x,y\n0,0\nabc,0\n2,1\n", {}, ["line 3", "'x'", "'abc'"]),
    ("x,y\n0,0\n1,0\nnan,1\n", {}, ["line 4", "'nan'"]),
    ("x,y\n0,0\n1,0\n\n3,0\n", {}, ["line 4"]),
    ("", {}, ["empty"]),
    ("x,y\n", {}, ["no data"]),
    ("n,e\n0,0\n1,0\n", {"x": "north", "y": "e"}, ["x='north'"]),
])
def test_from_csv_errors_name_file_and_line(tmp_path, text, kwargs, parts):
    f = tmp_path / "bad_curve.csv"
    f.write_text(text)
    with pytest.raises(ValueError) as exc:
        SampledCurve.from_csv(f, **kwargs)
    msg = str(exc.value)
    assert "bad_curve.csv" in msg
    for part in parts:
        assert part in msg, msg


# ----------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------
L_SHAPE = [(0, 0), (100, 0), (100, 100)]
SQUARE = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]

BAD = [
    (lambda: Line((0.0, 0.0), (0.0, 0.0)), ["start=", "end=", "(0.0, 0.0)"]),
    (lambda: Line((float("nan"), 0.0), (1.0, 1.0)), ["start=", "nan"]),
    (lambda: Line((0.0, 0.0), (float("inf"), 1.0)), ["end=", "inf"]),
    (lambda: Line((0.0, 0.0, 0.0), (1.0, 1.0)), ["start=", "(3,)"]),
    (lambda: Line.from_heading((0.0, 0.0), 0.0, -1.0), ["length=-1.0", "> 0"]),
    (lambda: Line.from_heading((0.0, 0.0), float("nan"), 1.0), ["heading=nan"]),
    (lambda: Circle(center=(0.0, 0.0), radius=0.0), ["radius=0.0", "> 0"]),
    (lambda: Circle(center=(0.0, 0.0), radius=-2.0), ["radius=-2.0"]),
    (lambda: Circle(center=(0.0, 0.0), radius=float("inf")), ["radius=inf"]),
    (lambda: Circle(center=(0.0, float("nan")), radius=1.0), ["center=", "nan"]),
    (lambda: Circle(center=(0.0, 0.0), radius=1.0, start_angle=float("nan")), ["start_angle=nan"]),
    (lambda: Circle(center=(0.0, 0.0), radius=1.0, clockwise="yes"), ["clockwise='yes'", "bool"]),
    (lambda: Waypoints([(0.0, 0.0)]), ["points", "1 point"]),
    (lambda: Waypoints([(1.0, 2.0), (1.0, 2.0), (1.0, 2.0)]), ["points", "fewer than two distinct"]),
    (lambda: Waypoints([(0, 0), (10, 0), (10, 0), (20, 5)]), ["points[2]", "(10.0, 0.0)", "points[1]"]),
    (lambda: Waypoints([(0, 0), (np.inf, 0)]), ["points[1, 0]", "inf"]),
    (lambda: Waypoints([(0, 0), (1, np.nan)]), ["points[1, 1]", "nan"]),
    (lambda: Waypoints([0, 1, 2]), ["points", "(3,)"]),
    (lambda: Waypoints(L_SHAPE, turn_radius=0.0), ["turn_radius=0.0", "> 0"]),
    (lambda: Waypoints(L_SHAPE, turn_radius=-1.0), ["turn_radius=-1.0"]),
    (lambda: Waypoints(L_SHAPE, turn_radius=float("nan")), ["turn_radius=nan"]),
    (lambda: Waypoints(SQUARE, turn_radius=7.0), ["turn_radius=7.0", "waypoint 2", "at most 5 m", "14 m"]),
    (lambda: Waypoints(SQUARE, turn_radius=12.0), ["turn_radius=12.0", "waypoint 1", "at most 10 m"]),
    (lambda: Waypoints(L_SHAPE, turn_radius=150.0), ["turn_radius=150.0", "waypoint 1", "at most 100 m"]),
    (lambda: Waypoints([(0, 0), (10, 0), (0, 0)], turn_radius=1.0), ["turn_radius=1.0", "waypoint 1",
                                                                     "reverses", "180"]),
    (lambda: lawnmower(10.0, 50.0, 5.0, 3.0), ["turn_radius=3.0", "spacing=5.0", "at most 2.5"]),
    (lambda: lawnmower(10.0, 4.0, 5.0, 2.5), ["turn_radius=2.5", "height=4.0"]),
    (lambda: lawnmower(10.0, 50.0, 0.0, 1.0), ["spacing=0.0"]),
    (lambda: lawnmower(-1.0, 50.0, 5.0, 1.0), ["width=-1.0"]),
    (lambda: lawnmower(10.0, 50.0, 5.0, 1.0, first_turn="left"), ["first_turn='left'", "starboard", "port"]),
    (lambda: SampledCurve([(0, 0), (1, 0), (0, 0)]), ["points[1]", "reversal"]),
    (lambda: SampledCurve([(0, 0), (1, 0), (1, 0), (2, 0)]), ["points[2]", "duplicates"]),
    (lambda: SampledCurve([(0, 0), (1, 0)], closed=True), ["closed=True", "at least 3"]),
    (lambda: SampledCurve([(0, 0), (1, 0), (2, 1)], closed=1), ["closed=1", "bool"]),
    (lambda: Line((0, 0), (10, 0)).project(float("nan"), 1.0), ["x contains", "nan"]),
    (lambda: Line((0, 0), (10, 0)).project(1.0, [0.0, float("inf")]), ["y contains", "inf"]),
    (lambda: Line((0, 0), (10, 0)).project(1.0, 1.0, back=-1.0), ["back=-1.0", ">= 0"]),
    (lambda: Line((0, 0), (10, 0)).project(1.0, 1.0, ahead=float("nan")), ["ahead=nan"]),
    (lambda: Line((0, 0), (10, 0)).project(1.0, 1.0, s_prev=20.0), ["s_prev=20.0", "[0, 10.0]"]),
    (lambda: Line((0, 0), (10, 0)).project(1.0, 1.0, s_prev=2.0, track=False), ["s_prev=2.0", "track"]),
    (lambda: Line((0, 0), (10, 0)).project([1.0, 2.0], [1.0, 2.0, 3.0]), ["shape (2,)", "shape (3,)"]),
    (lambda: Line((0, 0), (10, 0)).point_at(-1.0), ["s=-1.0", "[0, 10.0]"]),
    (lambda: Line((0, 0), (10, 0)).point_at(float("nan")), ["s=nan"]),
    (lambda: Line((0, 0), (10, 0)).sample(0.0), ["ds=0.0", "> 0"]),
    (lambda: project("not a path", 1.0, 1.0), ["path='not a path'"]),
]


@pytest.mark.parametrize("make,parts", BAD)
def test_bad_input_raises_with_clear_message(make, parts):
    with pytest.raises(ValueError) as exc:
        make()
    msg = str(exc.value)
    for part in parts:
        assert part in msg, msg


def test_inputs_are_kept_unchanged():
    pts = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    wp = Waypoints(pts, turn_radius=10.0)
    np.testing.assert_array_equal(wp.points, pts)
    assert wp.points is not pts and not wp.points.flags.writeable
    pts[0, 0] = 5.0                       # the path is unaffected by later edits
    assert wp.points[0, 0] == 0.0
    assert Waypoints([(0, 0), (10, 0), (0, 0)]).length == 20.0   # reversal without fillet is fine
    c = Circle(center=(1, 2), radius=3, start_angle=7.0)
    assert c.start_angle == 7.0 and c.center == (1.0, 2.0)


def test_docstring_examples_run():
    res = doctest.testmod(P, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 10 and res.failed == 0


# ----------------------------------------------------------------------------
# issue 11: degenerate and near-degenerate input
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("make, match", [
    (lambda: Waypoints([(0, 0), (1e-12, 0)]), r"points\[1\]=\(1e-12, 0.0\) is 1e-12 m from points\[0\]; .*"
                                              r"MIN_LENGTH = 1e-06 m"),
    (lambda: Waypoints([(0, 0), (10, 0), (10, 5e-7)]), r"points\[2\].* is 5e-07 m from points\[1\]"),
    (lambda: SampledCurve([(0, 0), (1, 0), (1 + 1e-9, 0), (2, 0)]), r"points\[2\]"),
    (lambda: Line((0, 0), (0, 1e-9)), r"less than MIN_LENGTH = 1e-06 m apart"),
    (lambda: Circle((0, 0), 1e-9), r"radius=1e-09 is below MIN_LENGTH"),
    (lambda: Waypoints([(0, 0), (10, 0)], turn_radius=True), r"turn_radius=True"),
])
def test_degenerate_lengths_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize("n", [61, 360])
def test_closed_sampled_circle_drops_a_repeated_closing_point(n):
    import usvlos as ul
    th = np.linspace(0.0, 2 * np.pi, n)                 # the last sample repeats the first to 1e-15 m
    pts = np.c_[20 * np.cos(th), 20 * np.sin(th)]
    assert 0 < np.hypot(*(pts[-1] - pts[0])) < 1e-12
    c = SampledCurve(pts, closed=True)
    assert c.points.shape == (n - 1, 2) and c.nseg == n - 1
    chord = 2 * 20 * math.sin(math.pi / (n - 1))
    np.testing.assert_allclose(c.segments[:, LEN], chord, rtol=1e-9)
    np.testing.assert_allclose(c.segments[:, KAPPA], 1 / 20, rtol=1e-6)   # no 2e12 closing chord
    ul.guidance.VFALOS().check_path(c)                    # accepted now


@pytest.mark.parametrize("make, match", [
    (lambda wp: wp.project(True, 1.0), r"x=True is not numeric"),
    (lambda wp: wp.project("1", 1.0), r"x='1' is not numeric"),
    (lambda wp: wp.point_at(True), r"s=True is not numeric"),
    (lambda wp: wp.sample(1e-9), r"ds=1e-09 m gives 1.91e\+10 samples of the 19.1416 m path; at most 4,000,000"),
    (lambda wp: lawnmower(10, 10, 5, None, origin=(True, 1)), r"origin=\(True, 1\)"),
    (lambda wp: Waypoints([[0, 0], [True, 1]]), r"points is not numeric"),
])
def test_booleans_strings_and_huge_samplings_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make(Waypoints([(0, 0), (10, 0), (10, 10)], turn_radius=2.0))
    # an empty batch is an empty result, not an error
    assert Line((0, 0), (1, 0)).project([], []).s.shape == (0,)
