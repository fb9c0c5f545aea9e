"""Waypoint-following mode: leg switching in the compiled loop (usvlos.waypoints).

The loop's leg switching, ALOS update and LOS observer are checked against the plain-Python
transcription of MSS (``tests/naive_waypoints.py``) on the loop's own logged trajectory:
the positions logged at the guidance updates are fed to the transcription, which must give
the logged leg indices exactly and the logged angles to 1e-12.
"""

import math

import numpy as np
import pytest
from naive_waypoints import MSSWaypointLOS, los_observer

import usvlos as ul
from usvlos.waypoints import (
    AcceptanceRadius,
    AlongTrackSwitch,
    ClosestPoint,
    LOSObserver,
    WaypointRadii,
)

POINTS = [(0.0, 0.0), (80.0, 0.0), (80.0, 80.0), (0.0, 80.0)]
PATH = ul.paths.Waypoints(POINTS)
OTTER = ul.vessels.Otter()
KW = dict(duration=250.0, dt=0.05, speed=1.5, initial=dict(x=0.0, y=-8.0, psi=0.3),
          current=ul.Current(speed=0.3, direction=math.radians(60.0)))
ALOS = ul.guidance.ALOS(delta=10.0, gamma=0.001)


def _leg_errors(x, y, leg):
    """Along-track distance left and distance to the end waypoint of each sample's leg."""
    P = np.array(POINTS)
    a, b = P[leg], P[leg + 1]
    d = np.hypot(*(b - a).T)
    u = (b - a) / d[:, None]
    xe = (x - a[:, 0]) * u[:, 0] + (y - a[:, 1]) * u[:, 1]
    return d - xe, np.hypot(x - b[:, 0], y - b[:, 1])


@pytest.fixture(scope="module")
def alos_switch():
    return ul.simulate(OTTER, PATH, ALOS, follow=AlongTrackSwitch(r_switch=5.0), **KW)


@pytest.fixture(scope="module")
def alos_switch_observer():
    return ul.simulate(OTTER, PATH, ALOS, follow=AlongTrackSwitch(r_switch=5.0),
                       observer=LOSObserver(k_f=0.3), **KW)


def _replay_naive(res, observer_kf=None):
    df = res.run(0)
    h = res.scenario.steps_per_update * res.scenario.dt
    alos = MSSWaypointLOS(POINTS, delta=10.0, r_switch=5.0, h=h, gamma=0.001)
    angle, rate = float(df["psi"].iloc[0]), 0.0
    out = []
    for x, y in zip(df["x"], df["y"], strict=True):
        k_before = alos.k
        psi_ref, y_e, beta_hat, k_after = alos.step(x, y)
        if observer_kf is None:
            angle, rate = psi_ref, 0.0
        else:
            angle, rate = los_observer(angle, rate, psi_ref, h, observer_kf)
        out.append((k_before, k_after, psi_ref, y_e, beta_hat, angle, rate))
    return df, np.array(out)


def test_leg_switching_and_alos_in_the_loop_equal_mss(alos_switch):
    df, ref = _replay_naive(alos_switch)
    np.testing.assert_array_equal(df["leg"].to_numpy(), ref[:, 0])       # exactly
    for col, j in (("psi_ref", 2), ("y_e", 3), ("beta_hat", 4), ("psi_d", 5)):
        np.testing.assert_allclose(df[col], ref[:, j], rtol=0, atol=1e-12, err_msg=col)
    np.testing.assert_array_equal(df["kappa"], 0.0)
    np.testing.assert_array_equal(df["r_ff"], 0.0)        # kappa = 0: no turn feed-forward
    # every leg switched once, in order, and the last waypoint ended the run
    sw = alos_switch.leg_switches
    assert sw["leg"].tolist() == [1, 2, 3]
    t_naive = df["t"].to_numpy()[np.flatnonzero(np.diff(ref[:, 1])) + 1]
    np.testing.assert_allclose(sw["t"], t_naive, rtol=0, atol=1e-9)
    assert alos_switch.end_time[0] == pytest.approx(sw["t"].iloc[-1], abs=1e-9)


