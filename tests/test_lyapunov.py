"""The Lyapunov helpers: the theorem's algebra, V along simulated runs, increases, envelopes."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import usvlos as ul
from usvlos import guidance as g
from usvlos import lyapunov as ly

LINE = ul.paths.Line((0.0, 0.0), (3000.0, 0.0))
NOMINAL = dict(dt=0.01, guidance_rate=100.0, speed=1.5)


def test_nominal_rate_is_the_derivative_of_v_along_the_papers_nominal_system():
    """Integrate the paper's nominal error system (sin(beta~) ~ beta~) and differentiate V."""
    U, delta, gamma = 1.5, 5.0, 0.01

    def f(t, x):
        e, bt = x
        a = math.atan(e / delta)
        return [U * (bt * math.cos(a) - math.sin(a)),
                -gamma * delta * e / math.sqrt(delta ** 2 + e ** 2)]

    t = np.linspace(0.0, 60.0, 6001)
    sol = solve_ivp(f, (0.0, 60.0), [20.0, 0.15], t_eval=t, rtol=1e-11, atol=1e-12)
    e, bt = sol.y
    V = ly.lyapunov_value(e, bt, U, gamma)
    dV = np.gradient(V, t, edge_order=2)
    expected = ly.nominal_rate(e, U, delta)
    np.testing.assert_allclose(dV[5:-5], expected[5:-5], rtol=1e-4, atol=1e-5)  # |V'| <= 30
    assert np.all(np.diff(V) <= 0)                        # non-increasing along the solution


def test_nominal_rate_is_never_positive_and_zero_only_on_the_path():
    e = np.linspace(-50, 50, 1001)
    r = ly.nominal_rate(e, 1.5, 5.0)
    assert np.all(r <= 0) and r[500] == 0.0 and np.all(r[e != 0] < 0)
    # far from the path V' ~ -U |e_v| (linear decrease of |e_v| at speed U)
    assert ly.nominal_rate(1e6, 1.5, 5.0) == pytest.approx(-1.5e6, rel=1e-6)


@pytest.mark.parametrize("U, delta, gamma", [(1.5, 5.0, 0.01), (1.5, 5.0, 0.002),
                                             (2.0, 10.0, 0.001)])
def test_linearized_poles_solve_the_characteristic_polynomial(U, delta, gamma):
    p = ly.linearized_poles(U, delta, gamma)
    np.testing.assert_allclose(p ** 2 + U / delta * p + U * gamma, 0.0, atol=1e-12)
    assert abs(p[0].real) <= abs(p[1].real)                # slowest first
    zeta = math.sqrt(U / gamma) / (2 * delta)
    assert (abs(p[0].imag) > 0) == (zeta < 1)              # complex iff underdamped


def test_critical_gain_gives_a_double_pole():
    U, delta = 1.5, 5.0
    p = ly.linearized_poles(U, delta, U / (4 * delta ** 2))
    np.testing.assert_allclose(p, [-U / (2 * delta)] * 2, atol=1e-9)


def test_v_decreases_along_the_nominal_kinematic_system_and_decays_at_the_linear_rate():
    res = ul.simulate(ul.vessels.Kinematic(), LINE, g.VFALOS(delta=5.0, gamma=0.01),
                      duration=300.0, initial=dict(y=np.array([3.0, 30.0])), **NOMINAL)
    tr = ly.lyapunov_trace(res)
    # no current: the crab angle is exactly 0, so V = e^2/2 + U/(2 gamma) beta_hat^2
    d = res.run(1)
    np.testing.assert_allclose(tr.run(1)["V"], 0.5 * d["e_v"] ** 2
                               + 1.5 / 0.02 * d["beta_hat"] ** 2, rtol=1e-12)
    inc = ly.largest_increase(tr.t, tr.V, measure="absolute")
    assert np.all(inc.absolute < 1e-5 * tr.V[:, 0])        # sample-and-hold rounding only
    env = ly.fit_envelope(tr.t[0], tr.V[0])
    slow = ly.linearized_poles(1.5, 5.0, 0.01)[0].real
    assert env.rate == pytest.approx(-2 * slow, rel=0.02)


