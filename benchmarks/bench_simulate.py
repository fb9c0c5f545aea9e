"""Speed and memory of the simulator, measured in one run of this script.

Scenario: Otter 3-DOF + VFALOS + heading/speed autopilot + 0.3 m/s current at 30 deg,
dt = 0.05 s, guidance and control at 10 Hz, 300 s runs (6,000 steps) on a waypoint path
long enough that no run ends early.

Prints:
- one run, logging every quantity to a DataFrame (us per step), and where its time goes:
  Python set-up and DataFrame, the RK4 step alone, the guidance turns;
- a batch of N = 1,000 runs (us per run-step) returning metrics only (``log=False``: the loop
  accumulates them), on both cores and on one (the parallel speed-up), and with the full log;
- the cost per run-step for N = 1, 10, 100, 1,000, 10,000 runs and for durations of 100, 300
  and 1,000 s (linear growth shows as a flat column), and the peak memory of the metrics-only
  batch of 10,000 runs;
- a 10 x 10 x 10 x 10 = 10,000-run sweep of k, r_min, Delta, gamma with metrics per run
  (wall clock, end to end), when ``usvlos.sweep`` is available;
- the same scenario run by a plain per-step Python loop (the baseline: the package's reference
  simulator, ``usvlos.reference``), and the
  largest difference between its cross-track error and usvlos' (a cross-check of the physics);
- the numba compile / cache-load time of a fresh process.

Timings are the best of several repeats (the machine is shared; the minimum is the figure
least disturbed by other load). Run: ``make bench`` or ``python benchmarks/bench_simulate.py``.
"""

from __future__ import annotations

import argparse
import importlib
import math
import subprocess
import sys
import time
import tracemalloc

import numba
import numpy as np

import usvlos as ul
from usvlos.reference import simulate_reference

PATH = ul.paths.Waypoints([(0, 0), (150, 0), (150, 150), (0, 150), (0, 300)], turn_radius=10.0)
CURRENT = ul.Current(speed=0.3, direction=math.radians(30.0))
KW = dict(duration=300.0, dt=0.05, speed=1.5, current=CURRENT, guidance_rate=10.0,
          initial=dict(x=0.0, y=20.0, psi=0.0))
STEPS = 6000


def best_of(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), out


# ----------------------------------------------------------------------------------------
# The baseline: the same scenario, one plain Python loop per step (math module, no numpy
# in the step), as a researcher would write it: usvlos.reference, the package's reference
# simulator.

def python_baseline(law, vessel):
    """The benchmark's run computed by :func:`usvlos.reference.simulate_reference`."""
    return simulate_reference(vessel, PATH, law, **KW)


