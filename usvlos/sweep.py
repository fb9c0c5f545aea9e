"""Parameter sweeps: a guidance law's parameter grid times seeds, chunked and resumable.

:func:`sweep` runs the full Cartesian product of a grid of law parameters times a list of
seeds on one :class:`~usvlos.simulate.Scenario` and returns one row of metrics per run. The
runs are cut into chunks, each simulated as ONE batch call of :func:`usvlos.simulate`
(logging only :data:`usvlos.simulate.METRIC_COLUMNS`), either in this process (the numba
kernel spreads a chunk over the cores) or on any :class:`concurrent.futures.Executor`
(a ``ProcessPoolExecutor``, or ``client.get_executor()`` of a dask.distributed client).

Run order
    Run ``i`` is the ``i``-th element of ``itertools.product(*grid.values(), seeds)``: the
    first grid parameter varies slowest, the seed fastest. Chunk ``c`` holds runs
    ``c * chunk_size`` to ``(c + 1) * chunk_size - 1``. The table is sorted by run, whatever
    the chunk size, the executor or the order in which the chunks completed; each run is
    independent of the others, so the values do not depend on them either.

Store (``store="NAME.csv"``)
    ``NAME.csv`` holds the rows: a header written once, then the chunks appended in the
    order they complete (columns ``run``, the grid parameters, ``seed``, the metrics; floats
    written exactly, ``repr``-style, NaN as an empty field). Beside it ``NAME.csv.meta.json``
    holds the fingerprint of the sweep, its canonical description (every field of the
    scenario, vessel, path segments, current, controller ... as they are and as the kernel
    receives them; the law, its fixed parameters with the defaults filled in, the grid, the
    seeds, ``t_start``, ``eps``, the metric columns and the usvlos version), the chunk size,
    and the manifest: for each complete chunk its index, byte offset, length, row count and
    SHA-256. A chunk's rows are appended and flushed to disk (``fsync``) before the manifest
    is replaced atomically (temporary file + ``os.replace``), so the manifest only ever
    names chunks that are wholly on disk.

Resume
    Called again with the same store, :func:`sweep` refuses it if the fingerprint differs
    (the message names what differs), otherwise checks every chunk of the manifest against
    its offset, length and SHA-256, discards (with a warning) a chunk that is truncated or
    corrupt together with everything written after it, and any bytes written after the last
    complete chunk (a chunk in flight when the process was stopped), and computes only the
    chunks that are missing. A store is locked (``fcntl.lockf``) while a sweep writes it, so
    two sweeps cannot mix their rows.

Failures
    A run whose state becomes non-finite stops the sweep with :class:`SweepError` naming the
    run and its parameters; the chunks completed so far stay in the store.

Parallelism
    With ``executor=None`` (the default) the chunks run one after another in this process and
    the kernel's ``prange`` spreads each over every core numba may use. A chunk sent to an
    executor runs the serial kernel instead (one thread per task whatever the worker's numba
    settings, the same effect as ``numba.set_num_threads(1)`` in each worker and safe in
    forked workers), so a pool of P processes uses P cores without oversubscription; a thread
    pool gains nothing (the kernel holds the GIL). On the 2-core reference machine (shared
    with other jobs) a sweep of 10,000 runs of 300 s took 10.4 s at best, 12.6 s median, in
    this process and 10.2 s at best, 16.9 s median, on a ``ProcessPoolExecutor(2)`` (seven
    runs each), the pool using 12 % more CPU time (18.8 s against 21.0 s, median) for its
    processes and pickling; the tables were identical to the last bit. Hence the default;
    executors pay off with more cores or machines (dask.distributed).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import io
import json
import math
import numbers
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from usvlos.control import default_controller
from usvlos.guidance.law import law_class
from usvlos.guidance.laws import LAWS, GuidanceLaw
from usvlos.metrics import METRICS
from usvlos.simulate import METRIC_COLUMNS, Scenario, SimulationError, simulate
from usvlos.vessels import Vessel3DOF

try:                                     # POSIX record locks; not on Windows
    import fcntl
except ImportError:                      # pragma: no cover
    fcntl = None

__all__ = ["sweep", "default_chunk_size", "SweepError", "STORE_FORMAT"]

#: name and version of the store layout, written into every store's metadata
STORE_FORMAT = ("usvlos.sweep.csv", 1)

_CHUNK_STEPS = 2_000_000      # integration steps (runs x steps) per chunk: ~0.5-1 s of work
_CHUNK_MIN = 50               # runs
_CHUNK_MAX = 2000             # runs
_CHUNK_TARGET_COUNT = 8       # at least this many chunks (executor balance, resume grain)
_CHUNK_MEMORY = 256 * 2 ** 20  # bytes of log and metric temporaries per chunk
_MEMORY_PER_LOGGED_VALUE = 2 * 8   # bytes: the float64 log and the metrics' temporaries
_SEED_LIMIT = 2 ** 53         # seeds stay exact in float64 tables (CSV readers, pandas)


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
        True: the parallel kernel (numba prange over the runs); False: the serial kernel,
        one thread, for executor workers.
    first_run : int
        Global index of the chunk's first run (for error messages).
    """
    cls = law_class(law)
    params = dict(fixed)
    for j, name in enumerate(names):
        params[name] = np.asarray(values[:, j], dtype=float)
    runs = scenario.replace(seed=np.asarray(seeds, dtype=np.int64))
    try:
        res = simulate(runs, cls(**params), columns=METRIC_COLUMNS, parallel=parallel)
    except SimulationError as e:
        status = e.result.status
        bad = int(np.flatnonzero(status[:, 1] >= 0)[0])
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


