"""The README's code runs as it stands, and prints what the README says it prints.

Every ```python block under the heading ``## Your own guidance law`` is executed, and so is any
other README python block preceded by the line ``<!-- runnable -->``. Each block runs in a fresh
namespace with its stdout captured; a ```text block that directly follows it (after a line
``prints``) is its expected output, compared verbatim. The blocks of the own-law section are also
checked for what their numbers mean (a curvature feed-forward of 0 is plain LOS, the error
falls as the feed-forward grows, the vessel's top speed is its thrust against its damping).
"""

import contextlib
import io
import re
import shutil
import subprocess
from pathlib import Path

import pytest

import usvlos as ul

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION = "## Your own guidance law"
MARKER = "<!-- runnable -->"
_FENCE = re.compile(r"^```(\w*)\s*$")


def _blocks(text):
    """``(line, kind, source, marked, end)`` for every fenced block: its first line (the opening
    fence, 1-based), its language, its text, whether MARKER precedes it, its closing line."""
    out = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if m and m.group(1):
            j = i + 1
            while j < len(lines) and lines[j].strip() != "```":
                j += 1
            if j == len(lines):
                raise AssertionError(f"README.md line {i + 1}: unclosed ``` block")
            prev = next((ln.strip() for ln in reversed(lines[:i]) if ln.strip()), "")
            out.append((i + 1, m.group(1), "\n".join(lines[i + 1:j]) + "\n", prev == MARKER,
                        j + 1))
            i = j + 1
        else:
            i += 1
    return out


def _section_span(text):
    start = text.find("\n" + SECTION + "\n")
    assert start >= 0, f"README.md has no section {SECTION!r}"
    nxt = text.find("\n## ", start + 1)
    return start, (len(text) if nxt < 0 else nxt)


def _runnable():
    """The blocks to run: ``(name, source, expected output or None, in the own-law section)``."""
    text = README.read_text()
    start, end = _section_span(text)
    first_line = text[:start].count("\n") + 2
    last_line = text[:end].count("\n") + 1
    blocks = _blocks(text)
    found = []
    lines = text.splitlines()
    for k, (line, kind, src, marked, end) in enumerate(blocks):
        own = first_line <= line <= last_line
        if kind != "python" or not (own or marked):
            continue
        expected = None
        if k + 1 < len(blocks) and blocks[k + 1][1] == "text":
            between = lines[end:blocks[k + 1][0] - 1]
            if [ln.strip() for ln in between if ln.strip()] == ["prints"]:
                expected = blocks[k + 1][2]
        found.append((f"README.md:{line}", src, expected, own))
    return found


BLOCKS = _runnable()


def _exec(name, src):
    out = io.StringIO()
    namespace = {"__name__": f"readme_block_{name.split(':')[1]}"}
    with contextlib.redirect_stdout(out):
        exec(compile(src, name, "exec"), namespace)
    return out.getvalue(), namespace


def test_the_own_law_section_has_its_two_blocks_with_their_outputs():
    own = [b for b in BLOCKS if b[3]]
    assert len(own) == 2, [b[0] for b in own]
    assert all(b[2] is not None for b in own)        # each shows what it prints
    assert "class CurvatureLOS(GuidanceLaw)" in own[0][1]
    assert "Vessel3DOF(" in own[1][1]


def _untracked():
    """The repository's untracked files (ignored ones included: a store under data/sweeps/
    is ignored by git, and still a file left behind), or None without git."""
    if shutil.which("git") is None:
        return None
    p = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all", "--ignored"],
                       cwd=README.parent, capture_output=True, text=True)
    if p.returncode != 0:
        return None
    return {ln[3:] for ln in p.stdout.splitlines() if ln[:2] in ("??", "!!")
            and "__pycache__" not in ln and not ln[3:].startswith(".venv")}


