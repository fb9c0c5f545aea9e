"""Fair comparison of the guidance laws: one tuning search for all, then judgement elsewhere.

The paper compares VFALOS with TLOS and VFILOS at hand-picked gains. This module gives every
law the *same* chance instead, and then judges the tuned laws on paths and disturbances they
were not tuned on. What stands in for what:

- the three comparison paths (``usvlos/data/scenarios``: uturn, lawnmower, curve) are
  "paper-style": the paper shows them but gives no geometry;
- VFILOS is a reconstruction (after Wang et al. 2023, see :class:`usvlos.guidance.VFILOS`);
- the lake scenario is modelled (current, disturbance and noise levels chosen here), not
  measured;
- the Otter (Fossen's MSS model) stands in for the paper's boat;
- the paper gives no parameter values: the laws' values come from the tuning search below,
  the environment's from the scenario files.

Experiments (each returns data; the figure functions only draw it):

:func:`tune`, :func:`tune_all`, :func:`default_tuning`
    A random (Latin hypercube) search of a fixed budget over a law's parameter
    :class:`Space`, in rounds that zoom in on the best point so far; every round is ONE batch
    call of :func:`usvlos.simulate`. The same budget, rounds and :class:`Objective` for every
    law make the search fair.
:func:`default_spaces`
    Search spaces of the six laws, made comparable through the linearised equivalences of
    the laws (``docs/theory.md``, the guidance laws): ILOS is searched in its equivalent ALOS
    gain ``sigma / Delta^2`` and VFILOS in ``sigma U / Delta^2``, over the same range as ALOS'
    and VFALOS' ``gamma``. TLOS applies Lenes' ``Delta = Delta_min`` on arcs only: where
    ``|kappa|`` exceeds :data:`KAPPA_ARC_FRACTION` times the path's largest curvature
    (:func:`on_arcs`).
:func:`evaluate`, :func:`default_evaluation`
    Full logs and metrics of tuned laws on a set of scenarios (the paper's three paths).
:func:`monte_carlo`, :func:`summarize`, :func:`lake_study`
    One batch per law over many seeds (each run its own realisation of current, disturbance
    and noise), the mean, spread and percentiles of each metric, and the percentile bands of
    the cross-track error along the path (:class:`MonteCarloStudy`).
:func:`robustness_envelope`, :func:`default_envelopes`
    For each law and current direction, the largest current speed under which the vessel
    still follows the path: a direction x speed grid in one batch per law.
:func:`sensitivity`
    The whole tuning repeated over effort weights, sensor-noise levels, with and without the
    autopilot's turn feed-forward (and any speed law): does the winner change?

The figure functions (:func:`tuning_figure`, :func:`paths_figure`, :func:`cross_track_figure`,
:func:`monte_carlo_figure`, :func:`lake_figure`, :func:`envelope_figure`) take these results
and return a matplotlib Figure drawn in the paper style (:func:`usvlos.plotting.style`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from usvlos import paths as _paths
from usvlos import plotting as _plotting
from usvlos.control import design_autopilot
from usvlos.environment import Current, SensorNoise
from usvlos.guidance.laws import LAWS, GuidanceLaw, make_law
from usvlos.guidance.speed import SpeedLaw
from usvlos.simulate import METRIC_COLUMNS, Scenario, SimulationError, simulate

__all__ = [
    "LAW_ORDER", "PAPER_PATHS", "LAW_COLORS", "LAW_STYLES", "DEFAULT_BUDGET", "DEFAULT_SEED",
    "DEFAULT_MC_SEEDS", "ENVELOPE_DIRECTIONS_DEG", "ENVELOPE_SPEEDS", "KAPPA_ARC_FRACTION",
    "NOMINAL_NOISE", "PAPER_SPEED_LAW", "envelope_scenario",
    "Space", "Objective", "TuneResult", "check_search", "search_result", "tune", "tune_all", "default_spaces",
    "training_scenario", "on_arcs", "laws_of", "noise_at", "autopilot",
    "configure", "default_tuning", "evaluate", "default_evaluation",
    "monte_carlo", "summarize", "MonteCarloStudy", "lake_study", "spread_bands",
    "robustness_envelope", "default_envelopes", "sensitivity", "winners",
    "tuning_figure", "paths_figure", "cross_track_figure", "monte_carlo_figure",
    "lake_figure", "envelope_figure", "arc_window", "arc_figure", "TUNED_PARAMETERS", "NOTEBOOK04_TUNING", "tuned_parameters", "tuned_laws",
]

#: the laws compared, baselines first
LAW_ORDER = ("los", "ilos", "alos", "tlos", "vfilos", "vfalos")
#: the paper's three comparison paths (usvlos/data/scenarios/*.toml), "paper-style": the
#: paper gives no geometry
PAPER_PATHS = ("uturn", "lawnmower", "curve")
#: each law's colour and line style: the package's palette (:mod:`usvlos.plotting`)
LAW_COLORS = _plotting.LAW_COLORS
LAW_STYLES = _plotting.LAW_STYLES
_BASELINES = ("los", "ilos", "alos")
#: the settings of notebook 04 and of ``make figures``
DEFAULT_BUDGET = 256
DEFAULT_SEED = 0
DEFAULT_MC_SEEDS = 100
ENVELOPE_DIRECTIONS_DEG = tuple(range(0, 360, 15))
ENVELOPE_SPEEDS = tuple(round(0.02 * i, 6) for i in range(71))      # 0 to 1.4 m/s
#: TLOS uses Delta_min where |kappa| > KAPPA_ARC_FRACTION x the path's largest |kappa|
KAPPA_ARC_FRACTION = 0.5
#: nominal sensor noise: the lake scenario's GNSS (0.3 m per axis) and compass (1 deg)
NOMINAL_NOISE = SensorNoise(position_std=0.3, heading_std=math.radians(1.0))
#: the paper's speed law (eq. 30) with a peak of 1.5 m/s, the constant speed of the scenarios
PAPER_SPEED_LAW = SpeedLaw(u_max=1.0, u_min=0.5, y_max=5.0, chi_max=math.pi / 2,
                           variant="paper")


def _label(name):
    return _plotting.law_label(name)


def _style(name):
    return _plotting.law_style(name)


def _ordered(names):
    return _plotting.draw_order(names)


# ----------------------------------------------------------------------------------------
# Search space and objective

@dataclass(frozen=True, eq=False)
class Space:
    """The parameters of one law that a search varies, and how they map to the law.

    Parameters
    ----------
    law : str
        Law name (a key of :data:`usvlos.guidance.LAWS`).
    bounds : dict
        ``{name: (lo, hi, scale)}`` with ``scale`` ``"lin"`` or ``"log"``; ``name`` is a
        search coordinate, a law parameter unless ``to_params`` says otherwise.
    fixed : dict
        Law parameters held fixed.
    to_params : callable, optional
        ``to_params(coords) -> {law parameter: array}`` from the search coordinates (arrays);
        default: the coordinates are the law parameters.

    Examples
    --------
    >>> s = Space("los", {"delta": (1.0, 20.0, "log")})
    >>> law = s.law_at(s.scale(np.array([[0.0], [1.0]])))
    >>> print(np.round(law.delta, 9))
    [ 1. 20.]
    """

    law: str
    bounds: dict
    fixed: dict = field(default_factory=dict)
    to_params: object = None

    def __post_init__(self):
        if str(self.law).lower() not in LAWS:
            raise ValueError(f"law={self.law!r} is not known; choose one of {sorted(LAWS)}")
        if not self.bounds:
            raise ValueError("bounds must name at least one search coordinate")
        for name, b in self.bounds.items():
            if len(b) != 3 or b[2] not in ("lin", "log"):
                raise ValueError(f"bounds[{name!r}]={b!r} must be (lo, hi, 'lin' | 'log')")
            lo, hi = float(b[0]), float(b[1])
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"bounds[{name!r}]=({lo!r}, {hi!r}) must be finite, lo < hi")
            if b[2] == "log" and lo <= 0:
                raise ValueError(f"bounds[{name!r}]: lo={lo!r} must be > 0 on a log scale")

    @property
    def names(self):
        return tuple(self.bounds)

    @property
    def dim(self):
        return len(self.bounds)

    def scale(self, unit):
        """Search coordinates ``{name: array}`` from points of the unit cube, shape (n, dim)."""
        unit = np.atleast_2d(np.asarray(unit, dtype=float))
        out = {}
        for j, (name, (lo, hi, sc)) in enumerate(self.bounds.items()):
            u = unit[:, j]
            if sc == "log":
                out[name] = np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo)))
            else:
                out[name] = lo + u * (hi - lo)
        return out

    def params(self, coords):
        """Law parameters ``{name: array}`` (fixed ones included) from search coordinates."""
        p = dict(self.to_params(coords)) if self.to_params is not None else dict(coords)
        return {**self.fixed, **p}

    def law_at(self, coords):
        """The law with a batch of parameters, one run per point."""
        return make_law(self.law, **self.params(coords))


@dataclass(frozen=True)
class Objective:
    """``J = RMS(y_e, t >= t_start) + effort_weight * mean |tau_r| (t >= t_start)``.

    A run that fails (non-finite state) or does not complete the path within the scenario's
    duration gets ``J = inf``, and so does a run whose window is empty (it ended before
    ``t_start``: its metrics are NaN); :func:`tune` reads any NaN cost as ``inf`` too. A
    vessel without a yaw moment (``effort_tau_r`` not applicable,
    :meth:`usvlos.vessels.VesselModel.not_applicable`) is scored by its RMS alone.

    Parameters
    ----------
    t_start : float
        Start of the window, s (the initial approach is not scored).
    effort_weight : float
        Metres of RMS cross-track error one N m of mean yaw moment is worth.
    require_complete : bool
        Score runs that do not reach the end of the path as ``inf``.

    Examples
    --------
    >>> Objective().describe()
    'J = RMS(y_e, t >= 20 s) + 0.01 m/(N m) x mean|tau_r|'
    """

    t_start: float = 20.0
    effort_weight: float = 0.01
    require_complete: bool = True

    def describe(self):
        return (f"J = RMS(y_e, t >= {self.t_start:g} s) + {self.effort_weight:g} m/(N m) x "
                "mean|tau_r|")

    def __call__(self, res):
        """J per run of a :class:`usvlos.Result` (metric columns logged)."""
        m = res.metrics(t_start=self.t_start, parameters=False)
        end = res.end_time
        t_end = np.where(np.isfinite(end), end, res.scenario.duration)
        window = np.maximum(t_end - self.t_start, 1e-9)
        effort = m["effort_tau_r"].to_numpy()
        if "effort_tau_r" in type(res.scenario.vessel).not_applicable():
            effort = np.zeros_like(effort)   # no yaw moment (e.g. the kinematic model): no term
        J = m["rms_ye"].to_numpy() + self.effort_weight * effort / window
        bad = ~np.isfinite(J) | res.failed
        if self.require_complete:
            bad |= ~np.isfinite(end)
        return np.where(bad, np.inf, J)


def _run(scenario, law, columns=METRIC_COLUMNS):
    """simulate() that returns the partial result of a batch with failed runs."""
    try:
        return simulate(scenario, law, columns=columns)
    except SimulationError as e:
        return e.result


@dataclass(eq=False)
class TuneResult:
    """The outcome of :func:`tune`.

    Attributes
    ----------
    law : GuidanceLaw
        The best law found (scalar parameters).
    params : dict
        Its parameters (floats), the fixed ones included.
    coords : dict
        Its search coordinates.
    J : float
        Its objective value.
    table : DataFrame
        Every evaluation: ``eval``, ``round``, the search coordinates, the law parameters and
        ``J``, in evaluation order.
    """

    name: str
    law: GuidanceLaw
    params: dict
    coords: dict
    J: float
    table: pd.DataFrame

    @property
    def budget(self):
        return len(self.table)


def check_search(budget, rounds, shrink):
    """The tuning search's ``budget``, ``rounds`` and ``shrink`` checked (each mistake named);
    returns ``rounds`` as an int.

    Examples
    --------
    >>> check_search(256, 2, 0.25)
    2
    """
    rounds = int(rounds)
    if rounds < 1:
        raise ValueError(f"rounds={rounds!r} must be >= 1")
    if int(budget) < 2 * rounds:
        raise ValueError(f"budget={budget!r} must be at least 2 per round (rounds={rounds})")
    if not 0.0 < shrink <= 1.0:
        raise ValueError(f"shrink={shrink!r} must lie in (0, 1]")
    return rounds


def tune(scenario, space, budget=256, seed=0, objective=None, rounds=2, shrink=0.25):
    """Minimise an objective over a law's parameter space with a batch random search.

    Round 1 draws ``budget // rounds`` points of a scrambled Latin hypercube over the whole
    space (in the unit cube of the search coordinates, log or linear); each later round draws
    as many in a box ``shrink`` times smaller (per round) centred on the best point so far,
    clipped to the space (the last round takes the remainder of the budget). Each round is
    one batch call of :func:`usvlos.simulate`.

    Parameters
    ----------
    scenario : Scenario
        The training scenario (its seed is used as is: common random numbers).
    space : Space
    budget : int
        Total number of evaluations (simulated runs).
    seed : int
        Seed of the search.
    objective : callable, optional
        ``objective(result) -> J`` per run, smaller is better (default :class:`Objective`).
    rounds : int
    shrink : float
        Width of each zoomed box relative to the previous one, in (0, 1].

    Returns
    -------
    TuneResult

    Examples
    --------
    >>> import usvlos as ul
    >>> sc = ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (100, 0)), duration=1.0)
    >>> quad = lambda res: (np.log(res.law.delta) - np.log(7.0)) ** 2
    >>> best = tune(sc, Space("los", {"delta": (1.0, 20.0, "log")}), budget=32, objective=quad)
    >>> print(f"{best.params['delta']:.1f}")
    7.0
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario={scenario!r} must be a usvlos.Scenario")
    if not isinstance(space, Space):
        raise ValueError(f"space={space!r} must be a Space")
    rounds = check_search(budget, rounds, shrink)
    objective = Objective() if objective is None else objective
    budget = int(budget)
    per = [budget // rounds] * rounds
    per[-1] += budget - sum(per)
    from scipy.stats import qmc  # here: scipy.stats costs 1-2 s of CPU to import
    rng = np.random.default_rng(seed)
    lo, hi = np.zeros(space.dim), np.ones(space.dim)
    units, Js, rnd = [], [], []
    best_u, best_J = None, np.inf
    width = 1.0
    for k, n in enumerate(per):
        if k > 0:
            width *= shrink
            lo = np.clip(best_u - width / 2, 0.0, 1.0 - width)
            hi = lo + width
        sampler = qmc.LatinHypercube(d=space.dim, seed=rng)
        u = lo + sampler.random(n) * (hi - lo)
        res = _run(scenario, space.law_at(space.scale(u)))
        J = np.asarray(objective(res), dtype=float)
        if J.shape != (n,):
            raise ValueError(f"objective returned shape {J.shape}; expected ({n},)")
        J = np.where(np.isnan(J), np.inf, J)      # NaN (an empty window...) is a failure
        units.append(u)
        Js.append(J)
        rnd.append(np.full(n, k + 1))
        i = int(np.argmin(J))
        if J[i] < best_J:
            best_J, best_u = float(J[i]), u[i].copy()
        elif best_u is None:
            best_u = u[i].copy()
    return search_result(space, units, rnd, Js)


def search_result(space, units, rounds, costs, extra=None):
    """The :class:`TuneResult` of a search: every evaluated point (its unit coordinates
    ``units``, its round, its cost ``costs``, one array per round) in a table, and the best.

    ``extra`` (``{column: values}``) adds columns before ``J`` (the per-scenario costs of
    :func:`usvlos.paper.tuning.tune_family`).
    """
    coords = space.scale(np.vstack(units))
    params = space.params(coords)
    budget = sum(len(u) for u in units)
    table = pd.DataFrame({"eval": np.arange(budget), "round": np.concatenate(rounds)})
    for name, v in coords.items():
        table[name] = v
    for name, v in params.items():
        if name not in coords:
            table[name] = np.broadcast_to(np.asarray(v, dtype=float), (budget,))
    for name, v in (extra or {}).items():
        table[name] = v
    table["J"] = np.concatenate(costs)
    ib = int(np.argmin(table["J"].to_numpy()))
    best_params = {k: float(np.broadcast_to(np.asarray(v, dtype=float), (budget,))[ib])
                   for k, v in params.items()}
    best_coords = {k: float(v[ib]) for k, v in coords.items()}
    law = make_law(space.law, **best_params)
    return TuneResult(name=str(space.law).lower(), law=law, params=best_params,
                      coords=best_coords, J=float(table["J"].iloc[ib]), table=table)


def tune_all(scenario, spaces, budget=256, seed=0, objective=None, rounds=2, shrink=0.25):
    """:func:`tune` every space of ``spaces`` (``{name: Space}``) with the same settings."""
    return {name: tune(scenario, sp, budget=budget, seed=seed, objective=objective,
                       rounds=rounds, shrink=shrink) for name, sp in spaces.items()}


def default_spaces(speed=1.5, delta=(0.5, 20.0), gain=(1e-3, 4.0), k=(0.05, 3.0),
                   r_min=(0.0, 3.0), beta_max=math.radians(20.0), kappa_arc=0.0):
    """Comparable search spaces of the six laws.

    Every law searches its lookahead ``Delta`` over ``delta`` (log). The integral and adaptive
    laws search one dimensionless gain ``c`` over ``gain`` (log): the equivalent ALOS gain
    relative to the critically damped one, ``g = c U / (4 Delta^2)`` (linearised damping ratio
    ``zeta = 1 / sqrt(c)``, ``docs/theory.md``, the guidance laws), mapped to each law's own parameter by the
    linearised equivalences: ALOS and VFALOS ``gamma = g``, ILOS ``sigma = g Delta^2 = c U / 4``,
    VFILOS ``sigma = g Delta^2 / U = c / 4`` (``U`` = ``speed``). The vector-field laws add
    ``k`` (log) and ``r_min`` (linear; ``r_min = 0`` turns them into ALOS and the integral
    law). TLOS searches ``Delta_min`` over ``delta``, the ratio ``Delta_max / Delta_min`` over
    [1, 8] and ``k_Delta`` over [0.01, 10] 1/m^2 (log), with Lenes' ``Delta = Delta_min`` on
    arcs, i.e. where ``|kappa| > kappa_arc`` (1/m; :func:`on_arcs` sets it per path).

    Examples
    --------
    >>> sp = default_spaces()
    >>> [sp[n].dim for n in sp]
    [1, 2, 2, 3, 4, 4]
    >>> c = {"delta": np.array([5.0]), "c": np.array([1.0])}
    >>> print(f"{sp['alos'].params(c)['gamma'][0]:.4f} {sp['ilos'].params(c)['sigma'][0]:.3f}")
    0.0150 0.375
    """
    d = (float(delta[0]), float(delta[1]), "log")
    g = (float(gain[0]), float(gain[1]), "log")
    kk = (float(k[0]), float(k[1]), "log")
    rm = (float(r_min[0]), float(r_min[1]), "lin")
    U = float(speed)

    def crit(c):                       # the ALOS gain of a relative gain c at Delta
        return c["c"] * U / (4.0 * c["delta"] ** 2)

    return {
        "los": Space("los", {"delta": d}),
        "ilos": Space("ilos", {"delta": d, "c": g},
                      to_params=lambda c: {"delta": c["delta"], "sigma": crit(c) * c["delta"] ** 2}),
        "alos": Space("alos", {"delta": d, "c": g}, fixed={"beta_max": beta_max},
                      to_params=lambda c: {"delta": c["delta"], "gamma": crit(c)}),
        "tlos": Space("tlos", {"delta_min": d, "ratio": (1.0, 8.0, "lin"),
                               "k_delta": (0.01, 10.0, "log")},
                      fixed={"arc_min": True, "kappa_arc": float(kappa_arc)},
                      to_params=lambda c: {"delta_min": c["delta_min"],
                                           "delta_max": c["delta_min"] * c["ratio"],
                                           "k_delta": c["k_delta"]}),
        "vfilos": Space("vfilos", {"delta": d, "c": g, "k": kk, "r_min": rm},
                        to_params=lambda c: {"delta": c["delta"],
                                             "sigma": crit(c) * c["delta"] ** 2 / U,
                                             "k": c["k"], "r_min": c["r_min"]}),
        "vfalos": Space("vfalos", {"delta": d, "c": g, "k": kk, "r_min": rm},
                        fixed={"beta_max": beta_max},
                        to_params=lambda c: {"delta": c["delta"], "gamma": crit(c), "k": c["k"],
                                             "r_min": c["r_min"]}),
    }


def on_arcs(law, path, fraction=KAPPA_ARC_FRACTION):
    """``law`` with Lenes' ``Delta = Delta_min`` rule on the real arcs of ``path`` only.

    A TLOS law gets ``kappa_arc = fraction * path.max_curvature``: on a path of lines and
    fillets every fillet still counts as an arc, on a sampled curve only the stretches that
    bend at least ``fraction`` times as tightly as its tightest bend. Other laws are returned
    unchanged; ``fraction=None`` returns ``law`` unchanged.

    Examples
    --------
    >>> import usvlos as ul
    >>> sc, _ = ul.load_scenario("curve")
    >>> law = on_arcs(ul.guidance.TLOS(), sc.path)
    >>> print(f"{law.kappa_arc:.4f} 1/m = {law.kappa_arc / sc.path.max_curvature:.2f} x max")
    0.0462 1/m = 0.50 x max
    >>> los = ul.guidance.LOS()
    >>> on_arcs(los, sc.path) is los
    True
    """
    if fraction is None or "kappa_arc" not in {f.name for f in dataclasses.fields(law)}:
        return law
    if not (isinstance(fraction, (int, float)) and 0.0 <= fraction <= 1.0):
        raise ValueError(f"fraction={fraction!r} must be a number in [0, 1]")
    return dataclasses.replace(law, kappa_arc=float(fraction) * float(path.max_curvature))


def laws_of(tuned):
    """``{name: law}`` of a ``{name: TuneResult}``."""
    return {name: tr.law for name, tr in tuned.items()}


def noise_at(scale, nominal=NOMINAL_NOISE):
    """Sensor noise ``scale`` times ``nominal`` (None for ``scale = 0``).

    Examples
    --------
    >>> n = noise_at(2.0)
    >>> print(f"{n.position_std:.1f} m, {np.rad2deg(n.heading_std):.1f} deg")
    0.6 m, 2.0 deg
    >>> noise_at(0.0) is None
    True
    """
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale >= 0):
        raise ValueError(f"scale={scale!r} must be a finite number >= 0")
    if scale == 0:
        return None
    return SensorNoise(position_std=scale * nominal.position_std,
                       heading_std=scale * nominal.heading_std)


