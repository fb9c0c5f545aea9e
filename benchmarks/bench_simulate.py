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
- the same scenario run by a plain per-step Python loop written below (the baseline), and the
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
import pandas as pd

import usvlos as ul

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
# in the step), as a researcher would write it.

def _py_thrust(n, kp, kn):
    return kp * n * n if n > 0 else -kn * n * n


def _py_deriv(o, M11i, M22i, M23i, M33i, st, n1c, n2c, cn, ce):
    x, y, psi, u, v, r, n1, n2 = st
    c, s = math.cos(psi), math.sin(psi)
    uc, vc = cn * c + ce * s, -cn * s + ce * c
    ur, vr = u - uc, v - vc
    T1, T2 = _py_thrust(n1, o.k_pos, o.k_neg), _py_thrust(n2, o.k_pos, o.k_neg)
    M = o.mass_matrix
    m11, m22, m23 = M[0][0], M[1][1], M[1][2]
    cx = -(m22 * vr + m23 * r) * r
    cy = m11 * ur * r
    cr = (m22 - m11) * ur * vr + m23 * ur * r
    Y = N = 0.0
    L, n = o.length, o.n_strips
    dx = L / n
    cf = 0.5 * o.rho * o.draft * o.cd * dx
    for j in range(n + 1):
        xl = -0.5 * L + j * dx
        w = vr + xl * r
        q = abs(w) * w
        Y -= cf * q
        N -= cf * xl * q
    fx = T1 + T2 - cx - o.surge_damping * ur
    fy = -cy - o.sway_damping * vr + Y
    fr = o.propeller_offset * (T1 - T2) - cr - o.yaw_damping * (1 + o.yaw_quadratic * abs(r)) * r + N
    return [u * c - v * s, u * s + v * c, r, M11i * fx + r * vc,
            M22i * fy + M23i * fr - r * uc, M23i * fy + M33i * fr,
            (n1c - n1) / o.shaft_time_constant, (n2c - n2) / o.shaft_time_constant]


def _py_project(rows, x, y):
    """Closest point over the segment rows of the path (lines and arcs)."""
    from usvlos.paths import ARC, CX, CY, G0, KAPPA, KIND, LAM, LEN, RAD, S0, TH0, X0, X1, Y0, Y1
    best = None
    for row in rows:
        if row[KIND] == ARC:
            phi = math.atan2(y - row[CY], x - row[CX])
            u = (row[LAM] * (phi - row[TH0])) % (2 * math.pi)
            t = min(max(row[RAD] * u, 0.0), row[LEN])
            if row[RAD] * u > row[LEN]:   # past the arc's end: nearer end point
                t = row[LEN] if (row[RAD] * u - row[LEN]) < (2 * math.pi * row[RAD] - row[RAD] * u) else 0.0
            th = row[TH0] + row[LAM] * t / row[RAD]
            xp, yp = row[CX] + row[RAD] * math.cos(th), row[CY] + row[RAD] * math.sin(th)
            g = th + row[LAM] * math.pi / 2
        else:
            ux, uy = (row[X1] - row[X0]) / row[LEN], (row[Y1] - row[Y0]) / row[LEN]
            t = min(max((x - row[X0]) * ux + (y - row[Y0]) * uy, 0.0), row[LEN])
            xp, yp, g = row[X0] + ux * t, row[Y0] + uy * t, row[G0]
        d2 = (x - xp) ** 2 + (y - yp) ** 2
        if best is None or d2 < best[0]:
            best = (d2, row[S0] + t, xp, yp, g, row[KAPPA])
    _, s, xp, yp, g, kap = best
    return s, xp, yp, g, kap, -(x - xp) * math.sin(g) + (y - yp) * math.cos(g)


