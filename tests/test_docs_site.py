"""The built documentation site: every public name has its entry, every figure its place.

The checks of the built pages run after ``make docs`` (``.ci/run`` runs this file again
then); without ``docs/_build/html`` they are skipped. The gallery's source is checked always.
They derive what must be there from the package itself (each public module's ``__all__``)
and from ``figures/``, never from a list kept by hand.
"""

from __future__ import annotations

import hashlib
import html.parser
import importlib
import pkgutil
import re
import sys
from pathlib import Path

import pytest

import usvlos

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "docs" / "_build" / "html"
API = SITE / "api" / "generated"
GALLERY_SOURCE = ROOT / "docs" / "gallery.md"



def _site_state():
    """Why the built site cannot be checked, or None: it must exist and be newer than every
    source it is built from (a site left from an older tree would fail for that alone)."""
    inventory = SITE / "objects.inv"            # written by every build
    if not inventory.exists():
        return "the site is not built (make docs)"
    sources = [ROOT / "README.md", *(ROOT / "usvlos").rglob("*.py"),
               *(ROOT / "notebooks").glob("*.ipynb"), *(ROOT / "figures").glob("*.png"),
               *[p for p in (ROOT / "docs").rglob("*")
                 if p.is_file() and "_build" not in p.parts and "generated" not in p.parts
                 and "notebooks" not in p.parts]]
    newest = max(p.stat().st_mtime for p in sources)
    if inventory.stat().st_mtime < newest:
        return "the built site is older than its sources (make docs)"
    return None


built = pytest.mark.skipif(_site_state() is not None, reason=str(_site_state()))


def public_modules():
    return ["usvlos"] + sorted(
        m.name for m in pkgutil.walk_packages(usvlos.__path__, "usvlos.")
        if not any(part.startswith("_") for part in m.name.split(".")))


def exported(modname):
    importlib.import_module(modname)
    mod = sys.modules[modname]              # not usvlos.simulate, which is the function
    for name in mod.__all__:
        obj = getattr(mod, name) if hasattr(mod, name) else importlib.import_module(
            f"{modname}.{name}")
        yield name, obj