def autopilot(vessel, turn_feedforward=False):
    """The package's autopilot for ``vessel`` (:func:`usvlos.control.design_autopilot`),
    with or without the turn feed-forward ``U kappa`` on the desired yaw rate."""
    return design_autopilot(vessel, turn_feedforward=turn_feedforward)


def training_scenario(base=None, current_speed=0.25, current_direction=math.radians(135.0),
                      turn_radius=6.0, duration=300.0):
    """A training path that none of the judged scenarios uses.

    Five legs with two starboard and two port 90 deg turns of radius ``turn_radius``
    (waypoints north 50 m, east 30 m, north 40 m, west 40 m, north 40 m), the Otter at
    1.5 m/s starting 4 m to port, in a constant current of ``current_speed`` towards
    ``current_direction`` (default 135 deg: not the 60 deg of the paper paths).

    Parameters
    ----------
    base : Scenario, optional
        The scenario whose other settings (vessel, dt, rates, speed) are kept; default:
        ``load_scenario("uturn")``.

    Examples
    --------
    >>> sc = training_scenario()
    >>> print(f"{sc.path.length:.1f} m, {sc.path.max_curvature:.3f} 1/m")
    189.7 m, 0.167 1/m
    """
    if base is None:
        from usvlos.scenario_files import load_scenario
        base, _ = load_scenario("uturn")
    path = _paths.Waypoints([(0, 0), (50, 0), (50, 30), (90, 30), (90, -10), (130, -10)],
                            turn_radius=turn_radius)
    return base.replace(path=path, duration=duration,
                        current=Current(speed=current_speed, direction=current_direction),
                        initial=dict(y=-4.0, s=0.0), seed=0)


