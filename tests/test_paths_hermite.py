"""HermitePath: the makima Hermite path through waypoints (MSS ``hermiteSpline.m``)."""

import dataclasses
import math

import numpy as np
import pytest

import usvlos as ul
from usvlos import paths as P

#: MSS's SIMotter waypoints (CRAFT/USV/SIMotter.m)
MSS_WAYPOINTS = [(0, 0), (0, 200), (150, 200), (150, -50), (-100, -50), (-100, 250), (200, 250)]


@pytest.mark.parametrize("n", [2, 3, 4, 5, 9, 17])
def test_makima_slopes_equal_scipys(n):
    """Oracle: scipy 1.17's Akima1DInterpolator(method="makima"), an independent
    implementation of the same definition (Akima 1970 with Moler's 2019 weights)."""
    from scipy.interpolate import Akima1DInterpolator
    rng = np.random.default_rng(n)
    t = np.cumsum(rng.uniform(0.3, 3.0, n))
    v = rng.normal(scale=10.0, size=n)
    ref = Akima1DInterpolator(t, v, method="makima").derivative()(t)
    np.testing.assert_allclose(P.makima_slopes(t, v), ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_makima_flat_runs_keep_zero_slope():
    # four equal zero secants around a knot: both weights vanish, the slope is 0
    d = P.makima_slopes(np.arange(7.0), [1, 1, 1, 1, 5, 5, 5])
    assert d[1] == 0.0 and d[2] == 0.0 and d[5] == 0.0 and d[6] == 0.0
    assert d[3] == 0.0 and d[4] == 0.0           # flat on one side: Akima keeps it flat


@pytest.mark.parametrize("parametrization", ["uniform", "chord"])
def test_path_goes_through_every_waypoint(parametrization):
    pts = np.array(MSS_WAYPOINTS, dtype=float)
    hp = P.HermitePath(pts, parametrization=parametrization)
    assert hp.waypoint_s[0] == 0.0 and hp.waypoint_s[-1] == hp.length
    assert np.all(np.diff(hp.waypoint_s) > 0.0)
    at = hp.point_at(hp.waypoint_s)
    np.testing.assert_allclose(np.c_[at.x, at.y], pts, rtol=0, atol=1e-9)
    # the table's chords respect the spacing (1 % for the speed sampled between samples)
    assert np.max(hp.segments[:, P.LEN]) <= 0.5 * 1.01
    # longer than the polyline, shorter than twice it
    poly = P.Waypoints(pts).length
    assert poly < hp.length < 1.2 * poly


def test_tangent_is_continuous_and_equals_the_makima_derivative():
    pts = np.array(MSS_WAYPOINTS, dtype=float)
    hp = P.HermitePath(pts)
    seg = hp.segments
    # C1: each row ends with the tangent the next one starts with
    np.testing.assert_array_equal(P.ssa(seg[1:, P.G0] - seg[:-1, P.G1]), 0.0)
    w = np.arange(len(pts), dtype=float)
    dx = P.makima_slopes(w, pts[:, 0])
    dy = P.makima_slopes(w, pts[:, 1])
    g_knots = hp.point_at(hp.waypoint_s[1:-1] + 1e-9).gamma
    np.testing.assert_allclose(P.ssa(g_knots - np.arctan2(dy, dx)[1:-1]), 0.0, atol=1e-6)


def test_collinear_waypoints_give_a_straight_line():
    hp = P.HermitePath([(0, 0), (30, 40), (45, 60), (90, 120)])
    assert hp.length == pytest.approx(150.0, abs=1e-9)
    assert hp.max_curvature < 1e-12
    np.testing.assert_allclose(hp.segments[:, P.G0], math.atan2(4, 3), atol=1e-12)


def test_waypoints_on_a_circle_turn_with_it():
    """makima interpolates each coordinate on its own, so it is not a geometric fit: on 37
    samples of a 30 m half circle its knot tangents are within 1.3 deg of the circle's, its
    mean curvature between knots within 25 % of 1/R, its point curvature 0.08-2.1 times it
    (it flattens where a coordinate peaks)."""
    th = np.linspace(0.0, np.pi, 37)                       # clockwise half circle, R = 30 m
    hp = P.HermitePath(np.c_[30 * np.cos(th), 30 * np.sin(th)], parametrization="chord")
    g = hp.point_at(hp.waypoint_s).gamma
    assert np.max(np.abs(P.ssa(g - (th + np.pi / 2))[1:-1])) < math.radians(1.3)
    mean_kappa = np.diff(np.unwrap(g)) / np.diff(hp.waypoint_s)
    np.testing.assert_allclose(mean_kappa * 30.0, 1.0, atol=0.25)   # starboard: kappa > 0
    s = np.linspace(0.0, 1.0, 201) * hp.length
    kappa = hp.point_at(s).kappa
    assert 0.05 < np.min(kappa) * 30.0 and np.max(kappa) * 30.0 < 2.2
    mirrored = P.HermitePath(np.c_[30 * np.cos(th), -30 * np.sin(th)], parametrization="chord")
    np.testing.assert_allclose(mirrored.point_at(s).kappa, -kappa, rtol=1e-9, atol=1e-12)


def test_mss_midpoints_make_the_polyline_with_sharp_corners():
    """SIMotter.m adds each leg's midpoint before hermiteSpline: makima then keeps every
    leg straight and stops at each corner (both slopes vanish), so its Hermite path is the
    polyline itself."""
    d = [MSS_WAYPOINTS[0]]
    for a, b in zip(MSS_WAYPOINTS[:-1], MSS_WAYPOINTS[1:], strict=True):
        d += [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2), b]
    hp = P.HermitePath(d)
    poly = P.Waypoints(MSS_WAYPOINTS)
    assert hp.length == pytest.approx(poly.length, abs=1e-9)
    s = np.linspace(0.0, hp.length, 3001)
    at = hp.point_at(s)
    assert np.max(np.abs(poly.project(at.x, at.y, track=False).y_e)) < 1e-9
    corners = hp.point_at(hp.waypoint_s[2:-1:2] + 1e-6).gamma
    legs = np.arctan2(*np.diff(np.array(MSS_WAYPOINTS, float), axis=0)[1:].T[::-1])
    np.testing.assert_allclose(P.ssa(corners - legs), 0.0, atol=1e-9)


