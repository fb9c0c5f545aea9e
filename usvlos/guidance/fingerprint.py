"""A hash of everything that determines the compiled code of a guidance law.

numba compiles a law's ``heading``, ``rates`` and ``limits`` into the simulation loop and
freezes what they read at that moment: the globals of their module (a number becomes a
constant), the values of their closure cells, the helpers they call (compiled in too). The
loop is cached in the process and on disk, so its key must change whenever any of those
change; :func:`law_fingerprint` is that key. It hashes

- the functions' code objects (byte code, constants recursively, names);
- their closure cells' values and the globals they read: numbers, strings, tuples, enum
  members and frozen dataclass instances by value; numba-compiled helpers (and plain
  functions) by their own fingerprint, recursively; modules by the hash of their source
  file (and the functions of them the law reads, recursively);
- the source file of every module a helper comes from.

A law that reads a mutable global (a list, dict, set or numpy array), whose value numba
would freeze while Python lets it change, is refused with a message naming the global.

Examples
--------
>>> from usvlos.guidance import ALOS, LOS
>>> len(law_fingerprint(LOS)), law_fingerprint(LOS) == law_fingerprint(LOS)
(64, True)
>>> law_fingerprint(LOS) != law_fingerprint(ALOS)
True
"""

from __future__ import annotations

import dataclasses
import dis
import enum
import hashlib
import inspect
import os
import sys
import textwrap
import types
from pathlib import Path

import numpy as np

__all__ = ["law_fingerprint", "function_fingerprint", "MutableGlobalError"]

#: the declared functions of a law that are compiled into the loop
LAW_FUNCTIONS = ("heading", "rates", "limits")


class MutableGlobalError(ValueError):
    """A law's compiled function reads a global whose value can change after compilation."""


_FILE_HASHES = {}


def _file_hash(path):
    """SHA-256 of a file's bytes, remembered per (path, size, modification time)."""
    try:
        st = os.stat(path)
    except OSError:
        return "missing"
    key = (str(path), st.st_size, st.st_mtime_ns)
    h = _FILE_HASHES.get(key)
    if h is None:
        h = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        _FILE_HASHES[key] = h
    return h


def _module_source(mod):
    f = getattr(mod, "__file__", None)
    return _file_hash(f) if f and os.path.isfile(f) else "builtin"


_MUTABLE = (list, dict, set, bytearray, np.ndarray)


_NAMES = {}


def _read_names(co):
    """The global names and attribute names a code object reads (nested code too)."""
    globs, attrs = set(), set()
    for ins in dis.get_instructions(co):
        if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME"):
            globs.add(ins.argval)
        elif ins.opname in ("LOAD_ATTR", "LOAD_METHOD"):
            attrs.add(ins.argval)
    for c in co.co_consts:
        if isinstance(c, types.CodeType):
            g, a = _read_names(c)
            globs |= g
            attrs |= a
    return frozenset(globs), frozenset(attrs)


