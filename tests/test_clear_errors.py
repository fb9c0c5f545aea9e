"""Unclear errors made clear: each names its cause in one line (a bad duration, a long run's
estimate, a vessel key, what became non-finite first, a Python exception in a user's law on
the command line)."""

import importlib
import math
import textwrap
import warnings
from dataclasses import dataclass

import pytest

import usvlos as ul
from usvlos import cli
from usvlos.guidance import GuidanceLaw, param

sim = importlib.import_module("usvlos.simulate")
LINE = ul.paths.Line((0.0, 0.0), (100.0, 0.0))


def test_a_step_count_that_overflows_is_a_bad_duration():
    with pytest.raises(ValueError, match=r"duration=1e\+300 s at dt=0\.05 s is 2e\+301 steps, "
                                         r"more than the simulator can count"):
        ul.simulate(ul.vessels.Kinematic(), LINE, ul.guidance.LOS(), duration=1e300,
                    log=False)


def test_a_long_simulation_is_estimated_and_warned_about():
    with pytest.warns(UserWarning, match=r"a long simulation: 1,000 run\(s\) x 2,000,001 steps "
                                         r"\(2\.00e\+09 run-steps\), estimated 0\.2 h"):
        sim._announce_long(1000, 2_000_000)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim._announce_long(1000, 2000)                # 0.6 s: no word
    assert sim.RUN_STEP_SECONDS == importlib.import_module("usvlos.sweep")._RUN_STEP_SECONDS


def test_an_unknown_vessel_key_in_a_scenario_file_names_the_allowed_ones(tmp_path):
    f = tmp_path / "v.toml"
    f.write_text('duration = 10.0\n[vessel]\nmodel = "otter"\nmas = 60.0\n[path]\n'
                 'type = "line"\nstart = [0, 0]\nend = [50, 0]\n')
    with pytest.raises(ValueError, match=r"\[vessel\]: unknown key\(s\) \['mas'\]; allowed: "
                                         r"\[.*'mass_matrix'.*'payload'"):
        ul.load_scenario(f)
    f.write_text(f.read_text().replace('"otter"', '"kinematic"'))
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['mas'\]; allowed: \[.*'name'"):
        ul.load_scenario(f)


@dataclass(frozen=True, eq=False)
class NanCourse(GuidanceLaw):
    """LOS whose course over ground becomes NaN after 1 s (a user's bug)."""

    delta: float = param(4.0, low=0.0, low_open=True)

    @staticmethod
    def heading(p, x, g):
        psi = g.gamma_p - math.atan(g.y_e / p.delta)
        return psi, (math.nan if g.t > 1.0 else psi), g.y_e


def test_a_non_finite_course_of_the_law_is_named():
    with pytest.raises(ul.SimulationError, match=r"NanCourse returned a non-finite chi_d "
                                                 r"\(course\) in run 0 at t = 1\.100 s"):
        ul.simulate(ul.vessels.Kinematic(), LINE, NanCourse(), duration=10.0)


def test_a_current_faster_than_the_boat_is_named_as_the_cause():
    with pytest.raises(ul.SimulationError, match=r"run 0 became non-finite .*the current's "
                                                 r"speed 30 m/s exceeds the vessel's max speed"):
        ul.simulate(ul.vessels.Otter(), LINE, ul.guidance.LOS(), duration=20.0,
                    current=ul.Current(30.0, 1.0))


def test_the_cli_reports_a_python_exception_of_a_users_law_in_one_line(tmp_path, monkeypatch,
                                                                        capsys):
    (tmp_path / "raising_laws.py").write_text(textwrap.dedent('''
        import math
        from dataclasses import dataclass
        from usvlos.guidance import GuidanceLaw, param

        @dataclass(frozen=True, eq=False)
        class Raising(GuidanceLaw):
            delta: float = param(4.0, low=0.0, low_open=True)
            def validate(self):
                raise ZeroDivisionError("the user's bug")
            @staticmethod
            def heading(p, x, g):
                return g.gamma_p - math.atan(g.y_e / p.delta)
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    code = cli.main(["simulate", "uturn", "--law", "raising_laws:Raising"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("usvlos: error: ZeroDivisionError in "), err
    assert err.rstrip().endswith("raising_laws.py, line 10: the user's bug"), err
