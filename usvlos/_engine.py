"""The compiled simulation loop, made for each (guidance law, vessel model) pair.

The loop below (:data:`_TEMPLATE`) is written once. For each law class and vessel class it
is specialised by plugging in the law's declared functions (``heading``, ``rates``,
``limits``) and the vessel's kernels (``derivatives``, ``actuate``, ``after_step``): a
small module is generated from the template and the declarations, written to the numba
cache folder and imported, so that numba compiles one loop in which the law and the
vessel are inlined (a user's law runs as fast as a built-in one) and caches it on disk
like any other module. The generated file's name is a hash of the template, of the kernel
modules of usvlos and of the source of the module that declares the law and the vessel,
so an edit of any of them makes a new loop; a law declared in ``__main__`` or a notebook is
compiled in each process (it has no module file to hash).

How the loop runs a batch: :data:`BLOCK` runs side by side, step by step. At each step every
run that needs it takes its turn (its guidance update, log row and metrics sample: branchy
scalar code; its loop variables are kept between turns in a row of a small workspace,
:data:`HELD` and :data:`CARRIED`), then one RK4 step advances all of them together: a loop
over the runs at fixed rows of the workspace, without branches or library calls (the 3-DOF
model computes its own cos/sin), which the compiler turns into vector instructions (AVX2 /
AVX-512: 4-8 runs per instruction). A run needs its turn only at its guidance and log steps
(and at once if its state stops being finite): with the default log rate, every other step
at dt = 0.05 s and 10 Hz. A run's numbers do not depend on the other runs of its block.

Nothing here branches on the kind of law or vessel: the layout of the log (:data:`COLUMNS`,
plus the law's states), of the status array (:data:`STATUS`) and of the law's parameter
record all come from declarations.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import re
import sys
from pathlib import Path

import numba
from numba.core import types as _nbtypes
from numba.extending import overload

from usvlos import _jit_cache
from usvlos.guidance.fingerprint import MutableGlobalError, law_fingerprint
from usvlos.guidance.law import (
    LawCompileError,
    check_declaration,
    heading_outputs,
    rate_tuple,
)

__all__ = ["COLUMNS", "STATUS", "LOOP_METRICS", "log_columns", "engine", "resolve",
           "LawCompileError"]

#: the quantities the loop can log, in kernel order (each law adds its states after them)
COLUMNS = ("t", "x", "y", "psi", "u", "v", "r", "n1", "n2", "s", "x_p", "y_p", "y_e", "e_v",
           "gamma_p", "kappa", "psi_d", "chi_d", "U_d", "tau_u", "tau_r", "r_d", "n1_cmd",
           "n2_cmd", "U", "beta_c")
#: the per-run status columns: step at which the path's end was reached (-1: not), step at
#: which the state became non-finite (-1: never), number of log rows written, step at which
#: the law returned a non-finite heading (-1: never)
STATUS = ("end_step", "fail_step", "rows", "law_step", "log_full")
#: the metrics the loop accumulates as a run advances, in the order of its metrics array
#: (those of :data:`usvlos.metrics.METRICS` but the time to complete, which is the status)
LOOP_METRICS = ("iae", "ise", "itae", "mean_abs_ye", "rms_ye", "max_abs_ye", "overshoot",
                "overshoot_approach", "overshoot_exit", "settling_time", "effort_tau_r", "tv_n")

#: runs advanced side by side by the compiled loop (the lanes of its vectorised RK4 step)
BLOCK = 64
#: the inputs the RK4 step holds over a step, one workspace row of ``BLOCK`` lanes each
HELD = ("n1c", "n2c", "cn", "ce", "d0", "d1", "d2", "psi_d")
#: the other variables a run carries from one step to the next: (name, f/i/b for float,
#: int, bool), stored as floats (exact for these ints); the law's states follow them
CARRIED = tuple((v, "f") for v in (
    "tau_u", "tau_r", "r_d", "chi_d", "U_d", "e_v", "sp", "xp", "yp", "gp", "kap", "ye", "U",
    "beta_c", "s_prev", "m_iae", "m_ise", "m_itae", "m_dur", "m_eff", "m_tv", "m_max", "m_t0",
    "m_prev_t", "m_prev_ay", "m_prev_tau", "m_prev_n1", "m_prev_n2", "m_side", "m_far",
    "m_settle", "m_kprev", "m_xside", "m_app", "m_exit")) + (
    ("row", "i"), ("i_prev", "i"), ("m_nwin", "i"), ("m_phase", "i"), ("first", "b"),
    ("m_prev_in", "b"), ("m_beyond", "b"), ("m_pending", "b"))


def log_columns(law_cls):
    """Every column a run of ``law_cls`` can log: :data:`COLUMNS` and the law's states."""
    return COLUMNS + tuple(law_cls.states)


