"""Adaptation against integral action (usvlos.paper.adaptation): the gains by principle, the
linearised view against simulation, and the experiment tables."""

import math

import numpy as np
import pandas as pd
import pytest

import usvlos as ul
from usvlos import lyapunov as ly
from usvlos.paper import adaptation as ad


def test_critical_gain_gives_the_double_pole_and_sigma_the_same_linear_gain():
    gamma, sigma = ad.design_gains(1.0, speed=1.5, delta=5.0)
    p = ly.linearized_poles(1.5, 5.0, gamma)
    np.testing.assert_allclose(p, [-0.15, -0.15], atol=1e-6)          # s^2 + 0.3 s + 0.0225
    assert sigma * 1.5 / 25.0 == pytest.approx(gamma, rel=1e-15)
    g2, s2 = ad.design_gains(np.array([1.0, 0.5]))
    np.testing.assert_allclose(g2, [0.015, 0.06])
    np.testing.assert_allclose(s2, [0.25, 1.0])
    with pytest.raises(ValueError, match="zeta"):
        ad.design_gains(0.0)


def test_the_laws_linearise_to_one_controller_at_zero_offset_and_vfilos_weakens_with_it():
    gamma, sigma = ad.design_gains(1.0)
    A0 = ad.controller_tf("vfalos", gamma)
    I0 = ad.controller_tf("vfilos", sigma)
    for w in (0.01, 0.1, 1.0):
        assert abs(A0(1j * w) - I0(1j * w)) < 1e-12 * abs(A0(1j * w))
    b = math.radians(30.0)
    A30 = ad.controller_tf("vfalos", gamma, heading_offset=b)
    I30 = ad.controller_tf("vfilos", sigma, heading_offset=b)
    assert A30(0.1j) == A0(0.1j)                                      # adaptation: no change
    assert I30.num[0][0][0] == pytest.approx(math.cos(b) ** 2 / 5.0)   # proportional: cos^2
    assert I30.num[0][0][1] == pytest.approx(gamma * math.cos(b) ** 3)  # integral: cos^3
    with pytest.raises(ValueError, match="law"):
        ad.controller_tf("ilos", 0.1)


def test_vfilos_tangent_slope_matches_a_finite_difference_of_the_law():
    """Kp = cos^2(beta_w) / Delta is the slope of the VFILOS heading at its equilibrium."""
    delta, sigma, b = 5.0, 0.25, math.radians(25.0)
    y_int = delta * math.tan(b) / sigma
    h = 1e-6
    slope = -(ul.guidance.vfilos_heading(0.0, h, 0.0, y_int, delta, sigma, 0.3, 1.0)
              - ul.guidance.vfilos_heading(0.0, -h, 0.0, y_int, delta, sigma, 0.3, 1.0)) / (2 * h)
    assert slope == pytest.approx(math.cos(b) ** 2 / delta, rel=1e-6)
    rate = ul.guidance.vfilos_rate(h, 0.0, y_int, 1.5, delta, sigma, 0.3, 1.0) / h
    assert rate == pytest.approx(1.5 * math.cos(b) / delta, rel=1e-5)


@pytest.mark.parametrize("mean", [0.0, 0.9])
def test_operating_point_matches_the_otters_steady_state(mean):
    otter = ul.vessels.Otter()
    op = ad.operating_point(otter, cross_current=mean)
    res = ul.simulate(otter, ul.paths.Line((0, 0), (2000, 0)), ad.make_laws(1.0)["vfalos"],
                      duration=300.0, current=ul.Current(speed=mean, direction=math.pi / 2),
                      initial=dict(u=1.5), columns=["psi", "u", "v", "y_e"])
    d = res.run(0).iloc[-1]
    assert abs(d["y_e"]) < 1e-3
    # the hull sways a little through the water: the offset is within 0.5 deg of the model
    assert -d["psi"] == pytest.approx(op["heading_offset"], abs=math.radians(0.5))
    assert math.hypot(d["u"], d["v"]) == pytest.approx(op["ground_speed"], rel=0.01)
    with pytest.raises(ValueError, match="cross_current"):
        ad.operating_point(ul.vessels.Kinematic(), cross_current=1.6)


