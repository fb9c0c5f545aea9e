"""Memory and time are paid for what runs: metrics accumulated in the loop equal the post-hoc
metrics of the log, a metrics-only batch keeps no log, a log is sized to the rows that are
logged, and a log that could exceed the memory budget is refused before anything starts."""

import importlib
import tracemalloc

import numpy as np
import pytest

import usvlos as ul

sim = importlib.import_module("usvlos.simulate")

PATH = ul.paths.Waypoints([(0, 0), (60, 0), (60, 40), (0, 40)], turn_radius=10.0)


def _peak(fn):
    tracemalloc.start()
    try:
        out = fn()
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("t_start, eps", [(None, 0.5), (20.0, 0.5), (33.3, 0.2), (0.0, 2.0)])
@pytest.mark.parametrize("law", [ul.guidance.VFALOS(gamma=np.array([0.0, 0.01, 0.05])),
                                 ul.guidance.TLOS(), ul.guidance.VFILOS(sigma=0.3)],
                         ids=lambda law: law.name)
def test_loop_metrics_equal_the_metrics_of_the_log(law, t_start, eps):
    """Runs that end at the path's end, with noise, current and a log rate below the
    guidance rate: every metric equal to 1e-12 relative (NaN where both are NaN)."""
    n = law.batch_size or 1
    res = ul.simulate(ul.vessels.Otter(), PATH, law, duration=150.0, speed=1.5,
                      initial=dict(y=np.linspace(-6.0, 8.0, n)), seed=np.arange(n),
                      current=ul.Current(0.3, np.deg2rad(60.0)), log_rate=5.0,
                      noise=ul.SensorNoise(position_std=0.2, heading_std=0.01),
                      t_start=t_start, eps=eps)
    loop = res.metrics(t_start=t_start, eps=eps, parameters=False)
    ref = res.log_metrics(t_start=t_start, eps=eps)
    assert list(loop.columns) == list(ref.columns) == list(ul.metrics.METRICS)
    np.testing.assert_allclose(loop.to_numpy(), ref.to_numpy(), rtol=1e-12, atol=1e-300)
    assert np.isfinite(res.end_time).all()                   # every run completed the path


def test_metrics_only_batch_keeps_no_log_and_gives_the_same_numbers():
    law = ul.guidance.VFALOS(k=np.linspace(0.1, 1.0, 6))
    kw = dict(duration=120.0, speed=1.5, initial=dict(y=5.0), t_start=30.0)
    full = ul.simulate(ul.vessels.Otter(), PATH, law, **kw)
    lean = ul.simulate(ul.vessels.Otter(), PATH, law, log=False, **kw)
    assert lean.log is None
    np.testing.assert_array_equal(lean.metrics(t_start=30.0).to_numpy(),
                                  full.metrics(t_start=30.0).to_numpy())
    with pytest.raises(ValueError, match="keeps no log"):
        _ = lean.df
    with pytest.raises(ValueError, match=r"its loop computed the metrics for t_start=30.0"):
        lean.metrics(t_start=10.0)
    with pytest.raises(ValueError, match="no effect with log=False"):
        ul.simulate(ul.vessels.Otter(), PATH, law, log=False, columns=["y_e"], **kw)


def test_metrics_only_batch_of_10000_runs_is_order_n_in_memory():
    """10,000 runs keep their metrics and status only: the peak of the allocations is a few
    MB, against 10,000 x 30 columns x 601 rows x 8 B = 1.4 GB for the full log."""
    n = 10_000
    law = ul.guidance.VFALOS(gamma=np.geomspace(1e-4, 1e-2, n))
    res, peak = _peak(lambda: ul.simulate(ul.vessels.Kinematic(), ul.paths.Line((0, 0), (500, 0)),
                                          law, duration=60.0, initial=dict(y=5.0), log=False))
    assert res.n_runs == n and res.log is None
    assert peak < 100 * 2 ** 20
    m = res.metrics()
    assert m.shape[0] == n and np.isfinite(m["rms_ye"]).all()


def test_a_run_that_ends_early_costs_what_it_ran():
    """duration=1e6 s for a run that completes its 100 m path in about a minute: the log holds
    the rows it logged, and the allocations stay small (the full log would be 2.2 GB)."""
    res, peak = _peak(lambda: ul.simulate(ul.vessels.Otter(), ul.paths.Line((0, 0), (100, 0)),
                                          ul.guidance.LOS(), duration=1e6, initial=dict(y=3.0)))
    t_end = res.end_time[0]
    assert 60.0 < t_end < 80.0
    assert res.log.shape[2] == res.status[0, 2] == round(t_end * 10) + 1
    assert peak < 50 * 2 ** 20


