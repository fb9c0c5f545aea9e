"""Scenario files: units, types and structure (issue 11)."""

import dataclasses
import math

import pytest

from usvlos import guidance
from usvlos.scenario_files import ANGLES, LAW_ANGLES, build_law, load_scenario, to_radians

BASE = 'duration = 30.0\n[path]\ntype = "line"\nstart = [0, 0]\nend = [100, 0]\n'
SINE = 'duration = 30.0\n[path]\ntype = "sine"\nlength = 100\namplitude = 5\n'

#: every law parameter that is not an angle (lengths, gains, rates, flags): a new law
#: parameter makes the test below fail until it is put in one set or the other


def test_law_angles_are_pinned_to_the_laws_fields():
    """LAW_ANGLES are exactly the law parameters declared with unit="rad"."""
    declared = {f.name for cls in guidance.BUILTIN_LAWS for f in dataclasses.fields(cls)
                if f.metadata.get("unit") == "rad"}
    assert LAW_ANGLES == declared
    # the angles are those whose defaults are stated in degrees in the laws (20 deg, 90 deg)
    assert guidance.VFALOS().beta_max == pytest.approx(math.radians(20.0))
    assert guidance.Nelson().chi_inf == pytest.approx(math.pi / 2)
    assert ANGLES["laws"] is LAW_ANGLES
    assert ANGLES["speed"] <= {f.name for f in dataclasses.fields(guidance.SpeedLaw)}


@pytest.mark.parametrize("text, match", [
    (BASE + "[laws.vfalos]\ndelta = 5\n[laws.VFALOS]\ndelta = 4\n",
     r"\[laws.vfalos\] and \[laws.VFALOS\] are the same law"),
    ("laws = 5\n" + BASE, r"laws is 5; a table of laws"),
    ("dt = [0.05]\n" + BASE, r"dt=\[0.05\] must be a single number, not an array"),
    ('dt = "0.05"\n' + BASE, r"dt='0.05' must be a real number, not a string"),
    ("seed = true\n" + BASE, r"seed=True must be an integer"),
    ('speed = "1.5"\n' + BASE, r"speed='1.5' must be a real number, not a string"),
    (SINE + "wavelength = 50\nds = 0\n", r"\[path\]: ds=0 must be > 0"),
    (SINE + "wavelength = 0\n", r"\[path\]: wavelength=0 must be > 0"),
    (SINE + "wavelength = 50\nds = -1\n", r"\[path\]: ds=-1 must be > 0"),
    (SINE + "wavelength = 50\nds = 200\n", r"ds=200.0 m must not exceed length=100.0 m"),
    (BASE + "[laws.vfalos]\ndelta_deg = 5\n",
     r"\[laws.vfalos\]: delta_deg: delta is not an angle, so it takes no _deg suffix"),
    (BASE + "[laws.vfalos]\nbeta_max = 0.3\nbeta_max_deg = 10\n", r"give 'beta_max' or 'beta_max_deg', not both"),
    (BASE + "[laws.vfalos]\nbeta_max_deg = true\n", r"beta_max_deg=True must be a real number, not a bool"),
    (BASE + "[laws.tlos]\ndelta = 5\n", r"TLOS has no parameter\(s\) \['delta'\]"),
    (BASE + "[laws.vfalos]\nk = true\n", r"VFALOS k=True must be a real number, not a bool"),
    (BASE + "[laws.nelson]\ncourse = 2\n", r"Nelson course=2 must be true or false"),
    (BASE + "[laws.vfalos]\nk = -1\n", r"\[laws.vfalos\]: k=-1(.0)? must be > 0$"),
    (BASE + "[laws.pid]\n", r"law='pid' is not known"),
    (BASE + "[laws]\nvfalos = 3\n", r"\[laws.vfalos\] is 3; a table is expected"),
    (BASE + "[current]\nspeed = 0.2\nspeed_deg = 3\n", r"speed is not an angle"),
    (BASE + "[initial]\ny_deg = 3\n", r"\[initial\]: y_deg: y is not an angle"),
    (BASE + "[initial]\npsi_deg = 'east'\n", r"psi_deg='east' must be a real number, not a string"),
    ("duration = 30.0\npath = 5\n", r"\[path\] is 5; a table \[path\] with a type is expected"),
    ("name = 5\n" + BASE, r"name=5 must be a string"),
    ('duration = 30.0\n[path]\ntype = "waypoints"\npoints = [[0, 0], [1e-12, 0]]\n', r"MIN_LENGTH"),
    ('duration = 30.0\n[path]\ntype = "circle"\ncenter = [0, 0]\nradius = 5\nclockwise = "yes"\n',
     r"clockwise='yes' must be a bool"),
])
def test_scenario_file_refuses(tmp_path, text, match):
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(ValueError, match=match) as e:
        load_scenario(f)
    assert str(f) in str(e.value)                        # every message names the file


