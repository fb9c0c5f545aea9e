"""Closed-loop behaviour: convergence, offsets, reductions, mirrors, batch = one by one."""

import math

import numpy as np
import pytest

import usvlos as ul
from usvlos import guidance as g

LINE = ul.paths.Line((0.0, 0.0), (2000.0, 0.0))


def _tail(res, t0, col="y_e", run=0):
    d = res.run(run)
    return d[d["t"] >= t0][col].to_numpy()


def test_alos_removes_the_current_offset_and_los_keeps_it(otter, current30):
    kw = dict(duration=500.0, dt=0.05, speed=1.5, current=current30, initial=dict(y=10.0))
    alos = ul.simulate(otter, LINE, g.ALOS(delta=5.0, gamma=0.002), **kw)
    assert np.mean(np.abs(_tail(alos, 400.0))) < 0.1
    los = ul.simulate(otter, LINE, g.LOS(delta=5.0), **kw)
    d = los.run(0)
    d = d[d["t"] >= 400.0]
    # steady state: course along the path, so psi + crab = gamma_p and y_e = Delta tan(crab)
    crab = np.arctan2(d["v"], d["u"])
    np.testing.assert_allclose(d["y_e"], 5.0 * np.tan(crab), rtol=0.01)
    # the cross-current (0.3 sin 30 deg = 0.15 m/s) pushes it to starboard by about
    # Delta * 0.15 / 1.5 = 0.5 m
    assert d["y_e"].mean() == pytest.approx(0.5, rel=0.25)
    assert d["y_e"].std() < 0.01


def test_vfalos_equals_alos_exactly_on_a_straight_line(otter, current30):
    kw = dict(duration=200.0, speed=1.5, current=current30, initial=dict(y=-15.0, psi=0.5))
    a = ul.simulate(otter, LINE, g.ALOS(delta=5.0, gamma=0.002), **kw).df
    b = ul.simulate(otter, LINE, g.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0), **kw).df
    for c in ("x", "y", "psi", "y_e", "psi_d", "beta_hat", "n1", "n2"):
        np.testing.assert_array_equal(a[c].to_numpy(), b[c].to_numpy())


def test_vfalos_run_follows_paper_eq_16_17_on_a_ccw_circle(otter):
    """Rebuild psi_d from the logged positions with the paper's formula (CCW circle)."""
    r, law = 12.0, g.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    path = ul.paths.Circle(center=(0.0, 0.0), radius=r, clockwise=False)
    d = ul.simulate(otter, path, law, duration=120.0, speed=1.5,
                    initial=dict(x=20.0, y=0.0, psi=-math.pi / 2)).df
    dist = np.hypot(d["x"], d["y"])
    gamma_c = np.arctan2(d["y"], d["x"])
    r_v = g.vf_radius(r, law.k, law.r_min)
    paper = gamma_c - np.pi / 2 - d["beta_hat"] - np.arctan((dist - r_v) / law.delta)
    np.testing.assert_allclose(ul.ssa(d["psi_d"] - paper), 0.0, atol=1e-9)
    # and beta_hat integrates paper eq. 17 (explicit Euler at the 10 Hz guidance rate)
    rate = law.gamma * law.delta * (dist - r_v) / np.sqrt(law.delta ** 2 + (dist - r_v) ** 2)
    np.testing.assert_allclose(np.diff(d["beta_hat"]), 0.1 * rate[:-1], atol=1e-12)


def test_clockwise_and_counter_clockwise_circles_mirror(otter):
    law = g.VFALOS()
    kw = dict(duration=150.0, speed=1.5)
    cw = ul.simulate(otter, ul.paths.Circle(center=(0, 0), radius=15.0, clockwise=True), law,
                     initial=dict(x=25.0, y=3.0, psi=1.2), **kw).df
    ccw = ul.simulate(otter, ul.paths.Circle(center=(0, 0), radius=15.0, clockwise=False), law,
                      initial=dict(x=25.0, y=-3.0, psi=-1.2), **kw).df
    for c, sign in (("x", 1), ("y", -1), ("psi", -1), ("u", 1), ("v", -1), ("r", -1),
                    ("y_e", -1), ("kappa", -1), ("beta_hat", -1), ("psi_d", -1)):
        np.testing.assert_allclose(cw[c], sign * ccw[c], atol=1e-9, err_msg=c)
    np.testing.assert_allclose(cw["n1"], ccw["n2"], atol=1e-9)


