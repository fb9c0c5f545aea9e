"""Mission files: waypoint lists and GNSS tracks in latitude/longitude, as local NED paths.

``load(file)`` reads a mission planned in a ground-control station (or a recorded track),
converts its latitudes and longitudes (WGS-84 degrees) to the local north-east frame of
:mod:`usvlos.paths` and returns a :class:`Mission`; ``mission.path(turn_radius)`` is the
:class:`usvlos.paths.Waypoints` path through its points::

    mission = load("lake.waypoints", turn_radius=5.0)   # validated: the fillets fit
    path = mission.path()                                 # Waypoints with 5 m fillets
    sharp = mission.path(turn_radius=None)                # same points, sharp corners

Formats (chosen by the file's extension, or by ``format=``)
-----------------------------------------------------------
``.waypoints`` (``format="waypoints"``; Mission Planner also saves it as ``.txt``)
    The QGroundControl / Mission Planner plain-text mission: line 1 is ``QGC WPL 110``,
    then one mission item per line, 12 tab- (or blank-) separated columns ``INDEX
    CURRENT_WP COORD_FRAME COMMAND PARAM1 PARAM2 PARAM3 PARAM4 LATITUDE LONGITUDE
    ALTITUDE AUTOCONTINUE``.  INDEX must count up by one from 0.  Lines starting with
    ``#`` are comments (skipped, as MAVProxy does).  The item with INDEX 0 is the *home*
    position whatever its command (ArduPilot keeps home in mission slot 0; Mission Planner
    and QGroundControl write it there as a NAV_WAYPOINT, some tools as command 0 or as the
    first takeoff): it is not a waypoint -- an ArduPilot Rover drives from
    wherever it is to the first waypoint -- so it is listed in ``skipped`` and kept as
    ``Mission.home``; ``include_home=True`` makes it the first point.
``.plan`` (``format="plan"``)
    A QGroundControl plan (JSON, ``"fileType": "Plan"``).  ``mission.plannedHomePosition``
    ``[lat, lon, alt]`` is the home position (handled as above).  ``mission.items``:
    a ``SimpleItem`` has ``command``, ``frame`` and ``params`` (7 values, latitude and
    longitude in ``params[4:6]``; QGroundControl's older layouts, a ``coordinate``
    ``[lat, lon, alt]`` with 4 ``params`` or ``param1`` .. ``param4``, are read too).
    A plan or mission ``version`` other than :data:`PLAN_VERSIONS` /
    :data:`PLAN_MISSION_VERSIONS` is read with a warning.  A ``ComplexItem`` of ``complexItemType`` ``"survey"``
    or ``"CorridorScan"`` contributes, with ``survey="items"`` (default), the mission
    items QGroundControl generated for it and uploads to the vehicle
    (``TransectStyleComplexItem.Items``, including turn-around points) -- read like
    simple items -- or, with ``survey="transects"``, its transect end points
    (``TransectStyleComplexItem.VisualTransectPoints``).  Other complex items
    (``StructureScan``, landing patterns) are refused.  Items are numbered like the
    vehicle's mission: home is 0, items 1, 2, ... (a survey's generated items each count).
``.csv`` (``format="csv"``)
    A table with a header line; the latitude column is found among ``lat``,
    ``latitude`` and the longitude column among ``lon``, ``lng``, ``long``,
    ``longitude`` (any case, surrounding blanks ignored), or named with ``lat=`` and
    ``lon=``.  Other columns are ignored.  Every row is a point.
``.gpx`` (``format="gpx"``)
    GPX 1.0 or 1.1 (read with :mod:`xml.etree.ElementTree`; :mod:`xml.parsers.expat`
    supplies the line numbers): ``trkpt`` (track), ``rtept`` (route) or ``wpt``
    (waypoint) elements, their ``lat`` and ``lon`` attributes, in file order; several
    tracks, track segments or routes are joined in file order.  The file must hold one
    kind of these, or ``gpx="trkpt"`` (``"rtept"``, ``"wpt"``) picks one.  Elevation,
    time and extensions are ignored.

Mission items (``.waypoints`` and ``.plan``)
--------------------------------------------
Only ``MAV_CMD_NAV_WAYPOINT`` (16) and ``NAV_TAKEOFF`` (22) items with a position become
points (``commands=`` can name others, e.g. ``(16, 22, 82)`` to take spline waypoints as
plain corners).  A point that repeats the one before it (closer than
:data:`MERGE_DISTANCE`, 5 cm; planners save a waypoint twice, often with a DO command
between) is merged into it and listed in ``skipped`` as ``"REPEAT"``.  Every other
item is recorded in ``Mission.skipped`` as a :class:`Skipped` (line, mission index,
command, name, reason); nothing is dropped without a record there:

* DO_* and CONDITION_* commands (e.g. ``DO_CHANGE_SPEED`` 178, ``DO_JUMP`` 177: jumps are
  not expanded) -- they change a setting or trigger an action, and have no position to
  drive to (``lat = lon = 0``, or a position that is a parameter such as a region of
  interest);
* other NAV commands: without a position (``lat = lon = 0``: ``NAV_TAKEOFF`` 22 at the
  current position, ``NAV_RETURN_TO_LAUNCH`` 20, ``NAV_DELAY`` 93) or with one
  (loiters, ``NAV_LAND`` 21, ``NAV_SPLINE_WAYPOINT`` 82): the vehicle goes to that
  position but the path does not -- the reason says so and how to keep it.

What the items tell the vehicle (MAVLink's MAV_CMD meanings; ArduPilot Rover's handling as
read in ``Rover/mode_auto.cpp`` at commit 058b1c50232a184b3b13fd7c9489a04fabc41fbe) is
kept on the :class:`Mission` as plain data:

* ``NAV_WAYPOINT`` param 2, the acceptance radius (m), in ``Mission.acceptance_radii``
  (NaN where it is 0: the vehicle's default, ArduPilot's ``WP_RADIUS``; Rover itself
  always uses ``WP_RADIUS``); a negative or non-finite radius is refused;
* ``NAV_WAYPOINT`` param 1, the hold time (s), and the time of a ``NAV_LOITER_TIME``
  (param 1) kept with ``commands=``, in ``Mission.holds`` (a negative hold is 0 s, as on
  Rover, with a warning); the holds of a merged repeat add up;
* ``DO_CHANGE_SPEED`` (param 1 speed type, param 2 speed in m/s, -1 no change, -2 back to
  the default; param 3 throttle) in ``Mission.speed_schedule``: the speed applies from
  the next waypoint on, as the command runs when the previous waypoint is reached.

What usvlos cannot honour is reported with a ``UserWarning`` naming the line and the
item number: a throttle change, a climb or descent speed, a speed that is not > 0, -1 or
-2, a speed change after the last waypoint, ``DO_JUMP`` (not expanded),
``NAV_LOITER_UNLIM`` (the vehicle stays for ever, whether kept or skipped) and
``NAV_LOITER_TURNS`` kept with ``commands=`` (passed as a plain waypoint).  Yaw (param 4),
altitudes, CURRENT_WP and AUTOCONTINUE are not used.  A kept item needs a global frame (``COORD_FRAME`` 0, 3, 5, 6,
10 or 11: latitude/longitude in degrees); local frames (metres) are refused.  A kept item
at ``lat = lon = 0`` (ArduPilot's "current position") is refused.

Errors
------
Bad input raises ValueError naming the file and the 1-based line (the header is line 1):
wrong or missing header, wrong column count, a non-numeric, NaN or infinite coordinate,
latitude outside [-90, 90] or longitude outside [-180, 180], fewer than 2 distinct
points, an empty file, an unknown
extension, missing CSV columns (the columns found are listed), malformed JSON or XML.  A
:class:`usvlos.paths.Waypoints` error (a turn radius that does not fit between legs, a
reversal with a fillet) is re-raised naming the file and the source line of each
waypoint it mentions.  Blank lines of ``.waypoints`` and ``.csv`` files hold no data and
are passed over (line numbers still count them).

Local frame
-----------
``to_ned`` is the exact WGS-84 geodetic -> ECEF -> local NED transformation at the origin
(the first point, ``origin="home"`` or a given ``(lat, lon)``), for points on the
ellipsoid (altitudes are not used): ``x`` north, ``y`` east, metres, in the tangent plane
at the origin; ``to_geodetic`` is its exact inverse.  Horizontal distances in this plane
differ from geodesic (Vincenty) distances by less than 1 mm over lake-sized (a few km)
missions.  The simpler flat-earth (equirectangular) formulas ``x = M(lat0) dlat``,
``y = N(lat0) cos(lat0) dlon`` (with the WGS-84 meridian and prime-vertical radii of
curvature M and N at the origin) are off by up to 1.4 cm within 500 m of the origin,
5.5 cm within 1 km, 0.22 m within 2 km and 1.37 m within 5 km (at 31.12 deg N, Dianshan
Lake; the error grows like r^2 tan(lat0) / (2 N)); with a spherical Earth
(R = 6371.0088 km) instead of M and N they are off by 0.29 % of the distance (5.8 m at
2 km).  These are position errors against ``to_ned``, computed on a 50 m grid and checked
in ``tests/test_missions.py``.  So a flat-earth conversion is not good to 1 cm over 2 km;
this module does not use it.  The tangent plane itself misplaces points far from the origin
(:func:`flat_frame_error`, about ``r^3 / (6 R^2)``: 4 m at 100 km); a mission where this
exceeds :data:`FLAT_FRAME_WARN` (1 m, beyond about 68 km) loads with a warning that names it.

Example files (``EXAMPLE_DIR``, shipped with the package in ``usvlos/data/missions``)
-------------------------------------------------------------------------------------
``lake.waypoints`` and ``lake.plan`` hold the same hand-made survey near the middle of
Dianshan Lake (the largest lake near Shanghai, 31.12 N 120.971 E): home, a
``DO_CHANGE_SPEED`` to 1.5 m/s and 8 waypoints, four 240 m legs along 30 deg, 40 m apart.
The site is illustrative, not the coordinates of the paper's experiment.
``lake_track.gpx`` is a track of one fix every 10 s (74 ``trkpt``) of a simulated Otter
(ALOS, 0.15 m/s current, 0.3 m GNSS noise) driving that mission from home.

Examples
--------
>>> from usvlos import missions
>>> m = missions.load(missions.EXAMPLE_DIR / "lake.waypoints", turn_radius=5.0)
>>> print(m.points.shape, m.lines[:3].tolist(), [s.name for s in m.skipped])
(8, 2) [3, 5, 6] ['HOME', 'DO_CHANGE_SPEED']
>>> print(f"{m.path().length:.1f} m")
1067.1 m
>>> print(m.acceptance_radii[:3].tolist(), m.speed_schedule, m.holds)
[2.0, 2.0, 2.0] ((1, 1.5),) ()
"""

