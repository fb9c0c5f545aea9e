"""Generate the API reference pages from the modules' ``__all__`` (a local Sphinx extension).

Every public module of the package (a module path with no part starting with ``_``) gets
one page, ``api/generated/<module>.rst``, that lists every name of its ``__all__``. Each
object is documented in full exactly once, at its *home*: of the public modules whose
``__all__`` exports it, the one nearest the top of the package (the package ``usvlos``
itself excepted: it re-exports the public face), and among those the module that defines it.
So ``usvlos.Result`` and ``usvlos.simulate.Result`` are the same entry, documented on the
page of :mod:`usvlos.simulate`, and ``usvlos.guidance.ALOS`` is documented on the page of
:mod:`usvlos.guidance`, not again on :mod:`usvlos.guidance.laws`. Every other module that
exports the object lists it in a table whose row links to the home entry, and a
cross-reference to any exported name (``usvlos.Result``, ``usvlos.simulate.Scenario``)
resolves to the home entry (the ``missing-reference`` handler below).

Pages are generated from the modules as imported: the package's own ``simulate`` and
``sweep`` functions shadow their modules as attributes of ``usvlos``, so modules are always
taken from ``sys.modules``, never by attribute.
"""

from __future__ import annotations

import importlib
import inspect
import os
import pkgutil
import re as _re
import sys

from sphinx.pycode import ModuleAnalyzer

__all__ = ["PACKAGE", "LIBRARY_ORDER", "public_modules", "exported", "homes", "write_pages",
           "setup"]

PACKAGE = "usvlos"

#: the library's modules in the order of the data flow (the API index lists them so); a
#: public module missing here is listed after them, in alphabetical order
LIBRARY_ORDER = (
    "usvlos.paths", "usvlos.waypoints", "usvlos.guidance", "usvlos.control", "usvlos.vessels",
    "usvlos.environment", "usvlos.scenario", "usvlos.simulate", "usvlos.sweep",
    "usvlos.metrics", "usvlos.maneuvers", "usvlos.lyapunov", "usvlos.missions",
    "usvlos.scenario_files", "usvlos.plotting", "usvlos.animation", "usvlos.cli",
)

_VALUE_REPR_MAX = 160       # longer values (the registry dicts) are shown by name only


def _is_public(modname):
    return not any(part.startswith("_") for part in modname.split("."))


def public_modules():
    """Every public module of the package, the package first, in import-path order."""
    pkg = importlib.import_module(PACKAGE)
    names = [PACKAGE] + sorted(
        m.name for m in pkgutil.walk_packages(pkg.__path__, PACKAGE + ".")
        if _is_public(m.name))
    return names


def _module(modname):
    importlib.import_module(modname)
    return sys.modules[modname]


def exported(modname):
    """``[(name, object)]`` of a module's ``__all__`` (a listed submodule imported if needed)."""
    mod = _module(modname)
    return [(name, getattr(mod, name) if hasattr(mod, name) else _module(f"{modname}.{name}"))
            for name in getattr(mod, "__all__", ())]


def _submodules(modname, modules):
    """The public modules directly below ``modname``."""
    return [m for m in modules
            if m.startswith(modname + ".") and m.count(".") == modname.count(".") + 1]


def _kind(obj):
    if inspect.ismodule(obj):
        return "module"
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if callable(obj):
        return "function"
    return "data"


def _attr_docs(modname):
    try:
        analyzer = ModuleAnalyzer.for_module(modname)
        return {name: lines for (_, name), lines in analyzer.find_attr_docs().items()}
    except Exception:   # noqa: BLE001 - a module without source: no doc comments
        return {}


def homes(modules=None):
    """``{(module, name): home}``: the full name of each exported object's documented entry."""
    modules = public_modules() if modules is None else modules
    where = {}                              # id(obj), name -> [modules exporting it]
    objects = {}
    for modname in modules:
        for name, obj in exported(modname):
            if _kind(obj) == "module":
                continue
            key = (id(obj), name) if _kind(obj) == "data" else (id(obj), None)
            where.setdefault(key, []).append(modname)
            objects[key] = obj
    out = {}
    for key, mods in where.items():
        obj = objects[key]
        candidates = [m for m in mods if m != PACKAGE] or mods
        depth = min(m.count(".") for m in candidates)
        nearest = [m for m in candidates if m.count(".") == depth]
        defining = getattr(obj, "__module__", None) if key[1] is None else None
        home = defining if defining in nearest else nearest[0]
        for modname in mods:
            for name, o in exported(modname):
                if o is obj and (key[1] is None or name == key[1]):
                    out[(modname, name)] = f"{home}.{name}"
    return out


