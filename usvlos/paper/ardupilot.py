"""ArduPilot issue 32917's trend in usvlos: corner overshoot against the turn-rate limit.

ArduPilot issue 32917 ("Rover: Consider turn rate in S-curves") reports, for a Rover
running a square-ish mission with its S-curve navigator, the cross-track overshoot after a
turn falling as the steering rate limit ``ATC_STR_RAT_MAX`` rises: 1.8 m at 45 deg/s,
0.52 m at 90 deg/s, 0.42 m at 180 deg/s (:data:`ISSUE_32917`).
:func:`overshoot_vs_rate_limit` asks the same question of the Otter in usvlos: a square of
sharp corners (what a mission file gives), each law run with the autopilot's ``r_max`` set
to each limit (everything else of the derived design kept), and the overshoot to the
outside of each corner measured on the leg after it (:func:`corner_overshoot`).

What differs from the reported rover: the vessel is the Otter (a 2 m catamaran whose two
propellers, not a steering servo, limit how fast it turns: its largest steady yaw rate,
``Vessel3DOF.max_yaw_rate``, is 20.4 deg/s, and the designed autopilot's
``r_max`` is 22.9 deg/s; a limit above what the propellers can give does not bind, and the
table's ``r_peak_deg`` column shows how fast the boat really turned). So the sweep also
covers limits below the Otter's own (5, 10 and 15 deg/s, :data:`RATES_DEG`), where the
limit binds as ``ATC_STR_RAT_MAX`` did on the rover; the
autopilot is usvlos's heading loop (``r_d = k_psi e`` clipped to ``r_max``, rate-limited by
``r_acc``), not ArduPilot's rate controller; the laws are ArduPilot's L1 controller
(:class:`usvlos.guidance.L1`, which Rover used before the S-curves) and VFALOS, following
the path by its closest point, not S-curves with waypoint switching.

Examples
--------
>>> import numpy as np
>>> from usvlos.paths import Waypoints
>>> path = Waypoints([(0, 0), (10, 0), (10, 10)])
>>> s = np.array([[0.0, 5.0, 10.5, 12.0, 18.0]])
>>> y_e = np.array([[0.0, 0.1, -0.4, -0.9, -0.2]])
>>> print(corner_overshoot(path, s, y_e).tolist())     # a starboard turn: outside is port
[[0.9]]
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from usvlos._lazy import pandas as pd

__all__ = ["ISSUE_32917", "RATES_DEG", "GRAVITY", "square_mission", "corner_overshoot",
           "overshoot_vs_rate_limit", "turn_rate_limit", "ardupilot_controller"]

#: Cross-track overshoot after a turn (m) by ``ATC_STR_RAT_MAX`` (deg/s), as reported in
#: ArduPilot issue 32917 (a Rover with S-curves, 2026-04-26).
ISSUE_32917 = {45.0: 1.8, 90.0: 0.52, 180.0: 0.42}
#: The turn-rate limits of the sweep (deg/s): three below the Otter's own limit, then those
#: of the issue and one between.
RATES_DEG = (5.0, 10.0, 15.0, 45.0, 90.0, 135.0, 180.0)
#: ArduPilot's ``GRAVITY_MSS``, m/s^2.
GRAVITY = 9.80665


def turn_rate_limit(speed, str_rat_max_deg=0.0, turn_max_g=0.6):
    """ArduPilot Rover's limit of the desired turn rate (rad/s) at a forward speed.

    ``ATC_STR_RAT_MAX`` (deg/s, 0: no limit) and the lateral-acceleration limit
    ``ATC_TURN_MAX_G`` (at least 0.1 g): ``r <= max(G g / |U|, 1 deg/s)`` (ArduPilot pull
    request 17152, "Rover: limit all turn rates to ATC_TURN_MAX_G"; ``AR_AttitudeControl``'s
    ``get_turn_lat_accel_max`` and ``get_steering_out_rate``).

    Examples
    --------
    >>> print(f"{math.degrees(turn_rate_limit(1.5)):.1f} deg/s")     # 0.6 g at 1.5 m/s
    224.8 deg/s
    >>> print(f"{math.degrees(turn_rate_limit(1.5, str_rat_max_deg=45.0)):.1f} deg/s")
    45.0 deg/s
    """
    for name, v in (("speed", speed), ("str_rat_max_deg", str_rat_max_deg), ("turn_max_g", turn_max_g)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{name}={v!r} must be a finite number")
    if str_rat_max_deg < 0.0 or turn_max_g < 0.0:
        raise ValueError(f"str_rat_max_deg={str_rat_max_deg!r} and turn_max_g={turn_max_g!r} must "
                         "be >= 0")
    if speed == 0.0:
        raise ValueError("speed=0.0: the lateral-acceleration limit needs a forward speed != 0")
    r = max(max(turn_max_g, 0.1) * GRAVITY / abs(speed), math.radians(1.0))
    if str_rat_max_deg > 0.0:
        r = min(r, math.radians(str_rat_max_deg))
    return r


def ardupilot_controller(vessel, speed=1.5, str_rat_max_deg=0.0, turn_max_g=0.6,
                         str_acc_max_deg=None):
    """The vessel's designed autopilot (:func:`usvlos.control.default_controller`) with
    ArduPilot Rover's turn-rate limits: ``r_max`` from :func:`turn_rate_limit` at the cruise
    ``speed`` (the usvlos autopilot's limit is constant, so the speed-dependent g limit is
    taken at that speed), and ``r_acc`` from ``ATC_STR_ACC_MAX`` (deg/s^2) if given.

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> c = ardupilot_controller(Otter(), str_rat_max_deg=90.0, str_acc_max_deg=120.0)
    >>> print(f"{math.degrees(c.r_max):.1f} {math.degrees(c.r_acc):.1f}")
    90.0 120.0
    """
    from usvlos.control import default_controller

    changes = dict(r_max=turn_rate_limit(speed, str_rat_max_deg, turn_max_g))
    if str_acc_max_deg is not None:
        if not (isinstance(str_acc_max_deg, (int, float)) and math.isfinite(str_acc_max_deg)
                and str_acc_max_deg > 0):
            raise ValueError(f"str_acc_max_deg={str_acc_max_deg!r} must be > 0 deg/s^2 (or None: "
                             "the design's r_acc)")
        changes["r_acc"] = math.radians(str_acc_max_deg)
    return dataclasses.replace(default_controller(vessel), **changes)


def square_mission(side=50.0):
    """A square of sharp corners, sailed clockwise from the origin (north, east, south,
    west): four legs of ``side`` metres, three starboard corners between them.

    Examples
    --------
    >>> print(square_mission(40.0).points.tolist())
    [[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0], [0.0, 0.0]]
    """
    from usvlos.paths import Waypoints

    if not (isinstance(side, (int, float)) and math.isfinite(side) and side > 0):
        raise ValueError(f"side={side!r} must be a length > 0 m")
    L = float(side)
    return Waypoints([(0.0, 0.0), (L, 0.0), (L, L), (0.0, L), (0.0, 0.0)])


def corner_overshoot(path, s, y_e):
    """The overshoot to the outside of each interior corner of a sharp-cornered
    :class:`usvlos.paths.Waypoints` path: the largest outward cross-track error on the
    first half of the leg after the corner (0 if the vessel stayed inside).

    Outward is to port (``y_e < 0``) after a starboard turn and to starboard after a port
    turn.

    Parameters
    ----------
    path : usvlos.paths.Waypoints
        Without fillets.
    s, y_e : array_like, shape (N, T)
        Arc length of the projection point and cross-track error of N runs (NaN rows past
        a run's end are ignored).

    Returns
    -------
    numpy.ndarray, shape (N, n_corners)
        Overshoot (m) at each corner.

    Examples
    --------
    >>> from usvlos.paths import Waypoints
    >>> path = Waypoints([(0, 0), (10, 0), (10, -10)])       # a port turn
    >>> print(corner_overshoot(path, [[9.0, 11.0, 13.0]], [[0.0, 0.3, 0.1]]).tolist())
    [[0.3]]
    """
    if getattr(path, "turn_radius", None) is not None:
        raise ValueError(f"path has turn_radius={path.turn_radius!r}; corner_overshoot measures "
                         "sharp corners (turn_radius=None)")
    pts = np.asarray(path.points, dtype=float)
    if pts.shape[0] < 3:
        raise ValueError(f"path has {pts.shape[0]} points; a corner needs at least 3")
    s = np.atleast_2d(np.asarray(s, dtype=float))
    y_e = np.atleast_2d(np.asarray(y_e, dtype=float))
    if s.shape != y_e.shape:
        raise ValueError(f"s has shape {s.shape} and y_e {y_e.shape}; they must match")
    legs = np.diff(pts, axis=0)
    length = np.hypot(legs[:, 0], legs[:, 1])
    start = np.concatenate([[0.0], np.cumsum(length)])
    out = np.zeros((s.shape[0], pts.shape[0] - 2))
    for k in range(1, pts.shape[0] - 1):
        a, b = legs[k - 1], legs[k]
        lam = 1.0 if a[0] * b[1] - a[1] * b[0] > 0 else -1.0     # NED: > 0 a starboard turn
        win = (s >= start[k]) & (s <= start[k] + 0.5 * length[k])
        outward = np.where(win, -lam * y_e, -np.inf)
        out[:, k - 1] = np.maximum(np.nanmax(outward, axis=1), 0.0)
    return out


def overshoot_vs_rate_limit(laws=None, rates_deg=RATES_DEG, *, vessel=None, side=50.0,
                            speed=1.5, dt=0.05):
    """Corner overshoot on :func:`square_mission` against the autopilot's turn-rate limit.

    Each law is simulated from the origin, on the first leg at speed, once per limit in
    ``rates_deg`` and once with the vessel's designed autopilot as it is (``design``); a
    limit is ``ATC_STR_RAT_MAX`` with the default ``ATC_TURN_MAX_G`` (0.6 g, 225 deg/s at
    1.5 m/s: it does not bind) in :func:`ardupilot_controller`, which replaces ``r_max`` of
    the designed autopilot and nothing else. The autopilot is one per batch in usvlos, so
    each (law, limit) is a batch of its own.

    Parameters
    ----------
    laws : dict of str to GuidanceLaw, optional
        Default: ``{"l1": L1(), "vfalos": VFALOS()}`` (their default parameters).
    rates_deg : sequence of float
        Turn-rate limits, deg/s, each > 0.
    vessel : Vessel3DOF, optional
        Default: the Otter.
    side : float
        Side of the square, m.
    speed : float
        Desired speed, m/s.
    dt : float
        Integration step, s.

    Returns
    -------
    pandas.DataFrame
        One row per (law, limit): ``law``, ``r_max_deg``, ``design`` (the vessel's own
        limit), ``mean_overshoot`` and ``max_overshoot`` over the three corners (m),
        ``r_peak_deg`` (the largest yaw rate reached, deg/s).

    Examples
    --------
    >>> from usvlos.guidance import L1
    >>> t = overshoot_vs_rate_limit({"l1": L1()}, rates_deg=(90.0,), side=30.0)
    >>> print(t[["law", "r_max_deg", "design"]].to_string(index=False))
    law  r_max_deg  design
     l1  22.918312    True
     l1  90.000000   False
    """
    import usvlos as ul
    from usvlos.control import default_controller

    if laws is None:
        laws = {"l1": ul.guidance.L1(), "vfalos": ul.guidance.VFALOS()}
    if not isinstance(laws, dict) or not laws:
        raise ValueError(f"laws={laws!r} must be a non-empty dict of name -> guidance law")
    rates = [float(r) for r in rates_deg]
    if not all(math.isfinite(r) and r > 0 for r in rates):
        raise ValueError(f"rates_deg={tuple(rates_deg)!r}: each limit must be > 0 deg/s")
    vessel = ul.vessels.Otter() if vessel is None else vessel
    path = square_mission(side)
    base = default_controller(vessel)
    limits = [(math.degrees(base.r_max), True, base)] + [
        (r, False, ardupilot_controller(vessel, speed, str_rat_max_deg=r)) for r in rates]
    duration = dt * math.ceil((4.0 * side / speed + 60.0) / dt / 10.0) * 10.0
    rows = []
    for name, law in laws.items():
        for r_deg, design, controller in limits:
            res = ul.simulate(vessel, path, law, duration=duration, dt=dt, speed=speed,
                              initial=dict(x=0.0, y=0.0, psi=0.0, u=speed), seed=0,
                              controller=controller, columns=("s", "y_e", "r"))
            d = res.df
            over = corner_overshoot(path, d.s.to_numpy()[None], d.y_e.to_numpy()[None])[0]
            rows.append(dict(law=name, r_max_deg=r_deg, design=design,
                             mean_overshoot=float(over.mean()), max_overshoot=float(over.max()),
                             r_peak_deg=float(np.degrees(np.max(np.abs(d.r.to_numpy()))))))
    return pd.DataFrame(rows)
