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

    [vessel]                  # model = "otter" | "kinematic" | a registered or "module:Factory" vessel
    model = "otter"

    [path]                    # type = line | circle | waypoints | hermite | lawnmower | sampled | sine | mission
    type = "waypoints"
    points = [[0, 0], [60, 0], [60, 20], [0, 20]]
    turn_radius = 10.0

    [current]                 # speed (m/s), direction_deg (towards, NED)
    speed = 0.2
    direction_deg = 60.0

    [initial]                 # x, y, u, v, r, n1, n2, s; psi_deg
    y = 5.0
    s = 0.0

    [follow]                  # optional: rule = closest_point | along_track | radius | mission
    rule = "along_track"      # along_track: r_switch (m); radius: radius (m, 2), finish_line (true);
    r_switch = 5.0            # mission: default_radius (m, 2), finish_line: the mission's own radii

    [observer]                # optional: MSS's LOS observer, its gain k_f (1/s)
    k_f = 0.3

    [laws.vfalos]             # one table per law, its parameters (angles as *_deg)
    delta = 5.0

    [laws.mine]               # a user's law: law = "package.module:ClassName"
    law = "mylaws:CurvatureLOS"

Angles may be given in degrees (keys ending in ``_deg``) and become radians inside; only
angles take the suffix (:data:`LAW_ANGLES`, :data:`ANGLES`): ``delta_deg`` is an error, not
0.087 m. Numbers must be TOML numbers (``dt = "0.05"`` and ``dt = true`` are refused), and
a law appears once (``[laws.vfalos]`` and ``[laws.VFALOS]`` are the same law).
Unknown keys are refused with the file and the key named. Relative file names (a mission,
a CSV curve) are relative to the scenario file.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from usvlos import guidance, paths, vessels
from usvlos._validate import as_real_array, check_positive
from usvlos.environment import Current, Disturbance, SensorNoise
from usvlos.scenario import Scenario

#: the scenario files shipped with the package
PACKAGE_SCENARIOS = Path(str(resources.files("usvlos") / "data" / "scenarios"))

__all__ = ["load_scenario", "list_scenarios", "scenario_dirs", "resolve_scenario", "PACKAGE_SCENARIOS",
           "LAW_ANGLES", "ANGLES", "law_fields", "law_angles", "build_law", "to_radians",
           "FOLLOW_KEYS", "build_follow"]

#: The guidance-law parameters that are angles (rad inside; ``NAME_deg`` in degrees in files
#: and on the command line): ALOS's and VFALOS's bound ``beta_max`` of the crab-angle
#: estimate and Nelson's approach angle ``chi_inf``. Every other law parameter is a length,
#: a gain, a rate or a flag, and takes no ``_deg`` suffix (``tests/test_scenario_files.py``
#: pins this set against the laws' fields).
LAW_ANGLES = frozenset({"beta_max", "chi_inf"})

#: The angle entries of the other tables of a scenario file (``NAME_deg`` allowed there).
ANGLES = {"path": frozenset({"start_angle", "heading"}),
          "current": frozenset({"direction", "direction_std"}),
          "noise": frozenset({"heading_std", "heading_bias"}),
          "initial": frozenset({"psi"}),
          "speed": frozenset({"chi_max"}),
          "laws": LAW_ANGLES}

_TOP = {"name", "description", "duration", "dt", "speed", "guidance_rate", "seed", "log_rate",
        "stop_at_end", "search_window", "vessel", "path", "current", "disturbance", "noise",
        "initial", "laws", "follow", "observer"}

#: the rules of a ``[follow]`` table (``usvlos.waypoints``) and the keys each takes
FOLLOW_KEYS = {"closest_point": frozenset(), "along_track": frozenset({"r_switch"}),
               "radius": frozenset({"radius", "finish_line"}),
               "mission": frozenset({"default_radius", "finish_line"})}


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
    if not isinstance(name_or_file, (str, Path)) or not str(name_or_file).strip():
        raise ValueError(f"scenario={name_or_file!r} must be a scenario name or a .toml file")
    p = Path(name_or_file)
    if p.is_dir():
        raise ValueError(f"scenario file {str(p)!r} is a directory, not a .toml file")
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


