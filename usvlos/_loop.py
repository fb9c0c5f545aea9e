"""The simulation loop: ordinary source, compiled once per vessel class, a law passed in.

The functions below are plain Python. :func:`bind` compiles them for one vessel class: the
vessel's kernels (``derivatives``, ``actuation``, ``after_step``) are bound as globals, so
that numba inlines them and vectorises the RK4 step over the lanes, and the result is cached
on disk under a name of its own (the class and a hash of its module). The guidance law is
not compiled in: it is a small compiled function of its own (``law_step``, made from the
law's declaration by :mod:`usvlos._engine`), called through its address, so that a new law
compiles only itself. The law's turn comes at the guidance updates, every other step by
default, so the indirect call costs little.

How the loop runs a batch: :data:`BLOCK` runs side by side, step by step. At each step every
run that needs it takes its turn (its guidance update, log row and metrics sample: branchy
scalar code; its loop variables are kept between turns in a row of a small workspace, the
held inputs :data:`HELD` and the carried variables :data:`CARRIED`), then one RK4 step
advances all of them together: a loop over the runs at fixed rows of the workspace, without
branches or library calls (the 3-DOF model computes its own cos/sin), which the compiler
turns into vector instructions. A run needs its turn only at its guidance and log steps (and
at once if its state stops being finite): with the default log rate, every other step at
dt = 0.05 s and 10 Hz. A run's numbers do not depend on the other runs of its block.

The loop looks at a stop flag every :data:`STOP_EVERY` steps: when it is set (Ctrl-C), each
run ends where it is, with its metrics and log so far.

``law_step(params, states, inputs, out)`` reads and writes flat float64 arrays:

params
    the run's row of the law's parameter matrix;
states
    the run's law states, ``4 * n`` floats: the states ``x``, their lower and upper limits,
    and the states before the last update (what the log shows);
inputs
    the :class:`usvlos.guidance.law.LawInputs` fields in order (:data:`N_INPUTS`), then a
    mode: 0.0 a guidance update (``out`` gets ``psi_d, chi_d, e_v``; the states advance by
    Euler over ``dt`` and are kept in their limits), 1.0 the start of a run (the limits are
    written into ``states``);
out
    at least 3 floats.
"""

from __future__ import annotations

import hashlib
import math
import types as _pytypes

import llvmlite.ir as _ir
import numba
import numpy as np
from numba.core import cgutils as _cgutils
from numba.core import types as _nbtypes
from numba.extending import intrinsic

from usvlos.control import N_CONTROLLER_STATE
from usvlos.guidance.kernels import _lenes_speed_law, _speed_law
from usvlos.guidance.speed import SPEED_CONSTANT, SPEED_LENES
from usvlos.paths import _point_at, _project_global, _project_window, _ssa1
from usvlos.vessels import _sincos
from usvlos.waypoints import FOLLOW_PROJECTION, leg_geometry, leg_reached, observer_step

__all__ = ["COLUMNS", "STATUS", "LOOP_METRICS", "HELD", "CARRIED", "BLOCK", "STOP_EVERY",
           "N_INPUTS", "LAW_STEP_SIGNATURE", "PY_STEPS", "bind"]

#: the quantities the loop can log, in kernel order (each law adds its states after them)
COLUMNS = ("t", "x", "y", "psi", "u", "v", "r", "n1", "n2", "s", "x_p", "y_p", "y_e", "e_v",
           "gamma_p", "kappa", "psi_d", "chi_d", "U_d", "tau_u", "tau_r", "r_d", "n1_cmd",
           "n2_cmd", "U", "beta_c", "leg", "psi_ref", "r_ff")
#: the per-run status columns: step at which the path's end was reached (-1: not), step at
#: which the state became non-finite (-1: never), number of log rows written, step at which
#: the law returned a non-finite heading (-1: never), whether the log was full
STATUS = ("end_step", "fail_step", "rows", "law_step", "log_full")
#: the metrics the loop accumulates as a run advances, in the order of its metrics array
#: (those of :data:`usvlos.metrics.METRICS` but the time to complete, which is the status)
LOOP_METRICS = ("iae", "ise", "itae", "mean_abs_ye", "rms_ye", "max_abs_ye", "overshoot",
                "overshoot_approach", "overshoot_exit", "settling_time", "effort_tau_r", "tv_n")
