"""The experiments of notebook 11: waypoint navigation as the tools of the field do it.

Each function runs one batch of simulations and returns its table (and, where a figure needs
them, the results): leg switching against closest-point projection on a lawnmower of straight
legs (:func:`switching_vs_projection`), the switching rules' radii swept
(:func:`radius_sweep`), the LOS observer's effect on MSS's Otter case
(:func:`observer_effect`), a shipped mission file with its per-item acceptance radii and
speed schedule (:func:`mission_run`) and course-based LOS against heading-based ALOS in
cross-currents (:func:`course_vs_heading`). Every law keeps its default parameters (the
package's, not a tuning), the Otter and its designed autopilot.

Examples
--------
>>> lawnmower_legs(100.0, 40.0, 2).points.tolist()
[[0.0, 0.0], [100.0, 0.0], [100.0, 40.0], [0.0, 40.0]]
"""

from __future__ import annotations

import math

import numpy as np

from usvlos._lazy import pandas as pd

__all__ = ["mss_otter_case", "LAW_NAMES", "lawnmower_legs", "follow_rules",
           "switching_vs_projection", "corner_overshoot_true", "radius_sweep",
           "observer_effect", "mission_run", "course_vs_heading"]

#: the laws compared leg by leg (usvlos.guidance class names, default parameters)
LAW_NAMES = ("ALOS", "ILOS", "VFALOS", "TLOS", "L1")


def lawnmower_legs(length=100.0, spacing=40.0, rows=3):
    """A lawnmower of straight legs (no fillets): ``rows`` legs of ``length`` m towards north
    and back, joined by legs of ``spacing`` m towards east (90 deg corners, all to starboard
    then to port in turn).

    Examples
    --------
    >>> len(lawnmower_legs(rows=3).points)
    6
    """
    from usvlos.paths import Waypoints

    for name, v in (("length", length), ("spacing", spacing)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name}={v!r} must be a length > 0 m")
    if isinstance(rows, bool) or not isinstance(rows, int) or rows < 1:
        raise ValueError(f"rows={rows!r} must be an integer >= 1")
    pts = []
    for k in range(rows):
        a, b = (0.0, float(length)) if k % 2 == 0 else (float(length), 0.0)
        pts += [(a, k * float(spacing)), (b, k * float(spacing))]
    return Waypoints(pts)


def follow_rules():
    """The follow modes compared: closest point, MSS's rule (5 m), ArduPilot's (2 m with the
    finish line).

    Examples
    --------
    >>> list(follow_rules())
    ['closest point', 'along-track 5 m', 'radius 2 m']
    """
    from usvlos.waypoints import AcceptanceRadius, AlongTrackSwitch, ClosestPoint

    return {"closest point": ClosestPoint(), "along-track 5 m": AlongTrackSwitch(5.0),
            "radius 2 m": AcceptanceRadius(2.0, finish_line=True)}


def _otter_kw(speed, duration):
    import usvlos as ul

    return dict(duration=duration, speed=speed, initial=dict(x=0.0, y=0.0, psi=0.0, u=speed),
                vessel=ul.vessels.Otter())