@pytest.mark.parametrize("direction", ["clockwise", "counter-clockwise"])
def test_kinematic_vfalos_settles_at_r_v(direction):
    r = 10.0
    cw = direction == "clockwise"
    path = ul.paths.Circle(center=(0, 0), radius=r, clockwise=cw)
    law = g.VFALOS(delta=5.0, gamma=0.01, k=0.3, r_min=1.0)
    d = ul.simulate(ul.vessels.Kinematic(), path, law, duration=400.0, dt=0.01,
                    guidance_rate=100.0, speed=1.5,
                    initial=dict(x=15.0, psi=math.pi / 2 if cw else -math.pi / 2)).df
    dist = np.hypot(d["x"], d["y"]).to_numpy()[-2000:]
    r_v = g.vf_radius(r, 0.3, 1.0)
    assert np.max(np.abs(dist - r_v)) < 1e-3                    # d = r_v ...
    assert abs(np.mean(dist) - r) > 0.2                         # ... not d = r (0.205 m inside)


LAWS = [g.LOS(), g.ILOS(), g.ALOS(), g.TLOS(), g.VFILOS(), g.VFALOS(), g.Nelson()]


@pytest.mark.parametrize("law", LAWS, ids=lambda law: law.name)
def test_every_law_converges_from_200_m_away_heading_away(otter, law):
    res = ul.simulate(otter, LINE, law, duration=900.0, speed=1.5,
                      initial=dict(y=200.0, psi=math.pi / 2, u=1.5))
    ye = _tail(res, 800.0)
    assert np.max(np.abs(ye)) < 0.05
    assert res.run(0)["y_e"].iloc[0] == pytest.approx(200.0)


def test_batch_equals_runs_one_by_one(otter, current30):
    path = ul.paths.Waypoints([(0, 0), (60, 0), (60, 60), (0, 60)], turn_radius=8.0)
    ks = np.array([0.1, 0.3, 1.0])
    ys = np.array([5.0, -5.0, 0.0])
    noise = ul.SensorNoise(position_std=0.3, heading_std=0.01)
    dist = ul.Disturbance(std=(5.0, 5.0, 2.0))
    kw = dict(duration=120.0, speed=1.5, current=current30, noise=noise, disturbance=dist,
              seed=np.array([1, 2, 3]))
    batch = ul.simulate(otter, path, g.VFALOS(k=ks), initial=dict(y=ys), **kw)
    assert batch.df["run"].nunique() == 3
    for i in range(3):
        one = ul.simulate(otter, path, g.VFALOS(k=ks[i]), initial=dict(y=ys[i]),
                          **{**kw, "seed": int(kw["seed"][i])})
        a, b = batch.run(i), one.run(0)
        assert len(a) == len(b)
        np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), atol=1e-9, rtol=0)
    m = batch.metrics()
    assert list(m["run"]) == [0, 1, 2] and list(m["k"]) == list(ks)


def test_a_run_does_not_depend_on_its_block(otter, current30):
    # the loop advances BLOCK runs side by side with a vectorised RK4 step: a run gives the
    # same bits wherever it sits (vector body, remainder lanes, a later block) and whatever
    # its neighbours do (runs that reach the end of the path early leave idle lanes)
    from usvlos._engine import BLOCK
    n = BLOCK + 6
    path = ul.paths.Waypoints([(0, 0), (80, 0), (80, 80)], turn_radius=10.0)
    k = np.linspace(0.1, 1.0, n)
    y0 = np.linspace(-20.0, 20.0, n)
    kw = dict(duration=150.0, speed=1.5, current=current30)
    batch = ul.simulate(otter, path, g.VFALOS(k=k), initial=dict(y=y0), **kw)
    ends = batch.status[:, 0]
    assert (ends > 0).sum() > 2 and len(set(ends.tolist())) > 2   # runs end at other steps
    for i in (0, 5, 17, BLOCK - 1, BLOCK, n - 1):
        one = ul.simulate(otter, path, g.VFALOS(k=k[i]), initial=dict(y=y0[i]), **kw)
        np.testing.assert_array_equal(batch.run(i).to_numpy(), one.run(0).to_numpy())