def envelope_scenario(base=None):
    """The path of the robustness envelope: the U-turn scenario (line - 180 deg arc of
    r = 10 m - line), starting on the path at 1.5 m/s, 400 s to complete it.

    Examples
    --------
    >>> sc = envelope_scenario()
    >>> print(f"{sc.path.length:.1f} m, start y = {sc.initial['y']:.0f} m")
    131.4 m, start y = 0 m
    """
    if base is None:
        from usvlos.scenario_files import load_scenario
        base, _ = load_scenario("uturn")
    return base.replace(initial=dict(y=0.0, s=0.0, u=1.5), duration=400.0)


def configure(scenario, turn_feedforward=None, noise_scale=None, speed=None):
    """``scenario`` with the autopilot (:func:`autopilot`), the sensor noise
    (:func:`noise_at`) and the desired speed replaced where they are not None.

    Examples
    --------
    >>> sc = configure(training_scenario(), turn_feedforward=True, noise_scale=1.0,
    ...                speed=PAPER_SPEED_LAW)
    >>> print(sc.controller.turn_ff, f"{sc.noise.position_std:.1f}", sc.speed.peak)
    1.0 0.3 1.5
    """
    changes = {}
    if turn_feedforward is not None:
        changes["controller"] = autopilot(scenario.vessel, turn_feedforward=turn_feedforward)
    if noise_scale is not None:
        changes["noise"] = noise_at(noise_scale)
    if speed is not None:
        changes["speed"] = speed
    return scenario.replace(**changes)


