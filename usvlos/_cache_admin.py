"""The compile cache's folders: which there are, how big, and removing the stale ones.

The cache lives in a folder named after a hash of the kernel modules
(:func:`usvlos._jit_cache.cache_folder`, ``numba-<hash>``): an edit of the package starts a
new one. The folders of earlier hashes (its siblings named ``numba-*``) are stale: nothing
reads them again. :func:`prune` removes them once they have not been written for a while (a
process of the earlier version may still be running); a folder the user chose with
``NUMBA_CACHE_DIR`` is the user's and is never touched. (:func:`usvlos._warm.warm` fills
the cache ahead of use.)
"""

from __future__ import annotations

import logging
import os
import shutil
import time
from pathlib import Path

from usvlos import _jit_cache

__all__ = ["folders", "prune", "clear", "size", "announce", "LOG", "SECONDS"]

#: the logger that says what is being compiled (the ``usvlos`` command prints it on stderr;
#: in Python it is silent unless logging is configured)
LOG = logging.getLogger("usvlos.engine")
#: about how long a compilation takes on this 2-core machine, s: the loop of a vessel class
#: (the first one also compiles the package's path and control kernels), a law's step
SECONDS = {"loop": (15, 40), "law": (1, 3)}


def announce(what, kind):
    """Say, before it starts, that ``what`` (a ``kind`` of :data:`SECONDS`) is compiled."""
    LOG.info("compiling %s (about %d-%d s, once: it is then cached on disk)", what,
             *SECONDS[kind])

#: a stale folder untouched for this long (s) is removed by :func:`prune`
STALE_AFTER = 600.0


def _user_folder():
    return bool(os.environ.get("NUMBA_CACHE_DIR"))


def size(folder):
    """Bytes of the files under ``folder``."""
    total = 0
    for root, _, files in os.walk(folder):
        for f in files:
            try:
                total += (Path(root) / f).stat().st_size
            except OSError:
                pass
    return total


def _last_write(folder):
    latest = Path(folder).stat().st_mtime
    for root, dirs, _ in os.walk(folder):
        for d in dirs:
            try:
                latest = max(latest, (Path(root) / d).stat().st_mtime)
            except OSError:
                pass
    return latest


def folders():
    """``(current, stale)``: the cache folder in use and the stale ``numba-*`` folders beside
    it (none when the user chose the folder with ``NUMBA_CACHE_DIR``)."""
    current = _jit_cache.cache_folder()
    if _user_folder() or not current.parent.is_dir():
        return current, []
    stale = sorted(p for p in current.parent.glob("numba-*")
                   if p.is_dir() and p.resolve() != current.resolve())
    return current, stale


def prune(older_than=STALE_AFTER):
    """Remove the stale folders not written for ``older_than`` seconds; returns them."""
    _, stale = folders()
    now = time.time()
    gone = []
    for p in stale:
        try:
            if now - _last_write(p) >= older_than:
                shutil.rmtree(p)
                gone.append(p)
        except OSError:
            continue
    return gone


def clear():
    """Remove every cache folder of usvlos (the current one too; the next run compiles
    again); returns them. A ``NUMBA_CACHE_DIR`` chosen by the user is left alone."""
    current, stale = folders()
    gone = []
    for p in stale + ([current] if not _user_folder() else []):
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
            gone.append(p)
    return gone

