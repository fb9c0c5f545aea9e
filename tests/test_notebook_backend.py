"""The notebooks pass under nbval whatever matplotlib backend the environment names.

With ``MPLBACKEND=Agg`` set (as on many headless machines and CI runners) a kernel would draw
no inline figure, and a checked cell whose stored output holds a figure would miss its
``text/plain`` repr. ``notebooks/conftest.py`` names the inline backend for the kernels nbval
starts. Here a small notebook with such a checked cell, stored as the inline backend ran it,
is run by nbval with ``MPLBACKEND=Agg`` set: it passes beside that conftest and fails without
it (so the test can fail).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
CONFTEST = ROOT / "notebooks" / "conftest.py"

CELL = """# NBVAL_CHECK_OUTPUT
import matplotlib.pyplot as plt
fig, ax = plt.subplots(figsize=(2, 1))
ax.plot([0, 1], [0, 1])
print(f"{len(ax.lines)} line")
plt.show()
"""


def _stored_notebook(folder):
    """A notebook with one checked cell that shows a figure, executed with the inline backend."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(CELL)]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    saved = os.environ.pop("MPLBACKEND", None)
    try:
        NotebookClient(nb, timeout=120, kernel_name="python3",
                       resources={"metadata": {"path": str(folder)}}).execute(env=env)
    finally:
        if saved is not None:
            os.environ["MPLBACKEND"] = saved
    kinds = {k for o in nb.cells[0].outputs for k in o.get("data", {})}
    assert {"text/plain", "image/png"} <= kinds, kinds      # the stored figure and its repr
    f = folder / "figure.ipynb"
    nbformat.write(nb, f)
    return f


def _nbval(folder, f):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "--nbval-lax", f.name], cwd=folder, env=env, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.slow
def test_a_checked_figure_cell_passes_with_mplbackend_agg(tmp_path):
    with_conftest, without = tmp_path / "with", tmp_path / "without"
    with_conftest.mkdir()
    without.mkdir()
    f = _stored_notebook(with_conftest)
    shutil.copy(f, without / f.name)
    shutil.copy(CONFTEST, with_conftest / "conftest.py")
    ok = _nbval(with_conftest, f)
    assert ok.returncode == 0, ok.stdout[-2000:]
    bad = _nbval(without, without / f.name)
    assert bad.returncode != 0 and "text/plain" in bad.stdout, bad.stdout[-2000:]