def test_scenario_file_angles_and_directory(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(BASE + "[initial]\npsi_deg = 90\n[current]\nspeed = 0.1\ndirection_deg = 45\n"
                        "[laws.vfalos]\nbeta_max_deg = 10\n[laws.nelson]\nchi_inf_deg = 60\ncourse = false\n")
    sc, laws = load_scenario(f)
    assert sc.initial["psi"] == pytest.approx(math.pi / 2)
    assert sc.current.direction == pytest.approx(math.pi / 4)
    assert laws["vfalos"].beta_max == pytest.approx(math.radians(10))
    assert laws["nelson"].chi_inf == pytest.approx(math.pi / 3) and not laws["nelson"].course
    with pytest.raises(ValueError, match=r"is a directory, not a \.toml file"):
        load_scenario(tmp_path)
    with pytest.raises(ValueError, match=r"does not exist"):
        load_scenario(tmp_path / "nope.toml")


def test_sine_path_samples_the_whole_length(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SINE + "wavelength = 50\nds = 0.5\n")
    sc, _ = load_scenario(f)
    pts = sc.path.points
    assert pts.shape == (201, 2) and pts[-1, 0] == pytest.approx(100.0)
    assert abs(pts[:, 1]).max() == pytest.approx(5.0, rel=1e-3)


def test_build_law_and_to_radians_directly():
    assert build_law("VFALOS", {"k": 0.5}, base=guidance.VFALOS(delta=3.0)).delta == 3.0
    assert to_radians({"a_deg": [0, 180]}, "t", {"a"}) == {"a": [0.0, math.pi]}


WPT = 'duration = 30.0\n[path]\ntype = "waypoints"\npoints = [[0, 0], [60, 0], [60, 40]]\n'


def _mission_base():
    from usvlos.missions import EXAMPLE_DIR
    f = (EXAMPLE_DIR / "lake.waypoints").as_posix()
    return f'duration = 30.0\n[path]\ntype = "mission"\nfile = "{f}"\n'


def test_scenario_file_follow_and_observer(tmp_path):
    from usvlos.waypoints import (
        AcceptanceRadius,
        AlongTrackSwitch,
        ClosestPoint,
        LOSObserver,
        WaypointRadii,
    )

    f = tmp_path / "s.toml"
    cases = [
        ('[follow]\nrule = "along_track"\nr_switch = 5.0\n', AlongTrackSwitch, dict(r_switch=5.0)),
        ('[follow]\nrule = "radius"\n', AcceptanceRadius, dict(radius=2.0, finish_line=True)),
        ('[follow]\nrule = "radius"\nradius = 3\nfinish_line = false\n', AcceptanceRadius,
         dict(radius=3.0, finish_line=False)),
        ('[follow]\nrule = "closest_point"\n', ClosestPoint, {}),
    ]
    for text, cls, fields in cases:
        f.write_text(WPT + text + "[observer]\nk_f = 0.3\n")
        scenario, _ = load_scenario(f)
        assert isinstance(scenario.follow, cls)
        assert {k: getattr(scenario.follow, k) for k in fields} == fields
        assert isinstance(scenario.observer, LOSObserver) and scenario.observer.k_f == 0.3
    f.write_text(WPT)
    scenario, _ = load_scenario(f)
    assert scenario.follow is None and scenario.observer is None
    # a mission's own radii, one per point of its path (lake.waypoints: 2 m on every item)
    f.write_text(_mission_base() + '[follow]\nrule = "mission"\ndefault_radius = 4.0\n')
    scenario, _ = load_scenario(f)
    assert isinstance(scenario.follow, WaypointRadii) and scenario.follow.finish_line
    assert scenario.follow.radii == (2.0,) * scenario.path.points.shape[0]


@pytest.mark.parametrize("text, match", [
    (WPT + '[follow]\nrule = "mss"\n', r"\[follow\]: rule='mss' must be one of \['closest_point', "
     r"'along_track', 'radius', 'mission'\]"),
    (WPT + '[follow]\nr_switch = 5\n', r"rule=None must be one of"),
    (WPT + '[follow]\nrule = "along_track"\n', r"\[follow\]: missing key\(s\) \['r_switch'\]"),
    (WPT + '[follow]\nrule = "along_track"\nr_switch = 50\n',
     r"r_switch=50.0 m must be smaller than every leg of the path; leg 1 \(waypoint 1 to 2\) is 40 m"),
    (WPT + '[follow]\nrule = "along_track"\nr_switch = "5"\n', r"r_switch='5' must be a number of m"),
    (WPT + '[follow]\nrule = "radius"\nradius = 0\n', r"radius=0.0 must be > 0"),
    (WPT + '[follow]\nrule = "radius"\nr_switch = 2\n', r"unknown key\(s\) \['r_switch'\]"),
    (WPT + '[follow]\nrule = "radius"\nfinish_line = 1\n', r"finish_line=1 must be true or false"),
    (WPT + '[follow]\nrule = "mission"\n', r"rule='mission' takes a mission's acceptance radii"),
    (BASE + '[follow]\nrule = "radius"\n', r"follows a Waypoints path leg by leg"),
    ("follow = 5\n" + WPT, r"\[follow\] is 5; a table \[follow\] with a rule is expected"),
    (WPT + "[observer]\n", r"\[observer\]: missing key\(s\) \['k_f'\]"),
    (WPT + "[observer]\nk_f = -0.3\n", r"k_f=-0.3 must be > 0"),
    (WPT + "[observer]\nk_f = true\n", r"\[observer\]: k_f=True must be a number"),
    (WPT + "[observer]\nk_f = 0.3\nK = 1\n", r"\[observer\]: unknown key\(s\) \['K'\]"),
])
def test_scenario_file_refuses_bad_follow_and_observer(tmp_path, text, match):
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(ValueError, match=match) as e:
        load_scenario(f)
    assert str(f) in str(e.value)