def to_radians(table, where, angles):
    """Copy a table, turning ``NAME_deg`` keys of the angles ``angles`` into radians (the key
    without the suffix). A ``_deg`` suffix on anything else is an error (it would silently
    scale a length or a gain by pi/180), as is giving both ``NAME`` and ``NAME_deg``.

    Examples
    --------
    >>> to_radians({"delta": 5.0, "beta_max_deg": 90.0}, "laws", LAW_ANGLES)["beta_max"]
    1.5707963267948966
    >>> to_radians({"delta_deg": 5.0}, "--set", LAW_ANGLES)
    Traceback (most recent call last):
    ...
    ValueError: --set: delta_deg: delta is not an angle, so it takes no _deg suffix; give delta=5.0 in its own unit (angles: ['beta_max', 'chi_inf'])
    """
    out = {}
    for k, v in table.items():
        if isinstance(k, str) and k.endswith("_deg"):
            base = k[:-4]
            if base not in angles:
                raise ValueError(f"{where}: {k}: {base} is not an angle, so it takes no _deg suffix; "
                                 f"give {base}={v!r} in its own unit (angles: {sorted(angles)})")
            if base in table:
                raise ValueError(f"{where}: give {base!r} or {k!r}, not both")
            try:
                a = as_real_array(k, v)
            except ValueError as e:
                raise ValueError(f"{where}: {e} (a number of degrees)") from None
            out[base] = np.deg2rad(a).tolist() if a.ndim else math.radians(float(a))
        else:
            out[k] = v
    return out


def law_fields(name):
    """The class of the law ``name`` (a registered name or ``"package.module:ClassName"``)
    and its parameters: ``(cls, {field: default})``."""
    cls = guidance.law_class(name)
    return cls, {f.name: f.default for f in dataclasses.fields(cls)}


def law_angles(cls):
    """The parameters of a law class declared as angles (``param(..., unit="rad")``)."""
    return frozenset(f.name for f in dataclasses.fields(cls) if f.metadata.get("unit") == "rad")


def build_law(name, params, where="", base=None):
    """The law ``name`` with ``params`` (radians), checked: unknown parameters, booleans for
    numbers and numbers for flags are errors naming the law and the parameter; ``base``
    (a law) gives the values of the parameters not in ``params``."""
    cls, fields = law_fields(name)
    prefix = f"{where}: " if where else ""
    unknown = sorted(set(params) - set(fields))
    if unknown:
        raise ValueError(f"{prefix}{cls.__name__} has no parameter(s) {unknown}; its parameters "
                         f"are {list(fields)}")
    for k, v in params.items():
        flag = isinstance(fields[k], bool)
        if flag and not isinstance(v, (bool, np.bool_)):
            raise ValueError(f"{prefix}{cls.__name__} {k}={v!r} must be true or false")
        if not flag:
            try:
                as_real_array(k, v)
            except ValueError as e:
                raise ValueError(f"{prefix}{cls.__name__} {e}") from None
    values = base.params() if base is not None else {}
    values.update(params)
    try:
        return cls(**values)
    except ValueError as e:
        raise ValueError(_once(str(e), cls.__name__, where)) from None


def _once(message, law, where):
    """A law's error message under ``where`` (which names the law), naming the law once:
    ``--law vfalos: k=-1.0 must be > 0``, not ``--law vfalos: VFALOS: k=-1.0 must be > 0
    (VFALOS)``; without ``where`` the law's own message (it names the law).

    Examples
    --------
    >>> _once("k=-1.0 must be > 0 (VFALOS)", "VFALOS", "--law vfalos")
    '--law vfalos: k=-1.0 must be > 0'
    >>> _once("k=-1.0 must be > 0 (VFALOS)", "VFALOS", "")
    'k=-1.0 must be > 0 (VFALOS)'
    """
    if not where:
        return message if law in message else f"{law}: {message}"
    suffix, prefix = f" ({law})", f"{law}: "
    if message.endswith(suffix):
        message = message[:-len(suffix)]
    if message.startswith(prefix):
        message = message[len(prefix):]
    return f"{where}: {message}"


def _table(value, where, what="a table"):
    if not isinstance(value, dict):
        raise ValueError(f"{where} is {value!r}; {what} is expected")
    return value