@pytest.mark.parametrize("name, src, expected, own", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_readme_block_runs_and_prints_what_the_readme_shows(name, src, expected, own, tmp_path,
                                                            monkeypatch):
    # from a folder that is not the repository's, and leaving no file in the repository
    before = _untracked()
    monkeypatch.chdir(tmp_path)
    printed, _ = _exec(name, src)
    assert printed.strip(), f"{name} prints nothing to check"
    if expected is not None:
        assert printed == expected, f"{name} printed:\n{printed}\nthe README shows:\n{expected}"
    after = _untracked()
    assert after == before, f"{name} left files in the repository: {sorted(after - before)}"


def test_the_sweep_example_runs_and_seeds_only_the_noisy_sweep():
    name, src, _, _ = next(b for b in BLOCKS if "ul.sweep(" in b[1])
    _, ns = _exec(name, src)
    table, seeded = ns["table"], ns["seeded"]
    # no noise: one run per grid point, and each gives its own numbers
    assert len(table) == 9 and table["rms_ye"].nunique() == 9
    # with noise each seed is its own realisation: 4 distinct results per k
    assert len(seeded) == 12
    assert (seeded.groupby("k")["rms_ye"].nunique() == 4).all()
    assert not str(ns["folder"]).startswith(str(README.parent))


def _numbers(line):
    return [float(v) for v in re.findall(r"[-+]?\d+\.\d+", line)]


def test_own_law_block_numbers_mean_what_they_say():
    name, src, _, _ = next(b for b in BLOCKS if b[3] and "CurvatureLOS" in b[1])
    printed, ns = _exec(name, src)
    lines = printed.splitlines()
    ff = [ln for ln in lines if ln.startswith("CurvatureLOS k_ff")]
    assert len(ff) == 3
    k = [_numbers(ln)[0] for ln in ff]
    rms = [_numbers(ln)[-1] for ln in ff]
    assert k == [0.0, 0.5, 1.0]
    # k_ff = 0 is the built-in LOS with the same lookahead, to the printed digit
    scenario = ns["scenario"]
    los = ul.simulate(scenario, ul.guidance.LOS(delta=5.0)).metrics(t_start=20.0)["rms_ye"][0]
    assert rms[0] == pytest.approx(los, abs=5e-4)
    assert ns["rms"][0] == pytest.approx(los, rel=1e-12)
    # aiming inside the U-turn's arc reduces the error, more with a larger gain
    assert rms[2] < rms[1] < rms[0]
    # the VFALOS line is the scenario's VFALOS
    vf = _numbers(next(ln for ln in lines if ln.startswith("VFALOS")))[-1]
    ref = ul.simulate(scenario, ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0))
    assert vf == pytest.approx(ref.metrics(t_start=20.0)["rms_ye"][0], abs=5e-4)
    # the bad parameter is named, with its value, its range and the law
    assert lines[-1] == "k_ff=-1.0 must be >= 0 (CurvatureLOS)"


def test_own_vessel_block_numbers_mean_what_they_say():
    name, src, _, _ = next(b for b in BLOCKS if b[3] and "Vessel3DOF(" in b[1])
    printed, ns = _exec(name, src)
    boat = ns["boat"]
    top = _numbers(printed.splitlines()[0])[0]
    # top speed: both propellers at n_max against the linear surge damping, 2 k_pos n_max^2 / D11
    assert top == pytest.approx(2 * boat.k_pos * boat.n_max ** 2 / boat.surge_damping, abs=5e-3)
    assert boat.max_speed > 1.5                      # the U-turn's 1.5 m/s is within reach
    res = ns["res"]
    assert res.scenario.vessel is boat and res.end_time[0] < res.scenario.duration
    # the autopilot was derived for this boat, not the Otter's
    assert ul.control.default_controller(boat) != ul.control.default_controller(ul.vessels.Otter())
    rms = _numbers(printed.splitlines()[1])[-1]
    assert 0.0 < rms < 2.0                           # it follows the U-turn (5 m initial offset)


def test_a_broken_block_fails(tmp_path):
    """The runner itself: a block that raises, or prints something else, is a failure."""
    with pytest.raises(ZeroDivisionError):
        _exec("README.md:1", "print(1 / 0)\n")
    printed, _ = _exec("README.md:2", "print(f'{2.0:.3f}')\n")
    assert printed == "2.000\n"
    doc = "## A\n\n" + MARKER + "\n```python\nx = 1\n```\n\n```python\ny = 2\n```\n"
    assert [(b[1], b[3]) for b in _blocks(doc)] == [("python", True), ("python", False)]
