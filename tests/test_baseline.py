"""The benchmarks rebuild what usvlos runs: the floor benchmark's loop gives usvlos' own bits
(the plain-Python baseline is usvlos.reference, checked in tests/test_reference_simulator.py)."""

import importlib.util
from pathlib import Path

import usvlos as ul

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_simulate.py"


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
