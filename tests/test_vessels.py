"""The Otter model against MSS's published behaviour, and the integrator."""

import dataclasses
import math

import numpy as np
import pytest

import usvlos as ul
from usvlos.maneuvers import speed_trial, turning_circle, zigzag


def test_otter_parameters_match_the_equation_sheet(otter):
    M = otter.M
    assert M.tolist() == [[85.28, 0, 0], [0, 162.5, 11.0], [0, 11.0, 40.49]]
    assert otter.a == pytest.approx(0.79)
    assert otter.n_max == pytest.approx(103.9, abs=0.05)
    assert otter.n_min == pytest.approx(-101.7, abs=0.05)
    assert otter.surge_damping == pytest.approx(24.4 * 9.81 / (6 * 0.5144), rel=1e-12)
    assert otter.draft == pytest.approx(0.195, abs=0.001)
    assert otter.cd == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("n, speed", [(80.0, 1.83)])
def test_speed_trial_matches_mss_within_5_percent(otter, n, speed):
    m = speed_trial(otter, n)
    assert m.steady_speed == pytest.approx(speed, rel=0.05)
    assert m.direction == "straight"


def test_turning_circle_matches_mss(otter):
    m = turning_circle(otter, n=(100.0, 60.0), duration=200.0, dt=0.05)
    assert m.turning_radius == pytest.approx(6.85, rel=0.15)
    assert m.steady_speed == pytest.approx(1.86, rel=0.05)
    assert m.direction == "starboard"
    assert m.steady_yaw_rate > 0
    assert list(m.df.columns) == ["t", "x", "y", "psi", "u", "v", "r", "n1", "n2"]


def test_turning_circle_mirrors_with_swapped_propellers(otter):
    a = turning_circle(otter, n=(100.0, 60.0), duration=60.0)
    b = turning_circle(otter, n=(60.0, 100.0), duration=60.0)
    assert b.direction == "port"
    np.testing.assert_allclose(a.df["x"], b.df["x"], atol=1e-9)
    np.testing.assert_allclose(a.df["y"], -b.df["y"], atol=1e-9)
    np.testing.assert_allclose(a.df["r"], -b.df["r"], atol=1e-12)


@pytest.mark.parametrize("dt", [0.1, 0.2])
def test_rk4_is_stable_and_converged_at_large_steps(otter, dt):
    """PVS's forward Euler diverges at h >= 0.2 s; RK4 must not, and must agree with h = 0.01."""
    ref = turning_circle(otter, n=(100.0, 60.0), duration=100.0, dt=0.01)
    m = turning_circle(otter, n=(100.0, 60.0), duration=100.0, dt=dt)
    assert m.turning_radius == pytest.approx(ref.turning_radius, rel=1e-3)
    assert m.steady_speed == pytest.approx(ref.steady_speed, rel=1e-4)


def test_zigzag_overshoots_in_the_right_direction(otter):
    z = zigzag(otter, angle=math.radians(20))
    psi = np.rad2deg(z.df["psi"])
    assert psi.max() > 20.0 and psi.min() < -20.0   # it overshoots both ways
    assert psi.max() < 40.0


def test_current_drifts_the_vessel_with_the_water(otter):
    """At rest with no thrust, the hull accelerates to the current velocity."""
    s = np.zeros(8)
    p = otter.params()
    from usvlos.maneuvers import _rk4_open_loop
    cn, ce = 0.3 * math.cos(math.radians(30)), 0.3 * math.sin(math.radians(30))
    for _ in range(4000):
        _rk4_open_loop(p, s, 0.0, 0.0, cn, ce, 0.05)
    vel_ned = np.array([s[3] * math.cos(s[2]) - s[4] * math.sin(s[2]),
                        s[3] * math.sin(s[2]) + s[4] * math.cos(s[2])])
    np.testing.assert_allclose(vel_ned, [cn, ce], atol=1e-4)


