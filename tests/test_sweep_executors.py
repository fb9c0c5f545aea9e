"""A sweep on an executor notices a dead worker (the future's failure) or a silent cluster
(a timeout) and stops with a message; the store keeps what was written and resumes."""

import concurrent.futures as cf
import importlib
import os
import time

import pytest

import usvlos as ul

sw = importlib.import_module("usvlos.sweep")   # the module (ul.sweep is the function)

SC = ul.Scenario(vessel=ul.vessels.Kinematic(), path=ul.paths.Line((0, 0), (15, 0)),
                 duration=10.0, speed=1.5, initial=dict(y=2.0))
GRID = {"delta": [2.0, 4.0, 6.0, 8.0]}


class DyingWorker(cf.Executor):
    """A process pool of one worker, killed (os._exit) by the job submitted second."""

    def __init__(self):
        self.pool = cf.ProcessPoolExecutor(max_workers=1)
        self.n = 0

    def submit(self, fn, /, *args, **kwargs):
        self.n += 1
        if self.n == 2:
            return self.pool.submit(os._exit, 1)
        return self.pool.submit(fn, *args, **kwargs)

    def shutdown(self, wait=True, **kwargs):
        self.pool.shutdown(wait=wait, cancel_futures=True)


class Silent(cf.Executor):
    """A cluster whose only worker died without a word: futures that never complete."""

    def submit(self, fn, /, *args, **kwargs):
        return cf.Future()


@pytest.mark.slow
def test_a_dead_worker_stops_the_sweep_with_a_message_and_the_store_resumes(tmp_path):
    store = tmp_path / "s.csv"
    ex = DyingWorker()
    try:
        with pytest.raises(sw.SweepError, match=r"chunk \d failed on the executor "
                                                r"\(BrokenProcessPool: .*a worker may have died; "
                                                r"the sweep stopped with \d of 4 chunks in the "
                                                r"store '.*s\.csv' \(run it again to resume\)"):
            sw.sweep(SC, "los", GRID, store=store, executor=ex, chunk_size=1, progress=False)
    finally:
        ex.shutdown()
    resumed = sw.sweep(SC, "los", GRID, store=store, chunk_size=1, progress=False)
    fresh = sw.sweep(SC, "los", GRID, chunk_size=1, progress=False)
    assert resumed["iae"].tolist() == fresh["iae"].tolist()
    assert (fresh["iae"] > 0).all()


def test_a_silent_executor_times_out_with_a_message():
    t0 = time.perf_counter()
    with pytest.raises(sw.SweepError, match=r"no chunk completed in timeout=0\.5 s; the "
                                            r"executor's workers may have died or be stuck; "
                                            r"the sweep stopped with 0 of 4 chunks"):
        sw.sweep(SC, "los", GRID, executor=Silent(), chunk_size=1, progress=False,
                 timeout=0.5)
    assert time.perf_counter() - t0 < 30.0


def test_a_silent_executor_times_out_by_default(monkeypatch):
    """Without timeout=, a dead cluster still ends: the default wait is the larger of
    EXECUTOR_TIMEOUT_FLOOR and fifty times a chunk's estimated time."""
    assert sw._executor_timeout(None, 10, 1001) == sw.EXECUTOR_TIMEOUT_FLOOR
    big = sw._executor_timeout(None, 10_000, 100_001)
    assert big == pytest.approx(50 * 10_000 * 100_001 * sw._RUN_STEP_SECONDS)
    assert big > sw.EXECUTOR_TIMEOUT_FLOOR
    assert sw._executor_timeout(float("inf"), 10, 1001) is None      # as long as it takes
    monkeypatch.setattr(sw, "EXECUTOR_TIMEOUT_FLOOR", 0.5)
    with pytest.raises(sw.SweepError, match=r"no chunk completed in timeout=0\.5 s"):
        sw.sweep(SC, "los", GRID, executor=Silent(), chunk_size=1, progress=False)


@pytest.mark.parametrize("timeout", [0, -1.0, float("nan"), "5", True])
def test_a_bad_timeout_is_refused(timeout):
    with pytest.raises(ValueError, match=r"timeout=.* must be None, a number of seconds > 0 "
                                         r"or math.inf"):
        sw.sweep(SC, "los", GRID, executor=Silent(), timeout=timeout, progress=False)