@overload(heading_outputs)
def _heading_outputs_nb(h, y_e):
    if isinstance(h, _nbtypes.Number):
        return lambda h, y_e: (float(h), float(h), y_e)
    if isinstance(h, _nbtypes.BaseTuple) and len(h) == 3:
        return lambda h, y_e: (float(h[0]), float(h[1]), float(h[2]))
    raise numba.core.errors.TypingError(
        f"heading must return a float psi_d or a tuple (psi_d, chi_d, e_v); it returns {h}")


@overload(rate_tuple)
def _rate_tuple_nb(r):
    if isinstance(r, _nbtypes.Number):
        return lambda r: (float(r),)
    if isinstance(r, _nbtypes.BaseTuple):
        return lambda r: r
    raise numba.core.errors.TypingError(f"rates must return a float or a tuple; it returns {r}")


# The loop. Lines '#@NAME' are replaced by generated code, indented as the marker: the
# law's parameters, states, update and log lines, and the LOAD / STORE of the variables a run
# carries from one step to the next (:data:`HELD`, :data:`CARRIED` and the law's states).
_TEMPLATE = '''
@numba.njit(cache=CACHE, error_model="numpy")
def _run_block(i0, nb, vp, controller_params, segments, closed, path_length, back, ahead,
               law_params, speed_mode, speed_params, initial_states, initial_s, current,
               disturbance, noise, dt, nsteps, steps_per_update, log_every, stop_at_end,
               log_index, log, store_log, metric_options, metrics, status):
    """Runs ``i0 .. i0+nb-1`` side by side, step by step: each run's guidance, log and
    metrics in turn (its loop variables kept in a row of ``W``), then one vectorised RK4 step
    of all of them."""
    cp = controller_params
    spg = steps_per_update
    # the lanes, rows of BLOCK: state, RK4 stages, held inputs, finite flag (what the
    # vectorised RK4 reads and writes; rows PITCH apart, so that a lane's rows do not all
    # fall into the same few cache sets); and each run's other loop variables, side by side
    Z = np.zeros(N_ROWS * PITCH)
    W = np.zeros(BLOCK * N_CARRIED)
    CS = np.zeros((BLOCK, N_CONTROLLER_STATE))
    live = np.zeros(BLOCK, dtype=np.bool_)
    s = np.zeros(8)
    vals = np.zeros(N_VALUES)
    tg = dt * spg
    kc = current.shape[1]
    kd = disturbance.shape[1]
    kn = noise.shape[1]
    ncol = log_index.shape[0]
    x_end, y_end = _point_at(segments, closed, path_length, path_length)[:2]
    end_r2 = 4.0 * ahead * ahead
    # metrics, accumulated on the logged samples exactly as usvlos.metrics computes them
    t_lo = metric_options[0]           # start of the window (t_start - 1e-9, or -inf)
    eps = metric_options[1]            # settling band
    for b in range(nb):
        i = i0 + b
        #@LAW_PARAMS
        for j in range(8):
            s[j] = initial_states[i, j]
        s_prev = initial_s[i]
        i_prev = 0
        first = True
        if not math.isnan(s_prev):
            i_prev = _point_at(segments, closed, path_length, s_prev)[4]
            first = False
        #@LAW_INIT
        n1c = 0.0
        n2c = 0.0
        cn = ce = d0 = d1 = d2 = 0.0
        tau_u = 0.0
        tau_r = 0.0
        r_d = 0.0
        psi_d = s[2]
        chi_d = s[2]
        U_d = 0.0
        e_v = 0.0
        sp = xp = yp = gp = kap = ye = 0.0
        U = beta_c = 0.0
        row = 0
        m_iae = m_ise = m_itae = m_dur = m_eff = m_tv = 0.0
        m_max = -np.inf
        m_t0 = 0.0
        m_nwin = 0
        m_prev_t = m_prev_ay = m_prev_tau = m_prev_n1 = m_prev_n2 = 0.0
        m_prev_in = False
        m_side = 0.0
        m_far = 0.0
        m_beyond = False
        m_settle = np.nan
        m_pending = False
        m_kprev = 0.0                  # curvature of the previous sample
        m_phase = 0                    # 0: approach, 1: on a line after an arc, 2: other
        m_xside = 0.0                  # -sign(kappa) of the arc left
        m_app = 0.0
        m_exit = 0.0
        status[i, ST_END] = -1
        status[i, ST_FAIL] = -1
        status[i, ST_LAW] = -1
        status[i, ST_LOG] = 0
        for j in range(8):
            Z[(R_S + j) * PITCH + b] = s[j]
        #@STORE
        live[b] = True
    # counters instead of k // spg, k % spg and k % log_every (integer division is slow)
    g = 0                              # the guidance update step k belongs to
    kg = 0                             # steps since that update
    kl = 0                             # steps since the last log row
    # a run needs its own turn only at its guidance and log steps (and the last one), unless
    # its inputs change every step or the vessel derives state after each step; a run whose
    # state is no longer finite takes its turn at once
    every_step = kc > 1 or HAS_AFTER_STEP
    for k in range(nsteps + 1):
        visit = every_step or kg == 0 or kl == 0 or k == nsteps
        n_live = 0
        for b in range(nb):
            if not live[b]:
                continue
            if not visit and Z[R_bad * PITCH + b] == 0.0:
                n_live += 1
                continue
            i = i0 + b
            cs = CS[b]
            #@LAW_PARAMS
            #@LOAD
            for j in range(8):
                s[j] = Z[(R_S + j) * PITCH + b]
            ended = True
            while True:                # one pass; a 'break' ends the run
                if k > 0:              # the step just taken (the RK4 flagged a non-finite state)
                    if Z[R_bad * PITCH + b] != 0.0:
                        status[i, ST_FAIL] = k
                        break
                    _vessel_after_step(vp, s, psi_d, cn, ce)
                done = False
                if kg == 0:
                    gn = g if g < kn else kn - 1
                    xm = s[0] + noise[i, gn, 0]
                    ym = s[1] + noise[i, gn, 1]
                    psim = s[2] + noise[i, gn, 2]
                    if first:
                        sp, xp, yp, gp, kap, ye, i_prev = _project_global(
                            segments, closed, path_length, xm, ym)
                        first = False
                    else:
                        sp, xp, yp, gp, kap, ye, i_prev = _project_window(
                            segments, closed, path_length, xm, ym, s_prev, i_prev, back, ahead)
                    s_prev = sp
                    if stop_at_end and (not closed) and sp >= path_length:
                        # the end is reached when the tracked projection is there AND the
                        # vessel itself is near the end point (noise alone cannot complete it)
                        dxe = s[0] - x_end
                        dye = s[1] - y_end
                        if dxe * dxe + dye * dye <= end_r2:
                            done = True
                    U = math.hypot(s[3], s[4])
                    beta_c = math.atan2(s[4], s[3]) if U > 1e-9 else 0.0
                    inputs = _Inputs(k * dt, gp, ye, kap, sp, U, beta_c, xm, ym, xp, yp, tg)
                    #@LAW_UPDATE
                    if not math.isfinite(psi_d):
                        status[i, ST_LAW] = k
                        status[i, ST_FAIL] = k
                        break
                    if speed_mode == SPEED_CONSTANT:
                        U_d = speed_params[i, 0]
                    else:
                        chi_err = _ssa1(psim + beta_c - chi_d)
                        if speed_mode == SPEED_LENES:
                            U_d = _lenes_speed_law(ye, chi_err, speed_params[i, 0],
                                                   speed_params[i, 1], speed_params[i, 2],
                                                   speed_params[i, 3])
                        else:
                            U_d = _speed_law(ye, chi_err, speed_params[i, 0], speed_params[i, 1],
                                             speed_params[i, 2], speed_params[i, 3])
                    gi = g if g < kc else kc - 1
                    n1c, n2c, tau_u, tau_r, r_d = _vessel_actuate(
                        vp, cp, cs, s, psi_d, U_d, psim, U * kap, current[i, gi, 0],
                        current[i, gi, 1], tg)
                if (kl == 0 or done) and store_log:
                    vals[C_t] = k * dt
                    for j in range(8):
                        vals[C_x + j] = s[j]
                    vals[C_s] = sp
                    vals[C_x_p] = xp
                    vals[C_y_p] = yp
                    vals[C_y_e] = ye
                    vals[C_e_v] = e_v
                    vals[C_gamma_p] = gp
                    vals[C_kappa] = kap
                    vals[C_psi_d] = psi_d
                    vals[C_chi_d] = chi_d
                    vals[C_U_d] = U_d
                    vals[C_tau_u] = tau_u
                    vals[C_tau_r] = tau_r
                    vals[C_r_d] = r_d
                    vals[C_n1_cmd] = n1c
                    vals[C_n2_cmd] = n2c
                    vals[C_U] = U
                    vals[C_beta_c] = beta_c
                    #@LAW_LOG
                    if row >= log.shape[2]:         # the log is full: stop, the caller reruns
                        status[i, ST_LOG] = 1
                        break
                    for j in range(ncol):
                        log[i, j, row] = vals[log_index[j]]
                if kl == 0 or done:
                    # metrics of this sample
                    t_now = k * dt
                    ay = abs(ye)
                    atau = abs(tau_r)
                    if row == 0:
                        m_side = 1.0 if ye > 0.0 else (-1.0 if ye < 0.0 else 0.0)
                        m_settle = t_now
                        m_kprev = kap
                    elif kap != m_kprev:           # a junction
                        if m_kprev != 0.0 and kap == 0.0:
                            m_phase = 1
                            m_xside = -1.0 if m_kprev > 0.0 else 1.0
                        else:
                            m_phase = 2
                        m_kprev = kap
                    far = -m_side * ye
                    if far > 0.0:
                        m_beyond = True
                        if far > m_far:
                            m_far = far
                        if m_phase == 0 and far > m_app:
                            m_app = far
                    if m_phase == 1 and m_xside * ye > m_exit:
                        m_exit = m_xside * ye
                    if ay >= eps:
                        m_pending = True
                    elif m_pending:
                        m_settle = t_now
                        m_pending = False
                    if t_now >= t_lo:
                        if m_nwin == 0:
                            m_t0 = t_now
                        if ay > m_max:
                            m_max = ay
                        if m_prev_in:
                            h = 0.5 * (t_now - m_prev_t)
                            m_iae += h * (m_prev_ay + ay)
                            m_ise += h * (m_prev_ay * m_prev_ay + ay * ay)
                            m_itae += h * ((m_prev_t - m_t0) * m_prev_ay + (t_now - m_t0) * ay)
                            m_dur += t_now - m_prev_t
                            m_eff += h * (m_prev_tau + atau)
                        m_nwin += 1
                        m_prev_in = True
                    if row > 0 and t_now > t_lo:
                        m_tv += abs(n1c - m_prev_n1) + abs(n2c - m_prev_n2)
                    m_prev_t = t_now
                    m_prev_ay = ay
                    m_prev_tau = atau
                    m_prev_n1 = n1c
                    m_prev_n2 = n2c
                    row += 1
                if done:
                    status[i, ST_END] = k
                    break
                if k == nsteps:
                    break
                # environment at the start of the step, held over the step
                gi = g if g < kc else kc - 1
                if kc > 1 and g + 1 < kc:
                    w = kg / spg
                    cn = (1.0 - w) * current[i, gi, 0] + w * current[i, gi + 1, 0]
                    ce = (1.0 - w) * current[i, gi, 1] + w * current[i, gi + 1, 1]
                else:
                    cn = current[i, gi, 0]
                    ce = current[i, gi, 1]
                gd = g if g < kd else kd - 1
                d0 = disturbance[i, gd, 0]
                d1 = disturbance[i, gd, 1]
                d2 = disturbance[i, gd, 2]
                ended = False
                break
            if ended:
                live[b] = False
                status[i, ST_ROWS] = row
                metrics[i, M_iae] = m_iae
                metrics[i, M_ise] = m_ise
                metrics[i, M_itae] = m_itae
                metrics[i, M_mean_abs_ye] = m_iae / m_dur if m_dur > 0.0 else np.nan
                metrics[i, M_rms_ye] = math.sqrt(m_ise / m_dur) if m_dur > 0.0 else np.nan
                metrics[i, M_max_abs_ye] = m_max if m_nwin > 0 else np.nan
                metrics[i, M_overshoot] = m_far if (m_side != 0.0 and m_beyond) else 0.0
                metrics[i, M_overshoot_approach] = m_app if m_side != 0.0 else 0.0
                metrics[i, M_overshoot_exit] = m_exit
                metrics[i, M_settling_time] = np.nan if m_pending else m_settle
                metrics[i, M_effort_tau_r] = m_eff
                metrics[i, M_tv_n] = m_tv
                for j in range(N_ROWS):        # an idle lane: zeros stay zeros (and finite)
                    Z[j * PITCH + b] = 0.0
            else:
                n_live += 1
                for j in range(8):
                    Z[(R_S + j) * PITCH + b] = s[j]
                #@STORE
        if n_live == 0:
            break
        _rk4_block(vp, Z, nb, dt)
        kg += 1
        if kg == spg:
            kg = 0
            g += 1
        kl += 1
        if kl == log_every:
            kl = 0


@numba.njit(cache=CACHE, nogil=True, error_model="numpy")
def run_serial(vessel_params, controller_params, segments, closed, path_length, back, ahead,
               law_params, speed_mode, speed_params, initial_states, initial_s, current,
               disturbance, noise, dt, nsteps, steps_per_update, log_every, stop_at_end,
               log_index, log, store_log, metric_options, metrics, status):
    """Run every run of a batch, ``BLOCK`` runs side by side at a time (the caller shares
    batches over threads).

    vessel_params : the vessel's ``params()`` as a tuple; controller_params : its controller
        vector
    segments, closed, path_length : the path's segment table, closed flag and length (m)
    back, ahead : the projection's search window behind and ahead, m
    law_params : (N, n_params) the law's parameter matrix (``law.matrix(N)``)
    speed_mode, speed_params : the speed law (constant / paper / Lenes) and its (N, 4) values
    initial_states : (N, 8) ``[x, y, psi, u, v, r, n1, n2]``; initial_s : (N,) arc length to
        start the projection from (NaN: the closest point)
    current, disturbance, noise : (N, K, 2), (N, K, 3), (N, K, 3) tables on the guidance grid
    dt, nsteps, steps_per_update, log_every : the step, the steps, the steps per guidance
        update and per log row
    stop_at_end : stop a run at the end of an open path
    log_index, log, store_log : the log's column indices into the values, the (N, columns,
        rows) log, and whether to write it
    metric_options, metrics : ``[t_start - 1e-9 (or -inf), eps]`` and the (N, LOOP_METRICS)
        output; status : (N, STATUS) output
    """
    n = initial_states.shape[0]
    for i0 in range(0, n, BLOCK):
        _run_block(i0, min(BLOCK, n - i0), vessel_params, controller_params, segments, closed,
                   path_length, back, ahead, law_params, speed_mode, speed_params,
                   initial_states, initial_s, current, disturbance, noise, dt, nsteps,
                   steps_per_update, log_every, stop_at_end, log_index, log, store_log,
                   metric_options, metrics, status)
'''

