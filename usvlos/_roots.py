"""Brent's root finder in plain Python, step for step the one of ``scipy.optimize.brentq``.

The vessels' envelope (the largest yaw rate) and the autopilot's feed-forward solve one
scalar equation each with Brent's method. ``scipy.optimize`` costs about 1 s of CPU to import
on the reference machine, most of a warm ``usvlos simulate``'s budget, for these two calls;
this module follows the same iteration (bracket, inverse quadratic interpolation or secant,
bisection when a step is not short enough, the same tolerance ``xtol + rtol |x|``), so it
returns the same floats (``tests/test_roots.py`` compares them bit for bit).

Examples
--------
>>> from usvlos._roots import brentq
>>> print(f"{brentq(lambda x: x * x - 2.0, 0.0, 2.0, xtol=1e-12):.12f}")
1.414213562373
"""

from __future__ import annotations

import math

__all__ = ["brentq", "RTOL"]

#: the smallest (and default) relative tolerance, as scipy's: four times the machine epsilon
RTOL = 4 * 2.220446049250313e-16


def brentq(f, a, b, xtol=2e-12, rtol=RTOL, maxiter=100):
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` have opposite signs.

    Parameters
    ----------
    f : callable
        A scalar function of one float.
    a, b : float
        The bracket.
    xtol, rtol : float
        The root is found to within ``xtol + rtol * |x|`` (``xtol > 0``, ``rtol >= RTOL``).
    maxiter : int
        The most iterations (at least 0).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        A tolerance or ``maxiter`` out of range, or ``f(a)`` and ``f(b)`` of the same sign.
    RuntimeError
        Not converged within ``maxiter`` iterations.

    Examples
    --------
    >>> brentq(lambda x: x - 1.0, 3.0, 5.0)
    Traceback (most recent call last):
    ...
    ValueError: brentq: f(a) = 2.0 and f(b) = 4.0 must have different signs (a = 3.0, b = 5.0)
    """
    if not xtol > 0:
        raise ValueError(f"brentq: xtol = {xtol!r} must be > 0")
    if not rtol >= RTOL:
        raise ValueError(f"brentq: rtol = {rtol!r} must be >= {RTOL!r}")
    if maxiter < 0:
        raise ValueError(f"brentq: maxiter = {maxiter!r} must be >= 0")
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError(f"brentq: f(a) = {fpre!r} and f(b) = {fcur!r} must have different "
                         f"signs (a = {xpre!r}, b = {xcur!r})")
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:                                   # interpolate (secant)
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:                                              # extrapolate (inverse quadratic)
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre, scur = scur, stry                        # a good short step
            else:
                spre = scur = sbis                             # bisect
        else:
            spre = scur = sbis                                 # bisect
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = float(f(xcur))
    raise RuntimeError(f"brentq: not converged in {maxiter} iterations (last x = {xcur!r})")
