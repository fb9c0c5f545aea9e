"""Scenario validation (issue 11): what is refused, with which message, and what still runs."""


import math

import numpy as np
import pytest

import usvlos as ul
from usvlos.environment import Current, Disturbance, SensorNoise, run_generators
from usvlos.guidance import SpeedLaw
from usvlos.paths import Line, Waypoints
from usvlos.scenario import ENVELOPE_FACTOR, Scenario
from usvlos.vessels import Kinematic, Otter

LINE = Line((0.0, 0.0), (200.0, 0.0))
OTTER = Otter()


def sc(**kw):
    kw.setdefault("vessel", OTTER)
    kw.setdefault("path", LINE)
    kw.setdefault("duration", 30.0)
    return Scenario(**kw)


@pytest.mark.parametrize("kw, match", [
    # numbers that are not numbers
    (dict(dt="0.05"), r"dt='0.05' must be a real number, not a string"),
    (dict(dt=True), r"dt=True must be a real number, not a bool"),
    (dict(dt=[0.05]), r"dt=\[0.05\] must be a single number, not an array"),
    (dict(duration=None), r"duration=None must be a real number, not None"),
    (dict(guidance_rate=np.array([10.0, 20.0])), r"guidance_rate=.* must be a single number"),
    (dict(speed=[]), r"speed=\[\] is empty"),
    (dict(speed="1.5"), r"speed='1.5' must be a real number, not a string"),
    (dict(speed=np.ones((2, 2))), r"speed has shape \(2, 2\)"),
    (dict(initial=dict(y=[])), r"initial\['y'\]=\[\] is empty"),
    (dict(initial=dict(y=True)), r"initial\['y'\]=True must be a real number, not a bool"),
    (dict(initial=dict(y=np.zeros((2, 2)))), r"initial\['y'\] has shape \(2, 2\)"),
    (dict(initial=[("y", 1.0)]), r"initial=.* must be a dict"),
    # the time grid: nothing rounded
    (dict(duration=1.03), r"duration=1.03 s is not a whole multiple of the logging period 0.1 s "
                          r"\(2 step\(s\) of dt=0.05 s\); the nearest allowed durations are 1 s or 1.1 s"),
    (dict(duration=0.07), r"duration=0.07 s is shorter than one guidance period \(0.1 s"),
    (dict(duration=0.17), r"nearest allowed durations are 0.1 s or 0.2 s"),
    (dict(duration=30.0, log_rate=3.0), r"log_rate=3.0 Hz is not a whole number of steps"),
    (dict(duration=30.0, guidance_rate=0.01), r"duration=30.0 s is shorter than one guidance period "
                                              r"\(100 s at guidance_rate=0.01 Hz\): the run would have a "
                                              r"single guidance update"),
    (dict(duration=30.0, guidance_rate=0.02, dt=0.05, log_rate=20.0),
     r"duration=30.0 s is shorter than one guidance period \(50 s at guidance_rate=0.02 Hz\)"),
    (dict(duration=0.0), r"duration=0.0 must be > 0"),
    # the vessel's envelope
    (dict(dt=0.25, guidance_rate=4.0), r"dt=0.25 s is too large for the vessel's dynamics: .* dt <= 0.2 s"),
    (dict(dt=5.0, guidance_rate=0.2, duration=50.0), r"dt=5.0 s is too large"),
    (dict(speed=100.0), r"speed 100 m/s is above the vessel's top speed 3.0864 m/s"),
    (dict(speed=np.array([1.0, 3.5])), r"speed 3.5 m/s is above"),
    (dict(speed=SpeedLaw(u_max=3.0, u_min=0.5)), r"the speed law's peak 3.5 m/s is above"),
    (dict(initial=dict(u=50.0)), r"initial\['u'\]=50.0 m/s is outside the vessel's envelope: "
                                 r"\|u\| <= 1.5 x vessel.max_speed = 4.63 m/s"),
    (dict(initial=dict(v=np.array([0.0, -5.0]))), r"initial\['v'\]=-5.0 m/s is outside"),
    (dict(initial=dict(r=10.0)), r"initial\['r'\]=10.0 rad/s is outside .* 0.5348 rad/s"),
    (dict(initial=dict(s=250.0)), r"initial\['s'\]=250.0 must lie in \[0, path length 200\] m"),
    # seeds: integers in [0, 2**63)
    (dict(seed=2 ** 64 - 1), r"seed=18446744073709551615 must be an integer in \[0, 2\*\*63\)"),
    (dict(seed=np.uint64(2 ** 63)), r"must be an integer in \[0, 2\*\*63\)"),
    (dict(seed=-1), r"seed=-1"),
    (dict(seed=True), r"seed=True"),
    (dict(seed=1.0), r"seed=1.0"),
    (dict(seed="3"), r"seed='3'"),
    (dict(seed=[1, 2 ** 63]), r"\(got 9223372036854775808\)"),
    (dict(seed=[]), r"seed=\[\]"),
    # search window and flags
    (dict(search_window=(1, 2, 3)), r"search_window=\(1, 2, 3\) must be a pair \(back, ahead\)"),
    (dict(search_window="ab"), r"search_window='ab' must be a pair"),
    (dict(search_window=(1.0, -1.0)), r"search_window ahead=-1.0 must be > 0"),
    (dict(search_window=(1.0, True)), r"search_window ahead=True must be a real number, not a bool"),
    (dict(stop_at_end="yes"), r"stop_at_end='yes' must be True or False"),
])
def test_scenario_refuses(kw, match):
    with pytest.raises(ValueError, match=match):
        sc(**kw)