# The RK4 step of a vessel over the lanes: it depends on the vessel only, so it is made once
# per vessel class (its own module, cached) and shared by the loops of every law.
_RK4_TEMPLATE = '''
@numba.njit(cache=CACHE, error_model="numpy", inline="always")
def _lane_derivatives(vp, Z, src, b):
    """The vessel's derivatives for lane ``b``, from the state rows starting at ``src`` and
    the held inputs of the lane."""
    return _vessel_derivatives(
        vp, Z[(src + 2) * PITCH + b], Z[(src + 3) * PITCH + b], Z[(src + 4) * PITCH + b],
        Z[(src + 5) * PITCH + b], Z[(src + 6) * PITCH + b], Z[(src + 7) * PITCH + b],
        Z[R_n1c * PITCH + b], Z[R_n2c * PITCH + b], Z[R_cn * PITCH + b], Z[R_ce * PITCH + b],
        Z[R_d0 * PITCH + b], Z[R_d1 * PITCH + b], Z[R_d2 * PITCH + b], Z[R_psi_d * PITCH + b])


@numba.njit(cache=CACHE, error_model="numpy")
def _rk4_block(vp, Z, nb, h):
    """One classical Runge-Kutta step of lanes ``0..nb-1`` of the workspace, inputs held.

    Each stage is one loop over the lanes: the lanes are independent and every access is at
    a fixed row of ``Z`` (rows ``PITCH`` apart), so the compiler turns the loop into vector
    instructions, several runs per instruction (``nb <= BLOCK`` must be visible to it).
    """
    h2 = 0.5 * h
    nb = min(nb, BLOCK)                # the bound lets the compiler prove lanes apart
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_S, b)
        for j in range(8):
            Z[(R_A + j) * PITCH + b] = d[j]
            Z[(R_K + j) * PITCH + b] = Z[(R_S + j) * PITCH + b] + h2 * d[j]
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_K, b)
        for j in range(8):
            Z[(R_A + j) * PITCH + b] += 2.0 * d[j]
            Z[(R_K + j) * PITCH + b] = Z[(R_S + j) * PITCH + b] + h2 * d[j]
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_K, b)
        for j in range(8):
            Z[(R_A + j) * PITCH + b] += 2.0 * d[j]
            Z[(R_K + j) * PITCH + b] = Z[(R_S + j) * PITCH + b] + h * d[j]
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_K, b)
        bad = 0.0
        for j in range(8):
            x = Z[(R_S + j) * PITCH + b] + h / 6.0 * (Z[(R_A + j) * PITCH + b] + d[j])
            Z[(R_S + j) * PITCH + b] = x
            bad += 0.0 if math.isfinite(x) else 1.0
        Z[R_bad * PITCH + b] = bad          # the run is visited at once if its state is not finite
'''