def test_disturbance_tf_predicts_the_kinematic_response():
    """Perfect heading: y_e / v_c = s / (s^2 + (U/Delta) s + U gamma) exactly (linear regime)."""
    laws = ad.make_laws(np.array([1.0, 0.5]))
    sim = ad.sinusoid_response(ul.vessels.Kinematic(), laws, [0.05, 0.2], 0.02, periods=3,
                               settle=200.0, dt=0.02)
    gains = {"vfalos": ad.design_gains(np.array([1.0, 0.5]))[0],
             "vfilos": ad.design_gains(np.array([1.0, 0.5]))[1]}
    for r in sim.itertuples():
        G = ad.disturbance_tf(r.law, gains[r.law][r.run])
        assert r.gain == pytest.approx(abs(G(1j * r.omega)), rel=0.01)
    g = ad.design_gains(1.0)[0]
    w = 0.05
    assert abs(ad.disturbance_tf("vfalos", g)(1j * w)) == pytest.approx(
        abs(1j * w / ((1j * w) ** 2 + 0.3j * w + 1.5 * g)), rel=1e-9)


def test_step_change_table_and_compare():
    tab, res = ad.step_change(ul.vessels.Kinematic(), speeds_after=[0.3], zetas=[1.0, 0.5],
                              duration=400.0)
    assert len(tab) == 4 and set(tab["law"]) == {"vfalos", "vfilos"}
    assert np.all(tab["rms_ye"] > 0.05) and np.all(tab["max_abs_ye"] < 2.0)
    cmp = ad.compare(tab)
    assert len(cmp) == 2
    np.testing.assert_allclose(cmp["ratio"], cmp["rms_A"] / cmp["rms_I"])
    # equal linearised gain: within 6 % after a moderate step on the nominal system
    assert np.all(np.abs(cmp["ratio"] - 1) < 0.06)
    with pytest.raises(ValueError, match="VFILOS rows"):
        ad.compare(tab.iloc[:3])


def test_strong_current_limits_and_bad_input():
    grid, lim = ad.strong_current(ul.vessels.Kinematic(), [0.0, 1.0, 1.6], directions=[math.pi / 2],
                                  zetas=[1.0], duration=300.0, t_from=200.0)
    # no heading holds the line in a cross-current faster than the speed through the water
    assert lim["v_follow"].tolist() == [1.0, 1.0] and lim["v_fail"].tolist() == [1.6, 1.6]
    assert not grid.loc[grid["speed"] == 1.6, "follows"].any()
    with pytest.raises(ValueError, match="speeds"):
        ad.strong_current(ul.vessels.Kinematic(), [0.5, 0.2])


def test_the_default_projection_bound_leaves_a_steady_offset():
    """VFALOS with beta_max = 20 deg in a cross-current that needs 30 deg: e = Delta tan(10 deg)."""
    kin = ul.vessels.Kinematic()
    c = 1.5 * math.sin(math.radians(30.0))
    grid, _ = ad.strong_current(kin, [c], directions=[math.pi / 2], zetas=[1.0], duration=300.0,
                                t_from=200.0, beta_max=math.radians(20.0))
    a = grid[grid["law"] == "vfalos"].iloc[0]
    assert a["max_abs_ye"] == pytest.approx(5.0 * math.tan(math.radians(10.0)), rel=0.02)
    assert grid[grid["law"] == "vfilos"].iloc[0]["max_abs_ye"] < 0.01


