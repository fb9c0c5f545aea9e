"""A word while it compiles, and the cache's folders shown and pruned."""

import logging
import os
import time
from dataclasses import dataclass

import pytest

import usvlos as ul
from usvlos import _cache_admin, _engine, _jit_cache, _warm, cli
from usvlos.guidance import GuidanceLaw, param


def _fake_cache(monkeypatch, tmp_path):
    """A cache folder ``numba-cur`` with two stale siblings: one untouched for an hour, one
    written a moment ago (a process of an earlier version may still use it)."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    current = tmp_path / "numba-cur"
    (current / "engines").mkdir(parents=True)
    (current / "engines" / "a.py").write_bytes(b"x" * 1000)
    old, recent = tmp_path / "numba-old", tmp_path / "numba-recent"
    for folder in (old, recent):
        (folder / "engines").mkdir(parents=True)
        (folder / "engines" / "b.nbc").write_bytes(b"y" * 2000)
    hour_ago = time.time() - 3600
    for p in (old, old / "engines", old / "engines" / "b.nbc"):
        os.utime(p, (hour_ago, hour_ago))
    (tmp_path / "other").mkdir()                  # not a cache folder: never touched
    monkeypatch.setattr(_jit_cache, "cache_folder", lambda: current)
    return current, old, recent


def test_stale_folders_are_listed_and_pruned_once_idle(monkeypatch, tmp_path):
    current, old, recent = _fake_cache(monkeypatch, tmp_path)
    assert _cache_admin.folders() == (current, [old, recent])
    assert _cache_admin.size(old) == 2000
    assert _cache_admin.prune() == [old]          # the recent one may still be in use
    assert not old.exists() and recent.is_dir() and current.is_dir()
    assert _cache_admin.clear() == [recent, current]
    assert not recent.exists() and not current.exists() and (tmp_path / "other").is_dir()


def test_a_user_chosen_cache_folder_is_never_pruned(monkeypatch, tmp_path):
    current, old, recent = _fake_cache(monkeypatch, tmp_path)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(current))
    assert _cache_admin.folders() == (current, [])
    assert _cache_admin.prune() == [] and _cache_admin.clear() == []
    assert old.is_dir() and recent.is_dir() and current.is_dir()


def test_cache_info_and_clear_on_the_command_line(monkeypatch, tmp_path, capsys):
    current, old, recent = _fake_cache(monkeypatch, tmp_path)
    assert cli.main(["cache", "info"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"in use: {current} (0.0 MB)"
    assert [line.split()[1] for line in out[1:]] == [str(old), str(recent)]
    assert cli.main(["cache", "clear"]) == 0
    assert capsys.readouterr().out.splitlines() == [f"removed {p}" for p in (old, recent,
                                                                             current)]
    assert cli.main(["cache", "info"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == [f"in use: {current} (0.0 MB, not made yet)", "no stale folders"]


def _uncached(monkeypatch, law_cls):
    """Make ``law_cls``'s step compile again, as for a law declared in a notebook."""
    for key in [k for k in _engine._STEPS if k[0] is law_cls]:      # (law, fingerprint)
        monkeypatch.delitem(_engine._STEPS, key)
    for key in [k for k in _engine._ENGINES if k[0] is law_cls]:
        monkeypatch.delitem(_engine._ENGINES, key)
    real = _engine._module_file
    monkeypatch.setattr(_engine, "_module_file", lambda obj: None if obj is law_cls
                        else real(obj))