def python_baseline(law, vessel):
    c = ul.control.default_controller(vessel)
    Mi = np.linalg.inv(vessel.M)
    M11i, M22i, M23i, M33i = (float(Mi[0, 0]), float(Mi[1, 1]), float(Mi[1, 2]), float(Mi[2, 2]))
    rows = [list(map(float, r)) for r in PATH.segments]
    f_min, f_max = vessel.thrust_limits
    half_a = vessel.propeller_offset
    cn, ce = CURRENT.speed * math.cos(CURRENT.direction), CURRENT.speed * math.sin(CURRENT.direction)
    st = [0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    dt, spg, tg = 0.05, 2, 0.1
    beta = i_r = i_u = r_d = 0.0
    n1c = n2c = 0.0
    log = {k: [] for k in ("t", "x", "y", "psi", "u", "v", "r", "y_e", "psi_d", "beta_hat")}
    for k in range(STEPS + 1):
        if k % spg == 0:
            s, xp, yp, gp, kap, ye = _py_project(rows, st[0], st[1])
            e_v = ye - (2 / math.pi) * law.r_min * math.atan(kap / law.k)
            psi_d = gp - beta - math.atan(e_v / law.delta)
            beta_used = beta
            beta += tg * law.gamma * law.delta * e_v / math.sqrt(law.delta ** 2 + e_v ** 2)
            beta = min(max(beta, -law.beta_max), law.beta_max)
            e = (psi_d - st[2] + math.pi) % (2 * math.pi) - math.pi
            rd = min(max(c.k_psi * e, -c.r_max), c.r_max)
            r_d = r_d + min(max(rd - r_d, -c.r_acc * tg), c.r_acc * tg)
            e_r, e_u = r_d - st[5], 1.5 - st[3]
            tau_r = c.ff_r1 * r_d + c.ff_r2 * r_d * abs(r_d) + c.kp_r * e_r + i_r
            tau_u = c.ff_u * 1.5 + c.kp_u * e_u + i_u
            d = tau_r / (2 * half_a)
            dmax = 0.5 * (f_max - f_min)
            sat_r = 1.0 if d > dmax else (-1.0 if d < -dmax else 0.0)
            d = min(max(d, -dmax), dmax)
            lo, hi = f_min + abs(d), f_max - abs(d)
            cc = 0.5 * tau_u
            sat_u = 1.0 if cc > hi else (-1.0 if cc < lo else 0.0)
            cc = min(max(cc, lo), hi)
            f1, f2 = cc + d, cc - d
            n1c = math.sqrt(f1 / vessel.k_pos) if f1 > 0 else -math.sqrt(-f1 / vessel.k_neg)
            n2c = math.sqrt(f2 / vessel.k_pos) if f2 > 0 else -math.sqrt(-f2 / vessel.k_neg)
            if not sat_r * e_r > 0:
                i_r = min(max(i_r + c.ki_r * e_r * tg, -c.i_r_max), c.i_r_max)
            if not sat_u * e_u > 0:
                i_u = min(max(i_u + c.ki_u * e_u * tg, -c.i_u_max), c.i_u_max)
            for key, val in zip(log, (k * dt, *st[:6], ye, psi_d, beta_used)):
                log[key].append(val)
        if k == STEPS:
            break
        k1 = _py_deriv(vessel, M11i, M22i, M23i, M33i, st, n1c, n2c, cn, ce)
        k2 = _py_deriv(vessel, M11i, M22i, M23i, M33i, [a + 0.5 * dt * b for a, b in zip(st, k1)], n1c, n2c, cn, ce)
        k3 = _py_deriv(vessel, M11i, M22i, M23i, M33i, [a + 0.5 * dt * b for a, b in zip(st, k2)], n1c, n2c, cn, ce)
        k4 = _py_deriv(vessel, M11i, M22i, M23i, M33i, [a + dt * b for a, b in zip(st, k3)], n1c, n2c, cn, ce)
        st = [a + dt / 6 * (b + 2 * c_ + 2 * d_ + e_) for a, b, c_, d_, e_ in zip(st, k1, k2, k3, k4)]
    return pd.DataFrame(log)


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
