"""Sphinx configuration of the usvlos documentation site (``make docs``).

The site renders the notebooks from their stored outputs (never re-executed), the theory
document ``docs/theory.md``, the README's getting-started material and an API reference
generated from the numpydoc docstrings. The build runs with warnings as errors.
"""

from __future__ import annotations

import os
import re as _re
import shutil
import sys

# Import the package of this checkout (the Makefile's venv installs it editable anyway).
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(_HERE))
os.environ.setdefault("MPLBACKEND", "Agg")

# The API pages are generated on every build (autosummary); start from none, so that the
# pages of a module that was renamed or removed do not linger as orphans.
shutil.rmtree(os.path.join(_HERE, "api", "generated"), ignore_errors=True)

import usvlos  # noqa: E402  (after the path is set)

project = "usvlos"
author = "the usvlos developers"
copyright = "2026, the usvlos developers"
release = usvlos.__version__
version = release

extensions = [
    "myst_nb",                      # MyST markdown + notebooks (includes myst_parser)
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx-mathjax-offline",       # ships MathJax 3 with the site: math renders offline
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints"]

# -- MyST and notebooks ------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
myst_dmath_double_inline = True
nb_execution_mode = "off"          # render the stored outputs; never run a notebook here
nb_output_stderr = "show"
nb_merge_streams = True

# -- API reference -----------------------------------------------------------------------
autosummary_generate = True
autosummary_ignore_module_all = False      # document what __all__ exports, nothing else
autosummary_imported_members = False
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- HTML --------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"usvlos {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_static_path = []
html_sidebars = {"index": [], "getting_started": [], "theory": []}   # single pages: no empty nav
templates_path = ["_templates"]
html_show_sourcelink = False
# MathJax 3 from the bundled copy (sphinx-mathjax-offline): SVG output needs no web fonts,
# so formulas also render from file:// without network access.
mathjax_path = "mathjax/tex-svg.js"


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


def setup(app):
    app.connect("autodoc-process-docstring", _escape_docstring)