class _Hasher:
    """One fingerprint computation: a running hash, the functions already seen (recursion)
    and the law's name (for messages)."""

    def __init__(self, owner, portable=False):
        self.owner = owner
        self.portable = portable
        self.h = hashlib.sha256()
        self.seen = set()

    def put(self, *parts):
        for part in parts:
            self.h.update(str(part).encode())
            self.h.update(b"\x00")

    # -- values ----------------------------------------------------------------------------
    def value(self, obj, where):
        """Hash a value read by compiled code (a global, a closure cell, a constant)."""
        if obj is None or isinstance(obj, (bool, int, float, complex, str, bytes)):
            self.put(type(obj).__name__, repr(obj))
        elif isinstance(obj, np.generic):
            self.put("np", obj.dtype.str, repr(obj.item()))
        elif isinstance(obj, _MUTABLE):
            raise MutableGlobalError(
                f"{self.owner}: {where} is a {type(obj).__name__}, a mutable value; numba "
                "freezes it when it compiles the law, so a later change would be ignored. Make "
                "it a law parameter (param(...)), a tuple or a number, or pass it in p")
        elif isinstance(obj, (tuple, frozenset)):
            items = sorted(obj, key=repr) if isinstance(obj, frozenset) else obj
            self.put(type(obj).__name__, len(items))
            for j, item in enumerate(items):
                self.value(item, f"{where}[{j}]")
        elif isinstance(obj, enum.Enum):
            self.put("enum", type(obj).__module__, type(obj).__qualname__, obj.name)
            self.value(obj.value, f"{where}.value")
        elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            if not type(obj).__dataclass_params__.frozen:
                raise MutableGlobalError(
                    f"{self.owner}: {where} is an instance of the non-frozen dataclass "
                    f"{type(obj).__name__}; its fields can change after compilation: declare "
                    "it @dataclass(frozen=True) or use law parameters")
            self.put("dataclass", type(obj).__module__, type(obj).__qualname__)
            for f in dataclasses.fields(obj):
                self.value(getattr(obj, f.name), f"{where}.{f.name}")
        elif isinstance(obj, types.ModuleType):
            self.put("module", obj.__name__, "" if self.portable else _module_source(obj))
        elif _is_dispatcher(obj):
            self.put("numba", repr(sorted((k, repr(v)) for k, v in obj.targetoptions.items())))
            self.function(obj.py_func)
        elif inspect.isfunction(obj):
            self.function(obj)
        elif isinstance(obj, (staticmethod, classmethod)):
            self.value(obj.__func__, where)
        elif isinstance(obj, (types.BuiltinFunctionType, np.ufunc)):
            self.put("builtin", getattr(obj, "__module__", None), obj.__name__)
        elif isinstance(obj, type):
            self.put("class", obj.__module__, obj.__qualname__,
                     "" if self.portable else _module_source(sys.modules.get(obj.__module__)))
            for name in getattr(obj, "_fields", ()):          # a namedtuple type
                self.put(name)
        else:
            text = repr(obj)
            if " at 0x" in text:
                raise MutableGlobalError(
                    f"{self.owner}: {where} is a {type(obj).__name__} object that cannot be "
                    "fingerprinted (no value to hash); read numbers, tuples, modules or "
                    "numba functions only")
            self.put("object", type(obj).__module__, type(obj).__qualname__, text)

    # -- code ------------------------------------------------------------------------------
    def code(self, co):
        self.put("code", co.co_code.hex(), co.co_names, co.co_varnames, co.co_freevars,
                 co.co_argcount, co.co_kwonlyargcount, co.co_flags)
        for c in co.co_consts:
            if isinstance(c, types.CodeType):
                self.code(c)
            else:
                self.value(c, f"constant {c!r}")

    def _names(self, co):
        """The global names and the attribute names the code reads (nested code too)."""
        got = _NAMES.get(co)
        if got is None:
            got = _NAMES[co] = _read_names(co)
        return got


    def function(self, fn):
        """Hash a function: its code, defaults, closure and the globals it reads."""
        key = (fn.__module__, fn.__qualname__, id(fn.__code__))
        self.put("function", fn.__module__, fn.__qualname__)
        if key in self.seen:                 # recursion: named above, hashed once
            return
        self.seen.add(key)
        co = fn.__code__
        if self.portable:
            # the function's own source text: the same under another Python version (whose
            # byte code differs), different after an edit of the function
            try:
                self.put("source", textwrap.dedent(inspect.getsource(fn)))
            except (OSError, TypeError):
                self.code(co)
        else:
            mod = sys.modules.get(fn.__module__)
            if mod is not None and fn.__module__ != "__main__":
                self.put(_module_source(mod))
            self.code(co)
        self.value(fn.__defaults__, f"the defaults of {fn.__qualname__}")
        for name, cell in zip(co.co_freevars, fn.__closure__ or ()):
            try:
                v = cell.cell_contents
            except ValueError:               # an empty cell
                self.put(name, "<empty>")
                continue
            self.put("cell", name)
            self.value(v, f"the closure variable {name!r} of {fn.__qualname__}")
        glob = fn.__globals__
        globs, attrs = self._names(co)
        for name in sorted(globs):
            if name not in glob:
                continue                     # an attribute name, or a builtin
            v = glob[name]
            self.put("global", name)
            self.value(v, f"the global {name!r} read by {fn.__qualname__} "
                          f"(module {fn.__module__})")
            if isinstance(v, types.ModuleType):
                # what the code reads of a module: its functions (a user's helper module)
                # and its constants
                for attr in sorted(attrs):
                    a = getattr(v, attr, None)
                    if a is None or isinstance(a, types.ModuleType):
                        continue
                    if _is_dispatcher(a) or inspect.isfunction(a):
                        self.put("attribute", attr)
                        self.value(a, f"{name}.{attr}")
                    elif isinstance(a, (bool, int, float, complex, str, np.generic)):
                        self.put("attribute", attr, repr(a))


