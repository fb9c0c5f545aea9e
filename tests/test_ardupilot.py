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
    import math

    from usvlos.vessels import Otter

    # the numbers the module's docstring gives: the Otter's own limit and the designed r_max
    assert math.degrees(Otter().max_yaw_rate) == pytest.approx(20.43, abs=0.01)
    t = ap.overshoot_vs_rate_limit(rates_deg=(5.0, 10.0, 15.0, 45.0, 180.0), side=40.0)
    assert t.law.tolist() == ["l1"] * 6 + ["vfalos"] * 6
    assert t[t.design].r_max_deg.tolist() == pytest.approx([22.918312] * 2, abs=1e-6)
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


def test_turn_rate_limits_by_hand():
    import math

    from usvlos.control import default_controller
    from usvlos.vessels import Otter

    # 0.6 g at 1.5 m/s: 0.6 * 9.80665 / 1.5 = 3.92266 rad/s; the g limit is at least 0.1 g
    assert ap.turn_rate_limit(1.5) == pytest.approx(3.92266, abs=1e-5)
    assert ap.turn_rate_limit(2.0, turn_max_g=0.0) == pytest.approx(0.1 * 9.80665 / 2.0, rel=1e-12)
    # ... and never below 1 deg/s (at 100 m/s, 0.1 g gives 0.56 deg/s)
    assert ap.turn_rate_limit(100.0, turn_max_g=0.1) == pytest.approx(math.radians(1.0), rel=1e-12)
    assert ap.turn_rate_limit(1.5, str_rat_max_deg=45.0) == pytest.approx(math.radians(45.0), rel=1e-12)
    assert ap.turn_rate_limit(-1.5, str_rat_max_deg=500.0) == pytest.approx(3.92266, abs=1e-5)
    for kw, match in [(dict(speed=0.0), "speed=0.0"), (dict(speed=1.0, turn_max_g=-0.1), "must be >= 0"),
                      (dict(speed=1.0, str_rat_max_deg=float("nan")), "str_rat_max_deg=nan must be finite")]:
        with pytest.raises(ValueError, match=match.replace("must be finite", "must be a finite number")):
            ap.turn_rate_limit(**kw)
    c = ap.ardupilot_controller(Otter(), str_rat_max_deg=45.0, str_acc_max_deg=90.0)
    base = default_controller(Otter())
    assert c.r_max == pytest.approx(math.radians(45.0)) and c.r_acc == pytest.approx(math.radians(90.0))
    assert (c.k_psi, c.kp_r, c.ki_r, c.ff_r1) == (base.k_psi, base.kp_r, base.ki_r, base.ff_r1)
    with pytest.raises(ValueError, match=r"str_acc_max_deg=0 must be > 0 deg/s\^2"):
        ap.ardupilot_controller(Otter(), str_acc_max_deg=0)