from __future__ import annotations

import csv
import io
import json
import json.decoder
import json.scanner
import math
import os
import re
import warnings
import xml.etree.ElementTree as ET
import xml.parsers.expat
from bisect import bisect_left
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from usvlos._lazy import pandas as pd
from usvlos._validate import as_real_array
from usvlos.paths import Waypoints

__all__ = [
    "load", "Mission", "Skipped", "to_ned", "to_geodetic",
    "FORMATS", "MAV_CMD", "GLOBAL_FRAMES", "WGS84_A", "WGS84_F", "EXAMPLE_DIR",
    "MERGE_DISTANCE", "FLAT_FRAME_WARN", "PLAN_VERSIONS", "PLAN_MISSION_VERSIONS",
    "flat_frame_error", "list_missions", "resolve_mission",
]

#: WGS-84 semi-major axis (m).
WGS84_A = 6378137.0
#: WGS-84 flattening.
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)            # first eccentricity squared
_B = WGS84_A * (1.0 - WGS84_F)             # semi-minor axis (m)

#: File extensions and the format each one means.
FORMATS = {".waypoints": "waypoints", ".plan": "plan", ".csv": "csv", ".gpx": "gpx"}

#: The example missions shipped with the package (``usvlos/data/missions``).
EXAMPLE_DIR = Path(__file__).resolve().parent / "data" / "missions"

#: Names of common MAVLink MAV_CMD ids (used in ``Skipped.name`` and messages).
MAV_CMD = {
    16: "NAV_WAYPOINT", 17: "NAV_LOITER_UNLIM", 18: "NAV_LOITER_TURNS", 19: "NAV_LOITER_TIME",
    20: "NAV_RETURN_TO_LAUNCH", 21: "NAV_LAND", 22: "NAV_TAKEOFF", 31: "NAV_LOITER_TO_ALT",
    80: "NAV_ROI", 82: "NAV_SPLINE_WAYPOINT", 84: "NAV_VTOL_TAKEOFF", 85: "NAV_VTOL_LAND",
    92: "NAV_GUIDED_ENABLE", 93: "NAV_DELAY", 112: "CONDITION_DELAY",
    113: "CONDITION_CHANGE_ALT", 114: "CONDITION_DISTANCE", 115: "CONDITION_YAW",
    176: "DO_SET_MODE", 177: "DO_JUMP", 178: "DO_CHANGE_SPEED", 179: "DO_SET_HOME",
    181: "DO_SET_RELAY", 182: "DO_REPEAT_RELAY", 183: "DO_SET_SERVO", 184: "DO_REPEAT_SERVO",
    189: "DO_LAND_START", 195: "DO_SET_ROI_LOCATION", 197: "DO_SET_ROI_NONE",
    200: "DO_CONTROL_VIDEO", 201: "DO_SET_ROI", 202: "DO_DIGICAM_CONFIGURE",
    203: "DO_DIGICAM_CONTROL", 205: "DO_MOUNT_CONTROL", 206: "DO_SET_CAM_TRIGG_DIST",
    211: "DO_GRIPPER", 213: "DO_GUIDED_LIMITS", 2000: "IMAGE_START_CAPTURE",
    2001: "IMAGE_STOP_CAPTURE", 2500: "VIDEO_START_CAPTURE", 2501: "VIDEO_STOP_CAPTURE",
    530: "SET_CAMERA_MODE", 531: "SET_CAMERA_ZOOM",
}

#: MAV_FRAME ids whose x/y are latitude/longitude in degrees.
GLOBAL_FRAMES = {0: "GLOBAL", 3: "GLOBAL_RELATIVE_ALT", 5: "GLOBAL_INT",
                 6: "GLOBAL_RELATIVE_ALT_INT", 10: "GLOBAL_TERRAIN_ALT",
                 11: "GLOBAL_TERRAIN_ALT_INT"}
_LOCAL_FRAMES = {1: "LOCAL_NED", 2: "MISSION", 4: "LOCAL_ENU", 7: "LOCAL_OFFSET_NED",
                 8: "BODY_NED", 9: "BODY_OFFSET_NED", 20: "LOCAL_FRD", 21: "LOCAL_FLU"}

_NAV_LAST = 95                              # MAV_CMD_NAV_* ids are 16..95

#: Consecutive points closer than this (m, in the local frame) are one point: the later one
#: is merged into the earlier and listed in ``Mission.skipped`` (``name="REPEAT"``).  Five
#: centimetres is a few units of MAVLink's integer position resolution (1e-7 deg, 1.1 cm).
MERGE_DISTANCE = 0.05
#: A mission whose local flat (tangent-plane) frame misplaces a point by more than this
#: (m) is loaded with a warning naming the error (see :func:`flat_frame_error`).
FLAT_FRAME_WARN = 1.0
#: The QGroundControl ``.plan`` versions read: the file's ``version`` and its mission's.
PLAN_VERSIONS = (1,)
PLAN_MISSION_VERSIONS = (1, 2)
_WPL_HEADER = "QGC WPL 110"
_WPL_COLUMNS = ("INDEX", "CURRENT_WP", "COORD_FRAME", "COMMAND", "PARAM1", "PARAM2",
                "PARAM3", "PARAM4", "LATITUDE", "LONGITUDE", "ALTITUDE", "AUTOCONTINUE")
_WPL_INT = {0, 1, 2, 3, 11}
_CSV_LAT = ("lat", "latitude")
_CSV_LON = ("lon", "lng", "long", "longitude")
_GPX_KINDS = ("trkpt", "rtept", "wpt")
_SURVEYS = ("survey", "CorridorScan")


def _cmd_name(cmd):
    return MAV_CMD.get(cmd, f"MAV_CMD {cmd}")


# ----------------------------------------------------------------------------
# geodetic <-> local NED
# ----------------------------------------------------------------------------
def _ecef(phi, lam):
    """ECEF position (m) of points on the ellipsoid at geodetic latitude/longitude (rad)."""
    s = np.sin(phi)
    n = WGS84_A / np.sqrt(1.0 - _E2 * s * s)
    c = np.cos(phi)
    return np.stack([n * c * np.cos(lam), n * c * np.sin(lam), n * (1.0 - _E2) * s])


def _frame(phi0, lam0):
    """Unit vectors north, east, down (ECEF) at the origin."""
    sp, cp, sl, cl = math.sin(phi0), math.cos(phi0), math.sin(lam0), math.cos(lam0)
    north = np.array([-sp * cl, -sp * sl, cp])
    east = np.array([-sl, cl, 0.0])
    down = np.array([-cp * cl, -cp * sl, -sp])
    return north, east, down


def _ned(lat, lon, lat0, lon0):
    """(x, y, facing) for degree arrays; facing: the point's vertical is < 90 deg from the origin's."""
    phi, lam = np.radians(lat), np.radians(lon)
    phi0, lam0 = math.radians(lat0), math.radians(lon0)
    north, east, down = _frame(phi0, lam0)
    d = _ecef(phi, lam) - _ecef(np.array(phi0), np.array(lam0)).reshape((3,) + (1,) * phi.ndim)
    x = np.tensordot(north, d, axes=1)
    y = np.tensordot(east, d, axes=1)
    up = np.stack([np.cos(phi) * np.cos(lam), np.cos(phi) * np.sin(lam), np.sin(phi)])
    facing = np.tensordot(-down, up, axes=1) > 0.0
    return x, y, facing


def _check_latlon(lat, lon):
    """Index and message of the first bad latitude/longitude, or None."""
    for name, v, lim in (("latitude", lat, 90.0), ("longitude", lon, 180.0)):
        bad = ~np.isfinite(v) | (np.abs(v) > lim)
        if bad.any():
            k = int(np.flatnonzero(bad.ravel())[0])
            val = float(v.ravel()[k])
            why = "is not finite" if not math.isfinite(val) else f"is outside [-{lim:g}, {lim:g}] deg"
            return k, f"{name} {val!r} {why}"
    return None


def _origin_pair(origin):
    try:
        o = as_real_array("origin", origin)
    except (TypeError, ValueError):
        raise ValueError(f"origin={origin!r} is not a (lat, lon) pair of numbers") from None
    if o.shape != (2,):
        raise ValueError(f"origin={origin!r} has shape {o.shape}; a (lat, lon) pair is required")
    bad = _check_latlon(o[:1], o[1:])
    if bad is not None:
        raise ValueError(f"origin={origin!r}: {bad[1]}")
    return float(o[0]), float(o[1])


