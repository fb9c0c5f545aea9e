"""Waypoint following leg by leg, and the LOS observer, as the tools of the field do them.

By default a path is followed by projecting the vessel onto its closest point
(:class:`ClosestPoint`). A :class:`usvlos.paths.Waypoints` path with straight legs
(``turn_radius=None``) can instead be followed *leg by leg*: the law's inputs (``y_e``,
``gamma_p``, ``kappa = 0``, ``s``, the path point) come from the active leg, from waypoint
``k`` to ``k + 1``, and the active leg switches to the next one by a rule:

* :class:`AlongTrackSwitch` (Fossen's MSS, ``ALOSpsi``/``ILOSpsi``/``LOSchi``): when the
  along-track distance left to the leg's end falls below ``r_switch``;
* :class:`AcceptanceRadius` (ArduPilot's rover navigation): when the vessel is within
  ``radius`` of the leg's end waypoint, or (``finish_line=True``) once it has crossed the
  line through that waypoint perpendicular to the leg;
* :class:`WaypointRadii`: the same with one radius per waypoint (what a mission file gives).

The switch is decided at a guidance update from that update's position; the law's command of
that update still uses the leg it started on (as MSS does); the new leg is used from the
next update. Reaching the last waypoint ends the run (``stop_at_end``) as the end of the
path does in projection mode; otherwise the vessel goes on along the last leg's bearing,
past the last waypoint (the leg index is then the number of legs).

:class:`LOSObserver` (MSS ``LOSobserver``) sits between any law and the autopilot: it turns
the law's stepped heading command into a smooth desired heading and a desired yaw rate,
which feeds the autopilot's turn feed-forward (instead of ``U kappa``).

The per-update kernels (``leg_geometry``, ``leg_reached``, ``observer_step``)
are compiled functions that the simulation loop calls; :func:`replay` runs them on given
positions (a logged trajectory), so that they can be checked against MSS.

Examples
--------
>>> import usvlos as ul
>>> path = ul.paths.Waypoints([(0, 0), (100, 0), (100, 100)])
>>> res = ul.simulate(ul.vessels.Otter(), path, ul.guidance.ALOS(), duration=200.0,
...                   follow=AlongTrackSwitch(r_switch=5.0), observer=LOSObserver(k_f=0.3))
>>> res.leg_switches[["run", "t", "leg"]].to_numpy().round(1).tolist()
[[0.0, 63.3, 1.0], [0.0, 130.3, 2.0]]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from usvlos._validate import as_batch, as_real_array, check_positive
from usvlos.paths import G0, LEN, S0, X0, X1, Y0, Y1, Waypoints, _ssa1

__all__ = ["ClosestPoint", "AlongTrackSwitch", "AcceptanceRadius", "WaypointRadii",
           "LOSObserver", "FOLLOW_PROJECTION", "FOLLOW_ALONG_TRACK", "FOLLOW_RADIUS",
           "replay", "densify",
           "MSS_OTTER_WAYPOINTS"]

#: the loop's follow modes: closest-point projection, MSS's along-track rule, a circle of
#: acceptance (with or without the finish line)
FOLLOW_PROJECTION, FOLLOW_ALONG_TRACK, FOLLOW_RADIUS = 0, 1, 2


def _check_leg_path(what, path):
    """A Waypoints path of straight legs, or a ValueError naming ``what`` and the path."""
    if not isinstance(path, Waypoints):
        raise ValueError(f"{what} follows a Waypoints path leg by leg; path={path!r} has no "
                         "legs (use follow=ClosestPoint() for it)")
    if path.turn_radius is not None:
        raise ValueError(f"{what} follows the straight legs between the waypoints; "
                         f"path={path!r} has fillets (turn_radius={path.turn_radius!r}): use "
                         "turn_radius=None, or follow=ClosestPoint() to follow the fillets")


def _batch_positive(name, value, owner):
    """A number > 0 or a 1-D array of them (one per run), else a ValueError."""
    a = check_positive(f"{owner}: {name}", value)
    if a.ndim > 1:
        raise ValueError(f"{owner}: {name} has shape {a.shape}; give a number or a 1-D array "
                         "of one value per run")
    return a


@dataclass(frozen=True, eq=False)
class ClosestPoint:
    """Follow the path by projecting the vessel onto its closest point (the default).

    Examples
    --------
    >>> ClosestPoint().mode == FOLLOW_PROJECTION
    True
    """

    #: the loop's mode number
    mode = FOLLOW_PROJECTION
    #: runs in a batch implied by the rule's parameters (None: any)
    batch_size = None

    def check_path(self, path):
        """Any path can be followed by projection."""

    def table(self, path, n):
        """The per-run, per-waypoint thresholds the loop reads (unused here: zeros)."""
        return np.zeros((n, 1))


@dataclass(frozen=True, eq=False)
class AlongTrackSwitch:
    """MSS's leg switching: the next leg becomes active when the along-track distance left
    to the active leg's end, ``d - x_e``, falls below ``r_switch``.

    Parameters
    ----------
    r_switch : float or 1-D array
        Switching distance, m (> 0; one per run in a batch). It must be smaller than every
        leg of the path (checked against the path: the leg is named when it is not).

    Examples
    --------
    >>> AlongTrackSwitch(r_switch=5.0).r_switch
    5.0
    >>> AlongTrackSwitch(r_switch=0.0)
    Traceback (most recent call last):
    ...
    ValueError: AlongTrackSwitch: r_switch=0.0 must be > 0
    """

    r_switch: object = 5.0
    mode = FOLLOW_ALONG_TRACK

    def __post_init__(self):
        _batch_positive("r_switch", self.r_switch, "AlongTrackSwitch")

    @property
    def batch_size(self):
        """Runs implied by an array ``r_switch`` (None for a number)."""
        return np.size(self.r_switch) if np.ndim(self.r_switch) == 1 else None

    def check_path(self, path):
        """Refuse a path that is not a Waypoints of straight legs, or a leg not longer than
        ``r_switch`` (naming the leg and its length)."""
        _check_leg_path("AlongTrackSwitch", path)
        r = float(np.max(self.r_switch))
        lengths = path.segments[:, LEN]
        bad = np.flatnonzero(lengths <= r)
        if bad.size:
            j = int(bad[0])
            raise ValueError(f"AlongTrackSwitch: r_switch={r!r} m must be smaller than every "
                             f"leg of the path; leg {j} (waypoint {j} to {j + 1}) is "
                             f"{lengths[j]:.6g} m long")

    def table(self, path, n):
        """``(n, waypoints)``: the switching distance of each run at each waypoint."""
        r = as_batch("r_switch", self.r_switch, n)
        return np.repeat(r[:, None], path.points.shape[0], axis=1)


@dataclass(frozen=True, eq=False)
class AcceptanceRadius:
    """ArduPilot's rule: the leg's end waypoint is reached when the vessel is within
    ``radius`` of it or (``finish_line``) has crossed the line through it perpendicular to
    the leg; the next leg then becomes active.

    Parameters
    ----------
    radius : float or 1-D array
        Acceptance radius, m (> 0; one per run in a batch; ArduPilot's ``WP_RADIUS``,
        default 2 m).
    finish_line : bool
        Also accept the waypoint once past its finish line.

    Examples
    --------
    >>> AcceptanceRadius(radius=2.0).finish_line
    True
    """

    radius: object = 2.0
    finish_line: bool = True
    mode = FOLLOW_RADIUS

    def __post_init__(self):
        _batch_positive("radius", self.radius, "AcceptanceRadius")
        if not isinstance(self.finish_line, (bool, np.bool_)):
            raise ValueError(f"AcceptanceRadius: finish_line={self.finish_line!r} must be True "
                             "or False")

    @property
    def batch_size(self):
        """Runs implied by an array ``radius`` (None for a number)."""
        return np.size(self.radius) if np.ndim(self.radius) == 1 else None

    def check_path(self, path):
        """Refuse a path that is not a Waypoints of straight legs."""
        _check_leg_path("AcceptanceRadius", path)

    def table(self, path, n):
        """``(n, waypoints)``: the acceptance radius of each run at each waypoint."""
        r = as_batch("radius", self.radius, n)
        return np.repeat(r[:, None], path.points.shape[0], axis=1)


@dataclass(frozen=True, eq=False)
class WaypointRadii:
    """A circle of acceptance of its own at each waypoint (a mission file's per-item
    acceptance radius), with or without the finish line (see :class:`AcceptanceRadius`).

    Parameters
    ----------
    radii : sequence of float
        One radius per waypoint of the path, m (> 0); the first waypoint's is not used (the
        run starts on the leg leaving it).
    finish_line : bool
        Also accept a waypoint once past its finish line.

    Examples
    --------
    >>> WaypointRadii(radii=(2.0, 5.0, 1.0)).radii
    (2.0, 5.0, 1.0)
    """

    radii: tuple
    finish_line: bool = True
    mode = FOLLOW_RADIUS
    batch_size = None

    def __post_init__(self):
        if isinstance(self.radii, (str, bytes)) or np.ndim(self.radii) != 1:
            raise ValueError(f"WaypointRadii: radii={self.radii!r} must be a sequence of one "
                             "radius per waypoint, m")
        a = as_real_array("WaypointRadii: radii", self.radii)
        bad = np.flatnonzero(~(np.isfinite(a) & (a > 0)))
        if bad.size:
            j = int(bad[0])
            raise ValueError(f"WaypointRadii: radii[{j}]={float(a[j])!r} (waypoint {j}) must be a "
                             "finite radius > 0 m")
        object.__setattr__(self, "radii", tuple(float(v) for v in a))
        if not isinstance(self.finish_line, (bool, np.bool_)):
            raise ValueError(f"WaypointRadii: finish_line={self.finish_line!r} must be True or "
                             "False")

    def check_path(self, path):
        """Refuse a path that is not a Waypoints of straight legs, or one whose number of
        waypoints is not the number of radii."""
        _check_leg_path("WaypointRadii", path)
        n = path.points.shape[0]
        if len(self.radii) != n:
            raise ValueError(f"WaypointRadii: {len(self.radii)} radii given for a path of {n} "
                             "waypoints; give one radius per waypoint")

    def table(self, path, n):
        """``(n, waypoints)``: the radius of each waypoint, the same for every run."""
        return np.repeat(np.array(self.radii)[None, :], n, axis=0)


@dataclass(frozen=True, eq=False)
class LOSObserver:
    """MSS's LOS observer between the law and the autopilot: from the law's heading command
    ``psi_ref`` (stepped at a leg switch) a smooth desired heading ``psi_d`` and yaw rate
    ``r_ff``, discretised at the guidance period ``h``:
    ``psi_d <- psi_d + h (r_ff + K_f ssa(psi_ref - psi_d))``, and ``r_ff = psi_d - xi`` with
    ``xi`` a first-order filter (time constant ``T_f = 1 / (K_f + 2 sqrt(K_f) + 1)``) of
    the previous ``psi_d``. ``r_ff`` feeds the autopilot's turn feed-forward. It starts at
    the vessel's initial heading with ``r_ff = 0``.

    Parameters
    ----------
    k_f : float or 1-D array
        Observer gain, 1/s (> 0; MSS: typically 0.1-0.5; one per run in a batch).

    Examples
    --------
    >>> LOSObserver(k_f=0.3).k_f
    0.3
    """

    k_f: object = 0.3

    def __post_init__(self):
        _batch_positive("k_f", self.k_f, "LOSObserver")

    @property
    def batch_size(self):
        """Runs implied by an array ``k_f`` (None for a number)."""
        return np.size(self.k_f) if np.ndim(self.k_f) == 1 else None


# ----------------------------------------------------------------------------------------
# The kernels of a guidance update (called by the simulation loop)

@numba.njit(cache=True, inline="always")
def leg_geometry(segments, leg, x, y):
    """The law's inputs on leg ``leg`` of a straight-leg segment table at ``(x, y)``.

    Leg ``j`` runs from waypoint ``j`` to ``j + 1`` (row ``j`` of the table); ``leg`` equal
    to the number of legs is the last leg's bearing continued past the last waypoint.
    Returns ``(gamma_p, x_e, y_e, d, s, x_p, y_p)``: the leg's tangent, the along-track and
    cross-track errors from its start waypoint, its length (infinite past the last
    waypoint), the arc length and the point of the leg abeam the vessel.
    """
    n = segments.shape[0]
    j = leg if leg < n else n - 1
    g = segments[j, G0]
    c = math.cos(g)
    sn = math.sin(g)
    if leg < n:
        xk = segments[j, X0]
        yk = segments[j, Y0]
        d = segments[j, LEN]
        s0 = segments[j, S0]
    else:
        xk = segments[j, X1]
        yk = segments[j, Y1]
        d = math.inf
        s0 = segments[j, S0] + segments[j, LEN]
    xe = (x - xk) * c + (y - yk) * sn
    ye = -(x - xk) * sn + (y - yk) * c
    return g, xe, ye, d, s0 + xe, xk + xe * c, yk + xe * sn


@numba.njit(cache=True, inline="always")
def leg_reached(mode, threshold, finish_line, segments, leg, x, y, xe, d):
    """Whether leg ``leg``'s end waypoint is reached: ``mode`` :data:`FOLLOW_ALONG_TRACK`
    (``d - x_e < threshold``) or :data:`FOLLOW_RADIUS` (within ``threshold`` of the
    waypoint, or past its finish line ``x_e >= d`` when ``finish_line``). Past the last
    waypoint nothing is reached."""
    if leg >= segments.shape[0]:
        return False
    if mode == FOLLOW_ALONG_TRACK:
        return d - xe < threshold
    dx = x - segments[leg, X1]
    dy = y - segments[leg, Y1]
    if math.sqrt(dx * dx + dy * dy) <= threshold:
        return True
    return finish_line and xe >= d


@numba.njit(cache=True, inline="always")
def observer_step(angle, rate, command, h, k_f):
    """One update of the LOS observer (see :class:`LOSObserver`): the new
    ``(psi_d, r_ff)`` from the previous ones and the law's command, over the period ``h``."""
    t_f = 1.0 / (k_f + 2.0 * math.sqrt(k_f) + 1.0)
    xi = angle - rate
    new = angle + h * (rate + k_f * _ssa1(command - angle))
    phi = math.exp(-h / t_f)
    xi = phi * xi + (1.0 - phi) * angle
    return new, new - xi


