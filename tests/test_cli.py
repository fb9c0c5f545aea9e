"""The usvlos command, scenario files and animation."""

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import usvlos as ul
from usvlos import cli
from usvlos.scenario_files import list_scenarios, load_scenario


def test_every_shipped_scenario_loads_with_its_laws():
    names = list_scenarios()
    assert {"uturn", "lawnmower", "curve", "lake", "mss_waypoints"} <= set(names)
    for name in names:
        scenario, laws = load_scenario(name)
        assert scenario.path.length > 0 and laws
    sc, laws = load_scenario("uturn")
    assert sc.current.direction == pytest.approx(math.radians(60.0))
    assert sc.path.length == pytest.approx(2 * 50.0 + math.pi * 10.0)   # 60-10 m legs + arc
    assert laws["vfalos"].delta == 5.0


def test_scenario_file_errors_name_the_file_and_key(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[path]\ntype = "line"\nstart = [0, 0]\nend = [10, 0]\n[current]\nspeeed = 1\n')
    with pytest.raises(ValueError, match=r"bad.toml \[current\]: unknown key\(s\) \['speeed'\]"):
        load_scenario(f)
    f.write_text('[path]\ntype = "line"\nstart = [0, 0]\nend = [10, 0]\n[laws.vfalos]\ndelta = -2\n')
    with pytest.raises(ValueError, match=r"bad.toml \[laws.vfalos\]: VFALOS: delta=-2.0 must be > 0"):
        load_scenario(f)
    f.write_text('dt = "fast"\n[path]\ntype = "spiral"\n')
    with pytest.raises(ValueError, match="type='spiral'"):
        load_scenario(f)
    f.write_text("not = toml = at all")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_scenario(f)


def test_parse_grid_and_set():
    g = cli.parse_grid(["k=0.1:1.0:10", "r_min=0.5,1,2", "beta_max_deg=10,20"])
    assert len(g["k"]) == 10 and g["k"][0] == 0.1 and g["k"][-1] == 1.0
    assert g["r_min"].tolist() == [0.5, 1.0, 2.0]
    np.testing.assert_allclose(g["beta_max"], np.deg2rad([10, 20]))
    for bad in (["k"], ["k=1:2"], ["k=a,b"], ["k=0:1:0"], ["k=nan,1"]):
        with pytest.raises(ValueError, match="--grid"):
            cli.parse_grid(bad)
    with pytest.raises(ValueError, match="--set"):
        cli.parse_set(["delta"])


def test_simulate_writes_the_log_and_the_figure(tmp_path, capsys):
    out, png = tmp_path / "run.csv", tmp_path / "run.png"
    assert cli.main(["simulate", "uturn", "--law", "vfalos", "--set", "delta=4",
                     "--duration", "60", "--out", str(out), "--plot", str(png)]) == 0
    df = pd.read_csv(out)
    assert df["t"].iloc[-1] == pytest.approx(60.0)
    assert df["y_e"].iloc[0] == pytest.approx(5.0)
    direct = ul.simulate(*_scenario_and_law("uturn", "vfalos", delta=4.0, duration=60.0)).df
    np.testing.assert_allclose(df["y_e"], direct["y_e"], rtol=1e-12, atol=1e-12)
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "VFALOS: rms_ye=" in capsys.readouterr().out


def _scenario_and_law(name, law, duration, **params):
    sc, laws = load_scenario(name)
    p = laws[law].params()
    p.update(params)
    return sc.replace(duration=duration), type(laws[law])(**p)


def test_compare_writes_table_and_figures(tmp_path):
    assert cli.main(["compare", "uturn", "--laws", "tlos,vfalos", "--duration", "60",
                     "--out", str(tmp_path)]) == 0
    t = pd.read_csv(tmp_path / "metrics.csv")
    assert t["law"].tolist() == ["TLOS", "VFALOS"]
    assert (tmp_path / "compare.pdf").exists() and (tmp_path / "compare.png").exists()


def test_bad_input_is_one_line_and_exit_code_2():
    for argv in (["simulate", "nope"], ["simulate", "uturn", "--law", "pid"],
                 ["simulate", "uturn", "--set", "delta=-1"],
                 ["sweep", "uturn", "--grid", "k=1:2", "--out", "x.csv"]):
        p = subprocess.run([sys.executable, "-m", "usvlos.cli", *argv], capture_output=True,
                           text=True)
        assert p.returncode == 2, argv
        assert p.stderr.count("\n") == 1 and p.stderr.startswith("usvlos: error:"), p.stderr
        assert "Traceback" not in p.stderr


def test_help_everywhere():
    for sub in ("", "simulate", "compare", "sweep", "animate", "figures", "scenarios"):
        p = subprocess.run([sys.executable, "-m", "usvlos.cli", *([sub] if sub else []),
                            "--help"], capture_output=True, text=True)
        assert p.returncode == 0 and "usage: usvlos" in p.stdout


def test_scenarios_lists_names(capsys):
    assert cli.main(["scenarios"]) == 0
    assert "uturn" in capsys.readouterr().out


def test_animation_gif_has_the_frames_and_moves_the_boat(tmp_path):
    from PIL import Image

    from usvlos.animation import animate
    sc, laws = load_scenario("uturn")
    res = ul.simulate(sc.replace(duration=20.0), laws["vfalos"])
    f = animate(res, tmp_path / "a.gif", fps=5, speedup=10.0)[0]
    im = Image.open(f)
    assert im.n_frames == 11                        # 0, 2, ..., 20 s
    frames = []
    for k in (0, 10):
        im.seek(k)
        frames.append(np.asarray(im.convert("L"), dtype=float))
    assert np.abs(frames[0] - frames[1]).sum() > 0  # something moved
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        animate(res, tmp_path / "a.avi")


def test_duration_is_honoured_with_a_mission_and_angles_take_degrees(tmp_path):
    out = tmp_path / "m.csv"
    assert cli.main(["simulate", "--mission", "tests/fixtures/missions/takeoff_first.waypoints",
                     "--duration", "20", "--set", "beta_max_deg=10", "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert df["t"].iloc[-1] == pytest.approx(20.0)          # not the 3600 s default
    assert cli.parse_set(["beta_max_deg=10"], "vfalos") == {"beta_max": pytest.approx(math.radians(10))}
    assert cli.parse_set(["course=false"], "nelson") == {"course": False}
    assert cli._join_negative_values(["--seeds", "-1,2", "--out", "x"]) == ["--seeds=-1,2", "--out", "x"]
    assert cli.parse_seeds("0:3") == range(0, 3) and cli.parse_seeds("7") == [7]


def test_animation_refuses_bad_options_before_drawing(tmp_path):
    from usvlos.animation import MAX_FRAMES, animate, check_options, frame_count
    assert frame_count(400.0, 10, 10.0) == 401
    assert frame_count(299.9, 10, 1.0) == 3000 <= MAX_FRAMES
    check_options("a.gif", 10, 1.0, duration=299.9)
    with pytest.raises(ValueError, match=r"gives 3001 frames for 300 s; at most 3000"):
        check_options("a.gif", 10, 1.0, duration=300.0)
    for kw, match in ((dict(fps=True), "fps=True"), (dict(fps=61), r"\[1, 60\]"),
                      (dict(speedup=float("nan")), "speedup=nan")):
        opts = dict(fps=10, speedup=10.0)
        opts.update(kw)
        with pytest.raises(ValueError, match=match):
            check_options("a.gif", **opts)
    sc, laws = load_scenario("uturn")
    res = ul.simulate(sc.replace(duration=10.0), laws["vfalos"])
    with pytest.raises(ValueError, match=r"length=0 must be None or a hull length > 0 m"):
        animate(res, tmp_path / "a.gif", length=0)
    assert not (tmp_path / "a.gif").exists()


def test_negative_value_options_are_the_numeric_options():
    # the hand-kept list of options whose value may start with "-" is pinned to the parser
    p = cli._parser()
    numeric = set()
    for sub in p._subparsers._group_actions[0].choices.values():
        for a in sub._actions:
            if a.type in (cli._finite_arg, cli._int_arg) or a.dest in ("seeds", "set", "grid"):
                numeric |= {o for o in a.option_strings if o.startswith("--")}
    assert set(cli._VALUE_OPTIONS) == numeric