def test_thrust_curve_and_inverse(otter):
    n = np.linspace(-100, 100, 41)
    f = ul.vessels.thrust(otter, n)
    assert np.all(np.diff(f) > 0)
    np.testing.assert_allclose(ul.vessels.shaft_speed(otter, f), n, atol=1e-9)
    assert ul.vessels.thrust(otter, 80.0) == pytest.approx(0.01108 * 6400)
    assert ul.vessels.thrust(otter, -80.0) == pytest.approx(-0.006445 * 6400)


@pytest.mark.parametrize("field, value", [
    ("surge_damping", -1.0), ("length", 0.0), ("k_pos", float("nan")),
    ("shaft_time_constant", float("inf")), ("n_min", 5.0),
    ("mass_matrix", ((1, 0, 0), (0, 1, 2), (0, 2, 1))),
])
def test_vessel_rejects_bad_parameters(field, value):
    with pytest.raises(ValueError, match=field):
        ul.vessels.Vessel3DOF(**{field: value})


def test_otter_refuses_unpublished_payload():
    with pytest.raises(ValueError, match="payload=40"):
        ul.vessels.Otter(payload=40.0)


def test_closed_form_crossflow_equals_the_strip_sum(otter):
    from usvlos.vessels import _crossflow, _crossflow_strips
    p = otter.params()
    rng = np.random.default_rng(0)
    for _ in range(2000):
        v, r = rng.normal(size=2) * rng.choice([1e-3, 0.1, 1.0, 10.0])
        a = np.array(_crossflow(p, v, r))
        b = np.array(_crossflow_strips(p, v, r))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b)))
    assert _crossflow(p, 1.0, 0.0)[0] == pytest.approx(-0.5 * 1025 * otter.draft * otter.cd
                                                       * otter.length * 21 / 20)



@pytest.mark.parametrize("v, r", [(-0.1, 1e-19), (0.1, -1e-19), (-0.1, 1e-21), (0.3, 1e-300),
                                  (-0.3, -5e-324), (0.0, 1e-200), (-0.2, 0.0), (0.2, 0.0)])
def test_crossflow_keeps_its_sign_at_a_tiny_yaw_rate(otter, v, r):
    # |a / b| beyond the int64 range: the strip index was converted before it was clamped,
    # the conversion overflowed and the sway drag pushed the hull instead of resisting
    from usvlos.vessels import _crossflow, _crossflow_strips
    p = otter.params()
    a = np.array(_crossflow(p, v, r))
    b = np.array(_crossflow_strips(p, v, r))
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b)))
    assert np.sign(a[0]) == -np.sign(v)

def _fossen_reference(vessel, state, n_cmd, current, tau_d):
    """Fossen's 3-DOF model written out in matrices with numpy, for comparison with the
    kernel: ``M nu_r' = tau - C(nu_r) nu_r - D(nu_r) nu_r`` in the relative velocity, plus
    the rotating-frame terms of the (NED-constant) current, and the first-order shafts."""
    x, y, psi, u, v, r, n1, n2 = state
    cn, ce = current
    c, s = math.cos(psi), math.sin(psi)
    uc, vc = cn * c + ce * s, -cn * s + ce * c
    nu_r = np.array([u - uc, v - vc, r])
    M = vessel.M
    m11, m22, m23 = M[0, 0], M[1, 1], M[1, 2]
    C = np.array([[0.0, 0.0, -m22 * nu_r[1] - m23 * r],
                  [0.0, 0.0, m11 * nu_r[0]],
                  [m22 * nu_r[1] + m23 * r, -m11 * nu_r[0], 0.0]])
    # cross-flow by the strip sum (the reference form), linear and quadratic yaw damping
    L, n = vessel.length, vessel.n_strips
    xs = -L / 2 + np.arange(n + 1) * L / n
    w = nu_r[1] + xs * r
    k = 0.5 * vessel.rho * vessel.draft * vessel.cd * L / n
    Ycf, Ncf = -k * np.sum(np.abs(w) * w), -k * np.sum(xs * np.abs(w) * w)
    T = [ul.vessels.thrust(vessel, n1), ul.vessels.thrust(vessel, n2)]
    tau = np.array([T[0] + T[1] + tau_d[0], tau_d[1],
                    vessel.propeller_offset * (T[0] - T[1]) + tau_d[2]])
    D = np.array([vessel.surge_damping * nu_r[0], vessel.sway_damping * nu_r[1] - Ycf,
                  vessel.yaw_damping * (1 + vessel.yaw_quadratic * abs(r)) * r - Ncf])
    nu_r_dot = np.linalg.solve(M, tau - C @ nu_r - D)
    # nu = nu_r + nu_c and nu_c' = -S(r) nu_c for a current constant in NED
    nu_dot = nu_r_dot + np.array([r * vc, -r * uc, 0.0])
    tn = vessel.shaft_time_constant
    return np.array([u * c - v * s, u * s + v * c, r, *nu_dot,
                     (n_cmd[0] - n1) / tn, (n_cmd[1] - n2) / tn])


