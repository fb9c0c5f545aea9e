"""Objects named by ``"package.module:attribute"`` in declarations (a vessel's actuation
kernel and controller design).

Examples
--------
>>> resolve("usvlos.vessels:Otter").__name__
'Otter'
"""

from __future__ import annotations

import importlib

__all__ = ["resolve"]


def resolve(reference):
    """The object named by ``"package.module:attribute"`` (a declared reference)."""
    mod, _, attr = str(reference).partition(":")
    return getattr(importlib.import_module(mod), attr)
