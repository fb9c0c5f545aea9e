"""Every document a tracked file cites is tracked too.

The repository must stand on its own: code, tests, notebooks, the README and the docs cite
the paper (by its equation numbers), published references and files of the repository
(``docs/theory.md`` for signs and formulas), never a file outside it. These tests scan every
tracked text file (``git ls-files``) and fail with ``file:line`` of each citation that points
outside the repository or at a repository path that is not tracked.
"""

from __future__ import annotations

import fnmatch
import posixpath
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
THIS = Path(__file__).resolve().relative_to(ROOT).as_posix()

#: files that are not text (never scanned)
BINARY_SUFFIXES = {".png", ".pdf", ".jpg", ".jpeg", ".gif", ".svg", ".ico", ".gz", ".zip",
                   ".npz", ".npy", ".pkl", ".mp4", ".woff", ".woff2", ".ttf", ".nbi", ".nbc"}

#: citations of documents outside the repository, whatever the context. (The strings are
#: assembled so that this file does not cite them itself.)
OUTSIDE = {
    "EQUATIONS" + ".md": "the project's background sheet, not part of the repository; cite "
                         "docs/theory.md and the paper's equation numbers",
    "shared" + "/reference": "a folder outside the repository",
    ".." + "/shared": "a folder outside the repository",
    "/work" + "/": "an absolute path of one machine",
}

#: suffixes of repository paths that read as a file reference
FILE_SUFFIXES = ("md", "rst", "txt", "csv", "json", "ipynb", "py", "toml", "cfg", "ini", "yml",
                 "yaml", "tex", "bib", "png", "pdf", "svg", "gif", "mp4", "mplstyle", "plan",
                 "waypoints", "gpx", "sh")

#: paths that the repository names as *outputs* (where an example or a command writes), not
#: as documents it cites; each must still be named somewhere (see the test below)
WRITTEN = {}


def _tracked():
    """The tracked files (repository-relative posix paths), or skip without git."""
    if shutil.which("git") is None:
        pytest.skip("git is not available: the tracked files cannot be listed")
    proc = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True)
    if proc.returncode != 0:
        pytest.skip(f"not a git checkout ({proc.stderr.decode(errors='replace').strip()})")
    return sorted(p for p in proc.stdout.decode().split("\0") if p)


def _text_lines(path):
    """Lines of a tracked text file, or None for binary files. Notebook lines that hold
    embedded images (base64) are blanked, keeping the line numbers."""
    p = ROOT / path
    if p.suffix.lower() in BINARY_SUFFIXES or not p.is_file():
        return None
    data = p.read_bytes()
    if b"\0" in data[:8192]:
        return None
    lines = data.decode("utf-8", errors="replace").splitlines()
    if p.suffix == ".ipynb":
        lines = ["" if re.search(r'"image/[\w+.-]+"\s*:', ln) else ln for ln in lines]
    return lines


def _path_pattern(top_dirs):
    tops = "|".join(sorted((re.escape(d) for d in top_dirs), key=len, reverse=True))
    suffixes = "|".join(FILE_SUFFIXES)
    # a path starting with a top-level folder of the repository (optionally ./ or ../),
    # not in the middle of a longer path or a URL, ending in a file suffix
    return re.compile(rf"(?<![\w./{{}}$-])((?:\.\.?/)*(?:{tops})/[\w./*-]*?\.(?:{suffixes}))"
                      rf"(?![\w])")


_BARE_MD = re.compile(r"(?<![\w./{}$-])([A-Za-z][\w-]*\.md)(?![\w/])")


def _exists(ref, citing, tracked, tracked_dirs, packages=()):
    """True when ``ref`` names a tracked file (or a glob matching one), read from the
    repository root, from the citing file's folder or one of its parents, or from a package
    folder (package data, ``importlib.resources``)."""
    ref = ref.rstrip(".")
    bases = ["", *_parents(citing), *packages]
    for base in bases:
        cand = posixpath.normpath(posixpath.join(base, ref))
        if cand.startswith(".."):
            continue
        if any(ch in cand for ch in "*?["):
            if any(fnmatch.fnmatchcase(t, cand) for t in tracked):
                return True
        elif cand in tracked or cand in tracked_dirs:
            return True
    return False


