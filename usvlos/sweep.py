"""Parameter sweeps: a guidance law's parameter grid times seeds, chunked and resumable.

:func:`sweep` runs the full Cartesian product of a grid of law parameters times a list of
seeds on one :class:`~usvlos.simulate.Scenario` and returns one row of metrics per run. The
runs are cut into chunks, each simulated as ONE batch call of :func:`usvlos.simulate`
(with ``log=False``: the loop accumulates the metrics, no log is kept), either in this
process (on all its cores: see Parallelism) or on any :class:`concurrent.futures.Executor`
(a ``ProcessPoolExecutor``, or ``client.get_executor()`` of a dask.distributed client).

Run order
    Run ``i`` is the ``i``-th element of ``itertools.product(*grid.values(), seeds)``: the
    first grid parameter varies slowest, the seed fastest. Chunk ``c`` holds runs
    ``c * chunk_size`` to ``(c + 1) * chunk_size - 1``. The table is sorted by run, whatever
    the chunk size, the executor or the order in which the chunks completed; each run is
    independent of the others, so the values do not depend on them either.

Store (``store="NAME.csv"``), format 2
    Three files. ``NAME.csv`` holds the rows: a header written once, then the chunks appended
    in chunk order (on an executor, in the order they complete; columns ``run``, the grid
    parameters, ``seed``, the metrics; floats written exactly, ``repr``-style, NaN as an
    empty field: the bytes pandas' ``to_csv`` writes, so ``pandas.read_csv`` reads the table
    back to the last bit).
    ``NAME.csv.meta.json`` is written ONCE, when the store is created: the format, the
    fingerprint, the columns, ``n_runs``, the chunk size and the canonical description of the
    sweep (every field of the scenario, vessel, path segments, current, controller ... as
    they are and as the kernel receives them; the law, the fingerprint of its code
    (:func:`usvlos.guidance.fingerprint.law_fingerprint`, portable form: an edit of its
    functions or of a global or helper they read makes another sweep), its fixed parameters
    with the defaults filled in, every grid value, every seed, ``t_start``, ``eps``, the metric columns and the
    usvlos version), written compactly with sorted keys: the fingerprint is the SHA-256 of
    that text. ``NAME.csv.manifest`` is append-only: a header line (format and fingerprint),
    then one line per complete chunk, ``{"index", "offset", "nbytes", "rows", "sha256"}`` of
    its rows in ``NAME.csv``. A chunk costs one append to each file, whatever the size of the
    grid.

    Crash safety: a chunk's rows are written before its manifest line, so after a SIGKILL at
    any moment the manifest names only rows that are in ``NAME.csv``; what follows its last
    whole line (rows of a chunk in flight, a half-written line) is discarded on resume. Both
    files are fsync'd at least every ``_FSYNC_SECONDS`` (5 s) and when the sweep ends
    or is interrupted, not after every chunk (each fsync costs milliseconds); a power cut
    loses at most the last seconds of results, and whatever it leaves half-written or
    reordered on disk is caught by the checks below (every chunk is verified against its
    offset, length and SHA-256 before it is trusted). Format 1 stores (the manifest inside
    the metadata, rewritten after each chunk; usvlos before this layout) are read as they
    are when complete, and converted to format 2 when they must be written; other formats
    are refused with a message.

Resume
    Called again with the same store, :func:`sweep` refuses it if the fingerprint differs
    (the message names what differs), otherwise checks every chunk of the manifest against
    its offset, length, row count and SHA-256, discards (with a warning) a chunk that is
    truncated or corrupt together with everything written after it, and any bytes written
    after the last complete chunk, and computes only the chunks that are missing. A complete,
    intact store is read without write access (a read-only file system, another user's
    store), under a shared lock (``fcntl.lockf``); a store that must be written is locked
    exclusively, so two sweeps cannot mix their rows, nor write a store while it is read.

Size
    A sweep's table is held in memory: a sweep whose table would need more than half of the
    machine's memory is refused before it starts. One estimated to take more than ten
    minutes is announced with a warning giving its size and estimated time, before its first
    chunk: the estimate is screened with a documented cost per run-step and, when that
    screen finds the sweep large, timed on a batch of its own runs of 200,000 run-steps at
    most (about 0.1 s).

Failures
    A run whose state becomes non-finite stops the sweep with :class:`SweepError` naming the
    run and its parameters; the chunks written so far stay in the store.

Parallelism
    With ``executor=None`` (the default) the chunks run in this process on every core numba
    may use: one chunk per core at a time, each on one thread running the serial kernel
    (which releases the GIL), so that no core waits for another at the end of each chunk;
    their rows are written in chunk order all the same. With fewer than two chunks per core
    the chunks run one after another and the simulator shares each chunk's runs over the
    cores instead. A chunk sent to an executor also runs the serial kernel (one thread per
    task whatever the worker's numba settings, the same effect as
    ``numba.set_num_threads(1)`` in each worker and safe in forked workers), so a pool of P
    processes uses P cores without oversubscription. On the 2-core reference machine
    (shared with other jobs) a sweep of 10,000 runs of 300 s took 4.2 s at best and 4.5 s
    median with a chunk per core, against 5.0 and 6.1 s with each chunk shared over the
    cores (five interleaved runs each, 2026-12-15); the tables were identical to the last
    bit. Executors pay off with more cores or machines (dask.distributed).
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import dataclasses
import errno
import hashlib
import io
import itertools
import json
import math
import numbers
import os
import sys
import time
import warnings
from pathlib import Path

import numba
import numpy as np

from usvlos import _engine
from usvlos._csv import csv_bytes as _csv_bytes
from usvlos._engine import STATUS
from usvlos._lazy import pandas as pd
from usvlos.guidance.fingerprint import law_fingerprint
from usvlos.guidance.law import law_class
from usvlos.guidance.laws import LAWS, GuidanceLaw
from usvlos.metrics import METRICS
from usvlos.paths import N_DEFINING
from usvlos.simulate import (
    METRIC_COLUMNS,
    RUN_STEP_SECONDS,
    Scenario,
    SimulationError,
    simulate,
)

try:                                     # POSIX record locks; not on Windows
    import fcntl
except ImportError:                      # pragma: no cover
    fcntl = None

__all__ = ["sweep", "default_chunk_size", "SweepError", "STORE_FORMAT",
           "EXECUTOR_TIMEOUT_FLOOR"]

#: name and version of the store layout, written into every store's metadata and manifest
STORE_FORMAT = ("usvlos.sweep.csv", 2)
_READABLE_VERSIONS = (1, 2)   # format 1: the manifest inside the metadata (read, converted)
_FSYNC_SECONDS = 5.0          # fsync the rows and the manifest at least this often
_NO_ACCESS = (errno.EROFS, errno.EACCES, errno.EPERM)   # read-only, another user's

_CHUNK_STEPS = 2_000_000      # integration steps (runs x steps) per chunk: ~0.5-1 s of work
_CHUNK_MIN = 50               # runs
_CHUNK_MAX = 2000             # runs
_CHUNK_TARGET_COUNT = 8       # at least this many chunks (executor balance, resume grain)
_CHUNK_MEMORY = 256 * 2 ** 20  # bytes of log and metric temporaries per chunk
_MEMORY_PER_LOGGED_VALUE = 2 * 8   # bytes: the float64 log and the metrics' temporaries
_SEED_LIMIT = 2 ** 53         # seeds stay exact in float64 tables (CSV readers, pandas)
_TABLE_BYTES_PER_VALUE = 4 * 8     # bytes per table cell at the peak: measured 19 for a
#                                    sweep in memory or into a new store (the chunks' frames,
#                                    their concatenation, the sorted table), plus the CSV text
#                                    (~17 bytes a cell) when a store is read back
_TABLE_MEMORY_FRACTION = 0.5  # a sweep's table may take at most this share of the memory
_RUN_STEP_SECONDS = RUN_STEP_SECONDS  # s per run-step, in this process on the 2-core
#                               reference machine (measured 0.15-0.32 us, Otter + autopilot
#                               + VFALOS; usvlos.simulate screens long runs with it too)
_LARGE_SWEEP_SECONDS = 600.0  # warn before a sweep estimated to take longer than this
_CALIBRATION_STEPS = 200_000  # run-steps timed to estimate a large sweep (~0.1 s)
_SCREEN_MARGIN = 4            # calibrate from a quarter of the threshold (at the cost above)


#: with an executor, the shortest default wait for the next chunk, s (see ``sweep(timeout=)``)
EXECUTOR_TIMEOUT_FLOOR = 900.0


def _executor_timeout(timeout, chunk_runs, steps):
    """The wait for the next chunk on an executor (None for ``cf.wait``: no limit)."""
    if timeout is None:
        return max(EXECUTOR_TIMEOUT_FLOOR, 50.0 * chunk_runs * steps * _RUN_STEP_SECONDS)
    return None if math.isinf(timeout) else float(timeout)


class SweepError(RuntimeError):
    """A run of a sweep failed (its state became non-finite); the message names the run."""


# ----------------------------------------------------------------------------------------
# The job sent to an executor: top-level, plain data in, a plain array out

def _run_chunk(scenario, law, fixed, names, values, seeds, t_start, eps, parallel, first_run):
    """Simulate one chunk of runs as one batch; return its metrics, ``(n, len(METRICS))``.

    Parameters
    ----------
    scenario : Scenario
    law : str
        Key of the law in :data:`usvlos.guidance.LAWS`, or ``"package.module:ClassName"``.
    fixed : dict
        Law parameters held constant (scalars).
    names : tuple of str
        The swept law parameters.
    values : ndarray, shape (n, len(names))
        Their values, one row per run.
    seeds : ndarray of int64, shape (n,)
    t_start, eps : metric options
    parallel : bool
        True: the runs of the chunk shared by one thread per core; False: one thread, for
        executor workers.
    first_run : int
        Global index of the chunk's first run (for error messages).
    """
    cls = law_class(law)
    params = _law_arguments(cls, fixed, names, values.T)
    runs = scenario.replace(seed=np.asarray(seeds, dtype=np.int64))
    try:
        res = simulate(runs, cls(**params), log=False, t_start=t_start, eps=eps,
                       parallel=parallel)
    except SimulationError as e:
        bad = int(np.flatnonzero(e.result.status[:, STATUS.index("fail_step")] >= 0)[0])
        what = ", ".join(f"{n}={float(values[bad, j])!r}" for j, n in enumerate(names))
        raise SweepError(f"run {first_run + bad} ({what}, seed={int(seeds[bad])}) of the "
                         f"{cls.name} sweep failed: {e}") from None
    table = res.metrics(t_start=t_start, eps=eps, parameters=False)
    return table[list(METRICS)].to_numpy(dtype=float)


# ----------------------------------------------------------------------------------------
# Validation (all of it happens before any run and before the store is touched)

def _resolve_law(law):
    if isinstance(law, str):
        if ":" in law:                       # "package.module:ClassName"
            return law, law_class(law)
        key = law.lower()
        if key not in LAWS:
            raise ValueError(f"law={law!r} is not known; choose one of {sorted(LAWS)} or give "
                             "'package.module:ClassName'")
        return key, LAWS[key]
    if isinstance(law, type) and issubclass(law, GuidanceLaw):
        for key, cls in LAWS.items():
            if cls is law:
                return key, cls
        # an unregistered law class is sent to the chunks (and workers) by its import name
        key = f"{law.__module__}:{law.__qualname__}"
        try:
            found = law_class(key)
        except ValueError:
            found = None
        if found is not law:
            raise ValueError(f"law={law!r} cannot be found again by its name {key!r} (a class "
                             "defined inside a function?); declare it at the top level of a "
                             "module or notebook, or register it: usvlos.guidance.register(cls)")
        return key, law
    raise ValueError(f"law={law!r} must be the name of a law ({sorted(LAWS)}), "
                     "'package.module:ClassName' or a law class (e.g. VFALOS); not an "
                     "instance: give its constant parameters as fixed=dict(...)")


def _law_fields(cls):
    return tuple(f.name for f in dataclasses.fields(cls) if f.init)


def _flags(cls):
    """The law's on/off parameters (a bool default): they take True or False only."""
    return {f.name for f in dataclasses.fields(cls) if f.init and isinstance(f.default, bool)}


