"""How a guidance law is declared: one frozen dataclass, and that declaration is all there is.

A law is a frozen dataclass whose fields are its parameters (declared with :func:`param`,
which also states their allowed range), plus

- ``states``: the names of its internal states (``()`` for a memoryless law);
- ``heading(p, x, g)``: the desired heading ``psi_d``, or the triple ``(psi_d, chi_d, e_v)``
  (the course over ground the law asks for, used by the speed law, and the error it
  regulates, logged as ``e_v``; by default ``chi_d = psi_d`` and ``e_v = y_e``);
- ``rates(p, x, g)`` (laws with states): the time derivatives of the states, a float for a
  single state or a tuple;
- optionally ``limits(p)``: a ``(lo, hi)`` pair per state; the state is kept in it after
  each update (the projection of ALOS, ``|beta_hat| <= beta_max``);
- optionally ``validate(self)``: checks that involve several parameters.

``heading``, ``rates`` and ``limits`` are plain functions written with ``math`` / ``numpy``
scalars. numba compiles them into the simulation loop (``usvlos._engine``), so a user's law
runs at the speed of the built-in ones, which are declared the same way
(:mod:`usvlos.guidance.laws`). They read three small records:

``p``
    the law's parameters for this run (a named tuple of its fields: ``p.delta`` ...);
``x``
    its states now (a named tuple of ``states``: ``x.beta_hat`` ...);
``g``
    a :class:`LawInputs`: what a law may read at a guidance update.

The simulator evaluates ``heading`` and ``rates`` at each guidance update with the states
before the update, then advances the states by explicit Euler over the guidance period
(``x + dt * rate``, then ``limits``), as the boat's 10 Hz loop does.

Registering a law by name (for scenario files, the command line and :func:`make_law`) is one
line: :func:`register`. A law need not be registered to be simulated.

Examples
--------
>>> import math
>>> from dataclasses import dataclass
>>> @dataclass(frozen=True, eq=False)
... class HalfLOS(GuidanceLaw):
...     '''LOS that corrects half the cross-track angle.'''
...     delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead, m")
...     @staticmethod
...     def heading(p, x, g):
...         return g.gamma_p - 0.5 * math.atan(g.y_e / p.delta)
>>> law = HalfLOS(delta=4.0)
>>> print(f"{law.state().update(gamma_p=0.0, kappa=0.0, y_e=4.0, U=1.5, dt=0.1):.4f}")
-0.3927
>>> HalfLOS(delta=-1.0)
Traceback (most recent call last):
...
ValueError: delta=-1.0 must be > 0 (HalfLOS)
"""

from __future__ import annotations

import collections
import inspect
import math
import numbers
from dataclasses import MISSING, field, fields, is_dataclass
from typing import NamedTuple

import numpy as np

from usvlos._validate import as_batch

__all__ = ["GuidanceLaw", "LawInputs", "LawState", "param", "register", "LAWS", "make_law",
           "law_class", "heading_outputs", "rate_tuple", "check_declaration", "DeclarationError",
           "LawCompileError"]


class LawInputs(NamedTuple):
    """What a law may read at a guidance update (``g`` in ``heading(p, x, g)``).

    Attributes
    ----------
    t : float
        Time, s.
    gamma_p : float
        Path-tangential angle at the projection point, rad (NED, from north towards east).
    y_e : float
        Cross-track error, m (``> 0``: the vessel is to starboard of the path).
    kappa : float
        Signed path curvature at the projection point, 1/m (``> 0``: a starboard turn).
    s : float
        Arc length of the projection point, m.
    U : float
        Ground speed of the vessel, m/s.
    beta_c : float
        Crab angle over ground ``atan2(v, u)``, rad (0 at rest).
    x, y : float
        Measured position of the vessel (with sensor noise), m.
    x_p, y_p : float
        The projection point, m.
    dt : float
        The guidance period, s (the step of the states' Euler update).
    """

    t: float
    gamma_p: float
    y_e: float
    kappa: float
    s: float
    U: float
    beta_c: float
    x: float
    y: float
    x_p: float
    y_p: float
    dt: float