def test_bad_input_is_refused_by_name():
    with pytest.raises(ValueError, match="parametrization='arc'"):
        P.HermitePath([(0, 0), (1, 1)], parametrization="arc")
    with pytest.raises(ValueError, match="spacing"):
        P.HermitePath([(0, 0), (1, 1)], spacing=0.0)
    with pytest.raises(ValueError, match="duplicates"):
        P.HermitePath([(0, 0), (1, 1), (1, 1)])
    with pytest.raises(ValueError, match="at least 2 distinct points"):
        P.HermitePath([(0, 0)])


def test_scenario_file_path_type(tmp_path):
    f = tmp_path / "h.toml"
    f.write_text('name = "h"\nduration = 10.0\nspeed = 1.5\n[path]\ntype = "hermite"\n'
                 'points = [[0, 0], [0, 200], [150, 200]]\nparametrization = "chord"\n'
                 '[laws.alos]\ndelta = 10.0\n')
    scenario, _ = ul.load_scenario(f)
    assert isinstance(scenario.path, P.HermitePath)
    assert scenario.path.parametrization == "chord"
    f.write_text(f.read_text().replace('parametrization = "chord"', "spline = 1"))
    with pytest.raises(ValueError, match="unknown key"):
        ul.load_scenario(f)


def test_otter_follows_the_hermite_path_of_mss_case_better_than_the_sharp_corners():
    """MSS's Otter waypoint case (0.3 m/s current, ALOS Delta = 10 m, gamma = 0.001): on the
    makima path through the same waypoints the worst |y_e| halves and the yaw effort drops
    tenfold, against the sharp-cornered polyline (measured: max |y_e| 2.20 m against 4.64 m,
    effort 163 against 1624 N m s)."""
    scenario, laws = ul.load_scenario("mss_waypoints")
    out = {}
    for name, path in (("corners", scenario.path), ("hermite", P.HermitePath(MSS_WAYPOINTS))):
        sc = dataclasses.replace(scenario, path=path)
        res = ul.simulate(sc.vessel, sc.path, laws["alos"], duration=sc.duration, dt=sc.dt,
                          speed=sc.speed, current=sc.current, initial=sc.initial, seed=0, log=False,
                          t_start=50.0)
        out[name] = res.metrics(t_start=50.0).iloc[0]
    assert out["hermite"]["time_to_complete"] > 0           # reached the end
    assert out["hermite"]["max_abs_ye"] < 0.6 * out["corners"]["max_abs_ye"]
    assert out["hermite"]["effort_tau_r"] < 0.2 * out["corners"]["effort_tau_r"]
    assert out["hermite"]["max_abs_ye"] == pytest.approx(2.20, abs=0.05)