_RK4_HEADER = '''# Generated by usvlos._engine: the RK4 step over the lanes for {vessel}; do not edit.
import math

import numba

CACHE = {cache}
{constants}
_vessel_derivatives = _VESSEL.derivatives
'''

_HEADER = '''# Generated by usvlos._engine from its template for {law} on {vessel}; do not edit.
import collections
import math

import numba
import numpy as np

from usvlos.guidance.law import heading_outputs as _heading_outputs
from usvlos.guidance.law import rate_tuple as _rate_tuple
from usvlos.control import N_CONTROLLER_STATE
from usvlos.guidance.kernels import _lenes_speed_law, _speed_law
from usvlos.guidance.law import LawInputs as _Inputs
from usvlos.guidance.speed import SPEED_CONSTANT, SPEED_LENES
from usvlos.paths import _point_at, _project_global, _project_window, _ssa1

CACHE = {cache}
{constants}
_P = collections.namedtuple("_P", {params!r})
_X = collections.namedtuple("_X", {states!r})
# the law's functions are compiled into the loop (and cached with it), not cached on their
# own: their argument types are this module's records
_law_heading = numba.njit(error_model="numpy")(_LAW.heading)
{law_functions}
_rk4_block = _RK4
_vessel_actuate = _ACTUATE
if _VESSEL.after_step is None:
    @numba.njit(inline="always")
    def _vessel_after_step(p, s, psi_d, cn, ce):
        return
else:
    _vessel_after_step = _VESSEL.after_step
'''