def _doc_comment(name, obj):
    """The ``#:`` comment of a constant, from whichever module (private ones too) defines it."""
    pkg = importlib.import_module(PACKAGE)
    everything = [PACKAGE] + [m.name for m in pkgutil.walk_packages(pkg.__path__, PACKAGE + ".")]
    for modname in everything:
        mod = _module(modname)
        if getattr(mod, name, None) is obj:
            lines = _attr_docs(modname).get(name)
            if lines:
                return list(lines)
    return []


def _title(text):
    return f"{text}\n{'=' * len(text)}\n"


def _page(modname, modules, home):
    mod = _module(modname)
    lines = [_title(modname), f".. automodule:: {modname}", "   :no-members:", ""]
    entries = exported(modname)
    own = {"module": [], "class": [], "exception": [], "function": [], "data": []}
    elsewhere = []
    for name, obj in entries:
        kind = _kind(obj)
        if kind == "module":
            own["module"].append(obj.__name__)
        elif home[(modname, name)] == f"{modname}.{name}":
            own[kind].append(name)
        else:
            elsewhere.append(home[(modname, name)])
    doc_here = _attr_docs(modname)

    def rel(full):
        """A name as autosummary wants it on this page: relative to the current module."""
        return full[len(modname) + 1:] if full.startswith(modname + ".") else full

    def table(rubric, names, nosig=True):
        if not names:
            return
        lines.extend([f".. rubric:: {rubric}", "", ".. autosummary::"])
        if nosig:
            lines.append("   :nosignatures:")
        lines.append("")
        lines.extend(f"   {n}" for n in names)
        lines.append("")

    lines.extend([f".. currentmodule:: {modname}", ""])
    below = [] if modname == PACKAGE else _submodules(modname, modules)
    subs = list(dict.fromkeys(below + own["module"]))
    table("Modules", [f"~{rel(m)}" for m in subs])
    if below:
        lines.extend([".. toctree::", "   :hidden:", ""])
        lines.extend(f"   {m}" for m in below)
        lines.append("")
    table("Classes", own["class"])
    table("Exceptions", own["exception"])
    table("Functions", own["function"])
    table("Constants", own["data"])
    if elsewhere:
        lines.extend([
            ".. rubric:: Also exported here", "",
            f"Documented where they belong; ``{modname}.<name>`` is the same object.", ""])
        lines.extend([".. autosummary::", "   :nosignatures:", ""])
        lines.extend(f"   ~{rel(full)}" for full in elsewhere)
        lines.append("")
    for kind in ("class", "exception"):
        for name in own[kind]:
            lines.extend([f".. autoclass:: {name}", "   :members:",
                          "   :member-order: bysource", ""])
    for name in own["function"]:
        lines.extend([f".. autofunction:: {name}", ""])
    for name in own["data"]:
        obj = getattr(mod, name)
        lines.append(f".. py:data:: {name}")
        value = repr(obj)
        if len(value) <= _VALUE_REPR_MAX and "\n" not in value:
            lines.append(f"   :value: {value}")
        comment = list(doc_here.get(name) or _doc_comment(name, obj))
        _escape_docstring(None, "data", name, obj, None, comment)
        lines.append("")
        lines.extend(f"   {c}" for c in comment)
        lines.append("")
    return "\n".join(lines)


def _write(path, text):
    old = None
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            old = f.read()
    if old != text:                     # unchanged pages keep their time stamp (incremental)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)


def write_pages(outdir):
    """Write one page per public module into ``outdir``, and ``index.inc``: the table and
    the toctree of the top-level pages, which ``api/index.rst`` includes."""
    modules = public_modules()
    home = homes(modules)
    os.makedirs(outdir, exist_ok=True)
    keep = {f"{m}.rst" for m in modules} | {"index.inc"}
    for stale in set(os.listdir(outdir)) - keep:   # a renamed or removed module's page
        os.remove(os.path.join(outdir, stale))
    for modname in modules:
        _write(os.path.join(outdir, f"{modname}.rst"), _page(modname, modules, home))
    top = _submodules(PACKAGE, modules)
    library = [m for m in LIBRARY_ORDER if m in top]
    library += sorted(m for m in top if m not in library and m != f"{PACKAGE}.paper")
    paper = [m for m in top if m == f"{PACKAGE}.paper"]
    rel = os.path.basename(outdir)
    inc = ["The package", "-----------", "", ".. autosummary::", "   :nosignatures:", "",
           f"   {PACKAGE}", "", "The library", "-----------", "", ".. autosummary::",
           "   :nosignatures:", ""]
    inc += [f"   {m}" for m in library]
    inc += ["", "The paper's experiments", "-----------------------", "",
            ".. autosummary::", "   :nosignatures:", ""]
    inc += [f"   {m}" for m in paper]
    inc += ["", ".. toctree::", "   :hidden:", ""]
    inc += [f"   {rel}/{m}" for m in [PACKAGE] + library + paper]
    _write(os.path.join(outdir, "index.inc"), "\n".join(inc) + "\n")
    return [PACKAGE] + library + paper