@numba.njit(cache=True)
def _replay(segments, mode, thresholds, finish_line, xs, ys, leg0, delta, gamma, h, k_f,
            psi0, out):
    """``replay``'s loop: ``out[i] = [leg used, leg after, gamma_p, y_e, s, psi_ref,
    beta_hat before the update, psi_d, r_ff]``."""
    leg = leg0
    beta = 0.0
    angle = psi0
    rate = 0.0
    for i in range(xs.shape[0]):
        gp, xe, ye, d, s, xp, yp = leg_geometry(segments, leg, xs[i], ys[i])
        used = leg
        if leg_reached(mode, thresholds[leg + 1 if leg + 1 < thresholds.shape[0] else 0],
                       finish_line, segments, leg, xs[i], ys[i], xe, d):
            leg += 1
        psi_ref = gp - beta - math.atan(ye / delta)
        out[i, 0] = used
        out[i, 1] = leg
        out[i, 2] = gp
        out[i, 3] = ye
        out[i, 4] = s
        out[i, 5] = psi_ref
        out[i, 6] = beta
        beta = beta + h * gamma * delta * ye / math.sqrt(delta * delta + ye * ye)
        if k_f > 0.0:
            angle, rate = observer_step(angle, rate, psi_ref, h, k_f)
        else:
            angle, rate = psi_ref, 0.0
        out[i, 7] = angle
        out[i, 8] = rate