#: runs advanced side by side by the compiled loop (the lanes of its vectorised RK4 step)
BLOCK = 64
#: the loop looks at its stop flag every this many steps
STOP_EVERY = 64
#: the inputs the RK4 step holds over a step, one workspace row of ``BLOCK`` lanes each: the
#: commands, the current (NED), the body force and moment, the desired heading, the NED force
#: (rotated into body axes at each RK4 stage)
HELD = ("n1c", "n2c", "cn", "ce", "d0", "d1", "d2", "psi_d", "e0", "e1")
#: the other variables a run carries from one step to the next, in the order of its row of
#: the carried workspace: (name, f/i/b for float, int, bool), stored as floats (exact for
#: these ints); :func:`_load` and :func:`_store` follow it (a test pins them to it)
CARRIED = tuple((v, "f") for v in (
    "tau_u", "tau_r", "r_d", "chi_d", "U_d", "e_v", "sp", "xp", "yp", "gp", "kap", "ye", "U",
    "beta_c", "s_prev", "m_iae", "m_ise", "m_itae", "m_dur", "m_eff", "m_tv", "m_max", "m_t0",
    "m_prev_t", "m_prev_ay", "m_prev_tau", "m_prev_n1", "m_prev_n2", "m_side", "m_far",
    "m_settle", "m_kprev", "m_xside", "m_app", "m_exit")) + (
    ("row", "i"), ("i_prev", "i"), ("m_nwin", "i"), ("m_phase", "i"), ("first", "b"),
    ("m_prev_in", "b"), ("m_beyond", "b"), ("m_pending", "b"), ("leg", "i"),
    ("leg_used", "i"), ("psi_ref", "f"), ("r_ff", "f"), ("r_obs", "f"))
N_CARRIED = len(CARRIED)
#: the law's inputs (the fields of LawInputs) and the mode that follows them
N_INPUTS = 12
#: the signature of a law's compiled step (a ``numba.cfunc``)
LAW_STEP_SIGNATURE = _nbtypes.void(*(_nbtypes.CPointer(_nbtypes.float64),) * 4)

# the columns of the log values, the status and the metrics
(C_t, C_x, C_y, C_psi, C_u, C_v, C_r, C_n1, C_n2, C_s, C_x_p, C_y_p, C_y_e, C_e_v, C_gamma_p,
 C_kappa, C_psi_d, C_chi_d, C_U_d, C_tau_u, C_tau_r, C_r_d, C_n1_cmd, C_n2_cmd, C_U,
 C_beta_c, C_leg, C_psi_ref, C_r_ff) = range(len(COLUMNS))
N_COLUMNS = len(COLUMNS)
ST_END, ST_FAIL, ST_ROWS, ST_LAW, ST_LOG = range(len(STATUS))
(M_iae, M_ise, M_itae, M_mean_abs_ye, M_rms_ye, M_max_abs_ye, M_overshoot,
 M_overshoot_approach, M_overshoot_exit, M_settling_time, M_effort_tau_r,
 M_tv_n) = range(len(LOOP_METRICS))
# the rows of the lanes' workspace (rows of BLOCK lanes, PITCH apart, so that a lane's rows
# do not all fall into the same few cache sets): state, RK4 stage input, RK4 sum, held
# inputs, the finite flag
PITCH = BLOCK + 8
R_S, R_K, R_A = 0, 8, 16
R_n1c, R_n2c, R_cn, R_ce, R_d0, R_d1, R_d2, R_psi_d, R_e0, R_e1 = range(24, 24 + len(HELD))
R_bad = 24 + len(HELD)
N_ROWS = 25 + len(HELD)


#: the vessel's declared velocity slots and frame (:class:`usvlos.vessels.VesselModel`),
#: bound by :func:`bind` for each vessel class (these values: the built-in models')
I_SURGE, I_SWAY, THROUGH_WATER = 3, 4, False


#: the law steps as plain Python functions, by key, when numba's JIT is disabled
#: (``NUMBA_DISABLE_JIT=1``, to step through a law with a debugger): the loop then runs as
#: Python and calls a law step by its key in this table instead of through an address
PY_STEPS = {}


def _call_law_python(address, params, states, inputs, out):
    """The plain-Python form of :func:`_call_law` (``NUMBA_DISABLE_JIT=1``)."""
    PY_STEPS[address](params, states, inputs, out)


