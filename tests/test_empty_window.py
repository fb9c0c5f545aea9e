"""A run that ends before ``t_start`` has an empty metrics window: NaN for every windowed
metric, in a batch with a log, with ``log=False``, from the log, and in a sweep; a tuning
reads NaN as a failure (infinite cost), never as perfect tracking."""

import importlib

import numpy as np
import pytest

import usvlos as ul
from usvlos.guidance import LOS
from usvlos.metrics import WINDOW_METRICS, compute
from usvlos.paper import comparison as cmp
from usvlos.paper.comparison import Objective
from usvlos.simulate import METRIC_COLUMNS

sw = importlib.import_module("usvlos.sweep")   # the module (ul.sweep is the function)

# a 60 m line at 1.5 m/s: the run that starts at x = 0 ends near t = 40 s, the one that
# starts at x = 45 m near t = 10 s, before t_start = 20 s
LINE = ul.paths.Line((0.0, 0.0), (60.0, 0.0))
KW = dict(duration=60.0, speed=1.5, initial=dict(x=np.array([0.0, 45.0]), y=2.0))
T_START = 20.0


def test_windowed_metrics_are_nan_for_a_run_that_ended_before_t_start():
    full = ul.simulate(ul.vessels.Kinematic(), LINE, LOS(), t_start=T_START, **KW)
    fast = ul.simulate(ul.vessels.Kinematic(), LINE, LOS(), t_start=T_START, log=False, **KW)
    end = full.end_time
    assert end[0] > T_START + 5.0 and end[1] < T_START - 5.0     # the premise
    for table in (full.metrics(t_start=T_START, parameters=False),
                  fast.metrics(t_start=T_START, parameters=False),
                  full.log_metrics(t_start=T_START)):
        row0, row1 = table.iloc[0], table.iloc[1]
        for name in WINDOW_METRICS:
            assert np.isnan(row1[name]), name                        # empty window
        assert row0["iae"] > 0.0 and row0["rms_ye"] > 0.0             # the other run is scored
        assert np.isfinite(row1["time_to_complete"])                 # whole-run metrics stay
    loop, log = full.metrics(t_start=T_START, parameters=False), full.log_metrics(t_start=T_START)
    assert loop.iloc[0]["iae"] == pytest.approx(log.iloc[0]["iae"], rel=1e-12)


def test_compute_gives_nan_for_an_empty_window():
    t = np.vstack([np.linspace(0.0, 10.0, 11), np.r_[np.linspace(0.0, 4.0, 5), [np.nan] * 6]])
    m = compute(t, np.ones_like(t), tau_r=np.ones_like(t),
                n_cmd=(np.ones_like(t), np.ones_like(t)), t_start=5.0)
    assert m.loc[0, "iae"] == pytest.approx(5.0, abs=1e-12)          # |y_e| = 1 over 5 s
    assert m.loc[1, list(WINDOW_METRICS)].isna().all()


def test_a_sweep_whose_runs_end_before_t_start_gives_nan():
    sc = ul.Scenario(vessel=ul.vessels.Kinematic(), path=ul.paths.Line((0, 0), (15, 0)),
                     duration=40.0, speed=1.5, initial=dict(y=2.0))
    table = sw.sweep(sc, "los", grid={"delta": [4.0, 8.0]}, t_start=T_START, progress=False)
    assert table[list(WINDOW_METRICS)].isna().all().all()
    assert (table["time_to_complete"] < T_START).all()


def test_the_objective_and_the_tuning_treat_an_empty_window_as_a_failure():
    res = ul.simulate(ul.vessels.Kinematic(), LINE, LOS(), columns=METRIC_COLUMNS, **KW)
    J = Objective(t_start=T_START, require_complete=False)(res)
    assert np.isfinite(J[0]) and J[0] > 0.0
    assert J[1] == np.inf


def test_tune_never_picks_a_nan_cost():
    """An objective that is NaN for delta < 10 m and (delta - 10)^2 above: the best is
    delta = 10 m from above, not one of the NaN points (argmin's first NaN)."""
    def objective(res):
        d = np.asarray(res.law.delta, dtype=float)
        return np.where(d < 10.0, np.nan, (d - 10.0) ** 2)

    tiny = ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (100, 0)), duration=0.5)
    best = cmp.tune(tiny, cmp.Space("los", {"delta": (1.0, 20.0, "lin")}), budget=32, seed=0,
                    objective=objective)
    assert best.params["delta"] >= 10.0 and np.isfinite(best.J)
    assert (best.table["J"] == np.inf).sum() > 0 and not best.table["J"].isna().any()