def _design_speed(speed):
    """The speed of the linearised equivalences: a constant speed, or a speed law's peak."""
    return float(speed.peak) if isinstance(speed, SpeedLaw) else float(speed)


def default_tuning(budget=DEFAULT_BUDGET, seed=DEFAULT_SEED, effort_weight=0.01,
                   noise_scale=0.0, turn_feedforward=False, speed=None):
    """The tuning of notebook 04: :func:`tune_all` of :func:`default_spaces` on
    :func:`training_scenario` with :class:`Objective` (``effort_weight``).

    ``noise_scale`` times :data:`NOMINAL_NOISE` is added to the training scenario (one
    realisation, seed 0, the same for every law and point: common random numbers),
    ``turn_feedforward`` chooses the autopilot, ``speed`` replaces the constant 1.5 m/s (e.g.
    :data:`PAPER_SPEED_LAW`). TLOS gets ``kappa_arc`` from :func:`on_arcs` on the training
    path (there every fillet is an arc)."""
    train = configure(training_scenario(), turn_feedforward=turn_feedforward,
                      noise_scale=noise_scale, speed=speed)
    spaces = default_spaces(speed=_design_speed(train.speed),
                            kappa_arc=KAPPA_ARC_FRACTION * train.path.max_curvature)
    return tune_all(train, spaces, budget=budget, seed=seed,
                    objective=Objective(effort_weight=effort_weight))


#: the one tuned parameter set of the package: the held-out tuning of
#: :mod:`usvlos.paper.tuning` (every law tuned by the same search on the mean objective over a
#: training family no judged scenario uses, its adaptive and integral actions kept alive), one
#: row per law and autopilot (``turn_ff``). The command line's ``--gains tuned``,
#: :func:`tuned_laws`, the claims (notebook 09) and the regimes (notebook 10) read it.
TUNED_PARAMETERS = Path(__file__).resolve().parents[2] / "data" / "results" / "tuned_heldout.csv"
#: notebook 04's own search on the single :func:`training_scenario` (:func:`default_tuning`,
#: written by notebook 04 with ``USVLOS_WRITE_RESULTS=1``): the record of that experiment's
#: tables and figures, not the package's tuned gains (its adaptation time constant is about
#: 420 s, adaptation switched off over the runs that judge it)
NOTEBOOK04_TUNING = Path(__file__).resolve().parents[2] / "data" / "results" / "tuned_parameters.csv"


def tuned_parameters(file=None, turn_feedforward=False):
    """The tuned parameters of every law, read from ``file``.

    Parameters
    ----------
    file : str or Path, optional
        The table (default :data:`TUNED_PARAMETERS`, the held-out tuning;
        :data:`NOTEBOOK04_TUNING` gives notebook 04's single-scenario search).
    turn_feedforward : bool
        The autopilot the laws were tuned with, when the table has a column ``turn_ff``
        (default: without turn feed-forward, the package's autopilot).

    Returns
    -------
    dict
        ``{law name: {parameter: value}}``, the law's own parameters only (not the search's
        coordinates such as TLOS' ``ratio``, nor ``J`` or the time constants).

    Examples
    --------
    >>> p = tuned_parameters()
    >>> sorted(p) == sorted(LAW_ORDER)
    True
    >>> sorted(p["vfalos"])
    ['beta_max', 'delta', 'gamma', 'k', 'r_min']
    """
    file = TUNED_PARAMETERS if file is None else Path(file)
    if not file.is_file():
        raise ValueError(f"the tuned gains need {str(file)!r} (written with "
                         "USVLOS_WRITE_RESULTS=1), which does not exist; use the nominal gains")
    table = pd.read_csv(file)
    if "law" not in table.columns:
        raise ValueError(f"{str(file)!r} has no column 'law'; it is not a table of tuned laws")
    if "turn_ff" in table.columns:
        table = table[table["turn_ff"].astype(str) == str(bool(turn_feedforward))]
        table = table.drop(columns="turn_ff")
    out = {}
    for row in table.to_dict("records"):
        name = str(row.pop("law")).lower()
        if name not in LAWS:
            raise ValueError(f"{str(file)!r}: law={name!r} is not known; choose one of "
                             f"{sorted(LAWS)}")
        cls = LAWS[name]
        known, flags = set(cls.parameter_names()), set(cls.switches())
        out[name] = {k: (bool(v) if k in flags else float(v))
                     for k, v in row.items() if k in known and pd.notna(v)}
    return out


def tuned_laws(path, names=None, file=None):
    """The tuned laws (:func:`tuned_parameters`, the held-out tuning) as they run on ``path``.

    These are the laws of the fair comparison: one search of the same budget and objective for
    every law on the training family of :mod:`usvlos.paper.tuning` (without turn
    feed-forward), then TLOS' ``Delta = Delta_min`` rule set to the arcs of ``path``
    (:func:`on_arcs`), as :func:`evaluate` does.

    Parameters
    ----------
    path : path of :mod:`usvlos.paths`
        The path the laws will follow (TLOS' arc threshold depends on it).
    names : sequence of str, optional
        The laws wanted (default: every tuned law); a name that was not tuned is an error.
    file : str or Path, optional
        The table (default :data:`TUNED_PARAMETERS`).

    Returns
    -------
    dict
        ``{law name: GuidanceLaw}``.

    Examples
    --------
    >>> from usvlos.scenario_files import load_scenario
    >>> sc, _ = load_scenario("uturn")
    >>> laws = tuned_laws(sc.path, ["tlos", "vfalos"])
    >>> print(f"{laws['tlos'].kappa_arc:.3f} 1/m = 0.5 / (10 m turn radius)")
    0.050 1/m = 0.5 / (10 m turn radius)
    """
    params = tuned_parameters(file)
    names = list(params) if names is None else [str(n).lower() for n in names]
    missing = [n for n in names if n not in params]
    if missing:
        raise ValueError(f"law {missing[0]!r} has no tuned gains; the tuned laws are "
                         f"{sorted(params)}")
    return {n: on_arcs(make_law(n, **params[n]), path) for n in names}


