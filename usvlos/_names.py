"""Objects named by ``"package.module:attribute"`` in declarations (a vessel's actuation
kernel and controller design).

Examples
--------
>>> resolve("usvlos.vessels:Otter").__name__
'Otter'
>>> named_object("law", "usvlos.guidance.laws:ALOS").__name__
'ALOS'
"""

from __future__ import annotations

import importlib

__all__ = ["resolve", "named_object"]


def resolve(reference):
    """The object named by ``"package.module:attribute"`` (a declared reference)."""
    mod, _, attr = str(reference).partition(":")
    return getattr(importlib.import_module(mod), attr)


def named_object(kind, text):
    """The object a user names by ``"package.module:qualified.name"`` (a law, a vessel), or a
    ValueError that starts ``kind=text`` and says what could not be found."""
    mod, _, qual = str(text).partition(":")
    try:
        obj = importlib.import_module(mod)
    except ImportError as e:
        raise ValueError(f"{kind}={text!r}: cannot import module {mod!r} ({e})") from None
    for part in qual.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise ValueError(f"{kind}={text!r}: module {mod!r} has no {qual!r}")
    return obj