def test_figures_draw():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    gamma, sigma = ad.design_gains(1.0)
    fig = ad.bode_figure({"perfect heading": {"VFALOS": ad.disturbance_tf("vfalos", gamma),
                                              "VFILOS": ad.disturbance_tf("vfilos", sigma)}},
                         checks={"perfect heading": pd.DataFrame(
                             {"law": ["vfalos"], "omega": [0.1], "gain": [1.0]})},
                         title_format="{}")
    assert fig.axes[0].get_title() == "perfect heading" and len(fig.axes[0].lines) == 4
    plt.close(fig)
    _, res = ad.step_change(ul.vessels.Kinematic(), speeds_after=[0.3], zetas=[1.0], duration=300.0)
    fig = ad.regimes_figure([res[0.3]], [0], ["step"])
    assert len(fig.axes[0].lines) == 2
    plt.close(fig)
    grid, _ = ad.strong_current(ul.vessels.Kinematic(), [0.0, 0.5], zetas=[1.0], duration=300.0,
                                t_from=200.0)
    fig = ad.strong_current_figure(grid)
    assert len(fig.axes) == 2
    # no floor: the values are drawn as they are (0 m in no current), on a symlog axis
    ax = fig.axes[0]
    assert ax.get_yscale() == "symlog"
    drawn = np.sort(np.concatenate([ln.get_ydata() for ln in ax.lines if ln.get_marker() != "None"]))
    d0 = grid[grid["direction_deg"] == grid["direction_deg"].iloc[0]]
    np.testing.assert_array_equal(drawn, np.sort(d0["max_abs_ye"].to_numpy()))
    assert drawn.min() < 1e-3                    # below the old unmarked 1e-3 floor
    plt.close(fig)


def test_linear_view_agrees_with_simulation_on_the_otter():
    """The Bode prediction against the simulated amplitude: 2 % at 0.01 rad/s, 8 % at 0.1."""
    curves, checks, ops = ad.linear_view(omegas=(0.01, 0.1))
    assert set(curves) == set(ad.LINEAR_POINTS) and len(curves["zero crab angle"]) == 4
    for name, sim in checks.items():
        err = sim["error"].abs()
        assert err[sim["omega"] == 0.01].max() < 0.02 and err.max() < 0.08, name
    op = ops["0.9 m/s cross-current"]
    assert op["input_gain"] == pytest.approx(0.640, abs=0.001)
    # the simulated VFILOS / VFALOS ratio is the integral-gain ratio U / (U_g cos^3 beta_w)
    s9 = checks["0.9 m/s cross-current"]
    a = s9[(s9.law == "vfalos") & (s9.omega == 0.01)]["gain"].to_numpy()
    i = s9[(s9.law == "vfilos") & (s9.omega == 0.01)]["gain"].to_numpy()
    expected = 1.5 / (op["ground_speed"] * math.cos(op["heading_offset"]) ** 3)
    np.testing.assert_allclose(i / a, expected, rtol=0.01)


def test_default_figures_draw():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = ad.regimes_figure(*ad.default_regimes())
    assert len(fig.axes) == 3 and all(len(ax.lines) == 2 for ax in fig.axes)
    plt.close(fig)
    fig = ad.strong_current_figure(ad.strong_current(ul.vessels.Otter(), ad.STRONG_SPEEDS)[0])
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) == 5        # 4 curves and the threshold
    plt.close(fig)


def test_bad_inputs_name_the_parameter():
    kin = ul.vessels.Kinematic()
    laws = ad.make_laws(1.0)
    with pytest.raises(ValueError, match="amplitude"):
        ad.sinusoid_response(kin, laws, [0.1], 0.0)
    with pytest.raises(ValueError, match="periods"):
        ad.sinusoid_response(kin, laws, [0.1], 0.1, periods=2.5)
    with pytest.raises(ValueError, match="omegas"):
        ad.sinusoid_response(kin, laws, [-0.1], 0.1)
    with pytest.raises(ValueError, match="turns"):
        ad.rotating_current(kin, turns=1.0)
    with pytest.raises(ValueError, match="laps"):
        ad.circles(kin, laps=1)
    with pytest.raises(ValueError, match="radii"):
        ad.circles(kin, radii=[-5.0])
    with pytest.raises(ValueError, match="plant_gain"):
        ad.disturbance_tf("vfalos", 0.01, plant_gain=0.0)
    with pytest.raises(ValueError, match="vessel"):
        ad.operating_point("otter")
