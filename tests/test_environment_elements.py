"""Environment elements: a time-varying element is sampled over the run, never once at t = 0.

The runs are checked against a plain computation: from each logged row (every guidance
update), two RK4 steps of the vessel's own derivative (``VesselModel.state_derivative``),
with the logged commands and the force of that update held, must reach the next logged row.
"""

from dataclasses import dataclass

import numpy as np
import pytest

import usvlos as ul

DT = 0.05
STATE = ["x", "y", "psi", "u", "v", "r", "n1", "n2"]


def _replay_error(res, force_at):
    """Largest difference between each logged row's successor and two plain RK4 steps from
    it, with the row's commands and the body force ``force_at(t, psi)`` of the row held."""
    vessel = res.scenario.vessel
    df = res.df
    states = df[STATE].to_numpy()
    cmds = df[["n1_cmd", "n2_cmd"]].to_numpy()
    t = df["t"].to_numpy()
    worst = 0.0
    for r in range(len(df) - 1):
        s = states[r].copy()
        for _ in range(2):
            def f(x, t_row=t[r], cmd=cmds[r]):
                return vessel.state_derivative(x, cmd, (0.0, 0.0), force_at(t_row, x[2]))
            k1 = f(s)
            k2 = f(s + 0.5 * DT * k1)
            k3 = f(s + 0.5 * DT * k2)
            k4 = f(s + DT * k3)
            s = s + DT / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        worst = max(worst, float(np.max(np.abs(s - states[r + 1]))))
    return worst


def _run(**env):
    return ul.simulate(ul.vessels.Otter(), ul.paths.Line((0.0, 0.0), (300.0, 0.0)),
                       ul.guidance.LOS(), duration=20.0, dt=DT, speed=1.5,
                       initial=dict(y=5.0), **env)


AMPLITUDE, PERIOD = 40.0, 6.0          # N, s: a sway force of 40 N swinging every 6 s


def _periodic(t):
    return np.array([0.0, AMPLITUDE * np.cos(2.0 * np.pi * t / PERIOD), 0.0])


@dataclass(frozen=True, eq=False)
class PeriodicSway(ul.Disturbance):
    """A deterministic periodic sway force (no random part: every ``std`` is zero)."""

    @property
    def varies_in_time(self):
        return True

    def sample(self, seeds, times, n):
        table = np.stack([_periodic(t) for t in times])
        return np.broadcast_to(table, (n,) + table.shape).copy()


@dataclass(frozen=True, eq=False)
class UndeclaredPeriodicSway(ul.Disturbance):
    """The same force in a subclass that does not say it varies (``std`` all zero)."""

    def sample(self, seeds, times, n):
        return PeriodicSway().sample(seeds, times, n)


def test_a_deterministic_periodic_force_acts_over_the_whole_run():
    varying = _run(disturbance=PeriodicSway())
    frozen = _run(disturbance=ul.Disturbance(mean=tuple(_periodic(0.0))))
    # the run follows the periodic force at every guidance update (plain RK4, last bits)
    assert _replay_error(varying, lambda t, psi: _periodic(t)) < 1e-9
    # ... and not its value at t = 0, which pushes one way all along: the tracks part by
    # metres (a constant 40 N sway force against a swinging one of zero mean)
    assert _replay_error(varying, lambda t, psi: _periodic(0.0)) > 1e-3
    gap = np.abs(varying.df["y"].to_numpy() - frozen.df["y"].to_numpy())
    assert gap.max() > 0.5


def test_an_element_that_varies_without_saying_so_is_refused():
    with pytest.raises(ValueError, match="varies_in_time") as e:
        _run(disturbance=UndeclaredPeriodicSway())
    assert "t = 0.1 s" in str(e.value)     # the first guidance update after t = 0 (10 Hz)


def test_the_builtins_say_whether_they_vary_in_time():
    assert not ul.Current(0.3, 0.5).varies_in_time
    assert ul.Current(0.3, 0.5, speed_std=0.1).varies_in_time
    assert ul.Current.from_table([0.0, 10.0], [0.0, 0.2], [0.0, 0.0]).varies_in_time
    assert not ul.Disturbance(mean=(5.0, 0.0, 0.0)).varies_in_time
    assert ul.Disturbance(std=(0.0, 1.0, 0.0)).varies_in_time
    assert not ul.SensorNoise(heading_bias=0.1).varies_in_time
    assert ul.SensorNoise(position_std=0.2).varies_in_time


# ----------------------------------------------------------------------------------------
# A new element declared outside the package: one declaration, no edit of the loop


