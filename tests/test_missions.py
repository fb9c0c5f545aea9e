"""Tests of usvlos.missions: WGS-84 <-> local NED, the four readers, Mission, errors."""

import dataclasses
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usvlos import missions
from usvlos import missions as M
from usvlos.missions import EXAMPLE_DIR, Mission, Skipped, load, to_geodetic, to_ned
from usvlos.paths import Waypoints

A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)
LAKE = (31.12, 120.971)          # Dianshan Lake (Wikipedia: 31 deg 07' 12" N, 120 deg 58' 16" E)

WPL = EXAMPLE_DIR / "lake.waypoints"
PLAN = EXAMPLE_DIR / "lake.plan"
GPX = EXAMPLE_DIR / "lake_track.gpx"


# ----------------------------------------------------------------------------
# independent references
# ----------------------------------------------------------------------------
def vincenty(lat1, lon1, lat2, lon2):
    """Geodesic distance on WGS-84 (Vincenty's inverse formula, ~0.1 mm)."""
    b = (1 - F) * A
    L = math.radians(lon2 - lon1)
    U1 = math.atan((1 - F) * math.tan(math.radians(lat1)))
    U2 = math.atan((1 - F) * math.tan(math.radians(lat2)))
    sU1, cU1, sU2, cU2 = math.sin(U1), math.cos(U1), math.sin(U2), math.cos(U2)
    lam = L
    for _ in range(200):
        sl, cl = math.sin(lam), math.cos(lam)
        ss = math.hypot(cU2 * sl, cU1 * sU2 - sU1 * cU2 * cl)
        if ss == 0.0:
            return 0.0
        cs = sU1 * sU2 + cU1 * cU2 * cl
        sigma = math.atan2(ss, cs)
        sa = cU1 * cU2 * sl / ss
        c2a = 1 - sa * sa
        c2sm = cs - 2 * sU1 * sU2 / c2a if c2a else 0.0
        C = F / 16 * c2a * (4 + F * (4 - 3 * c2a))
        prev = lam
        lam = L + (1 - C) * F * sa * (sigma + C * ss * (c2sm + C * cs * (-1 + 2 * c2sm ** 2)))
        if abs(lam - prev) < 1e-14:
            break
    u2 = c2a * (A * A - b * b) / (b * b)
    AA = 1 + u2 / 16384 * (4096 + u2 * (-768 + u2 * (320 - 175 * u2)))
    BB = u2 / 1024 * (256 + u2 * (-128 + u2 * (74 - 47 * u2)))
    ds = BB * ss * (c2sm + BB / 4 * (cs * (-1 + 2 * c2sm ** 2)
                                     - BB / 6 * c2sm * (-3 + 4 * ss ** 2) * (-3 + 4 * c2sm ** 2)))
    return b * AA * (sigma - ds)


def haversine(lat1, lon1, lat2, lon2, R=6371008.8):
    p1, p2 = math.radians(lat1), math.radians(lat2)
    h = (math.sin((p2 - p1) / 2) ** 2
         + math.cos(p1) * math.cos(p2) * math.sin(math.radians(lon2 - lon1) / 2) ** 2)
    return 2 * R * math.asin(math.sqrt(h))


def radii(lat):
    s = math.sin(math.radians(lat))
    M_ = A * (1 - E2) / (1 - E2 * s * s) ** 1.5
    N_ = A / math.sqrt(1 - E2 * s * s)
    return M_, N_


def equirectangular(lat, lon, origin, R=None):
    lat0, lon0 = origin
    M_, N_ = radii(lat0) if R is None else (R, R)
    return (M_ * np.radians(np.asarray(lat) - lat0),
            N_ * math.cos(math.radians(lat0)) * np.radians(np.asarray(lon) - lon0))