@intrinsic
def _call_law(typingctx, address, params, states, inputs, out):
    """Call the law step at ``address`` (an int64) on the data of four float64 arrays."""
    sig = _nbtypes.void(address, params, states, inputs, out)

    def codegen(context, builder, signature, args):
        ptr = context.get_value_type(_nbtypes.CPointer(_nbtypes.float64))
        fnty = _ir.FunctionType(_ir.VoidType(), [ptr] * 4)
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        data = [_cgutils.create_struct_proxy(t)(context, builder, value=v).data
                for t, v in zip(signature.args[1:], args[1:])]
        builder.call(fn, data)
        return context.get_dummy_value()

    return sig, codegen


if numba.config.DISABLE_JIT:
    _call_law = _call_law_python      # noqa: F811 (the loop runs as Python: no address to call)


# The vessel's kernels, bound by :func:`bind` (these placeholders are never compiled).
def _vessel_derivatives(p, psi, u, v, r, n1, n2, n1c, n2c, cn, ce, d0, d1, d2, psi_d):
    raise NotImplementedError("bound by usvlos._loop.bind")


def _vessel_actuate(p, cp, cs, s, psi_d, U_d, psi_m, r_turn, cn, ce, dt):
    raise NotImplementedError("bound by usvlos._loop.bind")


def _vessel_after_step(p, s, psi_d, cn, ce):
    raise NotImplementedError("bound by usvlos._loop.bind")


HAS_AFTER_STEP = False


def _no_after_step(p, s, psi_d, cn, ce):
    """What a vessel without ``after_step`` does after a step: nothing."""
    return


def _load(W, b):
    """The carried variables of lane ``b`` (in the order of :data:`CARRIED`)."""
    o = b * N_CARRIED
    return (W[o], W[o + 1], W[o + 2], W[o + 3], W[o + 4], W[o + 5], W[o + 6], W[o + 7],
            W[o + 8], W[o + 9], W[o + 10], W[o + 11], W[o + 12], W[o + 13], W[o + 14],
            W[o + 15], W[o + 16], W[o + 17], W[o + 18], W[o + 19], W[o + 20], W[o + 21],
            W[o + 22], W[o + 23], W[o + 24], W[o + 25], W[o + 26], W[o + 27], W[o + 28],
            W[o + 29], W[o + 30], W[o + 31], W[o + 32], W[o + 33], W[o + 34],
            int(W[o + 35]), int(W[o + 36]), int(W[o + 37]), int(W[o + 38]),
            W[o + 39] != 0.0, W[o + 40] != 0.0, W[o + 41] != 0.0, W[o + 42] != 0.0,
            int(W[o + 43]), int(W[o + 44]), W[o + 45], W[o + 46], W[o + 47])


def _store(W, b, tau_u, tau_r, r_d, chi_d, U_d, e_v, sp, xp, yp, gp, kap, ye, U, beta_c,
           s_prev, m_iae, m_ise, m_itae, m_dur, m_eff, m_tv, m_max, m_t0, m_prev_t, m_prev_ay,
           m_prev_tau, m_prev_n1, m_prev_n2, m_side, m_far, m_settle, m_kprev, m_xside, m_app,
           m_exit, row, i_prev, m_nwin, m_phase, first, m_prev_in, m_beyond, m_pending,
           leg, leg_used, psi_ref, r_ff, r_obs):
    """Keep the carried variables of lane ``b`` (in the order of :data:`CARRIED`)."""
    o = b * N_CARRIED
    W[o] = tau_u
    W[o + 1] = tau_r
    W[o + 2] = r_d
    W[o + 3] = chi_d
    W[o + 4] = U_d
    W[o + 5] = e_v
    W[o + 6] = sp
    W[o + 7] = xp
    W[o + 8] = yp
    W[o + 9] = gp
    W[o + 10] = kap
    W[o + 11] = ye
    W[o + 12] = U
    W[o + 13] = beta_c
    W[o + 14] = s_prev
    W[o + 15] = m_iae
    W[o + 16] = m_ise
    W[o + 17] = m_itae
    W[o + 18] = m_dur
    W[o + 19] = m_eff
    W[o + 20] = m_tv
    W[o + 21] = m_max
    W[o + 22] = m_t0
    W[o + 23] = m_prev_t
    W[o + 24] = m_prev_ay
    W[o + 25] = m_prev_tau
    W[o + 26] = m_prev_n1
    W[o + 27] = m_prev_n2
    W[o + 28] = m_side
    W[o + 29] = m_far
    W[o + 30] = m_settle
    W[o + 31] = m_kprev
    W[o + 32] = m_xside
    W[o + 33] = m_app
    W[o + 34] = m_exit
    W[o + 35] = float(row)
    W[o + 36] = float(i_prev)
    W[o + 37] = float(m_nwin)
    W[o + 38] = float(m_phase)
    W[o + 39] = 1.0 if first else 0.0
    W[o + 40] = 1.0 if m_prev_in else 0.0
    W[o + 41] = 1.0 if m_beyond else 0.0
    W[o + 42] = 1.0 if m_pending else 0.0
    W[o + 43] = float(leg)
    W[o + 44] = float(leg_used)
    W[o + 45] = psi_ref
    W[o + 46] = r_ff
    W[o + 47] = r_obs