def test_what_the_rules_still_allow():
    # a multiple of the logging period; the kinematic model has no top speed and no step limit
    assert sc(duration=1.1).nsteps == 22
    assert sc(duration=1.05, log_rate=20.0).nsteps == 21
    k = Scenario(vessel=Kinematic(), path=LINE, duration=30.0, dt=0.25, guidance_rate=4.0, speed=100.0)
    assert k.nsteps == 120 and k.steps_per_update == 1
    # inside the envelope: 1.5 x 3.086 m/s = 4.63 m/s, 1.5 x 0.357 rad/s = 0.535 rad/s
    assert ENVELOPE_FACTOR == 1.5
    sc(initial=dict(u=4.6, v=-4.6, r=0.53))
    sc(seed=2 ** 63 - 1)
    sc(seed=np.array([0, 2 ** 62], dtype=np.uint64))
    sc(speed=SpeedLaw(u_max=2.5, u_min=0.5))                 # peak 3.0 < 3.086


def test_top_seed_runs_and_is_its_own_realisation():
    noise = SensorNoise(position_std=0.5)
    law = ul.guidance.LOS()
    a = ul.simulate(sc(noise=noise, seed=2 ** 63 - 1), law)
    b = ul.simulate(sc(noise=noise, seed=0), law)
    c = ul.simulate(sc(noise=noise, seed=np.array([0, 2 ** 63 - 1])), law)
    np.testing.assert_array_equal(c["y_e"][1], a["y_e"][0])
    np.testing.assert_array_equal(c["y_e"][0], b["y_e"][0])
    assert np.nanmax(np.abs(a["y_e"][0] - b["y_e"][0])) > 0.01


def test_a_sharp_reversal_without_radius_is_followed_to_the_end():
    # issue 11 item 1 at the scenario level: a full reversal, the Otter turns and completes it
    wp = Waypoints([(0, 0), (50, 0), (-10, 0)])
    res = ul.simulate(sc(path=wp, duration=200.0), ul.guidance.VFALOS())
    assert 70.0 < res.end_time[0] < 100.0
    assert np.nanmax(res["s"][0]) == pytest.approx(wp.length)