def _law_code(cls):
    """The generated lines of the loop for a law: parameters, states, update, log (each
    block unindented; :func:`_source` indents it as its marker)."""
    names = cls.parameter_names()
    switches = set(cls.switches())
    n_states = len(cls.states)
    args = ", ".join(f"law_params[i, {j}] != 0.0" if n in switches else f"law_params[i, {j}]"
                     for j, n in enumerate(names))
    params = [f"p = _P({args})"]
    has_limits = getattr(cls, "limits", None) is not None
    init = []
    if has_limits and n_states:
        init.append("lims = _law_limits(p)")
    for j in range(n_states):
        init += [f"x{j} = 0.0", f"xl{j} = 0.0"]
        init += ([f"lo{j} = lims[{j}][0]", f"hi{j} = lims[{j}][1]"] if has_limits
                 else [f"lo{j} = -np.inf", f"hi{j} = np.inf"])
    state_args = ", ".join(f"x{j}" for j in range(n_states))
    upd = [f"xr = _X({state_args})",
           "psi_d, chi_d, e_v = _heading_outputs(_law_heading(p, xr, inputs), ye)"]
    if n_states:
        upd.append("rr = _rate_tuple(_law_rates(p, xr, inputs))")
    for j in range(n_states):
        upd += [f"xl{j} = x{j}", f"x{j} = min(max(x{j} + tg * rr[{j}], lo{j}), hi{j})"]
    log = [f"vals[{len(COLUMNS) + j}] = xl{j}" for j in range(n_states)]
    funcs = []
    if n_states:
        funcs.append('_law_rates = numba.njit(error_model="numpy")(_LAW.rates)')
        if has_limits:
            funcs.append('_law_limits = numba.njit(error_model="numpy")(_LAW.limits)')
    law_vars = [f"{v}{j}" for j in range(n_states) for v in ("x", "xl", "lo", "hi")]
    carried = CARRIED + tuple((v, "f") for v in law_vars)
    load = [f"{v} = Z[R_{v} * PITCH + b]" for v in HELD]
    store = [f"Z[R_{v} * PITCH + b] = {v}" for v in HELD]
    for j, (v, kind) in enumerate(carried):
        cast = {"f": "{}", "i": "int({})", "b": "({} != 0.0)"}[kind]
        z = f"W[b * N_CARRIED + {j}]"
        load.append(f"{v} = " + cast.format(z))
        store.append({"f": f"{z} = {v}", "i": f"{z} = float({v})",
                      "b": f"{z} = 1.0 if {v} else 0.0"}[kind])
    blocks = dict(LAW_PARAMS=params, LAW_INIT=init, LAW_UPDATE=upd, LAW_LOG=log, LOAD=load,
                  STORE=store)
    return blocks, "\n".join(funcs), len(carried)