def test_final_beta_is_the_crab_angle_the_estimate_learns():
    cur = ul.Current(speed=0.3, direction=math.pi / 2)       # pure cross-current
    res = ul.simulate(ul.vessels.Kinematic(), LINE, g.ALOS(delta=5.0, gamma=0.01),
                      duration=300.0, current=cur, initial=dict(y=5.0), **NOMINAL)
    tr = ly.lyapunov_trace(res, beta="final", U="final")
    beta = tr.beta[0, 0]
    # the vessel crabs into the current: u_w sin(psi) = -0.3, beta = -psi
    assert beta == pytest.approx(math.asin(0.3 / 1.5), rel=1e-6)
    assert tr.U[0, 0] == pytest.approx(math.sqrt(1.5 ** 2 - 0.3 ** 2), rel=1e-6)
    assert np.nanmax(np.abs(np.diff(tr.beta[0]))) == 0.0    # held constant
    assert res.run(0)["beta_hat"].iloc[-1] == pytest.approx(beta, rel=1e-6)


def test_given_beta_and_gamma_and_bad_inputs():
    res = ul.simulate(ul.vessels.Kinematic(), LINE, g.VFALOS(gamma=np.array([0.01, 0.02])),
                      duration=10.0, initial=dict(y=2.0), **NOMINAL)
    tr = ly.lyapunov_trace(res, beta=np.array([0.1, 0.2]), U=1.5)
    assert tr.gamma[:, 0].tolist() == [0.01, 0.02]
    d = res.run(1)
    np.testing.assert_allclose(tr.run(1)["beta_term"], 1.5 / 0.04 * (0.2 - d["beta_hat"]) ** 2)
    with pytest.raises(ValueError, match="beta"):
        ly.lyapunov_trace(res, beta="mean")
    with pytest.raises(ValueError, match="U"):
        ly.lyapunov_trace(res, U=np.ones(3))
    ilos = ul.simulate(ul.vessels.Kinematic(), LINE, g.ILOS(), duration=5.0, **NOMINAL)
    with pytest.raises(ValueError, match="beta_hat"):     # ILOS has no beta_hat state
        ly.lyapunov_trace(ilos)
    with pytest.raises(IndexError):
        tr.run(2)


def test_running_and_largest_increase_with_a_nan_tail():
    V = np.array([[4.0, 3.0, 3.5, 1.0, 1.2, np.nan],
                  [5.0, 4.0, 3.0, 2.0, 1.0, 0.5]])
    t = np.arange(6.0)
    np.testing.assert_allclose(ly.running_increase(V)[0, :5], [0, 0, 0.5, 0, 0.2], atol=1e-15)
    assert np.isnan(ly.running_increase(V)[0, 5])
    rel = ly.largest_increase(t, V)
    assert rel.relative[0] == pytest.approx(0.2) and rel.absolute[0] == pytest.approx(0.2)
    assert (rel.t_from[0], rel.t_to[0]) == (3.0, 4.0)
    assert rel.relative[1] == 0.0 and np.isnan(rel.t_from[1])      # monotone: no rise
    ab = ly.largest_increase(t, V, measure="absolute")
    assert ab.absolute[0] == pytest.approx(0.5) and (ab.t_from[0], ab.t_to[0]) == (1.0, 2.0)
    # the floor keeps a rise from rounding noise from counting as huge
    noisy = np.array([1.0, 1e-20, 3e-20])
    assert ly.largest_increase(np.arange(3.0), noisy).relative[0] == pytest.approx(2.0)
    assert ly.largest_increase(np.arange(3.0), noisy, floor=1e-6).relative[0] < 1e-13
    with pytest.raises(ValueError, match="measure"):
        ly.largest_increase(t, V, measure="max")


def test_fit_envelope_recovers_rate_and_bounds_every_sample():
    t = np.linspace(0.0, 100.0, 1001)
    V = 7.0 * np.exp(-0.2 * t)
    env = ly.fit_envelope(t, V)
    assert env.rate == pytest.approx(0.2, rel=1e-9)
    assert env.A == pytest.approx(7.0, rel=1e-9) and env.overshoot == pytest.approx(1.0)
    # a bump costs a larger constant, never a violated bound
    W = V * (1.0 + 2.0 * np.exp(-((t - 10.0) / 2.0) ** 2))
    env = ly.fit_envelope(t, W, rate=0.2)
    assert np.all(W <= env(t) * (1 + 1e-12))
    assert env.overshoot == pytest.approx(3.0, rel=1e-3)
    with pytest.raises(ValueError, match="window"):
        ly.fit_envelope(t, np.ones_like(t))
    with pytest.raises(ValueError, match="1-D"):
        ly.fit_envelope(t, np.ones((2, t.size)))