def _load_held(Z, b):
    """The held inputs of lane ``b`` (in the order of :data:`HELD`)."""
    return (Z[R_n1c * PITCH + b], Z[R_n2c * PITCH + b], Z[R_cn * PITCH + b],
            Z[R_ce * PITCH + b], Z[R_d0 * PITCH + b], Z[R_d1 * PITCH + b],
            Z[R_d2 * PITCH + b], Z[R_psi_d * PITCH + b], Z[R_e0 * PITCH + b],
            Z[R_e1 * PITCH + b])


def _store_held(Z, b, n1c, n2c, cn, ce, d0, d1, d2, psi_d, e0, e1):
    """Keep the held inputs of lane ``b`` (in the order of :data:`HELD`)."""
    Z[R_n1c * PITCH + b] = n1c
    Z[R_n2c * PITCH + b] = n2c
    Z[R_cn * PITCH + b] = cn
    Z[R_ce * PITCH + b] = ce
    Z[R_d0 * PITCH + b] = d0
    Z[R_d1 * PITCH + b] = d1
    Z[R_d2 * PITCH + b] = d2
    Z[R_psi_d * PITCH + b] = psi_d
    Z[R_e0 * PITCH + b] = e0
    Z[R_e1 * PITCH + b] = e1


def _lane_derivatives(vp, Z, src, b, ned):
    """The vessel's derivatives for lane ``b``, from the state rows starting at ``src`` and
    the held inputs of the lane; with ``ned``, the held NED force is rotated into body axes
    with the stage's heading and added to the body force."""
    psi = Z[(src + 2) * PITCH + b]
    d0 = Z[R_d0 * PITCH + b]
    d1 = Z[R_d1 * PITCH + b]
    if ned:
        c, sn = _sincos(psi)
        e0 = Z[R_e0 * PITCH + b]
        e1 = Z[R_e1 * PITCH + b]
        d0 = d0 + (c * e0 + sn * e1)
        d1 = d1 + (c * e1 - sn * e0)
    return _vessel_derivatives(
        vp, psi, Z[(src + 3) * PITCH + b], Z[(src + 4) * PITCH + b],
        Z[(src + 5) * PITCH + b], Z[(src + 6) * PITCH + b], Z[(src + 7) * PITCH + b],
        Z[R_n1c * PITCH + b], Z[R_n2c * PITCH + b], Z[R_cn * PITCH + b], Z[R_ce * PITCH + b],
        d0, d1, Z[R_d2 * PITCH + b], Z[R_psi_d * PITCH + b])


