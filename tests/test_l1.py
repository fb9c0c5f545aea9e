"""ArduPilot's L1 controller as a usvlos law: its geometry against hand computations, the
contract check, and convergence on a line."""

import math

import numpy as np
import pytest

import usvlos as ul
from usvlos.guidance import L1, LAWS, l1_course, l1_distance, l1_lateral_acceleration
from usvlos.testing import check_law

# L1 = damping period U / pi at the defaults (period 20 s, damping 0.75) and U = 1.5 m/s
L1_DEFAULT = 0.75 * 20.0 * 1.5 / math.pi           # 7.16197 m
K = 4 * 0.75 ** 2                                  # K_L1 = 4 damping^2


def test_distance_by_hand():
    assert l1_distance(1.5, 20.0, 0.75) == pytest.approx(7.161972439, abs=1e-9)
    assert l1_distance(3.0, 10.0, 0.8) == pytest.approx(0.8 * 10.0 * 3.0 / math.pi, rel=1e-15)
    # at rest ArduPilot uses a ground speed of 0.1 m/s: L1 = 0.75 * 20 * 0.1 / pi = 0.477 m
    assert l1_distance(0.0, 20.0, 0.75) == pytest.approx(0.4774648, abs=1e-7)


@pytest.mark.parametrize("y_e, nu1_deg", [
    (3.0, -24.763836),       # asin(-3 / 7.16197) = -0.432210 rad
    (-1.0, 8.026225),        # asin(1 / 7.16197): the vessel to port turns to starboard
    (0.0, 0.0),
    (5.0, -44.277302),       # asin(-0.698131): just inside the capture limit
    (30.0, -44.999451),      # limited: asin(-0.7071), ArduPilot's 45 deg capture angle
    (-30.0, 44.999451),
])
def test_course_by_hand(y_e, nu1_deg):
    gamma = 0.7
    chi_d = l1_course(gamma, y_e, 1.5, 20.0, 0.75)
    assert math.degrees(chi_d - gamma) == pytest.approx(nu1_deg, abs=1e-6)


def test_lateral_acceleration_by_hand():
    # on the leg (gamma = 0), 1 m to port, course 0.3 rad to starboard of the leg:
    # Nu1 = asin(1 / 7.16197) = 0.140085, Nu2 = -0.3, Nu = -0.159915 rad,
    # a = 4 0.75^2 1.5^2 / 7.16197 sin(Nu) = 0.706858 * -0.159234 = -0.112556 m/s^2
    a, nu = l1_lateral_acceleration(0.0, -1.0, 0.3, 1.5, 20.0, 0.75)
    assert nu == pytest.approx(-0.159915, abs=1e-6)
    assert a == pytest.approx(-0.112556, abs=1e-6)
    # heading back along the leg: Nu2 = -2.5 rad, Nu limited to -pi/2 (1.5708)
    a, nu = l1_lateral_acceleration(0.0, 0.0, 2.5, 1.5, 20.0, 0.75)
    assert nu == -1.5708 and a == pytest.approx(-K * 1.5 ** 2 / L1_DEFAULT * math.sin(1.5708), rel=1e-12)
    assert a == pytest.approx(-0.706858, abs=1e-6)
    # the turn rate a / U = 4 pi damping sin(Nu) / period does not depend on the speed
    for U in (0.5, 1.5, 3.0):
        a, nu = l1_lateral_acceleration(0.2, 2.0, 0.1, U, 20.0, 0.75)
        assert a / U == pytest.approx(4 * math.pi * 0.75 * math.sin(nu) / 20.0, rel=1e-12)
    # along the L1 bearing there is nothing to correct
    chi = l1_course(0.4, 2.5, 1.5, 20.0, 0.75)
    a, nu = l1_lateral_acceleration(0.4, 2.5, chi, 1.5, 20.0, 0.75)
    assert abs(nu) < 1e-15 and abs(a) < 1e-15


