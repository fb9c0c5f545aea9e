"""The ``usvlos`` command: simulate, compare, sweep, animate, figures, scenarios.

Every subcommand has ``--help``. Exit code 0 on success; bad input gives one line
``usvlos: error: ...`` on stderr and exit code 2 (no traceback).

Examples (shell)::

    usvlos scenarios
    usvlos simulate uturn --law vfalos --set delta=5 --out run.csv --plot run.png
    usvlos simulate uturn --law vfalos --gains nominal     # the scenario file's values
    usvlos simulate --mission lake --turn-radius 5 --law vfalos --out run.csv
    usvlos missions
    usvlos compare uturn --laws tlos,vfilos,vfalos --out results/uturn
    usvlos sweep uturn --law vfalos --grid k=0.1:1.0:10 --grid r_min=0.5,1,2 --out sweep.csv
    usvlos animate uturn --laws tlos,vfalos --out uturn.gif
    usvlos figures --out figures/
    usvlos cache info
    usvlos cache clear
    usvlos cache warm          # compile the built-in laws and vessel loops ahead of use

The first run of a law or vessel compiles it (once; it is then cached on disk): the command
says so on stderr, unless ``--quiet``.
"""

from __future__ import annotations

import argparse
import logging
import math
import re
import sys
import textwrap
from pathlib import Path

import numpy as np

__all__ = ["main", "parse_grid", "parse_set", "parse_seeds", "follow_arg", "FOLLOW_ARGS"]


class CLIError(ValueError):
    """A bad command line (reported as one line, exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line as one line (a CLIError), not usage + exit."""

    def error(self, message):
        raise CLIError(message)


def _number(text, what):
    try:
        v = float(text)
    except ValueError:
        raise CLIError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise CLIError(f"{what}: {text!r} must be finite")
    return v


def _finite_arg(text):
    """argparse type: a finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return v


def _int_arg(text):
    """argparse type: a whole number."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def _law_table(law):
    """The fields of a law (by name), or None for no check."""
    if law is None:
        return None, None
    from usvlos.scenario_files import law_fields
    try:
        return law_fields(law)
    except ValueError as e:
        raise CLIError(f"--law {law!r}: {e}") from None


def _key(option, key, fields, cls):
    """Check a NAME of ``--set``/``--grid``: a parameter of the law; ``_deg`` on angles only."""
    from usvlos.scenario_files import LAW_ANGLES
    base, deg = (key[:-4], True) if key.endswith("_deg") else (key, False)
    if deg and base not in LAW_ANGLES:
        raise CLIError(f"{option} {key}: {base} is not an angle, so it takes no _deg suffix; "
                       f"give {base}=VALUE in its own unit (angles: {sorted(LAW_ANGLES)})")
    if fields is not None and base not in fields:
        raise CLIError(f"{option} {key}: {cls.__name__} has no parameter {base!r}; its "
                       f"parameters are {list(fields)}")
    return base, deg


def parse_set(items, law=None):
    """``["delta=5", "k=0.3"]`` -> ``{"delta": 5.0, "k": 0.3}``.

    Only angle parameters (:data:`usvlos.scenario_files.LAW_ANGLES`) take a ``_deg`` suffix
    (the value is then in degrees). With ``law`` (a law's name) every NAME must be one of its
    parameters, flags take ``true``/``false`` and numbers take numbers.

    Examples
    --------
    >>> parse_set(["delta=5", "beta_max_deg=10"])
    {'delta': 5.0, 'beta_max': 0.17453292519943295}
    >>> parse_set(["delta_deg=5"])
    Traceback (most recent call last):
    ...
    usvlos.cli.CLIError: --set delta_deg: delta is not an angle, so it takes no _deg suffix; give delta=VALUE in its own unit (angles: ['beta_max', 'chi_inf'])
    """
    cls, fields = _law_table(law)
    out = {}
    for item in items or []:
        key, sep, val = item.partition("=")
        if not sep or not key:
            raise CLIError(f"--set {item!r}: expected NAME=VALUE")
        base, deg = _key("--set", key, fields, cls)
        if base in out:
            raise CLIError(f"--set {base} is given twice")
        flag = fields is not None and isinstance(fields[base], bool)
        if val.lower() in ("true", "false"):
            if fields is not None and not flag:
                raise CLIError(f"--set {key}={val}: {base} is a number, not a flag")
            if deg:
                raise CLIError(f"--set {key}={val}: an angle is a number of degrees")
            v = val.lower() == "true"
        else:
            if flag:
                raise CLIError(f"--set {key}={val!r}: {base} is a flag; give true or false")
            v = _number(val, f"--set {key}")
            if deg:
                v = math.radians(v)
        out[base] = v
    return out