def _is_dispatcher(obj):
    return hasattr(obj, "py_func") and hasattr(obj, "targetoptions")


def function_fingerprint(fn, owner="function"):
    """The fingerprint of one function (plain or numba-compiled), as :func:`law_fingerprint`
    hashes it.

    Examples
    --------
    >>> def f(x):
    ...     return 2.0 * x
    >>> len(function_fingerprint(f))
    64
    """
    hs = _Hasher(owner)
    hs.value(fn, getattr(fn, "__qualname__", repr(fn)))
    return hs.h.hexdigest()


def law_fingerprint(law_cls, portable=False):
    """A hex SHA-256 of everything that determines a law's compiled code.

    Parameters
    ----------
    law_cls : type
        A :class:`usvlos.guidance.GuidanceLaw` subclass.
    portable : bool
        False (the key of the compiled loop): the functions' byte code and the source files
        of the modules they and their helpers come from. True (the key a sweep store keeps):
        the functions' and helpers' own source text instead, so that the key is the same
        under another Python version or after an edit elsewhere in their modules, and
        differs after an edit of the code the law runs.

    Returns
    -------
    str
        64 hex digits; equal for two classes exactly when their compiled loops are the same.

    Raises
    ------
    MutableGlobalError
        If a declared function reads a mutable global (a list, dict, set, array) or a
        closure variable of that kind.

    Examples
    --------
    A closure value is part of the compiled code (numba freezes it), so two classes made by
    one factory differ:

    >>> from dataclasses import dataclass
    >>> from usvlos.guidance import GuidanceLaw
    >>> def make(k):
    ...     @dataclass(frozen=True, eq=False)
    ...     class Proportional(GuidanceLaw):
    ...         @staticmethod
    ...         def heading(p, x, g):
    ...             return g.gamma_p - k * g.y_e
    ...     return Proportional
    >>> law_fingerprint(make(1.0)) == law_fingerprint(make(2.0))
    False
    >>> law_fingerprint(make(1.0)) == law_fingerprint(make(1.0))
    True
    """
    name = getattr(law_cls, "name", getattr(law_cls, "__name__", repr(law_cls)))
    hs = _Hasher(name, portable)
    hs.put("law", law_cls.__module__, law_cls.__qualname__)
    fields = dataclasses.fields(law_cls) if dataclasses.is_dataclass(law_cls) else ()
    hs.put("parameters", tuple(f.name for f in fields))
    switches = law_cls.switches() if hasattr(law_cls, "switches") and fields else ()
    hs.put("switches", tuple(switches), "states", tuple(getattr(law_cls, "states", ())))
    for fname in LAW_FUNCTIONS:
        raw = inspect.getattr_static(law_cls, fname, None)
        hs.put("declared", fname)
        if raw is None:
            hs.put("<none>")
            continue
        hs.value(raw, f"{name}.{fname}")
    return hs.h.hexdigest()