def _rk4_block(vp, Z, nb, h, ned=False):
    """One classical Runge-Kutta step of lanes ``0..nb-1`` of the workspace, inputs held.

    Each stage is one loop over the lanes: the lanes are independent and every access is at
    a fixed row of ``Z`` (rows ``PITCH`` apart), so the compiler turns the loop into vector
    instructions, several runs per instruction (``nb <= BLOCK`` must be visible to it).
    ``ned``: a NED force is held (rows ``R_e0``, ``R_e1``), rotated at each stage.
    """
    h2 = 0.5 * h
    nb = min(nb, BLOCK)                # the bound lets the compiler prove lanes apart
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_S, b, ned)
        for j in range(8):
            Z[(R_A + j) * PITCH + b] = d[j]
            Z[(R_K + j) * PITCH + b] = Z[(R_S + j) * PITCH + b] + h2 * d[j]
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_K, b, ned)
        for j in range(8):
            Z[(R_A + j) * PITCH + b] += 2.0 * d[j]
            Z[(R_K + j) * PITCH + b] = Z[(R_S + j) * PITCH + b] + h2 * d[j]
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_K, b, ned)
        for j in range(8):
            Z[(R_A + j) * PITCH + b] += 2.0 * d[j]
            Z[(R_K + j) * PITCH + b] = Z[(R_S + j) * PITCH + b] + h * d[j]
    for b in range(nb):
        d = _lane_derivatives(vp, Z, R_K, b, ned)
        bad = 0.0
        for j in range(8):
            x = Z[(R_S + j) * PITCH + b] + h / 6.0 * (Z[(R_A + j) * PITCH + b] + d[j])
            Z[(R_S + j) * PITCH + b] = x
            bad += 0.0 if math.isfinite(x) else 1.0
        Z[R_bad * PITCH + b] = bad          # the run is visited at once if its state is not finite


