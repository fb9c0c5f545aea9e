"""The compiled loop is never stale: its key (the law's fingerprint) covers the law's code,
its closure, the globals and helpers it reads; a sweep store remembers it.

The laws here steer with ``psi_d = gamma_p - GAIN * atan(y_e / delta)`` on the kinematic
vessel, which starts 8 m to starboard of a straight line, heading along it: with GAIN = 0 it
keeps y_e = 8 m exactly, with GAIN = 1 it converges (|y_e| < 0.01 m after 40 s). So a stale
loop shows as the other regime, not as a rounding difference."""

import importlib
import math
import subprocess
import sys
import textwrap
from dataclasses import dataclass

import numpy as np
import pytest

import usvlos as ul
from usvlos import _engine
from usvlos.guidance import GuidanceLaw, param
from usvlos.guidance.fingerprint import MutableGlobalError, function_fingerprint, law_fingerprint

sw = importlib.import_module("usvlos.sweep")   # the module (ul.sweep is the function)

LINE = ul.paths.Line((0.0, 0.0), (200.0, 0.0))

LAW_MODULE = '''
import math
import os
from dataclasses import dataclass

from usvlos.guidance import GuidanceLaw, param

GAIN = float(os.environ.get("FP_GAIN", "1.0"))


@dataclass(frozen=True, eq=False)
class GainLOS(GuidanceLaw):
    delta: float = param(4.0, low=0.0, low_open=True)

    @staticmethod
    def heading(p, x, g):
        return g.gamma_p - GAIN * math.atan(g.y_e / p.delta)


def make(gain):
    @dataclass(frozen=True, eq=False)
    class MadeLOS(GuidanceLaw):
        delta: float = param(4.0, low=0.0, low_open=True)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - gain * math.atan(g.y_e / p.delta)
    return MadeLOS
'''

HELPER_LAW = '''
import math
from dataclasses import dataclass

from fp_helper import gain
from usvlos.guidance import GuidanceLaw, param


@dataclass(frozen=True, eq=False)
class HelperLOS(GuidanceLaw):
    delta: float = param(4.0, low=0.0, low_open=True)

    @staticmethod
    def heading(p, x, g):
        return g.gamma_p - gain() * math.atan(g.y_e / p.delta)
'''

HELPER = '''
import numba


@numba.njit
def gain():
    return {gain}
'''


def _final_ye(law):
    res = ul.simulate(ul.vessels.Kinematic(), LINE, law, duration=40.0, initial=dict(y=8.0))
    return float(res["y_e"][0, -1])