def param(default, *, low=None, high=None, low_open=False, high_open=False, doc="", unit=""):
    """A law parameter: its default, its allowed interval and a one-line description.

    Parameters
    ----------
    default : float or bool
        Default value. A ``bool`` default makes the parameter a switch (``True`` /
        ``False`` only; 1.0 / 0.0 in the parameter matrix).
    low, high : float, optional
        Bounds of the allowed interval (None: unbounded).
    low_open, high_open : bool
        Whether the bounds are excluded.
    doc : str
        What the parameter means.
    unit : str
        Its unit (``"rad"`` marks an angle: scenario files and the command line then accept
        it in degrees as ``<name>_deg``).

    Examples
    --------
    >>> from dataclasses import dataclass, fields
    >>> @dataclass(frozen=True, eq=False)
    ... class P(GuidanceLaw):
    ...     k: float = param(1.0, low=0.0, doc="gain, 1/m")
    ...     @staticmethod
    ...     def heading(p, x, g):
    ...         return g.gamma_p
    >>> fields(P)[0].metadata["low"]
    0.0
    """
    for name, b in (("low", low), ("high", high)):
        if b is None:
            continue
        if isinstance(b, (bool, np.bool_)) or not isinstance(b, numbers.Real):
            raise ValueError(f"param({default!r}, {name}={b!r}): a bound is a real number or "
                             f"None (no bound), not {type(b).__name__}")
        if not math.isfinite(b):
            raise ValueError(f"param({default!r}, {name}={b!r}): a bound must be finite; give "
                             f"{name}=None for no bound")
    for name, flag in (("low_open", low_open), ("high_open", high_open)):
        if not isinstance(flag, (bool, np.bool_)):
            raise ValueError(f"param({default!r}, {name}={flag!r}) must be True or False")
    if low is not None and high is not None and (
            low > high or (low == high and (low_open or high_open))):
        raise ValueError(f"param({default!r}, low={low!r}, high={high!r}): the interval is "
                         "empty; low must be below high")
    if not isinstance(doc, str) or not isinstance(unit, str):
        raise ValueError(f"param({default!r}, doc={doc!r}, unit={unit!r}): doc and unit are "
                         "strings")
    meta = dict(low=None if low is None else float(low), high=None if high is None
                else float(high), low_open=bool(low_open), high_open=bool(high_open), doc=doc,
                unit=unit, switch=isinstance(default, bool))
    return field(default=default, metadata=meta)


def _interval(meta):
    lo, hi = meta.get("low"), meta.get("high")
    if lo is None and hi is None:
        return "be any finite number"
    if hi is None:
        return f"be {'>' if meta['low_open'] else '>='} {lo:g}"
    if lo is None:
        return f"be {'<' if meta['high_open'] else '<='} {hi:g}"
    return (f"lie in {'(' if meta['low_open'] else '['}{lo}, {hi}"
            f"{')' if meta['high_open'] else ']'}")


def _show(a):
    if a.ndim == 0:
        return repr(a.item())
    return np.array2string(a.ravel()[:8], separator=", ") + (" ..." if a.size > 8 else "")