def test_same_seed_same_numbers_other_seed_other_numbers(otter):
    kw = dict(duration=60.0, speed=1.5, noise=ul.SensorNoise(0.5, 0.02),
              current=ul.Current(0.2, 1.0, speed_std=0.05, direction_std=0.2))
    a = ul.simulate(otter, LINE, g.ALOS(), seed=4, **kw).df
    b = ul.simulate(otter, LINE, g.ALOS(), seed=4, **kw).df
    c = ul.simulate(otter, LINE, g.ALOS(), seed=5, **kw).df
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())
    assert np.max(np.abs(a["y"] - c["y"])) > 1e-3


def test_run_stops_at_the_end_of_an_open_path(otter):
    path = ul.paths.Line((0, 0), (50, 0))
    res = ul.simulate(otter, path, g.LOS(), duration=200.0, speed=1.5, initial=dict(u=1.5))
    t_end = res.end_time[0]
    assert 30.0 < t_end < 40.0                            # 50 m at about 1.5 m/s
    assert res.df["t"].iloc[-1] == pytest.approx(t_end)
    assert res.df["s"].iloc[-1] == pytest.approx(50.0)
    assert res.metrics()["time_to_complete"][0] == pytest.approx(t_end)


def test_guidance_is_sampled_at_its_rate_and_held(otter):
    res = ul.simulate(otter, LINE, g.LOS(), duration=5.0, dt=0.01, guidance_rate=10.0,
                      log_rate=100.0, initial=dict(y=3.0))
    psi_d = res.run(0)["psi_d"].to_numpy()
    changes = np.flatnonzero(np.diff(psi_d) != 0) + 1
    assert np.all(changes % 10 == 0)                      # new values only every 10 steps


def test_paper_speed_law_slows_down_off_the_path(otter):
    sl = g.SpeedLaw(u_max=1.0, u_min=0.5, y_max=10.0, chi_max=math.pi / 2)
    d = ul.simulate(otter, LINE, g.LOS(), duration=200.0, speed=sl,
                    initial=dict(y=8.0, u=1.0)).df
    assert d["U_d"].iloc[0] == pytest.approx(0.5)             # far off and turning: minimum
    assert d["U_d"].iloc[-1] == pytest.approx(1.5, abs=0.02)  # on the path: U_max + U_min
    assert d["u"].iloc[-1] == pytest.approx(1.5, abs=0.05)


def test_non_finite_state_stops_with_an_error_and_keeps_the_result(otter):
    """Run 1 sits in an absurd current and overflows (cross-flow drag ~ v^2); run 0 is fine.
    (An absurd initial state is refused up front; the environment is the user's choice.)"""
    cur = ul.Current(speed=np.array([0.0, 1e160]), direction=np.pi / 2)
    with pytest.raises(ul.SimulationError, match=r"run 1 became non-finite at t = 0.0") as e:
        ul.simulate(otter, LINE, g.LOS(), duration=30.0, current=cur)
    res = e.value.result
    assert res.status[0, 1] == -1 and res.status[1, 1] >= 1
    assert res.run(0)["t"].iloc[-1] == pytest.approx(30.0)      # the healthy run is complete
    first = res.run(1)
    assert len(first) >= 1 and first["v"].iloc[0] == 0.0        # what was computed is kept


@pytest.mark.parametrize("kw, name", [
    (dict(dt=0.0), "dt"), (dict(dt=-0.1), "dt"), (dict(dt=float("nan")), "dt"),
    (dict(duration=0.0), "duration"), (dict(dt=0.03), "guidance_rate"),
    (dict(speed=-1.0), "speed"), (dict(initial=dict(x=float("nan"))), "initial"),
    (dict(initial=dict(z=1.0)), "initial"), (dict(initial=dict(n1=500.0)), "n1"),
    (dict(seed=-3), "seed"), (dict(log_rate=3.0), "log_rate"),
    (dict(initial=dict(y=np.zeros(3)), speed=np.ones(2)), "different lengths"),
])
def test_bad_simulation_input_is_refused(otter, kw, name):
    with pytest.raises(ValueError, match=name):
        ul.simulate(otter, LINE, g.LOS(), **{**dict(duration=10.0), **kw})