def parse_grid(items, law=None):
    """``["k=0.1:1.0:10", "r_min=0.5,1,2"]`` -> ``{"k": linspace(0.1, 1, 10), "r_min": [...]}``.

    ``A:B:N`` is N values from A to B inclusive; ``a,b,c`` lists the values. Names as for
    :func:`parse_set` (flags cannot be swept).

    Examples
    --------
    >>> g = parse_grid(["k=0.1:1.0:4", "r_min=0.5,1,2"])
    >>> g["k"].round(2).tolist(), g["r_min"].tolist()
    ([0.1, 0.4, 0.7, 1.0], [0.5, 1.0, 2.0])
    """
    cls, fields = _law_table(law)
    grid = {}
    for item in items or []:
        key, sep, spec = item.partition("=")
        if not sep or not key or not spec:
            raise CLIError(f"--grid {item!r}: expected NAME=A:B:N or NAME=a,b,c")
        base, deg = _key("--grid", key, fields, cls)
        if base in grid:
            raise CLIError(f"--grid {base} is given twice")
        if fields is not None and isinstance(fields[base], bool):
            raise CLIError(f"--grid {key}: {base} is a flag (true/false); set it with --set")
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) != 3:
                raise CLIError(f"--grid {item!r}: a range is A:B:N")
            a, b = (_number(p, f"--grid {key}") for p in parts[:2])
            try:
                n = int(parts[2])
            except ValueError:
                raise CLIError(f"--grid {key}: N={parts[2]!r} must be a whole number") from None
            if n < 1:
                raise CLIError(f"--grid {key}: N={n} must be >= 1")
            values = np.linspace(a, b, n)
        else:
            values = np.array([_number(p, f"--grid {key}") for p in spec.split(",")])
        if deg:
            values = np.deg2rad(values)
        grid[base] = values
    return grid


def parse_seeds(text):
    """``--seeds``: ``A:B`` (the range A..B-1) or ``a,b,c``, integers in ``[0, 2**63)``.

    Examples
    --------
    >>> parse_seeds("3:6"), parse_seeds("1,5")
    (range(3, 6), [1, 5])
    """
    from usvlos.scenario import SEED_LIMIT
    a, sep, b = text.partition(":")
    try:
        seeds = [int(a), int(b)] if sep else [int(v) for v in text.split(",")]
    except ValueError:
        raise CLIError(f"--seeds {text!r}: expected A:B (a range) or a,b,c of whole numbers") from None
    bad = [v for v in seeds if not 0 <= v < SEED_LIMIT]
    if bad:
        raise CLIError(f"--seeds {text!r}: seed {bad[0]} is outside [0, 2**63)")
    if sep:
        if seeds[1] <= seeds[0]:
            raise CLIError(f"--seeds {text!r}: the range A:B needs B > A (B is excluded)")
        return range(seeds[0], seeds[1])
    return seeds


# ----------------------------------------------------------------------------------------
# outputs are checked before any work

def _nonempty(text, option):
    if text is None or not str(text).strip():
        raise CLIError(f"{option} {text!r} is empty; give a file or folder name")
    return Path(text)


def _make_folder(folder, option, text):
    for a in (folder, *folder.parents):
        if a.exists():
            if not a.is_dir():
                raise CLIError(f"{option} {text!r}: {str(a)!r} is a file, not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CLIError(f"{option} {text!r}: cannot create the folder {str(folder)!r} "
                       f"({e.strerror or e})") from None


def _probe(folder, option, text):
    import tempfile
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as e:
        raise CLIError(f"{option} {text!r}: cannot write in {str(folder)!r} "
                       f"({e.strerror or e})") from None


def _output_file(text, option, suffixes=None, must_write=True):
    """Check before the work that ``text`` names a file that can be written."""
    p = _nonempty(text, option)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise CLIError(f"{option} {text!r}: the file must end in {' or '.join(suffixes)}")
    if p.is_dir():
        raise CLIError(f"{option} {text!r} is a folder; give a file name")
    _make_folder(p.parent, option, text)
    if p.exists():
        if must_write:
            try:
                with open(p, "a"):
                    pass
            except OSError as e:
                raise CLIError(f"{option} {text!r} cannot be written ({e.strerror or e})") from None
    else:
        _probe(p.parent, option, text)
    return p


