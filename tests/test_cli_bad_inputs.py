"""Every subcommand with a table of bad inputs: exit code 2, one line on stderr, no traceback,
and (the outputs and options being checked first) no simulation, sweep or rendering started."""

import subprocess
import sys

import pytest

import usvlos
import usvlos.animation
from usvlos import cli

FIX = "tests/fixtures/missions"


@pytest.fixture
def paths(tmp_path):
    a_file = tmp_path / "a_file.txt"
    a_file.write_text("x")
    folder = tmp_path / "folder"
    folder.mkdir()
    laws5 = tmp_path / "laws5.toml"
    laws5.write_text('laws = 5\n[path]\ntype = "line"\nstart = [0, 0]\nend = [10, 0]\n')
    return {"FILE": str(a_file), "DIR": str(folder), "OUT": str(tmp_path / "o"),
            "LAWS5": str(laws5)}


CASES = [
    # --- simulate: law parameters
    (["simulate", "uturn", "--set", "foo=1"], "VFALOS has no parameter 'foo'"),
    (["simulate", "uturn", "--law", "tlos", "--set", "delta=5"], "TLOS has no parameter 'delta'"),
    (["simulate", "uturn", "--set", "delta_deg=5"], "delta is not an angle"),
    (["simulate", "uturn", "--set", "k=true"], "k is a number, not a flag"),
    (["simulate", "uturn", "--set", "k"], "expected NAME=VALUE"),
    (["simulate", "uturn", "--set", "k=abc"], "'abc' is not a number"),
    (["simulate", "uturn", "--set", "k=nan"], "must be finite"),
    (["simulate", "uturn", "--set", "k=1", "--set", "k=2"], "k is given twice"),
    (["simulate", "uturn", "--set", "k=-1"], "k=-1.0 must be > 0"),
    (["simulate", "uturn", "--law", "nelson", "--set", "course=2"], "course is a flag"),
    (["simulate", "uturn", "--law", "pid"], "'pid' is not known"),
    # --- simulate: time grid
    (["simulate", "uturn", "--duration", "0"], "duration=0.0 must be > 0"),
    (["simulate", "uturn", "--duration", "-5"], "must be > 0"),
    (["simulate", "uturn", "--duration", "nan"], "argument --duration: 'nan' must be finite"),
    (["simulate", "uturn", "--duration", "abc"], "'abc' is not a number"),
    (["simulate", "uturn", "--duration", "1.03"], "nearest allowed durations are 1 s or 1.1 s"),
    (["simulate", "uturn", "--duration", "1e9"], None),     # memory: refused before the run
    (["simulate", "uturn", "--duration", "30", "--t-start", "1000"], "--t-start 1000 must lie in [0, 30)"),
    (["simulate", "uturn", "--t-start", "-5"], "--t-start -5 must lie in"),
    (["simulate", "uturn", "--t-start", "nan"], "must be finite"),
    # --- simulate: scenario and mission
    (["simulate", "nope"], "scenario 'nope' is not a file"),
    (["simulate"], "a SCENARIO"),
    (["simulate", "DIR"], "is a directory"),
    (["simulate", "LAWS5"], "laws is 5"),
    (["simulate", "uturn", "--mission", f"{FIX}/repeats.waypoints"], "not both"),
    (["simulate", "--mission", f"{FIX}/missing.waypoints"], "No such file"),
    (["simulate", "uturn", "--turn-radius", "5"], "--turn-radius applies to --mission only"),
    (["simulate", "--mission", f"{FIX}/repeats.waypoints", "--turn-radius", "1000"], "does not fit"),
    (["simulate", "--mission", f"{FIX}/repeats.waypoints", "--duration", "0"], "duration=0.0 must be > 0"),
    # --- simulate: outputs
    (["simulate", "uturn", "--out", ""], "--out '' is empty"),
    (["simulate", "uturn", "--out", "FILE/x.csv"], "is a file, not a folder"),
    (["simulate", "uturn", "--out", "/proc/usvlos-no/x.csv"], "cannot create the folder"),
    (["simulate", "uturn", "--out", "OUT.txt"], "must end in .csv"),
    (["simulate", "uturn", "--plot", "OUT.bmp"], "must end in .png or .pdf or .svg"),
    (["simulate", "uturn", "--plot", "DIR"], "must end in"),
    # --- compare
    (["compare", "uturn", "--laws", "", "--out", "OUT"], "needs at least one law"),
    (["compare", "uturn", "--laws", "tlos,pid", "--out", "OUT"], "'pid' is not known"),
    (["compare", "uturn", "--laws", "tlos,TLOS", "--out", "OUT"], "names a law twice"),
    (["compare", "uturn", "--out", ""], "--out '' is empty"),
    (["compare", "uturn", "--out", "FILE"], "is a file, not a folder"),
    (["compare", "uturn", "--out", "OUT", "--t-start", "500"], "must lie in [0, 400)"),
    (["compare", "uturn"], "the following arguments are required: --out"),
    # --- sweep
    (["sweep", "uturn", "--grid", "k=1:2", "--out", "OUT.csv"], "a range is A:B:N"),
    (["sweep", "uturn", "--out", "OUT.csv"], "--grid NAME=... is needed"),
    (["sweep", "uturn", "--grid", "delta_deg=1,2", "--out", "OUT.csv"], "delta is not an angle"),
    (["sweep", "uturn", "--grid", "foo=1,2", "--out", "OUT.csv"], "has no parameter 'foo'"),
    (["sweep", "uturn", "--grid", "k=0.1,0.2", "--seeds", "-1,2", "--out", "OUT.csv"],
     "seed -1 is outside [0, 2**63)"),
    (["sweep", "uturn", "--grid", "k=0.1", "--seeds", "0:100000000000000000000", "--out", "OUT.csv"],
     "seed 100000000000000000000 is outside"),
    (["sweep", "uturn", "--grid", "k=0.1", "--seeds", "5:5", "--out", "OUT.csv"], "needs B > A"),
    (["sweep", "uturn", "--grid", "k=0.1", "--seeds", "a,b", "--out", "OUT.csv"], "expected A:B"),
    (["sweep", "uturn", "--grid", "k=0.1,0.2", "--set", "k=0.3", "--out", "OUT.csv"],
     "k is given with --grid and with --set"),
    (["sweep", "uturn", "--law", "pid", "--grid", "k=1", "--out", "OUT.csv"], "'pid' is not known"),
    (["sweep", "uturn", "--law", "tlos", "--grid", "arc_min=0,1", "--out", "OUT.csv"], "is a flag"),
    (["sweep", "uturn", "--grid", "k=0.1", "--out", ""], "--out '' is empty"),
    (["sweep", "uturn", "--grid", "k=0.1", "--out", "DIR"], "is a folder"),
    (["sweep", "uturn", "--grid", "k=0.1", "--out", "OUT.csv", "--t-start", "400"], "must lie in"),
    # --- animate
    (["animate", "uturn", "--speedup", "1e-6", "--out", "OUT.gif"], "frames for 400 s; at most 3000"),
    (["animate", "uturn", "--fps", "1000", "--out", "OUT.gif"], "fps=1000 must be a whole number in [1, 60]"),
    (["animate", "uturn", "--fps", "0", "--out", "OUT.gif"], "fps=0"),
    (["animate", "uturn", "--fps", "2.5", "--out", "OUT.gif"], "'2.5' is not a whole number"),
    (["animate", "uturn", "--speedup", "inf", "--out", "OUT.gif"], "must be finite"),
    (["animate", "uturn", "--speedup", "0", "--out", "OUT.gif"], "speedup=0.0 must be a finite number > 0"),
    (["animate", "uturn", "--out", "OUT.avi"], ".gif or .mp4"),
    (["animate", "uturn", "--out", "/proc/usvlos-no/x.gif"], "cannot create the folder"),
    (["animate", "uturn", "--laws", "pid", "--out", "OUT.gif"], "'pid' is not known"),
    # --- figures, scenarios, the command itself
    (["figures", "nope"], "figure 'nope' is not known"),
    (["figures", "--out", ""], "--out '' is empty"),
    (["figures", "--out", "FILE"], "is a file, not a folder"),
    (["scenarios", "extra"], "unrecognized arguments: extra"),
    ([], "the following arguments are required: COMMAND"),
    (["bogus"], "invalid choice: 'bogus'"),
]


