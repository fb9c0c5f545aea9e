"""Modules imported at their first use, so that ``import usvlos`` stays cheap.

pandas (about 0.5 s of CPU to import) is needed only when a table is made; usvlos' modules
import it as ``from usvlos._lazy import pandas as pd`` and pay for it then.

Examples
--------
>>> from usvlos._lazy import pandas as pd
>>> pd.DataFrame({"a": [1]}).shape
(1, 1)
"""

from __future__ import annotations

import importlib
import types

__all__ = ["LazyModule", "pandas"]


class LazyModule(types.ModuleType):
    """A stand-in for a module that imports it at the first attribute read."""

    def __init__(self, name):
        super().__init__(name)
        self.__dict__["_lazy_target"] = name

    def __getattr__(self, attr):
        mod = importlib.import_module(self.__dict__["_lazy_target"])
        self.__dict__.update(mod.__dict__)    # later reads find the attributes directly
        return getattr(mod, attr)


pandas = LazyModule("pandas")
