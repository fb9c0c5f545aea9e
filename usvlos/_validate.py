"""Small validators shared by the parameter dataclasses: every error names the parameter,
the value and what is allowed. Nothing is clamped or changed."""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["as_real_array", "check_finite", "check_positive", "check_nonnegative", "check_range", "as_batch",
           "check_angle", "check_angle_history"]


def _show(value):
    a = np.asarray(value)
    if a.ndim == 0:
        return repr(a.item())
    bad = a.ravel()
    return np.array2string(bad[:8], separator=", ") + (" ..." if bad.size > 8 else "")


def _kind(value):
    """What a value that is not a real number is, for the message (None if it is one)."""
    if value is None:
        return "None"
    if isinstance(value, (bool, np.bool_)):
        return "a bool"
    if isinstance(value, (str, bytes)):
        return "a string"
    if isinstance(value, numbers.Real):
        return None
    if isinstance(value, numbers.Number):
        return f"a {type(value).__name__}"
    return None


# Python ints beyond this magnitude are not all exact as floats; they take the general path
_EXACT_INT = 2 ** 53


def _plain_scalar(value):
    """``value`` as a float when it is a plain Python float or an exactly representable
    int (the common case, checked without numpy), else None."""
    t = type(value)
    if t is float or (t is int and -_EXACT_INT <= value <= _EXACT_INT):
        return float(value)
    return None


