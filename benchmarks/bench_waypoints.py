"""Cost of the waypoint mode against projection, per run-step, measured in one run.

Scenario: Otter 3-DOF + ALOS + heading/speed autopilot + 0.3 m/s current at 30 deg,
dt = 0.05 s, guidance at 10 Hz, 300 s runs (6,000 steps) on a straight-leg waypoint path long
enough that no run ends early, a batch of N runs returning metrics only (``log=False``).
Side by side in one process, each the best of several repeats (the machine is shared):

- projection onto the closest point (the default);
- ``AlongTrackSwitch(5.0)`` (MSS's leg switching);
- ``AlongTrackSwitch(5.0)`` with ``LOSObserver(0.3)``;
- ``AcceptanceRadius(2.0)`` (ArduPilot's circle and finish line).

Prints us per run-step and the ratio to projection (issue 19's target: at most 1.2).
Run: ``python benchmarks/bench_waypoints.py [--runs N] [--repeat R]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import usvlos as ul
from usvlos.waypoints import AcceptanceRadius, AlongTrackSwitch, LOSObserver

PATH = ul.paths.Waypoints([(0, 0), (150, 0), (150, 150), (0, 150), (0, 300), (150, 300),
                           (150, 450)])
KW = dict(duration=300.0, dt=0.05, speed=1.5, guidance_rate=10.0,
          current=ul.Current(speed=0.3, direction=math.radians(30.0)))
STEPS = 6000


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    n = args.runs
    law = ul.guidance.ALOS(delta=np.linspace(8.0, 12.0, n))
    modes = {"projection": {}, "along-track switch": dict(follow=AlongTrackSwitch(5.0)),
             "switch + observer": dict(follow=AlongTrackSwitch(5.0),
                                       observer=LOSObserver(0.3)),
             "acceptance radius": dict(follow=AcceptanceRadius(2.0))}
    for extra in modes.values():                       # compile / load once
        ul.simulate(ul.vessels.Otter(), PATH, law, log=False, initial=dict(y=20.0), **KW,
                    **extra)
    best = {name: math.inf for name in modes}
    for _ in range(args.repeat):                       # interleaved: the same load for each
        for name, extra in modes.items():
            t0 = time.perf_counter()
            ul.simulate(ul.vessels.Otter(), PATH, law, log=False, initial=dict(y=20.0), **KW,
                        **extra)
            best[name] = min(best[name], time.perf_counter() - t0)
    base = best["projection"]
    print(f"{n} runs x {STEPS + 1} steps, metrics only, best of {args.repeat}")
    for name, t in best.items():
        print(f"  {name:<20s} {t / (n * (STEPS + 1)) * 1e6:6.3f} us per run-step  "
              f"{t / base:5.2f} x projection")


if __name__ == "__main__":
    main()
