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