def replay(path, follow, x, y, *, delta, gamma, h, observer=None, psi0=0.0):
    """Leg switching, the ALOS update and the observer replayed on given positions.

    The compiled kernels of a guidance update (``leg_geometry``, ``leg_reached``,
    ``observer_step``) with ALOS' heading and adaptation (no bound on ``beta_hat``, as
    in MSS), one update per position, from leg 0 and ``beta_hat = 0``.

    Parameters
    ----------
    path : usvlos.paths.Waypoints
        Straight legs.
    follow : AlongTrackSwitch, AcceptanceRadius or WaypointRadii
    x, y : 1-D arrays
        Positions at the guidance updates, m.
    delta, gamma, h : float
        ALOS' lookahead (m), adaptation gain (1/(m s)) and the guidance period (s).
    observer : LOSObserver, optional
        Smooth the command (scalar ``k_f``); starts at ``psi0`` with zero rate.
    psi0 : float
        The observer's initial heading, rad.

    Returns
    -------
    dict of arrays
        ``leg`` (the leg each update used), ``leg_after`` (the active leg after it),
        ``gamma_p``, ``y_e``, ``s``, ``psi_ref`` (ALOS' command), ``beta_hat`` (before
        the update), ``psi_d`` and ``r_ff`` (the observer's outputs; without one, ``psi_ref``
        and 0).

    Examples
    --------
    >>> import usvlos as ul
    >>> wp = ul.paths.Waypoints([(0, 0), (10, 0), (10, 10)])
    >>> out = replay(wp, AlongTrackSwitch(2.0), [0.0, 9.0, 10.0], [1.0, 1.0, 3.0],
    ...              delta=5.0, gamma=0.0, h=0.1)
    >>> out["leg"].tolist(), out["leg_after"].tolist()
    ([0, 0, 1], [0, 1, 1])
    """
    if not isinstance(follow, (AlongTrackSwitch, AcceptanceRadius, WaypointRadii)):
        raise ValueError(f"follow={follow!r} must be a leg-switching rule (AlongTrackSwitch, "
                         "AcceptanceRadius or WaypointRadii)")
    if getattr(follow, "batch_size", None) is not None:
        raise ValueError(f"follow={follow!r}: replay takes one rule (a number, not an array)")
    follow.check_path(path)
    xs = np.ascontiguousarray(x, dtype=float)
    ys = np.ascontiguousarray(y, dtype=float)
    if xs.ndim != 1 or xs.shape != ys.shape:
        raise ValueError(f"x and y must be 1-D arrays of one length (got {xs.shape}, "
                         f"{ys.shape})")
    k_f = 0.0
    if observer is not None:
        if not isinstance(observer, LOSObserver) or observer.batch_size is not None:
            raise ValueError(f"observer={observer!r} must be a LOSObserver with one k_f")
        k_f = float(observer.k_f)
    out = np.zeros((xs.size, 9))
    _replay(path.segments, follow.mode, follow.table(path, 1)[0],
            bool(getattr(follow, "finish_line", False)), xs, ys, 0, float(delta), float(gamma),
            float(h), k_f, float(psi0), out)
    names = ("leg", "leg_after", "gamma_p", "y_e", "s", "psi_ref", "beta_hat", "psi_d", "r_ff")
    res = {n: out[:, j] for j, n in enumerate(names)}
    res["leg"] = res["leg"].astype(np.int64)
    res["leg_after"] = res["leg_after"].astype(np.int64)
    return res


