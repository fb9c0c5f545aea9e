"""The batch simulation loop and its result.

One call advances N runs together (a single run is N = 1): the loop over runs is a numba
``prange``, each run a fixed-step RK4 of the continuous vessel dynamics at ``dt``, with the
guidance law, the speed law and the autopilot sampled every ``1 / guidance_rate`` seconds
(zero-order hold in between, as on the boat). Nothing in the loop is a Python object: the
path, vessel, law, controller and environment are flat arrays, and the log is a preallocated
``(N, rows, columns)`` array turned into a DataFrame once, on demand.

A run stops when it reaches the end of an open path (``stop_at_end``), or when its state
becomes non-finite; the latter raises :class:`SimulationError` naming the run and the time,
with the result computed so far attached.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from usvlos import _engine
from usvlos import metrics as _metrics
from usvlos._engine import COLUMNS, STATUS, log_columns
from usvlos._validate import as_batch
from usvlos.environment import Current, Disturbance, SensorNoise
from usvlos.guidance.law import GuidanceLaw
from usvlos.guidance.speed import SPEED_CONSTANT, SpeedLaw
from usvlos.scenario import INITIAL_KEYS as _INITIAL_KEYS
from usvlos.scenario import Scenario

__all__ = ["simulate", "Scenario", "Result", "SimulationError", "COLUMNS", "METRIC_COLUMNS"]

#: the columns the metrics need (what a sweep logs)
METRIC_COLUMNS = ("t", "s", "y_e", "tau_r", "n1_cmd", "n2_cmd")
_ST_END, _ST_FAIL, _ST_ROWS, _ST_LAW = (STATUS.index(c) for c in
                                        ("end_step", "fail_step", "rows", "law_step"))


class SimulationError(RuntimeError):
    """A run's state became non-finite. ``.result`` holds everything computed so far."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


# ----------------------------------------------------------------------------------------
# The Python face

def simulate(vessel, path=None, law=None, *, columns=None, parallel=None, **options):
    """Simulate N runs of a vessel following a path with a guidance law.

    ``simulate(vessel, path, law, duration=..., dt=..., ...)`` or ``simulate(scenario, law)``;
    the keyword options are the fields of :class:`Scenario`. Any law parameter, initial-state
    entry, current speed or direction, desired speed or seed may be a 1-D array of length N:
    the N runs then advance together.

    Parameters
    ----------
    vessel : Vessel3DOF, Kinematic or Scenario
    path : path, optional (with a vessel)
    law : GuidanceLaw
    columns : sequence of str, optional
        Columns to log (default: all of :data:`COLUMNS`); ``t`` is always logged.
    parallel : bool, optional
        Spread the runs over the cores (default: when N > 1).
    **options
        Fields of :class:`Scenario` (``duration``, ``dt``, ``speed``, ``current``, ...).

    Returns
    -------
    Result

    Examples
    --------
    >>> import usvlos as ul
    >>> path = ul.paths.Waypoints([(0, 0), (100, 0), (100, 100)], turn_radius=10.0)
    >>> law = ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    >>> res = ul.simulate(ul.vessels.Otter(), path, law, duration=300.0, dt=0.05, speed=1.5,
    ...                   current=ul.Current(speed=0.3, direction=np.deg2rad(30)),
    ...                   initial=dict(x=0.0, y=20.0, psi=0.0), seed=0)
    >>> m = res.metrics(t_start=100.0)
    >>> print(f"mean |y_e| after 100 s: {m['mean_abs_ye'][0]:.2f} m")
    mean |y_e| after 100 s: 0.93 m
    """
    if isinstance(vessel, Scenario):
        scenario = vessel.replace(**options) if options else vessel
        if law is None:
            law, path = path, None
        if path is not None:
            raise ValueError("simulate(scenario, law): the path comes from the scenario")
    else:
        if path is None:
            raise ValueError("simulate(vessel, path, law, ...): path is missing")
        scenario = Scenario(vessel=vessel, path=path, **options)
    if not isinstance(law, GuidanceLaw):
        raise ValueError(f"law={law!r} must be a guidance law of usvlos.guidance")
    law.check_path(scenario.path)
    return _simulate(scenario, law, columns=columns, parallel=parallel)