def _constants(cls, vessel_cls, n_carried):
    lines = [f"N_VALUES = {len(log_columns(cls))}",
             f"HAS_AFTER_STEP = {vessel_cls.after_step is not None}"]
    lines += [f"C_{c} = {j}" for j, c in enumerate(COLUMNS)]      # C_u and C_U differ
    lines += [f"ST_{name.split('_')[0].upper()} = {j}" for j, name in enumerate(STATUS)]
    lines += [f"M_{name} = {j}" for j, name in enumerate(LOOP_METRICS)]
    lines += _workspace_constants() + [f"N_CARRIED = {n_carried}"]
    return "\n".join(lines)


def _workspace_constants():
    """The rows of the lanes' workspace: state, RK4 stage input, RK4 sum, held inputs, the
    finite flag (rows of BLOCK lanes, PITCH apart)."""
    lines = [f"BLOCK = {BLOCK}", f"PITCH = {BLOCK + 8}", "R_S = 0", "R_K = 8", "R_A = 16"]
    lines += [f"R_{v} = {24 + j}" for j, v in enumerate(HELD)]
    return lines + [f"R_bad = {24 + len(HELD)}", f"N_ROWS = {25 + len(HELD)}"]


def _source(cls, vessel_cls, cache):
    blocks, funcs, n_carried = _law_code(cls)
    lines = []
    for line in _TEMPLATE.splitlines():
        key = line.strip()[2:] if line.strip().startswith("#@") else None
        if key:
            indent = line[:len(line) - len(line.lstrip())]
            lines.extend(indent + code for code in blocks[key])
        else:
            lines.append(line)
    header = _HEADER.format(law=cls.__qualname__, vessel=vessel_cls.__qualname__, cache=cache,
                            constants=_constants(cls, vessel_cls, n_carried), params=cls.parameter_names(),
                            states=tuple(cls.states), law_functions=funcs)
    return header + "\n".join(lines) + "\n"