def _run_block(law_step, n_law_states, i0, nb, vp, controller_params, segments, closed,
               path_length, back, ahead, law_params, speed_mode, speed_params, initial_states,
               initial_s, current, disturbance, noise, ned_force, dt, nsteps,
               steps_per_update, log_every, stop_at_end, log_index, log, store_log,
               metric_options, metrics, status, follow_mode, follow_thr, finish_line, obs_kf,
               switches, stop):
    """Runs ``i0 .. i0+nb-1`` side by side, step by step: each run's guidance, log and
    metrics in turn (its loop variables kept in a row of ``W``), then one vectorised RK4 step
    of all of them."""
    cp = controller_params
    spg = steps_per_update
    ns = n_law_states
    # the lanes, rows of BLOCK: state, RK4 stages, held inputs, finite flag (what the
    # vectorised RK4 reads and writes); each run's other loop variables, side by side; its
    # law states (x, lower and upper limits, x before the last update)
    Z = np.zeros(N_ROWS * PITCH)
    W = np.zeros(BLOCK * N_CARRIED)
    LS = np.zeros(BLOCK * 4 * ns)
    CS = np.zeros((BLOCK, N_CONTROLLER_STATE))
    live = np.zeros(BLOCK, dtype=np.bool_)
    s = np.zeros(8)
    vals = np.zeros(N_COLUMNS + ns)
    law_in = np.zeros(N_INPUTS + 1)
    law_out = np.zeros(3)
    tg = dt * spg
    kc = current.shape[1]
    kn = noise.shape[1]
    kd = disturbance.shape[1]
    ke = ned_force.shape[1]            # 0: no NED force (the RK4 step skips its rotation)
    ned = ke > 0
    ncol = log_index.shape[0]
    x_end, y_end = _point_at(segments, closed, path_length, path_length)[:2]
    end_r2 = 4.0 * ahead * ahead
    # metrics, accumulated on the logged samples exactly as usvlos.metrics computes them
    t_lo = metric_options[0]           # start of the window (t_start - 1e-9, or -inf)
    eps = metric_options[1]            # settling band
    legs = follow_mode != FOLLOW_PROJECTION     # followed leg by leg (a Waypoints path)
    n_legs = segments.shape[0]
    for b in range(nb):
        i = i0 + b
        for j in range(8):
            s[j] = initial_states[i, j]
        s_prev = initial_s[i]
        i_prev = 0
        first = True
        if not math.isnan(s_prev):
            i_prev = _point_at(segments, closed, path_length, s_prev)[4]
            first = False
        if ns > 0:                     # the states' limits
            law_in[N_INPUTS] = 1.0
            _call_law(law_step, law_params[i], LS[b * 4 * ns:(b + 1) * 4 * ns], law_in,
                      law_out)
        n1c = 0.0
        n2c = 0.0
        cn = ce = d0 = d1 = d2 = e0 = e1 = 0.0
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
        leg = i_prev                   # the leg followed (waypoint mode)
        leg_used = i_prev              # the leg of the last update's inputs (what is logged)
        psi_ref = psi_d                # the law's command (before the observer)
        r_ff = 0.0                     # the autopilot's turn feed-forward
        r_obs = 0.0                    # the observer's rate
        if legs:
            for j in range(switches.shape[1]):
                switches[i, j] = -1
        status[i, ST_END] = -1
        status[i, ST_FAIL] = -1
        status[i, ST_LAW] = -1
        status[i, ST_LOG] = 0
        for j in range(8):
            Z[(R_S + j) * PITCH + b] = s[j]
        _store_held(Z, b, n1c, n2c, cn, ce, d0, d1, d2, psi_d, e0, e1)
        _store(W, b, tau_u, tau_r, r_d, chi_d, U_d, e_v, sp, xp, yp, gp, kap, ye, U, beta_c,
               s_prev, m_iae, m_ise, m_itae, m_dur, m_eff, m_tv, m_max, m_t0, m_prev_t,
               m_prev_ay, m_prev_tau, m_prev_n1, m_prev_n2, m_side, m_far, m_settle, m_kprev,
               m_xside, m_app, m_exit, row, i_prev, m_nwin, m_phase, first, m_prev_in,
               m_beyond, m_pending, leg, leg_used, psi_ref, r_ff, r_obs)
        live[b] = True
    law_in[N_INPUTS] = 0.0
    # counters instead of k // spg, k % spg and k % log_every (integer division is slow)
    g = 0                              # the guidance update step k belongs to
    kg = 0                             # steps since that update
    kl = 0                             # steps since the last log row
    # a run needs its own turn only at its guidance and log steps (and the last one), unless
    # its inputs change every step or the vessel derives state after each step; a run whose
    # state is no longer finite takes its turn at once
    every_step = kc > 1 or HAS_AFTER_STEP
    halt = False
    for k in range(nsteps + 1):
        if k % STOP_EVERY == 0 and stop[0] != 0:
            halt = True                # stopped (Ctrl-C): every run ends here
            stop[1] = 1
        visit = every_step or kg == 0 or kl == 0 or k == nsteps or halt
        n_live = 0
        for b in range(nb):
            if not live[b]:
                continue
            if not visit and Z[R_bad * PITCH + b] == 0.0:
                n_live += 1
                continue
            i = i0 + b
            cs = CS[b]
            lane_states = LS[b * 4 * ns:(b + 1) * 4 * ns]
            n1c, n2c, cn, ce, d0, d1, d2, psi_d, e0, e1 = _load_held(Z, b)
            (tau_u, tau_r, r_d, chi_d, U_d, e_v, sp, xp, yp, gp, kap, ye, U, beta_c, s_prev,
             m_iae, m_ise, m_itae, m_dur, m_eff, m_tv, m_max, m_t0, m_prev_t, m_prev_ay,
             m_prev_tau, m_prev_n1, m_prev_n2, m_side, m_far, m_settle, m_kprev, m_xside,
             m_app, m_exit, row, i_prev, m_nwin, m_phase, first, m_prev_in, m_beyond,
             m_pending, leg, leg_used, psi_ref, r_ff, r_obs) = _load(W, b)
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
                    if legs:
                        # the active leg's inputs; its end reached: the next leg from the
                        # next update on (the last waypoint reached: the run's end)
                        gp, xe, ye, dl, sp, xp, yp = leg_geometry(segments, leg, xm, ym)
                        kap = 0.0
                        leg_used = leg
                        thr = follow_thr[i, leg + 1] if leg < n_legs else 0.0
                        if leg_reached(follow_mode, thr, finish_line, segments, leg, xm, ym,
                                       xe, dl):
                            leg += 1
                            switches[i, leg] = k
                            if leg == n_legs and stop_at_end:
                                done = True
                    elif first:
                        sp, xp, yp, gp, kap, ye, i_prev = _project_global(
                            segments, closed, path_length, xm, ym)
                        leg_used = i_prev
                        first = False
                    else:
                        sp, xp, yp, gp, kap, ye, i_prev = _project_window(
                            segments, closed, path_length, xm, ym, s_prev, i_prev, back, ahead)
                        leg_used = i_prev
                    s_prev = sp
                    if stop_at_end and (not legs) and (not closed) and sp >= path_length:
                        # the end is reached when the tracked projection is there AND the
                        # vessel itself is near the end point (noise alone cannot complete it)
                        dxe = s[0] - x_end
                        dye = s[1] - y_end
                        if dxe * dxe + dye * dye <= end_r2:
                            done = True
                    # the speed and crab angle over ground, from the vessel's declared
                    # velocity slots (VesselModel.VELOCITY, bound as I_SURGE, I_SWAY)
                    ug = s[I_SURGE]
                    vg = s[I_SWAY]
                    if THROUGH_WATER:  # VELOCITY_FRAME = "water": add the current now
                        gw = g if g < kc else kc - 1
                        cpsi = math.cos(s[2])
                        spsi = math.sin(s[2])
                        ug += current[i, gw, 0] * cpsi + current[i, gw, 1] * spsi
                        vg += current[i, gw, 1] * cpsi - current[i, gw, 0] * spsi
                    U = math.hypot(ug, vg)
                    beta_c = math.atan2(vg, ug) if U > 1e-9 else 0.0
                    # the law's turn: its inputs (the fields of LawInputs), its step
                    law_in[0] = k * dt
                    law_in[1] = gp
                    law_in[2] = ye
                    law_in[3] = kap
                    law_in[4] = sp
                    law_in[5] = U
                    law_in[6] = beta_c
                    law_in[7] = xm
                    law_in[8] = ym
                    law_in[9] = xp
                    law_in[10] = yp
                    law_in[11] = tg
                    _call_law(law_step, law_params[i], lane_states, law_in, law_out)
                    psi_ref = law_out[0]
                    chi_d = law_out[1]
                    e_v = law_out[2]
                    if obs_kf[i] > 0.0:        # the LOS observer between law and autopilot
                        psi_d, r_obs = observer_step(psi_d, r_obs, psi_ref, tg, obs_kf[i])
                        r_ff = r_obs
                    else:
                        psi_d = psi_ref
                        r_ff = U * kap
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
                        vp, cp, cs, s, psi_d, U_d, psim, r_ff, current[i, gi, 0],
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
                    vals[C_leg] = leg_used
                    vals[C_psi_ref] = psi_ref
                    vals[C_r_ff] = r_ff
                    for j in range(ns):
                        vals[N_COLUMNS + j] = lane_states[3 * ns + j]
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
                if k == nsteps or halt:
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
                if ned:
                    ge = g if g < ke else ke - 1
                    e0 = ned_force[i, ge, 0]
                    e1 = ned_force[i, ge, 1]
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
                _store_held(Z, b, n1c, n2c, cn, ce, d0, d1, d2, psi_d, e0, e1)
                _store(W, b, tau_u, tau_r, r_d, chi_d, U_d, e_v, sp, xp, yp, gp, kap, ye, U,
                       beta_c, s_prev, m_iae, m_ise, m_itae, m_dur, m_eff, m_tv, m_max, m_t0,
                       m_prev_t, m_prev_ay, m_prev_tau, m_prev_n1, m_prev_n2, m_side, m_far,
                       m_settle, m_kprev, m_xside, m_app, m_exit, row, i_prev, m_nwin,
                       m_phase, first, m_prev_in, m_beyond, m_pending, leg, leg_used,
                       psi_ref, r_ff, r_obs)
        if n_live == 0:
            break
        _rk4_block(vp, Z, nb, dt, ned)
        kg += 1
        if kg == spg:
            kg = 0
            g += 1
        kl += 1
        if kl == log_every:
            kl = 0


