"""Course-based LOS (usvlos.guidance.CourseLOS) in a strong cross-current, against ALOS.

A 0.6 m/s current across a line followed at 1.5 m/s needs a crab angle of about 0.358 rad
(20.5 deg): LOS on the heading settles 3.75 m off the line, ALOS learns the crab angle but
its estimate stops at its bound beta_max = 20 deg (0.349 rad) and it settles 0.09 m off;
CourseLOS measures the crab angle from the velocity over ground and settles on the line.
"""

import math

import numpy as np
import pytest

import usvlos as ul
from usvlos.guidance import CourseLOS

LINE = ul.paths.Line((0.0, 0.0), (800.0, 0.0))
KW = dict(duration=400.0, speed=1.5, initial=dict(y=10.0, u=1.5),
          current=ul.Current(speed=0.6, direction=math.pi / 2))


@pytest.fixture(scope="module")
def runs():
    laws = {"course": CourseLOS(delta=10.0), "alos": ul.guidance.ALOS(delta=10.0, gamma=0.001),
            "los": ul.guidance.LOS(delta=10.0)}
    return {k: ul.simulate(ul.vessels.Otter(), LINE, law, **KW) for k, law in laws.items()}


def test_course_los_settles_on_the_line_in_a_cross_current(runs):
    m = {k: r.metrics(t_start=200.0) for k, r in runs.items()}
    crab = runs["course"].run(0).query("t >= 200")["beta_c"].mean()
    assert crab == pytest.approx(0.3584, abs=5e-4)          # measured over ground
    assert m["course"]["max_abs_ye"][0] < 1e-8               # on the line (measured 6e-10 m)
    assert m["los"]["mean_abs_ye"][0] == pytest.approx(3.746, abs=0.005)
    # ALOS: the estimate reaches its bound below the crab angle, a residual offset remains
    alos = runs["alos"].run(0)
    assert alos["beta_hat"].iloc[-1] == pytest.approx(math.radians(20.0), abs=1e-12)
    assert alos["y_e"].iloc[-1] == pytest.approx(0.0934, abs=0.002)
    assert m["alos"]["mean_abs_ye"][0] == pytest.approx(0.174, abs=0.005)


def test_course_los_commands_the_course_and_subtracts_the_crab_angle(runs):
    df = runs["course"].run(0)
    np.testing.assert_allclose(df["psi_d"], df["chi_d"] - df["beta_c"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(df["chi_d"], -np.arctan(df["y_e"] / 10.0), rtol=0, atol=1e-15)