def switching_vs_projection(path=None, laws=LAW_NAMES, rules=None, *, speed=1.5,
                            duration=None):
    """Each law on a path of straight legs, followed by each rule of :func:`follow_rules`.

    Parameters
    ----------
    path : usvlos.paths.Waypoints, optional
        Default :func:`lawnmower_legs`.
    laws : sequence of str
        usvlos.guidance class names (default parameters).
    rules : dict, optional
        Name -> follow mode (default :func:`follow_rules`).
    speed : float
        Desired speed, m/s (also the initial surge speed; start at the first waypoint on
        the first leg's bearing).
    duration : float, optional
        Default: the path's length at ``speed`` plus 60 s, rounded up to 1 s.

    Returns
    -------
    table : pandas.DataFrame
        One row per (law, rule): ``rms_ye``, ``max_ye`` (the cross-track error the law saw,
        m), ``true_rms``, ``true_max`` (the distance to the path's closest point, m),
        ``switches`` (number of leg switches) and ``t_end`` (s).
    results : dict
        ``(law, rule) -> Result``.
    """
    import usvlos as ul

    path = lawnmower_legs() if path is None else path
    rules = follow_rules() if rules is None else rules
    if duration is None:
        duration = float(math.ceil(path.length / speed + 60.0))
    kw = _otter_kw(speed, duration)
    rows, results = [], {}
    for name in laws:
        law = getattr(ul.guidance, name)()
        for rname, rule in rules.items():
            res = ul.simulate(kw["vessel"], path, law, duration=kw["duration"],
                              speed=speed, initial=kw["initial"], follow=rule)
            d = res.run(0)
            true = path.project(d.x.to_numpy(), d.y.to_numpy())
            ye = d.y_e.to_numpy()
            rows.append(dict(law=name, follow=rname, rms_ye=float(np.sqrt(np.mean(ye ** 2))),
                             max_ye=float(np.max(np.abs(ye))),
                             true_rms=float(np.sqrt(np.mean(true.y_e ** 2))),
                             true_max=float(np.max(np.abs(true.y_e))),
                             switches=len(res.leg_switches), t_end=float(d.t.iloc[-1])))
            results[name, rname] = res
    return pd.DataFrame(rows), results


def corner_overshoot_true(path, x, y):
    """The overshoot to the outside of each corner (:func:`usvlos.paper.ardupilot.corner_overshoot`)
    from the positions, projected onto the path's closest point (whatever the law saw).

    Examples
    --------
    >>> from usvlos.paths import Waypoints
    >>> path = Waypoints([(0, 0), (10, 0), (10, 10)])
    >>> print(corner_overshoot_true(path, [[5.0, 10.5, 11.0]], [[0.0, 1.0, 3.0]]).round(2).tolist())
    [[1.0]]
    """
    from usvlos.paper.ardupilot import corner_overshoot

    x = np.atleast_2d(np.asarray(x, dtype=float))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    s = np.full(x.shape, np.nan)
    ye = np.full(x.shape, np.nan)
    for i in range(x.shape[0]):
        ok = np.isfinite(x[i]) & np.isfinite(y[i])
        p = path.project(x[i, ok], y[i, ok])
        s[i, ok], ye[i, ok] = p.s, p.y_e
    return corner_overshoot(path, s, ye)


def radius_sweep(radii=(0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 16.0), law="VFALOS", path=None, *,
                 speed=1.5, current_speed=0.5, current_direction_deg=60.0):
    """The switching rules with their radius swept, one batch per rule: MSS's along-track
    rule (``r_switch``) and the circle of acceptance with and without the finish line, in a
    current (default 0.5 m/s towards 60 deg, so that the vessel is off the leg near a corner).

    Returns
    -------
    pandas.DataFrame
        One row per (rule, radius): ``rms_ye`` (distance to the closest path point, m, over
        the run), ``mean_overshoot``, ``max_overshoot`` (to the outside of the corners, m,
        :func:`corner_overshoot_true`), ``reached`` (the last waypoint reached) and ``t_end``.
    """
    import usvlos as ul
    from usvlos.waypoints import AcceptanceRadius, AlongTrackSwitch

    path = lawnmower_legs() if path is None else path
    r = np.asarray(radii, dtype=float)
    rules = {"along-track": AlongTrackSwitch(r), "radius + finish line": AcceptanceRadius(r, True),
             "radius only": AcceptanceRadius(r, False)}
    duration = float(math.ceil(path.length / speed + 120.0))
    rows = []
    for rname, rule in rules.items():
        res = ul.simulate(ul.vessels.Otter(), path, getattr(ul.guidance, law)(),
                          duration=duration, speed=speed,
                          initial=dict(x=0.0, y=0.0, psi=0.0, u=speed), follow=rule,
                          current=ul.Current(speed=current_speed,
                                             direction=math.radians(current_direction_deg)))
        sw = res.leg_switches
        n_legs = path.points.shape[0] - 1
        for i in range(r.size):
            d = res.run(i)
            over = corner_overshoot_true(path, d.x.to_numpy()[None], d.y.to_numpy()[None])[0]
            true = path.project(d.x.to_numpy(), d.y.to_numpy())
            rows.append(dict(rule=rname, radius=float(r[i]),
                             rms_ye=float(np.sqrt(np.mean(true.y_e ** 2))),
                             mean_overshoot=float(over.mean()), max_overshoot=float(over.max()),
                             reached=bool((sw[sw.run == i].leg == n_legs).any()),
                             t_end=float(d.t.iloc[-1])))
    return pd.DataFrame(rows)