def test_3dof_kernel_equals_the_matrix_form_of_fossens_model(otter):
    rng = np.random.default_rng(1)
    kernel = ul.vessels.Vessel3DOF.derivatives
    p = otter.params()
    for _ in range(300):
        state = np.r_[rng.normal(size=2) * 50, rng.uniform(-np.pi, np.pi),
                      rng.normal(scale=[1.5, 0.3, 0.3]), rng.uniform(-100, 100, 2)]
        n_cmd = rng.uniform(-100, 100, 2)
        cur = rng.normal(scale=0.3, size=2)
        tau_d = rng.normal(scale=[5, 5, 2])
        got = np.array(kernel(p, *state[2:], *n_cmd, *cur, *tau_d, 0.0))
        ref = _fossen_reference(otter, state, n_cmd, cur, tau_d)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10)


def test_kinematic_kernels_equal_their_numpy_form():
    """Paper eqs. 1-6: x' = u cos psi + c_n, y' = u sin psi + c_e with u = (u1 + u2)/2; the
    heading loop r = clip(ssa(psi_d - psi)/T, r_max); u, v are ground velocities in body axes."""
    from usvlos.vessels import Kinematic
    rng = np.random.default_rng(2)
    for vessel in (Kinematic(), Kinematic(heading_time_constant=2.0, max_yaw_rate=0.3)):
        p = vessel.params()
        for _ in range(200):
            psi, psi_d = rng.uniform(-np.pi, np.pi, 2)
            u1, u2 = rng.uniform(0, 3, 2)
            cn, ce = rng.normal(scale=0.3, size=2)
            d = Kinematic.derivatives(p, psi, 0.0, 0.0, 0.0, u1, u2, 0.0, 0.0, cn, ce, 0.0, 0.0,
                                      0.0, psi_d)
            uw = 0.5 * (u1 + u2)
            r = 0.0
            if vessel.heading_time_constant is not None:
                r = np.clip(ul.ssa(psi_d - psi) / 2.0, -0.3, 0.3)
            np.testing.assert_allclose(d, [uw * np.cos(psi) + cn, uw * np.sin(psi) + ce, r,
                                           0, 0, 0, 0, 0], rtol=1e-13, atol=1e-15)
            s = np.array([0.0, 0.0, psi, 0.0, 0.0, 0.0, u1, u2])
            Kinematic.after_step(p, s, psi_d, cn, ce)
            R = np.array([[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]])
            np.testing.assert_allclose(R @ s[3:5], [uw * np.cos(psi) + cn,
                                                    uw * np.sin(psi) + ce], atol=1e-13)
            assert s[5] == pytest.approx(r, abs=1e-15)


def test_a_vessel_of_ones_own_is_a_parameter_set():
    """A user's 3-DOF vessel is a Vessel3DOF with its own mass, damping and thruster data;
    its envelope and its autopilot come from those numbers."""
    boat = ul.vessels.Vessel3DOF(mass_matrix=((150.0, 0, 0), (0, 280.0, 15.0), (0, 15.0, 90.0)),
                                 surge_damping=60.0, sway_damping=280.0, yaw_damping=90.0,
                                 k_pos=0.02, k_neg=0.012, n_max=120.0, n_min=-110.0,
                                 propeller_offset=0.5, length=3.0, name="MyBoat")
    assert boat.max_speed == pytest.approx(2 * 0.02 * 120.0 ** 2 / 60.0)
    res = ul.simulate(boat, ul.paths.Line((0, 0), (300, 0)), ul.guidance.LOS(delta=8.0),
                      duration=150.0, speed=2.0, initial=dict(y=10.0))
    d = res.run(0)
    assert abs(d["y_e"].iloc[-1]) < 0.05            # the derived autopilot holds the line
    assert d["u"].iloc[-1] == pytest.approx(2.0, rel=0.02)


