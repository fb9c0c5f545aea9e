"""The compiled kernels of the paths: projection onto a segment table, the point at an arc
length, the smallest signed angle, and the layout of the table they read.

The table's columns are documented in :mod:`usvlos.paths` (its module docstring), which
builds the tables and re-exports every name of this module (``from usvlos.paths import
_point_at`` keeps working). The kernels ``_point_at``, ``_project_global`` and
``_project_window`` are ``numba.njit(cache=True)`` functions that take only arrays and
scalars and return tuples of scalars, so that other njit code (the simulation loop) can call
them. ``ssa`` is a plain numpy function that is also callable from njit code (through a numba
overload).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types as _nbtypes
from numba.extending import overload as _overload

__all__ = [
    "KIND", "S0", "LEN", "X0", "Y0", "X1", "Y1", "G0", "G1", "KAPPA",
    "CX", "CY", "RAD", "LAM", "TH0", "UX", "UY", "SG", "CG", "N_DEFINING", "NCOL", "LINE",
    "ARC", "ssa",
]


# ----------------------------------------------------------------------------
# Segment-table layout (used by the simulator: do not change)
# ----------------------------------------------------------------------------
KIND = 0
S0 = 1
LEN = 2
X0 = 3
Y0 = 4
X1 = 5
Y1 = 6
G0 = 7
G1 = 8
KAPPA = 9
CX = 10
CY = 11
RAD = 12
LAM = 13
TH0 = 14
N_DEFINING = 15
UX = 15
UY = 16
SG = 17
CG = 18
NCOL = 19

LINE = 0.0
ARC = 1.0

_TWO_PI = 2.0 * np.pi
# A tangent jump above this (rad) between two rows is a sharp corner: the tracking
# projection never moves back past it once it has reached it (see _project_window).
_CORNER_EPS = 1e-9


# ----------------------------------------------------------------------------
# ssa: smallest signed angle
# ----------------------------------------------------------------------------
def ssa(angle):
    """Smallest signed angle, ``ssa(a) = (a + pi) mod 2pi - pi`` in ``[-pi, pi)``.

    Works like a numpy ufunc on scalars and array-likes, and can also be called
    from ``numba.njit`` code (scalars and arrays), where it compiles to the same
    formula.  Rounding that would give exactly ``+pi`` is mapped to ``-pi`` so
    the result is always in ``[-pi, pi)``.  NaN stays NaN.

    Parameters
    ----------
    angle : float or array_like
        Angle(s) in radians.

    Returns
    -------
    float or numpy.ndarray
        Wrapped angle(s), a float for scalar input, else an array of the input
        shape.

    Examples
    --------
    >>> print(f"{ssa(3 * np.pi / 2):.4f}")
    -1.5708
    >>> print(f"{ssa(np.pi):.4f}")
    -3.1416
    >>> print(np.round(ssa([0.5, 7.0, -4.0]), 4))
    [0.5    0.7168 2.2832]
    """
    a = np.asarray(angle, dtype=np.float64)
    r = np.mod(a + np.pi, _TWO_PI) - np.pi
    r = np.where(r >= np.pi, -np.pi, r)
    if r.ndim == 0:
        return float(r)
    return r


@numba.njit(cache=True, inline="always")
def _ssa1(a):
    """Scalar ssa for njit code (the same numbers as :func:`ssa`).

    An angle already in ``[-pi, pi)`` skips the floating-point remainder (``np.mod`` of a
    value in ``[0, 2 pi)`` is that value, so the result is the same to the bit); the
    remainder is the slowest operation of a guidance update and most angles need none.
    """
    y = a + np.pi
    if y >= 0.0 and y < 2.0 * np.pi:
        r = y - np.pi
    else:
        r = np.mod(y, 2.0 * np.pi) - np.pi
    if r >= np.pi:
        r = -np.pi
    return r


@_overload(ssa)
def _ssa_overload(angle):
    if isinstance(angle, (_nbtypes.Float, _nbtypes.Integer)):
        def _impl(angle):
            return _ssa1(float(angle))
        return _impl
    if isinstance(angle, _nbtypes.Array):
        def _impl(angle):
            out = np.empty(angle.shape, dtype=np.float64)
            flat_in = angle.ravel()
            flat_out = out.reshape(-1)
            for k in range(flat_in.size):
                flat_out[k] = _ssa1(float(flat_in[k]))
            return out
        return _impl
    return None


# ----------------------------------------------------------------------------
# numba kernels
# ----------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _find_segment(segments, s_loc):
    """Index of the last row with ``S0 <= s_loc`` (binary search, clamped)."""
    n = segments.shape[0]
    lo = 0
    hi = n - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if segments[mid, S0] <= s_loc:
            lo = mid
        else:
            hi = mid - 1
    return lo


@numba.njit(cache=True, inline="always")
def _eval_segment(segments, i, t):
    """Position, tangent and curvature of row ``i`` at local arc length ``t``."""
    seglen = segments[i, LEN]
    if segments[i, KIND] == ARC:
        rad = segments[i, RAD]
        lam = segments[i, LAM]
        theta = segments[i, TH0] + lam * t / rad
        x = segments[i, CX] + rad * np.cos(theta)
        y = segments[i, CY] + rad * np.sin(theta)
        g = _ssa1(theta + lam * 0.5 * np.pi)
    else:
        frac = t / seglen
        x = segments[i, X0] + (segments[i, X1] - segments[i, X0]) * frac
        y = segments[i, Y0] + (segments[i, Y1] - segments[i, Y0]) * frac
        g0 = segments[i, G0]
        g = _ssa1(g0 + _ssa1(segments[i, G1] - g0) * frac)
    return x, y, g, segments[i, KAPPA]


@numba.njit(cache=True, inline="always")
def _segment_position(segments, i, t):
    """Position only of row ``i`` at local arc length ``t`` (same formulas as ``_eval_segment``)."""
    if segments[i, KIND] == ARC:
        rad = segments[i, RAD]
        theta = segments[i, TH0] + segments[i, LAM] * t / rad
        return segments[i, CX] + rad * np.cos(theta), segments[i, CY] + rad * np.sin(theta)
    frac = t / segments[i, LEN]
    return (segments[i, X0] + (segments[i, X1] - segments[i, X0]) * frac,
            segments[i, Y0] + (segments[i, Y1] - segments[i, Y0]) * frac)


@numba.njit(cache=True, inline="always")
def _closest_on_segment(segments, i, x, y, tlo, thi):
    """Closest local arc length in ``[tlo, thi]`` of row ``i`` and squared distance."""
    if segments[i, KIND] == ARC:
        rad = segments[i, RAD]
        lam = segments[i, LAM]
        dx = x - segments[i, CX]
        dy = y - segments[i, CY]
        if dx == 0.0 and dy == 0.0:
            t = tlo  # at the centre: every point is equidistant, take the smallest s
        else:
            phi = np.arctan2(dy, dx)
            u = np.mod(lam * (phi - segments[i, TH0]), 2.0 * np.pi)
            if u >= 2.0 * np.pi:
                u = 0.0
            t = rad * u
            if t < tlo or t > thi:
                # outside the admissible sub-interval: compare both ends
                xa, ya = _segment_position(segments, i, tlo)
                xb, yb = _segment_position(segments, i, thi)
                da = (x - xa) ** 2 + (y - ya) ** 2
                db = (x - xb) ** 2 + (y - yb) ** 2
                if db < da:
                    return thi, db
                return tlo, da
    else:
        ux = segments[i, UX]            # (X1 - X0) / LEN, made with the table
        uy = segments[i, UY]
        t = (x - segments[i, X0]) * ux + (y - segments[i, Y0]) * uy
        if t < tlo:
            t = tlo
        elif t > thi:
            t = thi
    xp, yp = _segment_position(segments, i, t)
    return t, (x - xp) ** 2 + (y - yp) ** 2


@numba.njit(cache=True, inline="always")
def _finish(segments, x, y, s, i, t):
    xp, yp, gp, kp = _eval_segment(segments, i, t)
    sg = segments[i, SG]                # sin and cos of a straight row's tangent, made with
    cg = segments[i, CG]                # the table (NaN: the tangent varies along the row)
    if sg != sg:
        sg = np.sin(gp)
        cg = np.cos(gp)
    ye = -(x - xp) * sg + (y - yp) * cg
    return s, xp, yp, gp, kp, ye, i


@numba.njit(cache=True)
def _point_at(segments, closed, length, s):
    """Point of the path at arc length ``s``.

    Closed paths wrap ``s`` modulo ``length``; open paths clamp it to
    ``[0, length]``.

    Returns
    -------
    (x_p, y_p, gamma_p, kappa, i)
        Position, tangent angle, signed curvature and the row index.
    """
    if closed:
        s_loc = np.mod(s, length)
        if s_loc >= length or s_loc < 0.0:
            s_loc = 0.0
    else:
        s_loc = s
        if s_loc < 0.0:
            s_loc = 0.0
        elif s_loc > length:
            s_loc = length
    i = _find_segment(segments, s_loc)
    t = s_loc - segments[i, S0]
    seglen = segments[i, LEN]
    if t < 0.0:
        t = 0.0
    elif t > seglen:
        t = seglen
    xp, yp, gp, kp = _eval_segment(segments, i, t)
    return xp, yp, gp, kp, i


@numba.njit(cache=True, inline="always")
def _better(n, closed, d2, s, i, best_d2, best_s, best_i):
    """Is the candidate (squared distance ``d2`` at arc length ``s`` on row ``i``) better than
    the best so far?

    The nearer point wins; at equal distance the smaller ``s`` wins (never a jump ahead,
    e.g. at a circle's centre); at the *same* point, the junction of two rows, the row that
    starts there wins over the row that ends there, so that a vessel past a sharp corner
    gets the outgoing leg's tangent (and its cross-track error) instead of the incoming
    leg's, along whose extension it would otherwise sail on.
    """
    if best_i < 0 or not best_d2 < np.inf:          # nothing yet
        return d2 < np.inf or best_i < 0
    tol = 1e-12 * (1.0 + best_d2)
    if d2 < best_d2 - tol:
        return True
    if d2 > best_d2 + tol:
        return False
    if abs(s - best_s) <= 1e-9 * (1.0 + abs(s)):
        # the row after best_i; on a closed path row 0 follows the last row
        return i == best_i + 1 or (closed and i == 0 and best_i == n - 1)
    return s < best_s


@numba.njit(cache=True)
def _project_global(segments, closed, length, x, y):
    """Closest point of the whole path to ``(x, y)`` (ties: see :func:`_better`).

    Returns
    -------
    (s, x_p, y_p, gamma_p, kappa, y_e, i)
        ``s`` in ``[0, length]`` (``[0, length)`` for closed paths).
    """
    n = segments.shape[0]
    best_d2 = np.inf
    best_s = 0.0
    best_i = 0
    best_t = 0.0
    for i in range(n):
        seglen = segments[i, LEN]
        t, d2 = _closest_on_segment(segments, i, x, y, 0.0, seglen)
        if t >= seglen:
            s = segments[i, S0] + seglen
            if i == n - 1:
                s = length
        else:
            s = segments[i, S0] + t
        if _better(n, closed, d2, s, i, best_d2, best_s, best_i):
            best_d2 = d2
            best_s = s
            best_i = i
            best_t = t
    if closed and best_s >= length:
        best_s = 0.0
        best_i = 0
        best_t = 0.0
    return _finish(segments, x, y, best_s, best_i, best_t)


@numba.njit(cache=True, inline="always")
def _window_candidate(segments, closed, i, x, y, a, b, gs, ge, best_d2, best_s, best_i, best_t):
    """Closest point of row ``i`` (global arc lengths ``[gs, ge]``) within the window
    ``[a, b]``; returns the better of it and the best so far (see :func:`_better`)."""
    lo = a if a > gs else gs
    hi = b if b < ge else ge
    if lo <= hi:
        t, d2 = _closest_on_segment(segments, i, x, y, lo - gs, hi - gs)
        if t <= lo - gs:
            s = lo
        elif t >= hi - gs:
            s = hi
        else:
            s = gs + t
        if _better(segments.shape[0], closed, d2, s, i, best_d2, best_s, best_i):
            return d2, s, i, t
    return best_d2, best_s, best_i, best_t


@numba.njit(cache=True, inline="always")
def _sharp_start(segments, closed, i):
    """Does row ``i`` start at a sharp corner (a tangent jump of more than
    ``_CORNER_EPS`` rad from the row before it)?"""
    n = segments.shape[0]
    if i == 0:
        if not closed or n == 1:
            return False
        j = n - 1
    else:
        j = i - 1
    return abs(_ssa1(segments[i, G0] - segments[j, G1])) > _CORNER_EPS


@numba.njit(cache=True)
def _project_window(segments, closed, length, x, y, s_prev, i_prev, back, ahead):
    """Closest point of the path with arc length in ``[s_prev - back, s_prev + ahead]``.

    Open paths clip the window (and ``s_prev``) to ``[0, length]``.  Closed paths
    keep ``s`` unwrapped (laps: ``s`` may exceed ``length`` or go below 0) and the
    window wraps; ``back`` and ``ahead`` are capped at ``length / 2`` each so a
    lap is never skipped or repeated.  Only the rows that overlap the window are
    visited, walking forwards and backwards from ``i_prev`` (a hint: if it does
    not contain ``s_prev`` it is found by binary search).  Ties: smallest ``s``.
    Sharp corners latch: when ``s_prev`` lies on a row that starts at a sharp corner
    (a tangent jump, :func:`_sharp_start`), the window starts at that corner, so a
    vessel that has reached the outgoing leg keeps it while it turns, whatever the
    corner angle (up to a full reversal); without the latch a vessel overshooting a
    corner of 150 deg or more falls back onto the incoming leg and circles for ever.

    Returns
    -------
    (s, x_p, y_p, gamma_p, kappa, y_e, i)
    """
    n = segments.shape[0]
    if back < 0.0:
        back = 0.0
    if ahead < 0.0:
        ahead = 0.0
    if closed:
        half = 0.5 * length
        if back > half:
            back = half
        if ahead > half:
            ahead = half
        lap = np.floor(s_prev / length)
        s_loc = s_prev - lap * length
        if s_loc >= length:
            s_loc -= length
            lap += 1.0
        if s_loc < 0.0:
            s_loc = 0.0
        a = s_prev - back
        b = s_prev + ahead
    else:
        sp = s_prev
        if sp < 0.0:
            sp = 0.0
        elif sp > length:
            sp = length
        lap = 0.0
        s_loc = sp
        a = sp - back
        if a < 0.0:
            a = 0.0
        b = sp + ahead
        if b > length:
            b = length
    i0 = i_prev
    if (i0 < 0 or i0 >= n or segments[i0, S0] > s_loc
            or segments[i0, S0] + segments[i0, LEN] < s_loc):
        i0 = _find_segment(segments, s_loc)
    # a sharp corner once passed is never passed back: the window starts at it (the
    # vessel that overshoots a corner turns onto the outgoing leg, whatever the angle)
    if _sharp_start(segments, closed, i0):
        corner = lap * length + segments[i0, S0]
        if a < corner:
            a = corner

    best_d2 = np.inf
    best_s = 0.0
    best_i = -1
    best_t = 0.0

    # forwards (including i0)
    i = i0
    k = lap
    while True:
        gs = k * length + segments[i, S0]
        if gs > b:
            break
        ge = gs + segments[i, LEN]
        if not closed and i == n - 1:
            ge = length
        best_d2, best_s, best_i, best_t = _window_candidate(
            segments, closed, i, x, y, a, b, gs, ge, best_d2, best_s, best_i, best_t)
        i += 1
        if i >= n:
            if not closed:
                break
            i = 0
            k += 1.0

    # backwards
    i = i0 - 1
    k = lap
    if i < 0:
        if closed:
            i = n - 1
            k -= 1.0
    while i >= 0:
        gs = k * length + segments[i, S0]
        ge = gs + segments[i, LEN]
        if ge < a:
            break
        best_d2, best_s, best_i, best_t = _window_candidate(
            segments, closed, i, x, y, a, b, gs, ge, best_d2, best_s, best_i, best_t)
        i -= 1
        if i < 0:
            if not closed:
                break
            i = n - 1
            k -= 1.0

    if best_i < 0:  # empty window or NaN input: fall back to the point at s_prev
        best_s = s_prev if closed else s_loc
        best_i = _find_segment(segments, s_loc)
        best_t = s_loc - segments[best_i, S0]
        if best_t < 0.0:
            best_t = 0.0
        elif best_t > segments[best_i, LEN]:
            best_t = segments[best_i, LEN]
    return _finish(segments, x, y, best_s, best_i, best_t)


@numba.njit(cache=True)
def _project_many(segments, closed, length, xs, ys, track, use_sprev, s_prev,
                  back, ahead):
    """Project a sequence of positions (see :meth:`Waypoints.project`)."""
    m = xs.shape[0]
    out_s = np.empty(m)
    out_x = np.empty(m)
    out_y = np.empty(m)
    out_g = np.empty(m)
    out_k = np.empty(m)
    out_e = np.empty(m)
    out_i = np.empty(m, dtype=np.int64)
    sp = s_prev
    ip = -1
    have = use_sprev
    for j in range(m):
        if track and have:
            r = _project_window(segments, closed, length, xs[j], ys[j], sp, ip,
                                back, ahead)
        else:
            r = _project_global(segments, closed, length, xs[j], ys[j])
        out_s[j] = r[0]
        out_x[j] = r[1]
        out_y[j] = r[2]
        out_g[j] = r[3]
        out_k[j] = r[4]
        out_e[j] = r[5]
        out_i[j] = r[6]
        sp = r[0]
        ip = r[6]
        have = True
    return out_s, out_x, out_y, out_g, out_k, out_e, out_i


@numba.njit(cache=True)
def _point_many(segments, closed, length, s):
    m = s.shape[0]
    ox = np.empty(m)
    oy = np.empty(m)
    og = np.empty(m)
    ok = np.empty(m)
    oi = np.empty(m, dtype=np.int64)
    for j in range(m):
        r = _point_at(segments, closed, length, s[j])
        ox[j] = r[0]
        oy[j] = r[1]
        og[j] = r[2]
        ok[j] = r[3]
        oi[j] = r[4]
    return ox, oy, og, ok, oi


@numba.njit(cache=True)
def _fill_derived(seg):
    """The derived columns ``UX, UY, SG, CG`` (:mod:`usvlos.paths` docstring), computed by the same
    operations as the kernels that read them (so that they give the same bits)."""
    for i in range(seg.shape[0]):
        seg[i, UX] = 0.0
        seg[i, UY] = 0.0
        seg[i, SG] = np.nan
        seg[i, CG] = np.nan
        if seg[i, KIND] == ARC:
            continue
        seglen = seg[i, LEN]
        seg[i, UX] = (seg[i, X1] - seg[i, X0]) / seglen
        seg[i, UY] = (seg[i, Y1] - seg[i, Y0]) / seglen
        if seg[i, G1] == seg[i, G0]:
            g = _ssa1(seg[i, G0] + 0.0)    # _eval_segment's tangent anywhere on the row
            seg[i, SG] = np.sin(g)
            seg[i, CG] = np.cos(g)