# ----------------------------------------------------------------------------------------
# Judgement

def evaluate(laws, scenarios, t_start=20.0, eps=0.5, kappa_arc_fraction=KAPPA_ARC_FRACTION):
    """Simulate each law on each scenario with full logs.

    Parameters
    ----------
    laws : dict
        ``{law name: GuidanceLaw}`` (scalar parameters).
    scenarios : dict or sequence
        ``{scenario name: Scenario}``, or names of scenario files.
    t_start, eps : float
        Window start and settling band of the metrics.
    kappa_arc_fraction : float or None
        TLOS' arc threshold per path (:func:`on_arcs`); None keeps the laws as given.

    Returns
    -------
    results : dict
        ``{scenario name: {law name: Result}}``.
    table : DataFrame
        One row per (scenario, law): ``path``, ``law`` and the metrics of
        :func:`usvlos.Result.metrics`.
    """
    if not isinstance(scenarios, dict):
        from usvlos.scenario_files import load_scenario
        scenarios = {name: load_scenario(name)[0] for name in scenarios}
    results, rows = {}, []
    for sname, sc in scenarios.items():
        results[sname] = {}
        for lname, law in laws.items():
            res = simulate(sc, on_arcs(law, sc.path, kappa_arc_fraction))
            results[sname][lname] = res
            m = res.metrics(t_start=t_start, eps=eps, parameters=False)
            m.insert(0, "law", lname)
            m.insert(0, "path", sname)
            rows.append(m)
    return results, pd.concat(rows, ignore_index=True)


def default_evaluation(laws, names=PAPER_PATHS, turn_feedforward=None, noise_scale=None,
                       speed=None):
    """:func:`evaluate` of ``laws`` on the named scenario files, each :func:`configure` d."""
    from usvlos.scenario_files import load_scenario
    scenarios = {n: configure(load_scenario(n)[0], turn_feedforward=turn_feedforward,
                              noise_scale=noise_scale, speed=speed) for n in names}
    return evaluate(laws, scenarios, t_start=20.0, eps=0.5)


def monte_carlo(scenario, laws, seeds, t_start=20.0, eps=0.5,
                kappa_arc_fraction=KAPPA_ARC_FRACTION):
    """Each law over many seeds, one batch call per law.

    Parameters
    ----------
    scenario : Scenario
        Its random elements (time-varying current, disturbance, noise) get one seed per run.
    laws : dict
        ``{law name: GuidanceLaw}`` (scalar parameters).
    seeds : array of int
    t_start, eps : float
        Window start and settling band of the metrics.
    kappa_arc_fraction : float or None
        TLOS' arc threshold (:func:`on_arcs`).

    Returns
    -------
    DataFrame
        One row per (law, seed): ``law``, ``seed`` and the metrics.

    Examples
    --------
    >>> import usvlos as ul
    >>> sc, _ = ul.load_scenario("lake")
    >>> sc = sc.replace(duration=30.0)
    >>> a = monte_carlo(sc, {"los": ul.guidance.LOS()}, seeds=[0, 1])
    >>> b = monte_carlo(sc, {"los": ul.guidance.LOS()}, seeds=[0, 1])
    >>> a.equals(b)
    True
    """
    return _monte_carlo(scenario, laws, seeds, t_start, eps, kappa_arc_fraction)[0]


def _seeds(seeds):
    seeds = np.asarray(seeds)
    if seeds.ndim != 1 or seeds.size == 0 or not np.issubdtype(seeds.dtype, np.integer):
        raise ValueError(f"seeds={seeds!r} must be a non-empty 1-D array of integers")
    return seeds.astype(np.int64)


def _monte_carlo(scenario, laws, seeds, t_start, eps, kappa_arc_fraction, columns=METRIC_COLUMNS,
                 keep=None):
    """The metrics table and, with ``keep``, ``{law: keep(result)}`` of the same runs."""
    seeds = _seeds(seeds)
    sc = scenario.replace(seed=seeds)
    rows, kept = [], {}
    for lname, law in laws.items():
        res = simulate(sc, on_arcs(law, sc.path, kappa_arc_fraction), columns=columns)
        m = res.metrics(t_start=t_start, eps=eps, parameters=False)
        m.insert(0, "seed", seeds)
        m.insert(0, "law", lname)
        rows.append(m)
        if keep is not None:
            kept[lname] = keep(res)
    return pd.concat(rows, ignore_index=True), kept


def spread_bands(res, ds=1.0, percentiles=(5, 50, 95)):
    """Percentiles of the cross-track error over the runs of a batch, per stretch of path.

    The samples of every run are binned by their arc length ``s`` (bins of ``ds`` m); each
    bin gives the percentiles of ``y_e`` over all samples in it, and the plan-view points
    ``path(s) + y_e n`` (``n`` the starboard normal, ``y_e > 0`` to starboard) of each
    percentile, so that a band can be drawn around the path.

    Parameters
    ----------
    res : Result
        With logged ``s``, ``y_e`` (and ``t``).
    ds : float
        Bin width, m of arc length.
    percentiles : sequence of float

    Returns
    -------
    DataFrame
        One row per bin with samples: ``s`` (bin centre), ``n`` (samples), ``x0, y0`` (the
        path point), and per percentile ``p`` the columns ``ye_p{p}``, ``x_p{p}``, ``y_p{p}``.

    Examples
    --------
    >>> import usvlos as ul
    >>> sc = ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (30, 0)), duration=25.0,
    ...                  initial=dict(u=1.5, y=1.0), seed=np.arange(3))
    >>> b = spread_bands(ul.simulate(sc, ul.guidance.LOS()), ds=10.0)
    >>> b["s"].tolist()
    [5.0, 15.0, 25.0]
    >>> bool(np.allclose(b["y_p50"], b["ye_p50"]))      # a line to the north: y = y_e
    True
    """
    if not (isinstance(ds, (int, float)) and ds > 0 and math.isfinite(ds)):
        raise ValueError(f"ds={ds!r} must be a positive number of metres")
    path = res.scenario.path
    s, ye = res["s"].ravel(), res["y_e"].ravel()
    ok = np.isfinite(s) & np.isfinite(ye)
    s, ye = s[ok], ye[ok]
    nbin = max(int(math.ceil(path.length / ds)), 1)
    k = np.clip(np.floor(s / ds).astype(np.int64), 0, nbin - 1)
    order = np.argsort(k, kind="stable")
    k, ye = k[order], ye[order]
    bins, start, count = np.unique(k, return_index=True, return_counts=True)
    centre = np.minimum((bins + 0.5) * ds, path.length)
    pt = path.point_at(centre)
    out = {"s": centre, "n": count, "x0": pt.x, "y0": pt.y}
    q = np.array([np.percentile(ye[i:i + c], percentiles) for i, c in zip(start, count)])
    for j, pc in enumerate(percentiles):
        out[f"ye_p{pc:g}"] = q[:, j]
        out[f"x_p{pc:g}"] = pt.x - q[:, j] * np.sin(pt.gamma)
        out[f"y_p{pc:g}"] = pt.y + q[:, j] * np.cos(pt.gamma)
    return pd.DataFrame(out)


