"""Paths for line-of-sight path following: lines, circles, filleted waypoints, sampled curves.

Every path compiles to a float64 *segment table* that numba kernels use in the
simulator's hot loop, plus a ``closed`` flag and the total arc ``length``.

Conventions (see ``docs/theory.md`` section 1)
-----------------------------------------------
* NED, horizontal plane: ``x`` north, ``y`` east.  The path-tangential angle
  ``gamma_p = atan2(dy/ds, dx/ds)`` is measured from north towards east.
* ``ssa(a) = (a + pi) mod 2pi - pi`` wraps angles to ``[-pi, pi)``.
* Cross-track error ``y_e = -(x - x_p) sin(gamma_p) + (y - y_p) cos(gamma_p)``;
  ``y_e > 0`` means the vessel is to starboard (right) of the path.
* Signed curvature ``kappa = d gamma_p / ds``; ``kappa > 0`` for a starboard
  (clockwise seen from above) turn.  A clockwise circle has increasing azimuth,
  tangent ``azimuth + pi/2``, centre on the starboard side and ``kappa = +1/R``.

Segment table
-------------
``segments`` has shape ``(nseg, NCOL)`` with ``NCOL = 19`` columns: the fifteen
that define a row, ``KIND, S0, LEN, X0, Y0, X1, Y1, G0, G1, KAPPA, CX, CY, RAD, LAM,
TH0`` (``N_DEFINING``), then four derived from them once when the table is made, so that
the projection does not recompute them at every guidance update: ``UX, UY`` the unit
chord ``((X1 - X0) / LEN, (Y1 - Y0) / LEN)`` of a LINE row, and ``SG, CG`` the sine and
cosine of the tangent of a LINE row whose tangent is constant (``G0 == G1``; NaN
otherwise, and 0 / NaN on ARC rows). They are the same numbers, to the bit, as the
kernels' own formulas.

* ``LINE`` rows (``KIND == 0.0``): chord ``(X0, Y0) -> (X1, Y1)`` of length
  ``LEN`` starting at arc length ``S0``; tangent ``G0`` at the start and
  ``G1`` at the end, interpolated linearly in ``s`` with ``ssa(G1 - G0)``;
  constant ``KAPPA``.  A plain straight line has ``G0 == G1`` and ``KAPPA == 0``.
* ``ARC`` rows (``KIND == 1.0``): centre ``(CX, CY)``, radius ``RAD``,
  ``LAM = +1`` clockwise / ``-1`` counter-clockwise, ``TH0`` the azimuth of the
  start point seen from the centre, ``LEN = RAD * |sweep|``, ``KAPPA = LAM / RAD``.
  At local arc length ``t``: ``theta = TH0 + LAM t / RAD``, position
  ``centre + RAD (cos theta, sin theta)``, tangent ``theta + LAM pi / 2``.

Rows are contiguous (``S0[i+1] = S0[i] + LEN[i]``, ``S0[0] = 0``) and
``length = S0[-1] + LEN[-1]``.  Closed paths wrap: their arc length is unbounded
(laps) and the local position is ``s mod length``.

The compiled kernels that read the table (``_point_at``, ``_project_global``,
``_project_window``, ``_ssa1``, ...) live in ``usvlos._path_kernels`` and are
re-exported here; this module holds the path classes, which build the tables.  ``ssa`` is a
plain numpy function that is also callable from njit code (through a numba overload).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from usvlos._lazy import pandas as pd
from usvlos._path_kernels import (  # noqa: F401  (re-exported: the loop imports the kernels from here)
    _CORNER_EPS,
    _TWO_PI,
    ARC,
    CG,
    CX,
    CY,
    G0,
    G1,
    KAPPA,
    KIND,
    LAM,
    LEN,
    LINE,
    N_DEFINING,
    NCOL,
    RAD,
    S0,
    SG,
    TH0,
    UX,
    UY,
    X0,
    X1,
    Y0,
    Y1,
    _better,
    _closest_on_segment,
    _eval_segment,
    _fill_derived,
    _find_segment,
    _finish,
    _point_at,
    _point_many,
    _project_global,
    _project_many,
    _project_window,
    _segment_position,
    _sharp_start,
    _ssa1,
    _window_candidate,
    ssa,
)
from usvlos._validate import as_real_array

__all__ = [
    "KIND", "S0", "LEN", "X0", "Y0", "X1", "Y1", "G0", "G1", "KAPPA",
    "CX", "CY", "RAD", "LAM", "TH0", "UX", "UY", "SG", "CG", "N_DEFINING", "NCOL", "LINE",
    "ARC",
    "ssa",
    "Projection", "PathPoint",
    "Line", "Circle", "Waypoints", "SampledCurve", "HermitePath", "chord_rows", "makima_slopes",
    "lawnmower", "project", "MIN_LENGTH",
]

# Heading changes below this (rad) are treated as numerical noise (collinear).
_ANGLE_EPS = 1e-12
# Heading changes within this of pi (rad) are treated as reversals (cusps).
_REVERSAL_EPS = 1e-9
#: Shortest leg, chord, line or radius accepted (m): two points closer than this are one
#: point (a 1e-12 m path is a mistake, and its tangent is rounding noise).
MIN_LENGTH = 1e-6
# Most samples that ``sample(ds)`` returns (160 MB of table), so that a typo in ds is an
# error, not a memory exhaustion.
_MAX_SAMPLES = 4_000_000
# Relative tolerance for "the fillets exactly use up the leg".
_FIT_RTOL = 1e-9


# ----------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------
def _finite_float(name, value, *, positive=False, nonnegative=False):
    if isinstance(value, (bool, np.bool_, str, bytes)) or np.ndim(value) != 0:
        raise ValueError(f"{name}={value!r} is not a number; a finite float is required")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a number; a finite float is required") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}={value!r} is not finite; a finite float is required")
    if positive and not v > 0.0:
        raise ValueError(f"{name}={value!r} must be > 0")
    if nonnegative and not v >= 0.0:
        raise ValueError(f"{name}={value!r} must be >= 0")
    return v


def _point2(name, value):
    try:
        a = as_real_array(name, value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a point; an (x, y) pair of finite floats is required") from None
    if a.shape != (2,):
        raise ValueError(f"{name}={value!r} has shape {a.shape}; an (x, y) pair is required")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}={value!r} contains NaN or inf; finite coordinates are required")
    return (float(a[0]), float(a[1]))


def _pt(p):
    """A point as a tuple of Python floats (for messages)."""
    return (float(p[0]), float(p[1]))


def _points_array(name, value, *, min_points=2):
    try:
        a = np.array(as_real_array(name, value), dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} is not numeric; an (n, 2) array of finite floats is required") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} has shape {a.shape}; an (n, 2) array of points is required")
    if a.shape[0] < min_points:
        raise ValueError(f"{name} has {a.shape[0]} point(s); at least {min_points} distinct points are required")
    bad = ~np.isfinite(a)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"{name}[{r}, {c}]={float(a[r, c])!r} is not finite; all coordinates must be finite")
    if np.all(a == a[0]):
        raise ValueError(f"{name} has fewer than two distinct points (all equal to {_pt(a[0])}); "
                         "at least two are required")
    dup = np.flatnonzero(np.all(a[1:] == a[:-1], axis=1))
    if dup.size:
        j = int(dup[0]) + 1
        raise ValueError(f"{name}[{j}]={_pt(a[j])} duplicates {name}[{j - 1}]; consecutive points must be distinct")
    gap = np.hypot(*np.diff(a, axis=0).T)
    short = np.flatnonzero(gap < MIN_LENGTH)
    if short.size:
        j = int(short[0]) + 1
        raise ValueError(f"{name}[{j}]={_pt(a[j])} is {gap[j - 1]:.3g} m from {name}[{j - 1}]; consecutive "
                         f"points must be at least MIN_LENGTH = {MIN_LENGTH:g} m apart")
    a.flags.writeable = False
    return a


def _finalize(rows):
    """Stack rows, fill S0 contiguously and the derived columns; return (segments, length)."""
    seg = np.array(rows, dtype=np.float64).reshape(-1, NCOL)
    s = 0.0
    for r in range(seg.shape[0]):
        seg[r, S0] = s
        s = s + seg[r, LEN]
    _fill_derived(seg)
    seg.flags.writeable = False
    return seg, float(s)


def _line_row(x0, y0, x1, y1):
    r = np.zeros(NCOL)
    r[KIND] = LINE
    r[X0], r[Y0], r[X1], r[Y1] = x0, y0, x1, y1
    r[LEN] = math.hypot(x1 - x0, y1 - y0)
    g = math.atan2(y1 - y0, x1 - x0)
    r[G0] = g
    r[G1] = g
    return r


def _arc_row(cx, cy, rad, lam, th0, sweep):
    """ARC row from centre, radius, direction, start azimuth and |sweep|."""
    r = np.zeros(NCOL)
    r[KIND] = ARC
    r[CX], r[CY], r[RAD], r[LAM], r[TH0] = cx, cy, rad, lam, th0
    r[LEN] = rad * sweep
    th1 = th0 + lam * sweep
    r[X0] = cx + rad * math.cos(th0)
    r[Y0] = cy + rad * math.sin(th0)
    r[X1] = cx + rad * math.cos(th1)
    r[Y1] = cy + rad * math.sin(th1)
    r[G0] = ssa(th0 + lam * 0.5 * np.pi)
    r[G1] = ssa(th1 + lam * 0.5 * np.pi)
    r[KAPPA] = lam / rad
    return r


def chord_rows(starts, ends, g_start, g_end):
    """The segment table of a curve given as chords with their end tangents.

    Each chord ``starts[i] -> ends[i]`` becomes a LINE row whose tangent runs from
    ``g_start[i]`` to ``g_end[i]`` (interpolated linearly in arc length) and whose constant
    curvature is the chord curvature ``kappa_i = 2 sin(dgamma / 2) / |chord|``,
    ``dgamma = ssa(g_end[i] - g_start[i])`` (0 when ``|dgamma| < 1e-12`` rad): the mean
    curvature over the chord, exact for a circular arc. This is how
    :class:`SampledCurve` and :class:`HermitePath` build their tables; a new sampled
    path type calls it with its own samples and tangents.

    Parameters
    ----------
    starts, ends : array_like, shape (m, 2)
        Start and end points of the chords (NED, m); ``ends[i]`` is normally ``starts[i + 1]``.
    g_start, g_end : array_like, shape (m,)
        Path-tangential angle at the start and at the end of each chord (rad).

    Returns
    -------
    segments : numpy.ndarray, shape (m, NCOL)
        The read-only segment table (see the module docstring).
    length : float
        Total arc length (m): the sum of the chord lengths.

    Examples
    --------
    >>> th = np.linspace(0.0, np.pi / 2, 31)           # a quarter of a 10 m circle
    >>> pts = np.c_[10 * np.cos(th), 10 * np.sin(th)]
    >>> tangent = th + np.pi / 2                          # clockwise: azimuth + 90 deg
    >>> seg, length = chord_rows(pts[:-1], pts[1:], tangent[:-1], tangent[1:])
    >>> print(f"{seg[:, KAPPA].min():.6f} {seg[:, KAPPA].max():.6f} {length:.4f}")
    0.100000 0.100000 15.7062
    """
    starts = np.asarray(starts, dtype=np.float64)
    nxt = np.asarray(ends, dtype=np.float64)
    m = starts.shape[0]
    if starts.shape != (m, 2) or nxt.shape != (m, 2) or m == 0:
        raise ValueError(f"starts and ends must both have shape (m, 2) with m >= 1; they have "
                         f"{starts.shape} and {nxt.shape}")
    d = nxt - starts
    c = np.hypot(d[:, 0], d[:, 1])
    short = np.flatnonzero(~(c >= MIN_LENGTH))
    if short.size:
        j = int(short[0])
        raise ValueError(f"chord {j} is {c[j]:.3g} m long; chords must be at least MIN_LENGTH = "
                         f"{MIN_LENGTH:g} m")
    g = ssa(np.asarray(g_start, dtype=np.float64))
    g_end = ssa(np.asarray(g_end, dtype=np.float64))
    if g.shape != (m,) or g_end.shape != (m,):
        raise ValueError(f"g_start and g_end must have shape ({m},); they have {g.shape} and "
                         f"{g_end.shape}")
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(g_end))):
        raise ValueError("g_start and g_end must be finite angles (rad)")
    dg = ssa(g_end - g)
    dg = np.where(np.abs(dg) < _ANGLE_EPS, 0.0, dg)
    kappa = 2.0 * np.sin(dg / 2.0) / c
    seg = np.zeros((m, NCOL))
    seg[:, KIND] = LINE
    seg[:, LEN] = c
    seg[:, X0] = starts[:, 0]
    seg[:, Y0] = starts[:, 1]
    seg[:, X1] = nxt[:, 0]
    seg[:, Y1] = nxt[:, 1]
    seg[:, G0] = g
    seg[:, G1] = np.where(dg == 0.0, g, g_end)
    seg[:, KAPPA] = kappa
    return _finalize(seg)


def _as_xy(name, value):
    if np.size(value) == 0 and isinstance(value, (list, tuple, np.ndarray)):
        return np.asarray(value, dtype=np.float64)          # an empty batch: empty results
    try:
        a = as_real_array(name, value)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}={value!r} is not numeric: {e}") from None
    return a


# ----------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Projection:
    """Result of projecting positions onto a path.

    All fields have the shape of the (broadcast) input positions; for scalar
    input they are numpy scalars.

    Attributes
    ----------
    x_p, y_p : numpy.ndarray
        Closest path point (NED, m).
    s : numpy.ndarray
        Its arc length (m).  Unwrapped (laps) for closed paths when tracking.
    gamma_p : numpy.ndarray
        Path-tangential angle at the closest point (rad, in ``[-pi, pi)``).
    kappa : numpy.ndarray
        Signed curvature there (1/m, > 0 for a starboard turn).
    y_e : numpy.ndarray
        Cross-track error (m, > 0 to starboard of the path).
    end : numpy.ndarray of bool
        ``s >= length`` for open paths; always False for closed paths.
    segment : numpy.ndarray of int
        Row index of the segment table.

    Examples
    --------
    >>> p = Line((0.0, 0.0), (10.0, 0.0)).project(4.0, 2.0)
    >>> print(f"{p.s:.3f} {p.y_e:.3f} {bool(p.end)}")
    4.000 2.000 False
    """

    x_p: np.ndarray
    y_p: np.ndarray
    s: np.ndarray
    gamma_p: np.ndarray
    kappa: np.ndarray
    y_e: np.ndarray
    end: np.ndarray
    segment: np.ndarray

    def __post_init__(self):
        shapes = {name: np.shape(getattr(self, name)) for name in
                  ("x_p", "y_p", "s", "gamma_p", "kappa", "y_e", "end", "segment")}
        if len(set(shapes.values())) != 1:
            raise ValueError(f"Projection fields must share one shape; got {shapes}")


class PathPoint(NamedTuple):
    """A point of a path: ``(x, y, gamma, kappa, segment)``, like ``_point_at``.

    Examples
    --------
    >>> x, y, gamma, kappa, i = Line((0.0, 0.0), (0.0, 10.0)).point_at(2.5)
    >>> print(f"{x:.3f} {y:.3f} {gamma:.4f} {kappa:.3f} {i}")
    0.000 2.500 1.5708 0.000 0
    """

    x: object
    y: object
    gamma: object
    kappa: object
    segment: object


# ----------------------------------------------------------------------------
# common path behaviour
# ----------------------------------------------------------------------------
class _PathBase:
    """Methods shared by all paths; subclasses set ``segments``, ``closed``, ``length``."""

    @property
    def nseg(self) -> int:
        """Number of rows of the segment table."""
        return int(self.segments.shape[0])

    @property
    def max_curvature(self) -> float:
        """Largest ``|kappa|`` over the path (1/m); 0 for straight paths."""
        return float(np.max(np.abs(self.segments[:, KAPPA])))

    def arc_curvatures(self) -> np.ndarray:
        """Distinct signed curvatures of the ARC rows and curved (``kappa != 0``) LINE rows.

        Values equal to within a relative 1e-6 count as one (sampled curves
        carry rounding noise in their chord curvatures).  Sorted ascending;
        empty for straight paths.
        """
        seg = self.segments
        mask = (seg[:, KIND] == ARC) | (seg[:, KAPPA] != 0.0)
        k = np.sort(seg[mask, KAPPA])
        if k.size == 0:
            return k.copy()
        keep = [k[0]]
        for v in k[1:]:
            if abs(v - keep[-1]) > 1e-6 * max(abs(v), abs(keep[-1])):
                keep.append(v)
        return np.array(keep)

    def point_at(self, s) -> PathPoint:
        """Position, tangent angle, curvature and row index at arc length ``s``.

        Parameters
        ----------
        s : float or array_like
            Arc length(s) in m: in ``[0, length]`` for open paths, any finite
            value for closed paths (wrapped modulo ``length``).

        Returns
        -------
        PathPoint
            ``(x, y, gamma, kappa, segment)``, floats for scalar ``s``, else arrays.
        """
        sa = _as_xy("s", s)
        if not np.all(np.isfinite(sa)):
            raise ValueError(f"s={s!r} contains NaN or inf; finite arc lengths are required")
        if not self.closed:
            if np.any(sa < 0.0) or np.any(sa > self.length):
                bad = float(sa[(sa < 0.0) | (sa > self.length)].ravel()[0])
                raise ValueError(f"s={bad!r} is outside the open path; allowed is [0, {self.length!r}]")
        flat = np.ascontiguousarray(sa.ravel())
        x, y, g, k, i = _point_many(self.segments, bool(self.closed), float(self.length), flat)
        if sa.ndim == 0:
            return PathPoint(float(x[0]), float(y[0]), float(g[0]), float(k[0]), int(i[0]))
        shp = sa.shape
        return PathPoint(x.reshape(shp), y.reshape(shp), g.reshape(shp), k.reshape(shp), i.reshape(shp))

    def sample(self, ds: float) -> pd.DataFrame:
        """Sample the path every ``ds`` metres of arc length.

        Parameters
        ----------
        ds : float
            Spacing in arc length (m), > 0.

        Returns
        -------
        pandas.DataFrame
            Columns ``s, x, y, gamma, kappa``.  ``s = 0, ds, 2 ds, ...``; open
            paths end with ``s = length`` (the last step may be shorter), closed
            paths stop before ``length`` (which is ``s = 0`` again).
        """
        ds = _finite_float("ds", ds, positive=True)
        L = self.length
        if L / ds > _MAX_SAMPLES:
            raise ValueError(f"ds={ds!r} m gives {L / ds:.3g} samples of the {L:.6g} m path; at most "
                             f"{_MAX_SAMPLES:,} are allowed (ds >= {L / _MAX_SAMPLES:.3g} m)")
        n = int(math.floor(L / ds * (1.0 + 1e-12)))
        s = ds * np.arange(n + 1, dtype=np.float64)
        if self.closed:
            s = s[s < L * (1.0 - 1e-12)]
        else:
            s = s[s <= L]
            if L - s[-1] > 1e-9 * max(L, 1.0):
                s = np.append(s, L)
            else:
                s[-1] = L
        x, y, g, k, _ = _point_many(self.segments, bool(self.closed), float(L), s)
        return pd.DataFrame({"s": s, "x": x, "y": y, "gamma": g, "kappa": k})

    def project(self, x, y, *, s_prev=None, track=True, back=5.0, ahead=5.0) -> Projection:
        """Closest path point(s) to position(s) ``(x, y)``.

        Parameters
        ----------
        x, y : float or array_like
            Vessel position(s) (NED, m); broadcast together.  With ``track=True``
            they are a time sequence of one vessel (in C order).
        s_prev : float, optional
            Arc length of the previous projection.  Only with ``track=True``: the
            first position is then projected in the window around ``s_prev``
            instead of over the whole path.  Must lie in ``[0, length]`` for open
            paths.
        track : bool
            True (default): follow the vessel's progress, each position after the
            first is projected in the window ``[s - back, s + ahead]`` around the
            previous result (``_project_window``), so the projection never jumps
            to another leg.  False: every position is projected over the whole
            path (``_project_global``).
        back, ahead : float
            Window behind and ahead of the previous arc length (m, >= 0).

        Returns
        -------
        Projection
        """
        xa = _as_xy("x", x)
        ya = _as_xy("y", y)
        try:
            xb, yb = np.broadcast_arrays(xa, ya)
        except ValueError:
            raise ValueError(f"x with shape {xa.shape} and y with shape {ya.shape} do not broadcast") from None
        for name, arr in (("x", xb), ("y", yb)):
            if not np.all(np.isfinite(arr)):
                bad = float(arr[~np.isfinite(arr)].ravel()[0])
                raise ValueError(f"{name} contains {bad!r}; finite positions are required")
        back = _finite_float("back", back, nonnegative=True)
        ahead = _finite_float("ahead", ahead, nonnegative=True)
        if not isinstance(track, (bool, np.bool_)):
            raise ValueError(f"track={track!r} must be a bool")
        use_sprev = s_prev is not None
        sp = 0.0
        if use_sprev:
            if not track:
                raise ValueError(f"s_prev={s_prev!r} is only used with track=True; "
                                 "with track=False every point is projected over the whole path")
            sp = _finite_float("s_prev", s_prev)
            if not self.closed and not (0.0 <= sp <= self.length):
                raise ValueError(f"s_prev={s_prev!r} is outside the open path; allowed is [0, {self.length!r}]")
        shp = xb.shape
        xs = np.ascontiguousarray(xb.ravel())
        ys = np.ascontiguousarray(yb.ravel())
        s, xp, yp, g, k, ye, i = _project_many(self.segments, bool(self.closed), float(self.length),
                                               xs, ys, bool(track), use_sprev, sp, back, ahead)
        if self.closed:
            end = np.zeros(s.shape, dtype=bool)
        else:
            end = s >= self.length

        def _r(a):
            a = a.reshape(shp)
            return a[()] if a.ndim == 0 else a

        return Projection(x_p=_r(xp), y_p=_r(yp), s=_r(s), gamma_p=_r(g), kappa=_r(k),
                          y_e=_r(ye), end=_r(end), segment=_r(i))


# ----------------------------------------------------------------------------
# concrete paths
# ----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False, repr=False)
class Line(_PathBase):
    """Straight line from ``start`` to ``end`` (one LINE row, ``kappa = 0``).

    Parameters
    ----------
    start, end : (float, float)
        Distinct end points (NED, m).

    Attributes
    ----------
    segments : numpy.ndarray
        Segment table, shape ``(1, NCOL)`` (read-only).
    closed : bool
        Always False.
    length : float
        ``|end - start|`` (m).

    Examples
    --------
    >>> line = Line((0.0, 0.0), (30.0, 40.0))
    >>> print(f"{line.length:.3f}")
    50.000
    >>> p = line.project(0.0, 10.0)          # to the east of a north-east line
    >>> print(f"{p.s:.3f} {p.y_e:.3f}")
    8.000 6.000
    >>> print(f"{Line.from_heading((0.0, 0.0), np.pi / 2, 5.0).end[1]:.3f}")
    5.000
    """

    start: tuple
    end: tuple
    segments: np.ndarray = field(init=False)
    closed: bool = field(init=False)
    length: float = field(init=False)

    def __post_init__(self):
        st = _point2("start", self.start)
        en = _point2("end", self.end)
        if st == en:
            raise ValueError(f"start={st} and end={en} are equal; a line needs two distinct points")
        if math.hypot(en[0] - st[0], en[1] - st[1]) < MIN_LENGTH:
            raise ValueError(f"start={st} and end={en} are less than MIN_LENGTH = {MIN_LENGTH:g} m apart; "
                             "a line needs two distinct points")
        seg, length = _finalize([_line_row(st[0], st[1], en[0], en[1])])
        object.__setattr__(self, "start", st)
        object.__setattr__(self, "end", en)
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "closed", False)
        object.__setattr__(self, "length", length)

    @classmethod
    def from_heading(cls, start, heading, length) -> Line:
        """Line from ``start`` along ``heading`` (rad from north towards east) of ``length`` m (> 0)."""
        st = _point2("start", start)
        h = _finite_float("heading", heading)
        L = _finite_float("length", length, positive=True)
        return cls(st, (st[0] + L * math.cos(h), st[1] + L * math.sin(h)))

    def __repr__(self):
        return f"Line(start={self.start!r}, end={self.end!r}, length={self.length:.6g})"


@dataclass(frozen=True, eq=False, repr=False)
class Circle(_PathBase):
    """Closed circle (one ARC row sweeping 2 pi).

    Parameters
    ----------
    center : (float, float)
        Centre (NED, m).
    radius : float
        Radius (m), > 0.
    clockwise : bool
        True (default): clockwise seen from above in NED (azimuth increasing,
        starboard turn, ``kappa = +1/radius``); False: counter-clockwise
        (``kappa = -1/radius``).
    start_angle : float
        Azimuth of ``s = 0`` seen from the centre (rad, from north towards east).

    Examples
    --------
    >>> c = Circle(center=(0.0, 0.0), radius=10.0, clockwise=True)
    >>> x, y, gamma, kappa, i = c.point_at(0.0)
    >>> print(f"{x:.3f} {y:.3f} {gamma:.4f} {kappa:.3f}")
    10.000 0.000 1.5708 0.100
    >>> p = c.project(12.0, 0.0)             # outside a clockwise circle = port side
    >>> print(f"{p.y_e:.3f}")
    -2.000
    """

    center: tuple
    radius: float
    clockwise: bool = True
    start_angle: float = 0.0
    segments: np.ndarray = field(init=False)
    closed: bool = field(init=False)
    length: float = field(init=False)

    def __post_init__(self):
        c = _point2("center", self.center)
        r = _finite_float("radius", self.radius, positive=True)
        if r < MIN_LENGTH:
            raise ValueError(f"radius={self.radius!r} is below MIN_LENGTH = {MIN_LENGTH:g} m")
        if not isinstance(self.clockwise, (bool, np.bool_)):
            raise ValueError(f"clockwise={self.clockwise!r} must be a bool")
        a0 = _finite_float("start_angle", self.start_angle)
        lam = 1.0 if self.clockwise else -1.0
        seg, length = _finalize([_arc_row(c[0], c[1], r, lam, a0, _TWO_PI)])
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", r)
        object.__setattr__(self, "clockwise", bool(self.clockwise))
        object.__setattr__(self, "start_angle", a0)
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "closed", True)
        object.__setattr__(self, "length", length)

    def __repr__(self):
        return (f"Circle(center={self.center!r}, radius={self.radius!r}, "
                f"clockwise={self.clockwise!r}, start_angle={self.start_angle!r})")


@dataclass(frozen=True, eq=False, repr=False)
class Waypoints(_PathBase):
    """Open polyline through waypoints, optionally with tangent circular fillets.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Waypoints (NED, m), ``n >= 2``, consecutive points at least
        :data:`MIN_LENGTH` apart.  Kept on the
        object (as a read-only float array).
    turn_radius : float, optional
        None (default): straight LINE legs with sharp corners (``kappa = 0``).
        Any corner angle up to a full reversal can be followed: the tracking
        projection latches a sharp corner once reached (see ``_project_window``),
        so a vessel that overshoots it turns onto the outgoing leg.
        A radius ``R > 0``: each interior corner with turning angle
        ``theta = ssa(h_out - h_in)`` (``0 < |theta| < pi``) is replaced by a
        tangent arc of radius ``R`` starting and ending ``R tan(|theta|/2)`` from
        the corner; it turns to starboard (``LAM = +1``, ``kappa = +1/R``) for
        ``theta > 0``.  Collinear corners get no fillet.  When two fillets turning
        the same way use up a leg exactly, they merge into one ARC row.

    Raises
    ------
    ValueError
        Bad points; ``turn_radius <= 0``; a reversal corner (``|theta| = pi``)
        with a fillet; fillets that do not fit on a leg (the message names the
        waypoint and the largest radius that fits there).

    Examples
    --------
    >>> wp = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)
    >>> print(f"{wp.length:.3f} {200 - 20 + 5 * np.pi:.3f}")
    195.708 195.708
    >>> print(wp.nseg, f"{wp.max_curvature:.3f}")
    3 0.100
    """

    points: np.ndarray
    turn_radius: float | None = None
    segments: np.ndarray = field(init=False)
    closed: bool = field(init=False)
    length: float = field(init=False)

    def __post_init__(self):
        pts = _points_array("points", self.points)
        R = None
        if self.turn_radius is not None:
            R = _finite_float("turn_radius", self.turn_radius, positive=True)
        rows = _waypoint_rows(pts, R, self.turn_radius)
        seg, length = _finalize(rows)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "turn_radius", R)
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "closed", False)
        object.__setattr__(self, "length", length)

    def __repr__(self):
        return (f"Waypoints(n_points={self.points.shape[0]}, turn_radius={self.turn_radius!r}, "
                f"nseg={self.nseg}, length={self.length:.6g})")


def _waypoint_rows(pts, R, R_given=None):
    n = pts.shape[0]
    d = np.diff(pts, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    L = np.hypot(d[:, 0], d[:, 1])
    if R is None:
        return [_line_row(pts[j, 0], pts[j, 1], pts[j + 1, 0], pts[j + 1, 1]) for j in range(n - 1)]

    theta = np.zeros(n)          # turning angle at each waypoint (0 at the ends)
    for j in range(1, n - 1):
        th = ssa(h[j] - h[j - 1])
        if abs(th) >= np.pi - _REVERSAL_EPS:
            raise ValueError(
                f"turn_radius={R_given!r} cannot be used at waypoint {j} {_pt(pts[j])}: the path reverses "
                f"there (heading change {np.degrees(th):.6g} deg); a fillet needs |heading change| < 180 deg "
                "(remove the reversal or use turn_radius=None)")
        if abs(th) >= _ANGLE_EPS:
            theta[j] = th
    tanh = np.tan(np.abs(theta) / 2.0)
    T = R * tanh
    for j in range(n - 1):
        need = T[j] + T[j + 1]
        if need > L[j] * (1.0 + _FIT_RTOL):
            w = j + 1 if T[j + 1] >= T[j] else j
            r_fit = L[j] / (tanh[j] + tanh[j + 1])
            raise ValueError(
                f"turn_radius={R_given!r} does not fit at waypoint {w}: the leg from waypoint {j} to {j + 1} "
                f"is {L[j]:.6g} m long but its fillets need {need:.6g} m; at most {r_fit:.6g} m fits "
                "between legs")

    rows = []
    for j in range(n - 1):
        u = d[j] / L[j]
        a = pts[j] + T[j] * u
        b = pts[j + 1] - T[j + 1] * u
        if L[j] - T[j] - T[j + 1] > _FIT_RTOL * L[j]:
            rows.append(_line_row(a[0], a[1], b[0], b[1]))
        k = j + 1
        if k < n - 1 and theta[k] != 0.0:
            lam = 1.0 if theta[k] > 0 else -1.0
            hin = h[k - 1]
            # centre on the turning side of the incoming leg, R from the tangent point
            cx = b[0] + lam * R * (-math.sin(hin))
            cy = b[1] + lam * R * math.cos(hin)
            th0 = ssa(hin - lam * 0.5 * np.pi)
            arc = _arc_row(cx, cy, R, lam, th0, abs(theta[k]))
            prev = rows[-1] if rows else None
            if (prev is not None and prev[KIND] == ARC and prev[LAM] == lam
                    and math.hypot(prev[CX] - cx, prev[CY] - cy) <= 1e-9 * max(1.0, R)
                    and prev[LEN] + arc[LEN] <= _TWO_PI * R * (1.0 + 1e-12)):
                rows[-1] = _arc_row(prev[CX], prev[CY], R, lam, prev[TH0],
                                    (prev[LEN] + arc[LEN]) / R)
            else:
                rows.append(arc)
    return rows


def lawnmower(width, height, spacing, turn_radius, origin=(0.0, 0.0), heading=0.0,
              first_turn="starboard") -> Waypoints:
    """Boustrophedon (lawnmower) coverage path of a ``width`` x ``height`` rectangle.

    The first leg starts at ``origin`` and runs ``height`` m along ``heading``;
    each following leg is ``spacing`` m further across (to starboard of the first
    leg for ``first_turn="starboard"``, to port for ``"port"``) and runs the
    other way.  Legs lie at cross offsets ``0, spacing, ..., k spacing`` with
    ``k = floor(width / spacing)`` (so the last leg is on the far edge when
    ``width`` is a multiple of ``spacing``).  Turns are tangent fillets of
    ``turn_radius``; with ``turn_radius = spacing / 2`` each U-turn is one
    180-degree ARC row (no zero-length cross leg).

    Parameters
    ----------
    width : float
        Extent across the legs (m), >= 0.
    height : float
        Leg length (m), > 0.
    spacing : float
        Distance between neighbouring legs (m), > 0.
    turn_radius : float or None
        Fillet radius (m), ``0 < 2 turn_radius <= spacing`` and
        ``2 turn_radius <= height``; None for sharp corners.
    origin : (float, float)
        Start of the first leg (NED, m).
    heading : float
        Direction of the first leg (rad from north towards east).
    first_turn : {"starboard", "port"}
        Direction of the first U-turn.

    Returns
    -------
    Waypoints

    Examples
    --------
    Lenes (2019): 5 m swath and 1.5 m turns.

    >>> lm = lawnmower(10.0, 50.0, 5.0, 1.5)
    >>> print(lm.points.tolist())
    [[0.0, 0.0], [50.0, 0.0], [50.0, 5.0], [0.0, 5.0], [0.0, 10.0], [50.0, 10.0]]
    >>> print(f"{lm.length:.3f} {3 * 50 + 2 * 5 - 4 * 2 * 1.5 + 4 * 1.5 * np.pi / 2:.3f}")
    157.425 157.425
    >>> semi = lawnmower(10.0, 50.0, 5.0, 2.5)   # semicircular U-turns
    >>> print(semi.nseg, f"{semi.segments[1, LEN]:.4f}")
    5 7.8540
    """
    width = _finite_float("width", width, nonnegative=True)
    height = _finite_float("height", height, positive=True)
    spacing = _finite_float("spacing", spacing, positive=True)
    origin = _point2("origin", origin)
    heading = _finite_float("heading", heading)
    if first_turn not in ("starboard", "port"):
        raise ValueError(f"first_turn={first_turn!r} is not allowed; use 'starboard' or 'port'")
    if turn_radius is not None:
        R = _finite_float("turn_radius", turn_radius, positive=True)
        if 2.0 * R > spacing:
            raise ValueError(f"turn_radius={turn_radius!r} does not fit between legs spacing={spacing!r} m "
                             f"apart: 2 * turn_radius must be <= spacing (at most {spacing / 2:.6g} m)")
        if 2.0 * R > height:
            raise ValueError(f"turn_radius={turn_radius!r} does not fit on legs of height={height!r} m: "
                             f"2 * turn_radius must be <= height (at most {height / 2:.6g} m)")
    else:
        R = None
    nlegs = int(math.floor(width / spacing * (1.0 + 1e-12))) + 1
    u = np.array([math.cos(heading), math.sin(heading)])
    side = 1.0 if first_turn == "starboard" else -1.0
    nrm = side * np.array([-math.sin(heading), math.cos(heading)])
    o = np.array(origin)
    pts = []
    for k in range(nlegs):
        base = o + k * spacing * nrm
        a, b = base, base + height * u
        if k % 2:
            a, b = b, a
        pts.append(a)
        pts.append(b)
    return Waypoints(np.array(pts), turn_radius=R)


@dataclass(frozen=True, eq=False, repr=False)
class SampledCurve(_PathBase):
    """Densely sampled curve: LINE chords with interpolated tangents and chord curvature.

    Rows are the chords ``P_i -> P_{i+1}``.  The vertex tangent ``g_i`` is the
    circular mean of the two adjacent chord headings; at the ends of an open
    curve it is the end chord's heading corrected by half the heading change to
    the neighbouring chord (``g_0 = h_0 - ssa(h_1 - h_0) / 2``), which is the
    exact tangent for points sampled uniformly from a circle and the chord
    heading on straight ends.  Row ``i`` has ``G0 = g_i``, ``G1 = g_{i+1}`` and
    the chord curvature (paper eq. 19 written as a curvature)
    ``kappa_i = 2 sin(dgamma / 2) / |P_{i+1} - P_i|``, ``dgamma = ssa(g_{i+1} - g_i)``,
    which is 0 on straight parts (``|dgamma| < 1e-12`` rad counts as straight).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Samples (NED, m), consecutive points at least :data:`MIN_LENGTH` apart, no
        reversal (cusp).
        Kept on the object (read-only float array).
    closed : bool
        Close the curve with the chord ``P_{n-1} -> P_0``.  A last point that repeats
        the first (within :data:`MIN_LENGTH`, e.g. ``linspace(0, 2 pi)`` samples of a
        circle) is dropped, also from ``points``.  A closed curve wraps like a circle.

    Examples
    --------
    >>> th = np.linspace(0.0, np.pi, 61)
    >>> curve = SampledCurve(np.c_[20 * np.cos(th), 20 * np.sin(th)])   # clockwise
    >>> print(f"{curve.segments[:, KAPPA].min():.6f} {curve.segments[:, KAPPA].max():.6f}")
    0.050000 0.050000
    """

    points: np.ndarray
    closed: bool = False
    segments: np.ndarray = field(init=False)
    length: float = field(init=False)

    def __post_init__(self):
        if not isinstance(self.closed, (bool, np.bool_)):
            raise ValueError(f"closed={self.closed!r} must be a bool")
        closed = bool(self.closed)
        pts = _points_array("points", self.points)
        if closed:
            ring = pts
            if math.hypot(*(pts[-1] - pts[0])) < MIN_LENGTH:
                ring = pts[:-1]          # a closing point repeating the first (to rounding)
                ring.flags.writeable = False
            if ring.shape[0] < 3:
                raise ValueError(f"points has {ring.shape[0]} distinct point(s) around the loop; "
                                 "closed=True needs at least 3")
            nxt = np.roll(ring, -1, axis=0)
            starts = ring
        else:
            starts = pts[:-1]
            nxt = pts[1:]
        d = nxt - starts
        h = np.arctan2(d[:, 1], d[:, 0])
        m = h.shape[0]
        if closed:
            dh = ssa(h - np.roll(h, 1))                      # change at vertex i (chord i-1 -> i)
            verts = np.arange(m)
        else:
            dh = np.concatenate([[0.0], ssa(h[1:] - h[:-1]), [0.0]]) if m > 1 else np.zeros(2)
            verts = np.arange(1, m)
        for v in verts:
            if abs(dh[v]) >= np.pi - _REVERSAL_EPS:
                raise ValueError(f"points[{v}]={_pt(pts[v])} is a reversal (cusp): the curve turns back by "
                                 f"{np.degrees(dh[v]):.6g} deg there; a sampled curve needs |heading change| < 180 deg")
        if closed:
            g = h - dh / 2.0                                  # vertex i: mean of chords i-1 and i
            g_end = np.roll(g, -1)
        else:
            g = np.empty(m + 1)
            g[1:m] = h[:-1] + dh[1:m] / 2.0
            if m > 1:
                g[0] = h[0] - dh[1] / 2.0
                g[m] = h[m - 1] + dh[m - 1] / 2.0
            else:
                g[0] = g[1] = h[0]
            g_end = g[1:]
            g = g[:m]
        seg, length = chord_rows(starts, nxt, g, g_end)
        object.__setattr__(self, "points", ring if closed else pts)
        object.__setattr__(self, "closed", closed)
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "length", length)

    @classmethod
    def from_csv(cls, path, x="x", y="y", *, closed=False) -> SampledCurve:
        """Read a sampled curve from a CSV file with a header line.

        Parameters
        ----------
        path : str or os.PathLike
            CSV file; the first line names the columns.
        x, y : str
            Names of the north and east coordinate columns.
        closed : bool
            See :class:`SampledCurve`.

        Raises
        ------
        ValueError
            Missing columns, empty file, or a non-numeric / NaN / inf value (the
            message names the file, the column and the line number, the header
            being line 1).
        """
        fname = os.fspath(path)
        try:
            df = pd.read_csv(fname, dtype=str, skip_blank_lines=False, keep_default_na=False)
        except pd.errors.EmptyDataError:
            raise ValueError(f"{fname!r} is empty; a header line with columns {x!r} and {y!r} is required") from None
        except pd.errors.ParserError as exc:
            raise ValueError(f"{fname!r} is not a valid CSV file: {exc}") from None
        for par, col in (("x", x), ("y", y)):
            if col not in df.columns:
                raise ValueError(f"{fname!r} has no column {par}={col!r}; its columns are {list(df.columns)}")
        if len(df) == 0:
            raise ValueError(f"{fname!r} has a header but no data lines")
        cols = []
        for col in (x, y):
            raw = df[col].astype(str).str.strip()
            vals = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
            bad = np.flatnonzero(~np.isfinite(vals))
            if bad.size:
                r = int(bad[0])
                raise ValueError(f"{fname!r} line {r + 2}, column {col!r}: value {raw.iloc[r]!r} is not a "
                                 "finite number")
            cols.append(vals)
        return cls(np.column_stack(cols), closed=closed)

    def __repr__(self):
        return (f"SampledCurve(n_points={self.points.shape[0]}, closed={self.closed!r}, "
                f"nseg={self.nseg}, length={self.length:.6g})")



def makima_slopes(t, v):
    """Slopes of the modified Akima (makima) interpolant of ``v(t)`` at its knots.

    Akima's weighted mean of the neighbouring secant slopes ``delta_i = (v_{i+1} - v_i) /
    (t_{i+1} - t_i)``, with the "modified" weights of makima (Akima 1970; Moler 2019, as in
    MATLAB's and Octave's ``makima`` and in Fossen's MSS ``hermiteSpline.m``)::

        d_i = (w_{i+1} delta_{i-1} + w_{i-1} delta_i) / (w_{i+1} + w_{i-1})
        w_{i+1} = |delta_{i+1} - delta_i| + |delta_{i+1} + delta_i| / 2
        w_{i-1} = |delta_{i-1} - delta_{i-2}| + |delta_{i-1} + delta_{i-2}| / 2

    The secants are extended past each end by linear extrapolation (``delta_{-1} =
    2 delta_0 - delta_1``, ...); where both weights vanish (four equal zero secants) the
    slope is 0. Two knots give the straight line.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing knots, ``n >= 2``.
    v : array_like, shape (n,)
        Values at the knots.

    Returns
    -------
    numpy.ndarray, shape (n,)

    Examples
    --------
    >>> print(makima_slopes([0, 1, 2, 3], [0, 1, 2, 3]))     # a line keeps its slope
    [1. 1. 1. 1.]
    >>> print(makima_slopes([0, 1, 2, 3, 4], [0, 0, 1, 1, 1]))  # flat after the step
    [-0.375  0.5    0.     0.     0.   ]
    """
    t = np.asarray(t, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    n = t.shape[0]
    if t.shape != (n,) or v.shape != (n,) or n < 2:
        raise ValueError(f"t and v must be 1-D of one length n >= 2; their shapes are {t.shape} "
                         f"and {v.shape}")
    if not np.all(np.diff(t) > 0.0):
        raise ValueError("t must be strictly increasing")
    delta = np.diff(v) / np.diff(t)
    if n == 2:
        return np.array([delta[0], delta[0]])
    d_m1 = 2.0 * delta[0] - delta[1]
    d_m2 = 2.0 * d_m1 - delta[0]
    d_n = 2.0 * delta[-1] - delta[-2]
    d_n1 = 2.0 * d_n - delta[-1]
    e = np.concatenate([[d_m2, d_m1], delta, [d_n, d_n1]])     # e[k] = delta_{k-2}
    w = np.abs(np.diff(e)) + np.abs(e[1:] + e[:-1]) / 2.0     # w[k]: between e[k] and e[k+1]
    w_left = w[:n]                  # |delta_{i-1} - delta_{i-2}| + ...
    w_right = w[2:n + 2]            # |delta_{i+1} - delta_i| + ...
    left = e[1:n + 1]               # delta_{i-1}
    right = e[2:n + 2]              # delta_i
    total = w_left + w_right
    with np.errstate(invalid="ignore", divide="ignore"):
        d = (w_right * left + w_left * right) / total
    return np.where(total == 0.0, 0.0, d)


def _hermite_eval(t, v, d, tq, interval):
    """Cubic Hermite value, first and second derivative at ``tq`` (in ``interval``)."""
    h = t[interval + 1] - t[interval]
    u = (tq - t[interval]) / h
    v0, v1 = v[interval], v[interval + 1]
    m0, m1 = d[interval] * h, d[interval + 1] * h
    u2 = u * u
    u3 = u2 * u
    val = ((2 * u3 - 3 * u2 + 1) * v0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * v1
           + (u3 - u2) * m1)
    dval = ((6 * u2 - 6 * u) * v0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * v1
            + (3 * u2 - 2 * u) * m1) / h
    ddval = ((12 * u - 6) * v0 + (6 * u - 4) * m0 + (-12 * u + 6) * v1 + (6 * u - 2) * m1) / (h * h)
    return val, dval, ddval


@dataclass(frozen=True, eq=False, repr=False)
class HermitePath(_PathBase):
    """C1 cubic Hermite path through waypoints with makima tangents (MSS ``hermiteSpline``).

    ``x(w)`` and ``y(w)`` are each the modified Akima (makima, :func:`makima_slopes`)
    interpolant of the waypoints' coordinates over a path parameter ``w``, as in Fossen's
    MSS (``hermiteSpline.m``, followed by ``ALOSpsiHermite.m``): the path goes through every
    waypoint with a continuous tangent; its curvature is continuous inside each leg and
    jumps at a waypoint where the neighbouring legs bend differently (a cubic Hermite
    path is C1, not C2). Compared with a cubic spline it undulates less; straight runs of
    collinear waypoints stay straight. Where both slopes vanish at a waypoint (a corner
    between two pairs of collinear waypoints, as MSS's ``SIMotter.m`` makes by adding the
    legs' midpoints) the curve stops there: that waypoint is a sharp corner of the path,
    as in :class:`Waypoints` without fillets. makima interpolates each coordinate on its
    own, so it is not a geometric fit: through 37 samples of a circle its curvature ranges
    from 0.08 to 2.1 times the circle's (it flattens where a coordinate peaks); its mean
    curvature between waypoints is within 25 % of it.

    The curve is sampled so that no chord exceeds ``spacing`` and tabulated as LINE rows
    with its exact tangents at the samples and the chord curvature between them
    (:func:`chord_rows`), so that the projection, every law and the vector-field offset
    use it like any other path.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Waypoints (NED, m), ``n >= 2``, consecutive points at least :data:`MIN_LENGTH`
        apart. Kept on the object (read-only float array).
    spacing : float
        Longest chord of the table (m), > 0; default 0.5 m.
    parametrization : {"uniform", "chord"}
        ``"uniform"`` (default, as MSS): the waypoints are equally spaced in ``w``.
        ``"chord"``: ``w`` is the cumulative straight-line distance between waypoints
        (less overshoot where legs differ much in length).

    Attributes
    ----------
    waypoint_s : numpy.ndarray, shape (n,)
        Arc length of each waypoint along the path (m); the first is 0, the last ``length``.

    Raises
    ------
    ValueError
        Bad points or spacing; a parametrization other than the two; a cusp (the
        interpolant stops or turns back between two waypoints: the message names them).

    Examples
    --------
    >>> hp = HermitePath([(0, 0), (50, 0), (100, 0)])           # collinear: a straight line
    >>> print(f"{hp.length:.6f} {hp.max_curvature:.1e}")
    100.000000 0.0e+00
    >>> hp = HermitePath([(0, 0), (0, 200), (150, 200)])        # a rounded corner, to port
    >>> print(f"{hp.waypoint_s[1]:.2f} {hp.point_at(hp.waypoint_s[1]).y:.6f}")
    203.29 200.000000
    """

    points: np.ndarray
    spacing: float = 0.5
    parametrization: str = "uniform"
    segments: np.ndarray = field(init=False)
    closed: bool = field(init=False)
    length: float = field(init=False)
    waypoint_s: np.ndarray = field(init=False)

    def __post_init__(self):
        pts = _points_array("points", self.points)
        spacing = _finite_float("spacing", self.spacing, positive=True)
        if self.parametrization not in ("uniform", "chord"):
            raise ValueError(f"parametrization={self.parametrization!r} must be 'uniform' or "
                             "'chord'")
        n = pts.shape[0]
        legs = np.hypot(*np.diff(pts, axis=0).T)
        if self.parametrization == "uniform":
            w = np.arange(n, dtype=np.float64)
        else:
            w = np.concatenate([[0.0], np.cumsum(legs)])
        dx = makima_slopes(w, pts[:, 0])
        dy = makima_slopes(w, pts[:, 1])
        fine = 256
        ws, knot_rows = [], [0]
        for i in range(n - 1):
            u = np.linspace(w[i], w[i + 1], fine + 1)
            xf = _hermite_eval(w, pts[:, 0], dx, u, i)[0]
            yf = _hermite_eval(w, pts[:, 1], dy, u, i)[0]
            chord = float(np.max(np.hypot(np.diff(xf), np.diff(yf))))
            m = max(1, math.ceil(fine * chord / spacing))
            if m > _MAX_SAMPLES:
                raise ValueError(f"spacing={spacing!r} m gives over {_MAX_SAMPLES:,} samples on the "
                                 f"leg from points[{i}] to points[{i + 1}]")
            ws.append(np.linspace(w[i], w[i + 1], m + 1)[:-1])
            knot_rows.append(knot_rows[-1] + m)
        ws.append(w[-1:])
        wq = np.concatenate(ws)
        interval = np.minimum(np.searchsorted(w, wq, side="right") - 1, n - 2)
        x, xd, _ = _hermite_eval(w, pts[:, 0], dx, wq, interval)
        y, yd, _ = _hermite_eval(w, pts[:, 1], dy, wq, interval)
        x[np.asarray(knot_rows)] = pts[:, 0]              # the waypoints themselves, exactly
        y[np.asarray(knot_rows)] = pts[:, 1]
        speed = np.hypot(xd, yd)
        knots = np.asarray(knot_rows)
        stall = speed <= 1e-9 * max(float(np.max(speed)), 1e-300)
        inner = np.flatnonzero(stall & ~np.isin(np.arange(wq.size), knots))
        if inner.size:
            j = int(interval[inner[0]])
            raise ValueError(f"the Hermite interpolant stops between points[{j}]={_pt(pts[j])} "
                             f"and points[{j + 1}]={_pt(pts[j + 1])} (its tangent vanishes "
                             "there); add a waypoint or use parametrization='chord'")
        g = np.arctan2(yd, xd)
        g_start, g_end = g[:-1].copy(), g[1:].copy()
        # a waypoint where both makima slopes vanish (two collinear legs on each side of a
        # corner, as MSS's SIMotter makes by adding midpoints) is a sharp corner: the curve
        # arrives along one chord and leaves along the next
        for k in np.flatnonzero(stall):
            if k > 0:
                g_end[k - 1] = math.atan2(y[k] - y[k - 1], x[k] - x[k - 1])
            if k < wq.size - 1:
                g_start[k] = math.atan2(y[k + 1] - y[k], x[k + 1] - x[k])
        turn = np.abs(ssa(g_end - g_start))
        back = np.flatnonzero(turn >= np.pi / 2)
        if back.size:
            j = int(interval[back[0]])
            raise ValueError(f"the Hermite interpolant turns back between points[{j}]="
                             f"{_pt(pts[j])} and points[{j + 1}]={_pt(pts[j + 1])}; add a "
                             "waypoint or use parametrization='chord'")
        p = np.column_stack([x, y])
        seg, length = chord_rows(p[:-1], p[1:], g_start, g_end)
        s_knots = np.concatenate([seg[:, S0], [length]])[np.asarray(knot_rows)]
        s_knots.flags.writeable = False
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "spacing", spacing)
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "closed", False)
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "waypoint_s", s_knots)

    def __repr__(self):
        return (f"HermitePath(n_points={self.points.shape[0]}, spacing={self.spacing!r}, "
                f"parametrization={self.parametrization!r}, nseg={self.nseg}, "
                f"length={self.length:.6g})")

def project(path, x, y, *, s_prev=None, track=True, back=5.0, ahead=5.0) -> Projection:
    """Project position(s) onto ``path``; same as ``path.project(x, y, ...)``.

    Examples
    --------
    >>> wp = Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)
    >>> p = project(wp, [10.0, 50.0], [-1.0, 2.0])
    >>> print([f"{v:.3f}" for v in p.y_e])
    ['-1.000', '2.000']
    """
    if not isinstance(path, _PathBase):
        raise ValueError(f"path={path!r} is not a path (Line, Circle, Waypoints or SampledCurve)")
    return path.project(x, y, s_prev=s_prev, track=track, back=back, ahead=ahead)