def _log_columns(columns, law):
    allowed = log_columns(type(law))
    if columns is None:
        return allowed
    if isinstance(columns, str):
        raise ValueError(f"columns={columns!r} must be a sequence of column names, not a string")
    cols = ["t"] + [c for c in columns if c != "t"]
    bad = [c for c in cols if c not in allowed]
    if bad:
        raise ValueError(f"columns={bad} are not logged quantities of {law.name}; choose from "
                         f"{list(allowed)}")
    return tuple(dict.fromkeys(cols))


def _initial_states(scenario, n):
    X0 = np.zeros((n, 8))
    for j, key in enumerate(_INITIAL_KEYS[:8]):
        X0[:, j] = as_batch(f"initial[{key!r}]", scenario.initial.get(key, 0.0), n)
    scenario.vessel.check_initial(X0)
    S0 = as_batch("initial['s']", scenario.initial.get("s", np.nan), n)
    if np.any(S0[np.isfinite(S0)] < 0) or (not scenario.path.closed
                                           and np.any(S0[np.isfinite(S0)] > scenario.path.length)):
        raise ValueError(f"initial['s']={scenario.initial.get('s')!r} must lie in [0, path "
                         f"length {scenario.path.length:.3f}]")
    return X0, S0


def _speed_arrays(scenario, n):
    if isinstance(scenario.speed, SpeedLaw):
        return scenario.speed.mode, scenario.speed.matrix(n)
    SP = np.zeros((n, 4))
    SP[:, 0] = as_batch("speed", scenario.speed, n)
    return SPEED_CONSTANT, SP


