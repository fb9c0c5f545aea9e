"""ArduPilot issue 32917's trend on the Otter: corner overshoot against the turn-rate limit."""

import numpy as np
import pytest

from usvlos.paper import ardupilot as ap
from usvlos.paths import Waypoints


def test_corner_overshoot_by_hand():
    path = ap.square_mission(20.0)                 # corners at s = 20, 40, 60, legs of 20 m
    s = np.array([[5.0, 19.0, 20.0, 25.0, 29.0, 31.0, 41.0, 45.0, 61.0, 75.0]])
    y_e = np.array([[9.0, 2.0, -0.5, -1.5, -0.2, -7.0, 0.4, 0.3, -0.25, -5.0]])
    # corner 1: window [20, 30] -> outward (port) 1.5 m; the 9 m before it and the 7 m at
    # s = 31 (past the window) do not count; corner 2: the vessel stayed inside -> 0;
    # corner 3: window [60, 70] -> 0.25 m
    np.testing.assert_allclose(ap.corner_overshoot(path, s, y_e), [[1.5, 0.0, 0.25]], rtol=0, atol=0)
    with pytest.raises(ValueError, match="turn_radius=2.0; corner_overshoot measures sharp corners"):
        ap.corner_overshoot(Waypoints([(0, 0), (20, 0), (20, 20)], turn_radius=2.0), s, y_e)
    with pytest.raises(ValueError, match="side=0.0 must be a length > 0 m"):
        ap.square_mission(0.0)
    assert ap.ISSUE_32917 == {45.0: 1.8, 90.0: 0.52, 180.0: 0.42}


def test_overshoot_falls_as_the_rate_limit_rises():
    """The trend of ArduPilot issue 32917, where the limit binds on the Otter (below its own
    20.4 deg/s); above it the propellers, not the limit, set the turn: flat."""
    t = ap.overshoot_vs_rate_limit(rates_deg=(5.0, 10.0, 15.0, 45.0, 180.0), side=40.0)
    assert t.law.tolist() == ["l1"] * 6 + ["vfalos"] * 6
    for law, d in t.groupby("law", sort=False):
        d = d[~d.design]
        over = d.mean_overshoot.to_numpy()
        # monotone within 5 cm, and a large effect: 5 deg/s overshoots at least 3x as much
        assert np.all(np.diff(over) <= 0.05), (law, over)
        assert over[0] > 3.0 * over[-1]
        # the limit binds below the Otter's own rate (peak within 1.2 deg/s of it) ...
        np.testing.assert_allclose(d.r_peak_deg.to_numpy()[:3], [5.0, 10.0, 15.0], atol=1.2)
        # ... and not above: 45 and 180 deg/s give the same run, turning at about 21 deg/s
        assert over[3] == pytest.approx(over[4], abs=1e-9)
        assert d.r_peak_deg.to_numpy()[3] == pytest.approx(21.0, abs=1.0)
    # the numbers measured (m), L1 and VFALOS at 5, 10, 15 and 45 deg/s
    got = t[~t.design].pivot(index="r_max_deg", columns="law", values="mean_overshoot")
    np.testing.assert_allclose(got.l1.to_numpy()[:4], [14.84, 9.44, 6.60, 3.41], atol=0.15)
    np.testing.assert_allclose(got.vfalos.to_numpy()[:4], [12.72, 8.94, 6.30, 3.30], atol=0.15)