def _module_file(obj):
    """The source file of the module that defines ``obj``, or None (``__main__``, a notebook)."""
    mod = sys.modules.get(obj.__module__)
    f = getattr(mod, "__file__", None)
    if obj.__module__ == "__main__" or f is None or not Path(f).is_file():
        return None
    return Path(f)


def _check_declaration(cls):
    """The declaration checked where it is first used (usvlos.guidance.law.check_declaration:
    each mistake named in one line, as a LawCompileError)."""
    check_declaration(cls, reserved=RESERVED)


#: names a law's state may not take: the log columns, the status columns, the run index
RESERVED = frozenset(COLUMNS) | frozenset(STATUS) | {"run", "seed"}


_ENGINES = {}


def engine(law_cls, vessel_cls):
    """The compiled loop for a law class and a vessel class (generated and imported once).

    Returns a module whose ``run_serial`` runs a batch, one run after the other, without the
    GIL (so that threads can share a batch over the cores).
    """
    _check_declaration(law_cls)
    # everything the law's compiled code depends on (its code, closure, the globals and the
    # helpers it reads): a changed global or helper makes a new loop, in this process too
    try:
        fp = law_fingerprint(law_cls)
    except MutableGlobalError as e:
        raise LawCompileError(str(e)) from None
    key = (law_cls, vessel_cls, fp)
    mod = _ENGINES.get(key)
    if mod is not None:
        return mod
    files = [_module_file(law_cls), _module_file(vessel_cls)]
    cache = all(f is not None for f in files)
    src = _source(law_cls, vessel_cls, cache)
    h = hashlib.sha256(src.encode())
    h.update(_jit_cache.kernel_hash().encode())
    h.update(fp.encode())
    for f in files:
        if f is not None:
            h.update(f.read_bytes())
    digest = h.hexdigest()[:20]
    name = f"usvlos_engine_{law_cls.__name__.lower()}_{vessel_cls.__name__.lower()}_{digest}"
    mod = _load(name, src, cache, _LAW=law_cls, _VESSEL=vessel_cls,
                _ACTUATE=resolve(vessel_cls.actuation), _RK4=_rk4(vessel_cls)._rk4_block)
    _ENGINES[key] = mod
    return mod