def dlon(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


# ----------------------------------------------------------------------------
# projection
# ----------------------------------------------------------------------------
def test_axes_and_origin():
    x, y = to_ned([31.12, 31.121, 31.12], [120.971, 120.971, 120.972])
    assert x[0] == 0.0 and y[0] == 0.0                    # origin: the first position
    assert x[1] > 110.0 and abs(y[1]) < 1e-6               # north is +x
    assert y[2] > 95.0 and abs(x[2]) < 0.01                # east is +y
    xs, ys = to_ned(31.121, 120.971, origin=LAKE)
    assert isinstance(xs, float) and xs == pytest.approx(x[1], abs=1e-9)


def test_arc_minute_of_latitude_at_60N():
    x, y = to_ned(60.0 + 1 / 60, 10.0, origin=(60.0, 10.0))
    ref = vincenty(60.0, 10.0, 60.0 + 1 / 60, 10.0)
    assert ref == pytest.approx(1856.874, abs=0.001)      # ~1855 m: the "nautical mile" at 60 N
    assert abs(math.hypot(x, y) - ref) < 1e-3
    M60, _ = radii(60.0 + 1 / 120)                         # meridian arc with M at the mid-latitude
    assert abs(x - M60 * math.radians(1 / 60)) < 1e-3
    assert abs(y) < 1e-9


def test_thousandth_degree_of_longitude_at_equator():
    x, y = to_ned(0.0, 0.001, origin=(0.0, 0.0))
    assert y == pytest.approx(A * math.sin(math.radians(0.001)), abs=1e-9)   # chord in the tangent plane
    assert y == pytest.approx(111.3195, abs=1e-4)
    assert abs(y - vincenty(0.0, 0.0, 0.0, 0.001)) < 1e-6
    assert abs(x) < 1e-9


def test_dateline():
    x, y = to_ned(0.0, -179.9995, origin=(0.0, 179.9995))
    assert y == pytest.approx(111.3195, abs=1e-4) and abs(x) < 1e-9
    lat, lon = to_geodetic(0.0, 111.3195, origin=(0.0, 179.9995))
    assert abs(dlon(lon, -179.9995)) < 1e-8


def test_distances_against_vincenty_and_haversine():
    rng = np.random.default_rng(0)
    lat0, lon0 = LAKE
    lat, lon = to_geodetic(rng.uniform(-1400, 1400, 40), rng.uniform(-1400, 1400, 40), origin=LAKE)
    x, y = to_ned(lat, lon, origin=LAKE)
    worst_v = worst_h = 0.0
    for i in range(40):
        for j in range(i + 1, 40):
            d = math.hypot(x[i] - x[j], y[i] - y[j])
            worst_v = max(worst_v, abs(d - vincenty(lat[i], lon[i], lat[j], lon[j])))
            worst_h = max(worst_h, abs(d / haversine(lat[i], lon[i], lat[j], lon[j]) - 1))
    assert worst_v < 1e-3          # the tangent plane keeps lake-sized distances to < 1 mm
    assert worst_h < 5e-3          # a sphere is good to 0.5 % only


def test_flat_earth_error_bound():
    """The numbers of the module docstring: equirectangular vs exact NED at 31.12 N."""
    g = np.linspace(-5000.0, 5000.0, 201)
    X, Y = np.meshgrid(g, g)
    r = np.hypot(X, Y).ravel()
    lat, lon = to_geodetic(X.ravel(), Y.ravel(), origin=LAKE)
    xe, ye = equirectangular(lat, lon, LAKE)
    xs, ys = equirectangular(lat, lon, LAKE, R=6371008.8)
    err = np.hypot(X.ravel() - xe, Y.ravel() - ye)
    err_sphere = np.hypot(X.ravel() - xs, Y.ravel() - ys)
    within = {R: err[r <= R].max() for R in (500.0, 1000.0, 2000.0, 5000.0)}
    assert within[500.0] == pytest.approx(0.0137, abs=0.0005)
    assert within[1000.0] == pytest.approx(0.0547, abs=0.001)
    assert within[2000.0] == pytest.approx(0.219, abs=0.003)
    assert within[5000.0] == pytest.approx(1.37, abs=0.01)
    assert within[2000.0] > 0.01                       # not good to 1 cm over 2 km
    assert err_sphere[r <= 2000.0].max() == pytest.approx(5.84, abs=0.02)
    # the leading term r^2 tan(lat0) / (2 N) sets the scale
    _, N_ = radii(LAKE[0])
    assert 1.0 < within[2000.0] / (2000.0 ** 2 * math.tan(math.radians(LAKE[0])) / (2 * N_)) < 1.3


def test_round_trip_grid():
    rng = np.random.default_rng(1)
    for lat0 in (-89.0, -60.0, -31.0, 0.0, 31.12, 60.0, 89.0):
        lon0 = float(rng.uniform(-180, 180))
        x = rng.uniform(-20000, 20000, 200)
        y = rng.uniform(-20000, 20000, 200)
        lat, lon = to_geodetic(x, y, origin=(lat0, lon0))
        x2, y2 = to_ned(lat, lon, origin=(lat0, lon0))
        assert np.max(np.abs(x2 - x)) < 1e-6 and np.max(np.abs(y2 - y)) < 1e-6
        lat3, lon3 = to_geodetic(x2, y2, origin=(lat0, lon0))
        assert np.max(np.abs(lat3 - lat)) < 1e-9 and np.max(np.abs(dlon(lon3, lon))) < 1e-9


@settings(max_examples=200, deadline=None, derandomize=True)
@given(lat0=st.floats(-85, 85), lon0=st.floats(-180, 180),
       dlat=st.floats(-0.2, 0.2), dlo=st.floats(-0.2, 0.2))
def test_round_trip_property(lat0, lon0, dlat, dlo):
    lat = lat0 + dlat
    lon = (lon0 + dlo + 180.0) % 360.0 - 180.0
    x, y = to_ned(lat, lon, origin=(lat0, lon0))
    lat2, lon2 = to_geodetic(x, y, origin=(lat0, lon0))
    assert abs(lat2 - lat) < 1e-9 and abs(dlon(lon2, lon)) < 1e-9


def test_projection_errors():
    with pytest.raises(ValueError, match=r"position 1: latitude 91\.0 is outside \[-90, 90\]"):
        to_ned([31.0, 91.0], [121.0, 121.0])
    with pytest.raises(ValueError, match=r"position 0: longitude 181\.0 is outside \[-180, 180\]"):
        to_ned(31.0, 181.0)
    with pytest.raises(ValueError, match="latitude nan is not finite"):
        to_ned([31.0, np.nan], [121.0, 121.0])
    with pytest.raises(ValueError, match="90 deg or more from the origin"):
        to_ned(-31.0, -59.0, origin=(31.0, 121.0))
    with pytest.raises(ValueError, match="origin"):
        to_ned(31.0, 121.0, origin=(31.0,))
    with pytest.raises(ValueError, match="outside the Earth's outline"):
        to_geodetic(1e7, 0.0, origin=LAKE)
    with pytest.raises(ValueError, match=r"x\[0\]=nan is not finite"):
        to_geodetic(np.nan, 0.0, origin=LAKE)
    with pytest.raises(ValueError, match="do not broadcast"):
        to_ned([1.0, 2.0], [1.0, 2.0, 3.0])


# ----------------------------------------------------------------------------
# the example missions
# ----------------------------------------------------------------------------
def test_lake_waypoints():
    m = load(WPL)
    assert isinstance(m, Mission) and m.format == "waypoints" and m.source == str(WPL)
    assert m.points.shape == (8, 2) and m.latlon.shape == (8, 2)
    assert m.lines.tolist() == [3, 5, 6, 7, 8, 9, 10, 11]
    assert m.origin == tuple(m.latlon[0]) and m.points[0].tolist() == [0.0, 0.0]
    assert m.home == (31.1182, 120.9676)
    assert [(s.line, s.index, s.command, s.name) for s in m.skipped] == [
        (2, 0, 16, "HOME"), (4, 2, 178, "DO_CHANGE_SPEED")]
    assert "include_home=True" in m.skipped[0].reason
    # the survey as planned: legs of 240 m along 30 deg, 40 m apart (lat/lon kept to 1e-8 deg ~ 1 mm)
    d = np.diff(m.points, axis=0)
    legs = np.hypot(d[:, 0], d[:, 1])
    np.testing.assert_allclose(legs, [240, 40, 240, 40, 240, 40, 240], atol=2e-3)
    heading = np.degrees(np.arctan2(d[0, 1], d[0, 0]))
    assert heading == pytest.approx(30.0, abs=1e-3)
    # and near the middle of Dianshan Lake
    assert max(vincenty(*LAKE, la, lo) for la, lo in m.latlon) < 500.0


def test_lake_path():
    m = load(WPL, turn_radius=5.0)
    p = m.path()
    assert isinstance(p, Waypoints) and p.turn_radius == 5.0 and m.turn_radius == 5.0
    corner = 2 * 5.0 - 5.0 * math.pi / 2                 # saved by one 90-degree fillet
    assert p.length == pytest.approx(1080.0 - 6 * corner, abs=0.01)
    sharp = m.path(turn_radius=None)
    assert sharp.turn_radius is None and sharp.length == pytest.approx(1080.0, abs=0.01)
    assert m.path(turn_radius=2.0).length == pytest.approx(1080.0 - 6 * (4.0 - math.pi), abs=0.01)
    assert load(WPL).path().turn_radius is None
    np.testing.assert_array_equal(p.points, m.points)


def test_include_home_and_origin():
    m = load(WPL, include_home=True)
    assert m.points.shape == (9, 2) and m.lines[0] == 2 and m.origin == m.home
    assert [s.name for s in m.skipped] == ["DO_CHANGE_SPEED"]
    assert m.points[1] == pytest.approx([-23.76, 33.0], abs=2e-3)
    h = load(WPL, origin="home")
    assert h.points.shape == (8, 2) and h.origin == h.home
    np.testing.assert_allclose(h.points, m.points[1:], atol=1e-9)
    g = load(WPL, origin=LAKE)
    x, y = to_ned(g.latlon[:, 0], g.latlon[:, 1], origin=LAKE)
    np.testing.assert_allclose(g.points, np.c_[x, y], atol=1e-12)


def test_plan_is_the_same_mission():
    w = load(WPL, include_home=True)
    p = load(PLAN, include_home=True)
    assert p.format == "plan"
    np.testing.assert_array_equal(p.latlon, w.latlon)
    np.testing.assert_allclose(p.points, w.points, atol=1e-12)
    assert p.home == w.home
    w2, p2 = load(WPL), load(PLAN)
    key = [(s.index, s.command, s.name, s.reason) for s in w2.skipped]
    assert [(s.index, s.command, s.name, s.reason) for s in p2.skipped] == key
    # lines point at the items: each kept item's line opens an object with command 16
    text = PLAN.read_text().splitlines()
    assert all(text[ln - 1].strip() == "{" for ln in p2.lines)
    assert '"plannedHomePosition"' in text[p2.skipped[0].line - 1]


def test_gpx_track_follows_the_mission():
    m = load(WPL, turn_radius=5.0)
    g = load(GPX, origin=m.origin)
    assert g.format == "gpx" and g.points.shape == (74, 2) and g.skipped == ()
    assert g.lines.tolist() == list(range(14, 14 + 74))
    pr = m.path().project(g.points[:, 0], g.points[:, 1], track=False)
    assert np.all(np.diff(pr.s) > 0)                      # driven in order
    assert np.abs(pr.y_e[0]) > 20.0                        # starts at home, 40 m from the first waypoint
    assert np.max(np.abs(pr.y_e[3:])) < 4.0              # then stays on the survey lines
    assert np.hypot(*(g.points[-1] - m.points[-1])) < 20.0


# ----------------------------------------------------------------------------
# Mission object
# ----------------------------------------------------------------------------
def test_mission_is_frozen_and_read_only():
    m = load(WPL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.points = None
    for a in (m.points, m.latlon, m.lines):
        with pytest.raises(ValueError):
            a[0] = 0
    assert "n_points=8" in repr(m)
    df = m.to_frame()
    assert df.columns.tolist() == ["line", "lat", "lon", "x", "y"] and len(df) == 8


def test_mission_direct_validation():
    with pytest.raises(ValueError, match="lines must be 2 integers"):
        Mission(points=[(0, 0), (1, 0)], latlon=[(0, 0), (0, 0)], origin=(0, 0), source="s", lines=[1])
    with pytest.raises(ValueError, match="latlon has shape"):
        Mission(points=[(0, 0), (1, 0)], latlon=[(0, 0)], origin=(0, 0), source="s", lines=[1, 2])


# ----------------------------------------------------------------------------
# turn radius errors name the file and the lines
# ----------------------------------------------------------------------------
def test_turn_radius_does_not_fit():
    msg = (r"lake\.waypoints' line ([56]): turn_radius=25\.0 does not fit at waypoint [12] \(line \1\): the "
           r"leg from waypoint 1 \(line 5\) to 2 \(line 6\) is 40\.0\d* m long .* at most 20\.0\d* m fits")
    with pytest.raises(ValueError, match=msg):
        load(WPL, turn_radius=25.0)
    m = load(WPL, turn_radius=5.0)
    with pytest.raises(ValueError, match=msg) as exc:
        m.path(turn_radius=25.0)
    assert isinstance(exc.value.__cause__, ValueError)
    with pytest.raises(ValueError, match=r"lake\.waypoints': turn_radius=-1\.0 must be > 0"):
        m.path(turn_radius=-1.0)


# ----------------------------------------------------------------------------
# .waypoints files
# ----------------------------------------------------------------------------
HOME = "0\t1\t0\t16\t0\t0\t0\t0\t31.118200\t120.967600\t3.000000\t1"


def wp_row(i, lat, lon, cmd=16, frame=3, p=(0, 0, 0, 0)):
    return f"{i}\t0\t{frame}\t{cmd}\t" + "\t".join(str(v) for v in p) + f"\t{lat}\t{lon}\t0\t1"


def write(tmp_path, name, text):
    f = tmp_path / name
    f.write_text(text)
    return f


def wpl(tmp_path, *rows, header="QGC WPL 110", home=HOME):
    return write(tmp_path, "m.waypoints", "\n".join([header, home, *rows]) + "\n")


ROWS = [wp_row(1, 31.118, 120.968), wp_row(2, 31.119, 120.968), wp_row(3, 31.119, 120.969)]


def test_waypoints_minimal_and_layout(tmp_path):
    m = load(wpl(tmp_path, *ROWS))
    assert m.lines.tolist() == [3, 4, 5]
    spaced = write(tmp_path, "s.waypoints", "QGC WPL 110\r\n" + "\r\n".join(
        r.replace("\t", "  ") for r in [HOME, "", *ROWS, "   "]) + "\r\n")
    s = load(spaced)                                      # blanks for tabs, CRLF, blank lines
    assert s.lines.tolist() == [4, 5, 6]
    np.testing.assert_array_equal(s.latlon, m.latlon)
    txt = write(tmp_path, "m.txt", (tmp_path / "m.waypoints").read_text())
    assert load(txt, format="waypoints").points.shape == (3, 2)


def test_waypoints_other_commands(tmp_path):
    f = wpl(tmp_path,
            wp_row(1, 0, 0, cmd=22),                                  # NAV_TAKEOFF at current position
            wp_row(2, 31.118, 120.968),
            wp_row(3, 31.1185, 120.9685, cmd=19, p=(5, 0, 0, 0)),     # NAV_LOITER_TIME 5 s
            wp_row(4, 0, 0, cmd=178, frame=2, p=(1, 2.0, -1, 0)),     # DO_CHANGE_SPEED
            wp_row(5, 31.119, 120.968),
            wp_row(6, 0, 0, cmd=177, frame=2, p=(2, 3, 0, 0)),        # DO_JUMP to 2, 3 times
            wp_row(7, 0, 0, cmd=20, frame=2))                         # RTL
    with pytest.warns(UserWarning, match=r"line 8: item 6 DO_JUMP: jump to item 2, 3 time\(s\)"):
        m = load(f)
    assert m.lines.tolist() == [4, 7]
    assert [(s.line, s.index, s.command, s.name) for s in m.skipped] == [
        (2, 0, 16, "HOME"), (3, 1, 22, "NAV_TAKEOFF"), (5, 3, 19, "NAV_LOITER_TIME"),
        (6, 4, 178, "DO_CHANGE_SPEED"), (8, 6, 177, "DO_JUMP"), (9, 7, 20, "NAV_RETURN_TO_LAUNCH")]
    r = {s.name: s.reason for s in m.skipped}
    assert "without a position" in r["NAV_TAKEOFF"]
    assert "commands=(16, 19, 22)" in r["NAV_LOITER_TIME"] and "(31.1185, 120.9685)" in r["NAV_LOITER_TIME"]
    assert "not a navigation command" in r["DO_CHANGE_SPEED"]
    assert "jump to item 2, 3 time(s)" in r["DO_JUMP"] and "not expanded" in r["DO_JUMP"]
    assert "returns to home" in r["NAV_RETURN_TO_LAUNCH"]
    with pytest.warns(UserWarning, match="DO_JUMP"):
        k = load(f, commands=(16, 19))
    assert k.lines.tolist() == [4, 5, 7] and "NAV_LOITER_TIME" not in [s.name for s in k.skipped]
    assert k.holds == ((1, 5.0),)                  # the loiter time is a hold at its point
    assert k.speed_schedule == ((2, 2.0),)         # from the waypoint after the DO_CHANGE_SPEED


# ----------------------------------------------------------------------------
# mission-item semantics: acceptance radii, holds, speed changes, loiters
# ----------------------------------------------------------------------------
def test_item_semantics_shipped():
    for f in (WPL, PLAN):
        with warnings.catch_warnings():
            warnings.simplefilter("error")         # the shipped missions hold nothing unhonoured
            m = load(f)
        np.testing.assert_array_equal(m.acceptance_radii, np.full(8, 2.0))   # param 2 = 2 m each
        assert m.speed_schedule == ((1, 1.5),) and m.holds == ()
        assert not m.acceptance_radii.flags.writeable
        h = load(f, include_home=True)             # home is point 0: no radius, indices shift
        assert np.isnan(h.acceptance_radii[0]) and h.speed_schedule == ((2, 1.5),)
    g = load(GPX)
    assert np.all(np.isnan(g.acceptance_radii)) and g.speed_schedule == () and g.holds == ()


def test_item_semantics_waypoints(tmp_path):
    f = wpl(tmp_path,
            wp_row(1, 31.118, 120.968, p=(0, 3.5, 0, 0)),           # radius 3.5 m
            wp_row(2, 0, 0, cmd=178, frame=2, p=(1, 2.5, -1, 0)),    # 2.5 m/s from waypoint 1 on
            wp_row(3, 31.119, 120.968, p=(12, 0, 0, 0)),             # hold 12 s, default radius
            wp_row(4, 0, 0, cmd=178, frame=2, p=(0, -1, -1, 0)),     # no change: not scheduled
            wp_row(5, 0, 0, cmd=178, frame=2, p=(1, 1.0, -1, 0)),    # overridden by the next one
            wp_row(6, 0, 0, cmd=178, frame=2, p=(1, -2, -1, 0)),     # back to the default
            wp_row(7, 31.119, 120.969, p=(0, 1.2, 0, 0)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # nothing here is beyond usvlos
        m = load(f)
    np.testing.assert_array_equal(m.acceptance_radii, [3.5, np.nan, 1.2])
    assert m.holds == ((1, 12.0),)
    assert len(m.speed_schedule) == 2 and m.speed_schedule[0] == (1, 2.5)
    assert m.speed_schedule[1][0] == 2 and math.isnan(m.speed_schedule[1][1])
    r = {s.index: s.reason for s in m.skipped}
    assert "2.5 m/s from the next waypoint" in r[2] and "no change" in r[4] and "default" in r[6]


def test_item_semantics_repeat_and_plan(tmp_path):
    f = wpl(tmp_path, ROWS[0], wp_row(2, 31.118, 120.968, p=(4, 0, 0, 0)),   # a repeat holding 4 s
            wp_row(3, 0, 0, cmd=178, frame=2, p=(1, 0.8, -1, 0)), wp_row(4, 31.119, 120.968),
            wp_row(5, 31.119, 120.969))
    m = load(f)
    assert m.lines.tolist() == [3, 6, 7] and m.holds == ((0, 4.0),) and m.speed_schedule == ((1, 0.8),)
    items = [simple(16, 31.118, 120.968), simple(178, 0, 0, frame=2, p1=1), simple(16, 31.119, 120.968, p1=7),
             simple(16, 31.119, 120.969)]
    items[0]["params"][1] = 2.5
    items[1]["params"][1] = 1.8
    items[1]["params"][2] = -1
    p = load(plan(tmp_path, items))
    np.testing.assert_array_equal(p.acceptance_radii, [2.5, np.nan, np.nan])
    assert p.holds == ((1, 7.0),) and p.speed_schedule == ((1, 1.8),)


@pytest.mark.parametrize("row, match, schedule", [
    (wp_row(2, 0, 0, cmd=178, frame=2, p=(1, 2.0, 50, 0)), r"line 4: item 2 DO_CHANGE_SPEED: throttle param3=50",
     ((1, 2.0),)),                                 # the speed is honoured, the throttle is not
    (wp_row(2, 0, 0, cmd=178, frame=2, p=(2, 2.0, -1, 0)), r"line 4: item 2 DO_CHANGE_SPEED: speed type param1=2",
     ()),
    (wp_row(2, 0, 0, cmd=178, frame=2, p=(1, -3.0, -1, 0)), r"line 4: item 2 DO_CHANGE_SPEED: speed param2=-3", ()),
    (wp_row(2, 31.1185, 120.968, cmd=17), r"line 4: item 2 NAV_LOITER_UNLIM: ArduPilot loiters here for ever", ()),
    (wp_row(2, 31.1185, 120.968, p=(-5, 0, 0, 0)), r"line 4: item 2 NAV_WAYPOINT: hold time param1=-5", ()),
])
def test_item_semantics_warned(tmp_path, row, match, schedule):
    f = wpl(tmp_path, ROWS[0], row, wp_row(3, 31.119, 120.968), wp_row(4, 31.119, 120.969))
    with pytest.warns(UserWarning, match=match):
        m = load(f)
    assert m.speed_schedule == schedule and m.holds == ()


def test_item_semantics_loiters_kept(tmp_path):
    f = wpl(tmp_path, ROWS[0], wp_row(2, 31.1185, 120.968, cmd=18, p=(3, 0, 0, 0)),
            wp_row(3, 31.1187, 120.968, cmd=17), wp_row(4, 31.119, 120.969))
    with pytest.warns(UserWarning) as rec:
        m = load(f, commands=(16, 17, 18))
    msgs = [str(w.message) for w in rec]
    assert any("line 4: item 2 NAV_LOITER_TURNS" in t and "3 turn(s)" in t for t in msgs)
    assert any("line 5: item 3 NAV_LOITER_UNLIM" in t and "never reached" in t for t in msgs)
    assert m.lines.tolist() == [3, 4, 5, 6] and m.holds == ()


def test_item_semantics_speed_after_last(tmp_path):
    f = wpl(tmp_path, *ROWS, wp_row(4, 0, 0, cmd=178, frame=2, p=(1, 2.0, -1, 0)))
    with pytest.warns(UserWarning, match=r"line 6: DO_CHANGE_SPEED after the last waypoint"):
        m = load(f)
    assert m.speed_schedule == ()


@pytest.mark.parametrize("row, match", [
    (wp_row(2, 31.119, 120.968, p=(0, -2, 0, 0)), r"line 4: item 2 NAV_WAYPOINT has param2 \(acceptance radius\) -2"),
    (wp_row(2, 31.119, 120.968, p=(0, "nan", 0, 0)), r"line 4: item 2 NAV_WAYPOINT has param2"),
    (wp_row(2, 31.119, 120.968, p=("inf", 0, 0, 0)), r"line 4: item 2 NAV_WAYPOINT has param1 \(hold time\) inf"),
])
def test_item_semantics_refused(tmp_path, row, match):
    with pytest.raises(ValueError, match=match):
        load(wpl(tmp_path, ROWS[0], row))


def test_mission_radii_and_speeds(tmp_path):
    f = wpl(tmp_path,
            wp_row(1, 31.118, 120.968, p=(0, 3.5, 0, 0)),
            wp_row(2, 0, 0, cmd=178, frame=2, p=(1, 2.5, -1, 0)),
            wp_row(3, 31.119, 120.968),
            wp_row(4, 0, 0, cmd=178, frame=2, p=(1, -2, -1, 0)),
            wp_row(5, 31.119, 120.969, p=(0, 1.2, 0, 0)),
            wp_row(6, 31.118, 120.969))
    m = load(f)
    np.testing.assert_array_equal(m.radii(2.0), [3.5, 2.0, 1.2, 2.0])
    np.testing.assert_array_equal(m.speeds(1.0), [1.0, 2.5, 1.0, 1.0])     # -2: back to cruise
    for bad in (0.0, -1.0, float("nan"), True, "2"):
        with pytest.raises(ValueError, match=r"default=.* must be a finite number > 0"):
            m.radii(bad)
        with pytest.raises(ValueError, match=r"cruise=.* must be a finite number > 0"):
            m.speeds(bad)


def test_mission_semantics_validated():
    xy = np.array([(0.0, 0.0), (100.0, 0.0), (100.0, 50.0)])
    lat, lon = to_geodetic(xy[:, 0], xy[:, 1], origin=LAKE)
    kw = dict(points=xy, latlon=np.c_[lat, lon], origin=LAKE, source="x", lines=[1, 2, 3])
    ok = Mission(**kw, acceptance_radii=[1.0, np.nan, 2.0], speed_schedule=[(0, 1.5), (2, np.nan)],
                 holds=[(1, 3.0)])
    assert ok.speed_schedule[0] == (0, 1.5) and ok.holds == ((1, 3.0),)
    for bad, match in [(dict(acceptance_radii=[1.0, 0.0, 2.0]), "acceptance_radii must be 3 radii"),
                       (dict(acceptance_radii=[1.0, 2.0]), "acceptance_radii must be 3 radii"),
                       (dict(speed_schedule=[(1, 1.0), (1, 2.0)]), r"waypoint index 1 must be an integer in \(1, 3\)"),
                       (dict(speed_schedule=[(3, 1.0)]), r"waypoint index 3"),
                       (dict(speed_schedule=[(0, -1.0)]), r"value -1.0 at waypoint 0 must be a speed"),
                       (dict(holds=[(0, np.nan)]), r"holds: value nan at waypoint 0 must be a hold time > 0 s"),
                       (dict(holds=[1.0]), r"holds=\[1.0\] must be a sequence")]:
        with pytest.raises(ValueError, match=match):
            Mission(**kw, **bad)


@pytest.mark.parametrize("text, match", [
    ("", r"m\.waypoints' line 1: the file is empty"),
    ("  \n\n", r"line 1: the file is empty"),
    ("QGC WPL 120\n" + HOME + "\n", r"line 1: header 'QGC WPL 120'; expected 'QGC WPL 110': version '120'"),
    (HOME + "\n" + ROWS[0] + "\n", r"line 1: .*the header is missing"),
    ("lat,lon\n31,121\n", r"line 1: .*not a QGC WPL mission file"),
    ("QGC WPL 110\n", r"line 1: no mission items after the header"),
])
def test_waypoints_header_errors(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        load(write(tmp_path, "m.waypoints", text))


@pytest.mark.parametrize("rows, match", [
    ([ROWS[0], "2\t0\t3\t16\t0\t0\t0\t0\t31.119\t120.968\t0"], r"line 4: 11 columns; a QGC WPL 110 line has 12"),
    ([wp_row(1, "31.11x", 120.968), ROWS[1]], r"line 3: column 9 LATITUDE is '31\.11x', not a number"),
    ([ROWS[0], "2\t0\t3\tsixteen\t0\t0\t0\t0\t31.119\t120.968\t0\t1"],
     r"line 4: column 4 COMMAND is 'sixteen', not an integer"),
    ([wp_row(1, "nan", 120.968), ROWS[1]], r"line 3: NAV_WAYPOINT latitude nan is not finite"),
    ([ROWS[0], wp_row(2, 31.119, "inf")], r"line 4: NAV_WAYPOINT longitude inf is not finite"),
    ([ROWS[0], wp_row(2, 91.0, 120.968)], r"line 4: NAV_WAYPOINT latitude 91\.0 is outside \[-90, 90\] deg"),
    ([ROWS[0], wp_row(2, 31.119, -180.5)], r"line 4: NAV_WAYPOINT longitude -180\.5 is outside \[-180, 180\]"),
    ([ROWS[0], wp_row(2, 120.968, 31.119)], r"line 4: .*latitude 120\.968 .*swapped"),
    ([ROWS[0]], r"m\.waypoints' line 3: only one point; a path needs at least 2; skipped: \[\(2, 'HOME'\)\]"),
    ([], r"m\.waypoints' lines 1-2: no points"),
    ([ROWS[0], wp_row(2, 31.118, 120.968)], r"lines 3-4: all 2 points are at the same position"),
    ([ROWS[0], wp_row(2, 31.118, 120.968, cmd=178, frame=2, p=(1, 2.0, -1, 0)), wp_row(3, 31.118, 120.968)],
     r"lines 3-5: all 2 points are at the same position"),
    ([ROWS[0], wp_row(3, 31.119, 120.968)], r"line 4: INDEX 3 where 2 is expected"),
    ([ROWS[0], wp_row(2, 31.119, 120.968, frame=1)], r"line 4: .*frame 1 \(LOCAL_NED\)"),
    ([ROWS[0], wp_row(2, 0, 0)], r"line 4: .*latitude 0, longitude 0.*current position"),
])
def test_waypoints_row_errors(tmp_path, rows, match):
    with pytest.raises(ValueError, match=match):
        load(wpl(tmp_path, *rows))


def test_waypoints_home(tmp_path):
    # slot 0 is home whatever its command: a takeoff (22) or command 0 there is home too
    for cmd in (22, 0):
        m = load(wpl(tmp_path, *ROWS, home=wp_row(0, 31.1175, 120.968, cmd=cmd)))
        assert m.home == (31.1175, 120.968) and m.lines.tolist() == [3, 4, 5]
        assert (m.skipped[0].line, m.skipped[0].command, m.skipped[0].name) == (2, cmd, "HOME")
        assert f"item 0 has command {cmd}" in m.skipped[0].reason
    with pytest.raises(ValueError, match=r"line 2: home latitude 95\.0 is outside"):
        load(wpl(tmp_path, *ROWS, home=wp_row(0, 95.0, 120.968)))
    unset = wpl(tmp_path, *ROWS, home=wp_row(0, 0, 0, frame=0))
    m = load(unset)
    assert m.home is None and m.skipped[0].reason == "home position not set (0, 0)"
    with pytest.raises(ValueError, match=r"line 2: include_home=True but its home position is not set"):
        load(unset, include_home=True)
    with pytest.raises(ValueError, match=r"origin='home' but the file has no home position"):
        load(unset, origin="home")
    loop = load(wpl(tmp_path, *ROWS, wp_row(4, 31.118, 120.968)))    # back to the start: allowed
    assert loop.points.shape == (4, 2) and np.allclose(loop.points[-1], 0.0)


# ----------------------------------------------------------------------------
# .plan files
# ----------------------------------------------------------------------------
def simple(cmd, lat, lon, frame=3, p1=0):
    return {"autoContinue": True, "command": cmd, "doJumpId": 1, "frame": frame,
            "params": [p1, 0, 0, None, lat, lon, 0], "type": "SimpleItem"}


def plan(tmp_path, items, home=(31.1182, 120.9676, 3), **extra):
    doc = {"fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
           "mission": {"items": items, "plannedHomePosition": list(home) if isinstance(home, tuple) else home,
                       "version": 2, **extra}}
    if home is None:
        del doc["mission"]["plannedHomePosition"]
    return write(tmp_path, "m.plan", json.dumps(doc, indent=4))


def survey(points, vis):
    gen = [simple(16, *points[0]), simple(206, 0, 0, frame=2, p1=25.0)] + [simple(16, *q) for q in points[1:]]
    return {"type": "ComplexItem", "complexItemType": "survey", "version": 5,
            "polygon": [[31.1, 120.9], [31.2, 120.9], [31.2, 121.0]],
            "TransectStyleComplexItem": {"Items": gen, "VisualTransectPoints": vis, "version": 1}}


def test_plan_survey(tmp_path):
    pts = [(31.1180, 120.9680), (31.1190, 120.9680), (31.1191, 120.9682), (31.1181, 120.9682)]
    vis = [[31.11805, 120.9680], [31.11895, 120.9680], [31.11905, 120.9682], [31.11815, 120.9682]]
    f = plan(tmp_path, [simple(16, 31.1175, 120.9678), survey(pts, vis), simple(20, 0, 0, frame=2)])
    m = load(f)
    np.testing.assert_array_equal(m.latlon, [(31.1175, 120.9678), *pts])
    assert [(s.index, s.name) for s in m.skipped] == [(0, "HOME"), (3, "DO_SET_CAM_TRIGG_DIST"),
                                                      (7, "NAV_RETURN_TO_LAUNCH")]
    t = load(f, survey="transects")
    np.testing.assert_array_equal(t.latlon, [(31.1175, 120.9678), *map(tuple, vis)])
    lines = f.read_text().splitlines()
    assert all(lines[ln - 1].strip() == "[" for ln in t.lines[1:])        # each transect point's line
    rep = [s for s in t.skipped if s.name == "survey Items"]
    assert len(rep) == 1 and "5 generated mission items (mission indices 2..6)" in rep[0].reason
    assert [s.index for s in t.skipped if s.name == "NAV_RETURN_TO_LAUNCH"] == [7]


def test_plan_errors(tmp_path):
    with pytest.raises(ValueError, match=r"m\.plan' line 3: not valid JSON: Expecting"):
        load(write(tmp_path, "m.plan", '{\n "fileType": "Plan",\n "mission": {,}\n}'))
    with pytest.raises(ValueError, match=r"line 1: the file is empty"):
        load(write(tmp_path, "m.plan", "\n"))
    with pytest.raises(ValueError, match=r"line 1: not a QGroundControl plan: \"fileType\" is 'Mission'"):
        load(write(tmp_path, "m.plan", '{"fileType": "Mission"}'))
    with pytest.raises(ValueError, match=r"no \"mission\" object"):
        load(write(tmp_path, "m.plan", '{"fileType": "Plan"}'))
    structure = {"type": "ComplexItem", "complexItemType": "StructureScan", "version": 3}
    f = plan(tmp_path, [simple(16, 31.1, 120.9), structure])
    line = [k for k, t in enumerate(f.read_text().splitlines(), 1) if '"StructureScan"' in t][0] - 2
    with pytest.raises(ValueError, match=rf"line {line}: mission.items\[1\] is a ComplexItem 'StructureScan'; only "
                                         "survey and CorridorScan"):
        load(f)
    bad = simple(16, None, 120.9)
    f = plan(tmp_path, [simple(16, 31.1, 120.9), bad])
    with pytest.raises(ValueError, match=r"mission.items\[1\] NAV_WAYPOINT has latitude params\[4\]=None"):
        load(f)
    with pytest.raises(ValueError, match=r"params .* a list of 7 values"):
        load(plan(tmp_path, [simple(16, 31.1, 120.9), {"type": "SimpleItem", "command": 16, "frame": 3,
                                                        "params": [0, 0, 0, 0, 31.2]}]))
    with pytest.raises(ValueError, match=r"has a coordinate but neither \"params\" nor \['param1'"):
        load(plan(tmp_path, [simple(16, 31.1, 120.9), {"type": "SimpleItem", "command": 16, "frame": 3,
                                                        "coordinate": [31.2, 120.9, 0]}]))
    with pytest.raises(ValueError, match=r"coordinate \[31.2, 120.9\]; \[lat, lon, alt\] is expected"):
        load(plan(tmp_path, [simple(16, 31.1, 120.9), {"type": "SimpleItem", "command": 16, "frame": 3,
                                                        "coordinate": [31.2, 120.9],
                                                        "params": [0, 0, 0, 0]}]))
    with pytest.raises(ValueError, match=r"plannedHomePosition\" is 'here'"):
        load(plan(tmp_path, [simple(16, 31.1, 120.9)], home="here"))
    with pytest.raises(ValueError, match=r"line 10: mission.items\[0\] \(survey\) has no \"Items\" list"):
        load(plan(tmp_path, [{"type": "ComplexItem", "complexItemType": "survey",
                              "TransectStyleComplexItem": {"VisualTransectPoints": []}}]))
    with pytest.raises(ValueError, match=r"type 'Fence'"):
        load(plan(tmp_path, [{"type": "Fence"}]))
    nohome = load(plan(tmp_path, [simple(16, 31.1, 120.9), simple(16, 31.2, 120.9)], home=None))
    assert nohome.home is None and nohome.skipped == ()
    with pytest.raises(ValueError, match="include_home=True but it has no home position"):
        load(plan(tmp_path, [simple(16, 31.1, 120.9), simple(16, 31.2, 120.9)], home=None), include_home=True)


# ----------------------------------------------------------------------------
# .csv files
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("header, kw", [
    ("time,Latitude,Longitude,alt", {}),
    (" LAT , Lng ", {}),
    ("lat,long", {}),
    ("LATITUDE,lon", {}),
    ("phi,lam", {"lat": "phi", "lon": "lam"}),
])
def test_csv_columns(tmp_path, header, kw):
    n = len(header.split(","))
    rows = [[31.118, 120.968], [31.119, 120.968], [31.119, 120.969]]

    def row(r):
        if n == 4:
            return f"0,{r[0]},{r[1]},3"
        return f"{r[0]},{r[1]}"
    f = write(tmp_path, "t.csv", header + "\n" + "\n".join(row(r) for r in rows) + "\n")
    m = load(f, **kw)
    assert m.format == "csv" and m.lines.tolist() == [2, 3, 4]
    np.testing.assert_array_equal(m.latlon, rows)


def test_csv_blank_lines_and_delimiter(tmp_path):
    f = write(tmp_path, "t.csv", "lat;lon\n31.118;120.968\n\n31.119;120.968\n\n")
    m = load(f, delimiter=";")
    assert m.lines.tolist() == [2, 4]


@pytest.mark.parametrize("text, kw, match", [
    ("", {}, r"t\.csv' line 1: the file is empty"),
    ("x,y\n1,2\n3,4\n", {}, r"line 1: no latitude column \(looked for lat, latitude, any case\); the columns "
                            r"found are \['x', 'y'\]"),
    ("lat,y\n1,2\n3,4\n", {}, r"no longitude column .* columns found are \['lat', 'y'\]"),
    ("lat,latitude,lon\n1,1,2\n", {}, r"2 columns could be the latitude: \['lat', 'latitude'\]"),
    ("a,b\n1,2\n", {"lat": "phi", "lon": "b"}, r"no column lat='phi'; the columns found are \['a', 'b'\]"),
    ("lat,lon\n31.1,120.9\n31.2,abc\n", {}, r"line 3: column 'lon' is 'abc', not a number"),
    ("lat,lon\n31.1,120.9\n\n31.2\n", {}, r"line 4: 1 fields; the header has 2"),
    ("lat,lon\n31.1,120.9\nnan,120.9\n", {}, r"line 3: position latitude nan is not finite"),
    ("lat,lon\n31.1,120.9\n-90.5,120.9\n", {}, r"line 3: position latitude -90\.5 is outside"),
    ("lat,lon\n31.1,120.9\n", {}, r"line 2: only one point"),
    ("lat,lon\n", {}, r"lines 1-1: no points"),
    ("lat,lon\n31.1,120.9\n31.1,120.9\n", {}, r"lines 2-3: all 2 points are at the same position"),
])
def test_csv_errors(tmp_path, text, kw, match):
    with pytest.raises(ValueError, match=match):
        load(write(tmp_path, "t.csv", text), **kw)


# ----------------------------------------------------------------------------
# .gpx files
# ----------------------------------------------------------------------------
def gpx(tmp_path, body, ns="http://www.topografix.com/GPX/1/1", version="1.1"):
    text = (f'<?xml version="1.0" encoding="UTF-8"?>\n<gpx version="{version}" creator="t" xmlns="{ns}">\n'
            f"{body}\n</gpx>\n")
    return write(tmp_path, "t.gpx", text)


WPTS = '<wpt lat="31.118" lon="120.968"><name>A</name></wpt>\n<wpt lat="31.119" lon="120.968"/>'
RTE = '<rte><name>r</name>\n<rtept lat="31.118" lon="120.969"/>\n<rtept lat="31.119" lon="120.969"/>\n</rte>'
TRK = ('<trk><trkseg>\n<trkpt lat="31.1180" lon="120.9700"><ele>3</ele></trkpt>\n</trkseg>\n<trkseg>\n'
       '<trkpt lat="31.1185" lon="120.9700"/>\n<trkpt lat="31.1190" lon="120.9700"/>\n</trkseg></trk>')


def test_gpx_kinds(tmp_path):
    m = load(gpx(tmp_path, TRK))
    assert m.lines.tolist() == [4, 7, 8] and m.points.shape == (3, 2)   # segments joined in file order
    r = load(gpx(tmp_path, RTE, ns="http://www.topografix.com/GPX/1/0", version="1.0"))
    assert r.lines.tolist() == [4, 5]
    f = gpx(tmp_path, WPTS + "\n" + RTE + "\n" + TRK)
    with pytest.raises(ValueError, match=r"the file holds 3 trkpt \(first at line 10\), 2 rtept \(first at "
                                         r"line 6\), 2 wpt \(first at line 3\); choose one with gpx='trkpt'"):
        load(f)
    assert load(f, gpx="wpt").lines.tolist() == [3, 4]
    assert load(f, gpx="rtept").lines.tolist() == [6, 7]
    plain = write(tmp_path, "p.gpx", '<gpx>\n<wpt lat="1" lon="2"/>\n<wpt lat="1.001" lon="2"/>\n</gpx>')
    assert load(plain).lines.tolist() == [2, 3]                          # no namespace


def test_gpx_errors(tmp_path):
    with pytest.raises(ValueError, match=r"t\.gpx' line 1: the file is empty"):
        load(write(tmp_path, "t.gpx", ""))
    with pytest.raises(ValueError, match=r"line 5: not well-formed XML: mismatched tag"):
        load(gpx(tmp_path, '<trk><trkseg>\n<trkpt lat="1" lon="2">\n</trk>'))
    with pytest.raises(ValueError, match=r"line 2: the root element is <kml>, not <gpx>"):
        load(write(tmp_path, "t.gpx", '<?xml version="1.0"?>\n<kml><Placemark/></kml>'))
    with pytest.raises(ValueError, match=r"line 4: <wpt> has no 'lon' attribute"):
        load(gpx(tmp_path, '<wpt lat="31.1" lon="121"/>\n<wpt lat="31.2"/>'))
    with pytest.raises(ValueError, match=r"line 5: <wpt> lat='north' is not a number"):
        load(gpx(tmp_path, '<wpt lat="31.1" lon="121"/>\n\n<wpt lat="north" lon="121"/>'))
    with pytest.raises(ValueError, match=r"line 4: position longitude 200\.0 is outside"):
        load(gpx(tmp_path, '<wpt lat="31.1" lon="121"/>\n<wpt lat="31.2" lon="200"/>'))
    with pytest.raises(ValueError, match=r"lines 1-5: no trkpt, rtept or wpt elements"):
        load(gpx(tmp_path, "<metadata>\n</metadata>"))
    with pytest.raises(ValueError, match=r"no rtept elements \(found: 2 wpt\)"):
        load(gpx(tmp_path, WPTS), gpx="rtept")


# ----------------------------------------------------------------------------
# load() options
# ----------------------------------------------------------------------------
def test_load_options(tmp_path):
    with pytest.raises(ValueError, match=r"m\.kml': unknown extension '\.kml'; known are \.waypoints, \.plan, "
                                         r"\.csv, \.gpx"):
        load(tmp_path / "m.kml")
    with pytest.raises(ValueError, match="format='kml' is not one of"):
        load(WPL, format="kml")
    with pytest.raises(ValueError, match=r"lat='x' applies to csv files only; .* is read as waypoints"):
        load(WPL, lat="x")
    with pytest.raises(ValueError, match="include_home=True applies to waypoints and plan files only"):
        load(GPX, include_home=True)
    with pytest.raises(ValueError, match="survey='transects' applies to plan files only"):
        load(WPL, survey="transects")
    with pytest.raises(ValueError, match="gpx='trk' is not one of"):
        load(GPX, gpx="trk")
    with pytest.raises(ValueError, match="commands=.* MAV_CMD ids"):
        load(WPL, commands=("16",))
    with pytest.raises(ValueError, match="origin='first' must be None, 'home' or"):
        load(WPL, origin="first")
    with pytest.raises(ValueError, match=r"origin=\(91, 0\): latitude 91\.0 is outside"):
        load(WPL, origin=(91, 0))
    with pytest.raises(ValueError, match="must be a file name"):
        load(123)
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "missing.waypoints")
    (tmp_path / "b.csv").write_bytes(b"lat,lon\n\xff\xfe,1\n")
    with pytest.raises(ValueError, match=r"b\.csv' line 2: not UTF-8 text"):
        load(tmp_path / "b.csv")


def test_skipped_record():
    s = Skipped(3, 2, 178, "DO_CHANGE_SPEED", "x")
    assert s.line == 3 and s._fields == ("line", "index", "command", "name", "reason")
    assert set(M.__all__) >= {"load", "Mission", "Skipped", "to_ned", "to_geodetic"}


# ----------------------------------------------------------------------------
# real-world layouts (fixtures modelled on PX4 / ArduPilot / QGroundControl files)
# ----------------------------------------------------------------------------
FIX = Path(__file__).parent / "fixtures" / "missions"


def test_repeated_points_are_merged_and_listed():
    # a waypoint saved twice with a DO_CHANGE_SPEED between, then one saved twice in a row
    m = load(FIX / "repeats.waypoints")
    assert m.lines.tolist() == [3, 4, 7, 9]              # the takeoff position is a point
    rep = [s for s in m.skipped if s.name == "REPEAT"]
    assert [(s.line, s.index, s.command) for s in rep] == [(6, 4, 16), (8, 6, 16)]
    assert "repeats the point of line 4 (0 cm away" in rep[0].reason
    assert "repeats the point of line 7" in rep[1].reason
    names = [s.name for s in m.skipped]
    assert names == ["HOME", "DO_CHANGE_SPEED", "REPEAT", "REPEAT", "NAV_RETURN_TO_LAUNCH"]
    # the legs: 89 m north from the takeoff point, 82 m east, 89 m south (about)
    legs = np.hypot(*np.diff(m.points, axis=0).T)
    np.testing.assert_allclose(legs, [88.7, 81.8, 88.7], rtol=0.01)


def test_nearly_repeated_point_is_merged_beyond_the_tolerance_it_is_kept(tmp_path):
    d = missions.MERGE_DISTANCE
    lat2 = 31.119 + 0.6 * d / 111_000                    # 0.6 d north of point 2
    m = load(wpl(tmp_path, ROWS[0], ROWS[1], wp_row(3, lat2, 120.968), ROWS[2].replace("3\t", "4\t", 1)))
    assert m.lines.tolist() == [3, 4, 6] and m.skipped[-1].name == "REPEAT"
    lat2 = 31.119 + 2.0 * d / 111_000                    # 2 d: a real (short) leg
    m = load(wpl(tmp_path, ROWS[0], ROWS[1], wp_row(3, lat2, 120.968), ROWS[2].replace("3\t", "4\t", 1)))
    assert m.lines.tolist() == [3, 4, 5, 6]


def test_takeoff_in_slot_0_is_home():
    m = load(FIX / "takeoff_first.waypoints")
    assert m.home == (47.3977419, 8.5455938)
    assert m.skipped[0].command == 22 and m.skipped[0].name == "HOME"
    assert m.points.shape == (3, 2) and m.lines.tolist() == [3, 4, 5]


def test_comments_and_command_0_home():
    m = load(FIX / "comments_cmd0.waypoints")
    assert m.home == (52.17, 4.42) and m.skipped[0].command == 0
    assert m.lines.tolist() == [5, 7, 8]                  # comment lines counted, not read
    np.testing.assert_allclose(m.points[1], [0.0, 68.4], atol=0.2)   # 0.001 deg lon at 52.17 N


@pytest.mark.parametrize("name", ["old_v1.plan", "old_v2.plan"])
def test_older_plan_layouts(name):
    m = load(FIX / name)
    assert m.home == (47.3977, 8.5456)
    assert m.points.shape == ((2, 2) if name == "old_v1.plan" else (3, 2))
    np.testing.assert_allclose(m.points[1], [55.6, 0.0], atol=0.2)   # 0.0005 deg of latitude
    if name == "old_v1.plan":
        assert [s.name for s in m.skipped] == ["HOME", "DO_CHANGE_SPEED"]


def test_unknown_plan_version_warns(tmp_path):
    doc = json.loads((FIX / "old_v2.plan").read_text())
    doc["version"] = 7
    f = write(tmp_path, "v7.plan", json.dumps(doc, indent=4))
    with pytest.warns(UserWarning, match=r"v7\.plan' line 1: the plan has version 7; usvlos reads versions \[1\]"):
        load(f)
    doc["version"] = 1
    doc["mission"]["version"] = 3
    f = write(tmp_path, "m3.plan", json.dumps(doc, indent=4))
    with pytest.warns(UserWarning, match=r"its mission has version 3"):
        load(f)


def test_large_mission_warns_with_the_flat_frame_error(tmp_path):
    # 0 -> 1.8 deg north (200 km): the tangent plane is off by R asin(r/R) - r there
    f = wpl(tmp_path, wp_row(1, 30.0, 120.0), wp_row(2, 30.9, 120.0), wp_row(3, 31.8, 120.0))
    with pytest.warns(UserWarning, match=r"line 5: this mission reaches 19\d\.\d km from the origin .* "
                                         r"by up to 3\d\.\d+ m"):
        m = load(f)
    r = float(np.hypot(*m.points[-1]))
    err, k = missions.flat_frame_error(m.points[:, 0], m.points[:, 1])
    assert k == 2 and err == pytest.approx(r ** 3 / (6 * missions.WGS84_A ** 2), rel=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")                    # a lake-sized mission: no warning
        load(missions.EXAMPLE_DIR / "lake.waypoints")


def test_mission_follow_gives_one_radius_per_point_of_the_path(tmp_path):
    from usvlos.waypoints import WaypointRadii

    f = wpl(tmp_path,
            wp_row(1, 31.118, 120.968, p=(0, 3.5, 0, 0)),
            wp_row(2, 0, 0, cmd=178, frame=2, p=(1, 2.5, -1, 0)),
            wp_row(3, 31.119, 120.968),
            wp_row(4, 31.119, 120.969, p=(0, 1.2, 0, 0)),
            wp_row(5, 31.118, 120.969))
    m = load(f)
    rule = m.follow(2.0)
    assert isinstance(rule, WaypointRadii) and rule.finish_line
    assert rule.radii == (3.5, 2.0, 1.2, 2.0)                  # items 1, 3, 4, 5; 0 -> default
    assert len(rule.radii) == m.path().points.shape[0] == m.points.shape[0]
    rule.check_path(m.path())
    # each radius is the one of the item on the point's line of the file
    by_line = {int(ln): r for ln, r in zip(m.lines, rule.radii)}
    assert by_line == {3: 3.5, 5: 2.0, 6: 1.2, 7: 2.0}
    assert not m.follow(5.0, finish_line=False).finish_line
    assert m.follow(5.0).radii == (3.5, 5.0, 1.2, 5.0)
    with pytest.raises(ValueError, match=r"default=0.0 must be a finite number > 0"):
        m.follow(0.0)


def test_mission_follow_refuses_fillets_and_holds(tmp_path):
    f = wpl(tmp_path, *ROWS)
    with pytest.raises(ValueError, match=r"fillets \(turn_radius=5.0\).*turn_radius=None"):
        load(f, turn_radius=5.0).follow(2.0)
    held = wpl(tmp_path, ROWS[0], wp_row(2, 31.119, 120.968, p=(4, 0, 0, 0)), ROWS[2])
    with pytest.raises(ValueError, match=r"line 4: the mission holds 4 s at waypoint 1; the "
                                         r"waypoint mode does not stop"):
        load(held).follow(2.0)


def test_mission_follow_switches_at_each_items_radius(tmp_path):
    import usvlos as ul

    def run(radius):
        m = load(wpl(tmp_path, wp_row(1, 31.118, 120.968),
                     wp_row(2, 31.119, 120.968, p=(0, radius, 0, 0)), wp_row(3, 31.119, 120.969)))
        res = ul.simulate(ul.vessels.Otter(), m.path(), ul.guidance.VFALOS(), duration=80.0,
                          speed=1.5, initial=dict(u=1.5), follow=m.follow(2.0))
        d = res.run(0)
        t = res.leg_switches.t.iloc[0]
        row = d[d.t == t].iloc[0]
        return float(np.hypot(row.x - m.points[1, 0], row.y - m.points[1, 1]))

    # the switch happens when the vessel comes within the item's radius of waypoint 1
    # (within the distance of one 0.1 s guidance period at 1.5 m/s, 0.15 m, and the logged
    # position's offset from the measured one); 0 in the file: the 2 m default
    for radius, expect in ((12.0, 12.0), (0.0, 2.0)):
        dist = run(radius)
        assert expect - 0.2 < dist <= expect + 1e-9, (radius, dist)
