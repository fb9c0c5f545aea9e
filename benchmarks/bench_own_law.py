"""Speed of a user's own guidance law against the built-in VFALOS (issue 9: within 1.5x).

Scenario: the one of ``bench_simulate.py`` (Otter 3-DOF + heading/speed autopilot + 0.3 m/s
current at 30 deg, dt = 0.05 s, guidance and control at 10 Hz, 300 s runs: 6,000 steps).

The user laws are written into a module file in a temporary folder (a law in a module gets
numba's on-disk cache; one declared in ``__main__`` is compiled in every process):

- ``MyVFALOS``: VFALOS declared from scratch with ``math`` (the same formulas as the built-in,
  not its kernels), to measure the cost of the mechanism itself;
- ``CurvatureLOS``: LOS with a curvature feed-forward, a law the package does not have.

Prints, for each law, on a batch of N = 1,000 runs logging the metric columns:

- the wall time and the CPU time (summed over the threads) per run-step, each the best of
  ``--repeat`` calls with the laws interleaved (the machine is shared: the minimum is the figure
  least disturbed by other load, and CPU time is less sensitive to it than wall time), and
  their ratios to the built-in VFALOS;
- the largest difference between MyVFALOS' and VFALOS' cross-track errors (a cross-check);
- in a fresh process with an EMPTY numba cache (``NUMBA_CACHE_DIR`` set to a new folder): the
  first call of the built-in VFALOS (compiles the package's kernels and its loop), then the
  first call of the user law (compiles its loop);
- in a fresh process with that cache now WARM: the same two first calls (loaded from disk);
- in a fresh process with the warm cache, a law declared in ``__main__`` (no on-disk cache:
  compiled every time).

Run: ``python benchmarks/bench_own_law.py [--repeat 8]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numba
import numpy as np

import usvlos as ul
from usvlos.simulate import METRIC_COLUMNS

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_simulate import KW, PATH, STEPS  # noqa: E402

N = 1000
MODULE = "usvlos_bench_user_laws"
LAWS_SOURCE = textwrap.dedent('''
    """User laws of benchmarks/bench_own_law.py (written by it; do not edit)."""
    import math
    from dataclasses import dataclass

    from usvlos.guidance import GuidanceLaw, param


    @dataclass(frozen=True, eq=False)
    class MyVFALOS(GuidanceLaw):
        """VFALOS declared from scratch (the paper, eqs. 15-17), with the projection."""

        delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead, m")
        gamma: float = param(0.002, low=0.0, doc="adaptation gain, 1/(m s)")
        k: float = param(0.3, low=0.0, low_open=True, doc="vector-field gain, 1/m")
        r_min: float = param(1.0, low=0.0, doc="vector-field radius parameter, m")
        beta_max: float = param(math.radians(20.0), low=0.0, high=math.pi / 2, low_open=True,
                                high_open=True, doc="bound of beta_hat, rad")
        states = ("beta_hat",)

        @staticmethod
        def heading(p, x, g):
            e_v = g.y_e - 2.0 / math.pi * p.r_min * math.atan(g.kappa / p.k)
            chi = g.gamma_p - math.atan(e_v / p.delta)
            return chi - x.beta_hat, chi, e_v

        @staticmethod
        def rates(p, x, g):
            e_v = g.y_e - 2.0 / math.pi * p.r_min * math.atan(g.kappa / p.k)
            return p.gamma * p.delta * e_v / math.sqrt(p.delta * p.delta + e_v * e_v)

        @staticmethod
        def limits(p):
            return ((-p.beta_max, p.beta_max),)


    @dataclass(frozen=True, eq=False)
    class CurvatureLOS(GuidanceLaw):
        """LOS with a feed-forward of the path curvature."""

        delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead, m")
        k_ff: float = param(1.0, low=0.0, doc="feed-forward gain")

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - math.atan(g.y_e / p.delta) + p.k_ff * math.atan(g.kappa * p.delta)
''')

# the first calls of a fresh process: the built-in VFALOS, then the user law (batches of 2,
# 10 s, so that the parallel loop of the benchmark is the one compiled)
_FIRST_CALLS = textwrap.dedent('''
    import sys, time
    sys.path.insert(0, {folder!r})
    t0 = time.perf_counter()
    import numpy as np
    import usvlos as ul
    {declare}
    t1 = time.perf_counter()
    path = ul.paths.Waypoints([(0, 0), (150, 0), (150, 150)], turn_radius=10.0)
    kw = dict(duration=10.0, initial=dict(y=np.array([2.0, 3.0])))
    ul.simulate(ul.vessels.Otter(), path, ul.guidance.VFALOS(), **kw)
    t2 = time.perf_counter()
    ul.simulate(ul.vessels.Otter(), path, {law}(), **kw)
    t3 = time.perf_counter()
    print(f"{{t1 - t0:.3f}} {{t2 - t1:.3f}} {{t3 - t2:.3f}}")
''')

_MAIN_LAW = '''
from dataclasses import dataclass
import math
from usvlos.guidance import GuidanceLaw, param
@dataclass(frozen=True, eq=False)
class MainLOS(GuidanceLaw):
    delta: float = param(5.0, low=0.0, low_open=True)
    k_ff: float = param(1.0, low=0.0)
    @staticmethod
    def heading(p, x, g):
        return g.gamma_p - math.atan(g.y_e / p.delta) + p.k_ff * math.atan(g.kappa * p.delta)
'''


def write_module(folder):
    folder.mkdir(parents=True, exist_ok=True)
    f = folder / f"{MODULE}.py"
    if not (f.is_file() and f.read_text() == LAWS_SOURCE):   # unchanged: keep the cache valid
        f.write_text(LAWS_SOURCE)
    return f


def first_calls(folder, law, cache_dir, declare=None):
    """(import, first VFALOS call, first user-law call) in seconds, in a fresh process."""
    code = _FIRST_CALLS.format(folder=str(folder), law=law,
                               declare=declare or f"from {MODULE} import {law}")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir),
               PYTHONPATH=os.pathsep.join([str(Path(ul.__file__).resolve().parents[1]),
                                           os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True,
                         text=True, env=env)
    if out.returncode:
        raise RuntimeError(out.stderr)
    return tuple(float(x) for x in out.stdout.split())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=8, help="repeats per timing (best is shown)")
    args = ap.parse_args(argv)
    folder = Path(tempfile.gettempdir()) / "usvlos-bench-own-law"
    write_module(folder)
    sys.path.insert(0, str(folder))
    user = __import__(MODULE)

    otter = ul.vessels.Otter()
    rng = np.random.default_rng(0)          # the parameter batch of bench_simulate.py
    vf = dict(delta=rng.uniform(2, 10, N), gamma=rng.uniform(0.0005, 0.01, N),
              k=rng.uniform(0.1, 1.0, N), r_min=rng.uniform(0.0, 2.0, N))
    laws = {"VFALOS (built-in)": ul.guidance.VFALOS(**vf),
            "MyVFALOS (user, module)": user.MyVFALOS(**vf),
            "CurvatureLOS (user, module)": user.CurvatureLOS(delta=vf["delta"],
                                                             k_ff=rng.uniform(0.0, 1.0, N))}
    wall, cpu, results = {}, {}, {}
    for law in laws.values():
        ul.simulate(otter, PATH, law, columns=METRIC_COLUMNS, **KW)      # warm up
    # interleaved: each repeat times every law once, so a burst of other load hits them alike
    for _ in range(args.repeat):
        for name, law in laws.items():
            t0, c0 = time.perf_counter(), time.process_time()
            results[name] = ul.simulate(otter, PATH, law, columns=METRIC_COLUMNS, **KW)
            t1, c1 = time.perf_counter(), time.process_time()
            wall[name] = min(wall.get(name, np.inf), (t1 - t0) / STEPS / N * 1e6)
            cpu[name] = min(cpu.get(name, np.inf), (c1 - c0) / STEPS / N * 1e6)
    dev = float(np.nanmax(np.abs(results["VFALOS (built-in)"]["y_e"]
                                 - results["MyVFALOS (user, module)"]["y_e"])))

    cold = Path(tempfile.mkdtemp(prefix="usvlos-bench-cold-cache-"))
    try:
        fresh = {}
        for law in ("MyVFALOS", "CurvatureLOS"):
            shutil.rmtree(cold, ignore_errors=True)
            cold.mkdir()
            fresh[law] = (first_calls(folder, law, cold), first_calls(folder, law, cold))
        main_law = first_calls(folder, "MainLOS", cold, declare=_MAIN_LAW)
    finally:
        shutil.rmtree(cold, ignore_errors=True)

    print(f"batch N={N}, {STEPS} steps, metric columns logged, {numba.get_num_threads()} "
          f"threads; best of {args.repeat} interleaved calls per law (shared machine: the "
          "minimum is the least disturbed figure; CPU time, summed over the threads, is the "
          "least sensitive to other load)")
    print(f"{'law':28s} {'wall us/run-step':>16s} {'x VFALOS':>8s} {'CPU us/run-step':>15s} "
          f"{'x VFALOS':>8s}")
    bw, bc = wall["VFALOS (built-in)"], cpu["VFALOS (built-in)"]
    for name in laws:
        print(f"{name:28s} {wall[name]:16.4f} {wall[name] / bw:8.3f} {cpu[name]:15.4f} "
              f"{cpu[name] / bc:8.3f}")
    print(f"max |y_e| difference MyVFALOS - VFALOS over the {N} runs: {dev:.2e} m")
    worst = max(cpu[n] / bc for n in laws if n != "VFALOS (built-in)")
    worst_wall = max(wall[n] / bw for n in laws if n != "VFALOS (built-in)")
    print(f"target: a user law within 1.5x of VFALOS per run-step: "
          f"{'met' if worst <= 1.5 else 'NOT met'} on CPU time (worst {worst:.3f}x), "
          f"{'met' if worst_wall <= 1.5 else 'NOT met'} on wall time (worst {worst_wall:.3f}x)")
    print()
    print("first calls in a fresh process (s): import usvlos | first VFALOS batch | first "
          "user-law batch")
    for law, (c, w) in fresh.items():
        print(f"  {law:13s} empty cache : {c[0]:6.2f} | {c[1]:6.2f} | {c[2]:6.2f}   "
              f"(compiles: package kernels + VFALOS loop | the user law's loop)")
        print(f"  {law:13s} warm cache  : {w[0]:6.2f} | {w[1]:6.2f} | {w[2]:6.2f}   "
              f"(loaded from disk)")
    print(f"  {'__main__ law':13s} warm cache  : {main_law[0]:6.2f} | {main_law[1]:6.2f} | "
          f"{main_law[2]:6.2f}   (a law declared in __main__ is compiled in every process)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