def _simulate(scenario, law, columns=None, parallel=None):
    n = scenario.batch_size(law)
    cols = _log_columns(columns, law)
    every = log_columns(type(law))
    col_idx = np.array([every.index(c) for c in cols], dtype=np.int64)
    spg, log_every, nsteps = scenario.steps_per_update, scenario.log_every, scenario.nsteps
    seeds = np.broadcast_to(np.asarray(scenario.seed, dtype=np.int64), (n,))   # exact integers
    times = np.arange(nsteps // spg + 2) * (spg * scenario.dt)
    current = scenario.current or Current()
    cur = np.ascontiguousarray(current.sample(seeds, times, n))
    dist = np.ascontiguousarray((scenario.disturbance or Disturbance()).sample(seeds, times, n))
    noise = np.ascontiguousarray((scenario.noise or SensorNoise()).sample(seeds, times, n))
    X0, S0 = _initial_states(scenario, n)
    smode, SP = _speed_arrays(scenario, n)
    vessel = scenario.vessel
    cp = vessel.controller_vector(scenario.controller)
    path = scenario.path
    nrows = nsteps // log_every + 2          # + the row of a run that ends between log rows
    LOG = np.full((n, len(cols), nrows), np.nan)
    status = np.zeros((n, len(STATUS)), dtype=np.int64)
    back, ahead = (float(x) for x in scenario.search_window)
    loop = _engine.engine(type(law), type(vessel))
    run = loop.run_batch if (parallel if parallel is not None else n > 1) else loop.run_serial
    args = (vessel.params(), cp, path.segments, bool(path.closed), float(path.length), back,
            ahead, law.matrix(n), smode, SP, X0, S0, cur, dist, noise, float(scenario.dt),
            nsteps, spg, log_every, bool(scenario.stop_at_end), col_idx, LOG, status)
    try:
        run(*args)
    except Exception as e:              # numba's typing and lowering errors
        if type(e).__module__.startswith("numba"):
            raise _engine.compile_error(type(law), e) from e
        raise
    used = int(status[:, _ST_ROWS].max()) if n else 0
    res = Result(scenario=scenario, law=law, columns=cols, log=LOG[:, :, :used], status=status)
    bad_law = np.flatnonzero(status[:, _ST_LAW] >= 0)
    if bad_law.size:
        i = bad_law[0]
        raise SimulationError(
            f"{law.name} returned a non-finite heading in run {i} at t = "
            f"{status[i, _ST_LAW] * scenario.dt:.3f} s ({bad_law.size} of {n} runs; parameters "
            f"{dict(zip(law.parameter_names(), law.matrix(n)[i].tolist()))}); the result "
            "computed so far is in .result", res)
    failed = np.flatnonzero(status[:, _ST_FAIL] >= 0)
    if failed.size:
        i = failed[0]
        t_fail = status[i, _ST_FAIL] * scenario.dt
        raise SimulationError(
            f"run {i} became non-finite at t = {t_fail:.3f} s ({failed.size} of {n} runs "
            f"failed: {failed[:10].tolist()}); the result computed so far is in .result", res)
    return res


@dataclass(eq=False)
class Result:
    """The outcome of :func:`simulate`: a log array, per-run status and how to read them.

    Attributes
    ----------
    log : ndarray, shape (N, len(columns), rows)
        Logged quantities (one contiguous time series per run and column); samples after a
        run's end are NaN.
    status : ndarray, shape (N, len(STATUS))
        Per run, the columns of :data:`usvlos._engine.STATUS`: step at which the path end
        was reached (-1: not), step of failure (-1: none), number of rows logged, step at
        which the law returned a non-finite heading (-1: never).
    """

    scenario: Scenario
    law: GuidanceLaw
    columns: tuple
    log: np.ndarray
    status: np.ndarray
    _df: pd.DataFrame | None = field(default=None, repr=False)

    @property
    def n_runs(self):
        return self.log.shape[0]

    def __getitem__(self, name):
        """``res["y_e"]``: one logged quantity as an ``(N, rows)`` array (NaN after the end)."""
        try:
            j = self.columns.index(name)
        except ValueError:
            raise KeyError(f"{name!r} was not logged; logged: {list(self.columns)}") from None
        return self.log[:, j, :]

    @property
    def end_time(self):
        """Time at which each run reached the end of the path (NaN if it did not)."""
        e = self.status[:, _ST_END].astype(float)
        return np.where(e >= 0, e * self.scenario.dt, np.nan)

    def parameters(self):
        """Per-run parameters of the law (and of the batch entries), a DataFrame."""
        n = self.n_runs
        data = {"run": np.arange(n)}
        P = self.law.matrix(n)
        for j, name in enumerate(self.law.parameter_names()):
            data[name] = P[:, j]
        for key, v in self.scenario.initial.items():
            if np.ndim(v) == 1:
                data[f"initial_{key}"] = np.asarray(v, dtype=float)
        c = self.scenario.current
        if c is not None:
            for name in ("speed", "direction"):
                if np.ndim(getattr(c, name)) == 1:
                    data[f"current_{name}"] = np.asarray(getattr(c, name))
        if np.ndim(self.scenario.seed) == 1:
            data["seed"] = np.asarray(self.scenario.seed)
        return pd.DataFrame(data)

    @property
    def df(self):
        """The log as a long DataFrame with a ``run`` column (built once, on first use)."""
        if self._df is None:
            rows = self.status[:, _ST_ROWS]
            mask = np.arange(self.log.shape[2])[None, :] < rows[:, None]
            data = {"run": np.repeat(np.arange(self.n_runs), rows)}
            for j, c in enumerate(self.columns):
                data[c] = self.log[:, j, :][mask]
            self._df = pd.DataFrame(data)
        return self._df

    def run(self, i):
        """The log of run ``i`` as a DataFrame."""
        if not 0 <= i < self.n_runs:
            raise IndexError(f"run={i} is out of range for {self.n_runs} runs")
        rows = self.status[i, _ST_ROWS]
        return pd.DataFrame(self.log[i, :, :rows].T, columns=list(self.columns))

    def metrics(self, t_start=None, eps=0.5, parameters=True):
        """Path-following metrics per run (EQUATIONS.md section 5), one row per run.

        Parameters
        ----------
        t_start : float, optional
            Integrate and average from this time on (steady-state figures); settling time and
            overshoot always use the whole run.
        eps : float
            Band of the settling time, m.
        parameters : bool
            Prepend the per-run parameters.
        """
        need = [c for c in METRIC_COLUMNS if c not in self.columns]
        if need:
            raise ValueError(f"metrics need the logged columns {need}")
        table = _metrics.compute(self["t"], self["y_e"], tau_r=self["tau_r"],
                                 n_cmd=(self["n1_cmd"], self["n2_cmd"]),
                                 t_start=t_start, eps=eps, end_time=self.end_time)
        if parameters:
            table = pd.concat([self.parameters(), table], axis=1)
        return table