def _output_folder(text, option):
    p = _nonempty(text, option)
    _make_folder(p, option, text)
    _probe(p, option, text)
    return p


def _load(args):
    from usvlos.scenario_files import load_scenario
    mission = None
    if getattr(args, "mission", None):
        if args.scenario:
            raise CLIError("give a SCENARIO or --mission, not both")
        from usvlos import missions
        from usvlos.scenario import Scenario
        from usvlos.vessels import Otter
        mission = missions.load(_mission_file(args.mission))
        path = mission.path(turn_radius=args.turn_radius)
        duration = 3600.0 if args.duration is None else args.duration
        scenario = Scenario(vessel=Otter(), path=path, duration=duration,
                            speed=1.5, initial=dict(x=float(mission.points[0][0]),
                                                    y=float(mission.points[0][1]), s=0.0))
        laws = {}
    else:
        if getattr(args, "turn_radius", None) is not None:
            raise CLIError("--turn-radius applies to --mission only")
        if not args.scenario:
            raise CLIError("a SCENARIO (name or .toml file) or --mission FILE is needed")
        scenario, laws = load_scenario(args.scenario)
        if getattr(args, "duration", None) is not None:
            scenario = scenario.replace(duration=args.duration)
    if getattr(args, "vessel", None):
        from usvlos.vessels import make_vessel
        try:
            scenario = scenario.replace(vessel=make_vessel(args.vessel))
        except ValueError as e:
            raise CLIError(f"--vessel {args.vessel}: {e}") from None
    follow = getattr(args, "follow", None)
    if follow is not None:
        scenario = scenario.replace(follow=follow_arg(follow, mission))
    k_f = getattr(args, "observer", None)
    if k_f is not None:
        from usvlos.waypoints import LOSObserver
        try:
            scenario = scenario.replace(observer=LOSObserver(k_f))
        except ValueError as e:
            raise CLIError(f"--observer {k_f:g}: {e}") from None
    t_start = getattr(args, "t_start", None)
    if t_start is not None and not 0.0 <= t_start < scenario.duration:
        default = " (the default)" if t_start == T_START else ""
        raise CLIError(f"--t-start {t_start:g}{default} must lie in [0, {scenario.duration:g}) "
                       "s, within the run's duration")
    return scenario, laws


#: the rules of ``--follow`` and whether each takes a radius (None: optional)
FOLLOW_ARGS = {"closest_point": False, "along_track": True, "radius": True, "radius_only": True,
               "mission": None}


def follow_arg(text, mission=None):
    """The rule of ``--follow RULE[:R]`` (:data:`FOLLOW_ARGS`); ``mission`` for ``mission``.

    Examples
    --------
    >>> follow_arg("along_track:5")
    AlongTrackSwitch(r_switch=5.0)
    >>> follow_arg("radius_only:3")
    AcceptanceRadius(radius=3.0, finish_line=False)
    >>> follow_arg("radius")
    Traceback (most recent call last):
    ...
    usvlos.cli.CLIError: --follow 'radius': radius takes a radius, m: radius:R
    """
    from usvlos.waypoints import AcceptanceRadius, AlongTrackSwitch, ClosestPoint

    name, sep, value = str(text).partition(":")
    if name not in FOLLOW_ARGS:
        raise CLIError(f"--follow {text!r}: the rule must be one of {list(FOLLOW_ARGS)}")
    takes = FOLLOW_ARGS[name]
    if takes is True and not sep:
        raise CLIError(f"--follow {text!r}: {name} takes a radius, m: {name}:R")
    if takes is False and sep:
        raise CLIError(f"--follow {text!r}: {name} takes no radius")
    r = 2.0
    if sep:
        try:
            r = _finite_arg(value)
        except argparse.ArgumentTypeError as e:
            raise CLIError(f"--follow {text!r}: the radius {e}") from None
    if name == "mission" and mission is None:
        raise CLIError(f"--follow {text!r}: mission takes the acceptance radii of a --mission")
    try:
        if name == "closest_point":
            return ClosestPoint()
        if name == "along_track":
            return AlongTrackSwitch(r)
        if name in ("radius", "radius_only"):
            return AcceptanceRadius(r, finish_line=name == "radius")
        return mission.follow(r)
    except ValueError as e:
        raise CLIError(f"--follow {text!r}: {e}") from None


