"""The numba cache folder follows the kernels' sources (numba alone misses cross-module edits)."""

from pathlib import Path

import numba

import usvlos
from usvlos import _jit_cache


def test_every_module_with_kernels_is_hashed():
    root = Path(usvlos.__file__).parent
    with_kernels = {str(p.relative_to(root)) for p in root.rglob("*.py")
                    if "numba.njit" in p.read_text() and p.name != "_jit_cache.py"
                    and "__pycache__" not in p.parts}
    assert with_kernels | set(_jit_cache.COMPILED_IN) == set(_jit_cache.KERNEL_MODULES)


def test_cache_folder_is_named_after_the_kernel_hash(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    folder = _jit_cache.configure()
    assert folder.name == f"numba-{_jit_cache.kernel_hash()}"
    assert numba.config.CACHE_DIR == str(folder)
    # an edit of any kernel module changes the hash
    src = tmp_path / "pkg"
    for name in _jit_cache.KERNEL_MODULES:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_bytes((Path(usvlos.__file__).parent / name).read_bytes())
    monkeypatch.setattr(_jit_cache, "_HERE", src)
    before = _jit_cache.kernel_hash()
    (src / "_path_kernels.py").write_text((src / "_path_kernels.py").read_text() + "\n# edited\n")
    assert _jit_cache.kernel_hash() != before


def test_user_cache_dir_is_respected(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "somewhere"))
    assert _jit_cache.configure() is None


# ----------------------------------------------------------------------------------------
# Whose code runs: only folders of the current user that nobody else can write

def test_a_folder_others_can_write_is_not_used_for_the_generated_loops(monkeypatch, tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)                                  # like /tmp/usvlos-engines was
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(shared))
    assert _jit_cache.generated_folder() is None
    from usvlos import _engine
    path = _engine._write("usvlos_engine_probe", "X = 1\n")
    assert path.parent == _jit_cache.private_temp_folder()
    assert not (shared / "engines").exists()
    mode = path.parent.stat().st_mode & 0o777
    assert mode == 0o700
    private = tmp_path / "private"
    private.mkdir(mode=0o700)
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(private))
    assert _jit_cache.generated_folder() == private / "engines"
    assert (private / "engines").stat().st_mode & 0o777 == 0o700


def test_no_fixed_shared_folder_is_named_in_the_engine():
    src = (Path(usvlos.__file__).parent / "_engine.py").read_text()
    assert "usvlos-engines" not in src and "gettempdir" not in src


def test_without_a_private_package_folder_or_home_the_cache_is_a_private_temp(monkeypatch,
                                                                              tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    pkg.chmod(0o775)                                     # group-writable: not ours alone
    monkeypatch.setattr(_jit_cache, "_HERE", pkg)
    monkeypatch.setattr(_jit_cache, "kernel_hash", lambda: "0" * 16)
    monkeypatch.delenv("HOME", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    folder = _jit_cache._choose()
    assert folder.parent == _jit_cache.private_temp_folder()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    folder = _jit_cache._choose()
    assert folder == tmp_path / "xdg" / "usvlos" / ("numba-" + "0" * 16)
    assert folder.stat().st_mode & 0o777 == 0o700


def test_an_unwritable_numba_cache_dir_or_no_home_still_imports_and_temp_is_removed(tmp_path):
    """/proc cannot be written even by root: numba alone fails with 'no locator available'."""
    import os
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k not in ("HOME", "XDG_CACHE_HOME")}
    env["NUMBA_CACHE_DIR"] = "/proc/usvlos-cannot-write"
    script = ("import numba, usvlos; from usvlos import paths, _jit_cache; "
              "print(numba.config.CACHE_DIR); print(_jit_cache.private_temp_folder())")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, timeout=600)
    assert out.returncode == 0, out.stderr[-1500:]
    cache, temp = out.stdout.split()
    assert not cache.startswith("/proc")
    assert not Path(temp).exists()                       # removed at exit


def test_a_damaged_numba_index_is_deleted_with_its_data(tmp_path):
    import pickle
    good = tmp_path / "mod.f-1.py311.nbi"
    with open(good, "wb") as f:
        pickle.dump("0.68.1", f)
        f.write(pickle.dumps((("stamp", 1), {})))
    (tmp_path / "mod.f-1.py311.1.nbc").write_bytes(b"data")
    sub = tmp_path / "engines"
    sub.mkdir()
    empty = sub / "eng.run-2.py311.nbi"
    empty.write_bytes(b"")                               # what a crash can leave
    data = sub / "eng.run-2.py311.1.nbc"
    data.write_bytes(b"data")
    truncated = sub / "eng.other-3.py311.nbi"
    truncated.write_bytes(good.read_bytes()[:-5])
    assert _jit_cache.drop_damaged_indexes(tmp_path) == 2
    assert good.exists() and (tmp_path / "mod.f-1.py311.1.nbc").exists()
    assert not empty.exists() and not data.exists() and not truncated.exists()