def test_a_law_that_compiles_is_announced_through_logging(monkeypatch, caplog):
    @dataclass(frozen=True, eq=False)
    class NoteLOS(GuidanceLaw):
        delta: float = param(5.0, low=0.0, low_open=True)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - 0.9 * (g.y_e / p.delta)

    _uncached(monkeypatch, NoteLOS)
    line = ul.paths.Line((0.0, 0.0), (100.0, 0.0))
    with caplog.at_level(logging.INFO, logger="usvlos.engine"):
        ul.simulate(ul.vessels.Kinematic(), line, NoteLOS(), duration=2.0)
        ul.simulate(ul.vessels.Kinematic(), line, NoteLOS(), duration=2.0)
    notes = [r.getMessage() for r in caplog.records
             if r.name == "usvlos.engine" and "guidance law" in r.getMessage()]
    # once, before the compilation, with what is compiled and about how long it takes (the
    # loop of the vessel class is announced too when this process compiles it)
    assert notes == ["compiling the guidance law "
                     "test_a_law_that_compiles_is_announced_through_logging.<locals>.NoteLOS "
                     "(about 1-3 s, once: it is then cached on disk)"]


@pytest.mark.parametrize("quiet", [False, True])
def test_the_command_line_says_what_it_compiles_unless_quiet(monkeypatch, capsys, quiet):
    _uncached(monkeypatch, ul.guidance.LOS)
    argv = ["simulate", "uturn", "--law", "los", "--duration", "2", "--t-start", "0"] + (
        ["--quiet"] * quiet)
    assert cli.main(argv) == 0
    err = capsys.readouterr().err
    note = "usvlos: compiling the guidance law LOS (about 1-3 s"
    assert (note in err) is not quiet
    assert logging.getLogger("usvlos.engine").handlers == []      # nothing left behind


def test_a_cached_loop_is_not_announced():
    res = ul.simulate(ul.vessels.Kinematic(), ul.paths.Line((0.0, 0.0), (50.0, 0.0)),
                      ul.guidance.LOS(), duration=1.0)
    assert res.status.shape == (1, 5)
    eng = _engine.engine(ul.guidance.LOS, ul.vessels.Kinematic)
    assert _engine._loop_is_cached(eng.loop)
    assert not eng._announce


def test_cache_warm_compiles_only_what_the_cache_lacks(monkeypatch):
    @dataclass(frozen=True, eq=False)
    class WarmLOS(GuidanceLaw):
        delta: float = param(6.0, low=0.0, low_open=True)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - 0.7 * (g.y_e / p.delta)

    kin = ul.vessels.Kinematic()
    pair = [("WarmLOS", "Kinematic")]
    before = _engine.is_cached(WarmLOS, ul.vessels.Kinematic)    # an earlier session's cache
    assert _warm.warm([WarmLOS], [kin]) == ([] if before else pair)
    assert _engine.is_cached(WarmLOS, ul.vessels.Kinematic)
    assert _warm.warm([WarmLOS], [kin]) == []              # warm: nothing runs
    _uncached(monkeypatch, WarmLOS)       # as a law in a notebook: nothing of it on disk
    assert not _engine.is_cached(WarmLOS, ul.vessels.Kinematic)
    assert _warm.warm([WarmLOS], [kin]) == pair


def test_cache_warm_on_the_command_line_says_what_it_compiled(monkeypatch, capsys):
    @dataclass(frozen=True, eq=False)
    class CliLOS(GuidanceLaw):
        delta: float = param(7.0, low=0.0, low_open=True)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - 0.6 * (g.y_e / p.delta)

    import usvlos.guidance.laws as laws
    monkeypatch.setattr(laws, "BUILTIN_LAWS", (CliLOS,))
    monkeypatch.setattr(_warm, "_builtin_vessels", lambda: (ul.vessels.Kinematic(),))
    assert cli.main(["cache", "warm"]) == 0
    assert cli.main(["cache", "warm"]) == 0          # the second time everything is cached
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "the built-in laws and vessel loops are compiled and cached"
    assert out[0] in ("compiled 1 law-vessel pair", out[-1])
    _uncached(monkeypatch, CliLOS)
    assert cli.main(["cache", "warm"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "compiled 1 law-vessel pair\n"
    assert "usvlos: compiling the guidance law test_cache_warm_on_the_command_line" in captured.err
