"""The ``usvlos`` command: simulate, compare, sweep, animate, figures, scenarios.

Every subcommand has ``--help``. Exit code 0 on success; bad input gives one line
``usvlos: error: ...`` on stderr and exit code 2 (no traceback).

Examples (shell)::

    usvlos scenarios
    usvlos simulate uturn --law vfalos --set delta=5 --out run.csv --plot run.png
    usvlos simulate --mission lake.waypoints --turn-radius 5 --law vfalos --out run.csv
    usvlos compare uturn --laws tlos,vfilos,vfalos --out results/uturn
    usvlos sweep uturn --law vfalos --grid k=0.1:1.0:10 --grid r_min=0.5,1,2 --out sweep.csv
    usvlos animate uturn --laws tlos,vfalos --out uturn.gif
    usvlos figures --out figures/
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["main", "parse_grid", "parse_set"]


class CLIError(ValueError):
    """A bad command line (reported as one line, exit code 2)."""


def _number(text, what):
    try:
        v = float(text)
    except ValueError:
        raise CLIError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise CLIError(f"{what}: {text!r} must be finite")
    return v


def parse_set(items):
    """``["delta=5", "k=0.3"]`` -> ``{"delta": 5.0, "k": 0.3}`` (``*_deg`` in degrees).

    Examples
    --------
    >>> parse_set(["delta=5", "beta_max_deg=10"])
    {'delta': 5.0, 'beta_max': 0.17453292519943295}
    """
    out = {}
    for item in items or []:
        key, sep, val = item.partition("=")
        if not sep or not key:
            raise CLIError(f"--set {item!r}: expected NAME=VALUE")
        if val.lower() in ("true", "false"):
            v = val.lower() == "true"
        else:
            v = _number(val, f"--set {key}")
        if key.endswith("_deg"):
            key, v = key[:-4], math.radians(v)
        out[key] = v
    return out


def parse_grid(items):
    """``["k=0.1:1.0:10", "r_min=0.5,1,2"]`` -> ``{"k": linspace(0.1, 1, 10), "r_min": [...]}``.

    ``A:B:N`` is N values from A to B inclusive; ``a,b,c`` lists the values.

    Examples
    --------
    >>> g = parse_grid(["k=0.1:1.0:4", "r_min=0.5,1,2"])
    >>> g["k"].round(2).tolist(), g["r_min"].tolist()
    ([0.1, 0.4, 0.7, 1.0], [0.5, 1.0, 2.0])
    """
    grid = {}
    for item in items or []:
        key, sep, spec = item.partition("=")
        if not sep or not key or not spec:
            raise CLIError(f"--grid {item!r}: expected NAME=A:B:N or NAME=a,b,c")
        if key in grid:
            raise CLIError(f"--grid {key} is given twice")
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
        if key.endswith("_deg"):
            key, values = key[:-4], np.deg2rad(values)
        grid[key] = values
    return grid


def _load(args):
    from usvlos.scenario_files import load_scenario
    if getattr(args, "mission", None):
        from usvlos import missions
        from usvlos.scenario import Scenario
        from usvlos.vessels import Otter
        mission = missions.load(args.mission)
        path = mission.path(turn_radius=args.turn_radius)
        scenario = Scenario(vessel=Otter(), path=path, duration=args.duration or 3600.0,
                            speed=1.5, initial=dict(x=float(mission.points[0][0]),
                                                    y=float(mission.points[0][1]), s=0.0))
        if args.scenario:
            raise CLIError("give a SCENARIO or --mission, not both")
        return scenario, {}
    if not args.scenario:
        raise CLIError("a SCENARIO (name or .toml file) or --mission FILE is needed")
    scenario, laws = load_scenario(args.scenario)
    if getattr(args, "duration", None):
        scenario = scenario.replace(duration=args.duration)
    return scenario, laws


def _law(name, laws, overrides):
    from usvlos.guidance import LAWS, make_law
    key = name.lower()
    if key not in LAWS:
        raise CLIError(f"--law {name!r} is not known; choose from {sorted(LAWS)}")
    if key in laws:
        params = laws[key].params()
        params.update(overrides)
        return type(laws[key])(**params)
    return make_law(key, **overrides)


def _cmd_scenarios(args):
    from usvlos.scenario_files import list_scenarios
    for name, desc in list_scenarios().items():
        print(f"{name:16s} {desc}")
    return 0


def _cmd_simulate(args):
    import usvlos as ul
    scenario, laws = _load(args)
    law = _law(args.law, laws, parse_set(args.set))
    res = ul.simulate(scenario, law)
    m = res.metrics(t_start=args.t_start)
    cols = ["rms_ye", "mean_abs_ye", "max_abs_ye", "overshoot", "settling_time",
            "time_to_complete"]
    print(f"{law.name}: " + ", ".join(f"{c}={m[c][0]:.3f}" for c in cols))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        res.df.to_csv(args.out, index=False)
        print(f"wrote {args.out}")
    if args.plot:
        _plot_runs({law.name: res}, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _plot_runs(results, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from usvlos import plotting
    with plotting.style():
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(plotting.DOUBLE, 3.0))
        first = True
        for name, res in results.items():
            plotting.plot_trajectory(res, ax=a1, path=first, label=name)
            plotting.plot_cross_track(res, ax=a2, labels=[name])
            first = False
        a1.legend()
        a2.legend()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    plotting.export(fig, out.stem, out.parent, formats=(out.suffix.lstrip(".") or "png",))
    plt.close(fig)


def _cmd_compare(args):
    import pandas as pd

    import usvlos as ul
    scenario, laws = _load(args)
    names = [n.strip() for n in args.laws.split(",") if n.strip()]
    if not names:
        raise CLIError("--laws needs at least one law")
    results = {}
    for name in names:
        results[name.upper()] = ul.simulate(scenario, _law(name, laws, {}))
    table = pd.concat([r.metrics(t_start=args.t_start, parameters=False).assign(law=k)
                       for k, r in results.items()], ignore_index=True)
    table = table[["law"] + [c for c in table.columns if c != "law"]]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "metrics.csv", index=False, float_format="%.6g")
    _plot_runs(results, out / "compare.png")
    _plot_runs(results, out / "compare.pdf")
    print(table[["law", "rms_ye", "max_abs_ye", "overshoot", "settling_time"]]
          .to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"wrote {out / 'metrics.csv'}, {out / 'compare.png'}, {out / 'compare.pdf'}")
    return 0


def _cmd_sweep(args):
    import usvlos as ul
    scenario, laws = _load(args)
    grid = parse_grid(args.grid)
    if not grid:
        raise CLIError("--grid NAME=... is needed at least once")
    fixed = laws[args.law.lower()].params() if args.law.lower() in laws else {}
    fixed.update(parse_set(args.set))
    fixed = {k: v for k, v in fixed.items() if k not in grid}
    seeds = None
    if args.seeds:
        a, sep, b = args.seeds.partition(":")
        try:
            seeds = range(int(a), int(b)) if sep else [int(s) for s in args.seeds.split(",")]
        except ValueError:
            raise CLIError(f"--seeds {args.seeds!r}: expected A:B or a,b,c") from None
    table = ul.sweep(scenario, law=args.law, grid=grid, fixed=fixed, seeds=seeds,
                     store=args.out, progress=not args.quiet, t_start=args.t_start)
    print(f"{len(table)} runs; wrote {args.out}")
    return 0


def _cmd_animate(args):
    import usvlos as ul
    from usvlos import animation
    scenario, laws = _load(args)
    names = [n.strip() for n in args.laws.split(",") if n.strip()]
    results = {n.upper(): ul.simulate(scenario, _law(n, laws, {})) for n in names}
    files = animation.animate(results, args.out, fps=args.fps, speedup=args.speedup)
    print("wrote " + ", ".join(files))
    return 0


def _cmd_figures(args):
    from usvlos.paper import figures
    files = figures.export_all(args.out, args.names)
    print(f"wrote {len(files)} files to {args.out}")
    return 0


def _parser():
    p = argparse.ArgumentParser(prog="usvlos", description="LOS path following of USVs: "
                                "simulate, compare and sweep guidance laws.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def scenario_args(sp, mission=False):
        sp.add_argument("scenario", nargs="?", help="scenario name (see 'usvlos scenarios') "
                        "or .toml file")
        sp.add_argument("--duration", type=float, help="override the duration, s")
        sp.add_argument("--t-start", type=float, default=None,
                        help="start of the metrics window, s")
        if mission:
            sp.add_argument("--mission", help="a .waypoints, .plan, .csv or .gpx mission file")
            sp.add_argument("--turn-radius", type=float, default=None,
                            help="fillet radius at the mission's waypoints, m")

    s = sub.add_parser("scenarios", help="list the scenario files")
    s.set_defaults(func=_cmd_scenarios)

    s = sub.add_parser("simulate", help="run one law on a scenario or mission")
    scenario_args(s, mission=True)
    s.add_argument("--law", default="vfalos", help="guidance law (default vfalos)")
    s.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="law parameter (repeatable; NAME_deg in degrees)")
    s.add_argument("--out", help="CSV file of the run's log")
    s.add_argument("--plot", help="figure file (.png or .pdf)")
    s.set_defaults(func=_cmd_simulate)

    s = sub.add_parser("compare", help="run several laws: metrics table + figure")
    scenario_args(s, mission=True)
    s.add_argument("--laws", default="tlos,vfilos,vfalos", help="comma-separated laws")
    s.add_argument("--out", required=True, help="output folder")
    s.set_defaults(func=_cmd_compare)

    s = sub.add_parser("sweep", help="parameter grid x seeds, resumable store")
    scenario_args(s, mission=True)
    s.add_argument("--law", default="vfalos")
    s.add_argument("--grid", action="append", metavar="NAME=A:B:N|a,b,c", help="repeatable")
    s.add_argument("--set", action="append", metavar="NAME=VALUE", help="fixed law parameter")
    s.add_argument("--seeds", help="A:B (range) or a,b,c")
    s.add_argument("--out", required=True, help="store: .csv file (resumes if it exists)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_sweep)

    s = sub.add_parser("animate", help="GIF (and MP4 where ffmpeg exists) of a comparison")
    scenario_args(s, mission=True)
    s.add_argument("--laws", default="vfalos", help="comma-separated laws")
    s.add_argument("--out", required=True, help=".gif or .mp4 file")
    s.add_argument("--fps", type=int, default=10)
    s.add_argument("--speedup", type=float, default=10.0, help="simulated s per real s")
    s.set_defaults(func=_cmd_animate)

    s = sub.add_parser("figures", help="regenerate the paper figures")
    s.add_argument("names", nargs="*", help="figure names (default: all)")
    s.add_argument("--out", default="figures")
    s.set_defaults(func=_cmd_figures)
    return p


def main(argv=None):
    """Entry point of the ``usvlos`` console command."""
    parser = _parser()
    args = parser.parse_args(argv)
    from usvlos.simulate import SimulationError
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, KeyError, OSError, SimulationError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        print(f"usvlos: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("usvlos: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