def _as_degrees(lat, lon):
    for name, v in (("lat", lat), ("lon", lon)):
        if np.size(v) and not isinstance(v, np.ndarray):
            try:
                as_real_array(name, v)          # no booleans or strings taken as degrees
            except ValueError as e:
                raise ValueError(f"lat and lon must be numbers or arrays of numbers: {e}") from None
    try:
        la = np.asarray(lat, dtype=np.float64)
        lo = np.asarray(lon, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("lat and lon must be numbers or arrays of numbers") from None
    for name, v in (("lat", lat), ("lon", lon)):
        if isinstance(v, np.ndarray) and v.dtype.kind not in "iuf":
            raise ValueError(f"lat and lon must be numbers or arrays of numbers; {name} has "
                             f"dtype {v.dtype}")
    try:
        la, lo = np.broadcast_arrays(la, lo)
    except ValueError:
        raise ValueError(f"lat with shape {la.shape} and lon with shape {lo.shape} do not broadcast") from None
    return la, lo


def _out(a):
    return float(a) if a.ndim == 0 else a


def to_ned(lat, lon, origin=None):
    """Local north/east coordinates (m) of WGS-84 positions: geodetic -> ECEF -> NED.

    Each position, taken on the ellipsoid (height 0), is converted to Earth-centred
    Earth-fixed coordinates, ``X = N cos(lat) cos(lon)``, ``Y = N cos(lat) sin(lon)``,
    ``Z = N (1 - e^2) sin(lat)`` with ``N = a / sqrt(1 - e^2 sin^2(lat))``, and the
    offset from the origin is projected onto the origin's north and east unit vectors
    (the down component is dropped: ``x``, ``y`` are coordinates in the tangent plane).

    Parameters
    ----------
    lat, lon : float or array_like
        Latitude in [-90, 90] and longitude in [-180, 180] (degrees), broadcast together.
    origin : (float, float), optional
        ``(lat, lon)`` of the frame's origin (degrees); default: the first position.

    Returns
    -------
    x, y : float or numpy.ndarray
        North and east (m), floats for scalar input.

    Raises
    ------
    ValueError
        A NaN/inf or out-of-range latitude or longitude (index named), or a position 90 deg
        or more from the origin (its vertical points away from the origin's, so the tangent
        plane cannot represent it one to one).

    Examples
    --------
    >>> x, y = to_ned([60.0, 60.0 + 1 / 60], [10.0, 10.0])   # one arc-minute of latitude
    >>> print(f"{x[1]:.3f} {abs(y[1]):.3f}")
    1856.874 0.000
    >>> x, y = to_ned(0.0, 0.001, origin=(0.0, 0.0))          # 0.001 deg of longitude
    >>> print(f"{x:.4f} {y:.4f}")
    0.0000 111.3195
    """
    la, lo = _as_degrees(lat, lon)
    if la.size == 0:
        raise ValueError("lat and lon are empty; at least one position is required")
    bad = _check_latlon(la, lo)
    if bad is not None:
        raise ValueError(f"position {bad[0]}: {bad[1]}")
    if origin is None:
        lat0, lon0 = float(la.ravel()[0]), float(lo.ravel()[0])
    else:
        lat0, lon0 = _origin_pair(origin)
    x, y, facing = _ned(la, lo, lat0, lon0)
    if not np.all(facing):
        k = int(np.flatnonzero(~facing.ravel())[0])
        raise ValueError(f"position {k} ({float(la.ravel()[k])!r}, {float(lo.ravel()[k])!r}) is 90 deg or "
                         f"more from the origin ({lat0!r}, {lon0!r}); the local tangent plane cannot "
                         "represent it")
    return _out(x), _out(y)


def to_geodetic(x, y, origin):
    """WGS-84 latitude/longitude (degrees) of local north/east coordinates: the inverse of :func:`to_ned`.

    The point of the ellipsoid whose tangent-plane coordinates at ``origin`` are
    ``(x, y)`` lies on the line through ``origin + x north + y east`` along the origin's
    vertical; its down offset ``d`` solves the ellipsoid's quadratic equation exactly (the
    root on the origin's side), and its latitude follows in closed form from
    ``tan(lat) = Z / ((1 - e^2) sqrt(X^2 + Y^2))`` (exact on the ellipsoid).

    Parameters
    ----------
    x, y : float or array_like
        North and east (m), broadcast together, finite.
    origin : (float, float)
        ``(lat, lon)`` of the frame's origin (degrees).

    Returns
    -------
    lat, lon : float or numpy.ndarray
        Degrees, longitude in [-180, 180]; floats for scalar input.

    Raises
    ------
    ValueError
        NaN/inf coordinates, a bad origin, or a point outside the Earth's outline seen
        along the origin's vertical (thousands of km away).

    Examples
    --------
    >>> lat, lon = to_geodetic(1000.0, -500.0, origin=(31.12, 120.971))
    >>> x, y = to_ned(lat, lon, origin=(31.12, 120.971))
    >>> print(f"{lat:.7f} {lon:.7f} {x:.6f} {y:.6f}")
    31.1290193 120.9657576 1000.000000 -500.000000
    """
    lat0, lon0 = _origin_pair(origin)
    try:
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        xa, ya = np.broadcast_arrays(xa, ya)
    except (TypeError, ValueError):
        raise ValueError("x and y must be numbers or arrays of numbers of broadcastable shapes") from None
    for name, v in (("x", xa), ("y", ya)):
        bad = ~np.isfinite(v)
        if bad.any():
            k = int(np.flatnonzero(bad.ravel())[0])
            raise ValueError(f"{name}[{k}]={float(v.ravel()[k])!r} is not finite")
    phi0, lam0 = math.radians(lat0), math.radians(lon0)
    north, east, down = _frame(phi0, lam0)
    p0 = _ecef(np.array(phi0), np.array(lam0))
    q = (p0.reshape((3,) + (1,) * xa.ndim) + north.reshape((3,) + (1,) * xa.ndim) * xa
         + east.reshape((3,) + (1,) * xa.ndim) * ya)
    scale = np.array([WGS84_A, WGS84_A, _B]).reshape((3,) + (1,) * xa.ndim)
    qs = q / scale
    ds = down.reshape((3,) + (1,) * xa.ndim) / scale
    A = np.sum(ds * ds, axis=0)
    Bh = np.sum(qs * ds, axis=0)
    c = np.sum(qs * qs, axis=0) - 1.0
    disc = Bh * Bh - A * c
    if np.any(disc < 0.0):
        k = int(np.flatnonzero((disc < 0.0).ravel())[0])
        raise ValueError(f"point {k} ({float(xa.ravel()[k])!r}, {float(ya.ravel()[k])!r}) m is outside "
                         "the Earth's outline seen along the origin's vertical; it has no latitude/longitude")
    sq = np.sqrt(disc)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(Bh < 0.0, c / (-Bh + sq), (-Bh - sq) / A)   # the upper root, without cancellation
    p = q + down.reshape((3,) + (1,) * xa.ndim) * d
    lat = np.degrees(np.arctan2(p[2], (1.0 - _E2) * np.hypot(p[0], p[1])))
    lon = np.degrees(np.arctan2(p[1], p[0]))
    return _out(lat), _out(lon)


# ----------------------------------------------------------------------------
# Mission
# ----------------------------------------------------------------------------
class Skipped(NamedTuple):
    """A mission item that did not become a point: where it is and why.

    Attributes
    ----------
    line : int
        Line of the file (1-based) where the item is (a ``.plan`` item: where it starts).
    index : int or None
        The item's mission sequence number (``INDEX`` of a ``.waypoints`` line; for a
        ``.plan``: 0 for home, 1, 2, ... for the items); None if it has none.
    command : int or None
        MAV_CMD id (16 for the home position).
    name : str
        ``"HOME"``, the MAV_CMD name (``"DO_CHANGE_SPEED"``) or what was replaced.
    reason : str
        Why it is not a point of the path.
    """

    line: int
    index: int | None
    command: int | None
    name: str
    reason: str


def _finite_positive(name, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name}={value!r} must be a finite number > 0")
    return float(value)


def _pairs(name, pairs, n, what, nan=False):
    """``(k, value)`` pairs with k increasing in [0, n) and value > 0 (or NaN if allowed)."""
    try:
        out = tuple((k, float(v)) for k, v in pairs)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={pairs!r} must be a sequence of (waypoint index, value) pairs") from None
    last = -1
    for k, v in out:
        if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)) or not last < k < n:
            raise ValueError(f"{name}: waypoint index {k!r} must be an integer in ({last}, {n}) (increasing, "
                             f"{n} points)")
        if not ((nan and math.isnan(v)) or (math.isfinite(v) and v > 0.0)):
            raise ValueError(f"{name}: value {v!r} at waypoint {k} must be {what}")
        last = int(k)
    return tuple((int(k), v) for k, v in out)


class _MissionDefault:
    def __repr__(self):
        return "<the mission's turn_radius>"


_MISSION = _MissionDefault()
_WAYPOINT_RE = re.compile(r"\bwaypoint (\d+)")
_LEG_RE = re.compile(r"(\bfrom waypoint \d+ \(line \d+\) to )(\d+)\b")
_POINTS_RE = re.compile(r"\bpoints\[(\d+)\]")


