"""The notebooks' kernels draw with the inline backend, whatever backend the environment names.

The stored outputs of the notebooks were made with Jupyter's inline backend, which displays each
figure (an image and its ``text/plain`` repr). With ``MPLBACKEND=Agg`` set, as it often is on
headless machines and CI runners, a kernel would draw nothing, and a checked cell that shows a
figure would miss the outputs its stored version holds. The kernels nbval starts inherit this
process's environment, so naming the inline backend before a notebook's kernel starts (the
setup of its first cell) makes the runs the same everywhere; the other tests of the session
keep the environment they were given (``tests/test_notebook_backend.py`` checks it).
"""

import os

import pytest

INLINE = "module://matplotlib_inline.backend_inline"
_SAVED = pytest.StashKey[object]()


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """Before a notebook cell (and so its kernel) is set up: the inline backend."""
    item.config.stash.setdefault(_SAVED, os.environ.get("MPLBACKEND"))
    os.environ["MPLBACKEND"] = INLINE


@pytest.hookimpl(trylast=True)
def pytest_runtest_teardown(item, nextitem):
    """After a notebook's last cell, the backend the environment named (for the other tests)."""
    if nextitem is None or nextitem.path.parent != item.path.parent:
        saved = item.config.stash.get(_SAVED, None)
        if saved is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = saved