def _coerce(law, name, value, meta):
    """A parameter value as a float or a 1-D float array, refusing what is not a number.

    Every message names the parameter, the value and what is allowed, then the law."""
    if meta.get("switch"):
        # True/False, or exactly 1/0 (a parameter matrix or table stores switches as 1.0/0.0);
        # anything else (2, 0.5, "yes") is refused
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, (str, bytes)) or value is None:
            raise ValueError(f"{name}={value!r} must be True or False ({law})")
        a = np.asarray(value)
        if a.dtype != object and a.ndim <= 1 and a.size and (
                a.dtype == bool or (np.issubdtype(a.dtype, np.number)
                                    and np.all((a == 0) | (a == 1)))):
            return bool(a) if a.ndim == 0 else a.astype(bool)
        raise ValueError(f"{name}={value!r} must be True or False (or 1/0, or a 1-D array of "
                         f"them) ({law})")
    if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
        raise ValueError(f"{name}={value!r} must be a real number or a 1-D array of them, not "
                         f"{type(value).__name__} ({law})")
    if isinstance(value, numbers.Real):
        a = np.asarray(float(value))
    else:
        a = np.asarray(value)
        if a.dtype == object or not (np.issubdtype(a.dtype, np.integer)
                                     or np.issubdtype(a.dtype, np.floating)):
            raise ValueError(f"{name}={value!r} must be a real number or a 1-D array of real "
                             f"numbers, not an array of dtype {a.dtype} ({law})")
        a = a.astype(float)
    if a.ndim > 1:
        raise ValueError(f"{name} has shape {a.shape}; a law parameter is a scalar or a 1-D "
                         f"array (one value per run) ({law})")
    if a.ndim == 1 and a.size == 0:
        raise ValueError(f"{name} is an empty array; give a scalar or one value per run ({law})")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}={_show(a)} must be finite (no NaN or infinity) ({law})")
    lo, hi = meta.get("low"), meta.get("high")
    bad = np.zeros(a.shape, dtype=bool)
    if lo is not None:
        bad |= (a <= lo) if meta.get("low_open") else (a < lo)
    if hi is not None:
        bad |= (a >= hi) if meta.get("high_open") else (a > hi)
    if np.any(bad):
        shown = _show(a[bad] if a.ndim else a)
        raise ValueError(f"{name}={shown} must {_interval(meta)} ({law})")
    return float(a) if a.ndim == 0 else a.copy()


class GuidanceLaw:
    """Base of every guidance law (see the module docstring for the declaration).

    Subclasses are frozen dataclasses; the base supplies validation, batches (any parameter
    may be a 1-D array of length N: N runs), the parameter matrix read by the simulator and
    the single-run object :meth:`state`.
    """

    #: the names of the law's states
    states = ()

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        cls.name = cls.__dict__.get("name", cls.__name__)

    def __init__(self, *args, **kwargs):
        # reached only by a subclass that is not a dataclass (a dataclass has its own)
        check_declaration(type(self))

    def __post_init__(self):
        cls = type(self)
        first = "_declaration_checked" not in cls.__dict__
        if first:                            # the declaration, once per class (static part)
            cls._declaration_checked = False
            try:
                check_declaration(cls, outputs=False)
            except Exception:
                del cls._declaration_checked
                raise
        for f in fields(self):
            meta = f.metadata
            if meta.get("switch") is None:       # a plain field: infer a switch from the default
                meta = dict(meta, switch=isinstance(f.default, bool)
                            if f.default is not MISSING else False)
            object.__setattr__(self, f.name, _coerce(self.name, f.name, getattr(self, f.name),
                                                     meta))
        sizes = {f.name: np.size(getattr(self, f.name)) for f in fields(self)
                 if np.ndim(getattr(self, f.name)) == 1}
        if len(set(sizes.values())) > 1:
            raise ValueError(f"{self.name}: array parameters have different lengths {sizes}")
        self.validate()
        if first:                            # then its functions' outputs, on this law
            try:
                _check_outputs(cls, self.name, self)
            except Exception:
                del cls._declaration_checked
                raise
            cls._declaration_checked = True

    def validate(self):
        """Checks that involve several parameters (override; the default checks nothing)."""

    @classmethod
    def parameter_names(cls):
        """The names of the parameters, in the order of the parameter matrix columns."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def switches(cls):
        """The names of the True/False parameters."""
        return tuple(f.name for f in fields(cls)
                     if f.metadata.get("switch", isinstance(f.default, bool)))

    @property
    def batch_size(self):
        """Length of the array parameters, or None when every parameter is a scalar."""
        for f in fields(self):
            if np.ndim(getattr(self, f.name)) == 1:
                return int(np.size(getattr(self, f.name)))
        return None

    def matrix(self, n):
        """Parameters broadcast to an ``(n, len(parameter_names()))`` float array."""
        names = self.parameter_names()
        switches = set(self.switches())
        P = np.zeros((n, len(names)))
        for j, name in enumerate(names):
            v = getattr(self, name)
            P[:, j] = as_batch(name, np.asarray(v, dtype=float) if name in switches else v, n)
        return P

    def params(self):
        """The parameters as a dict (values may be arrays)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def check_path(self, path):
        """Raise ValueError if the law cannot be used on ``path`` (default: any path is fine)."""

    def state(self):
        """A :class:`LawState`: the law as an object that holds its state (one run)."""
        if self.batch_size not in (None, 1):
            raise ValueError(f"state() needs scalar parameters; {self.name} has a batch of "
                             f"{self.batch_size}")
        return LawState(self)

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name))
                   for f in fields(self))

    __hash__ = None