def _law_arguments(cls, fixed, names, columns):
    """The law's keyword arguments: the fixed values and one column per swept parameter;
    on/off parameters (carried as 1.0 / 0.0 in tables and fingerprints) as booleans."""
    flags = _flags(cls)
    params = {k: bool(v) if k in flags else v for k, v in fixed.items()}
    for name, column in zip(names, columns):
        column = np.asarray(column, dtype=float)
        params[name] = column != 0 if name in flags else column
    return params


def _is_bool(x):
    return isinstance(x, (bool, np.bool_))


def _count(v, what, limit):
    """len(v) for a sized input, refused above ``limit`` before anything is allocated (a
    ``range(10**20)`` has no len() in Python); None for an unsized iterable."""
    if isinstance(v, range):
        n = (v.stop - v.start + v.step - (1 if v.step > 0 else -1)) // v.step
        n = max(0, n)
    elif isinstance(v, np.ndarray):
        n = v.size
    elif hasattr(v, "__len__"):
        n = len(v)
    else:
        return None
    if n > limit:
        raise ValueError(f"{what} has {n:,} values; at most {limit:,} fit: a sweep's table is "
                         f"held in memory (about {_TABLE_BYTES_PER_VALUE} bytes a cell, up to "
                         f"{_TABLE_MEMORY_FRACTION:.0%} of this machine's memory); split the "
                         "sweep")
    return n


def _check_grid(cls, grid, limit):
    allowed = _law_fields(cls)
    flags = _flags(cls)
    if not isinstance(grid, dict):
        raise ValueError(f"grid={grid!r} must be a dict of {cls.name} parameter -> 1-D "
                         f"sequence of values; parameters: {list(allowed)}")
    if not grid:
        raise ValueError(f"grid={{}} is empty; give at least one {cls.name} parameter with "
                         f"its values, among {list(allowed)}")
    unknown = [k for k in grid if k not in allowed]
    if unknown:
        raise ValueError(f"grid has unknown {cls.name} parameters {unknown}; allowed: "
                         f"{list(allowed)}")
    names, values = [], []
    for name, v in grid.items():
        if isinstance(v, (str, bytes, dict, set, frozenset)):
            raise ValueError(f"grid[{name!r}]={v!r} must be a 1-D sequence of numbers (a list, "
                             "tuple, range or array, in the order to run them)")
        _count(v, f"grid[{name!r}]", limit)
        if np.ndim(v) != 1:
            raise ValueError(f"grid[{name!r}]={v!r} must be a 1-D sequence of numbers (put a "
                             "constant parameter in fixed=)")
        raw = np.asarray(v)
        if raw.dtype.kind == "O":
            odd = [x for x in raw.tolist() if _is_bool(x) or not isinstance(x, numbers.Real)]
        elif raw.dtype.kind in "iuf":
            odd = ([x for x in v if _is_bool(x)] if not isinstance(v, (np.ndarray, range))
                   else [])
        elif raw.dtype.kind == "b":
            odd = raw.tolist()
        else:
            odd = raw.tolist()[:1]
        if name in flags:
            if not all(_is_bool(x) for x in raw.tolist()):
                raise ValueError(f"grid[{name!r}]={v!r}: {name} is an on/off parameter of "
                                 f"{cls.name}; its values must be True or False")
        elif odd:
            raise ValueError(f"grid[{name!r}]={v!r} must be a 1-D sequence of real numbers; "
                             f"{odd[:4]} {'is' if len(odd) == 1 else 'are'} not (booleans and "
                             "strings are not numbers here)")
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"grid[{name!r}]={v!r} must be a 1-D sequence of real "
                             "numbers") from None
        if a.size == 0:
            raise ValueError(f"grid[{name!r}] is empty; give at least one value")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"grid[{name!r}] has non-finite values {a[~np.isfinite(a)].tolist()}"
                             "; allowed: finite numbers")
        uniq, counts = np.unique(a, return_counts=True)
        if np.any(counts > 1):
            raise ValueError(f"grid[{name!r}] has duplicate values {uniq[counts > 1].tolist()}; "
                             "each value must appear once")
        names.append(name)
        values.append(a)
    return tuple(names), values


