"""The benchmark's plain-Python baseline and the compiled loop simulate the same thing: their
cross-track errors agree to rounding over the whole benchmark run (a cross-check of the
physics, the autopilot and the law, written twice)."""

import importlib.util
from pathlib import Path

import numpy as np

import usvlos as ul

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_simulate.py"


def test_plain_python_baseline_agrees_with_the_compiled_loop():
    spec = importlib.util.spec_from_file_location("bench_simulate", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    otter = ul.vessels.Otter()
    law = ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    base = bench.python_baseline(law, otter)
    ref = ul.simulate(otter, bench.PATH, law, **bench.KW).df
    assert len(base) == bench.STEPS // 2 + 1 == len(ref)
    for col in ("x", "y", "u", "y_e", "beta_hat"):
        np.testing.assert_allclose(ref[col].to_numpy(), base[col].to_numpy(), rtol=0,
                                   atol=1e-9, err_msg=col)
    for col in ("psi", "psi_d"):                 # angles: equal up to whole turns
        d = ul.ssa(ref[col].to_numpy() - base[col].to_numpy())
        np.testing.assert_allclose(d, 0.0, atol=1e-9, err_msg=col)


def test_the_floor_benchmark_rebuilds_the_loop_of_usvlos():
    """bench_one_run_floor.py recompiles the loop with one model function swapped; with the
    real cross-flow drag put back, its loop gives the bits of usvlos' own, so its bound
    (the cross-flow removed) differs from usvlos by that function alone."""
    path = BENCH.parent / "bench_one_run_floor.py"
    spec = importlib.util.spec_from_file_location("bench_one_run_floor", path)
    floor = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(floor)
    otter = ul.vessels.Otter()
    law = ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    key = (ul.guidance.VFALOS, ul.vessels.Vessel3DOF)
    kw = dict(floor.KW, duration=60.0)
    ref = ul.simulate(otter, floor.PATH, law, **kw).df
    own = ul._engine.engine(*key)
    try:
        ul._engine._ENGINES[key] = floor.engine_without_crossflow(floor.V._crossflow, "real")
        again = ul.simulate(otter, floor.PATH, law, **kw).df
    finally:
        ul._engine._ENGINES[key] = own
    assert again.equals(ref)