def records(cls):
    """The named-tuple types of a law's parameter and state records, made once per class."""
    rec = cls.__dict__.get("_records")
    if rec is None:
        params = collections.namedtuple(f"{cls.__name__}Params", cls.parameter_names())
        states = collections.namedtuple(f"{cls.__name__}States", cls.states)
        rec = (params, states)
        cls._records = rec
    return rec


def parameter_record(law, row):
    """The parameter record ``p`` of one run (switches as bools)."""
    params, _ = records(type(law))
    sw = set(type(law).switches())
    return params(*[bool(v) if n in sw else float(v)
                    for n, v in zip(type(law).parameter_names(), row)])


def heading_outputs(h, y_e):
    """``heading``'s result as ``(psi_d, chi_d, e_v)``: a float ``h`` means ``(h, h, y_e)``.

    The simulator compiles the same rule (``usvlos._engine`` overloads this function).

    Examples
    --------
    >>> heading_outputs(0.5, 2.0), heading_outputs((0.5, 0.4, 1.0), 2.0)
    ((0.5, 0.5, 2.0), (0.5, 0.4, 1.0))
    """
    if isinstance(h, tuple):
        if len(h) != 3:
            raise ValueError(f"heading returned a tuple of {len(h)}; return psi_d or "
                             "(psi_d, chi_d, e_v)")
        return float(h[0]), float(h[1]), float(h[2])
    return float(h), float(h), float(y_e)


def rate_tuple(r):
    """``rates``' result as a tuple (a float for a single state).

    Examples
    --------
    >>> rate_tuple(0.1), rate_tuple((0.1, 0.2))
    ((0.1,), (0.1, 0.2))
    """
    return tuple(float(v) for v in r) if isinstance(r, tuple) else (float(r),)


#: the most parameters a law may declare (see :func:`check_declaration`)
MAX_PARAMETERS = 512


class LawCompileError(ValueError):
    """A guidance law's declared functions could not be compiled into the loop."""


class DeclarationError(LawCompileError):
    """A law's declaration is malformed (one line names the mistake and the fix)."""


#: what a law's functions are called with when its declaration is checked (a boat 1 m to
#: starboard of a straight path heading north, at 1.5 m/s)
_PROBE_INPUTS = LawInputs(t=0.0, gamma_p=0.0, y_e=1.0, kappa=0.01, s=1.0, U=1.5, beta_c=0.0,
                          x=1.0, y=1.0, x_p=1.0, y_p=0.0, dt=0.1)