def _check_fixed(cls, fixed, names):
    allowed = _law_fields(cls)
    flags = _flags(cls)
    fixed = {} if fixed is None else fixed
    if not isinstance(fixed, dict):
        raise ValueError(f"fixed={fixed!r} must be a dict of {cls.name} parameter -> value")
    unknown = [k for k in fixed if k not in allowed]
    if unknown:
        raise ValueError(f"fixed has unknown {cls.name} parameters {unknown}; allowed: "
                         f"{list(allowed)}")
    both = [k for k in fixed if k in names]
    if both:
        raise ValueError(f"{both} are both in grid and in fixed; a parameter is either swept "
                         "or held constant")
    out = {}
    for f in dataclasses.fields(cls):
        if not f.init or f.name in names:
            continue
        v = fixed.get(f.name, f.default)
        if np.ndim(v) != 0 or isinstance(v, (str, bytes)):
            raise ValueError(f"fixed[{f.name!r}]={v!r} must be a scalar (sweep a parameter "
                             "through grid=)")
        if f.name in flags:
            if not _is_bool(v):
                raise ValueError(f"fixed[{f.name!r}]={v!r}: {f.name} is an on/off parameter "
                                 f"of {cls.name}; give True or False")
        elif _is_bool(v) or isinstance(v, np.ndarray) and v.dtype.kind == "b":
            raise ValueError(f"fixed[{f.name!r}]={v!r} must be a real number, not a boolean")
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"fixed[{f.name!r}]={v!r} must be a real number") from None
        if not math.isfinite(fv):
            raise ValueError(f"fixed[{f.name!r}]={v!r} must be finite")
        out[f.name] = fv
    return out


_SEEDS_ALLOWED = "integers 0 <= seed < 2**53, each once (exact in float tables)"


def _check_seeds(seeds, scenario, limit):
    """The seeds as an int64 array; ``limit``: the most seeds the sweep can hold."""
    if seeds is None:
        s = np.asarray(scenario.seed)
        seeds = [int(scenario.seed)] if s.ndim == 0 else s.tolist()
    elif np.ndim(scenario.seed) == 1:
        raise ValueError(f"seeds={seeds!r} and the scenario's seed array "
                         f"{np.asarray(scenario.seed).tolist()} both give seeds; give one of them")
    if isinstance(seeds, (str, bytes, dict, set, frozenset)):
        raise ValueError(f"seeds={seeds!r} must be an ordered 1-D sequence (list, tuple, "
                         f"range, array) of {_SEEDS_ALLOWED}")
    if isinstance(seeds, range):                     # checked without enumerating it
        n = _count(seeds, f"seeds={seeds!r}", limit)
        if n == 0:
            raise ValueError(f"seeds={seeds!r} is empty; give at least one seed")
        lo, hi = min(seeds[0], seeds[-1]), max(seeds[0], seeds[-1])
        if lo < 0 or hi >= _SEED_LIMIT:
            raise ValueError(f"seeds={seeds!r} spans {lo} to {hi}; allowed: {_SEEDS_ALLOWED}")
        return np.arange(seeds.start, seeds.stop, seeds.step, dtype=np.int64)
    if isinstance(seeds, numbers.Integral) or isinstance(seeds, np.ndarray) and seeds.ndim == 0:
        seeds = [seeds.item() if isinstance(seeds, np.ndarray) else seeds]
    elif isinstance(seeds, np.ndarray):
        if seeds.ndim != 1:
            raise ValueError(f"seeds={seeds!r} must be a 1-D sequence of {_SEEDS_ALLOWED}")
        _count(seeds, "seeds", limit)
        if seeds.dtype.kind not in "iuO":
            raise ValueError(f"seeds has dtype {seeds.dtype} ({seeds[:4].tolist()} ...); "
                             f"allowed: {_SEEDS_ALLOWED}")
        seeds = list(seeds)
    else:
        _count(seeds, "seeds", limit)
        try:
            seeds = list(itertools.islice(iter(seeds), limit + 1))
        except TypeError:
            raise ValueError(f"seeds={seeds!r} must be a 1-D sequence of "
                             f"{_SEEDS_ALLOWED}") from None
        if len(seeds) > limit:
            raise ValueError(f"seeds gives more than {limit:,} seeds; the sweep's table would "
                             "not fit in memory; split the sweep")
    if not seeds:
        raise ValueError("seeds is empty; give at least one non-negative integer seed")
    bad = [s for s in seeds if not isinstance(s, numbers.Integral) or _is_bool(s)
           or not 0 <= int(s) < _SEED_LIMIT]
    if bad:
        raise ValueError(f"seeds has {bad[:8]}; allowed: {_SEEDS_ALLOWED}")
    out = np.array([int(s) for s in seeds], dtype=np.int64)
    uniq, counts = np.unique(out, return_counts=True)
    if np.any(counts > 1):
        raise ValueError(f"seeds has duplicate values {uniq[counts > 1].tolist()}; each seed "
                         "must appear once")
    return out


def _memory_bytes():
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):   # pragma: no cover - not POSIX
        return 8 * 2 ** 30


