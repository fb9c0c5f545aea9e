"""A sweep's fingerprint and its stores: in memory, or the resumable CSV store (part of
:mod:`usvlos.sweep`, whose module docstring documents the store's format, crash safety and
resume)."""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import io
import json
import numbers
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from usvlos._csv import csv_bytes as _csv_bytes
from usvlos._lazy import pandas as pd
from usvlos.guidance.fingerprint import law_fingerprint
from usvlos.metrics import METRICS
from usvlos.paths import N_DEFINING
from usvlos.simulate import METRIC_COLUMNS

__all__ = []

try:                                     # POSIX record locks; not on Windows
    import fcntl
except ImportError:                      # pragma: no cover
    fcntl = None

#: name and version of the store layout, written into every store's metadata and manifest
STORE_FORMAT = ("usvlos.sweep.csv", 2)
_READABLE_VERSIONS = (1, 2)   # format 1: the manifest inside the metadata (read, converted)
_FSYNC_SECONDS = 5.0          # fsync the rows and the manifest at least this often
_NO_ACCESS = (errno.EROFS, errno.EACCES, errno.EPERM)   # read-only, another user's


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
    for name in ("follow", "observer"):  # the waypoint mode's fields count only when used
        if sc.get(name) is None:         # (the stores made before them keep their prints)
            sc.pop(name, None)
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
