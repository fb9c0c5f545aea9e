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
    (src / "paths.py").write_text((src / "paths.py").read_text() + "\n# edited\n")
    assert _jit_cache.kernel_hash() != before


def test_user_cache_dir_is_respected(monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/somewhere")
    assert _jit_cache.configure() is None
