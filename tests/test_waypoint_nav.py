"""usvlos.paper.waypoint_nav, the experiments of notebook 11: its inputs checked, its
geometry by hand (the notebook asserts the experiments' numbers)."""

import numpy as np
import pytest

from usvlos.paper import waypoint_nav as wn
from usvlos.paths import Waypoints


def test_lawnmower_legs_geometry_and_bad_input():
    p = wn.lawnmower_legs(100.0, 40.0, 3)
    assert p.points.tolist() == [[0, 0], [100, 0], [100, 40], [0, 40], [0, 80], [100, 80]]
    assert p.turn_radius is None and p.length == pytest.approx(3 * 100 + 2 * 40)
    for kw, match in [(dict(length=0.0), r"length=0.0 must be a length > 0 m"),
                      (dict(spacing=float("nan")), r"spacing=nan must be a length > 0 m"),
                      (dict(rows=0), r"rows=0 must be an integer >= 1"),
                      (dict(rows=True), r"rows=True must be an integer >= 1")]:
        with pytest.raises(ValueError, match=match):
            wn.lawnmower_legs(**kw)


def test_corner_overshoot_true_projects_the_positions():
    path = Waypoints([(0, 0), (10, 0), (10, 10)])          # north, then a starboard turn east
    # 1 m past the corner to the north of the second leg: 1 m to the outside
    over = wn.corner_overshoot_true(path, [[5.0, 10.5, 11.0, 10.2]], [[0.0, 1.0, 3.0, 6.0]])
    assert over.shape == (1, 1) and over[0, 0] == pytest.approx(1.0, abs=1e-12)
    # inside the corner: no overshoot; NaN positions (past a run's end) are ignored
    inside = wn.corner_overshoot_true(path, [[5.0, 9.0, np.nan]], [[0.0, 3.0, np.nan]])
    assert inside[0, 0] == 0.0


def test_mission_run_refuses_a_schedule_the_loop_cannot_hold(tmp_path):
    home = "0\t1\t0\t16\t0\t0\t0\t0\t31.118200\t120.967600\t3.000000\t1"
    rows = ["1\t0\t3\t16\t0\t0\t0\t0\t31.118\t120.968\t0\t1",
            "2\t0\t3\t16\t0\t0\t0\t0\t31.119\t120.968\t0\t1",
            "3\t0\t2\t178\t1\t1.0\t-1\t0\t0\t0\t0\t1",
            "4\t0\t3\t16\t0\t0\t0\t0\t31.119\t120.969\t0\t1"]
    f = tmp_path / "m.waypoints"
    f.write_text("\n".join(["QGC WPL 110", home, *rows]) + "\n")
    with pytest.raises(ValueError, match=r"the speeds on its legs differ \(\[1.5, 1.0\]\); the "
                                         r"loop holds one desired speed per run"):
        wn.mission_run(str(f), cruise=1.5)
