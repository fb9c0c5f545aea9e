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

import math
from dataclasses import dataclass, field

import numba
import numpy as np
import pandas as pd

from usvlos import metrics as _metrics
from usvlos._validate import as_batch
from usvlos.control import (N_CONTROLLER_PARAMS, N_CONTROLLER_STATE, _controller_step,
                            default_controller)
from usvlos.environment import Current, Disturbance, SensorNoise
from usvlos.guidance.laws import GuidanceLaw
from usvlos.guidance.speed import SPEED_CONSTANT, SPEED_LENES, SpeedLaw
from usvlos.guidance.step import N_LAW_STATE, _law_step
from usvlos.guidance.kernels import _lenes_speed_law, _speed_law
from usvlos.scenario import INITIAL_KEYS as _INITIAL_KEYS
from usvlos.scenario import Scenario
from usvlos.paths import _point_at, _project_global, _project_window
from usvlos.vessels import (KIND_KINEMATIC, P_KIND, P_TPSI, P_YP, Vessel3DOF,
                            _f3dof, _fkinematic, _kinematic_outputs)

__all__ = ["simulate", "Scenario", "Result", "SimulationError", "COLUMNS", "METRIC_COLUMNS"]

#: every quantity the loop can log, in kernel order
COLUMNS = ("t", "x", "y", "psi", "u", "v", "r", "n1", "n2", "s", "x_p", "y_p", "y_e", "e_v",
           "gamma_p", "kappa", "psi_d", "chi_d", "U_d", "tau_u", "tau_r", "r_d", "n1_cmd",
           "n2_cmd", "beta_hat", "y_int")
_COL = {c: j for j, c in enumerate(COLUMNS)}
#: the columns the metrics need (what a sweep logs)
METRIC_COLUMNS = ("t", "s", "y_e", "tau_r", "n1_cmd", "n2_cmd")
# status columns
_ST_END, _ST_FAIL, _ST_ROWS = 0, 1, 2