@dataclass(frozen=True, eq=False)
class WaveDrift(ul.environment.EnvironmentElement):
    """A steady wave-drift force in NED: ``force`` N towards ``direction`` (rad from north),
    fixed in the Earth frame whatever the boat's heading."""

    force: float = 30.0
    direction: float = np.pi / 2         # towards the east

    frame = "ned"
    varies_in_time = False

    def __post_init__(self):
        for name in ("force", "direction"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not np.isfinite(v):
                raise ValueError(f"{name}={v!r} must be a finite number")
        if self.force < 0:
            raise ValueError(f"force={self.force!r} must be a force >= 0 N")

    def table(self, times, rng):
        return np.array([self.force * np.cos(self.direction),
                         self.force * np.sin(self.direction), 0.0])


def _ned_to_body(force):
    def at(t, psi):
        c, s = np.cos(psi), np.sin(psi)
        return np.array([c * force[0] + s * force[1], -s * force[0] + c * force[1], force[2]])
    return at


def test_a_ned_force_declared_outside_the_package_is_rotated_at_each_rk4_stage():
    drift = WaveDrift()
    res = _run(environment=(drift,))
    # two plain RK4 steps per logged row, the NED force rotated with each stage's heading
    assert _replay_error(res, _ned_to_body(drift.table(None, None))) < 1e-9
    # the same force taken in body axes (sway) is another run: the rotation matters
    assert _replay_error(res, lambda t, psi: drift.table(None, None)) > 1e-4
    # the force pushes the boat east, off its north-going line, to a steady offset: LOS has
    # no integral action, so the cross-track error settles on the force's side (y_e > 0)
    late = res.df[res.df["t"] >= 15.0]
    assert late["y"].min() > 0.05
    calm = _run().df
    assert late["y"].mean() > calm[calm["t"] >= 15.0]["y"].mean() + 0.05


def test_a_ned_force_turns_with_the_scenario():
    """Rotating the path, the start and the NED force by 90 degrees rotates the track
    (a body-axis force would turn with the boat in both, a NED force only with the frame)."""
    north = ul.simulate(ul.vessels.Otter(), ul.paths.Line((0.0, 0.0), (300.0, 0.0)),
                        ul.guidance.LOS(), duration=20.0, dt=DT, speed=1.5,
                        initial=dict(y=5.0), environment=(WaveDrift(direction=np.pi / 2),))
    east = ul.simulate(ul.vessels.Otter(), ul.paths.Line((0.0, 0.0), (0.0, 300.0)),
                       ul.guidance.LOS(), duration=20.0, dt=DT, speed=1.5,
                       initial=dict(x=-5.0, psi=np.pi / 2),
                       environment=(WaveDrift(direction=np.pi),))
    a, b = north.df, east.df
    np.testing.assert_allclose(b["x"], -a["y"], atol=1e-6)
    np.testing.assert_allclose(b["y"], a["x"], atol=1e-6)
    np.testing.assert_allclose(b["y_e"], a["y_e"], atol=1e-6)


def test_a_ned_force_runs_in_a_batch_and_a_sweep():
    sc = ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0.0, 0.0), (300.0, 0.0)),
                     duration=20.0, dt=DT, speed=1.5, initial=dict(y=5.0),
                     environment=[WaveDrift(force=40.0)])
    deltas = np.array([4.0, 6.0, 8.0])
    batch = ul.simulate(sc, ul.guidance.LOS(delta=deltas), log=False).metrics()
    alone = [ul.simulate(sc, ul.guidance.LOS(delta=d), log=False).metrics() for d in deltas]
    calm = ul.simulate(sc.replace(environment=()), ul.guidance.LOS(delta=deltas),
                       log=False).metrics()
    for j in range(3):                   # a run of a batch is the run alone
        for m in ("iae", "rms_ye", "max_abs_ye"):
            assert batch[m].iloc[j] == pytest.approx(alone[j][m].iloc[0], rel=1e-12)
    # the force costs tracking accuracy (the runs settle off the line)
    assert (batch["iae"].to_numpy() > calm["iae"].to_numpy() + 0.1).all()
    table = ul.sweep(sc, ul.guidance.LOS, {"delta": deltas}, progress=False)
    np.testing.assert_allclose(table["iae"].to_numpy(), batch["iae"].to_numpy(), rtol=1e-12)