def test_law_heading_and_integrator():
    assert LAWS["l1"] is L1
    law = L1()
    st = law.state()
    # psi_d = chi_d - beta_c: the heading whose course over ground is the L1 bearing
    psi = st.update(gamma_p=0.3, kappa=0.0, y_e=3.0, U=1.5, dt=0.1, beta_c=0.05)
    assert psi == pytest.approx(0.3 - 0.432210 - 0.05, abs=1e-6)
    assert st.chi_d == pytest.approx(0.3 - 0.432210, abs=1e-6) and st.e_v == 3.0
    assert st.nu_i == 0.0                              # |Nu1| = 24.8 deg > 5 deg: not integrated
    st = law.state()
    st.update(gamma_p=0.0, kappa=0.0, y_e=0.2, U=1.5, dt=0.1)
    # Nu1 = asin(-0.2 / 7.16197) = -0.0279290 rad, inside 5 deg: nu_i += 0.02 Nu1 dt
    assert st.nu_i == pytest.approx(0.1 * 0.02 * -0.0279290, abs=1e-9)
    st.reset(nu_i=0.5)                                 # ArduPilot's bound +-0.1 rad
    st.update(gamma_p=0.0, kappa=0.0, y_e=0.2, U=1.5, dt=0.1)
    assert st.nu_i == 0.1
    # mirror: the vessel on the other side gets the mirrored command
    a = L1(period=8.0).state().update(gamma_p=0.0, kappa=0.0, y_e=1.7, U=2.0, dt=0.1)
    b = L1(period=8.0).state().update(gamma_p=0.0, kappa=0.0, y_e=-1.7, U=2.0, dt=0.1)
    assert a == pytest.approx(-b, abs=1e-15) and a < 0.0


def test_heading_loop_stands_in_for_the_rate_demand():
    """docs/theory.md section 3.10: ArduPilot's a / U = (4 pi damping / period) sin(Nu) is the
    usvlos heading loop k_psi Nu to first order when k_psi = 4 pi damping / period."""
    from usvlos.control import default_controller

    k_eq = 4 * math.pi * 0.75 / 20.0
    assert k_eq == pytest.approx(0.4712, abs=1e-4)
    assert default_controller(ul.vessels.Otter()).k_psi == pytest.approx(0.50, abs=0.005)
    for nu in (1e-3, 1e-2):                          # a small course error nu: the two agree
        a, got = l1_lateral_acceleration(0.0, 0.0, -nu, 1.5, 20.0, 0.75)
        assert got == pytest.approx(nu, rel=1e-12)
        assert a / 1.5 == pytest.approx(k_eq * nu, rel=nu ** 2)


@pytest.mark.parametrize("kw, match", [
    (dict(period=0.0), r"period=0.0 must be > 0 \(L1\)"),
    (dict(damping=-0.7), r"damping=-0.7 must be > 0 \(L1\)"),
    (dict(xtrack_i=-0.01), r"xtrack_i=-0.01 must be >= 0 \(L1\)"),
])
def test_bad_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        L1(**kw)


@pytest.mark.slow
def test_check_law():
    """Compiled and replayed in Python on the kinematic boat, like the built-in laws."""
    check_law(L1)


def test_converges_on_a_line():
    """The Otter starting 10 m to starboard of a line captures it and stays on it."""
    path = ul.paths.Line((0.0, 0.0), (400.0, 0.0))
    res = ul.simulate(ul.vessels.Otter(), path, L1(period=np.array([10.0, 20.0])), duration=200.0,
                      speed=1.5, initial=dict(x=0.0, y=10.0, psi=0.0), seed=0)
    log = res.df
    for run, period in enumerate((10.0, 20.0)):
        d = log[log.run == run]
        ye = d.y_e.to_numpy()
        assert ye[0] == pytest.approx(10.0, abs=1e-9)
        assert np.max(np.abs(ye[d.t.to_numpy() >= 120.0])) < 0.05        # on the line
        # far from the line the course is the 45 deg capture angle (ArduPilot's 0.7071 limit)
        far = np.abs(ye) > 0.75 * period * np.maximum(d.U.to_numpy(), 0.1) / math.pi
        assert far.sum() > 10
        gamma = 0.0
        np.testing.assert_allclose(d.chi_d.to_numpy()[far] - gamma - d.nu_i.to_numpy()[far],
                                   -math.asin(0.7071), atol=1e-12)
    m = res.metrics()
    # a longer period means a longer L1 distance and a gentler capture: measured 0.69 m of
    # overshoot at 10 s, 0.08 m at 20 s (ArduPilot's default)
    assert m.overshoot[0] == pytest.approx(0.69, abs=0.1)
    assert m.overshoot[1] == pytest.approx(0.08, abs=0.05)
