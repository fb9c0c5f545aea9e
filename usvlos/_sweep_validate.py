"""The checks of a sweep's arguments, all made before any run and before the store is touched
(part of :mod:`usvlos.sweep`, which is the public module and documents them)."""

from __future__ import annotations

import dataclasses
import itertools
import math
import numbers
import os
from pathlib import Path

import numpy as np

from usvlos.guidance.law import law_class
from usvlos.guidance.laws import LAWS, GuidanceLaw
from usvlos.simulate import Scenario

__all__ = []

_SEED_LIMIT = 2 ** 53         # seeds stay exact in float64 tables (CSV readers, pandas)
_TABLE_BYTES_PER_VALUE = 4 * 8     # bytes per table cell at the peak: measured 19 for a
#                                    sweep in memory or into a new store (the chunks' frames,
#                                    their concatenation, the sorted table), plus the CSV text
#                                    (~17 bytes a cell) when a store is read back
_TABLE_MEMORY_FRACTION = 0.5  # a sweep's table may take at most this share of the memory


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