@dataclass(eq=False)
class MonteCarloStudy:
    """The outcome of :func:`lake_study`.

    Attributes
    ----------
    metrics : DataFrame
        One row per (law, seed), as from :func:`monte_carlo`.
    summary : DataFrame
        :func:`summarize` of ``metrics``.
    bands : dict
        ``{law: DataFrame}`` of :func:`spread_bands` of the same runs.
    scenario : Scenario
    """

    metrics: pd.DataFrame
    summary: pd.DataFrame
    bands: dict
    scenario: Scenario


def lake_study(laws, seeds=None, scenario=None, t_start=20.0, eps=0.5, ds=1.0,
               percentiles=(5, 50, 95), kappa_arc_fraction=KAPPA_ARC_FRACTION):
    """The lake Monte Carlo: the metrics of every law over ``seeds`` (default
    ``range(DEFAULT_MC_SEEDS)``) and the spread bands of the same runs.

    Parameters
    ----------
    laws : dict
        ``{law name: GuidanceLaw}``.
    seeds : array of int, optional
    scenario : Scenario, optional
        Default: ``load_scenario("lake")`` (modelled, not measured).
    t_start, eps : metric options; ds, percentiles : :func:`spread_bands` options.

    Returns
    -------
    MonteCarloStudy
    """
    if scenario is None:
        from usvlos.scenario_files import load_scenario
        scenario, _ = load_scenario("lake")
    seeds = np.arange(DEFAULT_MC_SEEDS) if seeds is None else seeds
    metrics, bands = _monte_carlo(
        scenario, laws, seeds, t_start, eps, kappa_arc_fraction,
        columns=tuple(dict.fromkeys(METRIC_COLUMNS + ("x", "y"))),
        keep=lambda res: spread_bands(res, ds=ds, percentiles=percentiles))
    return MonteCarloStudy(metrics=metrics, summary=summarize(metrics), bands=bands,
                           scenario=scenario)


def summarize(mc, metrics=("rms_ye", "max_abs_ye", "overshoot", "effort_tau_r"),
              percentiles=(5, 50, 95)):
    """Mean, standard deviation and percentiles of each metric per law (long table).

    Returns a DataFrame with one row per (law, metric) and columns ``n, mean, std, p5, ...``,
    laws in their order of appearance.
    """
    rows = []
    for lname, g in mc.groupby("law", sort=False):
        for metric in metrics:
            x = g[metric].to_numpy(dtype=float)
            row = {"law": lname, "metric": metric, "n": int(np.isfinite(x).sum()),
                   "mean": float(np.nanmean(x)), "std": float(np.nanstd(x, ddof=1))}
            for p in percentiles:
                row[f"p{p:g}"] = float(np.nanpercentile(x, p))
            rows.append(row)
    return pd.DataFrame(rows)


def robustness_envelope(scenario, law, directions, speeds, threshold=1.0, t_start=30.0,
                        kappa_arc_fraction=KAPPA_ARC_FRACTION):
    """The largest current speed, per current direction, under which ``law`` follows the path.

    One batch call: every direction times every speed of the grid. A run *follows* the path
    when it reaches the end of the path within the scenario's duration and keeps
    ``|y_e| < threshold`` from ``t_start`` on. For each direction the envelope is the largest
    grid speed such that the runs at it *and at every lower grid speed* follow (the first
    failure ends the envelope, whatever happens above it).

    Parameters
    ----------
    scenario : Scenario
        Its current is replaced by constant currents of the grid.
    law : GuidanceLaw
        Scalar parameters.
    directions : array
        Current directions (towards, NED), rad.
    speeds : array
        Increasing current speeds, m/s; the first is usually 0.
    threshold, t_start : float
        Band of |y_e|, m, and start of the window, s.
    kappa_arc_fraction : float or None
        TLOS' arc threshold (:func:`on_arcs`).

    Returns
    -------
    envelope : DataFrame
        One row per direction: ``direction_deg``, ``v_max`` (NaN when even the lowest speed
        fails) and ``v_fail``, the first failing grid speed (NaN when none fails).
    grid : DataFrame
        One row per grid run: ``direction_deg``, ``speed``, ``ok``, ``max_abs_ye`` (from
        ``t_start`` on), ``s_worst`` and ``kappa_worst`` (arc length and path curvature where
        that maximum occurred) and ``completed``.

    Examples
    --------
    >>> import usvlos as ul
    >>> sc = ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (60, 0)), duration=80.0,
    ...                  initial=dict(u=1.5))
    >>> env, grid = robustness_envelope(sc, ul.guidance.LOS(delta=5.0), [np.pi / 2],
    ...                                 [0.0, 0.2, 0.4], threshold=1.0, t_start=20.0)
    >>> print(env.to_string(index=False))
     direction_deg  v_max  v_fail
              90.0    0.2     0.4
    """
    directions = np.atleast_1d(np.asarray(directions, dtype=float))
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if speeds.ndim != 1 or np.any(np.diff(speeds) <= 0) or np.any(speeds < 0):
        raise ValueError(f"speeds={speeds!r} must be a 1-D increasing array of speeds >= 0")
    if directions.ndim != 1:
        raise ValueError(f"directions={directions!r} must be a 1-D array")
    D, S = np.meshgrid(directions, speeds, indexing="ij")
    sc = scenario.replace(current=Current(speed=S.ravel(), direction=D.ravel()))
    res = _run(sc, on_arcs(law, sc.path, kappa_arc_fraction), columns=("t", "s", "y_e", "kappa"))
    t = res["t"]
    late = np.where((t >= t_start - 1e-9) & np.isfinite(res["y_e"]), np.abs(res["y_e"]), -1.0)
    iw = np.argmax(late, axis=1)
    rows = np.arange(late.shape[0])
    worst = np.maximum(late[rows, iw], 0.0)
    completed = np.isfinite(res.end_time) & ~res.failed
    ok = (worst < threshold) & completed
    okg = ok.reshape(D.shape)
    n_ok = np.cumprod(okg, axis=1).astype(bool).sum(axis=1)
    v_max = np.where(n_ok > 0, speeds[np.maximum(n_ok - 1, 0)], np.nan)
    v_fail = np.where(n_ok < speeds.size, speeds[np.minimum(n_ok, speeds.size - 1)], np.nan)
    deg = np.round(np.rad2deg(directions), 9)
    env = pd.DataFrame({"direction_deg": deg, "v_max": v_max, "v_fail": v_fail})
    grid = pd.DataFrame({"direction_deg": np.repeat(deg, speeds.size),
                         "speed": np.tile(speeds, directions.size), "ok": ok,
                         "max_abs_ye": worst, "s_worst": res["s"][rows, iw],
                         "kappa_worst": res["kappa"][rows, iw], "completed": completed})
    return env, grid


def default_envelopes(laws, scenario=None, directions_deg=ENVELOPE_DIRECTIONS_DEG,
                      speeds=ENVELOPE_SPEEDS, threshold=1.0, t_start=30.0):
    """:func:`robustness_envelope` of every law on :func:`envelope_scenario` over the default
    grid: ``(envelopes, grids)``, each ``{law name: DataFrame}``."""
    scenario = envelope_scenario() if scenario is None else scenario
    dirs = np.deg2rad(np.asarray(directions_deg, dtype=float))
    envelopes, grids = {}, {}
    for name, law in laws.items():
        envelopes[name], grids[name] = robustness_envelope(scenario, law, dirs, speeds,
                                                           threshold=threshold, t_start=t_start)
    return envelopes, grids