@dataclass(frozen=True, eq=False, repr=False)
class Mission:
    """A mission read from a file: its points in the local NED frame and where they came from.

    Made by :func:`load`; ``path()`` is the :class:`usvlos.paths.Waypoints` path through
    the points.  ``load(..., turn_radius=R)`` stores ``R`` here and builds the path once,
    so a radius that does not fit is reported when the file is loaded.

    Attributes
    ----------
    points : numpy.ndarray, shape (n, 2)
        North, east (m) of each point relative to ``origin`` (read-only).
    latlon : numpy.ndarray, shape (n, 2)
        Latitude, longitude (degrees, WGS-84) as read from the file (read-only).
    origin : (float, float)
        ``(lat, lon)`` of the NED frame's origin (degrees).
    source : str
        The file, as given to :func:`load`.
    lines : numpy.ndarray of int, shape (n,)
        Line of the file (1-based) where each point is (read-only).
    skipped : tuple of Skipped
        Mission items that are not points (home unless included, DO_* commands, ...), in
        mission order (home first).
    home : (float, float) or None
        Home position ``(lat, lon)`` of a ``.waypoints`` or ``.plan`` file; None if the
        file has none or it is unset (0, 0).
    turn_radius : float or None
        Default fillet radius of :meth:`path` (m); None: sharp corners.
    format : str
        ``"waypoints"``, ``"plan"``, ``"csv"`` or ``"gpx"``.
    acceptance_radii : numpy.ndarray, shape (n,)
        Acceptance radius of each point (m, read-only): ``NAV_WAYPOINT`` param 2 where it
        is > 0, NaN where the item says 0 (the vehicle's default, e.g. ArduPilot's
        ``WP_RADIUS``) or the point is not a mission waypoint (home, CSV, GPX). Default:
        all NaN.
    speed_schedule : tuple of (int, float)
        ``(k, U)`` pairs, ``k`` increasing: from waypoint ``k`` on (the leg that ends at
        ``points[k]`` and the later ones) the speed is ``U`` m/s (NaN: back to the
        vehicle's default), from the mission's ``DO_CHANGE_SPEED`` items; several at one
        waypoint: the last one.
    holds : tuple of (int, float)
        ``(k, seconds)`` pairs, ``k`` increasing: the vehicle stops at ``points[k]`` for
        that long (``NAV_WAYPOINT`` param 1, or a ``NAV_LOITER_TIME`` kept with
        ``commands=``).

    Examples
    --------
    >>> xy = np.array([(0.0, 0.0), (100.0, 0.0), (100.0, 50.0)])
    >>> lat, lon = to_geodetic(xy[:, 0], xy[:, 1], origin=(31.12, 120.971))
    >>> m = Mission(points=xy, latlon=np.c_[lat, lon], origin=(31.12, 120.971),
    ...             source="by hand", lines=[1, 2, 3])
    >>> print(m.path(turn_radius=10.0).nseg, f"{m.path().length:.1f}")
    3 150.0
    """

    points: np.ndarray
    latlon: np.ndarray
    origin: tuple
    source: str
    lines: np.ndarray
    skipped: tuple = ()
    home: tuple | None = None
    turn_radius: float | None = None
    format: str = ""
    acceptance_radii: np.ndarray | None = None
    speed_schedule: tuple = ()
    holds: tuple = ()
    _path: Waypoints = field(init=False, repr=False)

    def __post_init__(self):
        pts = np.array(self.points, dtype=np.float64)
        ll = np.array(self.latlon, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"points has shape {pts.shape}; an (n, 2) array is required")
        if ll.shape != pts.shape:
            raise ValueError(f"latlon has shape {ll.shape}; it must match points {pts.shape}")
        lines = np.array(self.lines)
        if lines.shape != (pts.shape[0],) or (lines.size and not np.issubdtype(lines.dtype, np.integer)):
            raise ValueError(f"lines must be {pts.shape[0]} integers, one per point; got {self.lines!r}")
        lines = lines.astype(np.int64)
        skipped = tuple(self.skipped)
        if not all(isinstance(s, Skipped) for s in skipped):
            raise ValueError("skipped must hold Skipped records")
        n = pts.shape[0]
        radii = np.full(n, np.nan) if self.acceptance_radii is None else np.array(
            self.acceptance_radii, dtype=np.float64)
        if radii.shape != (n,) or np.any(radii[~np.isnan(radii)] <= 0.0) or np.any(np.isinf(radii)):
            raise ValueError(f"acceptance_radii must be {n} radii, one per point, each > 0 m or NaN "
                             f"(the vehicle's default); got {self.acceptance_radii!r}")
        object.__setattr__(self, "speed_schedule", _pairs("speed_schedule", self.speed_schedule, n,
                                                          "a speed > 0 m/s or NaN (default)", nan=True))
        object.__setattr__(self, "holds", _pairs("holds", self.holds, n, "a hold time > 0 s"))
        for a in (pts, ll, lines, radii):
            a.flags.writeable = False
        object.__setattr__(self, "acceptance_radii", radii)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "latlon", ll)
        object.__setattr__(self, "origin", _origin_pair(self.origin))
        object.__setattr__(self, "source", str(self.source))
        object.__setattr__(self, "lines", lines)
        object.__setattr__(self, "skipped", skipped)
        if self.home is not None:
            object.__setattr__(self, "home", _origin_pair(self.home))
        object.__setattr__(self, "_path", self._build(self.turn_radius))
        object.__setattr__(self, "turn_radius", self._path.turn_radius)

    def _build(self, turn_radius):
        try:
            return Waypoints(self.points, turn_radius=turn_radius)
        except ValueError as exc:
            raise ValueError(self._where(str(exc))) from exc

    def _where(self, msg):
        """Prefix a Waypoints message with the file and add the source line of each waypoint."""
        n = self.lines.shape[0]
        first = []

        def line(k):
            k = int(k)
            if 0 <= k < n:
                first.append(int(self.lines[k]))
                return f" (line {int(self.lines[k])})"
            return ""

        msg = _WAYPOINT_RE.sub(lambda m: m.group(0) + line(m.group(1)), msg)
        msg = _LEG_RE.sub(lambda m: m.group(0) + line(m.group(2)), msg)
        msg = _POINTS_RE.sub(lambda m: m.group(0) + line(m.group(1)), msg)
        where = f"{self.source!r} line {first[0]}" if first else repr(self.source)
        note = " (waypoint k is mission.points[k])" if first else ""
        return f"{where}: {msg}{note}"

    def path(self, turn_radius=_MISSION) -> Waypoints:
        """The :class:`usvlos.paths.Waypoints` path through the mission's points.

        Parameters
        ----------
        turn_radius : float or None, optional
            Fillet radius (m); None for sharp corners; omitted: the mission's
            ``turn_radius`` (the one given to :func:`load`).

        Raises
        ------
        ValueError
            The Waypoints error (e.g. a radius that does not fit between legs), naming the
            file and the source line of the waypoints concerned.

        Examples
        --------
        >>> m = load(EXAMPLE_DIR / "lake.waypoints")
        >>> print(f"{m.path().length:.1f} {m.path(turn_radius=5.0).length:.1f}")
        1080.0 1067.1
        """
        if turn_radius is _MISSION:
            return self._path
        return self._build(turn_radius)

    def radii(self, default):
        """The acceptance radius of each point (m): the item's own, ``default`` where it says
        0 (the vehicle's default: ArduPilot's ``WP_RADIUS``, 2 m unless set).

        Examples
        --------
        >>> m = Mission(points=[(0.0, 0.0), (100.0, 0.0)], latlon=[(31.12, 120.971), (31.1209, 120.971)],
        ...             origin=(31.12, 120.971), source="by hand", lines=[1, 2],
        ...             acceptance_radii=[np.nan, 5.0])
        >>> m.radii(2.0).tolist()
        [2.0, 5.0]
        """
        d = _finite_positive("default", default)
        return np.where(np.isnan(self.acceptance_radii), d, self.acceptance_radii)

    def follow(self, default, finish_line=True):
        """The waypoint mode's rule for this mission: a
        :class:`usvlos.waypoints.WaypointRadii` with one radius per point of :meth:`path`
        (:meth:`radii`: the item's own, ``default`` where it leaves it to the vehicle).

        The rule follows the straight legs between the points: refused (ValueError) when the
        mission's path has fillets (``turn_radius``), and when the mission holds at a point
        (the waypoint mode does not stop), naming the point and its line.

        Parameters
        ----------
        default : float
            The vehicle's acceptance radius, m (ArduPilot's ``WP_RADIUS``, 2 m unless set).
        finish_line : bool
            Also accept a waypoint once past its finish line (ArduPilot does).

        Examples
        --------
        >>> m = Mission(points=[(0.0, 0.0), (100.0, 0.0), (100.0, 50.0)],
        ...             latlon=[(31.12, 120.971), (31.1209, 120.971), (31.1209, 120.9715)],
        ...             origin=(31.12, 120.971), source="by hand", lines=[1, 2, 3],
        ...             acceptance_radii=[np.nan, 5.0, np.nan])
        >>> m.follow(2.0).radii
        (2.0, 5.0, 2.0)
        """
        from usvlos.waypoints import WaypointRadii

        radii = self.radii(default)
        if self.turn_radius is not None:
            raise ValueError(f"{self.source!r}: the mission's path has fillets (turn_radius="
                             f"{self.turn_radius!r}); the waypoint mode follows the straight legs: "
                             "load it with turn_radius=None")
        if self.holds:
            k, t = self.holds[0]
            raise ValueError(f"{self.source!r} line {int(self.lines[k])}: the mission holds "
                             f"{t:g} s at waypoint {k}; the waypoint mode does not stop at a "
                             "waypoint (follow it without the holds, or split the mission there)")
        rule = WaypointRadii(tuple(float(r) for r in radii), finish_line=finish_line)
        rule.check_path(self._path)
        return rule

    def speeds(self, cruise):
        """The desired speed on the way to each point (m/s): ``cruise`` (the vehicle's
        default) until the first entry of ``speed_schedule``, then each entry's speed
        from its waypoint on (NaN entries: back to ``cruise``).

        Examples
        --------
        >>> m = load(EXAMPLE_DIR / "lake.waypoints")
        >>> m.speeds(2.0).tolist()
        [2.0, 1.5, 1.5, 1.5, 1.5, 1.5, 1.5, 1.5]
        """
        c = _finite_positive("cruise", cruise)
        out = np.full(self.points.shape[0], c)
        for k, v in self.speed_schedule:
            out[k:] = c if math.isnan(v) else v
        return out

    def to_frame(self) -> pd.DataFrame:
        """The points as a table: ``line, lat, lon, x, y``.

        Examples
        --------
        >>> m = load(EXAMPLE_DIR / "lake.waypoints")
        >>> df = m.to_frame()
        >>> print(df.columns.tolist(), df.line[1], f"{df.x[1]:.2f} {df.y[1]:.2f}")
        ['line', 'lat', 'lon', 'x', 'y'] 5 207.85 120.00
        """
        return pd.DataFrame({"line": self.lines, "lat": self.latlon[:, 0], "lon": self.latlon[:, 1],
                             "x": self.points[:, 0], "y": self.points[:, 1]})

    def __repr__(self):
        return (f"Mission(source={self.source!r}, format={self.format!r}, n_points={self.points.shape[0]}, "
                f"skipped={len(self.skipped)}, origin={self.origin!r}, turn_radius={self.turn_radius!r})")