def test_scenario_is_the_same_as_keywords(otter, current30):
    sc = ul.Scenario(vessel=otter, path=LINE, duration=50.0, current=current30,
                     initial=dict(y=4.0))
    a = ul.simulate(sc, g.VFALOS()).df
    b = ul.simulate(otter, LINE, g.VFALOS(), duration=50.0, current=current30,
                    initial=dict(y=4.0)).df
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())


def test_explicit_scenario_keywords_default_to_the_scenario(otter, current30):
    """``duration``, ``dt``, ``speed``, ``current``, ``initial``, ``seed`` are simulate's own
    keywords: with a vessel a keyword not given is the Scenario field's default (the one the
    docstring states), with a scenario it is the scenario's, and a keyword given overrides
    the scenario even when it equals the field's default."""
    import dataclasses
    import inspect
    fields = {f.name: f for f in dataclasses.fields(ul.Scenario)}
    sig = inspect.signature(ul.simulate).parameters
    doc = ul.simulate.__doc__
    for name, stated in (("duration", "300.0"), ("dt", "0.05"), ("speed", "1.5"),
                         ("seed", "0")):
        assert sig[name].kind is inspect.Parameter.KEYWORD_ONLY
        assert repr(fields[name].default) == stated
        assert f"{name} : " in doc and f"default {stated}" in doc.split(f"{name} : ", 1)[1]
    assert fields["current"].default is None and fields["initial"].default_factory is dict
    sc = ul.Scenario(vessel=otter, path=LINE, duration=20.0, current=current30,
                     initial=dict(y=4.0), seed=3)
    kept = ul.simulate(sc, g.LOS())
    assert kept.df["t"].iloc[-1] == pytest.approx(20.0, abs=1e-9)
    assert kept.df["y_e"].iloc[0] == pytest.approx(4.0, abs=1e-9)
    over = ul.simulate(sc, g.LOS(), duration=10.0, initial={}, current=None)
    assert over.df["t"].iloc[-1] == pytest.approx(10.0, abs=1e-9)
    assert over.df["y_e"].iloc[0] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="duration"):
        ul.simulate(sc, g.LOS(), duration=-1.0)


def test_time_varying_current_table_is_followed(otter):
    cur = ul.Current.from_table([0.0, 100.0, 200.0], [0.0, 0.5, 0.5], [math.pi / 2] * 3)
    res = ul.simulate(otter, LINE, g.LOS(delta=5.0), duration=200.0, current=cur)
    d = res.run(0)
    # the cross-current builds up: LOS's offset grows with it
    early = d[d["t"] < 20]["y_e"].abs().mean()
    late = d[d["t"] > 150]["y_e"].mean()
    assert early < 0.2 and late == pytest.approx(5.0 * np.tan(np.arcsin(0.5 / 1.5)) * 1.0,
                                                 rel=0.3)


def test_mss_waypoint_case_matches_the_published_figures():
    """docs/theory.md section 6: MSS's Otter waypoint case, mean |y_e| ~ 1.4 m after 50 s, max
    ~ 4.9 m. MSS differs in details (6-DOF model, its own heading PID, leg switching at a
    circle of acceptance instead of the closest point), hence the tolerances."""
    scenario, laws = ul.load_scenario("mss_waypoints")
    res = ul.simulate(scenario, laws["alos"])
    m = res.metrics(t_start=50.0)
    assert m["mean_abs_ye"][0] == pytest.approx(1.4, rel=0.3)
    assert m["max_abs_ye"][0] == pytest.approx(4.9, rel=0.1)
    assert res.end_time[0] == pytest.approx(scenario.path.length / 1.29, rel=0.02)


def test_sharp_corner_is_turned_not_sailed_past(otter):
    """Past a sharp corner the projection reports the outgoing leg, so the vessel turns."""
    path = ul.paths.Waypoints([(0, 0), (100, 0), (100, -100)])
    res = ul.simulate(otter, path, g.LOS(delta=10.0), duration=200.0, initial=dict(u=1.5))
    d = res.run(0)
    assert res.end_time[0] < 160.0                          # 200 m at 1.5 m/s, plus the turn
    assert d["x"].max() < 110.0                             # it did not sail on north