def as_real_array(name, value):
    """``value`` as a float array, refusing what is not a real number: booleans, strings,
    None, complex numbers, empty or ragged sequences, dicts (each named in the message).

    numpy would turn ``True`` into 1.0 and ``"0.05"`` into 0.05; a parameter given so is
    a mistake (a flag in the wrong place, a quoted number in a file), never a number.

    Examples
    --------
    >>> as_real_array("k", [1, 2.5]).tolist()
    [1.0, 2.5]
    >>> as_real_array("k", True)
    Traceback (most recent call last):
    ...
    ValueError: k=True must be a real number, not a bool
    """
    f = _plain_scalar(value)
    if f is not None:
        return np.array(f)
    what = _kind(value)
    if what is not None:
        raise ValueError(f"{name}={value!r} must be a real number, not {what}")
    if isinstance(value, (dict, set)):
        raise ValueError(f"{name}={value!r} must be a real number or an array of them")
    if isinstance(value, (list, tuple)):
        # numpy would turn [True, 1] into [1, 1] and [1, "2"] into strings: look first
        stack = [value]
        while stack:
            for v in stack.pop():
                if isinstance(v, (list, tuple)):
                    stack.append(v)
                else:
                    what = _kind(v)
                    if what is not None:
                        raise ValueError(f"{name}={value!r} must hold real numbers only, not "
                                         f"{what} ({v!r})")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a real number or a (rectangular) array "
                         "of them") from None
    if raw.dtype.kind == "O":
        for v in raw.ravel():
            what = _kind(v)
            if what is not None or not isinstance(v, numbers.Real):
                raise ValueError(f"{name}={value!r} must hold real numbers only, not "
                                 f"{what or repr(v)}")
    elif raw.dtype.kind not in "iuf":
        kinds = {"b": "booleans", "U": "strings", "S": "strings", "c": "complex numbers"}
        raise ValueError(f"{name}={value!r} must hold real numbers, not "
                         f"{kinds.get(raw.dtype.kind, raw.dtype.name)}")
    if raw.size == 0:
        raise ValueError(f"{name}={value!r} is empty; a number or a non-empty array is required")
    if raw.dtype.kind in "iu":
        big = bool(((raw > _EXACT_INT) | (raw < -_EXACT_INT)).any())
    else:                                      # floats: False; objects: Python ints
        big = raw.dtype.kind == "O" and any(isinstance(v, numbers.Integral) and abs(v) > _EXACT_INT
                                            for v in raw.ravel())
    if big:                                    # float() would round them, silently
        raise ValueError(f"{name}={value!r} holds integers beyond 2**53 in magnitude, which "
                         "are not all exact as floats; give the value as a float")
    try:
        return raw.astype(float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a real number") from None


def check_finite(name, value):
    """Raise ValueError unless every element of ``value`` is a finite real number (not a
    bool, a string or None; not empty)."""
    f = _plain_scalar(value)
    if f is not None:
        if not math.isfinite(f):
            raise ValueError(f"{name}={_show(value)} must be finite (no NaN or infinity)")
        return np.array(f)
    a = as_real_array(name, value)
    if not np.isfinite(a).all():
        raise ValueError(f"{name}={_show(value)} must be finite (no NaN or infinity)")
    return a


def check_angle(name, value, deg_key=None):
    """Raise ValueError unless ``value`` (radians) is finite and within [-2 pi, 2 pi]: a
    larger angle is almost surely in degrees; the message suggests the ``_deg`` spelling
    (``deg_key``, default ``NAME_deg``) and ``np.deg2rad``.

    Examples
    --------
    >>> check_angle("direction", 30.0)
    Traceback (most recent call last):
    ...
    ValueError: direction=30.0 rad is outside [-2 pi, 2 pi]; it looks like degrees: give np.deg2rad(30.0) in Python, or direction_deg = 30.0 in a scenario file
    """
    a = check_finite(name, value)
    bad = np.abs(a) > 2.0 * math.pi
    if np.any(bad):
        v = float(a[bad].ravel()[0]) if a.ndim else float(a)
        key = deg_key or f"{name}_deg"
        raise ValueError(f"{name}={v!r} rad is outside [-2 pi, 2 pi]; it looks like degrees: "
                         f"give np.deg2rad({v!r}) in Python, or {key} = {v!r} in a scenario "
                         "file")
    return a


def check_angle_history(name, value, deg_key=None):
    """Raise ValueError unless ``value`` (radians, a time history) looks like radians: it
    starts within [-2 pi, 2 pi], and a sample outside that range is reached from the one
    before by less than pi. A rotating current winds past 2 pi in small steps, a current may
    step to any direction within [-2 pi, 2 pi], while a history in degrees starts past 2 pi
    or leaps there; the message suggests the ``_deg`` spelling.

    Examples
    --------
    >>> a = check_angle_history("direction", np.linspace(0.0, 6 * np.pi, 301))   # 3 turns
    >>> a = check_angle_history("direction", [np.pi / 2, -np.pi / 2])             # a step
    >>> check_angle_history("direction", [0.0, 30.0, 60.0])
    Traceback (most recent call last):
    ...
    ValueError: direction leaps from 0.0 to 30.0 rad between two samples, outside [-2 pi, 2 pi]; it looks like degrees: give np.deg2rad([...]) in Python, or direction_deg in a scenario file
    """
    a = check_finite(name, value)
    if a.ndim != 1 or a.size == 0:
        return a
    check_angle(name, a[0], deg_key)
    outside = np.abs(a[1:]) > 2.0 * math.pi
    leap = np.abs(np.diff(a)) >= math.pi
    bad = np.flatnonzero(outside & leap)
    if bad.size:
        j = int(bad[0])
        key = deg_key or f"{name}_deg"
        raise ValueError(f"{name} leaps from {float(a[j])!r} to {float(a[j + 1])!r} rad between "
                         "two samples, outside [-2 pi, 2 pi]; it looks like degrees: give "
                         f"np.deg2rad([...]) in Python, or {key} in a scenario file")
    return a


def check_positive(name, value):
    """Raise ValueError unless every element of ``value`` is finite and > 0."""
    a = check_finite(name, value)
    if (a <= 0).any():
        raise ValueError(f"{name}={_show(value)} must be > 0")
    return a


def check_nonnegative(name, value):
    """Raise ValueError unless every element of ``value`` is finite and >= 0."""
    a = check_finite(name, value)
    if (a < 0).any():
        raise ValueError(f"{name}={_show(value)} must be >= 0")
    return a


def check_range(name, value, lo, hi, *, lo_open=False, hi_open=False):
    """Raise ValueError unless every element lies in the interval (lo, hi) as specified."""
    a = check_finite(name, value)
    bad = (a <= lo if lo_open else a < lo) | (a >= hi if hi_open else a > hi)
    if bad.any():
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(f"{name}={_show(value)} must lie in {left}{lo}, {hi}{right}")
    return a


def as_batch(name, value, n):
    """Broadcast a scalar or a 1-D array of length ``n`` to a float array of length ``n``."""
    a = as_real_array(name, value)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.ndim != 1 or a.shape[0] != n:
        raise ValueError(f"{name} has shape {a.shape}; a batch entry must be a scalar or a "
                         f"1-D array of length N={n}")
    return a.copy()