def resolve(dotted):
    """The object a full dotted name designates (a module, then attributes)."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        obj = sys.modules[".".join(parts[:i])]
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise LookupError(dotted)


class _Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids, self.hrefs, self.imgs = set(), set(), set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "a" and a.get("href"):
            self.hrefs.add(a["href"])
        if tag == "img" and a.get("src"):
            self.imgs.add(a["src"])


def parse(path):
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


@pytest.fixture(scope="module")
def site_ids():
    """``{id: page}`` of every element id in the built site."""
    ids = {}
    for path in SITE.rglob("*.html"):
        for i in parse(path).ids:
            ids.setdefault(i, path)
    return ids


def test_public_modules_are_found():
    mods = public_modules()
    assert {"usvlos", "usvlos.simulate", "usvlos.sweep", "usvlos.guidance.law",
            "usvlos.paper.claims"} <= set(mods)
    assert not [m for m in mods if "._" in m]


def test_resolve_reaches_the_module_not_the_shadowing_function():
    assert resolve("usvlos.simulate.Result") is usvlos.Result
    assert resolve("usvlos.simulate.simulate") is usvlos.simulate
    assert resolve("usvlos.sweep.default_chunk_size").__name__ == "default_chunk_size"


@built
@pytest.mark.parametrize("modname", public_modules())
def test_every_exported_name_has_an_entry(modname, site_ids):
    """On the module's page, each name of ``__all__`` is either documented (its anchor is
    there) or a link to the anchor of the very same object elsewhere in the site."""
    page_path = API / f"{modname}.html"
    assert page_path.exists(), f"no API page for {modname}"
    page = parse(page_path)
    targets = {}
    for href in page.hrefs:
        if "#" in href:
            anchor = href.rsplit("#", 1)[1]
            if anchor.startswith("usvlos."):
                targets.setdefault(anchor.rsplit(".", 1)[-1], set()).add(anchor)
    missing = []
    for name, obj in exported(modname):
        if hasattr(obj, "__path__") or type(obj).__name__ == "module":
            if not (API / f"{obj.__name__}.html").exists():
                missing.append(f"{name} (module page)")
            continue
        if f"{modname}.{name}" in page.ids:
            continue
        linked = [a for a in targets.get(name, ()) if a in site_ids and resolve(a) is obj]
        if not linked:
            missing.append(name)
    assert not missing, f"{modname}: no entry and no link for {missing}"


@built
def test_top_level_names_link_to_their_documented_home(site_ids):
    """``usvlos.Result`` and friends: each top-level name leads to its full entry."""
    for name in ("Result", "SimulationError", "COLUMNS", "sweep", "SweepError", "simulate",
                 "Scenario"):
        homes = [i for i in site_ids if i.endswith(f".{name}") and i.startswith("usvlos.")
                 and resolve(i) is getattr(usvlos, name)]
        assert homes, name
    for name in ("METRIC_COLUMNS", "default_chunk_size", "STORE_FORMAT"):
        mod = "usvlos.simulate" if name == "METRIC_COLUMNS" else "usvlos.sweep"
        assert f"{mod}.{name}" in site_ids, name


@built
def test_no_unlinked_cross_reference_in_the_api_pages():
    """A reference Sphinx could not resolve renders as bare ``<code class="xref">`` without
    a link; -W fails the build on it, and this checks the pages as built."""
    conf = (ROOT / "docs" / "conf.py").read_text(encoding="utf-8")
    ignored = set(re.findall(r'\("py:\w+", "([\w.]+)"\)', conf))
    bad = []
    for path in API.glob("*.html"):
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r'<code class="xref py[^"]*"><span class="pre">([^<]*)</span>',
                             text):
            start = text.rfind("<", 0, m.start() - 1)
            if not text[start:m.start()].startswith("<a ") and m.group(1) not in ignored:
                bad.append((path.name, m.group(1)))
    assert not bad, bad[:10]


def _figures():
    return sorted(p.name for p in (ROOT / "figures").glob("*.png"))


def test_every_figure_is_in_the_gallery_source():
    text = GALLERY_SOURCE.read_text(encoding="utf-8")
    shown = set(re.findall(r"\.\./figures/([\w.-]+\.png)", text))
    assert _figures(), "figures/ holds no PNG"
    assert sorted(set(_figures()) - shown) == [], "figures missing from docs/gallery.md"
    assert sorted(shown - set(_figures())) == [], "docs/gallery.md shows figures that are gone"
    for name in _figures():           # each with the command or notebook that makes it
        block = text.split(f"../figures/{name}", 1)[1].split("\n## ", 1)[0]
        assert "make figures" in block or "notebooks/" in block or "usvlos " in block, name


@built
def test_every_figure_is_in_the_built_gallery():
    """The page shows each figure's very bytes (Sphinx renames the copies it makes)."""
    page = parse(SITE / "gallery.html")
    shown = {hashlib.sha256((SITE / src).read_bytes()).hexdigest() for src in page.imgs}
    missing = [name for name in _figures() if hashlib.sha256(
        (ROOT / "figures" / name).read_bytes()).hexdigest() not in shown]
    assert not missing, missing


class _Resources(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.urls = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "script" and a.get("src"):
            self.urls.append(a["src"])
        if tag == "link" and a.get("href") and a.get("rel") in ("stylesheet", "preload"):
            self.urls.append(a["href"])


@built
def test_the_site_loads_nothing_from_the_network():
    """No page loads a script or a stylesheet from elsewhere (the explorer's widget scripts
    came from two CDNs): the site works from file:// without a network."""
    remote = []
    for path in SITE.rglob("*.html"):
        page = _Resources()
        page.feed(path.read_text(encoding="utf-8"))
        remote += [(path.relative_to(SITE).as_posix(), u) for u in page.urls
                   if re.match(r"(https?:)?//", u)]
    assert not remote, remote[:5]


@built
def test_the_explorer_page_shows_its_slider_positions_without_a_kernel():
    text = (SITE / "notebooks" / "06_interactive_explorer.html").read_text(encoding="utf-8")
    assert "application/vnd.jupyter.widget-view+json" not in text
    assert "Without a kernel" in text
    page = parse(SITE / "notebooks" / "06_interactive_explorer.html")
    assert len(page.imgs) >= 2        # the one run and the twelve slider positions


@built
def test_every_internal_link_reaches_its_page_and_anchor():
    """Links between pages (API cross-references, the README's links into the notebooks)
    land on a page that exists, at an id that page has."""
    pages = {p.resolve(): parse(p) for p in SITE.rglob("*.html") if "_static" not in p.parts}
    broken = []
    for path, page in pages.items():
        for href in page.hrefs:
            if re.match(r"([a-z]+:|//)", href) or href.startswith("#") and href == "#":
                continue
            target, _, anchor = href.partition("#")
            dest = (path.parent / target).resolve() if target else path
            if dest.suffix != ".html":
                if not dest.exists():
                    broken.append((path.name, href))
                continue
            if dest not in pages:
                broken.append((path.name, href))
            elif anchor and anchor not in pages[dest].ids:
                broken.append((path.name, href))
    assert not broken, broken[:10]