def test_junctions_list_the_vector_field_jumps():
    path = ul.paths.Waypoints([(0, 0), (60, 0), (60, 60)], turn_radius=10.0)
    law = g.VFALOS(delta=5.0, gamma=0.01, k=0.3, r_min=np.array([0.0, 1.0]))
    res = ul.simulate(ul.vessels.Kinematic(), path, law, duration=100.0, **NOMINAL)
    delta = g.vf_offset(0.1, 0.3, 1.0)
    alos, vfalos = ly.junctions(res, 0), ly.junctions(res, 1)
    assert len(vfalos) == 2 and vfalos["kappa_after"].tolist() == [0.1, 0.0]
    np.testing.assert_allclose(vfalos["d_e_v"], [-delta, delta], atol=0.01)
    np.testing.assert_allclose(np.abs(vfalos["d_y_e"]), 0.0, atol=0.01)   # y_e is continuous
    np.testing.assert_allclose(np.abs(alos["d_e_v"]), 0.0, atol=0.01)      # ALOS: no jump
    # the heading command steps by about atan(delta / Delta) towards the inside of the turn
    assert vfalos["d_psi_d"].iloc[0] == pytest.approx(math.atan(delta / 5.0), rel=0.1)


def test_the_paper_rate_has_no_beta_tilde_term_so_it_is_only_semi_definite():
    """V' = 0 on the whole line e_v = 0 whatever beta_tilde: negative semi-definite."""
    for bt in (0.0, 0.1, -0.3):
        assert ly.nominal_rate(0.0, 1.5, 5.0) == 0.0
        assert ly.exact_rate(0.0, bt, 1.5, 5.0) == 0.0
    # the exact rate reduces to the theorem's at beta_tilde = 0 and differs from it elsewhere
    e = np.linspace(-20, 20, 41)
    np.testing.assert_allclose(ly.exact_rate(e, 0.0, 1.5, 5.0), ly.nominal_rate(e, 1.5, 5.0),
                               rtol=1e-14, atol=1e-14)
    assert ly.exact_rate(1.0, 0.3, 1.5, 5.0) > ly.nominal_rate(1.0, 1.5, 5.0)


def test_exact_rate_is_the_derivative_of_v_along_the_exact_nominal_system():
    U, delta, gamma = 1.5, 5.0, 0.01

    def f(t, x):
        e, bt = x
        return [U * math.sin(bt - math.atan(e / delta)),
                -gamma * delta * e / math.sqrt(delta ** 2 + e ** 2)]

    t = np.linspace(0.0, 40.0, 40001)
    sol = solve_ivp(f, (0.0, 40.0), [-0.002, 0.3], t_eval=t, rtol=1e-12, atol=1e-14)
    e, bt = sol.y
    dV = np.gradient(ly.lyapunov_value(e, bt, U, gamma), t, edge_order=2)
    np.testing.assert_allclose(dV[5:-5], ly.exact_rate(e, bt, U, delta)[5:-5], rtol=1e-4,
                               atol=1e-7)
    # it starts inside the band of positive V' (e_v = -2 mm, beta_tilde = 0.3 rad): V rises
    assert ly.exact_rate(-0.002, 0.3, U, delta) > 0 and dV[1] > 0 and dV[1000] < 0


@pytest.mark.parametrize("bt", [0.05, 0.1, 0.3, -0.3, 1.0])
def test_sign_indefinite_band_is_the_closed_form(bt):
    delta = 5.0
    w = ly.sign_indefinite_width(bt, delta)
    if abs(bt) <= 0.3:                       # ~ Delta |b|^3 / 6 (1 + 0.45 b^2 + ...)
        assert 0.4 * bt ** 2 < w / (delta * abs(bt) ** 3 / 6) - 1 < 0.5 * bt ** 2
    s = -np.sign(bt)
    assert ly.exact_rate(s * 0.5 * w, bt, 1.5, delta) > 0            # inside: V' > 0
    assert ly.exact_rate(s * 1.01 * w, bt, 1.5, delta) < 0           # beyond: V' < 0
    assert ly.exact_rate(-s * 0.5 * w, bt, 1.5, delta) < 0           # other side: V' < 0