def test_the_observer_in_the_loop_equals_mss(alos_switch_observer):
    df, ref = _replay_naive(alos_switch_observer, observer_kf=0.3)
    np.testing.assert_array_equal(df["leg"].to_numpy(), ref[:, 0])
    for col, j in (("psi_ref", 2), ("y_e", 3), ("beta_hat", 4), ("psi_d", 5), ("r_ff", 6)):
        np.testing.assert_allclose(df[col], ref[:, j], rtol=0, atol=1e-12, err_msg=col)


def test_the_switch_is_decided_by_the_along_track_distance(alos_switch):
    df = alos_switch.run(0)
    leg = df["leg"].to_numpy().astype(int)
    left, _ = _leg_errors(df["x"].to_numpy(), df["y"].to_numpy(), np.minimum(leg, 2))
    rows = np.flatnonzero(np.diff(leg)) + 1          # the first row of each new leg
    # the update before each new leg saw less than r_switch to go; none before it did
    assert np.all(left[rows - 1] < 5.0)
    for r0, r1 in zip(np.r_[0, rows[:-1]], rows - 1, strict=True):
        assert np.all(left[r0:r1] >= 5.0)
    # the inputs come from the active leg: s is its start's arc length plus x_e
    on1 = slice(rows[0], rows[1])                    # leg 1 runs east from (80, 0)
    np.testing.assert_allclose(df["s"].iloc[on1], 80.0 + df["y"].iloc[on1], atol=1e-12)
    np.testing.assert_allclose(df["y_e"].iloc[on1], 80.0 - df["x"].iloc[on1], atol=1e-12)
    np.testing.assert_allclose(df["gamma_p"].iloc[rows[0]], math.pi / 2, atol=1e-15)


def test_projection_mode_logs_the_segment_and_has_no_switch_events():
    res = ul.simulate(OTTER, PATH, ALOS, follow=ClosestPoint(), **KW)
    assert set(np.unique(res["leg"][0][np.isfinite(res["leg"][0])])) == {0.0, 1.0, 2.0}
    assert res.leg_switches.empty and res.switch_steps is None
    same = ul.simulate(OTTER, PATH, ALOS, **KW)
    np.testing.assert_array_equal(res.log, same.log)
    np.testing.assert_array_equal(res["psi_ref"], res["psi_d"])


def test_acceptance_radius_and_finish_line():
    # 25 m off a first leg of 15 m with a 2 m circle: the vessel cannot pass within it
    kw = dict(KW, initial=dict(x=0.0, y=-25.0, psi=0.0), current=None, duration=120.0)
    short = ul.paths.Waypoints([(0.0, 0.0), (15.0, 0.0), (15.0, 150.0)])
    line = ul.simulate(OTTER, short, ALOS, follow=AcceptanceRadius(2.0), **kw)
    no_line = ul.simulate(OTTER, short, ALOS, follow=AcceptanceRadius(2.0, finish_line=False),
                          **kw)
    df = line.run(0)
    t_sw = line.leg_switches["t"].iloc[0]
    row = int(np.flatnonzero(df["t"].to_numpy() >= t_sw - 1e-9)[0])
    x, y = df["x"].to_numpy(), df["y"].to_numpy()
    dist = np.hypot(x - 15.0, y)
    assert dist[row] > 2.0 and x[row] >= 15.0 and x[row - 1] < 15.0   # crossed the line
    assert np.all(dist[:row + 1] > 2.0)
    assert no_line.leg_switches.empty                 # no circle reached, no line: leg 0
    assert np.all(no_line["leg"][0][np.isfinite(no_line["leg"][0])] == 0.0)


