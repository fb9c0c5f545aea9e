"""Property tests of path building and projection (hypothesis): random waypoints, turn radii
and starts. A track that follows the path is projected onto it monotonically at its own arc
length, and a vessel (the fast kinematic model) that starts near the path sails it to the end,
its projection never going back, whatever the corner angles (sharp corners up to 180 deg)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

import usvlos as ul
from usvlos.paths import Waypoints, ssa

FAST = settings(max_examples=100, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@st.composite
def polylines(draw, max_turn=170.0):
    """2 to 4 legs of 20 to 60 m, turning by up to ``max_turn`` deg at each corner."""
    nlegs = draw(st.integers(2, 4))
    h = draw(st.floats(-math.pi, math.pi))
    p = np.array([draw(st.floats(-50, 50)), draw(st.floats(-50, 50))])
    pts = [p.copy()]
    for k in range(nlegs):
        if k:
            h += math.radians(draw(st.floats(-max_turn, max_turn)))
        p = p + draw(st.floats(20.0, 60.0)) * np.array([math.cos(h), math.sin(h)])
        pts.append(p.copy())
    return np.array(pts)


def max_fit_radius(pts):
    d = np.diff(pts, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    th = np.abs(np.concatenate([[0.0], ssa(np.diff(h)), [0.0]]))
    t = np.tan(th / 2)
    den = t[:-1] + t[1:]
    L = np.hypot(d[:, 0], d[:, 1])
    return float(np.min(np.where(den > 1e-9, L / np.where(den > 1e-9, den, 1.0), np.inf)))


@st.composite
def filleted_paths(draw):
    pts = draw(polylines(max_turn=150.0))
    rmax = min(max_fit_radius(pts), 30.0)
    assume(rmax >= 4.0)
    return Waypoints(pts, turn_radius=draw(st.floats(4.0, rmax)))


@st.composite
def any_paths(draw):
    """Filleted paths, or sharp corners of any angle (a reversal included)."""
    if draw(st.booleans()):
        return draw(filleted_paths())
    pts = draw(polylines(max_turn=180.0))
    return Waypoints(pts)


@FAST
@given(filleted_paths(), st.floats(-1.5, 1.5))
def test_offset_track_projects_to_its_own_arc_length(path, offset):
    # a track at a fixed offset (less than half the fillet radius) from a smooth path
    assume(abs(offset) < 0.5 * path.turn_radius)
    s_true = np.linspace(0.0, path.length, int(path.length / 0.25) + 1)
    x, y, g, _, _ = path.point_at(s_true)
    qx, qy = x - offset * np.sin(g), y + offset * np.cos(g)      # starboard normal
    p = path.project(qx, qy, s_prev=0.0)
    assert np.all(np.diff(p.s) >= -1e-9)
    np.testing.assert_allclose(p.s, s_true, atol=1e-6 * path.length)
    np.testing.assert_allclose(p.y_e, offset, atol=1e-6)


@FAST
@given(any_paths(), st.floats(-3.0, 3.0), st.floats(-0.5, 0.5), st.floats(0.0, 0.3))
@example(Waypoints([(0, 0), (40, 0), (0, 0.001)]), 2.0, 0.3, 0.0)         # a full reversal
@example(Waypoints([(0, 0), (40, 0), (40 - 30 * math.cos(0.2), 30 * math.sin(0.2))]), -1.0, 0.0, 0.1)
def test_kinematic_vessel_sails_every_path_to_its_end(path, lateral, heading_error, along):
    # start near the start of the path: along the first leg, off to one side, a heading error
    leg = path.segments[0]
    s0 = along * min(leg[2], 10.0)
    x0, y0, g0, _, _ = path.point_at(s0)
    x0, y0 = x0 - lateral * math.sin(g0), y0 + lateral * math.cos(g0)
    U = 1.5
    turns = np.sum(np.abs(ssa(np.diff(np.arctan2(*np.diff(path.points, axis=0).T[::-1])))))
    duration = math.ceil((path.length + 40.0 + 5.0 * turns) / U)
    res = ul.simulate(ul.vessels.Kinematic(), path, ul.guidance.LOS(delta=4.0),
                      duration=float(duration), dt=0.1, speed=U,
                      initial=dict(x=x0, y=y0, psi=g0 + heading_error, s=s0))
    s = res["s"][0]
    s = s[np.isfinite(s)]
    assert np.all(np.diff(s) >= -1e-9), np.min(np.diff(s))    # the projection never goes back
    assert np.isfinite(res.end_time[0])                       # and the path is completed
    assert s[-1] == pytest.approx(path.length)
    # it does not wander off: within the start offset plus a turn's overshoot of the path
    overshoot = 0.0 if path.turn_radius else 2.0 * U / 1.0 + 4.0
    ye = res["y_e"][0]
    assert np.nanmax(np.abs(ye)) <= abs(lateral) + overshoot + 1.0
