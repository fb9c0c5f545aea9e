"""Fair comparison of the guidance laws: one tuning search for all, then judgement elsewhere.

The paper compares VFALOS with TLOS and VFILOS at hand-picked gains. This module gives every
law the *same* chance instead, and then judges the tuned laws on paths and disturbances they
were not tuned on:

:func:`tune`
    A random (Latin hypercube) search of a fixed budget over a law's parameter
    :class:`Space`, in rounds that zoom in on the best point so far; every round is ONE batch
    call of :func:`usvlos.simulate`. The same budget, rounds and :class:`Objective` for every
    law make the search fair.
:func:`default_spaces`
    Search spaces of the six laws that are comparable through the linearised equivalences of
    EQUATIONS.md: ILOS is searched in its equivalent ALOS gain ``sigma / Delta^2`` and VFILOS
    in ``sigma U / Delta^2``, over the same range as ALOS' and VFALOS' ``gamma``.
:func:`evaluate`
    Full logs and metrics of tuned laws on a set of scenarios (the paper's three paths).
:func:`monte_carlo`, :func:`summarize`
    One batch per law over many seeds (each run its own realisation of current, disturbance
    and noise), and the mean, spread and percentiles of each metric.
:func:`robustness_envelope`
    For each law and current direction, the largest current speed under which the vessel
    still follows the path: a direction x speed grid in one batch per law.

The figure functions (:func:`tuning_figure`, :func:`paths_figure`, :func:`cross_track_figure`,
:func:`monte_carlo_figure`, :func:`envelope_figure`) take these results and return a
matplotlib Figure drawn in the paper style (:func:`usvlos.plotting.style`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import qmc

from usvlos import paths as _paths
from usvlos.environment import Current
from usvlos.guidance.laws import LAWS, GuidanceLaw, make_law
from usvlos.simulate import METRIC_COLUMNS, Scenario, SimulationError, simulate

__all__ = [
    "LAW_ORDER", "PAPER_PATHS", "LAW_COLORS", "DEFAULT_BUDGET", "DEFAULT_SEED",
    "DEFAULT_MC_SEEDS", "ENVELOPE_DIRECTIONS_DEG", "ENVELOPE_SPEEDS", "envelope_scenario",
    "default_tuning",
    "Space", "Objective", "TuneResult", "tune", "tune_all", "default_spaces",
    "training_scenario", "evaluate",
    "monte_carlo", "summarize", "robustness_envelope",
    "tuning_figure", "paths_figure", "cross_track_figure", "monte_carlo_figure",
    "envelope_figure",
]

#: the laws compared, baselines first
LAW_ORDER = ("los", "ilos", "alos", "tlos", "vfilos", "vfalos")
#: the paper's three comparison paths (usvlos/data/scenarios/*.toml)
PAPER_PATHS = ("uturn", "lawnmower", "curve")
#: colours: the paper's three laws, baselines in blues
LAW_COLORS = {"los": "#a6cee3", "ilos": "#6baed6", "alos": "#2171b5",
              "tlos": "#1b9e77", "vfilos": "#d95f02", "vfalos": "#7570b3"}
_BASELINES = ("los", "ilos", "alos")
#: the settings of notebook 04 (the figure functions use them when called without results)
DEFAULT_BUDGET = 256
DEFAULT_SEED = 0
DEFAULT_MC_SEEDS = 100
ENVELOPE_DIRECTIONS_DEG = tuple(range(0, 360, 15))
ENVELOPE_SPEEDS = tuple(round(0.02 * i, 6) for i in range(71))      # 0 to 1.4 m/s
_LABEL = {"los": "LOS", "ilos": "ILOS", "alos": "ALOS", "tlos": "TLOS", "vfilos": "VFILOS",
          "vfalos": "VFALOS"}


def _label(name):
    return _LABEL.get(name, name.upper())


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
    duration gets ``J = inf``.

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
        J = m["rms_ye"].to_numpy() + self.effort_weight * m["effort_tau_r"].to_numpy() / window
        bad = ~np.isfinite(J) | (res.status[:, 1] >= 0)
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
    rounds = int(rounds)
    if rounds < 1:
        raise ValueError(f"rounds={rounds!r} must be >= 1")
    if int(budget) < 2 * rounds:
        raise ValueError(f"budget={budget!r} must be at least 2 per round (rounds={rounds})")
    if not 0.0 < shrink <= 1.0:
        raise ValueError(f"shrink={shrink!r} must lie in (0, 1]")
    objective = Objective() if objective is None else objective
    budget = int(budget)
    per = [budget // rounds] * rounds
    per[-1] += budget - sum(per)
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
        units.append(u)
        Js.append(J)
        rnd.append(np.full(n, k + 1))
        i = int(np.argmin(J))
        if J[i] < best_J:
            best_J, best_u = float(J[i]), u[i].copy()
        elif best_u is None:
            best_u = u[i].copy()
    U = np.vstack(units)
    coords = space.scale(U)
    params = space.params(coords)
    table = pd.DataFrame({"eval": np.arange(budget), "round": np.concatenate(rnd)})
    for name, v in coords.items():
        table[name] = v
    for name, v in params.items():
        if name not in coords:
            table[name] = np.broadcast_to(np.asarray(v, dtype=float), (budget,))
    table["J"] = np.concatenate(Js)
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
                   r_min=(0.0, 3.0), beta_max=math.radians(20.0)):
    """Comparable search spaces of the six laws.

    Every law searches its lookahead ``Delta`` over ``delta`` (log). The integral and adaptive
    laws search one dimensionless gain ``c`` over ``gain`` (log): the equivalent ALOS gain
    relative to the critically damped one, ``g = c U / (4 Delta^2)`` (linearised damping ratio
    ``zeta = 1 / sqrt(c)``, EQUATIONS.md section 3), mapped to each law's own parameter by the
    linearised equivalences: ALOS and VFALOS ``gamma = g``, ILOS ``sigma = g Delta^2 = c U / 4``,
    VFILOS ``sigma = g Delta^2 / U = c / 4`` (``U`` = ``speed``). The vector-field laws add
    ``k`` (log) and ``r_min`` (linear; ``r_min = 0`` turns them into ALOS and the integral
    law). TLOS searches ``Delta_min`` over ``delta``, the ratio ``Delta_max / Delta_min`` over
    [1, 8] and ``k_Delta`` over [0.01, 10] 1/m^2 (log), with Lenes' ``Delta = Delta_min`` on
    arcs.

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
                               "k_delta": (0.01, 10.0, "log")}, fixed={"arc_min": True},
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


