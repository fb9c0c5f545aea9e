"""The plain-Python waypoint references (``tests/naive_waypoints.py``) against MSS itself.

Fixture ``fixtures/mss_alos_ilos_observer.csv.gz``: made on 2026-12-18 with GNU Octave 7.3.0
running Fossen's MSS (github.com/cybergalactic/MSS at commit 736a3d1) ``GNC/ALOSpsi.m``,
``GNC/ILOSpsi.m``, ``GNC/LOSobserver.m`` and ``LIBRARY/kinematics/ssa.m``, unmodified,
driven at h = 0.2 s for 5,500 samples on SIMotter.m's waypoints (0,0), (0,200), (150,200),
(150,-50), (-100,-50), (-100,250), (200,250) with SIMotter's Delta_h = 10 m,
gamma_h = 0.001, kappa = 0.001, R_switch = 5 m, K_f = 0.3. The positions come from a
kinematic boat closed around ALOSpsi + LOSobserver (1.5 m/s through the water, a 0.3 m/s
current towards 30 deg, yaw rate r_d + 0.5 ssa(psi_d - psi) limited to 0.3 rad/s, start
(0, 5) heading north); ILOSpsi is replayed on the same positions. Columns: t, x, y, psi,
k_active (MSS's 1-based index after the sample), psi_ref, y_e, beta_hat (before its
update), psi_d, r_d (observer output), ilos_psi_ref, ilos_y_e.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from naive_waypoints import MSSWaypointLOS, los_observer

FIXTURE = Path(__file__).parent / "fixtures" / "mss_alos_ilos_observer.csv.gz"
WAYPOINTS = [(0, 0), (0, 200), (150, 200), (150, -50), (-100, -50), (-100, 250), (200, 250)]


@pytest.fixture(scope="module")
def mss():
    return pd.read_csv(FIXTURE)


def test_fixture_covers_every_switch(mss):
    k = mss["k_active"].to_numpy()
    assert k[0] == 1 and k[-1] == 7
    assert np.all(np.diff(k) >= 0) and np.count_nonzero(np.diff(k)) == 6
    switch_t = mss["t"].to_numpy()[np.flatnonzero(np.diff(k)) + 1]
    assert np.all(np.diff(switch_t) > 60.0)      # one switch per leg, no chatter


def test_alos_switching_and_observer_equal_mss(mss):
    alos = MSSWaypointLOS(WAYPOINTS, delta=10.0, r_switch=5.0, h=0.2, gamma=0.001)
    angle = rate = 0.0
    out = []
    for x, y in zip(mss["x"], mss["y"], strict=True):
        psi_ref, y_e, beta_hat, k = alos.step(x, y)
        angle, rate = los_observer(angle, rate, psi_ref, 0.2, 0.3)
        out.append((k + 1, psi_ref, y_e, beta_hat, angle, rate))
    out = np.array(out)
    np.testing.assert_array_equal(out[:, 0], mss["k_active"])           # leg indices exactly
    for j, col in enumerate(("psi_ref", "y_e", "beta_hat", "psi_d", "r_d"), start=1):
        np.testing.assert_allclose(out[:, j], mss[col], rtol=0, atol=1e-12, err_msg=col)


def test_ilos_equals_mss(mss):
    ilos = MSSWaypointLOS(WAYPOINTS, delta=10.0, r_switch=5.0, h=0.2, kappa=0.001)
    got = np.array([ilos.step(x, y)[:2] for x, y in zip(mss["x"], mss["y"], strict=True)])
    np.testing.assert_allclose(got[:, 0], mss["ilos_psi_ref"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], mss["ilos_y_e"], rtol=0, atol=1e-12)


def test_r_switch_feasibility_is_refused():
    with pytest.raises(ValueError, match="r_switch=250.0 exceeds the shortest leg"):
        MSSWaypointLOS(WAYPOINTS, delta=10.0, r_switch=250.0, h=0.2, gamma=0.001)