def sensitivity(effort_weights=(0.001, 0.01, 0.1), noise_scales=(0.0, 1.0, 2.0),
                turn_feedforward=(False, True), speed=None, budget=DEFAULT_BUDGET,
                seed=DEFAULT_SEED, judge=PAPER_PATHS, judge_seeds=(0, 1, 2, 3)):
    """The whole tuning over effort weights x noise levels x autopilots: does the winner change?

    For every combination the six laws are tuned by :func:`default_tuning` (same budget and
    seed), then judged on the scenario files ``judge`` with the same autopilot, noise and
    speed, over ``judge_seeds`` noise realisations (one run without noise).

    Returns
    -------
    DataFrame
        One row per (``turn_ff``, ``effort_weight``, ``noise_scale``, ``law``): ``J_train``
        (the tuned objective), ``rms_train`` (its RMS part), ``rms_paths`` (RMS y_e from
        20 s on, mean over the judged paths and seeds) and ``J_paths`` (the objective of the
        same weight, mean over the judged paths and seeds), and the tuned ``params``.
    """
    from usvlos.scenario_files import load_scenario
    rows = []
    for ff in turn_feedforward:
        for w in effort_weights:
            for ns in noise_scales:
                tuned = default_tuning(budget=budget, seed=seed, effort_weight=w,
                                       noise_scale=ns, turn_feedforward=ff, speed=speed)
                obj = Objective(effort_weight=w)
                seeds = _seeds(judge_seeds) if ns > 0 else np.array([0])
                judged = {n: [] for n in tuned}
                for pname in judge:
                    sc = configure(load_scenario(pname)[0], turn_feedforward=ff,
                                   noise_scale=ns, speed=speed).replace(seed=seeds)
                    for n, tr in tuned.items():
                        res = _run(sc, on_arcs(tr.law, sc.path), columns=METRIC_COLUMNS)
                        m = res.metrics(t_start=obj.t_start, parameters=False)
                        judged[n].append((m["rms_ye"].to_numpy(), obj(res)))
                train = configure(training_scenario(), turn_feedforward=ff, noise_scale=ns,
                                  speed=speed)
                for n, tr in tuned.items():
                    r = simulate(train, tr.law, columns=METRIC_COLUMNS).metrics(
                        t_start=obj.t_start, parameters=False)["rms_ye"][0]
                    rows.append(dict(
                        turn_ff=bool(ff), effort_weight=float(w), noise_scale=float(ns),
                        law=n, J_train=tr.J, rms_train=float(r),
                        rms_paths=float(np.mean([x[0] for x in judged[n]])),
                        J_paths=float(np.mean([x[1] for x in judged[n]])),
                        params=dict(tr.params)))
    return pd.DataFrame(rows)


def winners(table, by="J_train"):
    """The best law (smallest ``by``) of every configuration of a :func:`sensitivity` table,
    with the runner-up and the margin ``(second - best) / best``."""
    out = []
    keys = ["turn_ff", "effort_weight", "noise_scale"]
    for cfg, g in table.groupby(keys, sort=False):
        g = g.sort_values(by, kind="stable")
        best, second = g.iloc[0], g.iloc[1]
        out.append(dict(zip(keys, cfg), winner=best["law"], runner_up=second["law"],
                        best=best[by], margin=(second[by] - best[by]) / best[by]))
    return pd.DataFrame(out)


# ----------------------------------------------------------------------------------------
# Figures: they draw results, they never compute them

def _plt():
    import matplotlib.pyplot as plt
    return plt


def _legend_above(fig, handles, labels, ncol):
    """One legend for the whole figure, above the axes (off the data)."""
    return fig.legend(handles, labels, loc="outside upper center", ncol=ncol)


def _law_legend(fig, ax, ncol=None):
    """The laws of ``ax`` in :data:`LAW_ORDER` (then any others), above the axes."""
    h, lab = ax.get_legend_handles_labels()
    rank = {_label(n): i for i, n in enumerate(LAW_ORDER)}
    order = sorted(range(len(lab)), key=lambda i: (rank.get(lab[i], len(rank)), i))
    return _legend_above(fig, [h[i] for i in order], [lab[i] for i in order],
                         ncol=len(order) if ncol is None else ncol)


def tuning_figure(tuned, ylim=(0.3, 1.0)):
    """Best objective so far against the number of evaluations, one line per law.

    Parameters
    ----------
    tuned : dict
        ``{law name: TuneResult}`` (e.g. :func:`default_tuning`).
    ylim : (float, float)
        Range of J shown (the first evaluations lie far above).
    """
    from usvlos.plotting import COLUMN, style
    plt = _plt()
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 2.6), layout="constrained")
        for name in _ordered(tuned):
            J = tuned[name].table["J"].to_numpy()
            best = np.minimum.accumulate(np.where(np.isfinite(J), J, np.inf))
            ax.plot(np.arange(1, J.size + 1), best, label=_label(name), **_style(name))
        nb = max(tr.budget for tr in tuned.values())
        r1 = max(int((tr.table["round"] == 1).sum()) for tr in tuned.values())
        ax.axvline(r1, color="0.5", lw=0.8, ls=":")
        ax.annotate("zoomed round", (r1, 0.85), xycoords=("data", "axes fraction"),
                    xytext=(3, 0), textcoords="offset points", va="center", fontsize=7)
        ax.set_xlim(1, nb)
        ax.set_ylim(*ylim)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best $J$ so far [m]")
        _law_legend(fig, ax, ncol=3)
    return fig


def paths_figure(results, table=None, laws=("tlos", "vfilos", "vfalos"), metric="rms_ye"):
    """The paper's figure: tuned laws (columns) on the paths (rows), trajectory and path.

    Parameters
    ----------
    results : dict
        ``{path name: {law name: Result}}`` (from :func:`evaluate`).
    table : DataFrame, optional
        The metrics of :func:`evaluate`; ``metric`` is shown in each title.
    """
    from usvlos import plotting
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    names = list(results)
    with style():
        fig, axes = plt.subplots(len(names), len(laws), figsize=(DOUBLE, 2.3 * len(names)),
                                 squeeze=False, layout="constrained")
        for i, pname in enumerate(names):
            for j, law in enumerate(laws):
                ax = axes[i, j]
                res = results[pname][law]
                st = _style(law)
                st.update(ls="-", lw=1.0)
                plotting.plot_trajectory(res, ax=ax, label=_label(law), **st)
                title = _label(law)
                if table is not None:
                    v = table.loc[(table["path"] == pname) & (table["law"] == law), metric]
                    title += f": RMS $y_e$ {float(v.iloc[0]):.2f} m"
                ax.set_title(title)
                if j == 0:
                    ax.set_ylabel(f"{pname}\nnorth x [m]")
    return fig


def arc_window(path, margin=3.0, fraction=0.5, ds=0.25):
    """The plan-view box around the tightest arc of ``path``: ``(east_lo, east_hi, north_lo,
    north_hi)``, m.

    The arc is the stretch around the sample of largest ``|kappa|`` where ``|kappa|`` stays at
    or above ``fraction`` times that largest value; the box holds it with ``margin`` m around.

    Examples
    --------
    >>> from usvlos.scenario_files import load_scenario
    >>> sc, _ = load_scenario("uturn")          # a 180 deg arc of r = 10 m from (50, 0)
    >>> print(np.round(arc_window(sc.path, margin=0.0), 2))     # sampled every 0.25 m
    [ 0. 20. 50. 60.]
    """
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin={margin!r} must be a finite number of m >= 0")
    if not (isinstance(fraction, (int, float)) and 0.0 < fraction <= 1.0):
        raise ValueError(f"fraction={fraction!r} must be a number in (0, 1]")
    d = path.sample(ds)
    k = np.abs(d["kappa"].to_numpy())
    if not k.max() > 0:
        raise ValueError("path has no arc (its curvature is 0 everywhere)")
    i = int(np.argmax(k))
    on = k >= fraction * k[i] * (1.0 - 1e-9)
    j0, j1 = i, i
    while j0 > 0 and on[j0 - 1]:
        j0 -= 1
    while j1 < k.size - 1 and on[j1 + 1]:
        j1 += 1
    x, y = d["x"].to_numpy()[j0:j1 + 1], d["y"].to_numpy()[j0:j1 + 1]
    return (float(y.min() - margin), float(y.max() + margin), float(x.min() - margin),
            float(x.max() + margin))