def _check_grid(cls, grid):
    allowed = _law_fields(cls)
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
        if isinstance(v, (str, bytes)) or np.ndim(v) != 1:
            raise ValueError(f"grid[{name!r}]={v!r} must be a 1-D sequence of numbers (put a "
                             "constant parameter in fixed=)")
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"grid[{name!r}]={v!r} must be a 1-D sequence of real "
                             "numbers") from None
        if np.iscomplexobj(np.asarray(v)):
            raise ValueError(f"grid[{name!r}]={v!r} must be real numbers")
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
        if isinstance(v, (bool, np.bool_)):         # a switch stays a bool
            out[f.name] = bool(v)
            continue
        if np.ndim(v) != 0 or isinstance(v, (str, bytes)):
            raise ValueError(f"fixed[{f.name!r}]={v!r} must be a scalar (sweep a parameter "
                             "through grid=)")
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"fixed[{f.name!r}]={v!r} must be a real number") from None
        if not math.isfinite(fv):
            raise ValueError(f"fixed[{f.name!r}]={v!r} must be finite")
        out[f.name] = fv
    return out


def _check_seeds(seeds, scenario):
    if seeds is None:
        s = np.asarray(scenario.seed)
        seeds = [int(scenario.seed)] if s.ndim == 0 else s.tolist()
    elif np.ndim(scenario.seed) == 1:
        raise ValueError(f"seeds={seeds!r} and the scenario's seed array "
                         f"{np.asarray(scenario.seed).tolist()} both give seeds; give one of them")
    if isinstance(seeds, (str, bytes)) or np.ndim(seeds) > 1:
        raise ValueError(f"seeds={seeds!r} must be a 1-D sequence of non-negative integers")
    try:
        seeds = list(seeds) if np.ndim(seeds) == 1 or not np.isscalar(seeds) else [seeds]
    except TypeError:
        raise ValueError(f"seeds={seeds!r} must be a sequence of non-negative integers") from None
    if not seeds:
        raise ValueError("seeds is empty; give at least one non-negative integer seed")
    bad = [s for s in seeds if not isinstance(s, numbers.Integral) or isinstance(s, (bool, np.bool_))
           or not 0 <= int(s) < _SEED_LIMIT]
    if bad:
        raise ValueError(f"seeds has {bad[:8]}; allowed: integers 0 <= seed < 2**53 (so "
                         "that they stay exact in float tables)")
    out = np.array([int(s) for s in seeds], dtype=np.int64)
    uniq, counts = np.unique(out, return_counts=True)
    if np.any(counts > 1):
        raise ValueError(f"seeds has duplicate values {uniq[counts > 1].tolist()}; each seed "
                         "must appear once")
    return out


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
        law = cls(**fixed, **dict(zip(names, columns)))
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
    vessel = scenario.vessel
    controller = scenario.controller
    if controller is None and isinstance(vessel, Vessel3DOF):
        controller = default_controller(vessel)
    sc["kernel_inputs"] = {           # what the kernel receives, defaults resolved
        "vessel_params": _canon(vessel.params(), "vessel.params()"),
        "controller_params": _canon(controller.params() if controller is not None else None,
                                    "controller.params()"),
        "path_segments": _canon(scenario.path.segments, "path.segments"),
        "path_closed": bool(scenario.path.closed),
        "path_length": float(scenario.path.length),
    }
    return {
        "usvlos_version": usvlos.__version__,
        "scenario": sc,
        "law": {"name": cls.__name__, "key": key, "fixed": fixed},
        "grid": [[n, v.tolist()] for n, v in zip(names, values)],
        "seeds": seeds.tolist(),
        "metrics": {"t_start": t_start, "eps": eps, "columns": list(METRICS),
                    "logged": list(METRIC_COLUMNS)},
    }