def _mission_file(text):
    """The file of ``--mission``: a file, or the name of a shipped mission."""
    from usvlos import missions
    f = missions.resolve_mission(text)
    if not f.exists() and Path(text).parent == Path(".") and not Path(text).suffix:
        raise CLIError(f"--mission {text!r} is not a file nor one of the shipped missions "
                       f"{sorted(missions.list_missions())}")
    return f


def _law_ref(name, laws):
    """How to build the law ``name``: one of the scenario file's laws (maybe a user's), a
    registered law, or a user's law given as ``package.module:ClassName``."""
    from usvlos.guidance import LAWS
    key = name.lower()
    if key in laws:
        cls = type(laws[key])
        return f"{cls.__module__}:{cls.__qualname__}"
    if key in LAWS or ":" in name:
        return name
    raise CLIError(f"--law {name!r} is not known; choose from {sorted(set(LAWS) | set(laws))} "
                   "or give package.module:ClassName")


#: where ``--gains`` takes a law's values from
GAINS = ("tuned", "nominal")


def _base_law(name, laws, gains, path):
    """The law whose values ``name`` starts from, and what they are: ``(law or None, text)``.

    ``gains="tuned"``: the law of the held-out tuning (the package's one tuned set,
    :func:`usvlos.paper.comparison.tuned_laws`, TLOS' arc rule set to ``path``) when the law
    was tuned; otherwise, and with ``gains="nominal"``, the scenario file's values (set by
    hand, not tuned), or the law's defaults.
    """
    key = name.lower()
    if gains == "tuned":
        from usvlos.paper.comparison import tuned_laws, tuned_parameters
        if key in tuned_parameters():
            return tuned_laws(path, [key])[key], "tuned gains"
    if key in laws:
        return laws[key], "nominal gains" if gains == "nominal" else "nominal gains (not tuned)"
    return None, "default gains" if gains == "nominal" else "default gains (not tuned)"


def _law(name, laws, overrides, gains="nominal", path=None):
    """The law ``name`` (see :func:`_law_ref`) with ``overrides`` on the values ``gains`` says
    (:func:`_base_law`): ``(law, what its gains are)``."""
    from usvlos.scenario_files import build_law
    base, what = _base_law(name, laws, gains, path)
    law = build_law(_law_ref(name, laws), overrides, f"--law {name}", base=base)
    if overrides:
        what += f", {', '.join(sorted(overrides))} from --set"
    return law, what


def _law_names(text, option="--laws"):
    from usvlos.guidance import LAWS
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise CLIError(f"{option} {text!r} needs at least one law")
    unknown = [n for n in names if n.lower() not in LAWS and ":" not in n]
    if unknown:
        raise CLIError(f"{option}: {unknown[0]!r} is not known; choose from {sorted(LAWS)}")
    if len({n.lower() for n in names}) < len(names):
        raise CLIError(f"{option} {text!r} names a law twice")
    return names


def _cmd_scenarios(args):
    from usvlos.scenario_files import list_scenarios
    for name, desc in list_scenarios().items():
        print(f"{name:16s} {desc}")
    return 0


def _cmd_missions(args):
    from usvlos import missions
    for name, f in missions.list_missions().items():
        m = missions.load(f)
        print(f"{name:16s} {f.name} ({missions.FORMATS[f.suffix.lower()]}, {len(m.points)} "
              f"points, {m.path().length:.0f} m)")
    return 0


_PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def _cmd_simulate(args):
    import usvlos as ul
    out = _output_file(args.out, "--out", (".csv",)) if args.out is not None else None
    plot = _output_file(args.plot, "--plot", _PLOT_SUFFIXES) if args.plot is not None else None
    scenario, laws = _load(args)
    overrides = parse_set(args.set, _law_ref(args.law, laws))  # names and types checked first
    law, gains = _law(args.law, laws, overrides, args.gains, scenario.path)
    res = ul.simulate(scenario, law)
    m = res.metrics(t_start=args.t_start)
    _print_follow(scenario)
    print(_law_line(law, gains))
    print(_metrics_line(m, args.t_start))
    if out is not None:
        res.df.to_csv(out, index=False)
        print(f"wrote {out}")
    if plot is not None:
        _plot_runs({law.name: (res, gains)}, plot, args.t_start)
        print(f"wrote {plot}")
    return 0


#: the metrics the command line prints, with their units
_METRIC_UNITS = {"rms_ye": "m", "mean_abs_ye": "m", "max_abs_ye": "m", "overshoot": "m",
                 "settling_time": "s", "time_to_complete": "s"}


def _window(t_start):
    return "the whole run" if t_start is None else f"t >= {t_start:g} s"


