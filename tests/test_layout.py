"""The package's import graph: no circle anywhere, and the library never imports the paper's
experiments (usvlos/paper) -- except the command line's ``figures`` command, lazily."""

import ast
from pathlib import Path

import pytest

import usvlos

ROOT = Path(usvlos.__file__).resolve().parent
#: the one allowed import of usvlos.paper from outside it: (importing module, function)
#: the command line's figures command, and its --gains tuned (the laws of the fair comparison,
#: usvlos.paper.comparison.tuned_laws: the output of the paper's experiment)
ALLOWED_PAPER_IMPORTS = {("usvlos.cli", "_cmd_figures"), ("usvlos.cli", "_base_law")}


def module_name(path):
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


#: the package's own modules (not the loops generated into numba's cache under __pycache__,
#: whose presence depends on what ran before)
MODULES = {module_name(p): p for p in sorted(ROOT.rglob("*.py")) if "__pycache__" not in p.parts}
PACKAGES = {m for m, p in MODULES.items() if p.name == "__init__.py"}


def _resolve(name):
    """The usvlos module that ``name`` (a module or a name inside one) refers to."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module):
    """``[(imported usvlos module, enclosing function or None, line)]`` of one module:
    module-level and function-level imports, absolute and relative."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if module in PACKAGES else module.rpartition(".")[0]
    out = []

    def visit(node, func):
        for child in ast.iter_child_nodes(node):
            f = child.name if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) else func
            if isinstance(child, ast.Import):
                for a in child.names:
                    if a.name == "usvlos" or a.name.startswith("usvlos."):
                        out.append((_resolve(a.name), func, child.lineno))
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - (child.level - 1)]
                    mod = ".".join(base + ([child.module] if child.module else []))
                else:
                    mod = child.module or ""
                if mod == "usvlos" or mod.startswith("usvlos."):
                    for a in child.names:        # "from usvlos import paths" names a module
                        full = f"{mod}.{a.name}"
                        out.append((_resolve(full) if full in MODULES else _resolve(mod),
                                    func, child.lineno))
            visit(child, f)

    visit(tree, None)
    return [(m, f, line) for m, f, line in out if m is not None and m != module]


GRAPH = {m: imports_of(m) for m in MODULES}


def _is_ancestor(package, module):
    return module.startswith(package + ".")


def _edges():
    """``{module: modules whose import it can start}``.

    A function-level import of one of the module's own ancestor packages (``import usvlos``
    inside a function of ``usvlos.sweep``, to read the version) is left out: a package is
    fully imported before any function of its submodules can run, so such an import never
    starts one. Every other import counts, at module level and in functions."""
    edges = {m: set() for m in MODULES}
    for m, imps in GRAPH.items():
        for target, func, _ in imps:
            if func is not None and target in PACKAGES and _is_ancestor(target, m):
                continue
            edges[m].add(target)
            # importing a.b.c runs a/__init__ and a/b/__init__ first
            parts = target.split(".")
            for i in range(1, len(parts)):
                parent = ".".join(parts[:i])
                if parent in PACKAGES and parent != m and not m.startswith(parent + "."):
                    edges[m].add(parent)
    return edges


def find_cycle(edges):
    """One import circle as a list of modules, or None (depth-first search)."""
    state, stack = {}, []

    def dfs(u):
        state[u] = 1
        stack.append(u)
        for v in sorted(edges.get(u, ())):
            if state.get(v) == 1:
                return stack[stack.index(v):] + [v]
            if state.get(v) is None:
                c = dfs(v)
                if c:
                    return c
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(edges):
        if state.get(u) is None:
            c = dfs(u)
            if c:
                return c
    return None


def test_the_graph_sees_the_package_and_its_imports():
    # every module was parsed, and imports of every kind were found
    assert {"usvlos", "usvlos.simulate", "usvlos.paper.figures", "usvlos.guidance.laws"} <= set(MODULES)
    assert len(MODULES) >= 25
    figures = {t for t, _, _ in GRAPH["usvlos.paper.figures"]}
    assert {"usvlos.paper.comparison", "usvlos.paper.sweep_figures", "usvlos.plotting"} <= figures
    lazy = [(t, f) for t, f, _ in GRAPH["usvlos.cli"] if t == "usvlos.paper.figures"]
    assert lazy == [("usvlos.paper.figures", "_cmd_figures")]      # a function-level import
    relative = [t for t, _, _ in GRAPH["usvlos.guidance"]]
    assert "usvlos.guidance.laws" in relative


def test_find_cycle_finds_a_planted_circle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_no_import_circle_anywhere_in_the_package():
    edges = _edges()
    # a module-level import of the root package from inside it would be kept (and found)
    planted = {m: set(e) for m, e in edges.items()}
    planted["usvlos.sweep"].add("usvlos")
    assert find_cycle(planted) is not None
    cycle = find_cycle(edges)
    assert cycle is None, "import circle: " + " -> ".join(cycle)


def test_only_the_cli_figures_command_imports_the_paper_subpackage():
    offenders = []
    for m, imps in GRAPH.items():
        if m == "usvlos.paper" or m.startswith("usvlos.paper."):
            continue
        for target, func, line in imps:
            if target == "usvlos.paper" or target.startswith("usvlos.paper."):
                if (m, func) not in ALLOWED_PAPER_IMPORTS:
                    offenders.append(f"{MODULES[m].relative_to(ROOT.parent)}:{line} "
                                     f"({func or 'module level'}) imports {target}")
    assert not offenders, "the library imports usvlos.paper:\n" + "\n".join(offenders)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_module_imports_only_existing_usvlos_modules(module):
    for target, _, line in GRAPH[module]:
        assert target in MODULES, f"{module}:{line} imports {target}, which does not exist"


def test_every_tracked_file_of_the_package_data_ships_in_the_wheel():
    """A file under usvlos/data that pyproject's package-data does not list would be left out
    of an installed usvlos (a stray copy of a result table once sat there, stale)."""
    import fnmatch
    import subprocess
    import tomllib

    root = Path(__file__).resolve().parents[1]
    if not (root / ".git").exists():
        pytest.skip("not a git checkout")
    conf = tomllib.loads((root / "pyproject.toml").read_text())
    globs = conf["tool"]["setuptools"]["package-data"]["usvlos"]
    tracked = subprocess.run(["git", "ls-files", "usvlos/data"], cwd=root, capture_output=True,
                             text=True, check=True).stdout.split()
    assert tracked, "no package data found"
    left_out = [f for f in tracked
                if not any(fnmatch.fnmatch(f[len("usvlos/"):], g) for g in globs)]
    assert left_out == []