def _dumps(obj):
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _fingerprint(description):
    return hashlib.sha256(_dumps(description).encode()).hexdigest()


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

    def write(self, index, frame):
        self.frames[index] = frame

    def read(self):
        if not self.frames:
            return pd.DataFrame({c: [] for c in self.columns})
        return pd.concat([self.frames[i] for i in sorted(self.frames)], ignore_index=True)

    def close(self):
        pass


class _CsvStore:
    """Rows in NAME.csv (append only), fingerprint and manifest in NAME.csv.meta.json."""

    def __init__(self, path, description, columns, n_runs):
        self.path = Path(path)
        self.meta_path = Path(str(self.path) + ".meta.json")
        self.description = description
        self.fingerprint = _fingerprint(description)
        self.columns = columns
        self.n_runs = n_runs
        self.header = (",".join(columns) + "\n").encode()
        self.fd = None
        self.meta = None

    # -- opening -------------------------------------------------------------------------
    def open(self, chunk_size, default):
        """Lock, check the fingerprint, verify the chunks; return the chunk size to use."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            self._lock()
            if self.meta_path.exists():
                chunk_size = self._resume(chunk_size)
            else:
                if os.fstat(self.fd).st_size > 0:
                    raise ValueError(f"store={str(self.path)!r} exists but has no metadata "
                                     f"{self.meta_path.name}: it was not written by sweep() "
                                     "or its metadata was lost; delete it or choose another "
                                     "store")
                chunk_size = chunk_size or default
                self.meta = self._new_meta(chunk_size)
                self._write_meta()       # metadata first: a bare header is never left alone
                self._write_header()
        except BaseException:
            self.close()
            raise
        return chunk_size

    def _lock(self):
        if fcntl is None:                # pragma: no cover
            return
        try:
            fcntl.lockf(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ValueError(f"store={str(self.path)!r} is being written by another sweep "
                             "(it is locked); wait for it or choose another store") from None

    def _new_meta(self, chunk_size):
        import numba
        import usvlos
        return {
            "format": STORE_FORMAT[0], "format_version": STORE_FORMAT[1],
            "fingerprint": self.fingerprint, "data_file": self.path.name,
            "columns": list(self.columns), "n_runs": self.n_runs, "chunk_size": chunk_size,
            "n_chunks": -(-self.n_runs // chunk_size),
            "versions": {"usvlos": usvlos.__version__, "numpy": np.__version__,
                         "pandas": pd.__version__, "numba": numba.__version__,
                         "python": sys.version.split()[0]},
            "description": self.description,
            "chunks": [],
        }

    def _resume(self, chunk_size):
        name = str(self.path)
        try:
            meta = json.loads(self.meta_path.read_text())
            ok = (meta.get("format"), meta.get("format_version")) == STORE_FORMAT
        except (OSError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"store={name!r}: its metadata {self.meta_path.name} is not a "
                             f"readable {STORE_FORMAT[0]} v{STORE_FORMAT[1]} file; delete the "
                             "store and its metadata to start over, or choose another store")
        if meta["fingerprint"] != self.fingerprint:
            diff = _differences(meta.get("description", {}), self.description)
            raise ValueError(f"store={name!r} holds a different sweep (differs in: "
                             f"{', '.join(diff) or 'its description'}; fingerprint "
                             f"{meta['fingerprint'][:12]} != {self.fingerprint[:12]}); results "
                             "are never mixed: choose another store, or delete it and "
                             f"{self.meta_path.name} to start over")
        if chunk_size is not None and chunk_size != meta["chunk_size"]:
            raise ValueError(f"chunk_size={chunk_size!r}: store={name!r} was written with "
                             f"chunk_size={meta['chunk_size']}; resume with that (or None)")
        self.meta = meta
        self._verify()
        return meta["chunk_size"]

    def _verify(self):
        """Keep the chunks that are wholly on disk; cut off everything after the first bad one."""
        size = os.fstat(self.fd).st_size
        head = os.pread(self.fd, len(self.header), 0)
        chunks = self.meta["chunks"]
        if head != self.header:
            if not self.header.startswith(head):
                raise ValueError(f"store={str(self.path)!r}: its header {head[:200]!r} does not "
                                 f"match its metadata {self.meta_path.name}; delete both to "
                                 "start over")
            keep, end = [], 0            # empty or truncated inside the header
        else:
            keep, end = [], len(self.header)
            for c in chunks:
                if (c["offset"] != end or c["offset"] + c["nbytes"] > size
                        or hashlib.sha256(os.pread(self.fd, c["nbytes"], c["offset"])).hexdigest()
                        != c["sha256"]):
                    break
                keep.append(c)
                end += c["nbytes"]
        lost = [c["index"] for c in chunks[len(keep):]]
        if lost or size != end:
            what = (f"chunks {lost} (truncated or corrupt) and everything written after them"
                    if lost else f"{size - end} bytes of an incomplete chunk")
            warnings.warn(f"store={str(self.path)!r}: discarding {what}; they are recomputed",
                          UserWarning, stacklevel=4)
            os.ftruncate(self.fd, end)
            if end == 0:
                self._write_header()
            os.fsync(self.fd)
            if lost:
                self.meta["chunks"] = keep
                self._write_meta()

    # -- writing -------------------------------------------------------------------------
    def _write_header(self):
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, self.header, 0)
        os.fsync(self.fd)

    def _write_meta(self):
        tmp = self.meta_path.with_name(f".{self.meta_path.name}.{os.getpid()}.tmp")
        with open(tmp, "w") as f:
            json.dump(self.meta, f, indent=1, allow_nan=True)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.meta_path)
        _fsync_dir(self.meta_path.parent)

    @property
    def done(self):
        return frozenset(c["index"] for c in self.meta["chunks"])

    def write(self, index, frame):
        data = frame.to_csv(header=False, index=False, lineterminator="\n").encode()
        offset = os.fstat(self.fd).st_size
        view = memoryview(data)
        pos = 0
        while pos < len(data):
            pos += os.pwrite(self.fd, view[pos:], offset + pos)
        os.fsync(self.fd)
        self.meta["chunks"].append({"index": int(index), "offset": offset, "nbytes": len(data),
                                    "rows": len(frame), "sha256": hashlib.sha256(data).hexdigest()})
        self._write_meta()

    def read(self):
        size = os.fstat(self.fd).st_size
        raw = os.pread(self.fd, size, 0)          # through the locked descriptor
        dtypes = {c: "float64" for c in self.columns}
        dtypes.update(run="int64", seed="int64")
        # exact float round trip: pandas >= 3 parses exactly by default (and deprecates the
        # option), older pandas needs float_precision="round_trip"
        exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
        return pd.read_csv(io.BytesIO(raw), dtype=dtypes, **exact)

    def close(self):
        if self.fd is not None:
            os.close(self.fd)            # also releases the lock
            self.fd = None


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
          progress=True, chunk_size=None, t_start=None, eps=0.5, fixed=None):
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
        Law parameter -> 1-D sequence of values (finite, distinct). The full Cartesian
        product is run, in the order of the dict (first parameter slowest).
    seeds : sequence of int, optional
        Distinct seeds ``0 <= seed < 2**53``, each combination of the grid is run with every
        one (the seed varies fastest). Default: the scenario's seed (one integer, or its
        1-D array). Given, they replace the scenario's (scalar) seed.
    store : str or path-like, optional
        A ``.csv`` file: results are appended as each chunk completes, and a sweep called
        again with the same store resumes (see the module docstring). Its parent directory
        is created. None: keep the results in memory only.
    executor : concurrent.futures.Executor, optional
        None (default): run the chunks in this process, the kernel using all cores.
        Otherwise the chunks are submitted to it (``ProcessPoolExecutor``, a dask client's
        ``get_executor()``, ...) and written as they complete.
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
        Bad arguments (checked before any run and before the store is touched), or a store
        that holds a different sweep.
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
    ['alos.csv', 'alos.csv.meta.json']
    >>> shutil.rmtree(folder)
    """
    # -- everything is checked before the first run and before the store is touched
    _check_scenario(scenario)
    key, cls = _resolve_law(law)
    names, values = _check_grid(cls, grid)
    fixed = _check_fixed(cls, fixed, names)
    seeds = _check_seeds(seeds, scenario)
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
    if store is not None:
        if not isinstance(store, (str, os.PathLike)) or not str(store).lower().endswith(".csv"):
            raise ValueError(f"store={store!r} must be None or the path of a .csv file")
    P = _product(values)
    _check_law_values(cls, fixed, names, P, scenario.path)
    n_seeds = seeds.size
    n_runs = P.shape[0] * n_seeds
    description = _describe(scenario, key, cls, fixed, names, values, seeds, t_start, eps)
    columns = ("run",) + names + ("seed",) + tuple(METRICS)

    requested = None if chunk_size is None else int(chunk_size)
    default = default_chunk_size(scenario, n_runs)
    if store is None:
        st = _MemoryStore(columns)
        size = requested or default
    else:
        st = _CsvStore(store, description, columns, n_runs)
        size = st.open(requested, default)
    try:
        n_chunks = -(-n_runs // size)
        done = st.done
        todo = [i for i in range(n_chunks) if i not in done]

        def runs_of(i):
            return np.arange(i * size, min((i + 1) * size, n_runs))

        def job(i, parallel):
            r = runs_of(i)
            return (scenario, key, fixed, names, P[r // n_seeds], seeds[r % n_seeds], t_start,
                    eps, parallel, int(r[0]))

        def finish(i, metrics):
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
            st.write(i, pd.DataFrame(data))
            bar.update(r.size)

        n_done = sum(runs_of(i).size for i in done)
        with tqdm(total=n_runs, initial=n_done, unit="run", desc=f"sweep {cls.name}",
                  file=sys.stderr, disable=not progress, dynamic_ncols=True) as bar:
            if executor is None:
                for i in todo:
                    finish(i, _run_chunk(*job(i, True)))
            else:
                futures = {}
                try:
                    for i in todo:
                        futures[executor.submit(_run_chunk, *job(i, False))] = i
                    for fut in cf.as_completed(futures):
                        finish(futures[fut], fut.result())
                finally:
                    for fut in futures:
                        fut.cancel()
        table = st.read()
    finally:
        st.close()

    table = table.sort_values("run", kind="stable").reset_index(drop=True)
    if not np.array_equal(table["run"].to_numpy(), np.arange(n_runs)):   # pragma: no cover
        raise RuntimeError(f"sweep store {store!r} does not hold every run exactly once")
    table = table.set_index("run")
    table.index = pd.RangeIndex(n_runs, name="run")
    table.attrs["sweep"] = {"law": cls.__name__, "fixed": dict(fixed),
                            "fingerprint": _fingerprint(description), "chunk_size": size}
    return table
