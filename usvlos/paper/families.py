"""Families of scenarios over which the claims are judged, declared once, as data.

A :class:`Family` is a grid: paths (each a :class:`PathSpec`) x desired speeds x currents
(speeds x directions; a zero current counts once) x start offsets x sensor-noise seeds. Every
scenario of a family is run with every law compared, paired: the same scenario, the same
seed. :data:`FAMILIES` holds the families the claims table names; :func:`family_table` lists
them (name, axes, size) for the reader, and :func:`run_family` runs a family with a set of
laws in one batch per (path, law) with ``log=False`` and returns one row per scenario and law
with its RMS cross-track error.

The families (all on the Otter with the package's autopilot):

``lines``
    A 300 m straight line at 1.5 m/s, currents of 0.2 to 0.8 m/s in 12 directions (and none),
    starts 5 m to either side.
``circles``
    Circles of 5, 10, 20, 30 and 40 m, clockwise and anticlockwise, 1.0, 1.5 and 2.0 m/s, no
    current or 0.2 m/s towards 0, 90, 180 and 270 deg, from 2 m outside.
``uturn``
    The U-turn of the scenario file ``uturn`` (line, 180 deg arc of 10 m, line), 1.0 to
    2.0 m/s, no current or 0.1 to 0.3 m/s in 8 directions.
``lawnmowers``
    Lawnmowers with 5, 7.5, 10 and 15 m turns (legs 50 m, three turns), 1.0 to 2.0 m/s, no
    current or 0.2 m/s in 4 directions.
``curves``
    Sampled curves: the sine of the scenario file ``curve`` and a figure-eight (a lemniscate
    of Gerono, 60 m by 30 m), 1.0 to 2.0 m/s, no current or 0.2 m/s in 4 directions, starts
    3 m to either side.
``noise``
    The three paper-style paths (scenario files ``uturn``, ``lawnmower``, ``curve``) with
    their own currents and the nominal sensor noise (GNSS 0.3 m, compass 1 deg), 20 seeds.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from usvlos import paths as _paths
from usvlos.environment import Current
from usvlos.simulate import SimulationError, simulate

__all__ = [
    "PathSpec", "Family", "FAMILIES", "family", "family_table", "scenario_grid", "run_family",
    "push_side",
]

_KINDS = ("line", "circle", "scenario", "lawnmower", "figure_eight")


@dataclass(frozen=True)
class PathSpec:
    """One path of a family.

    Parameters
    ----------
    kind : str
        ``"line"`` (``length``), ``"circle"`` (``radius``, ``clockwise``), ``"scenario"``
        (the path of the scenario file ``name``), ``"lawnmower"`` (``radius``: the turn
        radius; legs 50 m, spacing twice the radius, three turns) or ``"figure_eight"``
        (``radius``: the half-width across, the curve 4 ``radius`` long).
    label : str
        The name shown in tables (the sub-family label when a family is split by path).
    length, radius : float
        Sizes, m, as the kind needs them.
    clockwise : bool
        Direction of a circle.
    name : str
        The scenario file of kind ``"scenario"``.
    group : str
        The sub-family it belongs to when a family splits by path (default: ``label``;
        e.g. both directions of a circle of one radius).

    Examples
    --------
    >>> p = PathSpec("circle", "R = 10 m, cw", radius=10.0)
    >>> print(f"{p.build().length:.2f} m, closed {p.build().closed}")
    62.83 m, closed True
    """

    kind: str
    label: str
    length: float = 300.0
    radius: float = 10.0
    clockwise: bool = True
    name: str = ""
    group: str = ""

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"kind={self.kind!r} must be one of {_KINDS}")
        for n in ("length", "radius"):
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{n}={v!r} must be a finite number > 0 (m)")
        if not self.group:
            object.__setattr__(self, "group", self.label)
        if self.kind == "scenario" and not self.name:
            raise ValueError("name='' must name a scenario file for kind='scenario'")

    def build(self):
        """The path object."""
        if self.kind == "line":
            return _paths.Line((0.0, 0.0), (float(self.length), 0.0))
        if self.kind == "circle":
            return _paths.Circle(center=(0.0, 0.0), radius=float(self.radius),
                                 clockwise=bool(self.clockwise))
        if self.kind == "lawnmower":
            sp = 2.0 * float(self.radius)
            return _paths.lawnmower(width=3.0 * sp, height=50.0, spacing=sp,
                                    turn_radius=float(self.radius))
        if self.kind == "figure_eight":
            a = float(self.radius)
            t = np.linspace(0.0, 2.0 * math.pi * 0.97, 400)
            return _paths.SampledCurve(np.c_[2.0 * a * np.sin(t), a * np.sin(2.0 * t)])
        from usvlos.scenario_files import load_scenario
        return load_scenario(self.name)[0].path

    @property
    def closed(self):
        return self.kind == "circle"


@dataclass(frozen=True)
class Family:
    """A declared family of scenarios: the grid of its axes, and how it splits.

    Parameters
    ----------
    name : str
    description : str
    paths : tuple of PathSpec
    speeds : tuple of float
        Desired speeds, m/s.
    current_speeds : tuple of float
        Current speeds, m/s (0 allowed: counted once, not once per direction).
    current_directions_deg : tuple of float
        Directions the current flows towards, deg (NED).
    starts : tuple of float
        Start offsets to starboard of the path (outside of a circle), m.
    seeds : tuple of int
        Seeds of the sensor noise (one seed and ``noise_scale = 0``: no noise).
    noise_scale : float
        Times the nominal sensor noise of :data:`usvlos.paper.comparison.NOMINAL_NOISE`.
    split : str
        The axis its sub-families follow: ``"path"``, ``"speed"``, ``"current"`` (the
        current speed) or ``"push"`` (the current's cross component towards or away from the
        start side, :func:`push_side`).
    own_current : bool
        Keep the current of a scenario file's path (kind ``"scenario"``) instead of the grid.
    t_start : float
        Start of the metric window, s.

    Examples
    --------
    >>> f = family("circles")
    >>> print(f.name, f.size, f.split)
    circles 150 path
    """

    name: str
    description: str
    paths: tuple
    speeds: tuple = (1.5,)
    current_speeds: tuple = (0.0,)
    current_directions_deg: tuple = (0.0,)
    starts: tuple = (5.0,)
    seeds: tuple = (0,)
    noise_scale: float = 0.0
    split: str = "path"
    own_current: bool = False
    t_start: float = 20.0

    def __post_init__(self):
        if not self.paths or not all(isinstance(p, PathSpec) for p in self.paths):
            raise ValueError(f"paths={self.paths!r} must be a non-empty tuple of PathSpec")
        for n in ("speeds", "current_speeds", "current_directions_deg", "starts", "seeds"):
            v = getattr(self, n)
            if not isinstance(v, tuple) or not v:
                raise ValueError(f"{n}={v!r} must be a non-empty tuple")
            if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in v):
                raise ValueError(f"{n}={v!r} must hold finite numbers")
        if any(s <= 0 or s > 2.5 for s in self.speeds):
            raise ValueError(f"speeds={self.speeds!r} must lie in (0, 2.5] m/s (the Otter)")
        if any(c < 0 for c in self.current_speeds):
            raise ValueError(f"current_speeds={self.current_speeds!r} must be >= 0")
        if self.split not in ("path", "speed", "current", "push"):
            raise ValueError(f"split={self.split!r} must be 'path', 'speed', 'current' or "
                             "'push'")
        if not (math.isfinite(self.noise_scale) and self.noise_scale >= 0):
            raise ValueError(f"noise_scale={self.noise_scale!r} must be >= 0")
        if not self.t_start >= 0:
            raise ValueError(f"t_start={self.t_start!r} must be >= 0 s")

    def currents(self):
        """The (speed, direction in rad) pairs: a zero speed once, any other per direction."""
        out = []
        for c in self.current_speeds:
            dirs = (0.0,) if c == 0 else self.current_directions_deg
            out.extend((float(c), math.radians(d)) for d in dirs)
        return tuple(out)

    @property
    def size(self):
        n_cur = 1 if self.own_current else len(self.currents())
        return (len(self.paths) * len(self.speeds) * n_cur * len(self.starts)
                * len(self.seeds))

    def axes(self):
        """The axes as text, for the table of families."""
        parts = [f"paths: {', '.join(p.label for p in self.paths)}",
                 f"speeds {', '.join(f'{s:.1f}' for s in self.speeds)} m/s"]
        if self.own_current:
            parts.append("the scenario files' currents")
        else:
            cs = [c for c in self.current_speeds if c > 0]
            none = "none, " if 0.0 in self.current_speeds else ""
            parts.append(f"currents {none}{', '.join(f'{c:.1f}' for c in cs)} m/s towards "
                         f"{len(self.current_directions_deg)} directions")
        parts.append(f"starts {', '.join(f'{s:+.0f}' for s in self.starts)} m")
        if self.noise_scale > 0:
            parts.append(f"sensor noise x{self.noise_scale:g}, {len(self.seeds)} seeds")
        return "; ".join(parts)


def push_side(current_speed, direction, start, path_heading=0.0):
    """Where the current pushes relative to the start side of a straight path.

    ``"along"`` when its cross component is below 0.05 m/s, ``"towards the start side"``
    when it pushes the vessel further out to the side it starts on, else ``"away from the
    start side"`` (towards and across the path).

    Examples
    --------
    >>> push_side(0.3, math.pi / 2, 5.0), push_side(0.3, -math.pi / 2, 5.0)
    ('towards the start side', 'away from the start side')
    """
    cross = current_speed * math.sin(direction - path_heading)
    if abs(cross) < 0.05:
        return "along"
    return "towards the start side" if cross * start > 0 else "away from the start side"


_DIRS4 = (0.0, 90.0, 180.0, 270.0)
_DIRS8 = tuple(45.0 * i for i in range(8))
_DIRS12 = tuple(30.0 * i for i in range(12))
_SPEEDS = (1.0, 1.5, 2.0)

#: the families of the claims table
FAMILIES = (
    Family("lines", "a 300 m straight line in currents up to 0.8 m/s from every direction",
           (PathSpec("line", "line 300 m"),), speeds=(1.5,),
           current_speeds=(0.0, 0.2, 0.4, 0.6, 0.8), current_directions_deg=_DIRS12,
           starts=(5.0, -5.0), split="push", t_start=40.0),
    Family("circles", "circles of 5 to 40 m both ways, 1.0 to 2.0 m/s, currents of 0.2 m/s",
           tuple(PathSpec("circle", f"R = {r:g} m {'cw' if cw else 'ccw'}", radius=r,
                          clockwise=cw, group=f"R = {r:g} m") for r in (5.0, 10.0, 20.0, 30.0, 40.0)
                 for cw in (True, False)),
           speeds=_SPEEDS, current_speeds=(0.0, 0.2), current_directions_deg=_DIRS4,
           starts=(2.0,), split="path", t_start=60.0),
    Family("uturn", "the U-turn at 1.0 to 2.0 m/s, currents up to 0.3 m/s in 8 directions",
           (PathSpec("scenario", "U-turn", name="uturn"),), speeds=_SPEEDS,
           current_speeds=(0.0, 0.1, 0.2, 0.3), current_directions_deg=_DIRS8, starts=(5.0,),
           split="speed"),
    Family("lawnmowers", "lawnmowers with 5 to 15 m turns, 1.0 to 2.0 m/s, currents 0.2 m/s",
           tuple(PathSpec("lawnmower", f"turns {r:g} m", radius=r) for r in (5.0, 7.5, 10.0,
                                                                              15.0)),
           speeds=_SPEEDS, current_speeds=(0.0, 0.2), current_directions_deg=_DIRS4,
           starts=(3.0,), split="path"),
    Family("curves", "a sine and a figure-eight, 1.0 to 2.0 m/s, currents 0.2 m/s",
           (PathSpec("scenario", "sine", name="curve"),
            PathSpec("figure_eight", "figure-eight", radius=30.0)),
           speeds=_SPEEDS, current_speeds=(0.0, 0.2), current_directions_deg=_DIRS4,
           starts=(3.0, -3.0), split="path"),
    Family("noise", "the three paper-style paths with nominal sensor noise, 20 seeds",
           (PathSpec("scenario", "U-turn", name="uturn"),
            PathSpec("scenario", "lawnmower", name="lawnmower"),
            PathSpec("scenario", "sine", name="curve")),
           speeds=(1.5,), starts=(5.0,), seeds=tuple(range(20)), noise_scale=1.0,
           own_current=True, split="path"),
)


def family(name):
    """The family of :data:`FAMILIES` called ``name``."""
    for f in FAMILIES:
        if f.name == name:
            return f
    raise ValueError(f"family={name!r} is not declared; choose one of "
                     f"{[f.name for f in FAMILIES]}")


def family_table(families=FAMILIES):
    """The families as the reader sees them: name, what it holds, its axes, its size.

    Examples
    --------
    >>> tab = family_table()
    >>> print(tab[["family", "size"]].to_string(index=False))
        family  size
         lines    98
       circles   150
         uturn    75
    lawnmowers    60
        curves    60
         noise    60
    """
    return pd.DataFrame([dict(family=f.name, description=f.description, axes=f.axes(),
                              split=f.split, size=f.size) for f in families])


def _initial(path, spec, start, speed):
    if spec.closed:
        r = spec.radius + start
        return dict(x=r, y=0.0, psi=(math.pi / 2 if spec.clockwise else -math.pi / 2), u=speed)
    x0, y0, chi, _, _ = path.point_at(0.0)
    return dict(x=float(x0) - start * math.sin(chi), y=float(y0) + start * math.cos(chi),
                psi=float(chi), u=speed, s=0.0)


def scenario_grid(fam, subsample=1):
    """One row per scenario of ``fam`` (path index, speed, current, start, seed, sub-family).

    ``subsample = k`` keeps every k-th scenario (for tests at reduced size).

    Examples
    --------
    >>> g = scenario_grid(family("lines"))
    >>> print(len(g), g["subfamily"].value_counts().sort_index().to_dict())
    98 {'along': 18, 'away from the start side': 40, 'towards the start side': 40}
    """
    if int(subsample) != subsample or subsample < 1:
        raise ValueError(f"subsample={subsample!r} must be a positive integer")
    cur = ((math.nan, math.nan),) if fam.own_current else fam.currents()
    rows = []
    for (ip, spec), speed, (cs, cd), start, seed in itertools.product(
            enumerate(fam.paths), fam.speeds, cur, fam.starts, fam.seeds):
        if fam.split == "path":
            sub = spec.group
        elif fam.split == "speed":
            sub = f"{speed:.1f} m/s"
        elif fam.split == "current":
            sub = f"current {cs:.1f} m/s"
        else:
            sub = push_side(cs, cd, start)
        rows.append(dict(path=ip, path_label=spec.label, speed=speed, current_speed=cs,
                         current_direction_deg=math.degrees(cd), start=start, seed=seed,
                         subfamily=sub))
    grid = pd.DataFrame(rows)
    return grid.iloc[::int(subsample)].reset_index(drop=True)


def _duration(path, spec, speeds, base_dt=0.05):
    if spec.closed:
        d = max(200.0, 3.0 * path.length / min(speeds))
    else:
        d = 1.4 * path.length / min(speeds) + 60.0
    return float(math.ceil(d / 10.0) * 10.0)


def run_family(fam, laws, base=None, subsample=1, t_start=None):
    """Run every scenario of ``fam`` with every law, paired; RMS cross-track error per run.

    Parameters
    ----------
    fam : Family
    laws : dict
        ``{name: GuidanceLaw}`` with scalar parameters (TLOS gets its arc threshold per
        path, :func:`usvlos.paper.comparison.on_arcs`).
    base : Scenario, optional
        The settings kept (vessel, autopilot, dt, rates); default: the ``uturn`` scenario
        file's, configured by the caller (e.g. with the turn feed-forward).
    subsample : int
        Keep every k-th scenario.
    t_start : float, optional
        Start of the metric window (default: the family's).

    Returns
    -------
    DataFrame
        The rows of :func:`scenario_grid` with one column ``rms_<law>`` per law and
        ``failed_<law>`` (a run that did not finish the path or diverged).
    """
    from usvlos.paper.comparison import NOMINAL_NOISE, on_arcs
    from usvlos.scenario_files import load_scenario
    if base is None:
        base, _ = load_scenario("uturn")
    t0 = fam.t_start if t_start is None else float(t_start)
    grid = scenario_grid(fam, subsample)
    out = grid.copy()
    for name in laws:
        out[f"rms_{name}"] = np.nan
        out[f"failed_{name}"] = False
    for ip, rows in grid.groupby("path", sort=True):
        spec = fam.paths[ip]
        path = spec.build()
        speeds = rows["speed"].to_numpy(dtype=float)
        inits = [_initial(path, spec, st, sp) for st, sp in zip(rows["start"], speeds)]
        initial = {k: np.array([d[k] for d in inits]) for k in inits[0]}
        kw = dict(path=path, duration=_duration(path, spec, speeds), speed=speeds,
                  initial=initial, seed=rows["seed"].to_numpy(dtype=np.int64))
        if fam.own_current:
            sc_file, _ = load_scenario(spec.name)
            kw["current"] = sc_file.current
            kw["disturbance"] = sc_file.disturbance
        else:
            kw["current"] = Current(speed=rows["current_speed"].to_numpy(dtype=float),
                                    direction=np.radians(rows["current_direction_deg"]
                                                         .to_numpy(dtype=float)))
        if fam.noise_scale > 0:
            from usvlos.environment import SensorNoise
            kw["noise"] = SensorNoise(position_std=fam.noise_scale * NOMINAL_NOISE.position_std,
                                      heading_std=fam.noise_scale * NOMINAL_NOISE.heading_std)
        sc = base.replace(**kw)
        for name, law in laws.items():
            try:
                res = simulate(sc, on_arcs(law, path), log=False, t_start=t0)
            except SimulationError as e:         # a diverged run: judged as failed below
                res = e.result
            m = res.metrics(t_start=t0, parameters=False)
            rms = m["rms_ye"].to_numpy(dtype=float)
            failed = np.asarray(res.failed, dtype=bool) | ~np.isfinite(rms)
            if not spec.closed:
                failed |= ~np.isfinite(np.asarray(res.end_time, dtype=float))
            out.loc[rows.index, f"rms_{name}"] = rms
            out.loc[rows.index, f"failed_{name}"] = failed
    return out