def arc_figure(results, laws=("tlos", "vfilos", "vfalos"), margin=3.0):
    """Zoomed plan views of each path's tightest arc (:func:`arc_window`), the laws together
    in their palette styles, so that errors of tenths of a metre on the arcs show.

    Parameters
    ----------
    results : dict
        ``{path name: {law name: Result}}`` (from :func:`evaluate`).
    laws : sequence of str
    margin : float
        Space around the arc, m.
    """
    from usvlos import plotting
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    names = list(results)
    with style():
        fig, axes = plt.subplots(1, len(names), figsize=(DOUBLE, 2.6), squeeze=False,
                                 layout="constrained")
        for ax, pname in zip(axes[0], names):
            runs = results[pname]
            path = next(iter(runs.values())).scenario.path
            plotting.plot_path(path, ax=ax, ds=0.1)
            for law in _ordered([n for n in laws if n in runs]):
                plotting.plot_trajectory(runs[law], ax=ax, path=False, label=_label(law),
                                         **_style(law))
            e0, e1, n0, n1 = arc_window(path, margin=margin)
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlim(e0, e1)
            ax.set_ylim(n0, n1)
            r = 1.0 / float(np.abs(path.sample(0.25)["kappa"]).max())
            ax.set_title(f"{pname}: arc of r = {r:.1f} m")
        _law_legend(fig, axes[0, 0])
    return fig


def cross_track_figure(results, laws=LAW_ORDER, ylim=(-2.0, 2.0)):
    """Cross-track error against time of every law, one panel per path (the approach from
    5 m is clipped by ``ylim``); one legend above the panels, a line style per law
    (:data:`LAW_STYLES`: VFILOS dashed over a wider solid VFALOS)."""
    from usvlos import plotting
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    names = list(results)
    with style():
        fig, axes = plt.subplots(len(names), 1, figsize=(DOUBLE, 1.7 * len(names) + 0.3),
                                 squeeze=False, layout="constrained", sharex=False)
        for ax, pname in zip(axes[:, 0], names):
            for law in _ordered(laws):
                if law in results[pname]:
                    plotting.plot_cross_track(results[pname][law], ax=ax, labels=[_label(law)],
                                              **_style(law))
            ax.set_ylabel("$y_e$ [m]")
            ax.set_title(pname)
            if ylim is not None:
                ax.set_ylim(*ylim)
        _law_legend(fig, axes[0, 0])
    return fig


def monte_carlo_figure(mc, metrics=("rms_ye", "max_abs_ye", "effort_tau_r"),
                       labels=("RMS $y_e$ [m]", r"max $|y_e|$ [m]",
                               r"$\int|\tau_r|\,dt$ [N m s]")):
    """Box plots of Monte Carlo metrics per law (box: quartiles, whiskers: 5th and 95th
    percentiles, dots: the runs beyond).

    Parameters
    ----------
    mc : DataFrame
        From :func:`monte_carlo` (or ``MonteCarloStudy.metrics``).
    """
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    laws = list(dict.fromkeys(mc["law"]))
    with style():
        fig, axes = plt.subplots(1, len(metrics), figsize=(DOUBLE, 2.4), squeeze=False,
                                 layout="constrained")
        for ax, metric, lab in zip(axes[0], metrics, labels):
            data = [mc.loc[mc["law"] == law, metric].to_numpy(dtype=float) for law in laws]
            bp = ax.boxplot(data, whis=(5, 95), showfliers=True, patch_artist=True,
                            medianprops=dict(color="k"), flierprops=dict(markersize=2))
            for patch, law in zip(bp["boxes"], laws):
                patch.set_facecolor(LAW_COLORS.get(law, "0.8"))
            ax.set_xticks(np.arange(1, len(laws) + 1), [_label(x) for x in laws], rotation=45)
            ax.set_ylabel(lab)
    return fig


def lake_figure(study, laws=("tlos", "vfilos", "vfalos"), percentiles=(5, 95), median=50):
    """The lake plan view, as the paper's lake figure: one panel per law, the path, the
    median cross-track error along it (line) and the band of the ``percentiles`` of the
    Monte Carlo runs (shaded), east right and north up.

    Parameters
    ----------
    study : MonteCarloStudy
        From :func:`lake_study` (its ``bands`` must hold the percentiles asked for).
    laws : sequence of str
    percentiles : (float, float)
        The band.
    median : float
        The percentile drawn as a line.
    """
    from matplotlib.patches import Polygon

    from usvlos import plotting
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    lo, hi = (f"{p:g}" for p in percentiles)
    md = f"{median:g}"
    n_seeds = int(study.metrics["seed"].nunique())
    S = study.summary.set_index(["law", "metric"])
    with style():
        fig, axes = plt.subplots(1, len(laws), figsize=(DOUBLE, 3.5), squeeze=False,
                                 layout="constrained", sharey=True)
        for ax, law in zip(axes[0], laws):
            b = study.bands[law]
            color = LAW_COLORS.get(law, "k")
            plotting.plot_path(study.scenario.path, ax=ax, color="k", linewidth=0.6, linestyle="--",
                               label="path")
            ring = np.concatenate([np.column_stack([b[f"y_p{lo}"], b[f"x_p{lo}"]]),
                                   np.column_stack([b[f"y_p{hi}"], b[f"x_p{hi}"]])[::-1]])
            ax.add_patch(Polygon(ring, closed=True, facecolor=color, alpha=0.35, lw=0,
                                 label=f"{lo}-{hi} % of {n_seeds} runs"))
            ax.plot(b[f"y_p{md}"], b[f"x_p{md}"], color=color, lw=0.9, label="median")
            rms = S.loc[(law, "rms_ye")]
            ax.set_title(f"{_label(law)}: RMS $y_e$ {rms['mean']:.2f} m "
                         f"({rms['p5']:.2f}-{rms['p95']:.2f})")
            plotting.ned_axes(ax)
            if ax is not axes[0, 0]:
                ax.set_ylabel("")
        h, lab = axes[0, 0].get_legend_handles_labels()
        _legend_above(fig, h, lab, ncol=3)
    return fig


def envelope_figure(envelopes, rmax=1.5):
    """Polar plot of the robustness envelopes: the largest current speed (radius, m/s) per
    direction the current flows *towards* (angle: NED, 0 deg = north at the top, 90 deg =
    east, clockwise), one line style per law.

    Parameters
    ----------
    envelopes : dict
        ``{law name: DataFrame}`` with ``direction_deg`` and ``v_max`` (from
        :func:`robustness_envelope`).
    """
    from usvlos.plotting import COLUMN, style
    plt = _plt()
    with style():
        fig = plt.figure(figsize=(COLUMN, 4.0), layout="constrained")
        ax = fig.add_subplot(projection="polar")
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        for name in _ordered(envelopes):
            env = envelopes[name]
            th = np.deg2rad(env["direction_deg"].to_numpy())
            v = np.nan_to_num(env["v_max"].to_numpy(), nan=0.0)
            ax.plot(np.append(th, th[0]), np.append(v, v[0]), label=_label(name),
                    **_style(name))
        ax.set_rlim(0.0, rmax)
        ax.set_rticks([0.5, 1.0])
        ax.set_yticklabels(["0.5", "1.0 m/s"])
        ax.set_rlabel_position(112.5)
        ax.set_xticks(np.deg2rad(np.arange(0, 360, 45)),
                      ["N 0°", "45°", "E 90°", "135°", "S 180°", "225°", "W 270°", "315°"])
        ax.set_title("current direction (towards, clockwise from north)\n"
                     "radius: largest current speed still followed", fontsize=7)
        h, lab = ax.get_legend_handles_labels()
        order = [lab.index(_label(n)) for n in LAW_ORDER if _label(n) in lab]
        ax.legend([h[i] for i in order], [lab[i] for i in order], loc="upper center",
                  bbox_to_anchor=(0.5, -0.1), ncol=3)
    return fig