class SimulationError(RuntimeError):
    """A run's state became non-finite. ``.result`` holds everything computed so far."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


# ----------------------------------------------------------------------------------------
# The kernel

@numba.njit(cache=True, error_model="numpy")
def _rk4(vp, s, n1c, n2c, cn, ce, d0, d1, d2, psi_d, h):
    """One classical Runge-Kutta step of the vessel state ``s`` (in place), inputs held."""
    if vp[P_KIND] == KIND_KINEMATIC:
        x, y, psi = s[0], s[1], s[2]
        u1, u2 = s[6], s[7]
        a = _fkinematic(vp, psi, u1, u2, psi_d, cn, ce)
        b = _fkinematic(vp, psi + 0.5 * h * a[2], u1, u2, psi_d, cn, ce)
        c = _fkinematic(vp, psi + 0.5 * h * b[2], u1, u2, psi_d, cn, ce)
        d = _fkinematic(vp, psi + h * c[2], u1, u2, psi_d, cn, ce)
        s[0] = x + h / 6.0 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0])
        s[1] = y + h / 6.0 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1])
        s[2] = psi + h / 6.0 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2])
        return
    psi, u, v, r, n1, n2 = s[2], s[3], s[4], s[5], s[6], s[7]
    h2 = 0.5 * h
    a = _f3dof(vp, psi, u, v, r, n1, n2, n1c, n2c, cn, ce, d0, d1, d2)
    b = _f3dof(vp, psi + h2 * a[2], u + h2 * a[3], v + h2 * a[4], r + h2 * a[5],
               n1 + h2 * a[6], n2 + h2 * a[7], n1c, n2c, cn, ce, d0, d1, d2)
    c = _f3dof(vp, psi + h2 * b[2], u + h2 * b[3], v + h2 * b[4], r + h2 * b[5],
               n1 + h2 * b[6], n2 + h2 * b[7], n1c, n2c, cn, ce, d0, d1, d2)
    d = _f3dof(vp, psi + h * c[2], u + h * c[3], v + h * c[4], r + h * c[5],
               n1 + h * c[6], n2 + h * c[7], n1c, n2c, cn, ce, d0, d1, d2)
    for j in range(8):
        s[j] += h / 6.0 * (a[j] + 2.0 * b[j] + 2.0 * c[j] + d[j])


@numba.njit(cache=True, error_model="numpy")
def _run_one(i, vp, cp, seg, closed, plen, back, ahead, law, LP, smode, SP, X0, S0,
             cur, dist, noise, dt, nsteps, spg, log_every, stop_at_end, cols, LOG, status):
    s = X0[i].copy()
    st = np.zeros(N_LAW_STATE)
    cs = np.zeros(N_CONTROLLER_STATE)
    vals = np.zeros(26)
    p = LP[i]
    kinematic = vp[P_KIND] == KIND_KINEMATIC
    perfect = kinematic and vp[P_TPSI] <= 0.0
    half_a = vp[P_YP]
    tg = dt * spg
    kc = cur.shape[1]
    kd = dist.shape[1]
    kn = noise.shape[1]
    ncol = cols.shape[0]
    s_prev = S0[i]
    i_prev = 0
    first = True
    if not math.isnan(s_prev):
        i_prev = _point_at(seg, closed, plen, s_prev)[4]
        first = False
    n1c = 0.0
    n2c = 0.0
    tau_u = 0.0
    tau_r = 0.0
    r_d = 0.0
    psi_d = s[2]
    chi_d = s[2]
    U_d = 0.0
    e_v = 0.0
    st0 = st1 = 0.0
    sp = xp = yp = gp = kap = ye = 0.0
    row = 0
    status[i, _ST_END] = -1
    status[i, _ST_FAIL] = -1
    for k in range(nsteps + 1):
        done = False
        if k % spg == 0:
            g = k // spg
            gn = g if g < kn else kn - 1
            xm = s[0] + noise[i, gn, 0]
            ym = s[1] + noise[i, gn, 1]
            psim = s[2] + noise[i, gn, 2]
            if first:
                sp, xp, yp, gp, kap, ye, i_prev = _project_global(seg, closed, plen, xm, ym)
                first = False
            else:
                sp, xp, yp, gp, kap, ye, i_prev = _project_window(
                    seg, closed, plen, xm, ym, s_prev, i_prev, back, ahead)
            s_prev = sp
            if stop_at_end and (not closed) and sp >= plen:
                done = True
            U = math.hypot(s[3], s[4])
            beta_c = math.atan2(s[4], s[3]) if U > 1e-9 else 0.0
            st0 = st[0]                      # the law state used at this update (logged)
            st1 = st[1]
            psi_d, chi_d, e_v = _law_step(law, p, st, gp, kap, ye, U, beta_c, xm, ym, xp, yp, tg)
            if smode == SPEED_CONSTANT:
                U_d = SP[i, 0]
            else:
                chi_err = psim + beta_c - chi_d
                chi_err = (chi_err + math.pi) % (2.0 * math.pi) - math.pi
                if smode == SPEED_LENES:
                    U_d = _lenes_speed_law(ye, chi_err, SP[i, 0], SP[i, 1], SP[i, 2], SP[i, 3])
                else:
                    U_d = _speed_law(ye, chi_err, SP[i, 0], SP[i, 1], SP[i, 2], SP[i, 3])
            if kinematic:
                if perfect:
                    s[2] = psi_d
                    r_d = 0.0
                else:
                    r_d = s[5]
                n1c = U_d + half_a * r_d
                n2c = U_d - half_a * r_d
                s[6] = n1c
                s[7] = n2c
                gi = g if g < kc else kc - 1
                _kinematic_outputs(vp, s, psi_d, cur[i, gi, 0], cur[i, gi, 1])
            else:
                n1c, n2c, tau_u, tau_r, r_d = _controller_step(cp, vp, cs, psi_d, U_d, psim,
                                                               s[5], s[3], U * kap, tg)
        if k % log_every == 0 or done:
            vals[0] = k * dt
            for j in range(8):
                vals[1 + j] = s[j]
            vals[9] = sp
            vals[10] = xp
            vals[11] = yp
            vals[12] = ye
            vals[13] = e_v
            vals[14] = gp
            vals[15] = kap
            vals[16] = psi_d
            vals[17] = chi_d
            vals[18] = U_d
            vals[19] = tau_u
            vals[20] = tau_r
            vals[21] = r_d
            vals[22] = n1c
            vals[23] = n2c
            vals[24] = st0
            vals[25] = st1
            if row < LOG.shape[2]:
                for j in range(ncol):
                    LOG[i, j, row] = vals[cols[j]]
                row += 1
        if done:
            status[i, _ST_END] = k
            break
        if k == nsteps:
            break
        # environment at the start of the step, held over the step
        g = k // spg
        gi = g if g < kc else kc - 1
        if kc > 1 and g + 1 < kc:
            w = (k - g * spg) / spg
            cn = (1.0 - w) * cur[i, gi, 0] + w * cur[i, gi + 1, 0]
            ce = (1.0 - w) * cur[i, gi, 1] + w * cur[i, gi + 1, 1]
        else:
            cn = cur[i, gi, 0]
            ce = cur[i, gi, 1]
        gd = g if g < kd else kd - 1
        _rk4(vp, s, n1c, n2c, cn, ce, dist[i, gd, 0], dist[i, gd, 1], dist[i, gd, 2], psi_d, dt)
        finite = True
        for j in range(8):
            if not math.isfinite(s[j]):
                finite = False
        if not finite:
            status[i, _ST_FAIL] = k + 1
            break
        if kinematic:
            _kinematic_outputs(vp, s, psi_d, cn, ce)
    status[i, _ST_ROWS] = row


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _run_batch(vp, cp, seg, closed, plen, back, ahead, law, LP, smode, SP, X0, S0, cur, dist,
               noise, dt, nsteps, spg, log_every, stop_at_end, cols, LOG, status):
    for i in numba.prange(X0.shape[0]):
        _run_one(i, vp, cp, seg, closed, plen, back, ahead, law, LP, smode, SP, X0, S0, cur,
                 dist, noise, dt, nsteps, spg, log_every, stop_at_end, cols, LOG, status)


@numba.njit(cache=True, error_model="numpy")
def _run_serial(vp, cp, seg, closed, plen, back, ahead, law, LP, smode, SP, X0, S0, cur, dist,
                noise, dt, nsteps, spg, log_every, stop_at_end, cols, LOG, status):
    for i in range(X0.shape[0]):
        _run_one(i, vp, cp, seg, closed, plen, back, ahead, law, LP, smode, SP, X0, S0, cur,
                 dist, noise, dt, nsteps, spg, log_every, stop_at_end, cols, LOG, status)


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


def _log_columns(columns):
    if columns is None:
        return COLUMNS
    cols = ["t"] + [c for c in columns if c != "t"]
    bad = [c for c in cols if c not in _COL]
    if bad:
        raise ValueError(f"columns={bad} are not logged quantities; choose from {list(COLUMNS)}")
    return tuple(dict.fromkeys(cols))


def _initial_states(scenario, n):
    X0 = np.zeros((n, 8))
    for j, key in enumerate(_INITIAL_KEYS[:8]):
        X0[:, j] = as_batch(f"initial[{key!r}]", scenario.initial.get(key, 0.0), n)
    if isinstance(scenario.vessel, Vessel3DOF):
        v = scenario.vessel
        for j, key in ((6, "n1"), (7, "n2")):
            bad = (X0[:, j] > v.n_max) | (X0[:, j] < v.n_min)
            if np.any(bad):
                raise ValueError(f"initial[{key!r}]={X0[bad, j][0]!r} must lie in the shaft "
                                 f"speed range [{v.n_min:.2f}, {v.n_max:.2f}] rad/s")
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
    cols = _log_columns(columns)
    col_idx = np.array([_COL[c] for c in cols], dtype=np.int64)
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
    vp = vessel.params()
    if isinstance(vessel, Vessel3DOF):
        cp = (scenario.controller or default_controller(vessel)).params()
    else:
        cp = np.zeros(N_CONTROLLER_PARAMS)
    path = scenario.path
    nrows = nsteps // log_every + 2          # + the row of a run that ends between log rows
    LOG = np.full((n, len(cols), nrows), np.nan)
    status = np.zeros((n, 3), dtype=np.int64)
    back, ahead = (float(x) for x in scenario.search_window)
    run = _run_batch if (parallel if parallel is not None else n > 1) else _run_serial
    run(vp, cp, path.segments, bool(path.closed), float(path.length), back, ahead,
        law.law_id, law.matrix(n), smode, SP, X0, S0, cur, dist, noise, float(scenario.dt),
        nsteps, spg, log_every, bool(scenario.stop_at_end), col_idx, LOG, status)
    used = int(status[:, _ST_ROWS].max()) if n else 0
    res = Result(scenario=scenario, law=law, columns=cols, log=LOG[:, :, :used], status=status)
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
    status : ndarray, shape (N, 3)
        Step at which the path end was reached (-1: not), step of failure (-1: none), number
        of rows logged.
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
        for j, name in enumerate(self.law._columns):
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