def test_per_waypoint_radii_switch_at_their_own_distance():
    kw = dict(KW, current=None, initial=dict(x=0.0, y=0.0, psi=0.0))
    res = ul.simulate(OTTER, PATH, ALOS, follow=WaypointRadii((1.0, 12.0, 3.0, 2.0)), **kw)
    df = res.run(0)
    x, y = df["x"].to_numpy(), df["y"].to_numpy()
    t = df["t"].to_numpy()
    got = []
    for leg, t_sw in zip(res.leg_switches["leg"], res.leg_switches["t"], strict=True):
        i = int(np.flatnonzero(t >= t_sw - 1e-9)[0])
        got.append(math.hypot(x[i] - POINTS[leg][0], y[i] - POINTS[leg][1]))
    # each waypoint accepted within its own radius, within one update (0.15 m) of it
    assert res.leg_switches["leg"].tolist() == [1, 2, 3]
    np.testing.assert_array_less(got, [12.0, 3.0, 2.0])
    np.testing.assert_array_less([12.0 - 0.2, 3.0 - 0.2, 2.0 - 0.2], got)


def test_a_batch_varies_r_switch_like_a_parameter():
    batch = ul.simulate(OTTER, PATH, ALOS, follow=AlongTrackSwitch(np.array([3.0, 15.0])),
                        log=False, **KW)
    one = ul.simulate(OTTER, PATH, ALOS, follow=AlongTrackSwitch(15.0), log=False, **KW)
    np.testing.assert_array_equal(batch.switch_steps[1], one.switch_steps[0])
    assert batch.parameters()["r_switch"].tolist() == [3.0, 15.0]
    early = batch.leg_switches.groupby("run")["t"].first()
    assert early[1] < early[0] - 5.0                  # 12 m earlier at 1.5 m/s: 8 s


@pytest.mark.parametrize("follow, path, match", [
    (AlongTrackSwitch(80.0), PATH, r"r_switch=80.0 m must be smaller than every leg of the "
                                   r"path; leg 0 \(waypoint 0 to 1\) is 80 m long"),
    (AlongTrackSwitch(5.0), ul.paths.Line((0, 0), (100, 0)), "follows a Waypoints path"),
    (AcceptanceRadius(2.0), ul.paths.Waypoints(POINTS, turn_radius=5.0), "has fillets"),
    (WaypointRadii((1.0, 2.0)), PATH, "2 radii given for a path of 4 waypoints"),
])
def test_a_rule_the_path_cannot_honour_is_refused(follow, path, match):
    with pytest.raises(ValueError, match=match):
        ul.Scenario(vessel=OTTER, path=path, follow=follow)


@pytest.mark.parametrize("make, match", [
    (lambda: AlongTrackSwitch(-1.0), r"r_switch=-1.0 must be > 0"),
    (lambda: AcceptanceRadius(0.0), r"radius=0.0 must be > 0"),
    (lambda: AcceptanceRadius(2.0, finish_line=1), "finish_line=1 must be True or False"),
    (lambda: WaypointRadii((1.0, -2.0)), r"radii\[1\]=-2.0 \(waypoint 1\) must be a finite "
                                         r"radius > 0 m"),
    (lambda: LOSObserver(k_f=0.0), r"k_f=0.0 must be > 0"),
    (lambda: ul.Scenario(vessel=OTTER, path=PATH, follow="mss"), "follow='mss' must be None"),
    (lambda: ul.Scenario(vessel=OTTER, path=PATH, observer=0.3), "observer=0.3 must be a "
                                                                 "LOSObserver"),
])
def test_bad_rules_are_refused_by_name(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_a_run_starts_on_the_leg_of_its_initial_s():
    kw = dict(KW, initial=dict(x=80.0, y=20.0, psi=1.5, s=100.0), duration=150.0)
    res = ul.simulate(OTTER, PATH, ALOS, follow=AlongTrackSwitch(5.0), **kw)
    assert res.run(0)["leg"].iloc[0] == 1.0
    assert res.leg_switches["leg"].tolist() == [2, 3]     # no event for the starting leg
