"""Ctrl-C stops a long simulation within a second and keeps what was computed."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import usvlos as ul

LINE = ul.paths.Line((0.0, 0.0), (1e6, 0.0))


@pytest.mark.parametrize("log", [True, False])
def test_ctrl_c_stops_a_long_batch_within_a_second_with_the_result_so_far(log):
    kw = dict(duration=1e5, speed=1.5, initial=dict(y=np.array([5.0, -5.0, 2.0])), log=log,
              parallel=False)
    ul.simulate(ul.vessels.Kinematic(), LINE, ul.guidance.LOS(), **dict(kw, duration=1.0))
    # 3 runs of 2 million steps: minutes of work; a SIGINT (what Ctrl-C sends) after 0.5 s
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(ul.SimulationInterrupted, match=r"stopped \(Ctrl-C\)") as info:
        ul.simulate(ul.vessels.Kinematic(), LINE, ul.guidance.LOS(), **kw)
    waited = time.perf_counter() - t0
    timer.join()
    assert waited < 1.5                       # 0.5 s to the signal, then within a second
    assert isinstance(info.value, KeyboardInterrupt)
    res = info.value.result
    rows = res.status[:, 2]
    assert (rows > 0).all() and (rows < 1e5 * 10 + 2).all()   # each run stopped part-way
    m = res.metrics()
    assert np.isfinite(m["iae"]).all()        # the metrics of what was sailed
    if log:
        t = res["t"]
        t_last = np.nanmax(t, axis=1)
        assert 0.0 < t_last.min() and t_last.max() < 1e5
        assert np.isfinite(res["y_e"][:, 0]).all()