def _max_runs(n_columns):
    """The most runs whose table fits in the memory budget of a sweep (the table is held in
    memory; see :data:`_TABLE_BYTES_PER_VALUE`)."""
    return max(1, int(_memory_bytes() * _TABLE_MEMORY_FRACTION)
               // (n_columns * _TABLE_BYTES_PER_VALUE))


def _check_size(names, values, n_seeds, n_columns):
    """Refuse a sweep whose table cannot fit in memory; return its run count and shape."""
    n_runs = math.prod(v.size for v in values) * (n_seeds or 1)
    shape = " x ".join(f"{v.size} {n}" for n, v in zip(names, values))
    shape = f"grid x seeds = {shape} x {n_seeds} seeds" if n_seeds else f"the grid = {shape}"
    table = n_runs * n_columns * _TABLE_BYTES_PER_VALUE
    if n_runs > _max_runs(n_columns):
        raise ValueError(f"{shape} = {n_runs:,} runs; their table would need "
                         f"about {table / 2 ** 30:.1f} GiB, more than {_TABLE_MEMORY_FRACTION:.0%} "
                         f"of this machine's {_memory_bytes() / 2 ** 30:.1f} GiB: split the "
                         "sweep (fewer grid values or seeds per call, one store each)")
    return n_runs, shape


def _announce_large(shape, n_runs, n_left, n_columns, scenario, simulate_runs):
    """Warn before a sweep estimated to take more than ten minutes in this process.

    The documented cost :data:`_RUN_STEP_SECONDS` screens the sweep for free; one that it
    estimates above a quarter of :data:`_LARGE_SWEEP_SECONDS` (runs may cost more than on the
    reference machine) is calibrated by timing a batch of its own
    runs of at most :data:`_CALIBRATION_STEPS` run-steps (after one run that loads the
    kernels), about 0.1 s, and is announced if the measured estimate is still above it.
    ``simulate_runs(m)`` simulates the sweep's first ``m`` runs.
    """
    steps = scenario.nsteps + 1
    if n_left * steps * _RUN_STEP_SECONDS * _SCREEN_MARGIN <= _LARGE_SWEEP_SECONDS:
        return
    m = min(n_left, _CHUNK_MAX, _CALIBRATION_STEPS // steps)
    if m >= 1:
        simulate_runs(1)                 # compile or load the kernels first
        t0 = time.perf_counter()
        simulate_runs(m)
        cost = (time.perf_counter() - t0) / (m * steps)
        how = f"measured on {m:,} of its runs here: {cost * 1e6:.3f} us per run-step"
    else:                                # one run alone would cost more than the budget
        cost = _RUN_STEP_SECONDS
        how = (f"at {cost * 1e6:.2f} us per run-step, measured on the 2-core reference "
               "machine (its runs are too long to calibrate cheaply)")
    seconds = n_left * steps * cost
    if seconds <= _LARGE_SWEEP_SECONDS:
        return
    left = "" if n_left == n_runs else f" ({n_left:,} of them left to run)"
    warnings.warn(f"a large sweep: {shape} = {n_runs:,} runs{left} of {steps:,} steps "
                  f"({n_left * steps:.2e} run-steps), a table of about "
                  f"{n_runs * n_columns * _TABLE_BYTES_PER_VALUE / 2 ** 20:,.0f} MiB; estimated "
                  f"{_duration(seconds)} in this process ({how}). With store=..., it can be "
                  "stopped and resumed.", UserWarning, stacklevel=3)


def _duration(seconds):
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 86400 * 2:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def _check_store_path(store):
    if not isinstance(store, (str, os.PathLike)) or not str(store).lower().endswith(".csv"):
        raise ValueError(f"store={store!r} must be None or the path of a .csv file")
    path = Path(store)
    try:
        for p in (path, Path(str(path) + ".meta.json"), Path(str(path) + ".manifest")):
            if p.is_dir():
                raise ValueError(f"store={str(store)!r}: {str(p)!r} is a directory; a store is "
                                 "the path of a .csv file (its metadata and manifest sit "
                                 "beside it)")
        for folder in path.parents:      # the nearest existing ancestor must be a folder
            if folder.exists():
                if not folder.is_dir():
                    raise ValueError(f"store={str(store)!r}: {str(folder)!r} is a file, not "
                                     "a folder; choose a path in a folder")
                break
    except OSError as e:                 # e.g. a folder on the way that may not be searched
        raise ValueError(f"store={str(store)!r} cannot be reached: {e.strerror}") from None
    return path


def _check_scenario(scenario):
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario={scenario!r} must be a usvlos Scenario")
    batch = [f"initial[{k!r}]" for k, v in scenario.initial.items() if np.ndim(v) == 1]
    if scenario.current is not None and scenario.current.batch_size is not None:
        batch.append("current")
    if not hasattr(scenario.speed, "mode") and np.ndim(scenario.speed) == 1:
        batch.append("speed")
    if batch:
        raise ValueError(f"scenario has per-run (array) entries {batch}; a sweep varies the "
                         "law parameters and the seed only: give the scenario scalars "
                         "(loop over scenarios to vary the rest)")


def _check_metric_options(scenario, t_start, eps):
    if t_start is not None:
        if (isinstance(t_start, (bool, np.bool_)) or not isinstance(t_start, numbers.Real)
                or not math.isfinite(t_start) or not 0.0 <= t_start < scenario.duration):
            raise ValueError(f"t_start={t_start!r} must be None or a time in [0, duration="
                             f"{scenario.duration!r}) s")
        t_start = float(t_start)
    if (isinstance(eps, (bool, np.bool_)) or not isinstance(eps, numbers.Real)
            or not math.isfinite(eps) or eps <= 0):
        raise ValueError(f"eps={eps!r} must be a finite settling band > 0 m")
    return t_start, float(eps)


def _product(values):
    mesh = np.meshgrid(*values, indexing="ij")
    return np.column_stack([m.ravel() for m in mesh])


def _check_law_values(cls, fixed, names, P, path):
    """Every grid combination must be accepted by the law and fit the path."""
    def build(columns):
        law = cls(**_law_arguments(cls, fixed, names, columns))
        law.check_path(path)
    try:
        build(P.T)
        return
    except ValueError:
        pass
    for i in range(P.shape[0]):          # find the first offending combination, scalar by scalar
        row = [float(x) for x in P[i]]
        try:
            build(row)
        except ValueError as e:
            combo = ", ".join(f"{n}={x!r}" for n, x in zip(names, row))
            raise ValueError(f"grid: {cls.name} rejects the combination {combo} (with fixed "
                             f"{fixed}): {e}") from None
    build(P.T)                           # pragma: no cover - rejected as a whole only


def _chunk_threads(n_chunks):
    """Threads to run a sweep's chunks on in this process: one per core (numba's thread
    count), when there are at least two chunks per thread (otherwise the last chunks would
    leave cores idle: the runs of each chunk are then shared over the cores instead)."""
    threads = numba.get_num_threads()
    return threads if n_chunks >= 2 * threads else 1


def default_chunk_size(scenario, n_runs):
    """The chunk size :func:`sweep` uses when ``chunk_size=None``.

    About two million integration steps per chunk (334 runs of 300 s at ``dt = 0.05``;
    smaller chunks measured slightly faster than large ones in this process, their arrays
    staying closer to the cache), but at least 50 and at most 2000 runs, at most what
    keeps a chunk's log and metric temporaries within about 256 MB (peak measured at 1.75
    times the log), and at most ``ceil(n_runs / 8)`` so that even a small sweep has 8 chunks
    to spread over an executor's workers and to resume from.

    Examples
    --------
    >>> import usvlos as ul
    >>> sc = ul.Scenario(vessel=ul.vessels.Otter(), path=ul.paths.Line((0, 0), (500, 0)),
    ...                  duration=300.0)
    >>> default_chunk_size(sc, 10_000), default_chunk_size(sc, 1000), default_chunk_size(sc, 5)
    (334, 125, 1)
    >>> default_chunk_size(sc.replace(duration=30.0), 10_000)
    1250
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario={scenario!r} must be a usvlos Scenario")
    if _is_bool(n_runs) or not isinstance(n_runs, numbers.Integral) or n_runs < 1:
        raise ValueError(f"n_runs={n_runs!r} must be an integer >= 1")
    rows = scenario.nsteps // scenario.log_every + 2
    per_run = rows * len(METRIC_COLUMNS) * _MEMORY_PER_LOGGED_VALUE
    cap = max(1, _CHUNK_MEMORY // per_run)
    work = min(_CHUNK_MAX, max(_CHUNK_MIN, -(-_CHUNK_STEPS // (scenario.nsteps + 1))))
    return int(max(1, min(cap, work, -(-n_runs // _CHUNK_TARGET_COUNT))))


# ----------------------------------------------------------------------------------------
# Fingerprint

def _canon(obj, where):
    """A JSON-able canonical form of scenario-like data (numbers as float, arrays as lists)."""
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, numbers.Real):
        return float(obj)
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in "biuf":
            raise ValueError(f"{where} is an array of {obj.dtype}; cannot fingerprint it")
        return {"shape": list(obj.shape), "values": obj.astype(float).ravel().tolist()}
    if isinstance(obj, (list, tuple)):
        return [_canon(x, f"{where}[{i}]") for i, x in enumerate(obj)]
    if isinstance(obj, dict):
        return {str(k): _canon(v, f"{where}[{k!r}]") for k, v in obj.items()}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {"type": f"{type(obj).__module__}.{type(obj).__qualname__}"}
        for f in dataclasses.fields(obj):
            out[f.name] = _canon(getattr(obj, f.name), f"{where}.{f.name}")
        return out
    raise ValueError(f"{where}={obj!r} cannot be fingerprinted (not a number, array or "
                     "dataclass); a sweep store needs a canonical description of it")


def _describe(scenario, key, cls, fixed, names, values, seeds, t_start, eps):
    import usvlos
    sc = _canon(scenario, "scenario")
    del sc["seed"]                       # the seeds are listed below
    if not sc["environment"]:            # no further elements: the description of before
        del sc["environment"]
    vessel = scenario.vessel
    controller = (None if vessel.controller_design is None
                  else vessel.controller_vector(scenario.controller))
    sc["kernel_inputs"] = {           # what the kernel receives, defaults resolved
        "vessel_params": _canon(vessel.params(), "vessel.params()"),
        "controller_params": _canon(controller, "controller.params()"),
        # the defining columns (the others are derived from them)
        "path_segments": _canon(scenario.path.segments[:, :N_DEFINING], "path.segments"),
        "path_closed": bool(scenario.path.closed),
        "path_length": float(scenario.path.length),
    }
    return {
        "usvlos_version": usvlos.__version__,
        "scenario": sc,
        # the code the law runs (its functions, the globals and helpers they read): a store
        # of a law whose code changed is another sweep
        "law": {"name": cls.__name__, "key": key, "fixed": fixed,
                "code": law_fingerprint(cls, portable=True)},
        "grid": [[n, v.tolist()] for n, v in zip(names, values)],
        "seeds": seeds.tolist(),
        "metrics": {"t_start": t_start, "eps": eps, "columns": list(METRICS),
                    "logged": list(METRIC_COLUMNS)},
    }


def _dumps(obj):
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _fingerprint(description, text=None):
    """SHA-256 of the canonical JSON of the description (``text``, when already made)."""
    return hashlib.sha256((_dumps(description) if text is None else text).encode()).hexdigest()


def _differences(old, new):
    """Names of the parts of two descriptions that differ (one level into the scenario)."""
    out = []
    for k in sorted(set(old) | set(new)):
        a, b = old.get(k), new.get(k)
        if _dumps(a) == _dumps(b):
            continue
        if k == "scenario" and isinstance(a, dict) and isinstance(b, dict):
            out += [f"scenario.{f}" for f in sorted(set(a) | set(b))
                    if _dumps(a.get(f)) != _dumps(b.get(f))]
        else:
            out.append(k)
    return out


# ----------------------------------------------------------------------------------------
# Stores

class _MemoryStore:
    done = frozenset()

    def __init__(self, columns):
        self.columns = columns
        self.frames = {}

    def rows(self, columns):
        return None

    def write(self, index, columns, rows=None):
        self.frames[index] = pd.DataFrame(columns)

    def flush(self):
        pass

    def read(self):
        if not self.frames:
            return pd.DataFrame({c: [] for c in self.columns})
        return pd.concat([self.frames[i] for i in sorted(self.frames)], ignore_index=True)

    def close(self):
        pass


def _write_json(path, obj, description_text=None):
    """Write ``obj`` as JSON atomically: a temporary file, fsync, ``os.replace``, fsync the
    folder. The top-level keys are laid out one a line, ``versions`` too; the description is
    written in its canonical form (sorted keys, compact: ``description_text`` when given), whose
    SHA-256 is the fingerprint, so that a million grid values cost ~20 bytes each."""
    def dump(key, o, depth):
        if key == "description":
            return description_text if description_text is not None else _dumps(o)
        if isinstance(o, dict) and o and depth < 2:
            pad = " " * (depth + 1)
            items = ",\n".join(f"{pad}{json.dumps(k)}: {dump(k, v, depth + 1)}"
                               for k, v in o.items())
            return "{\n" + items + "\n" + " " * depth + "}"
        return json.dumps(o, separators=(",", ":"), allow_nan=True)

    _replace_file(path, (dump(None, obj, 0) + "\n").encode())


def _write_all(fd, data, offset):
    view = memoryview(data)
    pos = 0
    while pos < len(data):
        pos += os.pwrite(fd, view[pos:], offset + pos)


class _CsvStore:
    """NAME.csv (rows, append only), NAME.csv.meta.json (description, written once) and
    NAME.csv.manifest (one line per complete chunk, append only); see the module docstring."""

    def __init__(self, path, description, description_text, columns, n_runs):
        self.path = Path(path)
        self.meta_path = Path(str(self.path) + ".meta.json")
        self.manifest_path = Path(str(self.path) + ".manifest")
        self.description = description
        self.description_text = description_text
        self.fingerprint = _fingerprint(description, description_text)
        self.columns = columns
        self.n_runs = n_runs
        self.header = (",".join(columns) + "\n").encode()
        self.manifest_header = (json.dumps({"format": STORE_FORMAT[0],
                                            "format_version": STORE_FORMAT[1],
                                            "fingerprint": self.fingerprint},
                                           separators=(",", ":")) + "\n").encode()
        self.fd = None               # the data file (locked)
        self.manifest_fd = None      # the manifest, O_APPEND (writing only)
        self.writable = False
        self.meta = None
        self.chunks = []             # verified manifest records, in file order
        self.stored_end = 0          # bytes of the data file written before this call
        self.end = 0                 # bytes of the data file that are verified or written
        self.frames = {}             # chunks computed by this call
        self.unsynced = False
        self.last_sync = time.monotonic()

    @property
    def name(self):
        return str(self.path)

    # -- opening -------------------------------------------------------------------------
    def open(self, chunk_size, default):
        """Check the fingerprint, verify the chunks; return the chunk size to use.

        A store that exists is first opened read-only under a shared lock: a complete and
        intact store is read without write access (read-only file systems, other users'
        files). Otherwise it is reopened for writing under an exclusive lock, checked again
        and repaired, and the missing chunks are appended.
        """
        try:
            why = None
            if self.meta_path.exists():
                state = self._inspect(chunk_size, writable=False)
                if state is not None and state["complete"]:
                    self._adopt(state)
                    return self.meta["chunk_size"]
                why = "it is incomplete" if state is None else state["why"]
                self.close()
            return self._open_for_writing(chunk_size, default, why)
        except BaseException:
            self.close()
            raise

    def _open_data(self, writable, why):
        flags = os.O_RDWR | os.O_CREAT if writable else os.O_RDONLY
        try:
            return os.open(self.path, flags, 0o644)
        except FileNotFoundError:
            if writable:
                raise
            return None
        except OSError as e:
            if e.errno not in _NO_ACCESS:
                raise
            if not writable:
                raise ValueError(f"store={self.name!r} cannot be read: {e.strerror}") from None
            if why is None:
                raise ValueError(f"store={self.name!r} cannot be created: {e.strerror}; choose "
                                 "a folder you can write to") from None
            raise ValueError(f"store={self.name!r} needs to be written ({why}) but cannot be: "
                             f"{e.strerror}; a complete store is read without write access, "
                             "this one must be completed where it can be written") from None

    def _lock(self, writable):
        if fcntl is None:                # pragma: no cover
            return
        try:
            fcntl.lockf(self.fd, (fcntl.LOCK_EX if writable else fcntl.LOCK_SH) | fcntl.LOCK_NB)
        except OSError:
            raise ValueError(f"store={self.name!r} is being written by another sweep, or read "
                             "while this one must write it (it is locked); wait for it or "
                             "choose another store") from None

    def _open_for_writing(self, chunk_size, default, why):
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ValueError(f"store={self.name!r}: its folder cannot be created: "
                             f"{e.strerror}") from None
        self.fd = self._open_data(True, why)
        self.writable = True
        self._lock(True)
        try:
            return self._prepare(chunk_size, default)
        except OSError as e:             # the data file can be written, not its neighbours
            if e.errno not in _NO_ACCESS:
                raise
            raise ValueError(f"store={self.name!r}: {Path(e.filename or self.path).name!r} "
                             f"cannot be written: {e.strerror}") from None

    def _prepare(self, chunk_size, default):
        """Under the exclusive lock: create the store, or verify, repair and convert it."""
        if self.meta_path.exists():
            state = self._inspect(chunk_size, writable=True)
            self._repair(state)
            self._adopt(state)
        else:
            if os.fstat(self.fd).st_size > 0:
                raise ValueError(f"store={self.name!r} exists but has no metadata "
                                 f"{self.meta_path.name}: it was not written by sweep() "
                                 "or its metadata was lost; delete it or choose another "
                                 "store")
            # manifest, then metadata, then the header: a bare header is never left alone,
            # and a manifest beside a metadata file always belongs to it
            _replace_file(self.manifest_path, self.manifest_header)
            self.meta = self._new_meta(chunk_size or default)
            _write_json(self.meta_path, self.meta, self.description_text)
            _write_all(self.fd, self.header, 0)
            os.fsync(self.fd)
            self.stored_end = self.end = len(self.header)
        self.manifest_fd = os.open(self.manifest_path, os.O_WRONLY | os.O_APPEND)
        return self.meta["chunk_size"]

    def _new_meta(self, chunk_size):
        import numba

        import usvlos
        return {
            "format": STORE_FORMAT[0], "format_version": STORE_FORMAT[1],
            "fingerprint": self.fingerprint, "data_file": self.path.name,
            "manifest_file": self.manifest_path.name,
            "columns": list(self.columns), "n_runs": self.n_runs, "chunk_size": chunk_size,
            "n_chunks": -(-self.n_runs // chunk_size),
            "versions": {"usvlos": usvlos.__version__, "numpy": np.__version__,
                         "pandas": pd.__version__, "numba": numba.__version__,
                         "python": sys.version.split()[0]},
            "description": self.description,
        }

    def _read_meta(self, chunk_size):
        try:
            meta = json.loads(self.meta_path.read_bytes())
            fmt, version = meta.get("format"), meta.get("format_version")
        except (OSError, ValueError, AttributeError):
            fmt = version = None
        if fmt != STORE_FORMAT[0] or version not in _READABLE_VERSIONS:
            known = " or ".join(f"v{v}" for v in _READABLE_VERSIONS)
            found = (f" (it says {fmt!r} v{version!r})" if fmt is not None or version is not None
                     else "")
            raise ValueError(f"store={self.name!r}: its metadata {self.meta_path.name} is not a "
                             f"readable {STORE_FORMAT[0]} {known} file{found}; delete the store "
                             "and its metadata to start over, or choose another store")
        if meta.get("fingerprint") != self.fingerprint:
            diff = _differences(meta.get("description", {}), self.description)
            raise ValueError(f"store={self.name!r} holds a different sweep (differs in: "
                             f"{', '.join(diff) or 'its description'}; fingerprint "
                             f"{str(meta.get('fingerprint'))[:12]} != {self.fingerprint[:12]}); "
                             "results are never mixed: choose another store, or delete it and "
                             f"{self.meta_path.name} to start over")
        if chunk_size is not None and chunk_size != meta["chunk_size"]:
            raise ValueError(f"chunk_size={chunk_size!r}: store={self.name!r} was written with "
                             f"chunk_size={meta['chunk_size']}; resume with that (or None)")
        return meta

    def _read_manifest(self):
        """The manifest's records up to the first line that is not a whole, valid record;
        with each its byte end in the manifest. None: no manifest of this sweep."""
        try:
            raw = self.manifest_path.read_bytes()
        except FileNotFoundError:
            return None
        if not raw.startswith(self.manifest_header):
            return None
        records, pos = [], len(self.manifest_header)
        while True:
            nl = raw.find(b"\n", pos)
            if nl < 0:
                break
            try:
                rec = json.loads(raw[pos:nl])
                ok = (isinstance(rec, dict) and set(rec) == _RECORD_KEYS
                      and all(isinstance(rec[k], int) and not isinstance(rec[k], bool)
                              for k in _RECORD_KEYS - {"sha256"})
                      and isinstance(rec["sha256"], str))
            except ValueError:
                ok = False
            if not ok:
                break
            records.append(rec)
            pos = nl + 1
        return records

    def _inspect(self, chunk_size, writable):
        """Read the metadata and manifest and verify the data file against them.

        Returns a dict: ``complete`` (nothing to compute, nothing to repair), ``why`` (what
        needs writing), ``meta``, ``keep`` (the verified records), ``end`` (bytes they cover),
        ``size``, ``lost`` (indices of records discarded) and ``manifest_ok``; or None when
        the data file does not exist (opened read-only).
        """
        meta = self._read_meta(chunk_size)
        if not writable:
            self.fd = self._open_data(False, None)
            if self.fd is None:
                return None
            self._lock(False)
        if meta["format_version"] == 1:
            records, manifest_ok = list(meta.get("chunks", [])), False
        else:
            records = self._read_manifest()
            manifest_ok = records is not None
            records = records or []
        size = os.fstat(self.fd).st_size
        head = os.pread(self.fd, len(self.header), 0)
        n_chunks, per = meta["n_chunks"], meta["chunk_size"]
        keep, end, seen = [], 0, set()
        if head != self.header:
            if not self.header.startswith(head):
                raise ValueError(f"store={self.name!r}: its header {head[:200]!r} does not "
                                 f"match its metadata {self.meta_path.name}; delete both to "
                                 "start over")
        else:
            end = len(self.header)
            for c in records:
                if (not isinstance(c, dict) or not isinstance(i := c.get("index"), int)
                        or not 0 <= i < n_chunks or i in seen
                        or c.get("rows") != min(per, self.n_runs - i * per)
                        or c.get("offset") != end or not isinstance(c.get("nbytes"), int)
                        or not 0 < c["nbytes"] <= size - end
                        or hashlib.sha256(os.pread(self.fd, c["nbytes"], end)).hexdigest()
                        != c.get("sha256")):
                    break
                keep.append(c)
                seen.add(i)
                end += c["nbytes"]
        lost = [c.get("index") if isinstance(c, dict) else c for c in records[len(keep):]]
        manifest_ok = manifest_ok and not lost
        if manifest_ok and meta["format_version"] != 1:   # no partial or stray line after them
            manifest_ok = (self.manifest_path.stat().st_size == len(self.manifest_header)
                           + sum(len(_record_line(c)) for c in keep))
        complete = (len(keep) == n_chunks and size == end and manifest_ok) or (
            meta["format_version"] == 1 and len(keep) == n_chunks and size == end and not lost)
        if len(keep) < n_chunks:
            why = f"it holds {len(keep)} of its {n_chunks} chunks"
        else:
            why = "it needs repair (stray bytes or manifest lines)"
        return dict(complete=complete, why=why, meta=meta, keep=keep, end=end, size=size,
                    lost=lost, manifest_ok=manifest_ok)

    def _repair(self, state):
        """Cut what is not verified, then write the manifest anew when it is not exactly the
        verified records (a format-1 store is converted to the current format here)."""
        end, lost, size = state["end"], state["lost"], state["size"]
        if lost or size != end:
            what = (f"chunks {lost} (truncated or corrupt) and everything written after them"
                    if lost else f"{size - end} bytes of an incomplete chunk")
            warnings.warn(f"store={self.name!r}: discarding {what}; they are recomputed",
                          UserWarning, stacklevel=5)
        if size != end:
            os.ftruncate(self.fd, end)
        if end < len(self.header):       # empty, or stopped inside the header
            _write_all(self.fd, self.header, 0)
            state["end"] = len(self.header)
        if size != end or end < len(self.header):
            os.fsync(self.fd)
        if not state["manifest_ok"]:
            _replace_file(self.manifest_path, self.manifest_header
                              + b"".join(_record_line(c) for c in state["keep"]))
        if state["meta"]["format_version"] != STORE_FORMAT[1]:
            meta = {}
            for k, v in state["meta"].items():   # the layout of a new store's metadata
                if k != "chunks":
                    meta[k] = STORE_FORMAT[1] if k == "format_version" else v
                if k == "data_file":
                    meta["manifest_file"] = self.manifest_path.name
            _write_json(self.meta_path, meta)
            state["meta"] = meta

    def _adopt(self, state):
        self.meta = state["meta"]
        self.chunks = list(state["keep"])
        self.stored_end = self.end = state["end"]

    # -- writing -------------------------------------------------------------------------
    @property
    def done(self):
        return frozenset(c["index"] for c in self.chunks)

    def rows(self, columns):
        """The rows of ``columns`` as the store writes them (any thread may format them)."""
        return _csv_bytes(columns)

    def write(self, index, columns, rows=None):
        """Append the rows of ``columns`` (a mapping of the columns to arrays; ``rows``,
        their :meth:`rows` if already formatted) and their manifest record."""
        frame = pd.DataFrame(columns)
        data = self.rows(columns) if rows is None else rows
        _write_all(self.fd, data, self.end)
        record = {"index": int(index), "offset": self.end, "nbytes": len(data),
                  "rows": len(frame), "sha256": hashlib.sha256(data).hexdigest()}
        line = _record_line(record)
        written = os.write(self.manifest_fd, line)   # O_APPEND: one write, one line
        if written != len(line):                       # pragma: no cover - regular files
            os.write(self.manifest_fd, line[written:])
        self.end += len(data)
        self.chunks.append(record)
        self.frames[index] = frame
        self.unsynced = True
        if time.monotonic() - self.last_sync >= _FSYNC_SECONDS:
            self.flush()

    def flush(self):
        """fsync the data, then the manifest (a record never names rows not on disk for
        long; the verification on resume catches whatever a power cut reorders)."""
        if self.writable and self.unsynced:
            os.fsync(self.fd)
            os.fsync(self.manifest_fd)
            self.unsynced = False
        self.last_sync = time.monotonic()

    def read(self):
        parts = []
        if self.stored_end > len(self.header):    # rows stored before this call
            raw = os.pread(self.fd, self.stored_end, 0)   # through the locked descriptor
            dtypes = {c: "float64" for c in self.columns}
            dtypes.update(run="int64", seed="int64")
            # exact float round trip: pandas >= 3 parses exactly by default (and deprecates
            # the option), older pandas needs float_precision="round_trip"
            exact = ({} if int(pd.__version__.split(".")[0]) >= 3
                     else {"float_precision": "round_trip"})
            parts.append(pd.read_csv(io.BytesIO(raw), dtype=dtypes, **exact))
        parts += [self.frames[i] for i in sorted(self.frames)]
        if not parts:                             # pragma: no cover - n_runs >= 1
            return pd.DataFrame({c: [] for c in self.columns})
        return parts[0] if len(parts) == 1 else pd.concat(parts, ignore_index=True)

    def close(self):
        for attr in ("manifest_fd", "fd"):        # the data file last: it holds the lock
            fd = getattr(self, attr)
            if fd is None:
                continue
            try:
                if self.writable and self.unsynced:
                    os.fsync(fd)
            except OSError:                       # pragma: no cover - best effort on errors
                pass
            os.close(fd)
            setattr(self, attr, None)
        self.unsynced = False


def _record_line(record):
    return (json.dumps({k: record[k] for k in _RECORD_ORDER}, separators=(",", ":"))
            + "\n").encode()


def _replace_file(path, data):
    """Replace ``path`` by ``data`` atomically (temporary file, fsync, rename, fsync folder)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    _fsync_dir(path.parent)


_RECORD_ORDER = ("index", "offset", "nbytes", "rows", "sha256")
_RECORD_KEYS = frozenset(_RECORD_ORDER)


def _fsync_dir(path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:                      # pragma: no cover - e.g. Windows
        return
    try:
        os.fsync(fd)
    except OSError:                      # pragma: no cover
        pass
    finally:
        os.close(fd)


# ----------------------------------------------------------------------------------------
# The sweep

def sweep(scenario, law="vfalos", grid=None, *, seeds=None, store=None, executor=None,
          progress=True, chunk_size=None, t_start=None, eps=0.5, fixed=None, timeout=None):
    """Run a law's parameter grid times seeds on a scenario; one row of metrics per run.

    Parameters
    ----------
    scenario : Scenario
        Everything held fixed; its entries must be scalars (no per-run arrays).
    law : str or law class
        A name of :data:`usvlos.guidance.LAWS` (case-insensitive), ``"package.module:ClassName"``
        or a law class (registered or not; a user's law declared at the top level of a module
        or notebook).
    grid : dict
        Law parameter -> 1-D sequence of real numbers (finite, distinct; not booleans or
        strings), or of True / False for an on/off parameter (e.g. TLOS ``arc_min``, tabled
        as 1.0 / 0.0). The full Cartesian product is run, in the order of the dict (first
        parameter slowest).
    seeds : int or sequence of int, optional
        Distinct seeds ``0 <= seed < 2**53`` in an ordered sequence (a list, tuple, array or
        ``range``, which is checked without being enumerated; not a set), each combination
        of the grid is run with every one (the seed varies fastest). Default: the scenario's
        seed (one integer, or its 1-D array). Given, they replace the scenario's (scalar)
        seed.
    store : str or path-like, optional
        A ``.csv`` file: results are appended as each chunk completes, and a sweep called
        again with the same store resumes (see the module docstring); a complete store is
        read without write access. Its parent directory is created. None: keep the results
        in memory only.
    executor : concurrent.futures.Executor, optional
        None (default): run the chunks in this process on all cores (a chunk per core at
        a time, or each chunk's runs shared over the cores when there are fewer than two
        chunks per core); written in chunk order.
        Otherwise the chunks are submitted to it (``ProcessPoolExecutor``, a dask client's
        ``get_executor()``, ...) and written as they complete. A chunk that fails there (a
        worker that died: ``BrokenProcessPool``, a lost dask worker) stops the sweep with a
        :class:`SweepError` naming the chunk; the store keeps every chunk written before.
    timeout : float, optional
        With an executor: seconds to wait for the next chunk to complete before the sweep
        stops with a :class:`SweepError` (a cluster whose workers died without a word, a
        dask worker without a nanny). None (default): the larger of
        :data:`EXECUTOR_TIMEOUT_FLOOR` (a worker's first compilation fits in it) and fifty
        times a chunk's time at the documented cost per run-step; ``math.inf``: wait as long
        as it takes.
    progress : bool
        Show a progress bar (runs/s, time left) on stderr.
    chunk_size : int, optional
        Runs per batch call of the simulator; default :func:`default_chunk_size`, or the
        store's when resuming.
    t_start, eps : metric options of :meth:`usvlos.simulate.Result.metrics`.
    fixed : dict, optional
        Law parameters held constant (scalars); the others take the law's defaults.

    Returns
    -------
    pandas.DataFrame
        One row per run, indexed by the run number: the grid parameters, ``seed`` and the
        metric columns of :data:`usvlos.metrics.METRICS`. Its ``attrs["sweep"]`` holds the
        law, the fixed parameters and the fingerprint.

    Raises
    ------
    ValueError
        Bad arguments (checked before any run and before the store is touched: a store path
        that is a folder or lies under a file, a table too large for the memory ...), a
        store that holds a different sweep or another format, or one that must be written
        but cannot be (read-only, another user's).

    Warns
    -----
    UserWarning
        Before a sweep estimated to take more than ten minutes (its size and estimated
        time); when a store's damaged or incomplete chunks are discarded.
    SweepError
        A run's state became non-finite; completed chunks stay in the store.

    Examples
    --------
    >>> import usvlos as ul
    >>> sc = ul.Scenario(vessel=ul.vessels.Otter(), path=ul.paths.Line((0, 0), (200, 0)),
    ...                  duration=30.0, speed=1.5, initial=dict(y=5.0),
    ...                  noise=ul.SensorNoise(position_std=0.2))
    >>> table = sweep(sc, "alos", grid=dict(delta=[4.0, 8.0]), seeds=[0, 1],
    ...               fixed=dict(gamma=0.002), t_start=10.0, progress=False)
    >>> print(table[["delta", "seed", "iae", "max_abs_ye"]].round(3).to_string(index=False))
     delta  seed   iae  max_abs_ye
       4.0     0 4.972       1.202
       4.0     1 5.238       1.168
       8.0     0 8.141       0.901
       8.0     1 7.909       0.926

    With a store, a second call (or one after an interruption) reads what is done:

    >>> import pathlib, shutil, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> kw = dict(grid=dict(delta=[4.0, 8.0]), seeds=[0, 1], fixed=dict(gamma=0.002),
    ...           t_start=10.0, progress=False, store=folder / "alos.csv")
    >>> first = sweep(sc, "alos", **kw)
    >>> again = sweep(sc, "alos", **kw)            # complete: nothing is simulated
    >>> again.equals(first), again.equals(table)
    (True, True)
    >>> sorted(p.name for p in folder.iterdir())
    ['alos.csv', 'alos.csv.manifest', 'alos.csv.meta.json']
    >>> shutil.rmtree(folder)
    """
    # -- everything is checked before the first run and before the store is touched
    _check_scenario(scenario)
    key, cls = _resolve_law(law)
    n_columns = 3 + len(_law_fields(cls)) + len(METRICS)      # an upper bound before the grid
    limit = _max_runs(n_columns)
    names, values = _check_grid(cls, grid, limit)
    fixed = _check_fixed(cls, fixed, names)
    n_combos = math.prod(v.size for v in values)
    if n_combos > limit:
        _check_size(names, values, None, n_columns)            # raises, naming the sizes
    seeds = _check_seeds(seeds, scenario, max(1, limit // n_combos))
    t_start, eps = _check_metric_options(scenario, t_start, eps)
    if not isinstance(progress, (bool, np.bool_)):
        raise ValueError(f"progress={progress!r} must be True or False")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise ValueError(f"executor={executor!r} must be None or a concurrent.futures."
                         "Executor (something with .submit)")
    if chunk_size is not None and (isinstance(chunk_size, (bool, np.bool_))
                                   or not isinstance(chunk_size, numbers.Integral)
                                   or chunk_size < 1):
        raise ValueError(f"chunk_size={chunk_size!r} must be None or an integer >= 1 (runs)")
    if timeout is not None and (isinstance(timeout, (bool, np.bool_))
                                or not isinstance(timeout, numbers.Real)
                                or math.isnan(timeout) or timeout <= 0):
        raise ValueError(f"timeout={timeout!r} must be None, a number of seconds > 0 or "
                         "math.inf")
    if store is not None:
        _check_store_path(store)
    columns = ("run",) + names + ("seed",) + tuple(METRICS)
    n_runs, shape = _check_size(names, values, seeds.size, len(columns))
    P = _product(values)
    _check_law_values(cls, fixed, names, P, scenario.path)
    n_seeds = seeds.size
    description = _describe(scenario, key, cls, fixed, names, values, seeds, t_start, eps)
    description_text = _dumps(description) if store is not None else None
    fingerprint = _fingerprint(description, description_text)

    requested = None if chunk_size is None else int(chunk_size)
    default = default_chunk_size(scenario, n_runs)
    if store is None:
        st = _MemoryStore(columns)
        size = requested or default
    else:
        st = _CsvStore(store, description, description_text, columns, n_runs)
        size = st.open(requested, default)
    if executor is not None:
        timeout = _executor_timeout(timeout, size, scenario.nsteps + 1)
    try:
        n_chunks = -(-n_runs // size)
        done = st.done
        todo = [i for i in range(n_chunks) if i not in done]

        def runs_of(i):
            return np.arange(i * size, min((i + 1) * size, n_runs))

        def job_of(r, parallel):
            return (scenario, key, fixed, names, P[r // n_seeds], seeds[r % n_seeds], t_start,
                    eps, parallel, int(r[0]))

        def job(i, parallel):
            return job_of(runs_of(i), parallel)

        def columns_of(i, metrics):
            r = runs_of(i)
            metrics = np.asarray(metrics, dtype=float)
            if metrics.shape != (r.size, len(METRICS)):
                raise RuntimeError(f"chunk {i} returned metrics of shape {metrics.shape}, "
                                   f"expected {(r.size, len(METRICS))}")
            data = {"run": r}
            for j, n in enumerate(names):
                data[n] = P[r // n_seeds, j]
            data["seed"] = seeds[r % n_seeds]
            for j, m in enumerate(METRICS):
                data[m] = metrics[:, j]
            return data

        def finish(i, metrics):
            write(i, columns_of(i, metrics))

        def write(i, data, rows=None):
            st.write(i, data, rows)
            bar.update(data["run"].size)

        def on_thread(i):
            """A chunk's run and its rows' formatting, on a thread of the pool."""
            data = columns_of(i, _run_chunk(*job(i, False)))
            return data, st.rows(data)

        n_done = sum(runs_of(i).size for i in done)
        _announce_large(shape, n_runs, n_runs - n_done, len(columns), scenario,
                        lambda m: _run_chunk(*job_of(np.arange(m), True)))
        from tqdm import tqdm

        with tqdm(total=n_runs, initial=n_done, unit="run", desc=f"sweep {cls.name}",
                  file=sys.stderr, disable=not progress, dynamic_ncols=True) as bar:
            threads = _chunk_threads(len(todo))     # without an executor
            if executor is not None:
                futures = {}
                n_written = [len(done)]

                def stopped(why):
                    return SweepError(
                        f"{why}; the sweep stopped with {n_written[0]} of {n_chunks} chunks "
                        "in the store" + (f" {st.name!r} (run it again to resume)"
                                          if store is not None else ""))
                try:
                    for i in todo:
                        futures[executor.submit(_run_chunk, *job(i, False))] = i
                    pending = set(futures)
                    while pending:
                        complete, pending = cf.wait(pending, timeout=timeout,
                                                    return_when=cf.FIRST_COMPLETED)
                        if not complete:
                            raise stopped(f"no chunk completed in timeout={timeout!r} s; the "
                                          "executor's workers may have died or be stuck")
                        for fut in sorted(complete, key=futures.get):
                            i = futures[fut]
                            try:
                                metrics = fut.result()
                            except (SweepError, ValueError):
                                raise
                            except Exception as e:       # the executor's failure
                                raise stopped(f"chunk {i} failed on the executor "
                                              f"({type(e).__name__}: {e}); a worker may have "
                                              "died") from e
                            finish(i, metrics)
                            n_written[0] += 1
                finally:
                    for fut in futures:
                        fut.cancel()
            elif threads == 1:
                for i in todo:
                    finish(i, _run_chunk(*job(i, True)))
            else:
                # one chunk per core at a time, each on one thread: no core waits for the
                # other at the end of every chunk; written in chunk order (the same bytes)
                _engine.engine(cls, type(scenario.vessel))     # its loop loaded once
                with cf.ThreadPoolExecutor(threads) as pool:
                    queued = collections.deque()             # two chunks a thread in flight
                    try:
                        for i in todo:
                            queued.append((i, pool.submit(on_thread, i)))
                            if len(queued) == 2 * threads:
                                i_done, fut = queued.popleft()
                                write(i_done, *fut.result())
                        while queued:
                            i_done, fut = queued.popleft()
                            write(i_done, *fut.result())
                    finally:
                        for _, fut in queued:
                            fut.cancel()
        st.flush()
        table = st.read()
    finally:
        st.close()

    table = table.sort_values("run", kind="stable").reset_index(drop=True)
    if not np.array_equal(table["run"].to_numpy(), np.arange(n_runs)):   # pragma: no cover
        raise RuntimeError(f"sweep store {store!r} does not hold every run exactly once")
    table = table.set_index("run")
    table.index = pd.RangeIndex(n_runs, name="run")
    table.attrs["sweep"] = {"law": cls.__name__, "fixed": dict(fixed),
                            "fingerprint": fingerprint, "chunk_size": size}
    return table
