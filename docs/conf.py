"""Sphinx configuration of the usvlos documentation site (``make docs``).

The site renders the notebooks from their stored outputs (never re-executed), the theory
document ``docs/theory.md``, the README's getting-started material and an API reference
generated from the numpydoc docstrings. The build runs with warnings as errors.
"""

from __future__ import annotations

import os
import sys

# Import the package of this checkout (the Makefile's venv installs it editable anyway).
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(_HERE))
sys.path.insert(0, os.path.join(_HERE, "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import usvlos  # noqa: E402  (after the path is set)


def _sync_notebooks():
    """Copy ``notebooks/*.ipynb`` into ``docs/notebooks/`` (untracked), the changed ones only.

    A copy, not a symbolic link: Sphinx resolves links, and a Markdown link into a linked
    folder (the README's ``notebooks/02_lyapunov_analysis.ipynb#...``) would point outside
    the source folder and stay unresolved."""
    src = os.path.join(os.path.dirname(_HERE), "notebooks")
    dst = os.path.join(_HERE, "notebooks")
    if os.path.islink(dst):
        os.remove(dst)
    os.makedirs(dst, exist_ok=True)
    names = sorted(n for n in os.listdir(src) if n.endswith(".ipynb"))
    for stale in set(os.listdir(dst)) - set(names):
        os.remove(os.path.join(dst, stale))
    for name in names:
        with open(os.path.join(src, name), "rb") as f:
            data = f.read()
        target = os.path.join(dst, name)
        if os.path.exists(target):
            with open(target, "rb") as f:
                if f.read() == data:
                    continue
        with open(target, "wb") as f:
            f.write(data)


_sync_notebooks()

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
    "api_pages",                    # docs/_ext: one API page per public module, from __all__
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
# No widget scripts (they would come from two CDNs, and without a kernel the widgets could do
# nothing): notebook 06 draws its slider positions as figures instead, and the site needs no
# network at all.
nb_ipywidgets_js = {}

# -- API reference -----------------------------------------------------------------------
# The pages are written by docs/_ext/api_pages.py (every name of every public module's
# __all__, each object documented once, at its home); autosummary only draws their tables.
autosummary_generate = False
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# Every cross-reference must resolve: an unlinked name fails the build (-W). Only names of
# third-party packages whose inventories are not available offline are let through.
nitpicky = True
nitpick_ignore = [
    ("py:mod", "xml.etree.ElementTree"),
    ("py:mod", "xml.parsers.expat"),
    ("py:class", "concurrent.futures.Executor"),
]

# -- HTML --------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"usvlos {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    # notebook pages: no "on this page" column, so that printed tables get its width
    "secondary_sidebar_items": {"notebooks/*": []},
}
html_static_path = ["_static"]
html_css_files = ["usvlos.css"]
# single pages: no empty navigation sidebar
html_sidebars = {"index": [], "getting_started": [], "theory": [], "gallery": []}
html_show_sourcelink = False
# MathJax 3 from the bundled copy (sphinx-mathjax-offline): SVG output needs no web fonts,
# so formulas also render from file:// without network access.
mathjax_path = "mathjax/tex-svg.js"
