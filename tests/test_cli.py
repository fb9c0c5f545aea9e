"""The usvlos command, scenario files and animation."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import usvlos as ul
from usvlos import cli
from usvlos.paper.comparison import tuned_laws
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
    with pytest.raises(ValueError, match=r"bad.toml \[laws.vfalos\]: delta=-2.0 must be > 0$"):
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
    printed = capsys.readouterr().out
    assert "VFALOS, tuned gains, delta from --set: delta=4 m, gamma=" in printed
    assert "metrics over t >= 20 s: rms_ye=" in printed


def _scenario_and_law(name, law, duration, **params):
    sc, _ = load_scenario(name)
    laws = tuned_laws(sc.path, [law])                 # the command line's default gains
    p = laws[law].params()
    p.update(params)
    return sc.replace(duration=duration), type(laws[law])(**p)


def test_compare_writes_table_and_figures(tmp_path):
    assert cli.main(["compare", "uturn", "--laws", "tlos,vfalos", "--duration", "60",
                     "--out", str(tmp_path)]) == 0
    t = pd.read_csv(tmp_path / "metrics.csv")
    assert t["law"].tolist() == ["TLOS", "VFALOS"]
    assert (tmp_path / "compare.pdf").exists() and (tmp_path / "compare.png").exists()


@pytest.mark.slow
def test_bad_input_is_one_line_and_exit_code_2():
    for argv in (["simulate", "nope"], ["simulate", "uturn", "--law", "pid"],
                 ["simulate", "uturn", "--set", "delta=-1"],
                 ["sweep", "uturn", "--grid", "k=1:2", "--out", "x.csv"]):
        p = subprocess.run([sys.executable, "-m", "usvlos.cli", *argv], capture_output=True,
                           text=True)
        assert p.returncode == 2, argv
        assert p.stderr.count("\n") == 1 and p.stderr.startswith("usvlos: error:"), p.stderr
        assert "Traceback" not in p.stderr


@pytest.mark.slow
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
                     "--duration", "30", "--set", "beta_max_deg=10", "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert df["t"].iloc[-1] == pytest.approx(30.0)          # not the 3600 s default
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


# ----------------------------------------------------------------------------------------
# What a new user sees first (issue 18)


def test_compare_runs_the_tuned_laws_by_default_and_agrees_with_the_readme(tmp_path, capsys):
    # the README: with the held-out tuned gains (one search for every law) the vector-field
    # laws lead the U-turn by 25 % or more of TLOS's RMS, and the README quotes what it prints
    assert cli.main(["compare", "uturn", "--laws", "tlos,vfilos,vfalos",
                     "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "metrics over t >= 20 s:" in printed and "rms_ye [m]" in printed
    assert printed.count("tuned gains: ") == 3
    rms = pd.read_csv(tmp_path / "metrics.csv").set_index("law")["rms_ye"]
    assert rms["VFALOS"] < 0.75 * rms["TLOS"] and rms["VFILOS"] < 0.75 * rms["TLOS"]
    readme = (Path(cli.__file__).resolve().parents[1] / "README.md").read_text()
    quoted = (f"prints RMS `y_e` {rms['TLOS']:.3f} m for TLOS, {rms['VFILOS']:.3f} m\nfor VFILOS "
              f"and {rms['VFALOS']:.3f} m for VFALOS")
    assert quoted in readme, quoted


def test_nominal_gains_are_one_flag_away(tmp_path, capsys):
    assert cli.main(["simulate", "uturn", "--gains", "nominal", "--duration", "60",
                     "--out", str(tmp_path / "n.csv")]) == 0
    assert "VFALOS, nominal gains: delta=5 m, gamma=0.002 1/(m s), k=0.3 1/m, r_min=1 m" in (
        capsys.readouterr().out)
    sc, laws = load_scenario("uturn")
    direct = ul.simulate(sc.replace(duration=60.0), laws["vfalos"]).df
    np.testing.assert_allclose(pd.read_csv(tmp_path / "n.csv")["y_e"], direct["y_e"],
                               rtol=1e-12, atol=1e-12)


def test_tuned_gains_are_the_tuning_table_with_tlos_arc_rule_on_the_path():
    from usvlos.paper import comparison as cmp
    table = pd.read_csv(cmp.TUNED_PARAMETERS)           # the held-out tuning, one set per autopilot
    table = table[table["turn_ff"].astype(str) == "False"].set_index("law")
    sc, _ = load_scenario("lawnmower")
    laws = cmp.tuned_laws(sc.path)
    assert list(laws) == list(table.index)
    for name, law in laws.items():
        for k, v in law.params().items():
            if k == "kappa_arc":                 # Lenes' rule on this path's arcs, not training's
                assert v == pytest.approx(cmp.KAPPA_ARC_FRACTION * sc.path.max_curvature)
            elif k in table.columns and pd.notna(table.loc[name, k]):
                assert v == table.loc[name, k], (name, k)
    with pytest.raises(ValueError, match="law 'nelson' has no tuned gains"):
        cmp.tuned_laws(sc.path, ["nelson"])


def test_a_law_without_tuned_gains_says_so(capsys):
    assert cli.main(["simulate", "uturn", "--law", "nelson", "--duration", "30"]) == 0
    assert capsys.readouterr().out.startswith("Nelson, default gains (not tuned): k_line=0.2 1/m")


def test_every_default_is_shown_in_help():
    p = cli._parser()
    for name, sub in p._subparsers._group_actions[0].choices.items():
        formatter = sub._get_formatter()
        for a in sub._actions:
            if not a.option_strings or a.dest == "help" or a.default is False or a.required:
                continue
            text = formatter._expand_help(a) if a.help else ""
            assert "default" in text, (name, a.option_strings, text)
    assert "(default: 20.0)" in " ".join(
        p._subparsers._group_actions[0].choices["simulate"].format_help().split())


@pytest.mark.slow
def test_an_error_names_its_subject_once():
    p = subprocess.run([sys.executable, "-m", "usvlos.cli", "simulate", "uturn", "--set", "k=-1"],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr == "usvlos: error: --law vfalos: k=-1.0 must be > 0\n"


def test_missions_by_name_from_any_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["missions"]) == 0
    listed = capsys.readouterr().out
    assert listed.startswith("lake             lake.waypoints (waypoints, 8 points")
    assert cli.main(["simulate", "--mission", "lake", "--duration", "30",
                     "--out", "m.csv"]) == 0
    by_name = pd.read_csv(tmp_path / "m.csv")
    from usvlos import missions
    assert missions.resolve_mission("lake") == missions.EXAMPLE_DIR / "lake.waypoints"
    assert cli.main(["simulate", "--mission", str(missions.EXAMPLE_DIR / "lake.waypoints"),
                     "--duration", "30", "--out", "f.csv"]) == 0
    pd.testing.assert_frame_equal(by_name, pd.read_csv(tmp_path / "f.csv"))
    assert cli.main(["simulate", "--mission", "lak", "--duration", "30"]) == 2
    assert "--mission 'lak' is not a file nor one of the shipped missions" in capsys.readouterr().err


def test_animate_prints_what_it_wrote(tmp_path, capsys):
    out = tmp_path / "a.gif"
    assert cli.main(["animate", "uturn", "--laws", "vfalos", "--duration", "20",
                     "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out}: 21 frames of 1280 x 720 px, 2.1 s at 10 fps (20 s simulated)" in printed
    with pytest.raises(cli.CLIError, match="unrecognized arguments: --t-start"):
        cli._parser().parse_args(["animate", "uturn", "--out", "a.gif", "--t-start", "5"])


def test_animation_is_1280_by_720_in_the_palette_with_a_fixed_title_and_legend(tmp_path):
    from PIL import Image

    from usvlos import plotting
    from usvlos.animation import animate
    sc, laws = load_scenario("uturn")
    sc = sc.replace(duration=30.0)
    res = {n.upper(): ul.simulate(sc, laws[n]) for n in ("tlos", "vfalos")}
    f = animate(res, tmp_path / "a.gif", fps=2, speedup=5.0, gains={"VFALOS": "nominal gains"})[0]
    im = Image.open(f)
    assert im.size == (1280, 720) and im.n_frames == 13         # 0, 2.5, ..., 30 s
    frames = []
    for k in (0, im.n_frames - 1):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB"), dtype=int))
    first, last = frames
    # the title band and the legend column are drawn once: the same pixels in every frame
    assert np.array_equal(first[:110], last[:110])
    assert np.array_equal(first[:420, 1130:], last[:420, 1130:])     # above the y_e panel
    assert np.abs(first - last).sum() > 0                  # the boats and lines moved
    # each law in its palette colour (its boats are filled with it; to the GIF palette's
    # rounding)
    for law in ("tlos", "vfalos"):
        rgb = np.array([int(plotting.LAW_COLORS[law][i:i + 2], 16) for i in (1, 3, 5)])
        near = np.abs(last[110:, :1130] - rgb).max(axis=2) <= 16
        assert near.sum() > 100, law


def test_follow_and_observer_options(tmp_path, capsys):
    from usvlos.waypoints import AcceptanceRadius, AlongTrackSwitch, ClosestPoint

    assert cli.follow_arg("along_track:5").r_switch == 5.0
    r = cli.follow_arg("radius:3")
    assert isinstance(r, AcceptanceRadius) and r.radius == 3.0 and r.finish_line
    assert not cli.follow_arg("radius_only:3").finish_line
    assert isinstance(cli.follow_arg("closest_point"), ClosestPoint)
    assert isinstance(cli.follow_arg("along_track:2.5"), AlongTrackSwitch)
    for bad, match in [("mss:5", r"the rule must be one of \['closest_point', 'along_track', "
                                 r"'radius', 'radius_only', 'mission'\]"),
                       ("along_track", r"along_track takes a radius, m: along_track:R"),
                       ("closest_point:3", r"closest_point takes no radius"),
                       ("radius:x", r"the radius 'x' is not a number"),
                       ("radius:0", r"--follow 'radius:0': AcceptanceRadius: radius=0.0 must be > 0"),
                       ("mission", r"^--follow 'mission': mission takes the acceptance radii of a "
                                   r"--mission$")]:
        with pytest.raises(cli.CLIError, match=match):
            cli.follow_arg(bad)
    # a mission's own radii, the observer, the log's leg column: the run switches legs
    out = tmp_path / "m.csv"
    assert cli.main(["simulate", "--mission", "lake", "--follow", "mission:3", "--observer", "0.3",
                     "--duration", "200", "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert df["leg"].iloc[0] == 0 and df["leg"].iloc[-1] >= 1
    assert df["r_ff"].abs().max() > 0.0                    # the observer's rate feeds the autopilot
    said = capsys.readouterr().out.splitlines()
    assert said[0].startswith("follow: WaypointRadii(radii=(") and said[0].endswith(
        "; observer: LOSObserver(k_f=0.3)"), said[0]
    assert cli.main(["simulate", "uturn", "--duration", "5", "--t-start", "0"]) == 0
    assert not capsys.readouterr().out.startswith("follow:")   # the default says nothing
    assert cli.main(["simulate", "uturn", "--follow", "along_track:5", "--duration", "30"]) == 2
    assert "has fillets (turn_radius=10.0)" in capsys.readouterr().err
    assert cli.main(["simulate", "uturn", "--observer", "-1", "--duration", "30"]) == 2
    assert capsys.readouterr().err == "usvlos: error: --observer -1: LOSObserver: k_f=-1.0 must be > 0\n"