#: the waypoints of MSS's ``SIMotter.m`` (north, east), m
MSS_OTTER_WAYPOINTS = ((0.0, 0.0), (0.0, 200.0), (150.0, 200.0), (150.0, -50.0),
                       (-100.0, -50.0), (-100.0, 250.0), (200.0, 250.0))


def densify(points, multiplier):
    """Waypoints with ``multiplier - 1`` evenly spaced intermediate points added on each
    leg (what MSS's ``addIntermediateWaypoints`` does).

    Parameters
    ----------
    points : array_like, shape (n, 2)
    multiplier : int
        Each leg is cut into this many equal legs (>= 1).

    Returns
    -------
    ndarray, shape ((n - 1) * multiplier + 1, 2)

    Examples
    --------
    >>> densify([(0, 0), (0, 200), (150, 200)], 2).tolist()
    [[0.0, 0.0], [0.0, 100.0], [0.0, 200.0], [75.0, 200.0], [150.0, 200.0]]
    """
    if isinstance(multiplier, (bool, np.bool_)) or not isinstance(multiplier, (int, np.integer)) \
            or multiplier < 1:
        raise ValueError(f"multiplier={multiplier!r} must be an integer >= 1")
    p = as_real_array("points", points)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"points has shape {p.shape}; give (n, 2) waypoints, n >= 2")
    out = [p[0]]
    for i in range(p.shape[0] - 1):
        for j in range(1, multiplier):
            t = j / multiplier
            out.append(p[i] * (1.0 - t) + p[i + 1] * t)
        out.append(p[i + 1])
    return np.array(out)