def mss_otter_case(vessel=None):
    """The waypoint case of MSS's ``SIMotter.m`` as a scenario and its law.

    The Otter on the waypoints :data:`usvlos.waypoints.MSS_OTTER_WAYPOINTS` with an
    intermediate waypoint added on every leg (:func:`usvlos.waypoints.densify` with 2, as
    SIMotter does), ALOS with ``Delta_h`` = 10 m and ``gamma_h`` = 0.001, MSS's leg
    switching with ``R_switch`` = 5 m and the LOS observer with ``K_f`` = 0.3, a 0.3 m/s
    current towards 30 deg, the guidance at MSS's sample time h = 0.05 s, starting at the
    first waypoint heading to the second. What
    differs from SIMotter: usvlos' own autopilot and speed control holds 1.5 m/s (SIMotter
    applies a constant 100 N thrust), ALOS' estimate is bounded at 20 deg, and there is no
    sensor noise; the run lasts 1200 s and stops at the last waypoint.

    Parameters
    ----------
    vessel : Vessel3DOF, optional
        Default :func:`usvlos.vessels.Otter`.

    Returns
    -------
    (Scenario, ALOS)

    Examples
    --------
    >>> scenario, law = mss_otter_case()
    >>> scenario.path.points.shape, scenario.follow, law.delta
    ((13, 2), AlongTrackSwitch(r_switch=5.0), 10.0)
    """
    from usvlos.environment import Current
    from usvlos.guidance import ALOS
    from usvlos.paths import Waypoints
    from usvlos.scenario import Scenario
    from usvlos.vessels import Otter
    from usvlos.waypoints import MSS_OTTER_WAYPOINTS, AlongTrackSwitch, LOSObserver, densify

    pts = densify(MSS_OTTER_WAYPOINTS, 2)
    psi0 = math.atan2(pts[1, 1] - pts[0, 1], pts[1, 0] - pts[0, 0])
    scenario = Scenario(vessel=Otter() if vessel is None else vessel, path=Waypoints(pts),
                        duration=1200.0, dt=0.05, guidance_rate=20.0, speed=1.5,
                        current=Current(speed=0.3, direction=math.radians(30.0)),
                        initial=dict(x=0.0, y=0.0, psi=psi0),
                        follow=AlongTrackSwitch(r_switch=5.0), observer=LOSObserver(k_f=0.3))
    return scenario, ALOS(delta=10.0, gamma=0.001)