_RK4S = {}


def _rk4(vessel_cls):
    """The module of a vessel class's RK4 step over the lanes (generated and imported once)."""
    mod = _RK4S.get(vessel_cls)
    if mod is not None:
        return mod
    f = _module_file(vessel_cls)
    src = (_RK4_HEADER.format(vessel=vessel_cls.__qualname__, cache=f is not None,
                              constants="\n".join(_workspace_constants()))
           + _RK4_TEMPLATE)
    h = hashlib.sha256(src.encode())
    h.update(_jit_cache.kernel_hash().encode())
    if f is not None:
        h.update(f.read_bytes())
    name = f"usvlos_rk4_{vessel_cls.__name__.lower()}_{h.hexdigest()[:20]}"
    mod = _RK4S[vessel_cls] = _load(name, src, f is not None, _VESSEL=vessel_cls)
    return mod


def _load(name, src, cache, **attrs):
    """Write the generated module ``src`` (into the cache folder if ``cache``) and import it
    with the attributes ``attrs`` set first."""
    path = _write(name, src) if cache else _write_temp(name, src)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    for k, v in attrs.items():
        setattr(mod, k, v)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except Exception:
        sys.modules.pop(name, None)
        raise
    return mod


def _write(name, src):
    """Write the generated module into the cache folder once (an unchanged file keeps its
    time stamp, so numba's on-disk cache of it stays valid). Only a private folder of the
    current user is used (:func:`usvlos._jit_cache.generated_folder`); without one the
    module goes to this process's private temporary folder (compiled, not cached)."""
    folder = _jit_cache.generated_folder()
    if folder is None:
        return _write_temp(name, src)
    try:
        path = folder / f"{name}.py"
        if not (path.is_file() and path.read_text() == src):
            tmp = path.with_suffix(f".tmp{os.getpid()}")
            tmp.write_text(src)
            tmp.replace(path)
        return path
    except OSError:
        return _write_temp(name, src)


def _write_temp(name, src):
    """Write the generated module into this process's private folder (mode 0700, removed
    when the process exits)."""
    path = _jit_cache.private_temp_folder() / f"{name}.py"
    path.write_text(src)
    return path


def resolve(reference):
    """The object named by ``"package.module:attribute"`` (a declared reference)."""
    mod, _, attr = str(reference).partition(":")
    return getattr(importlib.import_module(mod), attr)


def _numba_reason(law_cls, exc):
    """numba's own reason and the user's file and line, from the message of a typing or
    lowering error (numba's first lines only say which compiler pass failed)."""
    text = re.sub(r"\x1b\[[0-9;]*m", "", str(exc))
    lines = [m.strip() for m in text.splitlines()]
    reason = next((m for m in lines if m and not m.startswith(("Failed in ", "During:", "File ",
                                                               "- ", "No implementation"))),
                  None) or next((m for m in lines if m), type(exc).__name__)
    places = re.findall(r"at (\S+\.py) \((\d+)\)", text)
    own = set()
    for fname in ("heading", "rates", "limits"):
        fn = getattr(law_cls, fname, None)
        try:
            own.add(str(Path(inspect.getsourcefile(fn)).resolve()))
        except (TypeError, OSError):
            pass
    mine = [(f, n) for f, n in places if str(Path(f).resolve()) in own]
    other = [(f, n) for f, n in places if "usvlos_engine_" not in f and "usvlos_rk4_" not in f]
    where = (mine or other or [None])[0]
    return reason + (f" ({where[0]}, line {where[1]})" if where else "")


def compile_error(law_cls, exc):
    """A :class:`LawCompileError` that names the law and, last, the reason numba gave with
    the user's file and line (one line)."""
    return LawCompileError(f"{law_cls.name}: its heading/rates could not be compiled into the "
                           "simulation loop (they must be numba-compilable functions of (p, x, "
                           f"g) using math/numpy on floats): {_numba_reason(law_cls, exc)}")
