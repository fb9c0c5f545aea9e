"""The batch simulation loop and its result.

One call advances N runs together (a single run is N = 1): the compiled loop of
``usvlos._engine`` (made for the law and the vessel) runs them without the GIL, in chunks
shared by one thread per core; each run is a fixed-step RK4 of the continuous vessel dynamics
at ``dt``, with the guidance law, the speed law and the autopilot sampled every
``1 / guidance_rate`` seconds (zero-order hold in between, as on the boat). Nothing in the
loop is a Python object: the path, vessel, law, controller and environment are flat arrays.
The loop accumulates the metrics as the runs advance, and keeps a log (``(N, columns,
rows)``, turned into a DataFrame once, on demand) unless ``log=False``.

A run stops when it reaches the end of an open path (``stop_at_end``), or when its state
becomes non-finite; the latter raises :class:`SimulationError` naming the run and the time,
with the result computed so far attached. Ctrl-C stops a call within a fraction of a second
(the loop looks at a stop flag every few dozen steps): it raises :class:`SimulationInterrupted`
(a ``KeyboardInterrupt``) with the result computed so far attached.
"""

from __future__ import annotations

import functools
import inspect
import math
import numbers
import os
import warnings
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import wait as _wait_all
from dataclasses import dataclass, field

import numba
import numpy as np

from usvlos import _engine
from usvlos import metrics as _metrics
from usvlos._engine import COLUMNS, LOOP_METRICS, STATUS, log_columns
from usvlos._lazy import pandas as pd
from usvlos._validate import as_batch
from usvlos.environment import FIRST_ELEMENT_STREAM, Current, Disturbance, SensorNoise
from usvlos.guidance.law import GuidanceLaw
from usvlos.guidance.speed import SPEED_CONSTANT, SpeedLaw
from usvlos.scenario import INITIAL_KEYS as _INITIAL_KEYS
from usvlos.scenario import Scenario
from usvlos.waypoints import ClosestPoint

__all__ = ["simulate", "Scenario", "Result", "SimulationError", "SimulationInterrupted",
           "COLUMNS", "METRIC_COLUMNS"]

#: the columns the metrics need (what a sweep logs)
METRIC_COLUMNS = ("t", "s", "y_e", "kappa", "tau_r", "n1_cmd", "n2_cmd")
_ST_END, _ST_FAIL, _ST_ROWS, _ST_LAW, _ST_LOG = (
    STATUS.index(c) for c in ("end_step", "fail_step", "rows", "law_step", "log_full"))
#: the loop's metrics taken over the window t >= t_start (NaN when the window is empty)
_WINDOW = np.array([LOOP_METRICS.index(m) for m in _metrics.WINDOW_METRICS], dtype=np.int64)
# the environment of a scenario that names none (frozen, so shared by every call)
_NO_CURRENT, _NO_DISTURBANCE, _NO_NOISE = Current(), Disturbance(), SensorNoise()
_FOLLOW_PROJECTION = ClosestPoint()


class SimulationError(RuntimeError):
    """A run's state became non-finite. ``.result`` holds everything computed so far."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


class SimulationInterrupted(KeyboardInterrupt):
    """The user stopped a simulation (Ctrl-C). ``.result`` holds what was computed: each run
    up to where it was stopped (the runs not begun have no rows)."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


# ----------------------------------------------------------------------------------------
# The Python face

class _FromScenario:
    """The default of :func:`simulate`'s scenario keywords: the value the scenario has."""

    __slots__ = ()

    def __repr__(self):
        return "<the scenario's>"


_FROM_SCENARIO = _FromScenario()


