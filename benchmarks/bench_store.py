"""Cost of the sweep store (issue 10 target: at most 10 % over an in-memory sweep at 200,000 runs).

Scenario: Otter 3-DOF + VFALOS + heading/speed autopilot + 0.3 m/s current at 30 deg on a
straight line, dt = 0.05 s, guidance at 10 Hz, 10 s runs (200 steps), starting 5 m off the
path. The sweep: 100 values of k x 200 of Delta x 10 seeds = 200,000 runs, metrics per run,
the default chunk size (2,000 runs: 100 chunks), in this process.

Prints:
- the sweep in memory and with a store (a fresh one in a temporary folder each time), best and
  median of ``--repeat`` alternating runs, in wall-clock time and in CPU time (of every thread
  of this process: the machine is shared, and CPU time is the figure least disturbed by the
  other jobs), and the store's overhead in percent of the in-memory time;
- the time spent in the stores' own methods during those sweeps (the in-memory store's and
  the CSV store's; the calling thread's CPU time, the store's overhead least disturbed by the
  other jobs of a shared machine, and wall time, which includes waiting for the disk and for
  a core: the chunks run on threads of their own meanwhile);
- what the store adds per run, split into its parts (formatting the rows, hashing them);
- reading the complete store again (nothing is simulated);
- the size of the store's metadata for a grid of a million values (written once; the rows of
  such a sweep would take about 250 bytes per run);
- the two tables are checked to be identical to the last bit.

``--distinct`` adds sensor noise, so that every run's metrics differ (the harder case for
the store: no value repeats). Run: ``python benchmarks/bench_store.py`` (about two minutes
on the 2-core reference machine when it is not shared).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import math
import shutil
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd

import usvlos as ul

sw = importlib.import_module("usvlos.sweep")

SCENARIO = ul.Scenario(vessel=ul.vessels.Otter(), path=ul.paths.Line((0, 0), (1000, 0)),
                       duration=10.0, dt=0.05, speed=1.5, guidance_rate=10.0,
                       current=ul.Current(speed=0.3, direction=math.radians(30.0)),
                       initial=dict(y=5.0))
GRID = dict(k=np.linspace(0.1, 1.0, 100), delta=np.linspace(2.0, 12.0, 200))
SEEDS = list(range(10))


STORE_SECONDS = {}     # wall and CPU time in the methods of each store class, every thread
_LOCK = threading.Lock()


def _timed(cls, name):
    real = getattr(cls, name)

    def method(self, *args, **kwargs):
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            return real(self, *args, **kwargs)
        finally:
            with _LOCK:                      # rows() runs on the threads of the chunks
                wall, cpu = STORE_SECONDS.get(cls.__name__, (0.0, 0.0))
                STORE_SECONDS[cls.__name__] = (wall + time.perf_counter() - t0,
                                               cpu + time.thread_time() - c0)
    setattr(cls, name, method)


for _cls in (sw._MemoryStore, sw._CsvStore):
    for _name in ("open", "rows", "write", "flush", "read", "close"):
        if hasattr(_cls, _name):
            _timed(_cls, _name)


def one_sweep(store=None):
    t0, c0 = time.perf_counter(), time.process_time()
    table = sw.sweep(SCENARIO, "vfalos", GRID, seeds=SEEDS, store=store, progress=False)
    return time.perf_counter() - t0, time.process_time() - c0, table


def metadata_size(folder, n_values):
    """Size of the metadata of a store whose grid has ``n_values`` values (nothing is run)."""
    grid = dict(k=np.linspace(0.1, 1.0, n_values))
    names, values = sw._check_grid(sw.LAWS["vfalos"], grid, 10 ** 9)
    fixed = sw._check_fixed(sw.LAWS["vfalos"], None, names)
    seeds = np.array([0], dtype=np.int64)
    t0 = time.perf_counter()
    description = sw._describe(SCENARIO, "vfalos", sw.LAWS["vfalos"], fixed, names, values,
                               seeds, None, 0.5)
    columns = ("run",) + names + ("seed",) + tuple(sw.METRICS)
    st = sw._CsvStore(folder / "big.csv", description, sw._dumps(description), columns,
                      n_values)
    st.open(None, 2000)
    st.close()
    seconds = time.perf_counter() - t0
    return (folder / "big.csv.meta.json").stat().st_size, seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=2, help="runs of each sweep (default 2)")
    ap.add_argument("--distinct", action="store_true",
                    help="add sensor noise (0.1 m, 0.005 rad), so that every run's metrics "
                         "differ (without it, k has no effect on a straight line and a metric "
                         "column holds about 20 distinct values, which the store formats once)")
    args = ap.parse_args()
    global SCENARIO
    if args.distinct:
        SCENARIO = SCENARIO.replace(noise=ul.SensorNoise(0.1, 0.005))
    n_runs = GRID["k"].size * GRID["delta"].size * len(SEEDS)
    print(f"usvlos {ul.__version__}; sweep of {n_runs:,} runs of {SCENARIO.nsteps} steps "
          f"(Otter + VFALOS, {SCENARIO.duration:.0f} s), chunk size "
          f"{sw.default_chunk_size(SCENARIO, n_runs)}")
    sw.sweep(SCENARIO, "vfalos", dict(k=[0.3]), seeds=[0], progress=False)   # compile / load

    folder = Path(tempfile.mkdtemp(prefix="usvlos-bench-store-"))
    try:
        mem, sto, own = [], [], []
        for i in range(args.repeat):
            STORE_SECONDS.clear()
            *t, table_mem = one_sweep()
            mem.append(t)
            store = folder / f"s{i}.csv"
            *t, table_sto = one_sweep(store)
            sto.append(t)
            own.append((STORE_SECONDS["_MemoryStore"], STORE_SECONDS["_CsvStore"]))
            print(f"  repeat {i + 1}: in memory {mem[-1][0]:6.2f} s wall {mem[-1][1]:6.2f} s CPU, "
                  f"with a store {sto[-1][0]:6.2f} s wall {sto[-1][1]:6.2f} s CPU")
        pd.testing.assert_frame_equal(table_mem, table_sto, check_exact=True)
        t_read, _, table_read = one_sweep(store)
        pd.testing.assert_frame_equal(table_read, table_sto, check_exact=True)

        for j, clock in enumerate(("wall", "CPU")):
            m = [t[j] for t in mem]
            s = [t[j] for t in sto]
            best_m, best_s = min(m), min(s)
            med_m, med_s = float(np.median(m)), float(np.median(s))
            print(f"{clock:4s} in memory     best {best_m:6.2f} s  median {med_m:6.2f} s")
            print(f"{clock:4s} with a store  best {best_s:6.2f} s  median {med_s:6.2f} s")
            print(f"{clock:4s} store overhead: {100 * (best_s / best_m - 1):+.1f} % (best), "
                  f"{100 * (med_s / med_m - 1):+.1f} % (median), {best_s - best_m:+.2f} s "
                  "(best)   [target: at most +10 %]")

        # the A/B difference is at the mercy of the other jobs on a shared machine; the time
        # spent in the stores' own methods much less so: their CPU time (summed over the
        # threads: the rows are formatted on the threads of the chunks, written by the main
        # thread), and their wall time, which includes waiting for fsync and for a core (it
        # overlaps the runs: the end-to-end figures above are what the store costs)
        for j, clock in enumerate(("wall", "CPU")):
            m_own = min(o[0][j] for o in own)
            c_own = min(o[1][j] for o in own)
            ref = min(t[j] for t in mem)
            print(f"{clock:4s} time in the stores' own methods (open, rows, write, flush, read, "
                  f"close; best): in memory {m_own:.2f} s, with a store {c_own:.2f} s: the "
                  "store adds "
                  f"{c_own - m_own:.2f} s = {100 * (c_own - m_own) / ref:.1f} % of the in-memory "
                  f"sweep's {ref:.2f} s, {1e6 * (c_own - m_own) / n_runs:.1f} us per run"
                  + ("   [target: at most 10 %]" if clock == "CPU" else
                     " (summed over the threads, overlapping the runs)"))

        # the store's own work, timed alone on the table of the sweep
        frame = table_sto.reset_index()
        size = sw.default_chunk_size(SCENARIO, n_runs)
        chunks = [frame.iloc[i:i + size] for i in range(0, n_runs, size)]
        t0 = time.process_time()
        data = [sw._csv_bytes(c) for c in chunks]
        t_fmt = time.process_time() - t0
        t0 = time.process_time()
        for d in data:
            hashlib.sha256(d).hexdigest()
        t_hash = time.process_time() - t0
        nbytes = sum(map(len, data))
        t0 = time.process_time()
        ref = [c.to_csv(header=False, index=False, lineterminator="\n").encode() for c in chunks]
        t_pandas = time.process_time() - t0
        assert ref == data, "the rows differ from pandas' to_csv"
        print(f"the store's parts for {n_runs:,} runs ({nbytes / 2 ** 20:.1f} MiB of rows): "
              f"formatting {t_fmt:.2f} s CPU ({1e6 * t_fmt / n_runs:.1f} us/run; pandas to_csv "
              f"{t_pandas:.2f} s, same bytes), SHA-256 {t_hash:.2f} s")
        print(f"reading the complete store again (no run): {t_read:.2f} s")
        print("store files: " + ", ".join(f"{p.name} {p.stat().st_size / 2 ** 10:,.1f} KiB"
                                           for p in sorted(folder.glob("s0.csv*"))))

        nbytes, seconds = metadata_size(folder, 1_000_000)
        print(f"metadata for a grid of 1,000,000 values: {nbytes / 1e6:.1f} MB, written once "
              f"({seconds:.1f} s to describe, fingerprint and write it)")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