def _take(table, where, allowed, required=()):
    bad = sorted(set(table) - set(allowed))
    if bad:
        raise ValueError(f"{where}: unknown key(s) {bad}; allowed: {sorted(allowed)}")
    missing = [k for k in required if k not in table]
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")
    return table


def _path(t, where, base):
    t = to_radians(dict(_table(t, where, "a table [path] with a type")), where, ANGLES["path"])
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
    if kind == "hermite":
        _take(t, where, {"points", "spacing", "parametrization"}, ("points",))
        return paths.HermitePath(t["points"], **{k: t[k] for k in ("spacing", "parametrization")
                                                 if k in t})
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
        length = float(check_positive("length", t["length"]))
        wavelength = float(check_positive("wavelength", t["wavelength"]))
        ds = float(check_positive("ds", t.get("ds", 0.5)))
        amplitude = float(as_real_array("amplitude", t["amplitude"]))
        if not math.isfinite(amplitude) or np.ndim(t["amplitude"]):
            raise ValueError(f"amplitude={t['amplitude']!r} must be a finite number of m")
        if ds > length:
            raise ValueError(f"ds={ds!r} m must not exceed length={length!r} m (a sine path "
                             "needs at least two samples)")
        n = int(math.floor(length / ds * (1.0 + 1e-12)))
        x = ds * np.arange(n + 1)
        pts = np.column_stack([x, amplitude * np.sin(2 * np.pi * x / wavelength)])
        return paths.SampledCurve(pts)
    if kind == "mission":
        from usvlos import missions
        _take(t, where, {"file", "turn_radius"}, ("file",))
        return missions.load(base / t["file"]).path(turn_radius=t.get("turn_radius"))
    raise ValueError(f"{where}: type={kind!r} must be one of line, circle, waypoints, "
                     "hermite, lawnmower, sampled, sine, mission")


def build_follow(table, where="[follow]", mission=None):
    """The waypoint mode's rule of a ``[follow]`` table (see :data:`FOLLOW_KEYS`).

    ``rule = "mission"`` takes the per-item acceptance radii of ``mission``
    (:meth:`usvlos.missions.Mission.follow`); without a mission it is refused.

    Examples
    --------
    >>> build_follow({"rule": "along_track", "r_switch": 5.0})
    AlongTrackSwitch(r_switch=5.0)
    >>> build_follow({"rule": "radius", "radius": 3.0, "finish_line": False})
    AcceptanceRadius(radius=3.0, finish_line=False)
    >>> build_follow({"rule": "along_track"})
    Traceback (most recent call last):
    ...
    ValueError: [follow]: missing key(s) ['r_switch']
    """
    from usvlos.waypoints import AcceptanceRadius, AlongTrackSwitch, ClosestPoint

    t = dict(_table(table, where, "a table [follow] with a rule"))
    rule = t.pop("rule", None)
    if rule not in FOLLOW_KEYS:
        raise ValueError(f"{where}: rule={rule!r} must be one of {list(FOLLOW_KEYS)}")
    _take(t, where, FOLLOW_KEYS[rule], ("r_switch",) if rule == "along_track" else ())
    for k in ("r_switch", "radius", "default_radius"):
        if k in t and (isinstance(t[k], bool) or not isinstance(t[k], (int, float))):
            raise ValueError(f"{where}: {k}={t[k]!r} must be a number of m")
    if "finish_line" in t and not isinstance(t["finish_line"], bool):
        raise ValueError(f"{where}: finish_line={t['finish_line']!r} must be true or false")
    if rule == "closest_point":
        return ClosestPoint()
    if rule == "along_track":
        return AlongTrackSwitch(float(t["r_switch"]))
    if rule == "radius":
        return AcceptanceRadius(float(t.get("radius", 2.0)), t.get("finish_line", True))
    if mission is None:
        raise ValueError(f"{where}: rule='mission' takes a mission's acceptance radii; the "
                         "[path] must be type = \"mission\"")
    return mission.follow(float(t.get("default_radius", 2.0)), t.get("finish_line", True))


def _vessel(t, where):
    t = dict(_table(t, where))
    model = t.pop("model", "otter")
    # a registered vessel (usvlos.vessels.register_vessel) or "package.module:Factory"; the
    # other keys are the factory's keywords (Otter: payload and any field of Vessel3DOF)
    if not isinstance(model, str):
        raise ValueError(f"{where}: model={model!r} must be a vessel name")
    try:
        make, allowed = vessels.vessel_factory(model)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None
    _take(t, where, set(allowed))
    return make(**t)