@pytest.mark.parametrize("argv, match", CASES, ids=[" ".join(a) or "(none)" for a, _ in CASES])
def test_bad_input_exit_2_one_line_no_work(argv, match, paths, capsys, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError(f"the work started for {argv}")

    if "1e9" not in argv:       # that one is refused by the simulator's memory check
        monkeypatch.setattr(usvlos, "simulate", no_work)
    monkeypatch.setattr(usvlos, "sweep", no_work)
    monkeypatch.setattr(usvlos.animation, "animate", no_work)
    argv = [paths.get(a, a) for a in argv]
    argv = [a.replace("FILE/", paths["FILE"] + "/") for a in argv]
    argv = [paths["OUT"] + a[3:] if a.startswith("OUT") else a for a in argv]
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("usvlos: error: "), err
    assert "Traceback" not in err
    if match is not None:
        assert match in err, err


@pytest.mark.slow
def test_a_few_in_a_real_process():
    # no traceback reaches the terminal, argparse errors included
    for argv in (["simulate", "uturn", "--set", "delta_deg=5"], ["sweep", "uturn", "--seeds", "-1,2",
                                                                  "--grid", "k=1", "--out", "x.csv"],
                 ["animate", "uturn", "--fps", "x", "--out", "a.gif"]):
        p = subprocess.run([sys.executable, "-m", "usvlos.cli", *argv], capture_output=True, text=True)
        assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
        assert p.stderr.startswith("usvlos: error:") and "Traceback" not in p.stderr