def _law_line(law, gains):
    from usvlos.plotting import law_gains, law_label
    return f"{law_label(law.name)}, {gains}: {law_gains(law)}"


def _print_follow(scenario):
    """Say how the path is followed, when it is not the default projection (``--follow``,
    ``--observer`` or the scenario file's ``[follow]``/``[observer]``)."""
    if scenario.follow is not None or scenario.observer is not None:
        follow = "closest point" if scenario.follow is None else repr(scenario.follow)
        observer = "none" if scenario.observer is None else repr(scenario.observer)
        print(f"follow: {follow}; observer: {observer}")


def _metrics_line(m, t_start, cols=tuple(_METRIC_UNITS)):
    """The metrics of run 0 with their units and the window they were taken over."""
    return (f"  metrics over {_window(t_start)}: "
            + ", ".join(f"{c}={_value(m[c][0], c)}" for c in cols))


def _value(v, metric):
    """A metric with its unit; a time that never came is said in words, not as nan."""
    if math.isfinite(v):
        return f"{v:.3f} {_METRIC_UNITS[metric]}"
    return _NEVER.get(metric, "n/a")


#: what a metric's NaN means: the time never came
_NEVER = {"settling_time": "never", "time_to_complete": "not completed"}


def _plot_runs(results, out, t_start=None):
    """Plan view and cross-track error of ``{label: (Result, gains)}``, in the package's
    palette (:func:`usvlos.plotting.law_style`), titled with the laws, their gains and the
    current."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from usvlos import plotting
    first = next(iter(results.values()))[0]
    with plotting.style():
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(plotting.DOUBLE, 3.6), layout="constrained")
        names = plotting.draw_order(results)
        others = [n for n in names if n.lower() not in plotting.LAW_STYLES]
        for name in names:
            res, _ = results[name]
            st = plotting.law_style(name, others.index(name) if name in others else 0)
            plotting.plot_trajectory(res, ax=a1, path=name == names[0], label=name, **st)
            plotting.plot_cross_track(res, ax=a2, labels=[name], **st)
        if t_start:
            a2.axvspan(0.0, t_start, color="0.9", lw=0, zorder=0,
                       label=f"not in the metrics (t < {t_start:g} s)")
        a1.set_title("plan view")
        a2.set_title("cross-track error")
        a1.legend(loc="best")
        a2.legend(loc="best")
        lines = [f"{plotting.law_label(res.law.name)} ({gains}: {plotting.law_gains(res.law)})"
                 for res, gains in results.values()]
        lines = [w for line in lines for w in textwrap.wrap(line, 120, subsequent_indent="  ")]
        fig.suptitle("\n".join(lines + [plotting.current_text(first.scenario.current)]),
                     fontsize=8)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    plotting.export(fig, out.stem, out.parent, formats=(out.suffix.lstrip(".") or "png",))
    plt.close(fig)


def _cmd_compare(args):
    import pandas as pd

    import usvlos as ul
    names = _law_names(args.laws)
    out = _output_folder(args.out, "--out")
    scenario, laws = _load(args)
    _print_follow(scenario)
    results = {}
    for name in names:
        law, gains = _law(name, laws, {}, args.gains, scenario.path)
        print(_law_line(law, gains))
        results[name.upper()] = (ul.simulate(scenario, law), gains)
    table = pd.concat([r.metrics(t_start=args.t_start, parameters=False).assign(law=k)
                       for k, (r, _) in results.items()], ignore_index=True)
    table = table[["law"] + [c for c in table.columns if c != "law"]]
    table.to_csv(out / "metrics.csv", index=False, float_format="%.6g")
    _plot_runs(results, out / "compare.png", args.t_start)
    _plot_runs(results, out / "compare.pdf", args.t_start)
    print(_metrics_table(table, args.t_start))
    print(f"wrote {out / 'metrics.csv'}, {out / 'compare.png'}, {out / 'compare.pdf'}")
    return 0


def _metrics_table(table, t_start, cols=("rms_ye", "max_abs_ye", "overshoot", "settling_time")):
    """The compared laws' metrics, one row each, the units in the header."""
    width = max(len(c) + len(_METRIC_UNITS[c]) + 5 for c in cols)
    head = f"{'law':8s}" + "".join(f"{f'{c} [{_METRIC_UNITS[c]}]':>{width}s}" for c in cols)
    rows = [f"{r['law']:8s}" + "".join(f"{r[c]:>{width}.3f}" if math.isfinite(r[c])
                                       else f"{_NEVER.get(c, 'n/a'):>{width}s}" for c in cols)
            for _, r in table.iterrows()]
    return "\n".join([f"metrics over {_window(t_start)}:", head, *rows])