# ----------------------------------------------------------------------------
# reading: common parts
# ----------------------------------------------------------------------------
class _Parsed:
    """What a reader found: points (lat, lon, line), skipped items, home."""

    def __init__(self, fmt):
        self.fmt = fmt
        self.lat = []
        self.lon = []
        self.lines = []
        self.items = []           # (mission index, MAV_CMD) of each point, None if none
        self.radii = []           # acceptance radius of each point (m), NaN: the vehicle's default
        self.hold = []            # hold time at each point (s)
        self.speeds = []          # (points read before the item, speed m/s or NaN = default)
        self.skipped = []
        self.home = None          # (lat, lon, line, index) or None
        self.nlines = 1

    def add(self, lat, lon, line, index=None, command=None, radius=math.nan, hold=0.0):
        self.lat.append(lat)
        self.lon.append(lon)
        self.lines.append(line)
        self.items.append((index, command))
        self.radii.append(radius)
        self.hold.append(hold)


def _at(src, line):
    return f"{src!r} line {line}"


def _fmt_ll(lat, lon):
    return f"({lat:.8g}, {lon:.8g})"


def _check_position(src, line, lat, lon, what="position"):
    """Finite, in range; raises naming the line."""
    for name, v, lim in (("latitude", lat, 90.0), ("longitude", lon, 180.0)):
        if not math.isfinite(v):
            raise ValueError(f"{_at(src, line)}: {what} {name} {v!r} is not finite; a number of degrees "
                             "is required")
        if abs(v) > lim:
            hint = " (are latitude and longitude swapped?)" if name == "latitude" and abs(lon) <= 90.0 else ""
            raise ValueError(f"{_at(src, line)}: {what} {name} {v!r} is outside [-{lim:g}, {lim:g}] "
                             f"deg{hint}")