def test_the_elements_of_one_kind_add_up_and_the_builtins_are_elements():
    d = ul.Disturbance(mean=(5.0, -3.0, 1.0))
    base = _run(disturbance=d)
    same = _run(environment=[d])
    np.testing.assert_array_equal(base.df[STATE].to_numpy(), same.df[STATE].to_numpy())
    half = ul.Disturbance(mean=(2.5, -1.5, 0.5))
    twice = _run(environment=[half, half])
    np.testing.assert_allclose(twice.df[STATE].to_numpy(), base.df[STATE].to_numpy(),
                               rtol=0, atol=1e-9)


def test_an_element_s_random_numbers_come_from_its_own_stream():
    @dataclass(frozen=True, eq=False)
    class Gust(ul.environment.EnvironmentElement):
        varies_in_time = True

        def table(self, times, rng):
            return np.column_stack([rng.normal(size=times.size), np.zeros((times.size, 2))])

    times = np.arange(5) * 0.1
    a = Gust().sample(np.array([7, 7, 8]), times, 3, 3)
    assert a.shape == (3, 5, 3)
    np.testing.assert_array_equal(a[0], a[1])               # one seed, one realisation
    assert not np.array_equal(a[0], a[2])
    expected = ul.environment.run_generators(7, 3).normal(size=5)
    np.testing.assert_array_equal(a[0, :, 0], expected)
    assert not np.array_equal(Gust().sample(np.array([7]), times, 1, 4)[0, :, 0], expected)


def test_a_declaration_is_checked():
    with pytest.raises(ValueError, match="frame='sideways'"):
        @dataclass(frozen=True, eq=False)
        class Bad(ul.environment.EnvironmentElement):
            frame = "sideways"
    with pytest.raises(ValueError, match="acts_on"):
        @dataclass(frozen=True, eq=False)
        class Bad2(ul.environment.EnvironmentElement):
            acts_on = "wind"
    with pytest.raises(ValueError, match=r"environment\[0\]"):
        ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (1, 0)), environment=[3.0])
    with pytest.raises(ValueError, match="environment=.*sequence"):
        ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (1, 0)), environment=WaveDrift())

    @dataclass(frozen=True, eq=False)
    class WrongWidth(WaveDrift):
        def table(self, times, rng):
            return np.zeros(2)
    with pytest.raises(ValueError, match=r"gave shape \(2,\)"):
        _run(environment=[WrongWidth()])


# ----------------------------------------------------------------------------------------
# The contract check


@dataclass(frozen=True, eq=False)
class Swell(ul.environment.EnvironmentElement):
    """The periodic force of the first test declared as an element, in NED: 40 N swinging
    east and west every 6 s, in the Earth frame."""

    frame = "ned"
    varies_in_time = True

    def table(self, times, rng):
        return np.stack([_periodic(t) for t in times])


@pytest.mark.parametrize("element", [
    ul.Current(), ul.Current(0.3, 0.5, speed_std=0.05, direction_std=0.2, time_constant=5.0),
    ul.Current.from_table([0.0, 5.0, 10.0], [0.0, 0.4, 0.2], [0.0, 1.0, 2.0]),
    ul.Disturbance(), ul.Disturbance(std=(10.0, 10.0, 3.0), time_constant=2.0,
                                     mean=(5.0, 0.0, -1.0)),
    ul.SensorNoise(), ul.SensorNoise(position_std=0.3, heading_std=0.02, heading_bias=0.05),
    WaveDrift(), WaveDrift(force=50.0, direction=-2.0), Swell(), PeriodicSway(),
], ids=lambda e: type(e).__name__)
def test_every_builtin_and_the_test_elements_pass_the_contract_check(element):
    from usvlos.testing import check_environment

    check_environment(type(element), element=element)


def test_the_contract_check_reports_each_failure_in_one_line():
    from usvlos.testing import EnvironmentCheckError, check_environment

    @dataclass(frozen=True, eq=False)
    class Sloppy(ul.environment.EnvironmentElement):
        force: float = 10.0
        frame = "ned"
        varies_in_time = False

        def table(self, times, rng):
            return np.array([self.force, 0.0, 0.0])

    with pytest.raises(EnvironmentCheckError) as e:
        check_environment(Sloppy)
    assert e.value.failures == [
        "parameters: force=nan is accepted; a parameter must refuse what it cannot mean",
        "parameters: force='1' is accepted; a parameter must refuse what it cannot mean"]

    @dataclass(frozen=True, eq=False)
    class Unseeded(WaveDrift):
        varies_in_time = True

        def table(self, times, rng):
            return np.random.default_rng().normal(size=(times.size, 3))

    with pytest.raises(EnvironmentCheckError, match="sampling twice gives two tables"):
        check_environment(Unseeded)

    with pytest.raises(EnvironmentCheckError, match="declares itself constant in time"):
        check_environment(UndeclaredPeriodicSway)
