"""How fast one run could be: the single-run target against what the model's latency allows.

A lone run is one chain of dependent arithmetic: each RK4 stage needs the previous one, and
each guidance turn needs the state the RK4 step just made and gives the commands the next
step uses. Nothing of one run can be done side by side with the rest of it, so its time is
the latency of that chain, not its arithmetic (a batch advances several runs per vector
instruction while each waits on its own chain: about 0.06 us per run-step on the two cores,
against about 0.3 us per step for one run).

This script measures one run of the benchmark's scenario (``bench_simulate.py``) with the
loop as it is, and with the same loop compiled with a model whose cross-flow drag (the
longest part of the chain: a division, rounding and a closed-form strip sum in each of the
four RK4 evaluations) is removed altogether. That second model is wrong (it is not the
Otter); it is a bound. If one run of it, logged to a DataFrame, still costs more than the
target, then no faithful evaluation of the same model can meet the target on this machine,
only a cheaper model or a different machine.

The variant is compiled in memory (not cached): the script takes about a minute. Run:
``python benchmarks/bench_one_run_floor.py``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
import types
from pathlib import Path

import numba
import numpy as np

import usvlos as ul

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_simulate import KW, PATH, STEPS  # noqa: E402

_engine = importlib.import_module("usvlos._engine")
_loop = importlib.import_module("usvlos._loop")
V = importlib.import_module("usvlos.vessels")
TARGET = 0.25        # us/step, one run logged to a DataFrame (issue 10)


@numba.njit(error_model="numpy", inline="always")
def _no_crossflow(p, vr, r):
    return 0.0, 0.0


def _rebuilt(fn, **names):
    """``fn`` (a numba function) compiled again with some of the names it calls replaced."""
    py = fn.py_func
    glb = dict(py.__globals__, **names)
    new = types.FunctionType(py.__code__, glb, py.__name__, py.__defaults__, py.__closure__)
    options = {k: v for k, v in fn.targetoptions.items() if k not in ("cache", "nopython")}
    return numba.njit(**options)(new)


def engine_without_crossflow(crossflow=_no_crossflow, tag="no_crossflow"):
    """The VFALOS loop for the 3-DOF vessel, its model's cross-flow drag set to zero (or
    computed by ``crossflow``: the real one gives the loop of usvlos, a test checks)."""
    f3dof = _rebuilt(V._f3dof, _crossflow=crossflow)
    derivatives = _rebuilt(V.Vessel3DOF.derivatives, _f3dof=f3dof)
    law, cls = ul.guidance.VFALOS, V.Vessel3DOF
    # the 3-DOF class with its derivatives swapped: the same contract (named velocity slots)
    vessel = types.SimpleNamespace(derivatives=derivatives, after_step=None, STATES=cls.STATES,
                                   VELOCITY=cls.VELOCITY, VELOCITY_FRAME=cls.VELOCITY_FRAME)
    loop = _loop.bind(vessel, _engine.resolve(cls.actuation), f"bench_floor_{tag}", cache=False)
    return _engine.Engine(law, cls, loop=loop)


def per_step(fn, repeat):
    """Best and median CPU time of ``fn`` (this thread), us per step."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.thread_time()
        fn()
        times.append(time.thread_time() - t0)
    return 1e6 * min(times) / STEPS, 1e6 * float(np.median(times)) / STEPS


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20, help="repeats per timing (default 20)")
    args = ap.parse_args(argv)
    otter = ul.vessels.Otter()
    law = ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    key = (ul.guidance.VFALOS, V.Vessel3DOF)
    loops = {"the model as it is": _engine.engine(*key),
             "no cross-flow drag (a bound)": engine_without_crossflow()}
    cases = {"logged to a DataFrame": lambda: ul.simulate(otter, PATH, law, **KW).df,
             "metrics only (log=False)": lambda: ul.simulate(otter, PATH, law, log=False,
                                                             parallel=False, **KW)}
    print(f"usvlos {ul.__version__}; one run of {STEPS} steps (bench_simulate.py's scenario), "
          f"CPU time per step, best (median) of {args.repeat}:")
    try:
        for _ in range(2):                         # interleaved: the machine's load drifts
            for name, loop in loops.items():
                _engine._ENGINES[key] = loop
                cells = [f"{case} {b:.3f} ({m:.3f})"
                         for case, fn in cases.items() for b, m in [per_step(fn, args.repeat)]]
                print(f"  {name:29s} " + ", ".join(cells) + " us/step")
    finally:
        _engine._ENGINES[key] = loops["the model as it is"]
    print(f"target for one run logged to a DataFrame: {TARGET} us/step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