def simulate(vessel, path=None, law=None, *, duration=_FROM_SCENARIO, dt=_FROM_SCENARIO,
             speed=_FROM_SCENARIO, current=_FROM_SCENARIO, initial=_FROM_SCENARIO,
             seed=_FROM_SCENARIO, columns=None, log=True, t_start=None, eps=0.5,
             parallel=None, max_log_bytes=None, **options):
    """Simulate N runs of a vessel following a path with a guidance law.

    ``simulate(vessel, path, law, duration=..., dt=..., ...)`` or ``simulate(scenario, law)``;
    the scenario keywords (``duration`` to ``seed`` and ``**options``) are the fields of
    :class:`Scenario`, validated by it: with a vessel, a keyword not given takes the field's
    default; with a scenario, the scenario's value. Any law parameter, initial-state entry,
    current speed or direction, desired speed or seed may be a 1-D array of length N: the N
    runs then advance together.

    Parameters
    ----------
    vessel : Vessel3DOF, Kinematic or Scenario
    path : path, optional (with a vessel)
    law : GuidanceLaw
    duration : float, default 300.0
        Simulated time, s: a whole multiple of ``dt`` and of the logging period.
    dt : float, default 0.05
        Integration step, s, at most ``vessel.max_dt``.
    speed : float, array or SpeedLaw, default 1.5
        Desired speed, m/s (at most ``vessel.max_speed``), per run, or a speed law.
    current : Current, optional
        The ocean current (default: none).
    initial : dict, optional
        Initial state entries among ``x, y, psi, u, v, r, n1, n2`` and ``s`` (default: the
        state all 0, ``s`` as :class:`Scenario` says).
    seed : int or array of int, default 0
        Seed of the random elements, in ``[0, 2**63)``: one for the batch (common random
        numbers) or one per run.
    columns : sequence of str, optional
        Columns to log (default: all of :data:`COLUMNS` and the law's states); ``t`` is
        always logged.
    log : bool
        Keep the per-step log (default). ``False``: keep only the metrics, which the loop
        accumulates as each run advances (memory O(N), no log; :meth:`Result.metrics` then
        returns them, for the ``t_start`` and ``eps`` given here).
    t_start, eps : float, optional
        The options of the metrics the loop accumulates (see :func:`usvlos.metrics.compute`).
    parallel : bool, optional
        Spread the runs over the cores (default: when N > 1).
    max_log_bytes : int, optional
        Refuse, before it starts, a request whose log could exceed this many bytes (default:
        a quarter of the machine's memory). The log grows with the rows the runs really log
        (a run that reaches the end of its path early costs what it ran); the bound is
        checked against the longest possible log, ``duration`` at the logging rate.
    **options
        The other fields of :class:`Scenario` (``guidance_rate``, ``controller``,
        ``disturbance``, ``noise``, ``log_rate``, ``stop_at_end``, ``search_window``).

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
    >>> fast = ul.simulate(ul.vessels.Otter(), path, law, duration=300.0, speed=1.5, seed=0,
    ...                    current=ul.Current(speed=0.3, direction=np.deg2rad(30)),
    ...                    initial=dict(x=0.0, y=20.0, psi=0.0), log=False, t_start=100.0)
    >>> m = fast.metrics(t_start=100.0)
    >>> print(f"{m['mean_abs_ye'][0]:.2f} m, no log kept: {fast.log is None}")
    0.93 m, no log kept: True
    """
    given = {name: value for name, value in (
        ("duration", duration), ("dt", dt), ("speed", speed), ("current", current),
        ("initial", initial), ("seed", seed)) if value is not _FROM_SCENARIO}
    options = {**given, **options}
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
    if not isinstance(log, (bool, np.bool_)):
        raise ValueError(f"log={log!r} must be True or False")
    _metrics.check_options(t_start, eps)
    if t_start is not None and t_start >= scenario.duration:
        raise ValueError(f"t_start={t_start!r} s must be before the end of the run, duration="
                         f"{scenario.duration!r} s")
    if not log and columns is not None:
        raise ValueError(f"columns={columns!r} has no effect with log=False (no log is kept)")
    return _simulate(scenario, law, columns=columns, parallel=parallel, log=bool(log),
                     t_start=t_start, eps=eps, max_log_bytes=max_log_bytes)


@functools.lru_cache(maxsize=64)
def _column_index(columns):
    """The pandas Index of a tuple of log columns (immutable, so built once and shared)."""
    return pd.Index(list(columns))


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
    for key, value in scenario.initial.items():     # the entries not given stay 0
        if key != "s":
            X0[:, _INITIAL_KEYS.index(key)] = as_batch(f"initial[{key!r}]", value, n)
    scenario.vessel.check_initial(X0)
    # an open path is followed from its start unless initial['s'] says otherwise; a closed
    # path from the point closest to the vessel (NaN: project over the whole path)
    default_s = np.nan if scenario.path.closed else 0.0
    S0 = as_batch("initial['s']", scenario.initial.get("s", default_s), n)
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