def run_serial(law_step, n_law_states, vessel_params, controller_params, segments, closed,
               path_length, back, ahead, law_params, speed_mode, speed_params, initial_states,
               initial_s, current, disturbance, noise, ned_force, dt, nsteps, steps_per_update,
               log_every, stop_at_end, log_index, log, store_log, metric_options, metrics,
               status, follow_mode, follow_thr, finish_line, obs_kf, switches, stop):
    """Run every run of a batch, ``BLOCK`` runs side by side at a time (the caller shares
    batches over threads).

    law_step, n_law_states : the address of the law's compiled step (see the module
        docstring) and the number of its states
    vessel_params : the vessel's ``params()`` as a tuple; controller_params : its controller
        vector
    segments, closed, path_length : the path's segment table, closed flag and length (m)
    back, ahead : the projection's search window behind and ahead, m
    law_params : (N, n_params) the law's parameter matrix (``law.matrix(N)``), C-contiguous
    speed_mode, speed_params : the speed law (constant / paper / Lenes) and its (N, 4) values
    initial_states : (N, 8) ``[x, y, psi, u, v, r, n1, n2]``; initial_s : (N,) arc length to
        start the projection from (NaN: the closest point)
    current, disturbance, noise : (N, K, 2), (N, K, 3), (N, K, 3) tables on the guidance grid
    ned_force : (N, K, 2) force in NED (north, east; N) on the guidance grid, rotated into
        body axes at each RK4 stage; ``K = 0``: none
    dt, nsteps, steps_per_update, log_every : the step, the steps, the steps per guidance
        update and per log row
    stop_at_end : stop a run at the end of an open path
    log_index, log, store_log : the log's column indices into the values, the (N, columns,
        rows) log, and whether to write it
    metric_options, metrics : ``[t_start - 1e-9 (or -inf), eps]`` and the (N, LOOP_METRICS)
        output; status : (N, STATUS) output
    follow_mode, follow_thr, finish_line : how the path is followed
        (:data:`usvlos.waypoints.FOLLOW_PROJECTION`: by projection; else leg by leg by the
        rule of that mode), the (N, waypoints) thresholds of the rule and its finish-line flag
    obs_kf : (N,) the LOS observer's gain (0: no observer)
    switches : (N, waypoints) int64 output: the step of the guidance update at which each
        leg was switched to (-1: never, and the leg a run starts on), in waypoint mode
    stop : int64 ``[asked, done]``: the loop ends every run when ``stop[0]`` is set (it is
        read every :data:`STOP_EVERY` steps) and then sets ``stop[1]``
    """
    n = initial_states.shape[0]
    for i0 in range(0, n, BLOCK):
        if stop[0] != 0:               # stopped: the runs not begun keep their status
            stop[1] = 1
            break
        _run_block(law_step, n_law_states, i0, min(BLOCK, n - i0), vessel_params,
                   controller_params, segments, closed, path_length, back, ahead, law_params,
                   speed_mode, speed_params, initial_states, initial_s, current, disturbance,
                   noise, ned_force, dt, nsteps, steps_per_update, log_every, stop_at_end,
                   log_index, log, store_log, metric_options, metrics, status, follow_mode,
                   follow_thr, finish_line, obs_kf, switches, stop)