def default_tuning(budget=DEFAULT_BUDGET, seed=DEFAULT_SEED):
    """The tuning of notebook 04: :func:`tune_all` of :func:`default_spaces` on
    :func:`training_scenario` with the default :class:`Objective`."""
    train = training_scenario()
    return tune_all(train, default_spaces(speed=train.speed), budget=budget, seed=seed,
                    objective=Objective())


# ----------------------------------------------------------------------------------------
# Judgement

def evaluate(laws, scenarios, t_start=20.0, eps=0.5):
    """Simulate each law on each scenario with full logs.

    Parameters
    ----------
    laws : dict
        ``{law name: GuidanceLaw}`` (scalar parameters).
    scenarios : dict or sequence
        ``{scenario name: Scenario}``, or names of scenario files.
    t_start, eps : float
        Window start and settling band of the metrics.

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
            res = simulate(sc, law)
            results[sname][lname] = res
            m = res.metrics(t_start=t_start, eps=eps, parameters=False)
            m.insert(0, "law", lname)
            m.insert(0, "path", sname)
            rows.append(m)
    return results, pd.concat(rows, ignore_index=True)


def monte_carlo(scenario, laws, seeds, t_start=20.0, eps=0.5):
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
    seeds = np.asarray(seeds, dtype=np.int64)
    if seeds.ndim != 1 or seeds.size == 0:
        raise ValueError(f"seeds={seeds!r} must be a non-empty 1-D array of integers")
    sc = scenario.replace(seed=seeds)
    rows = []
    for lname, law in laws.items():
        res = simulate(sc, law, columns=METRIC_COLUMNS)
        m = res.metrics(t_start=t_start, eps=eps, parameters=False)
        m.insert(0, "seed", seeds)
        m.insert(0, "law", lname)
        rows.append(m)
    return pd.concat(rows, ignore_index=True)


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


def robustness_envelope(scenario, law, directions, speeds, threshold=1.0, t_start=30.0):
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
    res = _run(sc, law, columns=("t", "s", "y_e", "kappa"))
    t = res["t"]
    late = np.where((t >= t_start - 1e-9) & np.isfinite(res["y_e"]), np.abs(res["y_e"]), -1.0)
    iw = np.argmax(late, axis=1)
    rows = np.arange(late.shape[0])
    worst = np.maximum(late[rows, iw], 0.0)
    completed = np.isfinite(res.end_time) & (res.status[:, 1] < 0)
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


# ----------------------------------------------------------------------------------------
# Figures

def _plt():
    import matplotlib.pyplot as plt
    return plt


def _default_laws():
    return {name: tr.law for name, tr in default_tuning().items()}


def _default_envelopes():
    laws = _default_laws()
    sc = envelope_scenario()
    dirs = np.deg2rad(ENVELOPE_DIRECTIONS_DEG)
    return {name: robustness_envelope(sc, law, dirs, ENVELOPE_SPEEDS)[0]
            for name, law in laws.items()}


def tuning_figure(tuned=None, ylim=(0.4, 1.0)):
    """Best objective so far against the number of evaluations, one line per law.

    Parameters
    ----------
    tuned : dict, optional
        ``{law name: TuneResult}``; default: :func:`default_tuning`.
    ylim : (float, float)
        Range of J shown (the first evaluations lie far above).
    """
    from usvlos.plotting import COLUMN, style
    plt = _plt()
    tuned = default_tuning() if tuned is None else tuned
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 2.4))
        for name, tr in tuned.items():
            J = tr.table["J"].to_numpy()
            best = np.minimum.accumulate(np.where(np.isfinite(J), J, np.inf))
            ax.plot(np.arange(1, J.size + 1), best, color=LAW_COLORS.get(name),
                    label=_label(name), ls="--" if name in _BASELINES else "-")
        nb = max(tr.budget for tr in tuned.values())
        r1 = max(int((tr.table["round"] == 1).sum()) for tr in tuned.values())
        ax.axvline(r1, color="0.5", lw=0.8, ls=":")
        ax.text(r1 + 3, ylim[0] + 0.55 * (ylim[1] - ylim[0]), "zoomed round", va="center",
                fontsize=7)
        ax.set_xlim(1, nb)
        ax.set_ylim(*ylim)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best $J$ so far [m]")
        ax.legend(ncol=3, loc="upper right")
    return fig


def paths_figure(results=None, table=None, laws=("tlos", "vfilos", "vfalos"), metric="rms_ye"):
    """The paper's figure: tuned laws (columns) on the paths (rows), trajectory and path.

    Parameters
    ----------
    results : dict, optional
        ``{path name: {law name: Result}}`` (from :func:`evaluate`); default: the laws of
        :func:`default_tuning` on :data:`PAPER_PATHS`.
    table : DataFrame, optional
        The metrics of :func:`evaluate`; ``metric`` is shown in each title.
    """
    from usvlos import plotting
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    if results is None:
        results, table = evaluate(_default_laws(), PAPER_PATHS)
    names = list(results)
    with style():
        fig, axes = plt.subplots(len(names), len(laws), figsize=(DOUBLE, 2.3 * len(names)),
                                 squeeze=False)
        for i, pname in enumerate(names):
            for j, law in enumerate(laws):
                ax = axes[i, j]
                res = results[pname][law]
                plotting.plot_trajectory(res, ax=ax, color=LAW_COLORS.get(law), lw=1.0,
                                         label=_label(law))
                title = f"{_label(law)}, {pname}"
                if table is not None:
                    v = table.loc[(table["path"] == pname) & (table["law"] == law), metric]
                    title += f": RMS $y_e$ {float(v.iloc[0]):.2f} m"
                ax.set_title(title)
    return fig


def cross_track_figure(results=None, laws=LAW_ORDER, ylim=(-2.0, 2.0)):
    """Cross-track error against time of every law, one panel per path (the approach from
    5 m is clipped by ``ylim``); baselines dashed."""
    from usvlos import plotting
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    if results is None:
        results, _ = evaluate(_default_laws(), PAPER_PATHS)
    names = list(results)
    with style():
        fig, axes = plt.subplots(len(names), 1, figsize=(DOUBLE, 1.6 * len(names)),
                                 squeeze=False)
        for ax, pname in zip(axes[:, 0], names):
            for law in laws:
                if law in results[pname]:
                    plotting.plot_cross_track(results[pname][law], ax=ax, labels=[_label(law)],
                                              color=LAW_COLORS.get(law), lw=0.9,
                                              ls="--" if law in _BASELINES else "-")
            ax.set_ylabel("$y_e$ [m]")
            ax.set_title(pname)
            if ylim is not None:
                ax.set_ylim(*ylim)
        axes[0, 0].legend(ncol=6, loc="upper right")
    return fig


def monte_carlo_figure(mc=None, metrics=("rms_ye", "max_abs_ye", "effort_tau_r"),
                       labels=("RMS $y_e$ [m]", r"max $|y_e|$ [m]",
                               r"$\int|\tau_r|\,dt$ [N m s]")):
    """Box plots of Monte Carlo metrics per law (box: quartiles, whiskers: 5th and 95th
    percentiles, dots: the runs beyond).

    Parameters
    ----------
    mc : DataFrame, optional
        From :func:`monte_carlo`; default: the lake scenario over :data:`DEFAULT_MC_SEEDS`
        seeds with the laws of :func:`default_tuning`.
    """
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    if mc is None:
        from usvlos.scenario_files import load_scenario
        lake, _ = load_scenario("lake")
        mc = monte_carlo(lake, _default_laws(), np.arange(DEFAULT_MC_SEEDS))
    laws = list(dict.fromkeys(mc["law"]))
    with style():
        fig, axes = plt.subplots(1, len(metrics), figsize=(DOUBLE, 2.4), squeeze=False)
        for ax, metric, lab in zip(axes[0], metrics, labels):
            data = [mc.loc[mc["law"] == law, metric].to_numpy(dtype=float) for law in laws]
            bp = ax.boxplot(data, whis=(5, 95), showfliers=True, patch_artist=True,
                            medianprops=dict(color="k"), flierprops=dict(markersize=2))
            for patch, law in zip(bp["boxes"], laws):
                patch.set_facecolor(LAW_COLORS.get(law, "0.8"))
            ax.set_xticks(np.arange(1, len(laws) + 1), [_label(x) for x in laws], rotation=45)
            ax.set_ylabel(lab)
    return fig


def envelope_figure(envelopes=None, rmax=1.5):
    """Polar plot of the robustness envelopes: the largest current speed (radius, m/s) per
    direction the current flows towards (NED: north up, clockwise); baselines dashed.

    Parameters
    ----------
    envelopes : dict, optional
        ``{law name: DataFrame}`` with ``direction_deg`` and ``v_max`` (from
        :func:`robustness_envelope`); default: the laws of :func:`default_tuning` on
        :func:`envelope_scenario` over the default grid.
    """
    from usvlos.plotting import COLUMN, style
    plt = _plt()
    envelopes = _default_envelopes() if envelopes is None else envelopes
    with style():
        fig = plt.figure(figsize=(COLUMN, 3.6))
        ax = fig.add_subplot(projection="polar")
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        for name, env in envelopes.items():
            th = np.deg2rad(env["direction_deg"].to_numpy())
            v = np.nan_to_num(env["v_max"].to_numpy(), nan=0.0)
            ax.plot(np.append(th, th[0]), np.append(v, v[0]), color=LAW_COLORS.get(name),
                    label=_label(name), lw=1.0, ls="--" if name in _BASELINES else "-")
        ax.set_rlim(0.0, rmax)
        ax.set_rticks([0.5, 1.0, 1.5])
        ax.set_yticklabels(["0.5", "1.0", "1.5 m/s"])
        ax.set_rlabel_position(112.5)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3)
    return fig