def test_log_grows_past_its_first_guess_with_the_same_numbers(monkeypatch):
    law = ul.guidance.ALOS(gamma=np.array([0.0, 0.002, 0.01]))
    kw = dict(duration=80.0, initial=dict(y=np.array([2.0, 10.0, 30.0])))
    ref = ul.simulate(ul.vessels.Otter(), PATH, law, **kw)
    monkeypatch.setattr(sim, "_initial_capacity", lambda scenario, n_rows_max: 7)
    grown = ul.simulate(ul.vessels.Otter(), PATH, law, **kw)
    np.testing.assert_array_equal(grown.status, ref.status)
    np.testing.assert_array_equal(grown.log, ref.log)


def test_oversize_log_is_refused_before_it_starts():
    line = ul.paths.Line((0, 0), (100, 0))
    with pytest.raises(ValueError, match=r"could reach .* GiB \(1 run\(s\) x 29 columns x "
                                         r"100000002 rows .*max_log_bytes=.*columns=.*"
                                         r"log_rate=.*log=False"):
        ul.simulate(ul.vessels.Otter(), line, ul.guidance.LOS(), duration=1e7)
    with pytest.raises(ValueError, match=r"max_log_bytes=6.1e-05 GiB"):
        ul.simulate(ul.vessels.Otter(), line, ul.guidance.LOS(), duration=60.0,
                    max_log_bytes=2 ** 16)
    # the same request is fine with fewer columns, or without a log
    ul.simulate(ul.vessels.Otter(), line, ul.guidance.LOS(), duration=60.0,
                max_log_bytes=2 ** 16, columns=["y_e"])
    ul.simulate(ul.vessels.Otter(), line, ul.guidance.LOS(), duration=1e7 / 100, log=False)
    with pytest.raises(ValueError, match="max_log_bytes"):
        ul.simulate(ul.vessels.Otter(), line, ul.guidance.LOS(), duration=60.0,
                    max_log_bytes=-1)


def test_absurd_noise_does_not_complete_a_path():
    """The tracked projection can be pushed to the end by noise alone; completion also needs
    the vessel itself near the end of the path."""
    res = ul.simulate(ul.vessels.Kinematic(), ul.paths.Line((0, 0), (200, 0)), ul.guidance.LOS(),
                      duration=30.0, speed=0.5, noise=ul.SensorNoise(position_std=200.0),
                      seed=3)
    assert np.isnan(res.end_time[0])
    assert res.run(0)["x"].iloc[-1] < 20.0


def test_a_start_near_the_end_starts_at_the_start():
    """An open path is followed from its start unless initial['s'] says otherwise: a vessel
    placed near the end of a U-turn does not count as having completed it at t = 0."""
    uturn, _ = ul.load_scenario("uturn")
    res = ul.simulate(uturn.replace(initial=dict(x=0.0, y=30.0), duration=200.0),
                      ul.guidance.VFALOS())
    d = res.run(0)
    assert len(d) > 100 and d["s"].iloc[0] < 5.0
    assert np.isnan(res.end_time[0]) or res.end_time[0] > 60.0
    wp = ul.paths.Waypoints([(0, 0), (50, 0), (0, 1)])
    res = ul.simulate(ul.vessels.Otter(), wp, ul.guidance.LOS(), duration=150.0,
                      initial=dict(y=2.0))
    assert res.end_time[0] > 50.0


@pytest.mark.parametrize("capacity", [None, 7])
def test_samples_after_a_runs_end_are_nan(monkeypatch, capacity):
    """The log is allocated without being filled; each run's rows after its end are set to
    NaN afterwards (also when the log had to grow and the runs were rerun)."""
    if capacity is not None:
        monkeypatch.setattr(sim, "_initial_capacity", lambda scenario, n_rows_max: capacity)
    res = ul.simulate(ul.vessels.Otter(), ul.paths.Line((0, 0), (60, 0)), ul.guidance.LOS(),
                      duration=120.0, speed=np.array([1.0, 1.5, 2.0]))
    rows = res.status[:, sim._ST_ROWS]
    assert len(set(rows.tolist())) == 3 and rows.max() == res.log.shape[2]
    for i, r in enumerate(rows):
        assert np.isfinite(res.log[i, :, :r]).all()
        assert np.isnan(res.log[i, :, r:]).all()
    assert len(res.df) == rows.sum() and np.isfinite(res.df.to_numpy()).all()
    np.testing.assert_array_equal(res.df[res.df["run"] == 1].drop(columns="run").to_numpy(),
                                  res.run(1).to_numpy())