def check_declaration(cls, law=None, outputs=True, reserved=()):
    """Check a law class's declaration; raise :class:`DeclarationError` naming the mistake.

    The static part: a frozen dataclass with ``eq=False`` subclassing :class:`GuidanceLaw`,
    ``states`` a tuple of distinct identifiers not in ``reserved`` (the simulator passes its
    log columns), ``heading`` (and
    ``rates`` with states; ``limits`` if given) plain functions of the right arity. Then, on
    ``law`` (default: the class with its defaults, when every parameter has one), the
    functions evaluated once in Python: ``heading`` gives a number or a triple, ``rates``
    one number per state, ``limits`` one ``(low, high)`` pair per state with
    ``low <= high``. ``outputs=False``: the static part only.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True, eq=False)
    ... class TwoRates(GuidanceLaw):
    ...     states = ("z",)
    ...     @staticmethod
    ...     def heading(p, x, g):
    ...         return g.gamma_p
    ...     @staticmethod
    ...     def rates(p, x, g):
    ...         return (g.y_e, 2.0 * g.y_e)
    >>> check_declaration(TwoRates)
    Traceback (most recent call last):
    ...
    usvlos.guidance.law.DeclarationError: TwoRates.rates returned 2 values for its 1 state ('z',); return one rate per state, in the order of states
    """
    name = getattr(cls, "__name__", repr(cls))
    if not (isinstance(cls, type) and issubclass(cls, GuidanceLaw)):
        raise DeclarationError(f"law={cls!r} is not a GuidanceLaw subclass")
    name = cls.__dict__.get("name", name)
    if not is_dataclass(cls):
        raise DeclarationError(f"{name} is not a dataclass: declare it with "
                               "@dataclass(frozen=True, eq=False)")
    dp = cls.__dataclass_params__
    missing = [w for w, ok in (("frozen=True", dp.frozen), ("eq=False", not dp.eq)) if not ok]
    if missing:
        raise DeclarationError(f"{name} is declared @dataclass without {' and '.join(missing)}; "
                               "a law must be @dataclass(frozen=True, eq=False) (frozen: its "
                               "validated parameters cannot change; eq=False: the base class "
                               "compares array parameters)")
    n_params = len(fields(cls))
    if n_params > MAX_PARAMETERS:
        raise DeclarationError(f"{name} has {n_params} parameters, more than {MAX_PARAMETERS}: "
                               "the compiled loop builds a named tuple of them, whose compile "
                               "time grows steeply with its length (measured on 2 cores: 11 "
                               "parameters 19 s, 201 parameters 29 s, 2001 over 600 s); pass "
                               "a table as fewer parameters or split the law")
    states = cls.states
    if isinstance(states, str):
        raise DeclarationError(f"{name}.states={states!r} is a string; give a tuple of names, "
                               f"e.g. states = ({states!r},)")
    if not isinstance(states, (tuple, list)):
        raise DeclarationError(f"{name}.states={states!r} must be a tuple of state names")
    for s in states:
        if not (isinstance(s, str) and s.isidentifier()):
            raise DeclarationError(f"{name}: state name {s!r} is not an identifier")
    dup = sorted({s for s in states if list(states).count(s) > 1})
    if dup:
        raise DeclarationError(f"{name}: state names {dup} appear twice in states={states!r}")
    clash = sorted(set(states) & set(reserved))
    if clash:
        raise DeclarationError(f"{name}: state names {clash} are taken by the simulation log's "
                               "columns; rename them (e.g. z_" + clash[0] + ")")
    clash = sorted(set(states) & set(cls.parameter_names()))
    if clash:
        raise DeclarationError(f"{name}: {clash} are both parameters and states; rename one")
    need = [("heading", 3)] + ([("rates", 3)] if states else [])
    if getattr(cls, "limits", None) is not None:
        need.append(("limits", 1))
    for fname, arity in need:
        fn = getattr(cls, fname, None)
        what = "(p, x, g)" if arity == 3 else "(p)"
        if fn is None:
            raise DeclarationError(
                f"{name}: a law with states {tuple(states)} must declare rates{what}"
                if fname == "rates" else f"{name}: the law declares no heading{what}")
        if not inspect.isfunction(fn):
            raise DeclarationError(f"{name}.{fname} must be a plain function (a "
                                   f"@staticmethod{what}), not {type(fn).__name__}")
        n = len(inspect.signature(fn).parameters)
        if n != arity:
            raise DeclarationError(f"{name}.{fname} takes {n} arguments; it must take {what}"
                                   + (": parameters, states, inputs" if arity == 3 else
                                      ": the parameters"))
    if not outputs:
        return
    if law is None:
        if any(f.default is MISSING and f.default_factory is MISSING for f in fields(cls)):
            return
        law = cls()
    _check_outputs(cls, name, law)