def _threads(n, parallel):
    """Threads to share a batch of ``n`` runs over: one per core when ``parallel`` (default:
    when there are several runs)."""
    if parallel is not None and not isinstance(parallel, (bool, np.bool_)):
        raise ValueError(f"parallel={parallel!r} must be True, False or None")
    if parallel is False or (parallel is None and n == 1):
        return 1
    return max(1, min(n, numba.get_num_threads()))


def _default_log_budget():
    """A quarter of the machine's physical memory, bytes."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 4
    except (ValueError, OSError, AttributeError):      # pragma: no cover - not POSIX
        return 4 * 2 ** 30


def _gib(nbytes):
    return f"{nbytes / 2 ** 30:.3g} GiB"


def _initial_capacity(scenario, n_rows_max):
    """Log rows to allocate at first: every row for a run that can only end at ``duration``;
    for an open path that stops at its end, the rows of twice the time to sail it at the
    lowest desired speed, plus 5 minutes (the log grows if a run needs more)."""
    path = scenario.path
    if path.closed or not scenario.stop_at_end:
        return n_rows_max
    speed = scenario.speed
    u_min = float(speed.u_min) if isinstance(speed, SpeedLaw) else float(np.min(speed))
    t_est = 2.0 * path.length / max(u_min, 1e-3) + 300.0
    rows = int(math.ceil(t_est / (scenario.log_every * scenario.dt))) + 2
    return min(n_rows_max, rows)


#: an element that declares itself constant in time is sampled at this many times spread
#: over the run (at every guidance update of a shorter run), to refuse one that varies
CONSTANCY_PROBES = 4097
#: s per run-step of the compiled loop in one process on the 2-core reference machine
#: (the figure sweeps screen their size with too)
RUN_STEP_SECONDS = 0.3e-6
#: warn before a simulation estimated to take longer than this, s
LONG_RUN_SECONDS = 600.0


def _announce_long(n_runs, nsteps):
    """Warn before a simulation whose runs x steps are estimated above
    :data:`LONG_RUN_SECONDS` at :data:`RUN_STEP_SECONDS` (no calibration: a screen)."""
    seconds = n_runs * (nsteps + 1) * RUN_STEP_SECONDS
    if seconds > LONG_RUN_SECONDS:
        warnings.warn(f"a long simulation: {n_runs:,} run(s) x {nsteps + 1:,} steps "
                      f"({n_runs * (nsteps + 1):.2e} run-steps), estimated "
                      f"{seconds / 3600:.1f} h at {RUN_STEP_SECONDS * 1e6:.2f} us per run-step "
                      "(the 2-core reference machine); shorten the duration, or use "
                      "usvlos.sweep with a store to split it into resumable chunks",
                      UserWarning, stacklevel=4)


def _probes(k):
    """The indices of :data:`CONSTANCY_PROBES` guidance updates spread evenly over ``k``."""
    return np.unique(np.linspace(0, k - 1, CONSTANCY_PROBES).astype(np.int64))


def _sample_element(name, element, seeds, times, n, width, stream=None):
    """The table of one environment element on the guidance-time grid ``times``, checked:
    ``(n, len(times), width)`` if the element varies in time, else ``(n, 1, width)``.

    An element that declares itself constant (``varies_in_time`` False) is sampled on
    :data:`CONSTANCY_PROBES` times spread evenly over the run (the whole grid when it is
    shorter) and refused if its table changes, so that a time-varying element is never
    sampled once at t = 0 by mistake; the probe keeps the cost of a constant environment
    independent of the duration.
    """
    if not element.varies_in_time and times.size > CONSTANCY_PROBES:
        times = times[_probes(times.size)]
    if stream is not None and "stream" in inspect.signature(element.sample).parameters:
        table = element.sample(seeds, times, n, stream)
    else:                            # its own stream (a built-in, or a sample(seeds, times, n))
        table = element.sample(seeds, times, n)
    table = np.asarray(table, dtype=float)
    k = times.size
    if table.ndim != 3 or table.shape[0] != n or table.shape[2] != width or (
            table.shape[1] not in (1, k)):
        raise ValueError(f"{name}={element!r}: its sample() gave a table of shape "
                         f"{table.shape}; expected ({n}, 1, {width}) for an element constant "
                         f"in time or ({n}, {k}, {width}) on the guidance-time grid")
    if not element.varies_in_time:
        if table.shape[1] > 1 and not np.array_equal(table, np.broadcast_to(
                table[:, :1], table.shape), equal_nan=True):
            moved = np.flatnonzero(np.any(table != table[:, :1], axis=(0, 2)))[0]
            raise ValueError(
                f"{name}={element!r} declares itself constant in time (varies_in_time is "
                f"False) but its table changes over the run (at t = {times[moved]:g} s it "
                "differs from t = 0); declare varies_in_time True for an element that varies")
        table = table[:, :1]
    return np.ascontiguousarray(table)


def _add(total, table):
    """The sum of two environment tables, ``(n, 1 or K, w)`` each (None: nothing yet)."""
    if total is None:
        return table
    return np.ascontiguousarray(total + table)      # broadcast over time


def _environment_tables(scenario, current, disturbance, noise_model, seeds, times, n):
    """The loop's environment tables: the current (NED), the body force and moment, the NED
    force (``(n, 0, 2)`` when there is none) and the measurement noise, each the sum of the
    scenario's elements of that kind on the guidance-time grid ``times``.

    The scenario's ``current``, ``disturbance`` and ``noise`` (streams 0, 1, 2 of each run's
    seed), then its ``environment`` elements (stream ``3 + j``): a NED force's moment adds to
    the body moment (the yaw moment is the same in both frames).
    """
    cur = _sample_element("current", current, seeds, times, n, 2)
    dist = _sample_element("disturbance", disturbance, seeds, times, n, 3)
    noise = _sample_element("noise", noise_model, seeds, times, n, 3)
    ned = None
    for j, el in enumerate(scenario.environment):
        table = _sample_element(f"environment[{j}]", el, seeds, times, n, el.width,
                                stream=FIRST_ELEMENT_STREAM + j)
        if el.acts_on == "current":
            cur = _add(cur, table)
        elif el.acts_on == "noise":
            noise = _add(noise, table)
        elif el.frame == "ned":
            ned = _add(ned, table[:, :, :2])
            dist = _add(dist, np.concatenate([np.zeros_like(table[:, :, :2]),
                                              table[:, :, 2:]], axis=2))
        else:
            dist = _add(dist, table)
    if ned is None:
        ned = np.zeros((n, 0, 2))
    return cur, dist, np.ascontiguousarray(ned), noise


def _simulate(scenario, law, columns=None, parallel=None, log=True, t_start=None, eps=0.5,
              max_log_bytes=None):
    n = scenario.batch_size(law)
    follow = scenario.follow or _FOLLOW_PROJECTION
    follow_thr = np.ascontiguousarray(follow.table(scenario.path, n))
    finish_line = bool(getattr(follow, "finish_line", False))
    obs_kf = (np.zeros(n) if scenario.observer is None
              else as_batch("observer k_f", scenario.observer.k_f, n))
    switches = np.full((n, follow_thr.shape[1]), -1, dtype=np.int64)
    cols = _log_columns(columns, law) if log else ()
    every = log_columns(type(law))
    col_idx = np.array([every.index(c) for c in cols], dtype=np.int64)
    spg, log_every, nsteps = scenario.steps_per_update, scenario.log_every, scenario.nsteps
    n_rows_max = nsteps // log_every + 2     # + the row of a run that ends between log rows
    budget = _default_log_budget() if max_log_bytes is None else max_log_bytes
    if isinstance(budget, (bool, np.bool_)) or not isinstance(budget, numbers.Real) or budget <= 0:
        raise ValueError(f"max_log_bytes={max_log_bytes!r} must be a positive number of bytes")
    current = scenario.current or _NO_CURRENT
    disturbance = scenario.disturbance or _NO_DISTURBANCE
    noise_model = scenario.noise or _NO_NOISE
    k_env = nsteps // spg + 2                # guidance updates of the longest run
    # each element says whether it varies in time (the budget counts its table)
    varying = [bool(current.varies_in_time) * 2, bool(disturbance.varies_in_time) * 3,
               bool(noise_model.varies_in_time) * 3] + [
        bool(el.varies_in_time) * el.width for el in scenario.environment]
    env_bytes = 8 * n * k_env * sum(varying)  # time-varying environment tables
    worst = 8 * n * len(cols) * n_rows_max
    if worst + env_bytes > budget:
        what = (f"the log of this request could reach {_gib(worst)} ({n} run(s) x {len(cols)} "
                f"columns x {n_rows_max} rows of {scenario.log_every * scenario.dt:g} s)")
        if env_bytes:
            what += f" and its time-varying environment {_gib(env_bytes)}"
        raise ValueError(
            f"{what}, more than the memory budget max_log_bytes={_gib(budget)}; log fewer "
            "columns (columns=...), log less often (log_rate=...), keep only the metrics "
            "(log=False), or shorten the duration")
    seeds = np.broadcast_to(np.asarray(scenario.seed, dtype=np.int64), (n,))   # exact integers
    # the whole guidance grid when an element varies, else only the constancy probes
    grid = np.arange(k_env) if any(varying) or k_env <= CONSTANCY_PROBES else _probes(k_env)
    times = grid * (spg * scenario.dt)
    cur, dist, ned, noise = _environment_tables(scenario, current, disturbance, noise_model,
                                                seeds, times, n)
    X0, S0 = _initial_states(scenario, n)
    smode, SP = _speed_arrays(scenario, n)
    vessel = scenario.vessel
    cp = vessel.controller_vector(scenario.controller)
    vp = tuple(float(v) for v in vessel.params())   # a tuple: its entries are constants
    path = scenario.path
    LP = law.matrix(n)
    options = np.array([-np.inf if t_start is None else float(t_start) - 1e-9, float(eps)])
    _announce_long(n, nsteps)                # after the checks of the request: it will run
    loop = _engine.engine(type(law), type(vessel))
    threads = _threads(n, parallel)
    back, ahead = (float(x) for x in scenario.search_window)
    status = np.zeros((n, len(STATUS)), dtype=np.int64)
    metrics = np.full((n, len(LOOP_METRICS)), np.nan)
    stop = np.zeros(2, dtype=np.int64)       # [asked, done]: Ctrl-C asks the loop to stop

    def run_chunk(idx, capacity):
        m = idx.size
        buf = np.empty((m, len(cols), capacity if log else 0))   # rows past the end: below
        st = np.zeros((m, len(STATUS)), dtype=np.int64)
        me = np.full((m, len(LOOP_METRICS)), np.nan)
        sw = np.full((m, follow_thr.shape[1]), -1, dtype=np.int64)
        loop.run_serial(vp, cp, path.segments, bool(path.closed),
                        float(path.length), back, ahead, LP[idx], smode, SP[idx], X0[idx],
                        S0[idx], cur[idx], dist[idx], noise[idx], ned[idx], float(scenario.dt),
                        nsteps,
                        spg, log_every, bool(scenario.stop_at_end), col_idx, buf, bool(log),
                        options, me, st, int(follow.mode), follow_thr[idx], finish_line,
                        obs_kf[idx], sw, stop=stop)
        status[idx] = st
        metrics[idx] = me
        switches[idx] = sw
        return buf

    def launch(idx, capacity):
        """Run the runs ``idx`` with a log of ``capacity`` rows; returns their log. The
        compiled loop releases the GIL: chunks of runs go to threads, one per core, while
        this thread waits (so that Ctrl-C reaches it and stops the loop)."""
        chunks = ([idx] if threads == 1 or idx.size == 1
                  else np.array_split(idx, min(idx.size, 4 * threads)))
        try:
            with ThreadPoolExecutor(min(threads, len(chunks))) as pool:
                futures = [pool.submit(run_chunk, c, capacity) for c in chunks]
                try:
                    bufs = [f.result() for f in futures]
                except KeyboardInterrupt:
                    stop[0] = 1              # every chunk ends within STOP_EVERY steps
                    _wait_all(futures)
                    stop[1] = 1
                    bufs = [f.result() for f in futures]
        except Exception as e:              # numba's typing and lowering errors
            if type(e).__module__.startswith("numba"):
                raise _engine.compile_error(type(law), e) from e
            raise
        return bufs[0] if len(bufs) == 1 else np.concatenate(bufs, axis=0)

    everyone = np.arange(n)
    capacity = _initial_capacity(scenario, n_rows_max) if log else 0
    LOG = launch(everyone, capacity)
    full = np.flatnonzero(status[:, _ST_LOG] > 0)
    while full.size and not stop[1]:         # runs that needed more rows: rerun them (the
        capacity = min(2 * capacity, n_rows_max)    # same inputs give the same numbers)
        more = launch(full, capacity)
        used = int(status[:, _ST_ROWS].max())
        if LOG.shape[2] < used:
            grown = np.empty((n, len(cols), used))
            grown[:, :, :LOG.shape[2]] = LOG
            LOG = grown
        LOG[full, :, :more.shape[2]] = more[:, :, :LOG.shape[2]]
        full = full[status[full, _ST_LOG] > 0]
    used = int(status[:, _ST_ROWS].max()) if n else 0
    if log:                                  # the loop wrote each run's rows; after a run's
        LOG = LOG[:, :, :used]               # end its samples are NaN
        for i in np.flatnonzero(status[:, _ST_ROWS] < used):
            LOG[i, :, status[i, _ST_ROWS]:] = np.nan
    if t_start is not None:
        # a run that ended before t_start has an empty window: NaN for every windowed
        # metric (the loop leaves integrals of 0, which a tuning would read as perfect)
        end = status[:, _ST_END]
        last = np.where((end >= 0) & bool(scenario.stop_at_end), end, nsteps) * scenario.dt
        empty = last < float(t_start) - 1e-9
        if empty.any():
            metrics[np.ix_(empty, _WINDOW)] = np.nan
    # what does not apply to the vessel is NaN (VesselModel.not_applicable says why)
    for name in type(scenario.vessel).not_applicable():
        if log and name in cols:
            LOG[:, cols.index(name), :] = np.nan
        if name in LOOP_METRICS:
            metrics[:, LOOP_METRICS.index(name)] = np.nan
    res = Result(scenario=scenario, law=law, columns=cols, log=LOG if log else None,
                 status=status,
                 loop_metrics=metrics, metric_options=(t_start, float(eps)),
                 switch_steps=switches if follow.mode != _FOLLOW_PROJECTION.mode else None)
    if stop[1]:
        t_end = float(np.nanmax(LOG[:, 0, :])) if log and LOG.size else math.nan
        raise SimulationInterrupted(
            f"simulation stopped (Ctrl-C){f' at t = {t_end:.2f} s' if log else ''}; "
            "the result computed so far is in .result", res)
    bad_law = np.flatnonzero(status[:, _ST_LAW] >= 0)
    if bad_law.size:
        i = bad_law[0]
        raise SimulationError(
            f"{law.name} returned a non-finite heading in run {i} at t = "
            f"{status[i, _ST_LAW] * scenario.dt:.3f} s ({bad_law.size} of {n} runs; parameters "
            f"{dict(zip(law.parameter_names(), law.matrix(n)[i].tolist()))}); the result "
            "computed so far is in .result", res)
    if log and "t" in cols:                  # the law's other outputs, where they are logged
        written = np.arange(LOG.shape[2]) < status[:, _ST_ROWS][:, None]
        t_log = LOG[:, cols.index("t"), :]
        t_fail = np.where(status[:, _ST_FAIL] >= 0, status[:, _ST_FAIL] * scenario.dt, np.inf)
        for c, what in (("chi_d", "course"), ("e_v", "regulated error")):
            if c not in cols:
                continue
            # non-finite before the state failed (if it did): the law's doing
            bad = ~np.isfinite(LOG[:, cols.index(c), :]) & written & (t_log < t_fail[:, None])
            runs = np.flatnonzero(bad.any(axis=1))
            if runs.size:
                i = runs[0]
                t_bad = t_log[i, int(np.argmax(bad[i]))]
                raise SimulationError(
                    f"{law.name} returned a non-finite {c} ({what}) in run {i} at t = "
                    f"{t_bad:.3f} s ({runs.size} of {n} runs); the result computed so far is "
                    "in .result", res)
    failed = np.flatnonzero(status[:, _ST_FAIL] >= 0)
    if failed.size:
        i = failed[0]
        t_fail = status[i, _ST_FAIL] * scenario.dt
        raise SimulationError(
            f"run {i} became non-finite at t = {t_fail:.3f} s ({failed.size} of {n} runs "
            f"failed: {failed[:10].tolist()}){_failure_cause(res, i, law)}; the result "
            "computed so far is in .result", res)
    return res


#: the logged quantities that are the law's outputs (its states are added per law)
_LAW_OUTPUTS = ("psi_d", "chi_d", "e_v")


def _failure_cause(res, i, law):
    """What became non-finite first in run ``i`` (from its log: the law's output or its
    states, or the vessel's state), and a current faster than the vessel, as text."""
    parts = []
    if res.log is not None and res.columns:
        log = res.log[i, :, :int(res.status[i, _ST_ROWS])]     # its rows, not the NaN after
        bad = ~np.isfinite(log)
        rows = np.flatnonzero(bad.any(axis=0))
        if rows.size:
            first = [c for c, b in zip(res.columns, bad[:, rows[0]]) if b]
            law_cols = set(_LAW_OUTPUTS) | set(type(law).states)
            mine = [c for c in first if c in law_cols]
            if mine:
                parts.append(f"first non-finite: the law's output {', '.join(mine)}")
            else:
                parts.append(f"first non-finite: {', '.join(first)} (the vessel's state)")
    current = res.scenario.current
    vmax = getattr(res.scenario.vessel, "max_speed", None)
    if current is not None and vmax is not None:
        speed = float(np.max(np.asarray(current.speed, dtype=float)))
        if speed > vmax:
            parts.append(f"the current's speed {speed:g} m/s exceeds the vessel's max speed "
                         f"{vmax:.3g} m/s")
    return "; " + "; ".join(parts) if parts else ""


@dataclass(eq=False)
class Result:
    """The outcome of :func:`simulate`: a log array, per-run status and how to read them.

    Attributes
    ----------
    log : ndarray, shape (N, len(columns), rows), or None
        Logged quantities (one contiguous time series per run and column); samples after a
        run's end are NaN. None for a run with ``log=False``.
    status : ndarray, shape (N, len(STATUS))
        Per run, the columns of ``usvlos._engine.STATUS``: step at which the path end
        was reached (-1: not), step of failure (-1: none), number of rows logged, step at
        which the law returned a non-finite heading (-1: never), whether the log ran full.
    loop_metrics : ndarray, shape (N, len(LOOP_METRICS)), or None
        The metrics the loop accumulated (the columns of ``usvlos._engine.LOOP_METRICS``)
        for ``metric_options`` ``(t_start, eps)``; :meth:`metrics` gives them as a table.
    switch_steps : ndarray, shape (N, waypoints), or None
        In waypoint mode (``follow=`` a switching rule), the step of the guidance update at
        which each leg was switched to (the index equal to the number of legs: the last
        waypoint reached; -1: never, and the leg the run started on); :attr:`leg_switches`
        gives them as events. None in projection mode.
    """

    scenario: Scenario
    law: GuidanceLaw
    columns: tuple
    log: np.ndarray | None
    status: np.ndarray
    loop_metrics: np.ndarray | None = None
    metric_options: tuple = (None, 0.5)
    switch_steps: np.ndarray | None = None
    _df: pd.DataFrame | None = field(default=None, repr=False)

    @property
    def n_runs(self):
        return self.status.shape[0]

    @property
    def failed(self):
        """Whether each run stopped on a non-finite state or heading (bool array)."""
        return self.status[:, _ST_FAIL] >= 0

    def _need_log(self):
        if self.log is None:
            raise ValueError("this result keeps no log (simulate(..., log=False)); only its "
                             "metrics() are available: simulate with log=True for the time "
                             "series")

    def __getitem__(self, name):
        """``res["y_e"]``: one logged quantity as an ``(N, rows)`` array (NaN after the end)."""
        self._need_log()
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

    @property
    def leg_switches(self):
        """The leg switches of waypoint mode as events, a DataFrame with one row per switch:
        ``run``, ``t`` (the time of the guidance update that decided it, s) and ``leg`` (the
        leg active from the next update on; the number of legs: the last waypoint reached).
        In projection mode there are none (an empty table)."""
        if self.switch_steps is None:
            return pd.DataFrame({"run": np.zeros(0, dtype=np.int64), "t": np.zeros(0),
                                 "leg": np.zeros(0, dtype=np.int64)})
        run, leg = np.nonzero(self.switch_steps >= 0)
        t = self.switch_steps[run, leg] * self.scenario.dt
        order = np.lexsort((t, run))
        return pd.DataFrame({"run": run[order].astype(np.int64), "t": t[order],
                             "leg": leg[order].astype(np.int64)})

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
        for rule, name in ((self.scenario.follow, "r_switch"), (self.scenario.follow, "radius"),
                           (self.scenario.observer, "k_f")):      # waypoint mode's batch
            v = getattr(rule, name, None)
            if v is not None and np.ndim(v) == 1:
                data[name] = np.asarray(v, dtype=float)
        return pd.DataFrame(data)

    @property
    def df(self):
        """The log as a long DataFrame with a ``run`` column (built once, on first use)."""
        self._need_log()
        if self._df is None:
            rows = self.status[:, _ST_ROWS]
            # one (columns, rows) block, each run's rows copied in as a slice; its transpose
            # is the frame's (rows, columns) block without another copy
            block = np.empty((len(self.columns), int(rows.sum())))
            at = 0
            for i, r in enumerate(rows.tolist()):
                block[:, at:at + r] = self.log[i, :, :r]
                at += r
            df = pd.DataFrame(block.T, columns=_column_index(self.columns), copy=False)
            df.insert(0, "run", np.repeat(np.arange(self.n_runs), rows))
            self._df = df
        return self._df

    def run(self, i):
        """The log of run ``i`` as a DataFrame."""
        self._need_log()
        if not 0 <= i < self.n_runs:
            raise IndexError(f"run={i} is out of range for {self.n_runs} runs")
        rows = self.status[i, _ST_ROWS]
        return pd.DataFrame(self.log[i, :, :rows].T, columns=list(self.columns))

    def metrics(self, t_start=None, eps=0.5, parameters=True):
        """Path-following metrics per run (``docs/theory.md`` section 5), one row per run.

        The loop accumulates them as the runs advance, for the ``t_start`` and ``eps`` given
        to :func:`simulate`; for other options they are computed from the log (the two
        agree to rounding, about 1e-15 relative).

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
        if self.log is None:
            _metrics.check_options(t_start, eps)     # with a log, compute() checks them
        real = (t_start is None or isinstance(t_start, numbers.Real)) and isinstance(
            eps, numbers.Real) and not isinstance(eps, (bool, np.bool_))
        same = (real and self.loop_metrics is not None
                and (t_start is None) == (self.metric_options[0] is None)
                and (t_start is None or float(t_start) == float(self.metric_options[0]))
                and float(eps) == self.metric_options[1])
        if same:
            table = pd.DataFrame(self.loop_metrics, columns=list(LOOP_METRICS), copy=True)
            table["time_to_complete"] = self.end_time
        elif self.log is None:
            raise ValueError(f"metrics(t_start={t_start!r}, eps={eps!r}): this result keeps no "
                             f"log and its loop computed the metrics for t_start="
                             f"{self.metric_options[0]!r}, eps={self.metric_options[1]!r}; pass "
                             "those options to simulate(..., log=False, t_start=..., eps=...)")
        else:
            table = self.log_metrics(t_start=t_start, eps=eps)
        if parameters:
            table = pd.concat([self.parameters(), table], axis=1)
        return table

    def log_metrics(self, t_start=None, eps=0.5):
        """The metrics computed from the log by :func:`usvlos.metrics.compute` (the reference
        form of what the loop accumulates)."""
        need = [c for c in METRIC_COLUMNS if c not in self.columns]
        if need:
            raise ValueError(f"metrics need the logged columns {need}")
        table = _metrics.compute(self["t"], self["y_e"], tau_r=self["tau_r"],
                                 n_cmd=(self["n1_cmd"], self["n2_cmd"]),
                                 t_start=t_start, eps=eps, end_time=self.end_time,
                                 kappa=self["kappa"])
        for name in type(self.scenario.vessel).not_applicable():
            if name in table.columns:    # NaN, as the loop's (VesselModel.not_applicable)
                table[name] = np.nan
        return table