def _cmd_sweep(args):
    import usvlos as ul
    from usvlos.guidance import LAWS
    if args.law.lower() not in LAWS:
        raise CLIError(f"--law {args.law!r} is not known; choose from {sorted(LAWS)}")
    grid = parse_grid(args.grid, args.law)
    if not grid:
        raise CLIError("--grid NAME=... is needed at least once")
    overrides = parse_set(args.set, args.law)
    both = sorted(set(grid) & set(overrides))
    if both:
        raise CLIError(f"{both[0]} is given with --grid and with --set; give one")
    seeds = parse_seeds(args.seeds) if args.seeds is not None else None
    _output_file(args.out, "--out", must_write=False)   # a finished store may be read-only
    scenario, laws = _load(args)
    base, gains = _base_law(args.law, laws, args.gains, scenario.path)
    fixed = base.params() if base is not None else {}
    fixed.update(overrides)
    print(f"{args.law.upper()}: {gains} for the parameters not in the grid")
    fixed = {k: v for k, v in fixed.items() if k not in grid}
    table = ul.sweep(scenario, law=args.law, grid=grid, fixed=fixed, seeds=seeds,
                     store=args.out, progress=not args.quiet, t_start=args.t_start)
    print(f"{len(table)} runs; wrote {args.out}")
    return 0


def _cmd_animate(args):
    import usvlos as ul
    from usvlos import animation
    names = _law_names(args.laws)
    animation.check_options(args.out, args.fps, args.speedup)
    _output_file(args.out, "--out", (".gif", ".mp4"))
    scenario, laws = _load(args)
    # the frames of the whole duration (a run that ends early has fewer)
    animation.check_options(args.out, args.fps, args.speedup, duration=scenario.duration)
    _print_follow(scenario)
    results, gains = {}, {}
    for n in names:
        law, gains[n.upper()] = _law(n, laws, {}, args.gains, scenario.path)
        print(_law_line(law, gains[n.upper()]))
        results[n.upper()] = ul.simulate(scenario, law)
    files = animation.animate(results, args.out, fps=args.fps, speedup=args.speedup,
                              gains=gains)
    t_end = max(float(r.run(0)["t"].max()) for r in results.values())
    n = animation.frame_count(t_end, args.fps, args.speedup)
    w, h = animation.SIZE
    for f in files:
        print(f"wrote {f}: {n} frames of {w} x {h} px, {n / args.fps:.1f} s at {args.fps} fps "
              f"({t_end:.0f} s simulated), {Path(f).stat().st_size / 1e6:.2f} MB")
    return 0


