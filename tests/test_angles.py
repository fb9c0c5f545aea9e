"""Angles in the wrong unit: a current direction, an initial heading outside [-2 pi, 2 pi]
rad is almost surely in degrees, and is refused with the ``_deg`` spelling suggested, in
Python, in scenario files and on the command line."""

import math

import numpy as np
import pytest

import usvlos as ul
from usvlos import cli

LINE = ul.paths.Line((0.0, 0.0), (50.0, 0.0))

FILE = '''name = "angles"
duration = 10.0
[vessel]
model = "kinematic"
[path]
type = "line"
start = [0, 0]
end = [50, 0]
'''


@pytest.mark.parametrize("make, match", [
    (lambda: ul.Current(0.3, 30.0), r"direction=30\.0 rad is outside \[-2 pi, 2 pi\]; it looks "
                                    r"like degrees: give np\.deg2rad\(30\.0\)"),
    (lambda: ul.Current(0.3, np.array([0.5, 3000.0])), r"direction=3000\.0 rad"),
    (lambda: ul.Current(0.3, -60.0), r"direction=-60\.0 rad"),
    (lambda: ul.Current(0.3, 0.5, direction_std=20.0), r"direction_std=20\.0 rad"),
    (lambda: ul.Current.from_table([0, 10], [0.1, 0.2], [0.0, 90.0]), r"direction leaps from 0\.0 to 90\.0 rad"),
    (lambda: ul.Scenario(ul.vessels.Kinematic(), LINE, initial=dict(psi=90.0)),
     r"initial\['psi'\]=90\.0 rad is outside .* or psi_deg = 90\.0 in a scenario file"),
])
def test_python_refuses_angles_that_look_like_degrees(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_angles_within_two_pi_are_accepted_as_they_are():
    assert ul.Current(0.3, -2.0 * math.pi).direction == -2.0 * math.pi
    assert ul.Current(0.3, np.deg2rad(350.0)).direction == pytest.approx(6.1086523819801535)
    sc = ul.Scenario(ul.vessels.Kinematic(), LINE, initial=dict(psi=np.array([-6.0, 6.0])))
    assert sc.initial["psi"].tolist() == [-6.0, 6.0]


@pytest.mark.parametrize("table, match", [
    ("[current]\nspeed = 0.2\ndirection = 60.0\n", "or direction_deg = 60.0 in a scenario file"),
    ("[initial]\npsi = 90.0\n", "or psi_deg = 90.0 in a scenario file"),
])
def test_scenario_files_and_the_command_line_refuse_them(tmp_path, capsys, table, match):
    path = tmp_path / "angles.toml"
    path.write_text(FILE + table)
    with pytest.raises(ValueError, match=rf"angles\.toml: .*{match}"):
        ul.load_scenario(path)
    # in degrees, the same file loads
    fixed = table.replace("direction =", "direction_deg =").replace("psi =", "psi_deg =")
    path.write_text(FILE + fixed)
    sc = ul.load_scenario(path)[0]
    assert (sc.initial.get("psi", None) == pytest.approx(math.pi / 2)
            or sc.current.direction == pytest.approx(math.pi / 3))
    path.write_text(FILE + table)
    code = cli.main(["simulate", str(path), "--law", "los"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and match in err, err


def test_a_rotating_current_table_may_wind_past_two_pi():
    """A time history of directions is unwrapped (it is interpolated): three turns of a
    rotating current are accepted, a first value or a jump that looks like degrees is not."""
    t = np.linspace(0.0, 900.0, 301)
    c = ul.Current.from_table(t, np.full(t.size, 0.3), np.linspace(0.0, 6 * np.pi, t.size))
    v = c.sample(np.zeros(1), np.array([150.0, 450.0]), 1)[0]
    np.testing.assert_allclose(v[:, 0], [-0.3, -0.3], atol=1e-9)     # half a turn, 1.5 turns
    with pytest.raises(ValueError, match=r"direction=30\.0 rad is outside"):
        ul.Current.from_table([0, 10], [0.1, 0.2], [30.0, 31.0])
    step = ul.Current.from_table([0, 10, 20], [0.3] * 3, [np.pi / 2, np.pi / 2, -np.pi / 2])
    assert step.sample(np.zeros(1), np.array([20.0]), 1)[0, 0, 1] == pytest.approx(-0.3)