def fresh_process_first_call():
    code = ("import time; t0=time.perf_counter(); import numpy as np, usvlos as ul; "
            "t1=time.perf_counter(); ul.simulate(ul.vessels.Otter(), ul.paths.Line((0,0),(100,0)), "
            "ul.guidance.VFALOS(), duration=10.0); t2=time.perf_counter(); "
            "print(f'{t1-t0:.2f} {t2-t1:.2f}')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return tuple(float(x) for x in out.stdout.split())


SIZES = (1, 10, 100, 1000, 10_000)
DURATIONS = (100.0, 300.0, 1000.0)


def ncores():
    import numba
    return numba.get_num_threads()


def _batch_law(n):
    rng = np.random.default_rng(0)
    return ul.guidance.VFALOS(delta=rng.uniform(2, 10, n), gamma=rng.uniform(0.0005, 0.01, n),
                              k=rng.uniform(0.1, 1.0, n), r_min=rng.uniform(0.0, 2.0, n))


def one_run_parts(otter, law, repeat):
    """Where a single run's time goes: Python around the loop (a run of two steps), the RK4
    step alone (the loop's vectorised step over one lane, 6,000 times), and the rest of the
    loop (the run's guidance turns: projection, law, autopilot, log row, metrics)."""
    short = dict(KW, duration=0.1)
    set_up = best_of(lambda: ul.simulate(otter, PATH, law, **short).df, repeat)[0]
    rk4 = importlib.import_module("usvlos._loop")
    step = importlib.import_module("usvlos._engine").vessel_loop(type(otter))._rk4_block
    Z = np.zeros(rk4.N_ROWS * rk4.PITCH)
    Z[3 * rk4.PITCH] = 1.5                                  # u: under way
    Z[rk4.R_n1c * rk4.PITCH] = Z[6 * rk4.PITCH] = 80.0     # shaft speeds and commands
    Z[rk4.R_n2c * rk4.PITCH] = Z[7 * rk4.PITCH] = 75.0
    vp = tuple(float(v) for v in otter.params())

    @numba.njit
    def steps(vp, Z, n, dt):
        for _ in range(n):
            step(vp, Z, 1, dt)

    steps(vp, Z.copy(), 10, KW["dt"])
    t_rk4 = best_of(lambda: steps(vp, Z.copy(), STEPS, KW["dt"]), repeat)[0]
    whole = best_of(lambda: ul.simulate(otter, PATH, law, **KW).df, repeat)[0]
    print(f"  of which: Python set-up and DataFrame {set_up * 1e3:.2f} ms per call "
          f"({set_up / STEPS * 1e6:.3f} us/step), RK4 step {t_rk4 / STEPS * 1e6:.3f} us/step, "
          f"guidance turns and the rest of the loop {(whole - set_up - t_rk4) / STEPS * 1e6:.3f} "
          "us/step (the RK4 of one run cannot be shared with other runs: its latency is the "
          "floor)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="repeats per timing (best is shown)")
    ap.add_argument("--no-sweep", action="store_true", help="skip the 10,000-run sweep")
    ap.add_argument("--quick", action="store_true", help="skip the N = 10,000 row of the table")
    args = ap.parse_args(argv)
    otter = ul.vessels.Otter()
    law = ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    t_import, t_first = fresh_process_first_call()
    print(f"fresh process: import {t_import:.2f} s, first simulate (compile or load cache) "
          f"{t_first:.2f} s")

    _ = ul.simulate(otter, PATH, law, **KW).df      # warm up in this process
    best, med, res = best_of(lambda: ul.simulate(otter, PATH, law, **KW).df, args.repeat * 4)
    print(f"one run, full log to a DataFrame: {best / STEPS * 1e6:.3f} us/step "
          f"(median {med / STEPS * 1e6:.3f})")
    one_run_parts(otter, law, args.repeat * 4)

    n = 1000
    batch_law = _batch_law(n)
    ul.simulate(otter, PATH, batch_law, log=False, **KW).metrics()
    best, med, res_b = best_of(lambda: ul.simulate(otter, PATH, batch_law, log=False,
                                                   **KW).metrics(), args.repeat)
    print(f"batch N={n}, metrics only (log=False): {best / STEPS / n * 1e6:.4f} us/run-step "
          f"(median {med / STEPS / n * 1e6:.4f}); {n / best:.0f} runs/s")
    one_core, _, _ = best_of(lambda: ul.simulate(otter, PATH, batch_law, log=False,
                                                 parallel=False, **KW).metrics(), 2)
    print(f"  on one core: {one_core / STEPS / n * 1e6:.4f} us/run-step; the {ncores()} cores "
          f"give {one_core / best:.2f}x")
    best, med, _ = best_of(lambda: ul.simulate(otter, PATH, batch_law, **KW), 2)
    print(f"batch N={n}, all {len(ul.simulate(otter, PATH, batch_law, duration=1.0).columns)} "
          f"columns logged: {best / STEPS / n * 1e6:.4f} us/run-step")

    print("cost per run-step (us), metrics only, by batch size N and duration:")
    print("      N " + "".join(f"{d:>10.0f} s" for d in DURATIONS))
    for m in SIZES:
        if args.quick and m > 1000:
            continue
        law_m = _batch_law(m)
        cells = []
        for d in DURATIONS:
            kw = dict(KW, duration=d, stop_at_end=False)     # every run runs every step
            steps = int(round(d / KW["dt"]))
            ul.simulate(otter, PATH, law_m, log=False, **kw)
            t, _, _ = best_of(lambda law_m=law_m, kw=kw: ul.simulate(otter, PATH, law_m,
                                                                     log=False, **kw),
                              1 if m * steps > 1e7 else 3)
            cells.append(t / steps / m * 1e6)
        print(f"{m:>7d} " + "".join(f"{c:>12.4f}" for c in cells))
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[1]
    ul.simulate(otter, PATH, _batch_law(10_000), log=False, **dict(KW, duration=100.0)).metrics()
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    print(f"metrics-only batch of 10,000 runs: peak allocations {peak / 2 ** 20:.1f} MB "
          f"(target <= 100 MB); the full log would be "
          f"{10_000 * 28 * 1002 * 8 / 2 ** 30:.1f} GiB")

    if not args.no_sweep:
        try:
            from usvlos.sweep import sweep
        except ImportError:
            print("sweep: usvlos.sweep is not available")
        else:
            scenario = ul.Scenario(vessel=otter, path=PATH, **KW)
            grid = dict(k=np.linspace(0.1, 1.0, 10), r_min=np.linspace(0.0, 2.0, 10),
                        delta=np.linspace(2.0, 11.0, 10), gamma=np.linspace(0.0005, 0.005, 10))
            sweep(scenario, law="vfalos", grid=dict(k=[0.3]), progress=False)   # warm up
            walls = []
            for _ in range(2):
                t0 = time.perf_counter()
                table = sweep(scenario, law="vfalos", grid=grid, progress=False)
                walls.append(time.perf_counter() - t0)
            wall = min(walls)
            print(f"sweep 10x10x10x10 = {len(table)} runs with metrics: {wall:.2f} s wall, best "
                  f"of 2 ({max(walls):.2f} s the other; "
                  f"{wall / len(table) / STEPS * 1e6:.4f} us/run-step end to end)")

    t0 = time.perf_counter()
    base = python_baseline(law, otter)
    t_py = time.perf_counter() - t0
    ref = ul.simulate(otter, PATH, law, **KW).df
    dev = float(np.max(np.abs(ref["y_e"].to_numpy()[:len(base)] - base["y_e"].to_numpy())))
    one = best_of(lambda: ul.simulate(otter, PATH, law, **KW).df, args.repeat)[0]
    print(f"plain Python per-step loop (baseline): {t_py / STEPS * 1e6:.2f} us/step -> usvlos "
          f"one run is {t_py / one:.0f}x faster; max |y_e| difference {dev:.2e} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