def _read_text(src, raw):
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ValueError(f"{_at(src, line)}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None


def _number(v):
    """A JSON value as a float, or None if it is not a number (null, bool, string, ...)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v)


def _warn_item(src, line, what, name, msg):
    warnings.warn(f"{_at(src, line)}: {what} {name}: {msg}", UserWarning, stacklevel=6)


def _waypoint_semantics(src, line, what, name, cmd, params):
    """Acceptance radius (m, NaN: default) and hold time (s) of a kept item."""
    p1, p2 = params[0], params[1]
    radius, hold = math.nan, 0.0
    if cmd in (16, 19):
        # NAV_WAYPOINT param 1 hold (s), param 2 acceptance radius (m); NAV_LOITER_TIME
        # param 1 the loiter time (s)
        if p1 is not None and not math.isfinite(p1):
            raise ValueError(f"{_at(src, line)}: {what} {name} has param1 (hold time) {p1!r}; a "
                             "finite number of seconds is required")
        if p1 is not None and p1 < 0.0:
            _warn_item(src, line, what, name, f"hold time param1={p1!r} s is negative; ArduPilot Rover "
                       "holds 0 s then, and so does usvlos")
        elif p1 is not None:
            hold = float(p1)
    if cmd == 16 and p2 is not None:
        if not math.isfinite(p2) or p2 < 0.0:
            raise ValueError(f"{_at(src, line)}: {what} {name} has param2 (acceptance radius) {p2!r}; "
                             "a radius >= 0 m is required (0: the vehicle's default)")
        if p2 > 0.0:
            radius = float(p2)
    if cmd in (17, 18):
        kind = "for ever (the items after it are never reached)" if cmd == 17 else (
            f"for {_show_int(p1)} turn(s) on a circle")
        _warn_item(src, line, what, name, f"ArduPilot loiters here {kind}; usvlos passes it as a plain "
                   "waypoint (loiters are not simulated)")
    return radius, hold


def _change_speed(p, src, line, what, name, params):
    """DO_CHANGE_SPEED: param 1 speed type, param 2 speed (m/s; -1 no change, -2 default),
    param 3 throttle (%; -1 no change). Adds to the speed schedule or warns."""
    kind, speed, throttle = params[0], params[1], params[2]
    if throttle is not None and throttle not in (-1.0, -2.0, 0.0):
        _warn_item(src, line, what, name, f"throttle param3={throttle!r} % is not honoured (usvlos "
                   "commands speeds, not throttle)")
    if speed is None or speed == -1.0:
        return "speed -1: no change"
    if kind is not None and kind not in (0.0, 1.0):
        _warn_item(src, line, what, name, f"speed type param1={kind!r} (2: climb, 3: descent) is not a "
                   f"horizontal speed; the speed {speed!r} m/s is not honoured")
        return "a climb/descent speed: not honoured"
    if speed == -2.0:
        p.speeds.append((len(p.lat), math.nan, line))
        return "back to the default speed (speed_schedule: NaN)"
    if not math.isfinite(speed) or speed <= 0.0:
        _warn_item(src, line, what, name, f"speed param2={speed!r} m/s is not honoured (> 0, -1 no "
                   "change or -2 default are)")
        return "speed not honoured"
    p.speeds.append((len(p.lat), float(speed), line))
    return f"sets the speed to {speed:g} m/s from the next waypoint on (Mission.speed_schedule)"


def _mission_item(p, src, line, index, cmd, frame, lat, lon, commands, what, params=None):
    """Keep or skip one mission item (.waypoints or .plan)."""
    name = _cmd_name(cmd)
    has_pos = not (lat == 0.0 and lon == 0.0)
    params = tuple(params) if params is not None else (None, None, None, None)
    label = what if what == f"item {index}" else f"item {index} ({what})"
    if cmd in commands:
        if frame not in GLOBAL_FRAMES:
            fname = _LOCAL_FRAMES.get(frame, "unknown")
            raise ValueError(f"{_at(src, line)}: {what} {name} ({cmd}) has frame {frame} ({fname}); its "
                             "position must be latitude/longitude in a global frame "
                             f"{sorted(GLOBAL_FRAMES)}")
        _check_position(src, line, lat, lon, f"{name}")
        if not has_pos and cmd == 22:
            p.skipped.append(Skipped(line, index, cmd, name, "navigation command without a position: takeoff at the current position "
                                     "(lat = lon = 0), no point to drive to"))
            return
        if not has_pos:
            raise ValueError(f"{_at(src, line)}: {what} {name} ({cmd}) is at latitude 0, longitude 0, which "
                             "ArduPilot reads as 'the current position'; usvlos cannot place it on the path")
        radius, hold = _waypoint_semantics(src, line, label, name, cmd, params)
        p.add(lat, lon, line, index, cmd, radius, hold)
        return
    if cmd == 177:
        target, times = params[0], params[1]
        reason = (f"jump to item {_show_int(target)}, {_show_int(times)} time(s) (-1: for ever), is not "
                  "expanded: the path goes through the items once")
        _warn_item(src, line, label, name, reason)
    elif cmd == 178:
        reason = ("not a navigation command: it changes a setting and adds no point; "
                  + _change_speed(p, src, line, label, name, params))
    elif cmd > _NAV_LAST:
        reason = "not a navigation command: it changes a setting or triggers an action and adds no point"
        if has_pos and math.isfinite(lat) and math.isfinite(lon):
            reason += f" (its position {_fmt_ll(lat, lon)} is a parameter)"
    elif cmd == 20:
        reason = "returns to home (or a rally point); the path ends at the last waypoint"
    elif not has_pos or not (math.isfinite(lat) and math.isfinite(lon)):
        reason = "navigation command without a position (lat = lon = 0: at the current position)"
    else:
        keep = tuple(sorted(set(commands) | {cmd}))
        reason = (f"the vehicle goes to {_fmt_ll(lat, lon)}, but only commands {tuple(sorted(commands))} "
                  f"become waypoints (commands={keep} keeps it as a plain waypoint)")
        if cmd == 17:
            _warn_item(src, line, label, name, "ArduPilot loiters here for ever: the items after it are "
                       "never reached; usvlos skips it")
    p.skipped.append(Skipped(line, index, cmd, name, reason))


def _show_int(v):
    return str(int(v)) if v is not None and math.isfinite(v) and float(v).is_integer() else repr(v)


_HOME_REASON = ("home position, not a waypoint: an ArduPilot Rover drives from where it is to the first "
                "waypoint (include_home=True makes it the first point)")


def _set_home(p, src, line, index, lat, lon, cmd=16):
    _check_position(src, line, lat, lon, "home")
    note = "" if cmd == 16 else f" (item 0 has command {cmd}, {_cmd_name(cmd)}; slot 0 is home)"
    if lat == 0.0 and lon == 0.0:
        p.skipped.append(Skipped(line, index, cmd, "HOME", "home position not set (0, 0)" + note))
        return
    p.home = (lat, lon, line, index)
    p.skipped.append(Skipped(line, index, cmd, "HOME", _HOME_REASON + note))


# ----------------------------------------------------------------------------
# .waypoints (QGC WPL 110)
# ----------------------------------------------------------------------------
def _read_waypoints(src, text, commands):
    p = _Parsed("waypoints")
    rows = text.splitlines()
    p.nlines = max(1, len(rows))
    header = rows[0].strip() if rows else ""
    if header != _WPL_HEADER:
        if header.startswith("QGC WPL"):
            why = f"version {header[7:].strip()!r} is not supported"
        elif header and header.split()[0].lstrip("-").isdigit():
            why = "the header is missing (line 1 looks like a mission item)"
        else:
            why = "this is not a QGC WPL mission file"
        raise ValueError(f"{_at(src, 1)}: header {rows[0][:40]!r}; expected {_WPL_HEADER!r}: {why}")
    expect = 0
    for ln, row in enumerate(rows[1:], start=2):
        if not row.strip() or row.lstrip().startswith("#"):
            continue                  # blank and comment lines (as MAVProxy reads them)
        cols = row.split()
        if len(cols) != len(_WPL_COLUMNS):
            raise ValueError(f"{_at(src, ln)}: {len(cols)} columns; a {_WPL_HEADER} line has "
                             f"{len(_WPL_COLUMNS)}: {' '.join(_WPL_COLUMNS)}")
        vals = []
        for k, (name, txt) in enumerate(zip(_WPL_COLUMNS, cols)):
            try:
                v = int(txt) if k in _WPL_INT else float(txt)
            except ValueError:
                kind = "an integer" if k in _WPL_INT else "a number"
                raise ValueError(f"{_at(src, ln)}: column {k + 1} {name} is {txt!r}, not {kind}") from None
            vals.append(v)
        index, _, frame, cmd = vals[0], vals[1], vals[2], vals[3]
        lat, lon = vals[8], vals[9]
        if index != expect:
            raise ValueError(f"{_at(src, ln)}: INDEX {index} where {expect} is expected; the items must be "
                             "numbered 0, 1, 2, ... in order (0 is home)")
        expect += 1
        if index == 0:
            # slot 0 is home whatever its command: NAV_WAYPOINT (16) as Mission Planner
            # writes it, 0 in some generated files, or the first item (often a takeoff)
            # of files whose planner did not reserve a home slot
            if frame not in GLOBAL_FRAMES:
                raise ValueError(f"{_at(src, ln)}: the home position has frame {frame}; a global frame "
                                 f"{sorted(GLOBAL_FRAMES)} is required")
            _set_home(p, src, ln, 0, lat, lon, cmd)
            continue
        _mission_item(p, src, ln, index, cmd, frame, lat, lon, commands, f"item {index}",
                      params=tuple(vals[4:8]))
    if expect == 0:
        raise ValueError(f"{_at(src, max(1, len(rows)))}: no mission items after the header (not even home)")
    return p


# ----------------------------------------------------------------------------
# .plan (QGroundControl JSON)
# ----------------------------------------------------------------------------
class _JObj(dict):
    """A JSON object that knows the line of its opening brace."""

    line = 0


class _JArr(list):
    """A JSON array that knows the line of its opening bracket."""

    line = 0


def _json_with_lines(text):
    newlines = [m.start() for m in re.finditer("\n", text)]

    def line_of(pos):
        return bisect_left(newlines, pos) + 1

    def parse_object(s_and_end, *args):
        obj, end = json.decoder.JSONObject(s_and_end, *args)
        out = _JObj(obj)
        out.line = line_of(s_and_end[1] - 1)
        return out, end

    def parse_array(s_and_end, scan_once):
        arr, end = json.decoder.JSONArray(s_and_end, scan_once)
        out = _JArr(arr)
        out.line = line_of(s_and_end[1] - 1)
        return out, end

    dec = json.JSONDecoder()
    dec.parse_object = parse_object
    dec.parse_array = parse_array
    dec.scan_once = json.scanner.py_make_scanner(dec)
    return dec.decode(text)


def _plan_simple(p, src, item, where, index, commands):
    line = item.line
    cmd = item.get("command")
    frame = item.get("frame")
    params = item.get("params")
    coord = item.get("coordinate")
    if coord is not None:
        params = _old_plan_params(src, item, where, coord, params)
    if isinstance(cmd, bool) or not isinstance(cmd, int):
        raise ValueError(f"{_at(src, line)}: {where} has command {cmd!r}; an integer MAV_CMD id is required")
    if isinstance(frame, bool) or not isinstance(frame, int):
        raise ValueError(f"{_at(src, line)}: {where} has frame {frame!r}; an integer MAV_FRAME id is required")
    if not isinstance(params, list) or len(params) != 7:
        raise ValueError(f"{_at(src, getattr(params, 'line', line))}: {where} has params {params!r}; a list "
                         "of 7 values (latitude and longitude at positions 4 and 5) is required")
    vals = [_number(v) for v in params[4:6]]
    if cmd in commands:
        for k, (name, v) in enumerate(zip(("latitude", "longitude"), vals)):
            if v is None:
                raise ValueError(f"{_at(src, params.line)}: {where} {_cmd_name(cmd)} has {name} params[{4 + k}]"
                                 f"={params[4 + k]!r}; a number of degrees is required")
    lat = vals[0] if vals[0] is not None else 0.0
    lon = vals[1] if vals[1] is not None else 0.0
    _mission_item(p, src, line, index, cmd, frame, lat, lon, commands, where,
                  params=tuple(_number(v) for v in params[:4]))


def _old_plan_params(src, item, where, coord, params):
    """The 7 params of an item of QGroundControl's older plan layouts: ``coordinate``
    ``[lat, lon, alt]`` with ``params`` of 4 values (mission version 2) or ``param1`` ..
    ``param4`` (version 1)."""
    line = getattr(coord, "line", item.line)
    if not isinstance(coord, list) or len(coord) != 3:
        raise ValueError(f"{_at(src, line)}: {where} has coordinate {coord!r}; [lat, lon, alt] is "
                         "expected")
    if params is None:
        keys = ("param1", "param2", "param3", "param4")
        missing = [k for k in keys if k not in item]
        if missing:
            raise ValueError(f"{_at(src, item.line)}: {where} has a coordinate but neither "
                             f"\"params\" nor {missing}")
        four = [item[k] for k in keys]
    elif isinstance(params, list) and len(params) == 4:
        four = list(params)
    elif isinstance(params, list) and len(params) == 7:
        return params                 # the current layout, with a leftover coordinate
    else:
        raise ValueError(f"{_at(src, getattr(params, 'line', item.line))}: {where} has a coordinate "
                         f"and params {params!r}; with a coordinate 4 params are expected")
    out = _JArr(four + list(coord))
    out.line = getattr(params, "line", line)
    return out


def _read_plan(src, text, commands, survey):
    p = _Parsed("plan")
    p.nlines = max(1, len(text.splitlines()))
    if not text.strip():
        raise ValueError(f"{_at(src, 1)}: the file is empty; a QGroundControl plan (JSON) is expected")
    try:
        doc = _json_with_lines(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{_at(src, exc.lineno)}: not valid JSON: {exc.msg} (column {exc.colno})") from None
    if not isinstance(doc, _JObj) or doc.get("fileType") != "Plan":
        got = doc.get("fileType") if isinstance(doc, dict) else type(doc).__name__
        raise ValueError(f"{_at(src, getattr(doc, 'line', 1))}: not a QGroundControl plan: \"fileType\" is "
                         f"{got!r}, \"Plan\" is expected")
    mission = doc.get("mission")
    if not isinstance(mission, _JObj):
        raise ValueError(f"{_at(src, doc.line)}: the plan has no \"mission\" object")
    for what, obj, known in (("the plan", doc, PLAN_VERSIONS),
                             ("its mission", mission, PLAN_MISSION_VERSIONS)):
        v = obj.get("version")
        if v not in known or isinstance(v, bool):
            warnings.warn(f"{_at(src, obj.line)}: {what} has version {v!r}; usvlos reads versions "
                          f"{list(known)} (the file may mean something else; check the points)",
                          UserWarning, stacklevel=4)
    items = mission.get("items")
    if not isinstance(items, _JArr):
        raise ValueError(f"{_at(src, mission.line)}: \"mission\" has no \"items\" list")
    home = mission.get("plannedHomePosition")
    if isinstance(home, dict) and "coordinate" in home:
        home = home["coordinate"]     # the older layout: an item holding a coordinate
    if home is not None:
        hl = getattr(home, "line", mission.line)
        if not isinstance(home, list) or len(home) < 2 or any(_number(v) is None for v in home[:2]):
            raise ValueError(f"{_at(src, hl)}: \"plannedHomePosition\" is {home!r}; [lat, lon, alt] is expected")
        _set_home(p, src, hl, 0, _number(home[0]), _number(home[1]))
    index = 1
    for k, item in enumerate(items):
        where = f"mission.items[{k}]"
        if not isinstance(item, _JObj):
            raise ValueError(f"{_at(src, getattr(item, 'line', items.line))}: {where} is {item!r}, not an object")
        kind = item.get("type")
        if kind == "SimpleItem":
            _plan_simple(p, src, item, where, index, commands)
            index += 1
        elif kind == "ComplexItem":
            ctype = item.get("complexItemType")
            if ctype not in _SURVEYS:
                raise ValueError(f"{_at(src, item.line)}: {where} is a ComplexItem {ctype!r}; only "
                                 f"{' and '.join(_SURVEYS)} complex items (TransectStyleComplexItem) can be read")
            tsc = item.get("TransectStyleComplexItem")
            if not isinstance(tsc, _JObj):
                raise ValueError(f"{_at(src, item.line)}: {where} ({ctype}) has no \"TransectStyleComplexItem\" "
                                 "object")
            sub = tsc.get("Items")
            vis = tsc.get("VisualTransectPoints")
            if not isinstance(sub, _JArr):
                raise ValueError(f"{_at(src, tsc.line)}: {where} ({ctype}) has no \"Items\" list (the mission "
                                 "items QGroundControl generated); save the plan again with QGroundControl")
            if survey == "items":
                for j, s in enumerate(sub):
                    w = f"{where}.TransectStyleComplexItem.Items[{j}]"
                    if not isinstance(s, _JObj) or s.get("type") != "SimpleItem":
                        raise ValueError(f"{_at(src, getattr(s, 'line', sub.line))}: {w} is not a SimpleItem")
                    _plan_simple(p, src, s, w, index, commands)
                    index += 1
            else:
                if not isinstance(vis, _JArr):
                    raise ValueError(f"{_at(src, tsc.line)}: {where} ({ctype}) has no \"VisualTransectPoints\" "
                                     "list; use survey='items'")
                for j, pt in enumerate(vis):
                    pl = getattr(pt, "line", vis.line)
                    if not isinstance(pt, list) or len(pt) < 2 or any(_number(v) is None for v in pt[:2]):
                        raise ValueError(f"{_at(src, pl)}: {where} VisualTransectPoints[{j}] is {pt!r}; "
                                         "[lat, lon] is expected")
                    lat, lon = _number(pt[0]), _number(pt[1])
                    _check_position(src, pl, lat, lon, "transect point")
                    p.add(lat, lon, pl)
                p.skipped.append(Skipped(sub.line, None, None, f"{ctype} Items",
                                         f"{len(sub)} generated mission items (mission indices {index}.."
                                         f"{index + len(sub) - 1}) replaced by the {len(vis)} "
                                         "VisualTransectPoints (survey='transects')"))
                index += len(sub)
        else:
            raise ValueError(f"{_at(src, item.line)}: {where} has type {kind!r}; \"SimpleItem\" or "
                             "\"ComplexItem\" is expected")
    return p


# ----------------------------------------------------------------------------
# .csv
# ----------------------------------------------------------------------------
def _csv_column(src, header, given, names, what, arg):
    stripped = [h.strip() for h in header]
    if given is not None:
        hits = [k for k, h in enumerate(stripped) if h == str(given).strip()]
        if not hits:
            raise ValueError(f"{_at(src, 1)}: no column {arg}={given!r}; the columns found are {stripped}")
    else:
        hits = [k for k, h in enumerate(stripped) if h.lower() in names]
        if not hits:
            raise ValueError(f"{_at(src, 1)}: no {what} column (looked for {', '.join(names)}, any case); the "
                             f"columns found are {stripped}; name it with {arg}='...'")
    if len(hits) > 1:
        raise ValueError(f"{_at(src, 1)}: {len(hits)} columns could be the {what}: "
                         f"{[stripped[k] for k in hits]}; name one with {arg}='...'")
    return hits[0]


def _read_csv(src, text, lat, lon, delimiter):
    p = _Parsed("csv")
    p.nlines = max(1, len(text.splitlines()))
    if not text.strip():
        raise ValueError(f"{_at(src, 1)}: the file is empty; a header line naming the latitude and longitude "
                         "columns is required")
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter)
    try:
        header = next(reader)
        if not any(h.strip() for h in header):
            raise ValueError(f"{_at(src, 1)}: line 1 is empty; it must name the columns")
        ilat = _csv_column(src, header, lat, _CSV_LAT, "latitude", "lat")
        ilon = _csv_column(src, header, lon, _CSV_LON, "longitude", "lon")
        if ilat == ilon:
            raise ValueError(f"{_at(src, 1)}: latitude and longitude are the same column {header[ilat]!r}")
        names = (header[ilat].strip(), header[ilon].strip())
        prev_end = reader.line_num
        for row in reader:
            ln = prev_end + 1
            prev_end = reader.line_num
            if not row or (len(row) == 1 and not row[0].strip()):
                continue
            if len(row) != len(header):
                raise ValueError(f"{_at(src, ln)}: {len(row)} fields; the header has {len(header)}")
            vals = []
            for k, name in zip((ilat, ilon), names):
                txt = row[k].strip()
                try:
                    v = float(txt)
                except ValueError:
                    raise ValueError(f"{_at(src, ln)}: column {name!r} is {row[k]!r}, not a number") from None
                vals.append(v)
            _check_position(src, ln, vals[0], vals[1])
            p.add(vals[0], vals[1], ln)
    except csv.Error as exc:
        raise ValueError(f"{_at(src, reader.line_num)}: not valid CSV: {exc}") from None
    return p


# ----------------------------------------------------------------------------
# .gpx
# ----------------------------------------------------------------------------
def _parse_xml(src, raw):
    """An ElementTree root and the line of each element's start tag (document order)."""
    builder = ET.TreeBuilder()
    parser = xml.parsers.expat.ParserCreate(namespace_separator="}")
    starts = []

    def qname(tag):
        return "{" + tag if "}" in tag else tag

    def start(tag, attrs):
        starts.append(parser.CurrentLineNumber)
        builder.start(qname(tag), {qname(k): v for k, v in attrs.items()})

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: builder.end(qname(tag))
    parser.CharacterDataHandler = builder.data
    parser.buffer_text = True
    try:
        parser.Parse(raw, True)
    except xml.parsers.expat.ExpatError as exc:
        raise ValueError(f"{_at(src, exc.lineno)}: not well-formed XML: "
                         f"{xml.parsers.expat.ErrorString(exc.code)} (column {exc.offset + 1})") from None
    root = builder.close()
    return root, list(zip(root.iter(), starts))


def _read_gpx(src, raw, kind):
    p = _Parsed("gpx")
    p.nlines = max(1, len(raw.splitlines()))
    if not raw.strip():
        raise ValueError(f"{_at(src, 1)}: the file is empty; a GPX document is expected")
    root, elements = _parse_xml(src, raw)
    ns = root.tag[: root.tag.index("}") + 1] if root.tag.startswith("{") else ""
    if root.tag[len(ns):] != "gpx":
        raise ValueError(f"{_at(src, elements[0][1])}: the root element is <{root.tag[len(ns):]}>, not <gpx>")
    found = {k: [(el, ln) for el, ln in elements if el.tag == ns + k] for k in _GPX_KINDS}
    present = [k for k in _GPX_KINDS if found[k]]
    if kind is None:
        if not present:
            raise ValueError(f"{src!r} lines 1-{p.nlines}: no trkpt, rtept or wpt elements")
        if len(present) > 1:
            counts = ", ".join(f"{len(found[k])} {k} (first at line {found[k][0][1]})" for k in present)
            raise ValueError(f"{_at(src, found[present[0]][0][1])}: the file holds {counts}; choose one "
                             f"with gpx={present[0]!r} (or {', '.join(repr(k) for k in present[1:])})")
        kind = present[0]
    elif not found[kind]:
        raise ValueError(f"{src!r} lines 1-{p.nlines}: no {kind} elements (found: "
                         f"{', '.join(f'{len(found[k])} {k}' for k in present) or 'none'})")
    for el, ln in found[kind]:
        vals = []
        for name in ("lat", "lon"):
            txt = el.get(name)
            if txt is None:
                raise ValueError(f"{_at(src, ln)}: <{kind}> has no {name!r} attribute")
            try:
                vals.append(float(txt.strip()))
            except ValueError:
                raise ValueError(f"{_at(src, ln)}: <{kind}> {name}={txt!r} is not a number") from None
        _check_position(src, ln, vals[0], vals[1])
        p.add(vals[0], vals[1], ln)
    return p


# ----------------------------------------------------------------------------
# load
# ----------------------------------------------------------------------------
def _commands_set(commands):
    try:
        cs = tuple(commands)
    except TypeError:
        raise ValueError(f"commands={commands!r} must be a sequence of MAV_CMD ids (integers)") from None
    if not cs or not all(isinstance(c, (int, np.integer)) and not isinstance(c, bool) for c in cs):
        raise ValueError(f"commands={commands!r} must be a non-empty sequence of MAV_CMD ids (integers)")
    return frozenset(int(c) for c in cs)


def list_missions():
    """The missions shipped with the package (:data:`EXAMPLE_DIR`), by the names that find them:
    ``{name: file}``. A file is named by its file name (``"lake.plan"``); its stem alone
    (``"lake"``) names the first of its formats in the order of :data:`FORMATS`.

    Examples
    --------
    >>> {n: f.name for n, f in list_missions().items()}
    {'lake': 'lake.waypoints', 'lake.plan': 'lake.plan', 'lake.waypoints': 'lake.waypoints', 'lake_track': 'lake_track.gpx', 'lake_track.gpx': 'lake_track.gpx'}
    """
    files = sorted(f for f in EXAMPLE_DIR.iterdir() if f.suffix.lower() in FORMATS)
    rank = {ext: k for k, ext in enumerate(FORMATS)}
    out = {}
    for f in sorted(files, key=lambda f: (f.stem, rank[f.suffix.lower()])):
        out.setdefault(f.stem, f)
        out[f.name] = f
    return dict(sorted(out.items()))


def resolve_mission(file):
    """The file of a mission given by file name or path, or by the name of a shipped one
    (:func:`list_missions`): an existing file wins; a bare name (no folder) that is not a file
    is looked up among the shipped missions; anything else is returned as given.

    Examples
    --------
    >>> resolve_mission("lake").name
    'lake.waypoints'
    """
    src = Path(os.fspath(file))
    if src.exists() or src.parent != Path("."):
        return src
    return list_missions().get(str(src), src)


def load(file, turn_radius=None, *, origin=None, include_home=False, format=None,
         lat=None, lon=None, delimiter=",", gpx=None, commands=(16, 22), survey="items") -> Mission:
    """Read a mission or track file into a :class:`Mission` (local NED points and their lines).

    Parameters
    ----------
    file : str or os.PathLike
        ``.waypoints``, ``.plan``, ``.csv`` or ``.gpx`` file (see the module docstring), or
        the name of a mission shipped with the package (:func:`list_missions`: ``"lake"``).
    turn_radius : float, optional
        Fillet radius (m) stored as the mission's default for :meth:`Mission.path`; the
        path is built here, so a radius that does not fit is reported at once (file and
        lines named).  None (default): sharp corners.
    origin : None, "home" or (float, float)
        Origin of the NED frame: the first point (default), the file's home position, or
        a ``(lat, lon)`` in degrees.
    include_home : bool
        ``.waypoints`` and ``.plan``: make the home position the first point (default:
        home is listed in ``skipped``, as ArduPilot Rover does not drive to it).
    format : {"waypoints", "plan", "csv", "gpx"}, optional
        The file's format; default: from its extension (``FORMATS``).
    lat, lon : str, optional
        ``.csv``: names of the latitude and longitude columns; default: found by name.
    delimiter : str
        ``.csv``: the field separator.
    gpx : {"trkpt", "rtept", "wpt"}, optional
        ``.gpx``: which points to read; default: the only kind in the file.
    commands : sequence of int
        ``.waypoints`` and ``.plan``: MAV_CMD ids whose positions are points (default
        ``(16, 22)``, NAV_WAYPOINT and NAV_TAKEOFF: a takeoff with a position is a
        position like any other; one at lat = lon = 0, the current position, is skipped).
    survey : {"items", "transects"}
        ``.plan``: a survey's generated mission items, or its transect end points.

    Returns
    -------
    Mission

    Raises
    ------
    ValueError
        Bad file content (the file and the line named, see the module docstring), an
        unknown extension, or an option that does not apply to the file's format.
    FileNotFoundError
        The file does not exist.

    Examples
    --------
    >>> m = load(EXAMPLE_DIR / "lake.plan", include_home=True, origin="home")
    >>> print(len(m.points), m.points[0].tolist(), m.origin == m.home)
    9 [0.0, 0.0] True
    >>> print(f"{m.points[1, 0]:.2f} {m.points[1, 1]:.2f}")
    -23.76 33.00
    """
    if not isinstance(file, (str, os.PathLike)):
        raise ValueError(f"file={file!r} must be a file name (str or os.PathLike)")
    src = os.fspath(resolve_mission(file)) if os.fspath(file) else os.fspath(file)
    if os.path.isdir(src):
        raise ValueError(f"{src!r} is a directory; a mission file is expected")
    if format is None:
        ext = os.path.splitext(src)[1].lower()
        if ext not in FORMATS:
            raise ValueError(f"{src!r}: unknown extension {ext!r}; known are {', '.join(FORMATS)} "
                             "(or pass format='waypoints', 'plan', 'csv' or 'gpx')")
        fmt = FORMATS[ext]
    elif format in FORMATS.values():
        fmt = format
    else:
        raise ValueError(f"format={format!r} is not one of {sorted(set(FORMATS.values()))}")
    cmds = _commands_set(commands)
    opts = {"lat": (lat, None, ("csv",)), "lon": (lon, None, ("csv",)),
            "delimiter": (delimiter, ",", ("csv",)), "gpx": (gpx, None, ("gpx",)),
            "include_home": (include_home, False, ("waypoints", "plan")),
            "commands": (tuple(sorted(cmds)), (16, 22), ("waypoints", "plan")),
            "survey": (survey, "items", ("plan",))}
    for name, (value, default, fmts) in opts.items():
        if fmt not in fmts and value != default:
            raise ValueError(f"{name}={value!r} applies to {' and '.join(fmts)} files only; {src!r} is read "
                             f"as {fmt}")
    if not isinstance(include_home, (bool, np.bool_)):
        raise ValueError(f"include_home={include_home!r} must be a bool")
    if gpx is not None and gpx not in _GPX_KINDS:
        raise ValueError(f"gpx={gpx!r} is not one of {list(_GPX_KINDS)}")
    if survey not in ("items", "transects"):
        raise ValueError(f"survey={survey!r} is not 'items' or 'transects'")
    if not isinstance(delimiter, str) or len(delimiter) != 1:
        raise ValueError(f"delimiter={delimiter!r} must be a single character")
    if origin is not None and not (isinstance(origin, str) and origin == "home"):
        if isinstance(origin, str):
            raise ValueError(f"origin={origin!r} must be None, 'home' or a (lat, lon) pair")
        origin = _origin_pair(origin)

    with open(src, "rb") as fh:
        raw = fh.read()
    if fmt == "gpx":
        p = _read_gpx(src, raw, gpx)
    else:
        text = _read_text(src, raw)
        if not text.strip():
            raise ValueError(f"{_at(src, 1)}: the file is empty")
        if fmt == "waypoints":
            p = _read_waypoints(src, text, cmds)
        elif fmt == "plan":
            p = _read_plan(src, text, cmds, survey)
        else:
            p = _read_csv(src, text, lat, lon, delimiter)
    return _finish(src, p, turn_radius, origin, bool(include_home))


def flat_frame_error(x, y):
    """Largest error (m) of the local flat frame over points ``(x, y)`` of the tangent
    plane, and the index of that point.

    A point at geodesic distance ``d`` from the origin lies ``R sin(d / R)`` from it in the
    tangent plane, so distances from the origin come out short by
    ``R asin(r / R) - r ~ r^3 / (6 R^2)`` (``r`` the plane distance, ``R = WGS84_A``):
    1 mm at 8 km, 0.41 m at 50 km, 4.1 m at 100 km, 111 m at 300 km.

    Examples
    --------
    >>> err, k = flat_frame_error(np.array([0.0, 100e3]), np.array([0.0, 0.0]))
    >>> print(f"{err:.2f} m at point {k}")
    4.10 m at point 1
    """
    r = np.hypot(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    e = WGS84_A * np.arcsin(np.minimum(r / WGS84_A, 1.0)) - r
    k = int(np.argmax(e))
    return float(e[k]), k


def _finish(src, p, turn_radius, origin, include_home):
    lats, lons, lines, skipped = list(p.lat), list(p.lon), list(p.lines), list(p.skipped)
    home = None if p.home is None else (p.home[0], p.home[1])
    if include_home:
        if p.home is None:
            unset = [s.line for s in skipped if s.name == "HOME"]
            have = "its home position is not set (0, 0)" if unset else "it has no home position"
            raise ValueError(f"{_at(src, unset[0] if unset else 1)}: include_home=True but {have}")
        lats.insert(0, p.home[0])
        lons.insert(0, p.home[1])
        lines.insert(0, p.home[2])
        skipped = [s for s in skipped if s.name != "HOME"]
    radii, holds = list(p.radii), list(p.hold)
    speeds = [(c + int(include_home), v, ln) for c, v, ln in p.speeds]
    if include_home:
        radii.insert(0, math.nan)
        holds.insert(0, 0.0)
    n = len(lats)
    if n < 2:
        if n == 0:
            what = f"{src!r} lines 1-{p.nlines}: no points"
        else:
            what = f"{_at(src, lines[0])}: only one point"
        extra = f"; skipped: {[(s.line, s.name) for s in skipped]}" if skipped else ""
        raise ValueError(f"{what}; a path needs at least 2{extra}")
    if origin is None:
        lat0, lon0 = lats[0], lons[0]
    elif isinstance(origin, str):
        if home is None:
            raise ValueError(f"{src!r}: origin='home' but the file has no home position")
        lat0, lon0 = home
    else:
        lat0, lon0 = origin
    la, lo = np.array(lats), np.array(lons)
    x, y, facing = _ned(la, lo, lat0, lon0)
    if not np.all(facing):
        k = int(np.flatnonzero(~facing)[0])
        raise ValueError(f"{_at(src, lines[k])}: position {_fmt_ll(lats[k], lons[k])} is 90 deg or more from "
                         f"the origin {_fmt_ll(lat0, lon0)}; it has no local NED coordinates")
    # merge repeated points (a waypoint saved twice, often with a DO command between)
    items = list(p.items)
    if include_home:
        items.insert(0, (p.home[3], None))
    keep = [0]
    for k in range(1, len(la)):
        j = keep[-1]
        d = math.hypot(x[k] - x[j], y[k] - y[j])
        if d < MERGE_DISTANCE:
            holds[j] += holds[k]          # arriving again at the same place: the holds add up
            index, cmd = items[k]
            skipped.append(Skipped(lines[k], index, cmd, "REPEAT",
                                   f"repeats the point of line {lines[j]} ({d * 100:.3g} cm away, "
                                   f"less than MERGE_DISTANCE = {MERGE_DISTANCE * 100:g} cm): merged "
                                   "into it"))
        else:
            keep.append(k)
    if len(keep) < 2:
        raise ValueError(f"{src!r} lines {lines[0]}-{lines[-1]}: all {len(la)} points are at the same "
                         f"position {_fmt_ll(lats[0], lons[0])}; a path needs at least 2 distinct points")
    if len(keep) < len(la):
        skipped.sort(key=lambda r: r.line)
        la, lo, x, y = la[keep], lo[keep], x[keep], y[keep]
        lines = [lines[k] for k in keep]
    radii = [radii[k] for k in keep]
    hold = tuple((i, float(holds[k])) for i, k in enumerate(keep) if holds[k] > 0.0)
    schedule = {}
    for c, v, ln in speeds:
        i = bisect_left(keep, c)          # the first kept point read after the item
        if i >= len(keep):
            warnings.warn(f"{_at(src, ln)}: DO_CHANGE_SPEED after the last waypoint: no leg is left to "
                          "drive at that speed; not honoured", UserWarning, stacklevel=3)
            continue
        schedule[i] = v                   # a later change at the same waypoint overrides
    err, k = flat_frame_error(x, y)
    if err > FLAT_FRAME_WARN:
        r = math.hypot(x[k], y[k])
        warnings.warn(f"{_at(src, lines[k])}: this mission reaches {r / 1000:.4g} km from the origin "
                      f"{_fmt_ll(lat0, lon0)}; the local flat (tangent-plane) frame misplaces its points "
                      f"by up to {err:.3g} m there (more than FLAT_FRAME_WARN = {FLAT_FRAME_WARN:g} m): "
                      "distances and headings far from the origin are off; split the mission",
                      UserWarning, stacklevel=3)
    return Mission(points=np.column_stack([x, y]), latlon=np.column_stack([la, lo]), origin=(lat0, lon0),
                   source=src, lines=np.array(lines, dtype=np.int64), skipped=tuple(skipped), home=home,
                   turn_radius=turn_radius, format=p.fmt, acceptance_radii=np.array(radii, dtype=np.float64),
                   speed_schedule=tuple(sorted(schedule.items())), holds=hold)
