"""Keep numba's on-disk cache honest across edits of the kernels.

numba invalidates a cached function only when *its own* source file changes, not when a
function it calls (and compiled into it) changes in another module: after an edit of, say,
``paths.py``, the cached simulation loop of ``simulate.py`` would silently keep the old
projection. So the cache lives in a folder named after a hash of every module that holds
kernels: any edit of one of them starts a fresh cache (one compilation, about 10 s).
A ``NUMBA_CACHE_DIR`` set by the user is respected.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_HERE = Path(__file__).resolve().parent
KERNEL_MODULES = ("vessels.py", "control.py", "paths.py", "maneuvers.py", "_engine.py", "_loop.py",
                  "_csv.py", "guidance/kernels.py", "guidance/law.py", "guidance/speed.py")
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


def cache_folder():
    """The folder of numba's on-disk cache (the user's ``NUMBA_CACHE_DIR`` if set)."""
    return Path(os.environ.get("NUMBA_CACHE_DIR") or numba.config.CACHE_DIR
                or _HERE / "__pycache__" / f"numba-{kernel_hash()}")


def generated_folder():
    """Where the generated simulation loops (:mod:`usvlos._engine`) are written."""
    return cache_folder() / "engines"


def configure():
    """Point numba's cache at ``__pycache__/numba-<hash>`` unless the user chose a folder."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    folder = _HERE / "__pycache__" / f"numba-{kernel_hash()}"
    numba.config.CACHE_DIR = str(folder)
    return folder
