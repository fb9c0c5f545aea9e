"""Keep numba's on-disk cache honest across edits of the kernels.

numba invalidates a cached function only when *its own* source file changes, not when a
function it calls (and compiled into it) changes in another module: after an edit of, say,
``_path_kernels.py``, the cached simulation loop of ``simulate.py`` would silently keep the old
projection. So the cache lives in a folder named after a hash of every module that holds
kernels: any edit of one of them starts a fresh cache (every loop compiles again once; the
times are measured by benchmarks/bench_first_run.py).
A ``NUMBA_CACHE_DIR`` set by the user is respected when it can be written.

Whose code runs: the generated simulation loops are imported from the cache folder, so it
must be the user's own. A folder is used only if it is a real folder (not a link) owned by
the current user and not writable by the group or others; the package's own
``__pycache__`` (an editable install) if it passes, else a per-user folder
``$XDG_CACHE_HOME/usvlos`` (``~/.cache/usvlos``) created with mode 0700, else (no home, a
read-only system) a private temporary folder of this process, removed when it exits: the
loops are then compiled in each process, never read from a folder another user can write.
A damaged numba index (empty or truncated, after a crash) is deleted, so the function is
compiled again instead of failing every run.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import pickle
import shutil
import stat
import sys
import tempfile
from pathlib import Path


def _import_numba():
    """numba, imported without looking for the ``coverage`` package unless it can be used.

    numba imports ``coverage`` when it is installed (about a fifth of numba's own import
    time, 0.15-0.25 s of CPU here) for a hook that reports compiled lines to a running
    coverage measurement, and that hook works only with ``NUMBA_JIT_COVERAGE=1``. So unless
    that variable is set, or coverage is already imported (a ``coverage run``), or numba is,
    numba is imported with ``coverage`` hidden; the package stays importable afterwards.
    """
    if ("numba" in sys.modules or "coverage" in sys.modules
            or os.environ.get("NUMBA_JIT_COVERAGE", "0") not in ("", "0")):
        import numba
        return numba
    sys.modules["coverage"] = None            # ``import coverage`` raises ImportError
    try:
        import numba
    finally:
        if "coverage" in sys.modules and sys.modules["coverage"] is None:
            del sys.modules["coverage"]
    return numba


numba = _import_numba()

_HERE = Path(__file__).resolve().parent
KERNEL_MODULES = ("vessels.py", "control.py", "_path_kernels.py", "maneuvers.py", "_engine.py",
                  "_loop.py", "_csv.py", "guidance/kernels.py", "guidance/law.py",
                  "guidance/speed.py", "waypoints.py")
#: of those, the modules without kernels of their own whose definitions the generated loops
#: compile in (the law-input record, the speed-law constants)
COMPILED_IN = ("guidance/law.py", "guidance/speed.py")


def kernel_hash():
    """Short hash of the sources of every module that defines numba kernels."""
    h = hashlib.sha256()
    for name in KERNEL_MODULES:
        h.update(name.encode())
        h.update((_HERE / name).read_bytes())
    return h.hexdigest()[:16]


def _owned_private(path):
    """Whether ``path`` is a real folder of the current user that only they can write."""
    try:
        st = os.lstat(path)
    except OSError:
        return False
    if not stat.S_ISDIR(st.st_mode) or (st.st_mode & 0o022):
        return False
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return False
    return os.access(path, os.W_OK | os.X_OK)


def _private_folder(path):
    """``path`` created (mode 0700) if missing; returned if it is private, else None."""
    path = Path(path)
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError:
        return None
    return path if _owned_private(path) else None


_TEMP = []


def _remove_temp():
    for folder in _TEMP:
        shutil.rmtree(folder, ignore_errors=True)


def private_temp_folder():
    """A folder of this process only (``tempfile.mkdtemp``: mode 0700), removed at exit."""
    if not _TEMP:
        _TEMP.append(Path(tempfile.mkdtemp(prefix=f"usvlos-{os.getpid()}-")))
        atexit.register(_remove_temp)
    return _TEMP[0]


def _user_folder():
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        home = os.environ.get("HOME") or ""
        if not home or not os.path.isdir(home):
            return None
        base = os.path.join(home, ".cache")
    return Path(base) / "usvlos"


def _writable_user_choice(folder):
    """A user's NUMBA_CACHE_DIR: usable if it is (or can be made) a folder we can write
    a file into, as numba will."""
    try:
        os.makedirs(folder, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        return False
    return True


def _choose():
    """The cache folder: the package's ``__pycache__`` if private, else a per-user folder,
    else a private temporary one."""
    name = f"numba-{kernel_hash()}"
    own = _HERE / "__pycache__"
    if _owned_private(own) or (not own.exists() and _owned_private(_HERE)):
        got = _private_folder(own / name)
        if got is not None:
            return got
    user = _user_folder()
    if user is not None:
        got = _private_folder(user / name)
        if got is not None:
            return got
    return private_temp_folder() / name


def cache_folder():
    """The folder of numba's on-disk cache (the user's ``NUMBA_CACHE_DIR`` if set)."""
    return Path(numba.config.CACHE_DIR or os.environ.get("NUMBA_CACHE_DIR") or _choose())


def generated_folder():
    """Where the generated simulation loops (:mod:`usvlos._engine`) are written and imported
    from: the cache folder's ``engines`` if it is private (owner, mode), else None (the
    caller then writes them into :func:`private_temp_folder`)."""
    folder = cache_folder()
    if not _owned_private(folder):
        return None
    return _private_folder(folder / "engines")


def drop_damaged_indexes(folder):
    """Delete numba index files (``*.nbi``) under ``folder`` that cannot be read (empty or
    truncated by a crash) and their data files; numba then compiles again. Returns the
    number deleted."""
    n = 0
    for index in Path(folder).rglob("*.nbi"):
        try:
            with open(index, "rb") as f:
                pickle.load(f)                       # numba's version stamp
                pickle.loads(f.read())               # (source stamp, overloads)
        except Exception:                            # noqa: BLE001 (any damage)
            stem = index.name[:-len(".nbi")]
            for data in index.parent.glob(f"{stem}.*.nbc"):
                data.unlink(missing_ok=True)
            index.unlink(missing_ok=True)
            n += 1
    return n


def configure():
    """Point numba's cache at a private folder (:func:`_choose`) unless the user chose a
    writable one; returns the folder chosen (None: the user's)."""
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user and _writable_user_choice(user):
        return None
    folder = _choose()
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    numba.config.CACHE_DIR = str(folder)
    try:
        drop_damaged_indexes(folder)
    except OSError:
        pass
    return folder