def test_sign_indefinite_band_is_millimetres_to_two_centimetres_at_delta_5():
    w = ly.sign_indefinite_width(np.array([0.1, 0.3]), 5.0)
    assert 0.8e-3 < w[0] < 0.9e-3 and 0.023 < w[1] < 0.024
    with pytest.raises(ValueError, match="beta_tilde"):
        ly.sign_indefinite_width(2.0, 5.0)


def test_holdout_envelope_can_fail():
    t = np.linspace(0.0, 200.0, 2001)
    V = 50.0 * np.exp(-0.1 * t)
    env, worst = ly.holdout_envelope(t, V)
    assert env.rate == pytest.approx(0.1, rel=1e-9) and worst == pytest.approx(1.0, rel=1e-9)
    slower = 50.0 * np.exp(-0.1 * np.minimum(t, 100.0) - 0.05 * np.maximum(t - 100.0, 0.0))
    _, worst = ly.holdout_envelope(t, slower)                       # the decay slows later
    assert worst > 10.0
    with pytest.raises(ValueError, match="split"):
        ly.holdout_envelope(t, V, split=1.0)


def test_envelope_of_the_first_half_bounds_the_second_on_the_nominal_system():
    res = ul.simulate(ul.vessels.Kinematic(), LINE, g.VFALOS(delta=5.0, gamma=0.01),
                      duration=300.0, initial=dict(y=np.array([3.0, 30.0])), **NOMINAL)
    tr = ly.lyapunov_trace(res)
    slow = ly.linearized_poles(1.5, 5.0, 0.01)[0].real
    for i in range(2):
        env, worst = ly.holdout_envelope(tr.t[i], tr.V[i])
        assert worst <= 1.0
        assert env.rate == pytest.approx(-2 * slow, rel=0.03)


def test_largest_increase_from_a_level_and_part_increases():
    t = np.arange(6.0)
    V = np.array([[4.0, 2.0, 3.0, 1e-9, 1.0, 0.5]])
    inc = ly.largest_increase(t, V, min_level=1.5)
    assert inc.relative[0] == pytest.approx(0.5) and (inc.t_from[0], inc.t_to[0]) == (1.0, 2.0)
    assert ly.largest_increase(t, V, min_level=5.0).relative[0] == 0.0   # no admissible start
    with pytest.raises(ValueError, match="min_level"):
        ly.largest_increase(t, V, min_level=np.ones(3))
    res = ul.simulate(ul.vessels.Otter(), ul.paths.Circle(center=(0, 0), radius=20.0),
                      g.VFALOS(delta=5.0, gamma=0.01), duration=120.0, speed=1.5,
                      current=ul.Current(speed=0.3, direction=0.5),
                      initial=dict(x=30.0, y=0.0, psi=-math.pi / 2, u=1.5))
    for how in ("instantaneous", "final"):
        tr = ly.lyapunov_trace(res, beta=how, U=how)
        parts = ly.part_increases(tr, min_level=0.5).set_index("part")
        # each part's rise starts from at least 0.5 m^2 and is the rise of that part
        for part in ("e_term", "beta_term"):
            r = parts.loc[part]
            assert r["level"] >= 0.5
            X = getattr(tr, part)[0]
            k1, k2 = (int(np.flatnonzero(tr.t[0] == r[c])[0]) for c in ("t_from", "t_to"))
            assert X[k2] - X[k1] == pytest.approx(r["absolute"])
            assert r["relative"] == pytest.approx(r["absolute"] / X[k1])
    e_i = ly.part_increases(ly.lyapunov_trace(res), min_level=0.5).set_index("part").loc["e_term"]
    e_f = ly.part_increases(ly.lyapunov_trace(res, beta="final"), min_level=0.5).set_index(
        "part").loc["e_term"]
    assert e_i["relative"] == e_f["relative"]              # the cross-track part is beta-free