@pytest.fixture
def law_module(tmp_path, monkeypatch):
    (tmp_path / "fp_laws.py").write_text(LAW_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("fp_laws", None)
    mod = importlib.import_module("fp_laws")
    yield mod
    sys.modules.pop("fp_laws", None)


def test_fingerprint_follows_code_closure_and_globals(law_module):
    f1 = law_fingerprint(law_module.GainLOS)
    assert f1 == law_fingerprint(law_module.GainLOS)              # deterministic
    law_module.GAIN = 0.5
    assert law_fingerprint(law_module.GainLOS) != f1               # a global read by heading
    law_module.GAIN = 1.0
    assert law_fingerprint(law_module.GainLOS) == f1
    made = {g: law_fingerprint(law_module.make(g)) for g in (1.0, 0.0, 2.0)}
    assert len(set(made.values())) == 3                            # closure values
    assert law_fingerprint(law_module.make(1.0)) == made[1.0]
    # the portable form (sweep stores) follows the same changes
    p1 = law_fingerprint(law_module.GainLOS, portable=True)
    law_module.GAIN = 0.5
    assert law_fingerprint(law_module.GainLOS, portable=True) != p1


def test_a_helper_is_fingerprinted_by_its_own_code():
    def f(x):
        return 2.0 * x

    def g(x):
        return 3.0 * x

    assert function_fingerprint(f) != function_fingerprint(g)
    assert function_fingerprint(f) == function_fingerprint(f)


MUTABLE = [1.0]


@dataclass(frozen=True, eq=False)
class ListLOS(GuidanceLaw):
    delta: float = param(4.0, low=0.0, low_open=True)

    @staticmethod
    def heading(p, x, g):
        return g.gamma_p - MUTABLE[0] * math.atan(g.y_e / p.delta)


def test_a_law_reading_a_mutable_global_is_refused_naming_it():
    with pytest.raises(MutableGlobalError, match=r"the global 'MUTABLE' read by .*list"):
        law_fingerprint(ListLOS)
    with pytest.raises(_engine.LawCompileError, match="MUTABLE"):
        ul.simulate(ul.vessels.Kinematic(), LINE, ListLOS(), duration=1.0)


def test_a_global_changed_in_the_process_recompiles(law_module):
    """numba froze GAIN into the first loop; the second call must not reuse it."""
    law = law_module.GainLOS()
    converged = _final_ye(law)
    law_module.GAIN = 0.0
    straight = _final_ye(law)
    law_module.GAIN = 1.0
    again = _final_ye(law)
    assert abs(converged) < 0.01 and abs(again - converged) == 0.0
    assert straight == pytest.approx(8.0, abs=1e-9)               # no steering at all
    # and plain Python agrees on the first heading: 0 with GAIN = 0
    law_module.GAIN = 0.0
    assert law.state().update(gamma_p=0.0, kappa=0.0, y_e=8.0, U=1.5, dt=0.1) == 0.0


def test_laws_made_by_a_factory_each_get_their_own_loop(law_module):
    ye = {g: _final_ye(law_module.make(g)()) for g in (1.0, 0.0)}
    assert abs(ye[1.0]) < 0.01
    assert ye[0.0] == pytest.approx(8.0, abs=1e-9)


def _in_subprocess(tmp_path, script, env=None):
    import os
    full = dict(os.environ, **(env or {}))
    full["PYTHONPATH"] = os.pathsep.join([str(tmp_path), full.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True,
                         text=True, env=full, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    return float(out.stdout.split()[-1])


RUN_SCRIPT = '''
import usvlos as ul
from {module} import {cls}

res = ul.simulate(ul.vessels.Kinematic(), ul.paths.Line((0, 0), (200, 0)), {cls}(),
                  duration=40.0, initial=dict(y=8.0))
print(f"{{res['y_e'][0, -1]:.12f}}")
'''


@pytest.mark.slow
def test_a_global_from_an_environment_variable_is_not_served_stale_from_disk(tmp_path):
    (tmp_path / "fp_laws.py").write_text(LAW_MODULE)
    script = RUN_SCRIPT.format(module="fp_laws", cls="GainLOS")
    converged = _in_subprocess(tmp_path, script, {"FP_GAIN": "1.0"})
    straight = _in_subprocess(tmp_path, script, {"FP_GAIN": "0.0"})
    assert abs(converged) < 0.01
    assert straight == pytest.approx(8.0, abs=1e-9)


@pytest.mark.slow
def test_a_helper_edited_in_another_module_is_not_served_stale_from_disk(tmp_path):
    (tmp_path / "fp_helper_law.py").write_text(HELPER_LAW)
    (tmp_path / "fp_helper.py").write_text(HELPER.format(gain="1.0"))
    script = RUN_SCRIPT.format(module="fp_helper_law", cls="HelperLOS")
    converged = _in_subprocess(tmp_path, script)
    (tmp_path / "fp_helper.py").write_text(HELPER.format(gain="0.0"))
    straight = _in_subprocess(tmp_path, script)
    assert abs(converged) < 0.01
    assert straight == pytest.approx(8.0, abs=1e-9)


def test_a_sweep_store_of_a_law_whose_code_changed_is_refused(law_module, tmp_path):
    sc = ul.Scenario(vessel=ul.vessels.Kinematic(), path=LINE, duration=20.0,
                     initial=dict(y=8.0))
    store = tmp_path / "s.csv"
    first = sw.sweep(sc, "fp_laws:GainLOS", grid={"delta": [4.0, 8.0]}, store=store,
                     progress=False)
    assert np.all(first["iae"] > 0)
    again = sw.sweep(sc, "fp_laws:GainLOS", grid={"delta": [4.0, 8.0]}, store=store,
                     progress=False)                              # unchanged: read back
    assert again["iae"].tolist() == first["iae"].tolist()
    law_module.GAIN = 0.0                                          # the law's code changed
    with pytest.raises(ValueError, match=r"holds a different sweep \(differs in: law"):
        sw.sweep(sc, "fp_laws:GainLOS", grid={"delta": [4.0, 8.0]}, store=store,
                 progress=False)
