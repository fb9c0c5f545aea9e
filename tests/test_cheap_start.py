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


@pytest.mark.parametrize("jit_coverage", ["0", "1"])
def test_numba_looks_for_coverage_only_when_its_hook_is_on(jit_coverage):
    probe = ("import sys, usvlos\nfrom numba.misc import coverage_support as c\n"
             "print('coverage' in sys.modules, c.coverage_available)\n"
             "import coverage\nprint(coverage.Coverage.__name__)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, env=dict(os.environ, NUMBA_JIT_COVERAGE=jit_coverage))
    on = jit_coverage == "1"
    # off: numba's coverage hook (which only NUMBA_JIT_COVERAGE=1 uses) is not loaded, and
    # the coverage package still imports afterwards
    assert out.stdout.splitlines() == [f"{on} {on}", "Coverage"]