def scan(files, lines_of, tracked):
    """Bad citations as ``(file, line, text, reason)``.

    Parameters
    ----------
    files : list of str
        The files to scan (repository-relative).
    lines_of : callable
        ``lines_of(file)``: its lines, or None to skip it.
    tracked : list of str
        The tracked files a repository path may name.
    """
    tracked = set(tracked)
    tracked_dirs = {posixpath.dirname(t) for t in tracked}
    tracked_dirs |= {d for t in tracked for d in _parents(t)}
    basenames = {posixpath.basename(t) for t in tracked}
    top_dirs = {t.split("/", 1)[0] for t in tracked if "/" in t}
    packages = sorted(posixpath.dirname(t) for t in tracked
                      if posixpath.basename(t) == "__init__.py")
    pattern = _path_pattern(top_dirs)
    bad = []
    for f in files:
        lines = lines_of(f)
        if lines is None:
            continue
        for n, line in enumerate(lines, 1):
            for needle, why in OUTSIDE.items():
                if needle in line:
                    bad.append((f, n, needle, why))
            for m in pattern.finditer(line):
                ref = m.group(1)
                key = posixpath.normpath(ref.lstrip("./")) if not ref.startswith("..") else ref
                if key in WRITTEN:
                    continue
                if not _exists(ref, f, tracked, tracked_dirs, packages):
                    bad.append((f, n, ref, "not a tracked file"))
            for m in _BARE_MD.finditer(line):
                name = m.group(1)
                if name not in basenames and name not in OUTSIDE:
                    bad.append((f, n, name, "no tracked file has this name"))
    return bad


def _parents(path):
    out = []
    parent = posixpath.dirname(path)
    while parent:
        out.append(parent)
        parent = posixpath.dirname(parent)
    return out


def _report(bad):
    return "\n".join(f"{f}:{n}: {text!r}: {why}" for f, n, text, why in bad)


def test_scanner_finds_what_it_must():
    """The scanner flags outside and untracked citations, and accepts tracked ones."""
    tracked = ["README.md", "docs/theory.md", "notebooks/01_x.ipynb", "usvlos/__init__.py",
               "usvlos/data/a.toml", "data/results/t.csv"]
    text = {
        "usvlos/m.py": ["see docs/theory.md section 3 and README.md",
                        "see " + "EQUATIONS" + ".md section 3",
                        "the sheet at ../" + "shared/" + "reference/x.tex",
                        "read docs/missing.md, data/results/gone.csv and docs/*.rst",
                        "files in usvlos/data/*.toml; https://example.org/docs/x.md is a URL",
                        "DESIGN.md says so"],
        "notebooks/01_x.ipynb": ['"source": ["pd.read_csv(\\"../data/results/t.csv\\")"]'],
        "usvlos/data/a.toml": ["file = \"data/a.toml\""],
        "pyproject.toml": ['usvlos = ["data/*.toml"]', "notebooks = ['nbval']"],
    }
    bad = scan(sorted(text), text.get, tracked)
    found = {(f, n, t) for f, n, t, _ in bad}
    assert found == {
        ("usvlos/m.py", 2, "EQUATIONS" + ".md"),
        ("usvlos/m.py", 3, "shared" + "/reference"),
        ("usvlos/m.py", 3, ".." + "/shared"),
        ("usvlos/m.py", 4, "docs/missing.md"),
        ("usvlos/m.py", 4, "data/results/gone.csv"),
        ("usvlos/m.py", 4, "docs/*.rst"),
        ("usvlos/m.py", 6, "DESIGN.md"),
    }, _report(bad)


def test_every_citation_points_to_a_tracked_file():
    tracked = _tracked()
    # this file is left out: its scanner test holds examples of bad citations on purpose
    bad = scan([t for t in tracked if t != THIS], _text_lines, tracked)
    assert not bad, (f"{len(bad)} citation(s) of documents that are not in the repository "
                     f"(cite docs/theory.md, the paper's equation numbers or tracked files):\n"
                     + _report(bad))


def test_written_paths_are_still_named():
    """The list of output paths is pinned to the files that name them."""
    tracked = _tracked()
    text = "\n".join("\n".join(lines) for t in tracked
                     if t != THIS
                     and (lines := _text_lines(t)) is not None)
    stale = [p for p in WRITTEN if p not in text]
    assert not stale, f"WRITTEN names paths no tracked file mentions any more: {stale}"
