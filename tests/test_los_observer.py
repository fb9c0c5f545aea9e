"""The LOS observer and the leg-switching kernels (usvlos.waypoints) against MSS.

``usvlos.waypoints.replay`` runs the compiled kernels that the simulation loop calls (leg
geometry, the switching rule, the observer) with ALOS' update on given positions. Fed the
positions of MSS's own closed-loop run (the Octave fixture of
``tests/test_mss_waypoint_reference.py``), it must give MSS's leg indices exactly and its
angles to 1e-12; fed a logged usvlos trajectory, the same as the plain-Python transcription.
"""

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