def _speed(v, where):
    if isinstance(v, dict):
        v = to_radians(dict(v), where, ANGLES["speed"])
        _take(v, where, {"law", "u_max", "u_min", "y_max", "chi_max"})
        variant = v.pop("law", "paper")
        return guidance.SpeedLaw(variant=variant, **v)
    a = as_real_array("speed", v)                  # no strings or booleans; arrays per run
    return float(a) if a.ndim == 0 else a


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
            sw = doc["search_window"]
            kw["search_window"] = tuple(sw) if isinstance(sw, list) else sw
        if "speed" in doc:
            kw["speed"] = _speed(doc["speed"], f"{where} [speed]")
        kw["vessel"] = _vessel(doc.get("vessel", {}), f"{where} [vessel]")
        try:
            kw["path"] = _path(doc["path"], f"{where} [path]", base)
        except ValueError as e:
            msg = str(e)
            raise ValueError(msg if msg.startswith(where) else f"{where} [path]: {msg}") from None
        if "current" in doc:
            c = _take(to_radians(_table(doc["current"], f"{where} [current]"), f"{where} [current]",
                                 ANGLES["current"]), f"{where} [current]",
                      {"speed", "direction", "speed_std", "direction_std", "time_constant"})
            kw["current"] = Current(**c)
        if "disturbance" in doc:
            d = _take(dict(_table(doc["disturbance"], f"{where} [disturbance]")), f"{where} [disturbance]",
                      {"std", "time_constant", "mean"})
            kw["disturbance"] = Disturbance(**d)
        if "noise" in doc:
            n = _take(to_radians(_table(doc["noise"], f"{where} [noise]"), f"{where} [noise]",
                                 ANGLES["noise"]), f"{where} [noise]",
                      {"position_std", "heading_std", "heading_bias"})
            kw["noise"] = SensorNoise(**n)
        if "follow" in doc:
            mission = None
            ptab = doc["path"]
            if isinstance(ptab, dict) and ptab.get("type") == "mission":
                from usvlos import missions
                mission = missions.load(base / ptab["file"])
            kw["follow"] = build_follow(doc["follow"], f"{where} [follow]", mission)
        if "observer" in doc:
            from usvlos.waypoints import LOSObserver
            o = _take(dict(_table(doc["observer"], f"{where} [observer]")), f"{where} [observer]",
                      {"k_f"}, ("k_f",))
            if isinstance(o["k_f"], bool) or not isinstance(o["k_f"], (int, float)):
                raise ValueError(f"{where} [observer]: k_f={o['k_f']!r} must be a number, 1/s")
            kw["observer"] = LOSObserver(float(o["k_f"]))
        if "initial" in doc:
            kw["initial"] = to_radians(_table(doc["initial"], f"{where} [initial]"),
                                       f"{where} [initial]", ANGLES["initial"])
        for key in ("name", "description"):
            if key in doc and not isinstance(doc[key], str):
                raise ValueError(f"{where}: {key}={doc[key]!r} must be a string")
        scenario = Scenario(**kw)
        laws = {}
        table = _table(doc.get("laws", {}), f"{where}: laws",
                       "a table of laws, [laws.NAME] with the law's parameters,")
        seen = {}
        for name, params in table.items():
            w = f"{where} [laws.{name}]"
            key = name.lower()
            if key in seen:
                raise ValueError(f"{where}: [laws.{seen[key]}] and [laws.{name}] are the same law "
                                 "(names are case-insensitive); keep one")
            seen[key] = name
            params = dict(_table(params, w))
            ref = params.pop("law", name)       # law = "package.module:ClassName" (a user's)
            if not isinstance(ref, str):
                raise ValueError(f"{w}: law={ref!r} must be a string, a registered law name or "
                                 "'package.module:ClassName'")
            cls, _ = law_fields(ref)
            law = build_law(ref, to_radians(params, w, law_angles(cls)), w)
            law.check_path(scenario.path)
            laws[key] = law
    except (TypeError, ValueError) as e:
        msg = str(e)
        raise ValueError(msg if msg.startswith(where) else f"{where}: {msg}") from None
    return scenario, laws