# -- Docstrings: plain-text notation ------------------------------------------------------
# The docstrings write absolute values as |y_e| and file patterns as data/*.csv in plain
# text. reStructuredText would read |...| as a substitution and a lone * as the start of
# emphasis; escape both outside inline literals, roles, literal blocks and doctest blocks.
_PROTECTED = _re.compile(r"(``.+?``|:[\w:.-]+:`[^`]*`)")
_GLOB_STAR = _re.compile(r"(?<=/)\*|\*(?=\.\w)")


def _escape_plain(text):
    parts = _PROTECTED.split(text)
    for j in range(0, len(parts), 2):
        parts[j] = _GLOB_STAR.sub(r"\\*", parts[j].replace("|", r"\|"))
    return "".join(parts)


def _escape_docstring(app, what, name, obj, options, lines):
    literal_indent = None
    doctest = False
    for i, line in enumerate(lines):
        body = line.lstrip()
        indent = len(line) - len(body)
        if literal_indent is not None:
            if body and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if body.startswith(">>>"):
            doctest = True
        if doctest:
            if not body:
                doctest = False
            continue
        if body.startswith(".. "):
            continue
        lines[i] = _escape_plain(line)
        if line.rstrip().endswith("::"):
            literal_indent = indent


def _resolve_alias(app, env, node, contnode):
    """Resolve a reference to an exported name (``usvlos.Result``, or ``Scenario`` in the
    docstrings of :mod:`usvlos.simulate`) to its documented home."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    module, cls = node.get("py:module"), node.get("py:class")
    candidates = [target]
    if module:
        candidates[:0] = [f"{module}.{cls}.{target}"] if cls else []
        candidates.append(f"{module}.{target}")
    aliases = env.usvlos_api_alias
    for name in candidates:
        home = aliases.get(name)
        if home is None:              # a method or attribute of an aliased class
            head, _, tail = name.rpartition(".")
            if head in aliases:
                home = f"{aliases[head]}.{tail}"
        if home is None:
            continue
        domain = env.get_domain("py")
        for reftype in dict.fromkeys((node["reftype"], "obj")):
            new = node.deepcopy()
            new["reftarget"] = home
            new["refspecific"] = False
            found = domain.resolve_xref(env, node.get("refdoc", env.docname), app.builder,
                                        reftype, home, new, contnode)
            if found is not None:
                return found
    return None


_BACKLINK = _re.compile(r'(class="viewcode-back" href="[^"#]*#)([\w.]+)(")')


def _fix_viewcode_backlinks(app, pagename, templatename, context, doctree):
    """Point the "[docs]" links of a module's source page at the entries' real anchors.

    viewcode builds them from the module name under which it first met the module's code:
    after ``usvlos.guidance.GuidanceLaw`` (defined in :mod:`usvlos.guidance.law`), the
    functions documented on the page of ``usvlos.guidance.law`` itself got
    ``#usvlos.guidance.heading_outputs``, an anchor that does not exist."""
    if not pagename.startswith("_modules/") or "body" not in context:
        return
    module = pagename[len("_modules/"):].replace("/", ".")
    objects = app.env.get_domain("py").objects

    def fix(match):
        anchor = match.group(2)
        if anchor in objects:
            return match.group(0)
        parts = anchor.split(".")
        for i in range(1, len(parts)):
            candidate = f"{module}.{'.'.join(parts[i:])}"
            if candidate in objects:
                return f"{match.group(1)}{candidate}{match.group(3)}"
        return match.group(0)

    context["body"] = _BACKLINK.sub(fix, context["body"])


def _builder_inited(app):
    out = os.path.join(app.srcdir, "api", "generated")
    write_pages(out)
    home = homes()
    app.env.usvlos_api_alias = {f"{m}.{n}": h for (m, n), h in home.items()
                                if f"{m}.{n}" != h}


def setup(app):
    app.connect("builder-inited", _builder_inited)
    app.connect("missing-reference", _resolve_alias)
    app.connect("autodoc-process-docstring", _escape_docstring)
    app.connect("html-page-context", _fix_viewcode_backlinks)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
