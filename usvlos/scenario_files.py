"""Scenario files: TOML descriptions of a path, vessel, disturbances, duration and laws.

A scenario file (read with the standard library's ``tomllib``) holds everything a
:class:`usvlos.Scenario` needs plus the laws to run on it::

    name = "uturn"
    description = "line - 180 deg arc - line, current 0.2 m/s towards 60 deg"
    duration = 400.0          # s
    dt = 0.05                 # s
    speed = 1.5               # m/s, or a table: [speed] law = "paper", u_max = ..., ...
    guidance_rate = 10.0      # Hz
    seed = 0

    [vessel]                  # model = "otter" | "kinematic"; other keys override fields
    model = "otter"

    [path]                    # type = line | circle | waypoints | lawnmower | sampled | mission
    type = "waypoints"
    points = [[0, 0], [60, 0], [60, 20], [0, 20]]
    turn_radius = 10.0

    [current]                 # speed (m/s), direction_deg (towards, NED)
    speed = 0.2
    direction_deg = 60.0

    [initial]                 # x, y, u, v, r, n1, n2, s; psi_deg
    y = 5.0
    s = 0.0

    [laws.vfalos]             # one table per law, its parameters (angles as *_deg)
    delta = 5.0

Angles are given in degrees in files (keys ending in ``_deg``) and become radians inside.
Unknown keys are refused with the file and the key named. Relative file names (a mission,
a CSV curve) are relative to the scenario file.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from usvlos import guidance, paths, vessels
from usvlos.environment import Current, Disturbance, SensorNoise
from usvlos.scenario import Scenario

#: the scenario files shipped with the package
PACKAGE_SCENARIOS = Path(str(resources.files("usvlos") / "data" / "scenarios"))

__all__ = ["load_scenario", "list_scenarios", "scenario_dirs", "resolve_scenario", "PACKAGE_SCENARIOS"]

_TOP = {"name", "description", "duration", "dt", "speed", "guidance_rate", "seed", "log_rate",
        "stop_at_end", "search_window", "vessel", "path", "current", "disturbance", "noise",
        "initial", "laws"}


def scenario_dirs():
    """Where scenario names are looked up: ``./data/scenarios`` (if present), then the
    scenario files shipped with the package (``usvlos/data/scenarios``)."""
    dirs = [Path.cwd() / "data" / "scenarios", PACKAGE_SCENARIOS]
    out = []
    for d in dirs:
        if d.is_dir() and d.resolve() not in [o.resolve() for o in out]:
            out.append(d)
    return out


def list_scenarios():
    """Names and descriptions of the scenario files found, as a dict.

    Examples
    --------
    >>> "uturn" in list_scenarios()
    True
    """
    found = {}
    for d in scenario_dirs():
        for f in sorted(d.glob("*.toml")):
            if f.stem not in found:
                try:
                    desc = tomllib.loads(f.read_text()).get("description", "")
                except tomllib.TOMLDecodeError as e:
                    desc = f"(unreadable: {e})"
                found[f.stem] = desc
    return found


def resolve_scenario(name_or_file):
    """The file of a scenario given by name (``"uturn"``) or by path."""
    p = Path(name_or_file)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ValueError(f"scenario file {str(p)!r} does not exist")
        return p
    for d in scenario_dirs():
        f = d / f"{name_or_file}.toml"
        if f.is_file():
            return f
    raise ValueError(f"scenario {name_or_file!r} is not a file nor one of "
                     f"{sorted(list_scenarios())}")


def _angles(table, where):
    """Copy a table, turning ``*_deg`` keys into radians (the key without the suffix)."""
    out = {}
    for k, v in table.items():
        if k.endswith("_deg"):
            base = k[:-4]
            if base in table:
                raise ValueError(f"{where}: give {base!r} or {k!r}, not both")
            try:
                out[base] = (np.deg2rad(np.asarray(v, dtype=float)).tolist()
                             if isinstance(v, list) else math.radians(float(v)))
            except (TypeError, ValueError):
                raise ValueError(f"{where}: {k}={v!r} must be a number of degrees") from None
        else:
            out[k] = v
    return out


def _take(table, where, allowed, required=()):
    bad = sorted(set(table) - set(allowed))
    if bad:
        raise ValueError(f"{where}: unknown key(s) {bad}; allowed: {sorted(allowed)}")
    missing = [k for k in required if k not in table]
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")
    return table


def _path(t, where, base):
    t = _angles(dict(t), where)
    kind = t.pop("type", None)
    if kind == "line":
        _take(t, where, {"start", "end"}, ("start", "end"))
        return paths.Line(t["start"], t["end"])
    if kind == "circle":
        _take(t, where, {"center", "radius", "clockwise", "start_angle"}, ("center", "radius"))
        return paths.Circle(**t)
    if kind == "waypoints":
        _take(t, where, {"points", "turn_radius"}, ("points",))
        return paths.Waypoints(t["points"], turn_radius=t.get("turn_radius"))
    if kind == "lawnmower":
        _take(t, where, {"width", "height", "spacing", "turn_radius", "origin", "heading",
                         "first_turn"}, ("width", "height", "spacing", "turn_radius"))
        return paths.lawnmower(**t)
    if kind == "sampled":
        _take(t, where, {"points", "file", "closed", "x", "y"})
        if "file" in t:
            return paths.SampledCurve.from_csv(base / t["file"], x=t.get("x", "x"),
                                               y=t.get("y", "y"), closed=t.get("closed", False))
        return paths.SampledCurve(t["points"], closed=t.get("closed", False))
    if kind == "sine":
        _take(t, where, {"length", "amplitude", "wavelength", "ds"},
              ("length", "amplitude", "wavelength"))
        x = np.arange(0.0, t["length"] + 1e-9, t.get("ds", 0.5))
        pts = np.column_stack([x, t["amplitude"] * np.sin(2 * np.pi * x / t["wavelength"])])
        return paths.SampledCurve(pts)
    if kind == "mission":
        from usvlos import missions
        _take(t, where, {"file", "turn_radius"}, ("file",))
        return missions.load(base / t["file"]).path(turn_radius=t.get("turn_radius"))
    raise ValueError(f"{where}: type={kind!r} must be one of line, circle, waypoints, "
                     "lawnmower, sampled, sine, mission")


def _vessel(t, where):
    t = dict(t)
    model = t.pop("model", "otter")
    if model == "otter":
        return vessels.Otter(**t)
    if model == "kinematic":
        return vessels.Kinematic(**t)
    raise ValueError(f"{where}: model={model!r} must be 'otter' or 'kinematic'")


def _speed(v, where):
    if isinstance(v, dict):
        v = _angles(dict(v), where)
        _take(v, where, {"law", "u_max", "u_min", "y_max", "chi_max"})
        variant = v.pop("law", "paper")
        return guidance.SpeedLaw(variant=variant, **v)
    return float(v)


def load_scenario(name_or_file):
    """Read a scenario file: ``(Scenario, {law name: law})``.

    Parameters
    ----------
    name_or_file : str or path
        A name found in :func:`scenario_dirs` (``"uturn"``) or a ``.toml`` file.

    Examples
    --------
    >>> scenario, laws = load_scenario("uturn")
    >>> sorted(laws), scenario.duration
    (['tlos', 'vfalos', 'vfilos'], 400.0)
    """
    f = resolve_scenario(name_or_file)
    try:
        doc = tomllib.loads(f.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{f}: not valid TOML: {e}") from None
    where = str(f)
    _take(doc, where, _TOP, ("path",))
    base = f.parent
    try:
        kw = {}
        for key in ("duration", "dt", "guidance_rate", "log_rate", "stop_at_end", "seed"):
            if key in doc:
                kw[key] = doc[key]
        if "search_window" in doc:
            kw["search_window"] = tuple(doc["search_window"])
        if "speed" in doc:
            kw["speed"] = _speed(doc["speed"], f"{where} [speed]")
        kw["vessel"] = _vessel(doc.get("vessel", {}), f"{where} [vessel]")
        kw["path"] = _path(doc["path"], f"{where} [path]", base)
        if "current" in doc:
            c = _take(_angles(doc["current"], f"{where} [current]"), f"{where} [current]",
                      {"speed", "direction", "speed_std", "direction_std", "time_constant"})
            kw["current"] = Current(**c)
        if "disturbance" in doc:
            d = _take(dict(doc["disturbance"]), f"{where} [disturbance]",
                      {"std", "time_constant", "mean"})
            kw["disturbance"] = Disturbance(**d)
        if "noise" in doc:
            n = _take(_angles(doc["noise"], f"{where} [noise]"), f"{where} [noise]",
                      {"position_std", "heading_std"})
            kw["noise"] = SensorNoise(**n)
        if "initial" in doc:
            kw["initial"] = _angles(doc["initial"], f"{where} [initial]")
        scenario = Scenario(**kw)
        laws = {}
        for name, params in doc.get("laws", {}).items():
            law = guidance.make_law(name, **_angles(params, f"{where} [laws.{name}]"))
            law.check_path(scenario.path)
            laws[name.lower()] = law
    except (TypeError, ValueError) as e:
        msg = str(e)
        raise ValueError(msg if msg.startswith(where) else f"{where}: {msg}") from None
    return scenario, laws
