"""Regime maps and robustness of the tuned laws: where VFALOS helps, where it does not.

The laws are the package's one tuned set, the held-out tuning of :mod:`usvlos.paper.tuning`
(``data/results/tuned_heldout.csv``, read by :func:`tuned_laws`): tuned once on the training
family of :func:`usvlos.paper.tuning.training_family` (the Otter at 1.5 m/s, the autopilot
without turn feed-forward, no noise) and judged here on scenarios that the tuning never saw. Every experiment is a batch over a *family* of
scenarios; each row of its table is one scenario run with every law (paired runs), with the
RMS cross-track error ``rms_<law>`` over ``t >= t_start``. The summaries use the paired
statistics of :mod:`usvlos.paper.stats`.

Experiments (each returns data; :mod:`usvlos.paper.regime_figures` draws it):

:func:`run_family`
    The runner: named paths x desired speeds x current speeds x current directions x seeds,
    one :func:`usvlos.simulate` batch per (path, law), with any plant, autopilot and sensor
    model.
:func:`radius_current_map`, :func:`direction_map`, :func:`speed_radius_map`
    The regime maps: circles of 5-40 m (both ways) x current speed, a straight line x the
    current direction (polar), desired speed x circle radius. :func:`ratio_table` reduces
    one to the median ratio VFALOS / peer per cell.
:func:`strong_current`
    A cross-current up to 1.2 m/s on a straight line with VFALOS' ``beta_max`` at the
    package's default 20 deg and at 80 deg: the steady offset ``Delta tan(crab - beta_max)``
    of a saturated estimate, and VFILOS, whose integral has no bound, without it.
:func:`off_design_speed`, :func:`model_mismatch`, :func:`saturation`, :func:`compass_bias`
    Robustness families on :func:`judgement_paths`: the gains tuned at 1.5 m/s judged at
    1.0 and 2.0 m/s; the plant's mass and linear damping +/-30 % under the autopilot designed
    on the nominal Otter; tighter yaw-rate and thrust limits (with the adaptive estimate's
    wind-up); a constant compass bias.
:func:`compute_all`, :func:`claim_rows`
    Every experiment at the sizes of notebook 10, and rows ``{claim, verdict, evidence, where}`` for the claims table, the evidence text made
    from the computed numbers, including the two faults this package cannot model (one
    weaker thruster; GNSS at 1 Hz with latency), stated as not testable with the reason.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np
import pandas as pd

from usvlos import paths as _paths
from usvlos.control import design_autopilot
from usvlos.environment import Current, SensorNoise
from usvlos.paper import comparison as cmp
from usvlos.paper import stats as _stats
from usvlos.simulate import SimulationError, simulate
from usvlos.vessels import Otter

__all__ = [
    "LAWS", "PEERS", "RESULTS", "RADII", "CURRENT_SPEEDS", "DIRECTIONS_DEG", "SPEEDS",
    "POLAR_DIRECTIONS_DEG", "STRONG_SPEEDS", "BETA_MAX_DEG", "JUDGEMENT_START", "WHERE",
    "tuned_laws", "describe_setting", "circle", "line", "judgement_paths", "run_family",
    "ratio_table", "radius_current_map", "direction_map", "speed_radius_map",
    "strong_current", "strong_onset", "off_design_speed", "mismatched_vessels",
    "model_mismatch", "saturation", "compass_bias", "summaries", "claim_rows",
    "NOTEBOOK_DIRECTIONS_DEG", "compute_all", "COLUMNS", "START", "END", "HEADING", "TABLE",
    "rows_table", "render_markdown", "replace_block", "main",
]

#: the laws every family runs: VFALOS and its two peers of the paper
LAWS = ("tlos", "vfilos", "vfalos")
#: the peers VFALOS is judged against
PEERS = ("vfilos", "tlos")
#: the tracked results (the held-out tuning's table)
RESULTS = Path(__file__).resolve().parents[2] / "data" / "results"
#: circle radii of the maps, m
RADII = (5.0, 10.0, 15.0, 20.0, 30.0, 40.0)
#: current speeds of the radius x current map, m/s
CURRENT_SPEEDS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
#: current directions of the circle maps and of the robustness families, deg
DIRECTIONS_DEG = tuple(range(0, 360, 30))
#: the current directions notebook 10 uses on the circle and robustness families, deg (its
#: rows quote the numbers of these sizes)
NOTEBOOK_DIRECTIONS_DEG = tuple(range(0, 360, 60))
#: current directions of the polar map on the line, deg
POLAR_DIRECTIONS_DEG = tuple(range(0, 360, 5))
#: desired speeds of the speed x radius map, m/s
SPEEDS = (1.0, 1.25, 1.5, 1.75, 2.0)
#: cross-current speeds of the strong-current lines, m/s
STRONG_SPEEDS = tuple(round(0.1 * i, 6) for i in range(13))
#: VFALOS' bound on its estimate: the package's default and a wide one, deg
BETA_MAX_DEG = (20.0, 80.0)
#: start of the robustness runs, m to starboard of the path (on the path, a run along a line
#: in a current along it would have y_e = 0 for every law, a ratio 0 / 0)
JUDGEMENT_START = 2.0
#: the notebook that shows the experiments of this module
WHERE = "notebooks/10_regimes_and_robustness.ipynb"

_LABEL = {"tlos": "TLOS", "vfilos": "VFILOS", "vfalos": "VFALOS"}
_LINE_LENGTH = 600.0


# ----------------------------------------------------------------------------------------
# The laws and the setting

@functools.cache
def _tuned(results):
    from usvlos.paper import tuning as _tu
    laws = _tu.tuned_laws(False, results=results)
    missing = [n for n in LAWS if n not in laws]
    if missing:
        raise ValueError(f"{_tu.TUNING_CSV} in {results} has no row for {missing}")
    return {n: laws[n] for n in LAWS}


def tuned_laws(results=None, beta_max=None):
    """The tuned TLOS, VFILOS and VFALOS: the held-out tuning without turn feed-forward
    (``tuned_heldout.csv``, :func:`usvlos.paper.tuning.tuned_laws`).

    Parameters
    ----------
    results : path, optional
        Folder of ``tuned_heldout.csv`` (default :data:`RESULTS`).
    beta_max : float, optional
        Replace VFALOS' bound on its estimate (rad); default: the tuned law's (the package's
        20 deg, which the tuning held fixed).

    Returns
    -------
    dict
        ``{"tlos": TLOS, "vfilos": VFILOS, "vfalos": VFALOS}`` with scalar parameters.

    Examples
    --------
    >>> laws = tuned_laws()
    >>> print(f"{np.rad2deg(laws['vfalos'].beta_max):.0f} deg, "
    ...       f"{np.rad2deg(tuned_laws(beta_max=np.deg2rad(80))['vfalos'].beta_max):.0f} deg")
    20 deg, 80 deg
    """
    laws = dict(_tuned(str(RESULTS if results is None else results)))
    if beta_max is not None:
        if not (isinstance(beta_max, (int, float)) and 0.0 < beta_max < math.pi / 2):
            raise ValueError(f"beta_max={beta_max!r} must be a number in (0, pi/2) rad")
        laws["vfalos"] = dataclasses.replace(laws["vfalos"], beta_max=float(beta_max))
    return laws


def describe_setting(laws=None, turn_feedforward=False):
    """One sentence naming the gains and the autopilot that an experiment used.

    Examples
    --------
    >>> print(describe_setting().split("; ")[-1])
    autopilot designed on the nominal Otter at 1.5 m/s, without turn feed-forward
    """
    laws = tuned_laws() if laws is None else laws
    a, i, t = laws["vfalos"], laws["vfilos"], laws["tlos"]
    tc = 1.0 / (a.gamma * a.delta)
    return (f"held-out tuned gains (data/results/tuned_heldout.csv): VFALOS Delta = "
            f"{a.delta:.3f} m, gamma = {a.gamma:.5f}, k = {a.k:.3f} 1/m, r_min = {a.r_min:.3f} "
            f"m, beta_max = {np.rad2deg(a.beta_max):.0f} deg (1/(gamma Delta) = {tc:.0f} s); "
            f"VFILOS sigma = {i.sigma:.5f}, the same Delta, k, r_min; TLOS Delta = "
            f"{t.delta_min:.3f}-{t.delta_max:.3f} m; autopilot designed on the nominal Otter "
            f"at 1.5 m/s, {'with' if turn_feedforward else 'without'} turn feed-forward")


# ----------------------------------------------------------------------------------------
# Paths and the family runner

def circle(radius, clockwise=True):
    """A circle of ``radius`` m about the origin, starting at its northernmost point."""
    return _paths.Circle(center=(0.0, 0.0), radius=float(radius), clockwise=bool(clockwise))


def line(length=_LINE_LENGTH):
    """A straight line towards north from the origin."""
    return _paths.Line((0.0, 0.0), (float(length), 0.0))


def judgement_paths(radii=(10.0, 20.0, 40.0)):
    """The held-out paths of the robustness families: circles of ``radii`` both ways and a
    straight line, ``{label: (labels, path)}`` (the runs start :data:`JUDGEMENT_START` m off).

    Examples
    --------
    >>> list(judgement_paths((10.0,)))
    ['line', 'R = 10 m cw', 'R = 10 m ccw']
    """
    out = {"line": (dict(radius=np.inf, clockwise=False), line())}
    for r in radii:
        for cw in (True, False):
            out[f"R = {r:g} m {'cw' if cw else 'ccw'}"] = (dict(radius=float(r), clockwise=cw),
                                                           circle(r, cw))
    return out


def _base():
    from usvlos.scenario_files import load_scenario
    base, _ = load_scenario("uturn")          # the Otter, dt 0.05 s, guidance at 10 Hz
    return base.replace(current=None, noise=None, disturbance=None)


def _nonneg_grid(name, values):
    a = np.atleast_1d(np.asarray(values, dtype=float))
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ValueError(f"{name}={values!r} must be a non-empty 1-D sequence of finite "
                         f"numbers >= 0")
    return a


def run_family(paths, laws=None, speeds=(1.5,), current_speeds=(0.2,),
               directions_deg=DIRECTIONS_DEG, seeds=(0,), vessel=None, controller=None,
               noise=None, duration=150.0, t_start=30.0, start_offset=0.0, columns=None,
               keep=None):
    """Run every law on every scenario of a family: the paired runs.

    The scenario grid is speeds x current speeds x directions x seeds per path, one batch
    of :func:`usvlos.simulate` per (path, law) (the law's state and the metrics only, unless
    ``columns`` asks for a log). Each run starts on the path (``start_offset`` m to
    starboard), on its tangent, at the desired speed.

    Parameters
    ----------
    paths : dict
        ``{label: (labels, path)}``: ``labels`` a dict of columns added to the rows.
    laws : dict, optional
        ``{name: GuidanceLaw}`` (default :func:`tuned_laws`).
    speeds, current_speeds, directions_deg : sequence of float
        Desired speeds (m/s), current speeds (m/s) and current directions (deg, towards).
    seeds : sequence of int
        Seeds of the sensor noise (paired: the same seed for every law).
    vessel : Vessel3DOF, optional
        The plant (default the Otter).
    controller : ControllerParams, optional
        The autopilot (default: designed on the nominal Otter, no turn feed-forward, also
        when ``vessel`` is another plant).
    noise : SensorNoise, optional
    duration, t_start : float
        Length of each run and start of the metrics window, s.
    start_offset : float
        Initial cross-track offset, m (to starboard).
    columns : sequence of str, optional
        Log these columns and the law's states; ``keep(name, labels, result)`` then
        receives each result.
    keep : callable, optional

    Returns
    -------
    DataFrame
        One row per scenario: ``path``, the path's labels, ``speed``, ``current_speed``,
        ``direction_deg``, ``seed``, ``rms_<law>`` and ``failed_<law>`` (a run that left the
        path's frame: its state became non-finite or it never produced a metric).

    Examples
    --------
    >>> fam = run_family({"line": ({}, line())}, current_speeds=[0.2], directions_deg=[90],
    ...                  duration=60.0)
    >>> print(f"{fam['rms_vfalos'].iloc[0]:.3f} {fam['rms_vfilos'].iloc[0]:.3f}")
    0.173 0.173
    """
    laws = tuned_laws() if laws is None else laws
    vessel = Otter() if vessel is None else vessel
    controller = design_autopilot(Otter()) if controller is None else controller
    U = _nonneg_grid("speeds", speeds)
    if np.any(U <= 0):
        raise ValueError(f"speeds={speeds!r} must be > 0")
    C = _nonneg_grid("current_speeds", current_speeds)
    D = np.atleast_1d(np.asarray(directions_deg, dtype=float))
    if D.ndim != 1 or D.size == 0 or not np.all(np.isfinite(D)):
        raise ValueError(f"directions_deg={directions_deg!r} must be a non-empty 1-D sequence "
                         f"of finite numbers")
    S = np.atleast_1d(np.asarray(seeds))
    if S.ndim != 1 or S.size == 0 or not np.issubdtype(S.dtype, np.integer):
        raise ValueError(f"seeds={seeds!r} must be a non-empty 1-D sequence of integers")
    gu, gc, gd, gs = (a.ravel() for a in np.meshgrid(U, C, D, S, indexing="ij"))
    base = _base().replace(vessel=vessel, controller=controller, noise=noise,
                           duration=float(duration), speed=gu, seed=gs.astype(np.int64),
                           current=Current(speed=gc, direction=np.deg2rad(gd)))
    frames = []
    for label, (labels, path) in paths.items():
        x0, y0, g0 = (float(v) for v in path.point_at(0.0)[:3])
        initial = dict(x=x0 - start_offset * math.sin(g0), y=y0 + start_offset * math.cos(g0),
                       psi=g0, u=gu, s=0.0)
        sc = base.replace(path=path, initial=initial)
        rows = pd.DataFrame({"path": label, **{k: v for k, v in labels.items()}, "speed": gu,
                             "current_speed": gc, "direction_deg": gd, "seed": gs})
        for name, law in laws.items():
            law = cmp.on_arcs(law, path)
            try:
                if columns:
                    res = simulate(sc, law, columns=list(columns) + list(law.states),
                                   t_start=t_start)
                else:
                    res = simulate(sc, law, log=False, t_start=t_start)
            except SimulationError as e:
                res = e.result
            m = res.metrics(t_start=t_start, parameters=False)["rms_ye"].to_numpy()
            failed = np.asarray(res.failed, dtype=bool) | ~np.isfinite(m)
            rows[f"rms_{name}"] = np.where(failed, np.nan, m)
            rows[f"failed_{name}"] = failed
            if keep is not None:
                keep(name, dict(path=label, **labels), res)
        frames.append(rows)
    return pd.concat(frames, ignore_index=True)


def ratio_table(family, index, columns, peer="vfilos", law="vfalos", how="median"):
    """The ratio ``rms_law / rms_peer`` per scenario, reduced per cell of ``index`` x
    ``columns`` (median, or ``how="max"`` / ``"min"``) over the other scenario keys.

    Examples
    --------
    >>> fam = pd.DataFrame({"radius": [5, 5, 10], "current_speed": [0.1, 0.1, 0.1],
    ...                     "rms_vfalos": [1.0, 2.0, 1.0], "rms_vfilos": [1.0, 1.0, 2.0]})
    >>> ratio_table(fam, "radius", "current_speed").to_numpy().ravel().tolist()
    [1.5, 0.5]
    """
    if how not in ("median", "max", "min"):
        raise ValueError(f"how={how!r} must be 'median', 'max' or 'min'")
    r = family[f"rms_{law}"] / family[f"rms_{peer}"]
    df = family[[index, columns]].assign(ratio=r)
    return df.pivot_table(index=index, columns=columns, values="ratio", aggfunc=how)


# ----------------------------------------------------------------------------------------
# The regime maps

def radius_current_map(radii=RADII, current_speeds=CURRENT_SPEEDS,
                       directions_deg=DIRECTIONS_DEG, speed=1.5, laws=None, duration=150.0,
                       t_start=30.0):
    """Circles of ``radii`` (both ways) x current speed x current direction, at ``speed``.

    Returns the :func:`run_family` table (columns ``radius``, ``clockwise``, ...). The map of
    the paper's question is ``ratio_table(table, "radius", "current_speed", peer)``.
    """
    paths = {}
    for r in radii:
        for cw in (True, False):
            paths[f"R = {r:g} m {'cw' if cw else 'ccw'}"] = (
                dict(radius=float(r), clockwise=cw), circle(r, cw))
    return run_family(paths, laws, speeds=[speed], current_speeds=current_speeds,
                      directions_deg=directions_deg, duration=duration, t_start=t_start)


def direction_map(current_speeds=(0.1, 0.2, 0.3, 0.4), directions_deg=POLAR_DIRECTIONS_DEG,
                  speed=1.5, start_offset=5.0, laws=None, duration=150.0, t_start=20.0):
    """A straight line towards north from ``start_offset`` m to starboard, x current speed x
    current direction (0 deg: along the path; 90 deg: to starboard, towards the start side).

    Starting to port in a current towards ``-theta`` is the mirror image of this family, so
    the full circle of directions covers both sides of the start."""
    return run_family({"line": (dict(radius=np.inf), line())}, laws, speeds=[speed],
                      current_speeds=current_speeds, directions_deg=directions_deg,
                      duration=duration, t_start=t_start, start_offset=start_offset)


def speed_radius_map(speeds=SPEEDS, radii=RADII, current_speed=0.2,
                     directions_deg=DIRECTIONS_DEG, laws=None, duration=150.0, t_start=30.0):
    """Desired speed x circle radius (both ways) in a ``current_speed`` current in every
    direction of ``directions_deg``; the gains and the autopilot stay those tuned at 1.5 m/s.
    """
    paths = {}
    for r in radii:
        for cw in (True, False):
            paths[f"R = {r:g} m {'cw' if cw else 'ccw'}"] = (
                dict(radius=float(r), clockwise=cw), circle(r, cw))
    return run_family(paths, laws, speeds=speeds, current_speeds=[current_speed],
                      directions_deg=directions_deg, duration=duration, t_start=t_start)


def strong_onset(beta_max, vessel=None, speed=1.5):
    """The cross-current (m/s) above which the crab angle the Otter needs on a line exceeds
    ``beta_max``: ``U_w sin(beta_max)`` at the operating point of
    :func:`usvlos.paper.adaptation.operating_point` (solved by bisection).

    Examples
    --------
    >>> print(f"{strong_onset(np.deg2rad(20.0)):.2f} m/s")
    0.58 m/s
    """
    from usvlos.paper.adaptation import operating_point
    vessel = Otter() if vessel is None else vessel
    lo, hi = 0.0, 0.99 * speed
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if operating_point(vessel, cross_current=mid, speed=speed)["heading_offset"] < beta_max:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def strong_current(cross_speeds=STRONG_SPEEDS, beta_max_deg=BETA_MAX_DEG, speed=1.5,
                   duration=1500.0, t_from=1200.0, laws=None):
    """A constant current across a straight line (towards 90 deg, to starboard), VFALOS with
    each ``beta_max`` and VFILOS, the tuned gains otherwise; a long run so that the tuned
    adaptation (1/(gamma Delta) about 90 s) settles well before ``t_from``.

    Returns
    -------
    DataFrame
        One row per law and cross-current: ``law`` (``vfalos@20`` for VFALOS with
        beta_max = 20 deg), ``beta_max_deg`` (NaN for VFILOS), ``cross_speed``, the tail
        (``t >= t_from``) mean cross-track offset ``offset`` and RMS ``rms_tail``, the crab
        angle ``crab_deg`` (minus the mean heading; the path points north), the estimate
        ``estimate_deg`` (VFALOS' beta_hat; NaN for VFILOS) and ``predicted`` = ``Delta tan(crab - beta_max)`` where the crab exceeds the bound, else 0.
    """
    base_laws = tuned_laws() if laws is None else laws
    v = _nonneg_grid("cross_speeds", cross_speeds)
    runs = {"vfilos": (base_laws["vfilos"], np.nan)}
    for b in beta_max_deg:
        runs[f"vfalos@{b:g}"] = (dataclasses.replace(base_laws["vfalos"],
                                                     beta_max=math.radians(b)), float(b))
    path = line(1.2 * speed * duration + 100.0)
    sc = _base().replace(path=path, duration=float(duration), speed=float(speed),
                         controller=design_autopilot(Otter()),
                         current=Current(speed=v, direction=math.pi / 2),
                         initial=dict(x=0.0, y=0.0, psi=0.0, u=float(speed), s=0.0))
    frames = []
    for name, (law, bdeg) in runs.items():
        cols = ["y_e", "psi"] + (["beta_hat"] if "beta_hat" in law.states else [])
        res = simulate(sc, law, columns=cols)
        t = res["t"]
        m = t >= t_from - 1e-9
        ye = np.where(m, res["y_e"], np.nan)
        crab = -np.nanmean(np.where(m, res["psi"], np.nan), axis=1)
        est = (np.nanmean(np.where(m, res["beta_hat"], np.nan), axis=1)
               if "beta_hat" in law.states else np.full(v.size, np.nan))
        pred = np.full(v.size, np.nan)
        if np.isfinite(bdeg):
            pred = law.delta * np.tan(np.maximum(crab - math.radians(bdeg), 0.0))
        frames.append(pd.DataFrame({
            "law": name, "beta_max_deg": bdeg, "cross_speed": v,
            "offset": np.nanmean(ye, axis=1), "rms_tail": np.sqrt(np.nanmean(ye ** 2, axis=1)),
            "crab_deg": np.rad2deg(crab), "estimate_deg": np.rad2deg(est), "predicted": pred}))
    return pd.concat(frames, ignore_index=True)


# ----------------------------------------------------------------------------------------
# Robustness families

def off_design_speed(speeds=(1.0, 1.5, 2.0), current_speeds=(0.1, 0.3),
                     directions_deg=DIRECTIONS_DEG, laws=None, paths=None):
    """The gains (and the autopilot) tuned at 1.5 m/s, judged at each desired speed on
    :func:`judgement_paths` in currents of ``current_speeds`` in every direction."""
    paths = judgement_paths() if paths is None else paths
    return run_family(paths, laws, speeds=speeds, current_speeds=current_speeds,
                      directions_deg=directions_deg, start_offset=JUDGEMENT_START)


def mismatched_vessels(fraction=0.3):
    """The plants of the model-mismatch family: ``{label: Vessel3DOF}``, the Otter with its
    whole mass matrix, or its linear surge, sway and yaw damping, scaled by ``1 -/+ fraction``.

    Examples
    --------
    >>> v = mismatched_vessels()
    >>> print(list(v), f"{v['mass +30 %'].M[0, 0]:.2f}")
    ['mass -30 %', 'mass +30 %', 'damping -30 %', 'damping +30 %'] 110.86
    """
    if not (isinstance(fraction, (int, float)) and 0.0 < fraction < 1.0):
        raise ValueError(f"fraction={fraction!r} must be a number in (0, 1)")
    nom = Otter()
    out = {}
    for sign, word in ((-1.0, "-"), (1.0, "+")):
        f = 1.0 + sign * fraction
        out[f"mass {word}{100 * fraction:.0f} %"] = dataclasses.replace(
            nom, mass_matrix=tuple(tuple(f * m for m in row) for row in nom.mass_matrix),
            name=f"Otter, mass x {f:g}")
    for sign, word in ((-1.0, "-"), (1.0, "+")):
        f = 1.0 + sign * fraction
        out[f"damping {word}{100 * fraction:.0f} %"] = dataclasses.replace(
            nom, surge_damping=f * nom.surge_damping, sway_damping=f * nom.sway_damping,
            yaw_damping=f * nom.yaw_damping, name=f"Otter, damping x {f:g}")
    return out


def model_mismatch(fraction=0.3, current_speeds=(0.1, 0.3), directions_deg=DIRECTIONS_DEG,
                   laws=None, paths=None):
    """The autopilot designed on the nominal Otter, the plant each of
    :func:`mismatched_vessels`; the table gains a ``plant`` column."""
    paths = judgement_paths() if paths is None else paths
    ctrl = design_autopilot(Otter())
    frames = []
    for label, vessel in mismatched_vessels(fraction).items():
        fam = run_family(paths, laws, current_speeds=current_speeds,
                         directions_deg=directions_deg, vessel=vessel, controller=ctrl,
                         start_offset=JUDGEMENT_START)
        frames.append(fam.assign(plant=label))
    return pd.concat(frames, ignore_index=True)


def saturation(r_max=0.15, thrust_fraction=0.6, radii=(5.0, 10.0, 20.0), current_speeds=(0.1, 0.3),
               directions_deg=DIRECTIONS_DEG, laws=None):
    """Tighter actuator limits on circles of ``radii`` (both ways): the autopilot's desired
    yaw rate limited to ``r_max`` rad/s (the default design allows 0.4 rad/s; a circle of
    radius R asks for U / R), or the shaft speed limited to ``sqrt(thrust_fraction)`` of the
    Otter's (``thrust_fraction`` of its thrust; the autopilot designed on the nominal Otter).

    Returns
    -------
    (family, windup)
        ``family``: the paired table with a ``limit`` column (``"nominal"``,
        ``"yaw rate <= 0.15 rad/s"``, ``"thrust x 0.6"`` at the defaults); ``windup``: per limit and path, VFALOS' largest
        ``|beta_hat|`` (deg), the share of runs whose estimate reaches the bound
        ``beta_max``, and VFILOS' largest ``|atan(sigma y_int / Delta)|`` (deg: the heading
        correction its integral holds on the path).
    """
    if not (isinstance(r_max, (int, float)) and r_max > 0):
        raise ValueError(f"r_max={r_max!r} must be a number > 0 (rad/s)")
    if not (isinstance(thrust_fraction, (int, float)) and 0.0 < thrust_fraction <= 1.0):
        raise ValueError(f"thrust_fraction={thrust_fraction!r} must be a number in (0, 1]")
    nom = Otter()
    paths = judgement_paths(radii)
    paths.pop("line")
    weak = dataclasses.replace(nom, n_max=nom.n_max * math.sqrt(thrust_fraction),
                               n_min=nom.n_min * math.sqrt(thrust_fraction),
                               name=f"Otter, thrust x {thrust_fraction:g}")
    limits = {"nominal": (nom, design_autopilot(nom)),
              f"yaw rate <= {r_max:g} rad/s": (nom, design_autopilot(nom, r_max=float(r_max))),
              f"thrust x {thrust_fraction:g}": (weak, design_autopilot(nom))}
    laws = tuned_laws() if laws is None else laws
    frames, wind = [], []
    for label, (vessel, ctrl) in limits.items():
        peaks = []

        def keep(name, labels, res, peaks=peaks):
            if name == "vfalos":
                peaks.append((labels["path"], "vfalos", np.nanmax(np.abs(res["beta_hat"]), axis=1)))
            elif name == "vfilos":
                law = laws["vfilos"]
                held = np.arctan(law.sigma * res["y_int"] / law.delta)
                peaks.append((labels["path"], "vfilos", np.nanmax(np.abs(held), axis=1)))

        fam = run_family(paths, laws, current_speeds=current_speeds,
                         directions_deg=directions_deg, vessel=vessel, controller=ctrl,
                         columns=["y_e"], keep=keep)
        frames.append(fam.assign(limit=label))
        bmax = laws["vfalos"].beta_max
        by = {}
        for p, name, pk in peaks:
            by.setdefault(p, {})[name] = pk
        for p, d in by.items():
            wind.append(dict(limit=label, path=p,
                             beta_hat_max_deg=float(np.rad2deg(d["vfalos"].max())),
                             share_at_bound=float(np.mean(d["vfalos"] >= bmax - 1e-9)),
                             vfilos_max_deg=float(np.rad2deg(d["vfilos"].max()))))
    return pd.concat(frames, ignore_index=True), pd.DataFrame(wind)


def compass_bias(biases_deg=(-3.0, 3.0), current_speeds=(0.1, 0.3),
                 directions_deg=DIRECTIONS_DEG, laws=None, paths=None):
    """A constant compass bias (:class:`usvlos.SensorNoise` ``heading_bias``) on
    :func:`judgement_paths`; the table gains a ``bias_deg`` column (0 for the reference)."""
    paths = judgement_paths() if paths is None else paths
    frames = []
    for b in (0.0,) + tuple(biases_deg):
        noise = SensorNoise(heading_bias=math.radians(b)) if b else None
        fam = run_family(paths, laws, current_speeds=current_speeds,
                         directions_deg=directions_deg, noise=noise,
                         start_offset=JUDGEMENT_START)
        frames.append(fam.assign(bias_deg=float(b)))
    return pd.concat(frames, ignore_index=True)


# ----------------------------------------------------------------------------------------
# Summaries and the claims rows

#: how a sub-family of a numeric column is named in the rows
_SUB = {"radius": "R = {:g} m", "speed": "U = {:g} m/s", "current_speed": "current {:g} m/s",
        "bias_deg": "compass bias {:+g} deg"}


def _sub_label(by, value):
    if isinstance(value, (int, float, np.floating, np.integer)):
        return _SUB.get(by, by + " = {:g}").format(float(value))
    return str(value)


def summaries(family, by, peer, law="vfalos", strata="path", n_boot=2000, seed=0):
    """Paired summaries of ``law`` against ``peer`` per value of the column ``by``
    (:func:`usvlos.paper.stats.paired_by`, stratified by ``strata``), and the number of
    scenarios left out because a run failed.

    Returns
    -------
    (dict, int)
        ``{f"{by} = {value}": PairedSummary}`` and the count of failed pairs.
    """
    ok = ~(family[f"failed_{law}"] | family[f"failed_{peer}"])
    f = family[ok]
    labels = [_sub_label(by, v) for v in f[by]]
    out = _stats.paired_by(f[f"rms_{law}"].to_numpy(), f[f"rms_{peer}"].to_numpy(), labels,
                           strata=None if strata is None else f[strata].to_numpy(),
                           n_boot=n_boot, seed=seed)
    return out, int((~ok).sum())


def _family_row(claim, family, by, peer, family_text, where, law="vfalos"):
    subs, failed = summaries(family, by, peer, law)
    word, boundary = _stats.verdict(subs)
    n = sum(s.n for s in subs.values())
    parts = "; ".join(f"{k}: {s.short()}" for k, s in subs.items())
    fail = f"; {failed} pairs left out (a run failed)" if failed else ""
    return dict(claim=claim, verdict=word,
                evidence=(f"{family_text[:1].upper()}{family_text[1:]}; {n} paired scenarios. RMS y_e of VFALOS relative to "
                          f"{_LABEL[peer]}, median [95 % CI] per sub-family: {parts}{fail}. "
                          f"{boundary[0].upper() + boundary[1:]}."),
                where=where)


def _strong_row(strong, where, excess_threshold=0.05):
    """The strong-current row: where VFALOS' tail offset exceeds VFILOS' by more than
    ``excess_threshold`` m (both still settle slowly with the tuned gains)."""
    rows = []
    vi = strong[strong["law"] == "vfilos"].set_index("cross_speed")
    first_default = np.nan
    for b in sorted(strong["beta_max_deg"].dropna().unique()):
        a = strong[strong["law"] == f"vfalos@{b:g}"].set_index("cross_speed")
        excess = a["offset"].abs() - vi["offset"].abs()
        above = excess.index[excess > excess_threshold]
        first = float(above.min()) if len(above) else np.nan
        if b == BETA_MAX_DEG[0]:
            first_default = first
        v_top = float(a.index.max())
        kept = (f"no excess offset over VFILOS above {excess_threshold:.2f} m"
                if not len(above) else f"an excess offset over VFILOS from {first:.1f} m/s")
        rows.append(f"beta_max = {b:g} deg: {kept}; at {v_top:.1f} m/s offset "
                    f"{a.loc[v_top, 'offset']:.3f} m, estimate {a.loc[v_top, 'estimate_deg']:.1f}"
                    f" deg for a crab of {a.loc[v_top, 'crab_deg']:.1f} deg, predicted Delta "
                    f"tan(crab - beta_max) = {a.loc[v_top, 'predicted']:.3f} m; the crab reaches "
                    f"beta_max at {strong_onset(math.radians(b)):.2f} m/s")
    v_top = float(vi.index.max())
    word = "holds" if np.isnan(first_default) else "depends on the regime"
    return dict(
        claim="VFALOS follows strong cross-currents as well as VFILOS (beta_max as the package "
              "sets it, 20 deg, and a wide 80 deg)",
        verdict=word,
        evidence=(f"Straight line, constant current across it "
                  f"{strong['cross_speed'].min():.1f}-{strong['cross_speed'].max():.1f} m/s, "
                  f"tail mean offset: " + "; ".join(rows) + f". VFILOS (its integral has no "
                  f"bound) {vi.loc[v_top, 'offset']:.3f} m at {v_top:.1f} m/s. Tuned gains "
                  f"without turn feed-forward."),
        where=where)


def _values(x, unit):
    v = sorted(set(np.round(np.asarray(x, dtype=float), 6)))
    return ", ".join(f"{a:g}" for a in v) + unit


def _grid_text(fam):
    """The family's grid in words, from the table itself."""
    parts = []
    if "radius" in fam:
        r = fam["radius"].to_numpy(float)
        circ = r[np.isfinite(r)]
        names = []
        if np.any(~np.isfinite(r)):
            names.append("a straight line")
        if circ.size:
            names.append(f"circles of R = {_values(circ, ' m')} both ways")
        parts.append(" and ".join(names))
    parts.append(f"desired speed {_values(fam['speed'], ' m/s')}")
    parts.append(f"currents {_values(fam['current_speed'], ' m/s')} x "
                 f"{fam['direction_deg'].nunique()} directions")
    for col, word in (("plant", "plants"), ("limit", "limits"), ("bias_deg", "compass bias")):
        if col in fam:
            vals = (_values(fam[col], " deg") if col == "bias_deg"
                    else ", ".join(dict.fromkeys(map(str, fam[col]))))
            parts.append(f"{word} {vals}")
    if fam["seed"].nunique() > 1:
        parts.append(f"{fam['seed'].nunique()} seeds")
    return "; ".join(parts)


def _windup_text(windup):
    parts = []
    for lim, g in windup.groupby("limit", sort=False):
        parts.append(f"{lim}: VFALOS |beta_hat| up to {g['beta_hat_max_deg'].max():.1f} deg "
                     f"(at the bound in {100 * g['share_at_bound'].mean():.0f} % of runs), "
                     f"VFILOS's integral up to {g['vfilos_max_deg'].max():.1f} deg")
    return "; ".join(parts)


def compute_all(directions_deg=NOTEBOOK_DIRECTIONS_DEG, laws=None):
    """Every experiment of the claim rows, with the arguments notebook 10 uses (about a
    minute warm at the default six directions): the ``results`` of :func:`claim_rows`, so
    that ``claim_rows(compute_all())`` gives the rows the notebook prints."""
    d = tuple(directions_deg)
    return {"radius_current": radius_current_map(directions_deg=d, laws=laws),
            "direction": direction_map(laws=laws),
            "speed_radius": speed_radius_map(directions_deg=d, laws=laws),
            "strong": strong_current(laws=laws),
            "off_design": off_design_speed(directions_deg=d, laws=laws),
            "mismatch": model_mismatch(directions_deg=d, laws=laws),
            "saturation": saturation(directions_deg=d, laws=laws),
            "bias": compass_bias(directions_deg=d, laws=laws)}


def claim_rows(results, where=WHERE):
    """Rows ``{claim, verdict, evidence, where}`` from computed experiments.

    Parameters
    ----------
    results : dict
        Any of ``"radius_current"``, ``"direction"``, ``"speed_radius"`` (tables of the map
        functions), ``"strong"`` (:func:`strong_current`), ``"off_design"``,
        ``"mismatch"``, ``"saturation"`` (the pair of :func:`saturation`), ``"bias"``;
        missing keys give no row. The two faults this package cannot model always give
        their "not testable here" rows.
    where : str
        The notebook that prints the numbers.

    Returns
    -------
    list of dict
    """
    rows = []
    setting = "held-out tuned gains, autopilot without turn feed-forward"
    specs = (
        ("radius_current", "radius", "on circles in a current", "1. Radius x current"),
        ("direction", "current_speed", "on a straight line in a current",
         "2. Current direction"),
        ("speed_radius", "speed", "on circles at other desired speeds", "3. Speed x radius"),
        ("off_design", "speed", "off the design speed (tuned at 1.5 m/s)",
         "5. Off the design speed"),
        ("mismatch", "plant", "under model mismatch (autopilot designed on the nominal Otter)",
         "6. Model mismatch"),
        ("saturation", "limit", "with tighter actuator limits", "7. Actuator saturation"),
        ("bias", "bias_deg", "with a compass bias", "8. Sensor faults"),
    )
    for peer in PEERS:
        for key, by, what, section in specs:
            if key not in results:
                continue
            fam = results[key][0] if key == "saturation" else results[key]
            r = _family_row(f"VFALOS more accurate than {_LABEL[peer]} {what}", fam, by, peer,
                            f"{_grid_text(fam)}; {setting}", f"{where}, section '{section}'")
            if key == "saturation":
                r["evidence"] += f" Wind-up of the estimates: {_windup_text(results[key][1])}."
            rows.append(r)
    if "strong" in results:
        rows.insert(0, _strong_row(results["strong"], f"{where}, section '4. Strong currents'"))
    rows.append(dict(
        claim="robustness to one weaker thruster", verdict=_stats.NOT_TESTABLE,
        evidence=("Not testable here: the 3-DOF model (usvlos.vessels.Vessel3DOF) has one pair "
                  "of thrust coefficients (k_pos, k_neg) and one shaft range (n_min, n_max) for "
                  "both propellers, and the autopilot's thrust allocation reads the plant's own "
                  "coefficients, so a weaker propeller cannot be given to the plant without the "
                  "allocation knowing it. It needs per-propeller coefficients in the plant's "
                  "dynamics and an allocation that keeps the nominal ones."),
        where=f"{where}, section '8. Sensor faults'"))
    rows.append(dict(
        claim="robustness to GNSS at 1 Hz with latency", verdict=_stats.NOT_TESTABLE,
        evidence=("Not testable here: the loop measures the position as the true position plus "
                  "an additive noise table drawn before the run on the guidance grid (10 Hz); a "
                  "fix held for 1 s and delayed by a latency depends on the past true positions, "
                  "which no such table can express. It needs, in the loop's measurement step, a "
                  "delay line of the true position and a hold at the GNSS rate."),
        where=f"{where}, section '8. Sensor faults'"))
    return rows


# ----------------------------------------------------------------------------------------
# The README block of these rows (beside the claims table of :mod:`usvlos.paper.claims`)

#: the columns of the rows, of their CSV and of the README block
COLUMNS = ("claim", "verdict", "evidence", "where")
#: the marker lines of the README block
START, END = "<!-- regimes:start -->", "<!-- regimes:end -->"
HEADING = "## Regimes and robustness, checked"
#: the tracked CSV of the rows that notebook 10 computes (written with USVLOS_WRITE_RESULTS=1)
TABLE = RESULTS / "regimes_claims.csv"


def rows_table(rows):
    """The rows of :func:`claim_rows` as a table of strings, columns :data:`COLUMNS`.

    Examples
    --------
    >>> t = rows_table([dict(claim="a", verdict="tie", evidence="1.0 %", where="nb")])
    >>> print(t.to_csv(index=False).strip())
    claim,verdict,evidence,where
    a,tie,1.0 %,nb
    """
    table = pd.DataFrame(list(rows), columns=list(COLUMNS))
    bad = [c for c in COLUMNS if table[c].isna().any()]
    if bad:
        raise ValueError(f"rows lack values in the columns {bad}")
    return table.astype(str)


def render_markdown(table):
    """The table as Markdown, between :data:`START` and :data:`END` (the claims table's
    form, :func:`usvlos.paper.claims.render_markdown`).

    Examples
    --------
    >>> print(render_markdown(rows_table([dict(claim="a", verdict="tie", evidence="x | y",
    ...                                        where="nb")])))
    <!-- regimes:start -->
    | claim | verdict | evidence | where |
    |---|---|---|---|
    | a | **tie** | x \\| y | nb |
    <!-- regimes:end -->
    """
    from usvlos.paper import claims as _claims
    return _claims.render_markdown(table, columns=COLUMNS, start=START, end=END)


def replace_block(text, block):
    """``text`` with its regimes block replaced by ``block`` (appended under
    :data:`HEADING` if the markers are absent)."""
    from usvlos.paper import claims as _claims
    return _claims.replace_block(text, block, start=START, end=END, heading=HEADING)


def main(argv=None):
    """``python -m usvlos.paper.regimes [--readme README.md] [--csv PATH] [--from-csv PATH]``:
    compute the rows (:func:`compute_all`, about a minute warm) or read them from a CSV, write
    the CSV, rewrite the README block."""
    from usvlos.paper import claims as _claims
    return _claims.table_main(argv, "python -m usvlos.paper.regimes", "regimes",
                              lambda: rows_table(claim_rows(compute_all())), render_markdown,
                              replace_block)


if __name__ == "__main__":
    raise SystemExit(main())
