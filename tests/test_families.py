"""The declared families: their grids, their validation, and paired runs that mean what they
say (mirror symmetry of the circles, a zero current counted once)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usvlos.guidance import VFALOS
from usvlos.paper import families as fm


def test_sizes_are_the_products_of_the_axes():
    f = fm.family("lines")
    # a zero current once, the four others in each of 12 directions; two starts
    assert f.size == (1 + 4 * 12) * 2 == len(fm.scenario_grid(f)) == 98
    assert fm.family("circles").size == 10 * 3 * (1 + 4) == 150
    assert all(f.size >= 50 for f in fm.FAMILIES)
    assert len(fm.scenario_grid(f, subsample=4)) == 25


def test_push_side_follows_the_cross_component():
    assert fm.push_side(0.3, math.radians(90.0), 5.0) == "towards the start side"
    assert fm.push_side(0.3, math.radians(90.0), -5.0) == "away from the start side"
    assert fm.push_side(0.3, 0.0, 5.0) == "along"
    assert fm.push_side(0.04, math.radians(90.0), 5.0) == "along"     # below 0.05 m/s across


def test_bad_declarations_are_refused():
    line = (fm.PathSpec("line", "l"),)
    with pytest.raises(ValueError, match="kind='spiral' must be one of"):
        fm.PathSpec("spiral", "s")
    with pytest.raises(ValueError, match="radius=-1.0 must be a finite number > 0"):
        fm.PathSpec("circle", "c", radius=-1.0)
    with pytest.raises(ValueError, match=r"speeds=\(3.0,\) must lie in \(0, 2.5\]"):
        fm.Family("x", "x", line, speeds=(3.0,))
    with pytest.raises(ValueError, match="current_speeds=\\(-0.1,\\) must be >= 0"):
        fm.Family("x", "x", line, current_speeds=(-0.1,))
    with pytest.raises(ValueError, match="split='radius' must be"):
        fm.Family("x", "x", line, split="radius")
    with pytest.raises(ValueError, match="family='nope' is not declared"):
        fm.family("nope")
    with pytest.raises(ValueError, match="subsample=0 must be a positive integer"):
        fm.scenario_grid(fm.family("lines"), subsample=0)


def test_mirrored_circles_give_the_same_error():
    # a clockwise circle in a current towards 90 deg is the mirror image (y -> -y) of an
    # anticlockwise one in a current towards 270 deg: the paired runs must agree
    fam = fm.Family("mirror", "mirror test",
                    (fm.PathSpec("circle", "cw", radius=10.0, clockwise=True),
                     fm.PathSpec("circle", "ccw", radius=10.0, clockwise=False)),
                    speeds=(1.5,), current_speeds=(0.2,), current_directions_deg=(90.0, 270.0),
                    starts=(2.0,), t_start=60.0)
    out = fm.run_family(fam, {"vfalos": VFALOS(delta=3.0, gamma=0.01, k=0.3, r_min=1.0)})
    rms = out.set_index(["path_label", "current_direction_deg"])["rms_vfalos"]
    assert not out["failed_vfalos"].any()
    assert rms[("cw", 90.0)] == pytest.approx(rms[("ccw", 270.0)], rel=1e-6)
    assert rms[("cw", 270.0)] == pytest.approx(rms[("ccw", 90.0)], rel=1e-6)
    # and the current matters: the two directions differ on one circle
    assert abs(rms[("cw", 90.0)] / rms[("cw", 270.0)] - 1.0) > 1e-3
    assert np.all(rms > 0.0)