def test_derived_values_are_computed_once_and_cannot_be_changed_through_params():
    otter = ul.vessels.Otter()
    p = otter.params()
    p[:] = 0.0                                   # a copy: the vessel is not changed
    assert otter.params()[ul.vessels.P_M11] == otter.mass_matrix[0][0]
    assert otter.max_dt == pytest.approx(0.2, abs=1e-3)
    assert otter.max_yaw_rate is otter.max_yaw_rate          # computed once
    other = dataclasses.replace(otter, mass_matrix=((170.0, 0, 0), (0, 325.0, 22.0),
                                                    (0, 22.0, 81.0)), yaw_damping=80.0)
    assert other.params()[ul.vessels.P_M11] == 170.0         # a new vessel, new values
    assert other.max_yaw_rate < 0.9 * otter.max_yaw_rate


# ----------------------------------------------------------------------------------------
# The contract and the registry (tests/test_vessel_contract.py runs a new vessel end to end)

def test_the_builtin_contracts_name_their_slots_frames_and_channels():
    from usvlos.vessels import Kinematic, Vessel3DOF, check_contract

    for cls in (Vessel3DOF, Kinematic):
        assert check_contract(cls) is cls
        assert cls.STATES == ("x", "y", "psi", "u", "v", "r", "n1", "n2")
        assert cls.VELOCITY == ("u", "v") and cls.VELOCITY_FRAME == "ground"
    assert (Vessel3DOF.INPUTS, Vessel3DOF.INPUT_UNIT, Vessel3DOF.FORCES) == (("n1", "n2"),
                                                                            "rad/s", True)
    assert (Kinematic.INPUTS, Kinematic.INPUT_UNIT, Kinematic.FORCES) == (("u1", "u2"), "m/s",
                                                                         False)
    assert "no surge force or yaw moment" in Kinematic.not_applicable()["effort_tau_r"]
    assert "not shaft speeds" in Kinematic.not_applicable()["tv_n"]


def test_the_dead_kind_tag_is_gone_and_the_parameter_vectors_keep_their_layout():
    from usvlos import vessels as V

    for name in ("P_KIND", "KIND_3DOF", "KIND_KINEMATIC"):
        assert not hasattr(V, name)
    assert not hasattr(V.Otter(), "kind") and not hasattr(V.Kinematic(), "kind")
    p = V.Otter().params()
    assert p.shape == (V.N_VESSEL_PARAMS,) and p[0] == 0.0 and p[V.P_NSTRIP] == 20.0
    assert V.Kinematic().params()[0] == 0.0


def test_the_registry_finds_vessels_by_name_and_refuses_a_clash_and_unknown_keys():
    from usvlos import vessels as V

    assert {"otter", "kinematic", "vessel3dof"} <= set(V.VESSELS)
    assert V.make_vessel("Otter").name == "Otter"
    assert V.make_vessel("usvlos.vessels:Kinematic", max_yaw_rate=0.3).max_yaw_rate == 0.3
    with pytest.raises(ValueError, match=r"vessel 'otter' takes no \['mas'\]; it takes \[.*'payload'"):
        V.make_vessel("otter", mas=1.0)
    with pytest.raises(ValueError, match="a vessel named 'otter' is already registered"):
        V.register_vessel(V.Kinematic, "otter")
    with pytest.raises(ValueError, match="vessel='nosuch' is not known; choose one of"):
        V.make_vessel("nosuch")
    with pytest.raises(ValueError, match="cannot import module 'nosuch_module'"):
        V.make_vessel("nosuch_module:Boat")
