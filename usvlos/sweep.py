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
import math
import numbers
import sys
import time
import warnings

import numba
import numpy as np

from usvlos import _engine
from usvlos._engine import STATUS
from usvlos._lazy import pandas as pd
from usvlos._sweep_store import (
    STORE_FORMAT,
    _CsvStore,
    _describe,
    _dumps,
    _fingerprint,
    _MemoryStore,
)
from usvlos._sweep_validate import (
    _TABLE_BYTES_PER_VALUE,
    _check_fixed,
    _check_grid,
    _check_law_values,
    _check_metric_options,
    _check_scenario,
    _check_seeds,
    _check_size,
    _check_store_path,
    _is_bool,
    _law_arguments,
    _law_fields,
    _max_runs,
    _product,
    _resolve_law,
)
from usvlos.guidance.law import law_class
from usvlos.metrics import METRICS
from usvlos.simulate import (
    METRIC_COLUMNS,
    RUN_STEP_SECONDS,
    Scenario,
    SimulationError,
    simulate,
)

__all__ = ["sweep", "default_chunk_size", "SweepError", "STORE_FORMAT",
           "EXECUTOR_TIMEOUT_FLOOR"]


_CHUNK_STEPS = 2_000_000      # integration steps (runs x steps) per chunk: ~0.5-1 s of work
_CHUNK_MIN = 50               # runs
_CHUNK_MAX = 2000             # runs
_CHUNK_TARGET_COUNT = 8       # at least this many chunks (executor balance, resume grain)
_CHUNK_MEMORY = 256 * 2 ** 20  # bytes of log and metric temporaries per chunk
_MEMORY_PER_LOGGED_VALUE = 2 * 8   # bytes: the float64 log and the metrics' temporaries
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