@pytest.mark.parametrize("make, match", [
    (lambda: Current(speed=True), r"speed=True must be a real number, not a bool"),
    (lambda: Current(speed=0.2, direction="north"), r"direction='north' must be a real number"),
    (lambda: Current(speed_std=[0.1, 0.2]), r"speed_std=\[0.1, 0.2\] must be a single number"),
    (lambda: Current(time_constant=0), r"time_constant=0 must be > 0"),
    (lambda: Disturbance(std=("a", 1, 2)), r"std=\('a', 1, 2\) must hold real numbers only, not a string \('a'\)"),
    (lambda: Disturbance(std=True), r"std=True must be a real number, not a bool"),
    (lambda: Disturbance(time_constant=[1.0]), r"time_constant=\[1.0\] must be a single number"),
    (lambda: SensorNoise(position_std=None), r"position_std=None must be a real number"),
    (lambda: SensorNoise(heading_std=[0.1, 0.1]), r"heading_std=.* must be a single number"),
    (lambda: run_generators(1.5, 0), r"seed=1.5 must be an integer"),
    (lambda: run_generators(2 ** 63, 0), r"seed=9223372036854775808 must be an integer"),
    (lambda: run_generators(1, -1), r"stream=-1 must be an integer in \[0, 2\*\*32\)"),
    (lambda: run_generators(1, 1.0), r"stream=1.0 must be an integer"),
])
def test_environment_refuses(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize("kw, match", [
    (dict(t_start="10"), r"t_start='10' must be None or a finite time"),
    (dict(t_start=True), r"t_start=True"),
    (dict(t_start=float("nan")), r"t_start=nan"),
    (dict(t_start=1000.0), r"t_start=1000.0 s must lie in \[0, 30\) s"),
    (dict(t_start=30.0), r"t_start=30.0 s must lie in \[0, 30\) s"),
    (dict(t_start=-5.0), r"t_start=-5.0 s must lie in"),
    (dict(eps=0.0), r"eps=0.0 must be a finite settling band > 0 m"),
    (dict(eps=-1.0), r"eps=-1.0"),
    (dict(eps="0.5"), r"eps='0.5'"),
])
def test_metrics_refuse(kw, match):
    res = ul.simulate(sc(initial=dict(y=3.0)), ul.guidance.LOS())
    with pytest.raises(ValueError, match=match):
        res.metrics(**kw)
    m = res.metrics(t_start=10.0, eps=0.5)                   # and the valid window works
    assert 0.0 < m["rms_ye"][0] < 3.0


def test_metric_functions_refuse_bad_windows():
    from usvlos import metrics
    t = np.linspace(0.0, 10.0, 101)[None]
    y = np.exp(-t)
    for f in (metrics.iae, metrics.ise, metrics.itae, metrics.rms):
        with pytest.raises(ValueError, match=r"t_start=20.0 s must lie in \[0, 10\) s"):
            f(t, y, t_start=20.0)
    with pytest.raises(ValueError, match="eps=0"):
        metrics.settling_time(t, y, 0)
    with pytest.raises(ValueError, match=r"t has shape \(1, 101\) and y_e has shape \(1, 100\)"):
        metrics.compute(t, y[:, :100])
    assert metrics.iae(t, y, t_start=0.0)[0] == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -math.inf, np.float64("nan"),
                                   [1.0, float("nan")], np.array([0.1, np.inf])])
def test_non_finite_values_are_refused_on_every_path(value):
    # plain Python floats take a fast path; numpy scalars, lists and arrays the general one
    with pytest.raises(ValueError, match=r"^dt=.* must be finite"):
        ul.Scenario(vessel=ul.vessels.Otter(), path=ul.paths.Line((0, 0), (50, 0)), dt=value)


@pytest.mark.parametrize("value", [2 ** 53 + 1, -(2 ** 60), 10 ** 30, np.int64(2 ** 62),
                                   [1, 2 ** 54 + 1], np.array([2 ** 63 - 1], dtype=np.int64),
                                   np.array([2 ** 64 - 1], dtype=np.uint64)])
def test_integers_a_float_cannot_hold_are_refused_not_rounded(value):
    from usvlos._validate import as_real_array
    with pytest.raises(ValueError, match=r"^k=.* beyond 2\*\*53 .* give the value as a float"):
        as_real_array("k", value)


@pytest.mark.parametrize("value, expected", [(1.5, 1.5), (3, 3.0), (2 ** 53, 2.0 ** 53),
                                             (-(2 ** 53), -(2.0 ** 53)), (np.float32(0.5), 0.5),
                                             (np.int64(7), 7.0), ([1, 2.5], [1.0, 2.5])])
def test_real_values_come_back_as_floats_on_every_path(value, expected):
    from usvlos._validate import as_real_array
    a = as_real_array("k", value)
    assert a.dtype == np.float64 and a.tolist() == expected


@pytest.mark.parametrize("seeds, got", [(np.array([1, -2]), "-2"),
                                        (np.array([1, 2 ** 63], dtype=np.uint64), str(2 ** 63)),
                                        (np.array([0, -1], dtype=np.int8), "-1")])
def test_integer_seed_arrays_are_checked_as_a_whole(seeds, got):
    with pytest.raises(ValueError, match=rf"seed=.* must be an integer in \[0, 2\*\*63\).*\(got {got}\)"):
        ul.Scenario(vessel=ul.vessels.Otter(), path=ul.paths.Line((0, 0), (50, 0)), seed=seeds)
    ul.Scenario(vessel=ul.vessels.Otter(), path=ul.paths.Line((0, 0), (50, 0)),
                seed=np.array([0, 2 ** 63 - 1]))


@pytest.mark.parametrize("seeds", [[1, True], (0, False), [2, np.True_]])
def test_a_bool_among_seeds_is_refused(seeds):
    # numpy makes [1, True] an int64 array: a list's entries are checked one by one
    with pytest.raises(ValueError, match=r"seed=.* must be an integer .*\(got (np\.)?(True|False)_?\)"):
        ul.Scenario(vessel=ul.vessels.Otter(), path=ul.paths.Line((0, 0), (50, 0)), seed=seeds)