def observer_effect(t_window=(50.0, 90.0)):
    """MSS's Otter case (:func:`mss_otter_case`) with and without the LOS
    observer.

    Returns
    -------
    table : pandas.DataFrame
        Index ``observer`` (``"on"``, ``"off"``): ``mean_ye``, ``max_ye`` (m),
        ``max_step_deg`` (largest change of the heading command psi_d between two guidance
        updates), ``max_rd_step_deg`` (largest change of the autopilot's desired yaw rate r_d
        between two logged samples, deg/s), ``max_tau_r`` (N m).
    results : dict
        ``"on"``/``"off"`` -> Result.
    """
    import usvlos as ul

    scenario, law = mss_otter_case()
    rows, results = {}, {}
    for key, obs in (("on", scenario.observer), ("off", None)):
        res = ul.simulate(scenario.replace(observer=obs), law)
        m = res.metrics()
        d = res.run(0)
        rows[key] = dict(mean_ye=float(m["mean_abs_ye"][0]), max_ye=float(m["max_abs_ye"][0]),
                         max_step_deg=float(np.degrees(np.max(np.abs(
                             ul.paths.ssa(np.diff(d.psi_d.to_numpy())))))),
                         max_rd_step_deg=float(np.degrees(np.max(np.abs(np.diff(d.r_d.to_numpy()))))),
                         max_tau_r=float(np.max(np.abs(d.tau_r.to_numpy()))))
        results[key] = res
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("observer"), results


def mission_run(name="lake.waypoints", default_radius=2.0, cruise=2.0, law="VFALOS"):
    """A shipped mission followed leg by leg with its per-item acceptance radii
    (:meth:`usvlos.missions.Mission.follow`: a :class:`usvlos.waypoints.WaypointRadii`) and
    the speed its schedule gives on the legs.

    The usvlos loop holds one desired speed per run: the legs' speeds (``Mission.speeds``
    from the second point on) must all be equal, else a ValueError says so.

    Returns
    -------
    (Mission, WaypointRadii, speed, Result)
    """
    import usvlos as ul
    from usvlos import missions

    m = missions.load(missions.resolve_mission(name))
    legs = m.speeds(cruise)[1:]
    if not np.all(legs == legs[0]):
        raise ValueError(f"mission {name!r}: the speeds on its legs differ ({legs.tolist()}); "
                         "the loop holds one desired speed per run")
    speed = float(legs[0])
    path = m.path()
    rule = m.follow(default_radius, finish_line=True)
    g = path.segments[0]
    from usvlos.paths import G0
    res = ul.simulate(ul.vessels.Otter(), path, getattr(ul.guidance, law)(),
                      duration=float(math.ceil(path.length / speed + 120.0)), speed=speed,
                      initial=dict(x=float(path.points[0, 0]), y=float(path.points[0, 1]),
                                   psi=float(g[G0]), u=speed), follow=rule)
    return m, rule, speed, res


def course_vs_heading(current_speeds=(0.3, 0.6, 0.9), *, t_start=200.0, duration=400.0):
    """CourseLOS against heading-based ALOS and LOS on a line in a cross-current, one batch
    per law (the current speeds as the batch): the Otter at 1.5 m/s, start 10 m off.

    Returns
    -------
    pandas.DataFrame
        One row per (law, current speed): ``mean_ye`` and ``max_ye`` after ``t_start`` (m),
        ``final_ye`` (m), ``crab_deg`` (the measured crab angle at the end, deg).
    """
    import usvlos as ul
    from usvlos.guidance import CourseLOS

    line = ul.paths.Line((0.0, 0.0), (800.0, 0.0))
    c = np.asarray(current_speeds, dtype=float)
    laws = {"CourseLOS": CourseLOS(delta=10.0), "ALOS": ul.guidance.ALOS(delta=10.0, gamma=0.001),
            "LOS": ul.guidance.LOS(delta=10.0)}
    rows = []
    for name, law in laws.items():
        res = ul.simulate(ul.vessels.Otter(), line, law, duration=duration, speed=1.5,
                          initial=dict(y=10.0, u=1.5),
                          current=ul.Current(speed=c, direction=math.pi / 2))
        m = res.metrics(t_start=t_start)
        for i in range(c.size):
            d = res.run(i)
            rows.append(dict(law=name, current=float(c[i]), mean_ye=float(m["mean_abs_ye"][i]),
                             max_ye=float(m["max_abs_ye"][i]), final_ye=float(d.y_e.iloc[-1]),
                             crab_deg=float(np.degrees(d.beta_c.iloc[-1]))))
    return pd.DataFrame(rows)