def _cmd_figures(args):
    from usvlos.paper import figures
    unknown = [n for n in args.names if n not in figures.FIGURES]
    if unknown:
        raise CLIError(f"figure {unknown[0]!r} is not known; choose from {list(figures.FIGURES)}")
    out = _output_folder(args.out, "--out")
    files = figures.export_all(out, args.names)
    print(f"wrote {len(files)} files to {args.out}")
    return 0


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` shows every option's default (those without one say what applies)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "%(default)" in text or "(default" in text or action.default in (None, False,
                                                                           argparse.SUPPRESS):
            return text
        return super()._get_help_string(action)


#: the default start of the metrics window, s: the window of the fair comparison (notebook
#: 04, :class:`usvlos.paper.comparison.Objective`), after the approach from the start offset
T_START = 20.0


def _scenario_args(sp, mission=False, t_start=True):
    sp.add_argument("scenario", nargs="?", help="scenario name (see 'usvlos scenarios') "
                    "or .toml file")
    sp.add_argument("--duration", type=_finite_arg, help="override the duration, s (default: "
                    "the scenario's; 3600 s with --mission)")
    sp.add_argument("--vessel", help="override the vessel: a registered name (otter, "
                    "kinematic) or 'package.module:Factory' (default: the scenario's; the "
                    "Otter with --mission)")
    if t_start:
        sp.add_argument("--t-start", type=_finite_arg, default=T_START,
                        help="start of the metrics window, s, in [0, duration): the approach "
                        "from the start offset is not scored")
    if mission:
        sp.add_argument("--mission", help="a mission file (.waypoints, .plan, .csv, .gpx) or "
                        "the name of a shipped one (see 'usvlos missions'), instead of a "
                        "SCENARIO: the Otter at 1.5 m/s from its first point, no current "
                        "(default: none, a SCENARIO)")
        sp.add_argument("--turn-radius", type=_finite_arg, default=None,
                        help="fillet radius at the mission's waypoints, m (default: sharp "
                        "corners)")
    sp.add_argument("--follow", default=None, metavar="RULE",
                    help="follow a waypoints path leg by leg: along_track:R (MSS: the next leg "
                    "R m before the leg's end), radius:R (ArduPilot: within R m or past the "
                    "finish line), radius_only:R (the circle alone), mission[:R] (the "
                    "--mission's own acceptance radii, R m where an item leaves it, default 2) "
                    "or closest_point (default: the scenario's; projection)")
    sp.add_argument("--observer", type=_finite_arg, default=None, metavar="K_F",
                    help="MSS's LOS observer between the law and the autopilot, gain K_F > 0, "
                    "1/s (default: the scenario's; none)")


def _gains_arg(sp):
    sp.add_argument("--gains", choices=GAINS, default="tuned",
                    help="the laws' values: 'tuned' = the held-out tuning's (one search for "
                    "every law on a training family, data/results/tuned_heldout.csv; TLOS' arc "
                    "rule set to the path), 'nominal' = the scenario file's (set by hand, not "
                    "tuned) or the law's defaults; a law that was not tuned takes its nominal "
                    "values")


def _parser():
    p = _Parser(prog="usvlos", description="LOS path following of USVs: "
                "simulate, compare and sweep guidance laws.", formatter_class=_Formatter)
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def add(name, **kw):
        return sub.add_parser(name, formatter_class=_Formatter, **kw)

    s = add("scenarios", help="list the scenario files")
    s.set_defaults(func=_cmd_scenarios)

    s = add("missions", help="list the mission files shipped with the package")
    s.set_defaults(func=_cmd_missions)

    s = add("simulate", help="run one law on a scenario or mission")
    _scenario_args(s, mission=True)
    s.add_argument("--law", default="vfalos", help="guidance law")
    _gains_arg(s)
    s.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="law parameter (repeatable; NAME_deg in degrees, angles only; "
                   "default: none, the --gains values)")
    s.add_argument("--out", help="CSV file of the run's log (default: none)")
    s.add_argument("--plot", help="figure file (.png, .pdf or .svg; default: none)")
    s.add_argument("--quiet", action="store_true", help="no word while compiling")
    s.set_defaults(func=_cmd_simulate)

    s = add("compare", help="run several laws: metrics table + figure")
    _scenario_args(s, mission=True)
    s.add_argument("--laws", default="tlos,vfilos,vfalos", help="comma-separated laws")
    _gains_arg(s)
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--quiet", action="store_true", help="no word while compiling")
    s.set_defaults(func=_cmd_compare)

    s = add("sweep", help="parameter grid x seeds, resumable store")
    _scenario_args(s, mission=True)
    s.add_argument("--law", default="vfalos", help="guidance law")
    _gains_arg(s)
    s.add_argument("--grid", action="append", metavar="NAME=A:B:N|a,b,c",
                   help="law parameter swept (repeatable; default: none, at least one needed)")
    s.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="fixed law parameter (default: none, the --gains values)")
    s.add_argument("--seeds", help="A:B (range, B excluded) or a,b,c; integers in [0, 2**63) "
                   "(default: the scenario's seed)")
    s.add_argument("--out", required=True, help="store: .csv file (resumes if it exists)")
    s.add_argument("--quiet", action="store_true",
                   help="no progress bar and no word while compiling")
    s.set_defaults(func=_cmd_sweep)

    s = add("animate", help="MP4 (where ffmpeg exists) or GIF of a comparison")
    _scenario_args(s, mission=True, t_start=False)
    s.add_argument("--laws", default="vfalos", help="comma-separated laws")
    _gains_arg(s)
    s.add_argument("--out", required=True, help=".gif or .mp4 file")
    s.add_argument("--fps", type=_int_arg, default=10, help="frames per second, 1 to 60")
    s.add_argument("--speedup", type=_finite_arg, default=10.0,
                   help="simulated s per real s (at most 3000 frames)")
    s.add_argument("--quiet", action="store_true", help="no word while compiling")
    s.set_defaults(func=_cmd_animate)

    s = add("figures", help="regenerate the paper figures")
    s.add_argument("names", nargs="*", help="figure names (default: all)")
    s.add_argument("--out", default="figures", help="output folder")
    s.add_argument("--quiet", action="store_true", help="no word while compiling")
    s.set_defaults(func=_cmd_figures)

    s = add("cache", help="show or remove the compile cache's folders")
    s.add_argument("action", choices=("info", "clear", "warm"),
                   help="info: the folders and their sizes; clear: remove them all; warm: "
                   "compile the built-in laws and vessel loops not cached yet")
    s.set_defaults(func=_cmd_cache)
    return p


def _cmd_cache(args):
    from usvlos import _cache_admin
    if args.action == "warm":
        from usvlos import _warm
        ran = _warm.warm()
        print(f"compiled {len(ran)} law-vessel pair{'s' * (len(ran) != 1)}" if ran
              else "the built-in laws and vessel loops are compiled and cached")
        return 0
    if args.action == "clear":
        gone = _cache_admin.clear()
        for p in gone:
            print(f"removed {p}")
        if not gone:
            print("no cache folder to remove")
        return 0
    current, stale = _cache_admin.folders()
    here = _cache_admin.size(current) if current.is_dir() else 0
    print(f"in use: {current} ({here / 1e6:.1f} MB{'' if current.is_dir() else ', not made yet'})")
    for p in stale:
        print(f"stale:  {p} ({_cache_admin.size(p) / 1e6:.1f} MB; removed at the next compile "
              "or by 'usvlos cache clear')")
    if not stale:
        print("no stale folders")
    return 0


class _StderrNotes(logging.Handler):
    """Prints the engine's notes (what is being compiled) on stderr, flushed at once."""

    def emit(self, record):
        print(f"usvlos: {record.getMessage()}", file=sys.stderr, flush=True)


#: options whose value may start with "-" (a negative number or list): "--seeds -1,2"
_VALUE_OPTIONS = ("--seeds", "--duration", "--t-start", "--turn-radius", "--speedup",
                  "--fps", "--set", "--grid", "--observer")
_NEGATIVE = re.compile(r"^-[0-9.]")


def _join_negative_values(argv):
    """``["--seeds", "-1,2"]`` -> ``["--seeds=-1,2"]`` (argparse takes "-1,2" for an option)."""
    out = []
    k = 0
    while k < len(argv):
        tok = argv[k]
        if tok in _VALUE_OPTIONS and k + 1 < len(argv) and _NEGATIVE.match(argv[k + 1]):
            out.append(f"{tok}={argv[k + 1]}")
            k += 2
        else:
            out.append(tok)
            k += 1
    return out


def _report(e):
    msg = str(e).splitlines()[0] if str(e) else type(e).__name__
    print(f"usvlos: error: {msg}", file=sys.stderr)
    return 2


def main(argv=None):
    """Entry point of the ``usvlos`` console command."""
    argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except CLIError as e:
        return _report(e)
    from usvlos.simulate import SimulationError
    notes = logging.getLogger("usvlos.engine")
    handler, level = None, notes.level
    if not getattr(args, "quiet", False) and (args.func is not _cmd_cache
                                              or args.action == "warm"):
        handler = _StderrNotes(logging.INFO)
        notes.addHandler(handler)
        notes.setLevel(logging.INFO)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, KeyError, OSError, SimulationError) as e:
        return _report(e)
    except MemoryError:
        return _report(MemoryError("not enough memory for this run; shorten --duration or "
                                   "log less"))
    except KeyboardInterrupt:
        print("usvlos: interrupted", file=sys.stderr)
        return 130
    except Exception as e:
        # raised in the user's code (a law's module or functions): one line, where it was
        # raised; an exception of usvlos itself keeps its traceback (a bug to report)
        where = _user_frame(e)
        if where is None:
            raise
        return _report(RuntimeError(f"{type(e).__name__} in {where}: {e}"))
    finally:
        if handler is not None:
            notes.removeHandler(handler)
            notes.setLevel(level)


def _user_frame(exc):
    """``file, line N`` of the innermost frame of ``exc``'s traceback when it is outside
    usvlos, the standard library and the installed packages (the user's code); else None."""
    import sysconfig
    import traceback

    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return None
    inner = frames[-1]
    here = str(Path(__file__).resolve().parent)
    lib = {str(Path(p).resolve()) for k in ("stdlib", "platstdlib", "purelib", "platlib")
           if (p := sysconfig.get_paths().get(k))}
    f = str(Path(inner.filename).resolve())
    if f.startswith(here) or any(f.startswith(d) for d in lib) or inner.filename.startswith("<"):
        return None
    return f"{inner.filename}, line {inner.lineno}"


if __name__ == "__main__":
    sys.exit(main())
