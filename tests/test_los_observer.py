"""The LOS observer and the leg-switching kernels (usvlos.waypoints) against MSS.

``usvlos.waypoints.replay`` runs the compiled kernels that the simulation loop calls (leg
geometry, the switching rule, the observer) with ALOS' update on given positions. Fed the
positions of MSS's own closed-loop run (the Octave fixture of
``tests/test_mss_waypoint_reference.py``), it must give MSS's leg indices exactly and its
angles to 1e-12; fed a logged usvlos trajectory, the same as the plain-Python transcription.
"""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from naive_waypoints import los_observer

import usvlos as ul
from usvlos.waypoints import AcceptanceRadius, AlongTrackSwitch, LOSObserver, replay

FIXTURE = Path(__file__).parent / "fixtures" / "mss_alos_ilos_observer.csv.gz"
WAYPOINTS = [(0, 0), (0, 200), (150, 200), (150, -50), (-100, -50), (-100, 250), (200, 250)]


@pytest.fixture(scope="module")
def mss():
    return pd.read_csv(FIXTURE)


def test_compiled_kernels_replay_mss_exactly(mss):
    path = ul.paths.Waypoints(WAYPOINTS)
    out = replay(path, AlongTrackSwitch(5.0), mss["x"], mss["y"], delta=10.0, gamma=0.001,
                 h=0.2, observer=LOSObserver(k_f=0.3), psi0=0.0)
    np.testing.assert_array_equal(out["leg_after"] + 1, mss["k_active"])    # MSS: 1-based
    assert out["leg_after"][-1] == 6                 # past the last waypoint
    for col, ref in (("psi_ref", "psi_ref"), ("y_e", "y_e"), ("beta_hat", "beta_hat"),
                     ("psi_d", "psi_d"), ("r_ff", "r_d")):
        np.testing.assert_allclose(out[col], mss[ref], rtol=0, atol=1e-12, err_msg=col)


def test_the_observer_kernel_equals_the_transcription():
    rng = np.random.default_rng(3)
    cmd = np.cumsum(rng.normal(0.0, 0.5, 400))       # steps of the command, unwrapped
    a = r = 0.0
    ref = []
    for c in cmd:
        a, r = los_observer(a, r, c, 0.1, 0.25)
        ref.append((a, r))
    from usvlos.waypoints import observer_step
    got = []
    a = r = 0.0
    for c in cmd:
        a, r = observer_step(a, r, c, 0.1, 0.25)
        got.append((a, r))
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def test_replay_refuses_what_it_cannot_replay():
    path = ul.paths.Waypoints(WAYPOINTS)
    with pytest.raises(ValueError, match="must be a leg-switching rule"):
        replay(path, None, [0.0], [0.0], delta=10.0, gamma=0.001, h=0.2)
    with pytest.raises(ValueError, match="replay takes one rule"):
        replay(path, AcceptanceRadius(np.array([1.0, 2.0])), [0.0], [0.0], delta=10.0,
               gamma=0.001, h=0.2)
    with pytest.raises(ValueError, match="x and y must be 1-D arrays of one length"):
        replay(path, AlongTrackSwitch(5.0), [0.0, 1.0], [0.0], delta=10.0, gamma=0.001, h=0.2)


@pytest.fixture(scope="module")
def otter_case():
    from usvlos.paper.waypoint_nav import mss_otter_case
    scenario, law = mss_otter_case()
    return {"observer": ul.simulate(scenario, law),
            "none": ul.simulate(scenario.replace(observer=None), law)}


def test_the_mss_otter_case(otter_case):
    """SIMotter's waypoints (with the intermediate ones), ALOS, R_switch = 5 m, K_f = 0.3:
    the numbers the README gives."""
    res = otter_case["observer"]
    m = res.metrics()
    assert m["mean_abs_ye"][0] == pytest.approx(1.130, abs=0.005)
    assert m["max_abs_ye"][0] == pytest.approx(4.913, abs=0.01)
    sw = res.leg_switches
    assert sw["leg"].tolist() == list(range(1, 13))           # 12 legs, each once, in order
    np.testing.assert_allclose(sw["t"], [62.1, 127.6, 177.25, 226.9, 311.5, 393.85, 477.4,
                                         560.4, 657.85, 756.1, 855.65, 954.95], atol=0.1)
    assert res.end_time[0] == pytest.approx(954.95, abs=0.1)  # the last waypoint ends it
    # the large errors are on the legs that leave the corners (the even legs; the odd ones
    # leave the intermediate waypoints), just after the switch 5 m before the corner
    df = res.run(0)
    assert sorted(set(df.loc[df["y_e"].abs() > 3.0, "leg"].astype(int))) == [2, 4, 6, 8, 10]


def test_the_observer_smooths_the_heading_command_at_the_switches(otter_case):
    with_obs, without = otter_case["observer"], otter_case["none"]
    steps = {k: np.abs(np.diff(np.unwrap(r.run(0)["psi_d"]))).max()
             for k, r in otter_case.items()}
    # the stepped command jumps by up to 67 deg in one update at a corner; the observer's
    # heading moves at most 1.3 deg per update (0.05 s)
    assert steps["none"] > math.radians(60.0)
    assert steps["observer"] < math.radians(1.3)
    # and the yaw moment's peak falls from 73.6 to 45.6 N m
    peak = {k: np.nanmax(np.abs(r["tau_r"])) for k, r in otter_case.items()}
    assert peak["none"] == pytest.approx(73.6, abs=0.5)
    assert peak["observer"] == pytest.approx(45.6, abs=0.5)
    # the observer's command is the smoothed law command, its rate the turn feed-forward
    df = with_obs.run(0)
    assert df["r_ff"].iloc[0] == 0.0 and (df["r_ff"].iloc[1:] != 0.0).all()
    assert not np.allclose(df["psi_ref"], df["psi_d"])
    np.testing.assert_array_equal(without.run(0)["psi_ref"], without.run(0)["psi_d"])