def _check_outputs(cls, name, law):
    """Evaluate the declared functions once in Python and check what they return (nothing
    is checked past a function that raises at the probe point)."""
    try:
        _probe(cls, name, law)
    except _Raised:
        pass


def _probe(cls, name, law):
    p = parameter_record(law, law.matrix(law.batch_size or 1)[0])
    states = tuple(cls.states)
    limits = None
    if states and getattr(cls, "limits", None) is not None:
        limits = _call(cls.limits, name, "limits", p)
        ok = isinstance(limits, (tuple, list)) and len(limits) == len(states) and all(
            isinstance(b, (tuple, list)) and len(b) == 2 for b in limits)
        if not ok:
            raise DeclarationError(f"{name}.limits returned {limits!r}; return one (low, high) "
                                   f"pair per state {states}, e.g. ((-1.0, 1.0),)")
        for s, (lo, hi) in zip(states, limits):
            try:
                lo, hi = float(lo), float(hi)
            except (TypeError, ValueError):
                raise DeclarationError(f"{name}.limits: the bounds of {s} ({lo!r}, {hi!r}) "
                                       "are not numbers") from None
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise DeclarationError(f"{name}.limits: the bounds of {s} ({lo!r}, {hi!r}) "
                                       "must satisfy low <= high (no NaN)")
    x = records(cls)[1](*[0.0] * len(states))
    h = _call(cls.heading, name, "heading", p, x, _PROBE_INPUTS)
    if isinstance(h, tuple):
        if len(h) != 3:
            raise DeclarationError(f"{name}.heading returned a tuple of {len(h)}; return psi_d "
                                   "or (psi_d, chi_d, e_v)")
    elif not isinstance(h, numbers.Real):
        raise DeclarationError(f"{name}.heading returned {type(h).__name__} {h!r}; return a "
                               "float psi_d or a tuple (psi_d, chi_d, e_v)")
    if states:
        r = _call(cls.rates, name, "rates", p, x, _PROBE_INPUTS)
        n = len(r) if isinstance(r, (tuple, list)) else 1
        if n != len(states):
            raise DeclarationError(f"{name}.rates returned {n} values for its {len(states)} "
                                   f"state{'s' if len(states) > 1 else ''} {states}; return "
                                   "one rate per state, in the order of states")
        if isinstance(r, list):
            raise DeclarationError(f"{name}.rates returned a list; return a float (one state) "
                                   "or a tuple")


class _Raised(Exception):
    """A declared function raised at the probe point: nothing to check there (the compiled
    loop, with numpy's error model, may well be fine; LawState will raise when it is used)."""


def _call(fn, name, fname, *args):
    try:
        return fn(*args)
    except Exception as e:
        raise _Raised(f"{name}.{fname}: {type(e).__name__}: {e}") from e