# what bind compiles, with numba's options, in the order of the calls
_OPTIONS = dict(error_model="numpy")
_BOUND = (("_load", {}), ("_store", {}), ("_load_held", {}), ("_store_held", {}),
          ("_lane_derivatives", dict(inline="always")), ("_rk4_block", {}),
          ("_run_block", {}), ("run_serial", dict(nogil=True)))


def bind(vessel_cls, actuate, tag, cache):
    """The loop compiled for a vessel class: a namespace whose ``run_serial`` runs a batch.

    ``actuate`` is the vessel's actuation kernel; ``tag`` a short name for the compiled
    functions' cache entries (it must change when the vessel's kernels change); ``cache``
    whether to cache them on disk.
    """
    after = getattr(vessel_cls, "after_step", None)
    ns = dict(globals())
    ns.update(_vessel_derivatives=vessel_cls.derivatives, _vessel_actuate=actuate,
              _vessel_after_step=(numba.njit(inline="always")(_no_after_step) if after is None
                                  else after),
              HAS_AFTER_STEP=after is not None,
              I_SURGE=vessel_cls.STATES.index(vessel_cls.VELOCITY[0]),
              I_SWAY=vessel_cls.STATES.index(vessel_cls.VELOCITY[1]),
              THROUGH_WATER=vessel_cls.VELOCITY_FRAME == "water")
    out = _pytypes.SimpleNamespace()
    for name, opts in _BOUND:
        fn = globals()[name]
        copy = _pytypes.FunctionType(fn.__code__, ns, name, fn.__defaults__, fn.__closure__)
        copy.__qualname__ = f"{name}__{tag}"
        copy.__doc__ = fn.__doc__
        disp = numba.njit(cache=cache, **_OPTIONS, **opts)(copy)
        ns[name] = disp
        setattr(out, name, disp)
    return out


def source_hash():
    """Short hash of this module's source (the compiled loops' cache follows it)."""
    with open(__file__, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:12]
