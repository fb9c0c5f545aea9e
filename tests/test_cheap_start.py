"""A cheap start: ``import usvlos`` and ``usvlos --help`` load no heavy library until used."""

import os
import subprocess
import sys

import pytest


@pytest.mark.parametrize("code", ["import usvlos",
                                  "from usvlos.cli import main; main(['--help'])"])
def test_the_start_loads_no_scipy_signal_control_pandas_or_matplotlib(code):
    probe = (f"import sys\ntry:\n    {code}\nexcept SystemExit:\n    pass\n"
             "heavy = ('scipy.signal', 'control', 'pandas', 'matplotlib')\n"
             "print(sorted(m for m in heavy if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, env=dict(os.environ, MPLBACKEND="Agg"))
    assert out.stdout.splitlines()[-1] == "[]"