class LawState:
    """A guidance law with its internal states, one run (the law as an object, filterpy style).

    It evaluates the law's own declared functions in plain Python, the same functions and the
    same update order as the simulator (which compiles them).

    Examples
    --------
    >>> from usvlos.guidance import ALOS
    >>> law = ALOS(delta=10.0, gamma=0.001).state()
    >>> for _ in range(10):
    ...     psi_d = law.update(gamma_p=0.0, kappa=0.0, y_e=2.0, U=1.5, dt=0.1)
    >>> print(f"beta_hat = {law.beta_hat:.6f} rad, psi_d = {psi_d:.4f} rad")
    beta_hat = 0.001961 rad, psi_d = -0.1992 rad
    """

    def __init__(self, law):
        self.law = law
        cls = type(law)
        check_declaration(cls, law)
        self._p = parameter_record(law, law.matrix(1)[0])
        self._States = records(cls)[1]
        self._x = [0.0] * len(cls.states)
        lim = getattr(cls, "limits", None)
        self._limits = (tuple(tuple(map(float, b)) for b in lim(self._p)) if lim is not None
                        else ((-math.inf, math.inf),) * len(cls.states))
        self.e_v = 0.0
        self.chi_d = 0.0

    def __getattr__(self, name):
        states = type(self.__dict__.get("law")).states if "law" in self.__dict__ else ()
        if name in states:
            return float(self._x[states.index(name)])
        raise AttributeError(name)

    def reset(self, **states):
        """Set states by name (the others to 0)."""
        names = type(self.law).states
        unknown = set(states) - set(names)
        if unknown:
            raise ValueError(f"{self.law.name} has no states {sorted(unknown)}; its states are "
                             f"{list(names)}")
        self._x = [float(states.get(n, 0.0)) for n in names]

    def update(self, gamma_p, kappa, y_e, U, dt, beta_c=0.0, x=0.0, y=0.0, x_p=0.0, y_p=0.0,
               s=0.0, t=0.0):
        """Desired heading now; then the states advance by ``dt`` (explicit Euler)."""
        cls = type(self.law)
        g = LawInputs(float(t), float(gamma_p), float(y_e), float(kappa), float(s), float(U),
                      float(beta_c), float(x), float(y), float(x_p), float(y_p), float(dt))
        xs = self._States(*self._x)
        psi_d, self.chi_d, self.e_v = heading_outputs(cls.heading(self._p, xs, g), g.y_e)
        if cls.states:
            r = rate_tuple(cls.rates(self._p, xs, g))
            self._x = [min(max(v + g.dt * rj, lo), hi)
                       for v, rj, (lo, hi) in zip(self._x, r, self._limits)]
        return psi_d


#: the registered laws, by lower-case name
LAWS = {}


def register(cls, name=None):
    """Register a law class under ``name`` (default: its ``name``, case-insensitive).

    One line makes a law known to :func:`make_law`, scenario files (``[laws.<name>]``) and
    the command line (``--law <name>``). Returns the class, so it also works as a decorator.

    Examples
    --------
    >>> from usvlos.guidance import LOS
    >>> register(LOS) is LOS
    True
    """
    if not (isinstance(cls, type) and issubclass(cls, GuidanceLaw) and is_dataclass(cls)):
        raise ValueError(f"register({cls!r}): a law is a dataclass subclass of GuidanceLaw")
    key = str(name or cls.name).lower()
    old = LAWS.get(key)
    if old is not None and old is not cls and (old.__module__, old.__qualname__) != (
            cls.__module__, cls.__qualname__):
        raise ValueError(f"a law named {key!r} is already registered ({old.__module__}."
                         f"{old.__qualname__}); choose another name")
    LAWS[key] = cls
    return cls


def law_class(name):
    """A law class from a registered name or from ``"package.module:ClassName"``.

    Examples
    --------
    >>> law_class("vfalos").__name__
    'VFALOS'
    >>> law_class("usvlos.guidance.laws:ALOS").__name__
    'ALOS'
    """
    text = str(name)
    if ":" in text:
        from usvlos._names import named_object

        obj = named_object("law", text)
        if not (isinstance(obj, type) and issubclass(obj, GuidanceLaw)):
            raise ValueError(f"law={text!r} is not a GuidanceLaw class")
        return obj
    try:
        return LAWS[text.lower()]
    except KeyError:
        raise ValueError(f"law={name!r} is not known; choose one of {sorted(LAWS)} or give "
                         "'package.module:ClassName'") from None


def make_law(name, **params):
    """Build a law from its (case-insensitive) registered name or ``"module:Class"``.

    Examples
    --------
    >>> make_law("vfalos", delta=4.0).delta
    4.0
    """
    cls = law_class(name)
    known = set(cls.parameter_names())
    unknown = sorted(set(params) - known)
    if unknown:
        raise ValueError(f"{cls.name} has no parameters {unknown}; its parameters are "
                         f"{list(cls.parameter_names())}")
    return cls(**params)
