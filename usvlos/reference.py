"""The plain-Python reference simulator: the equations of one run, one step at a time.

This is the slow, readable twin of the compiled loop (``usvlos._loop``): the Otter's
3-DOF model (``docs/theory.md`` section 2: Fossen's surge-sway-yaw equations with relative
velocities, cross-flow drag summed strip by strip), the closest-point projection onto the
path's segment rows (lines and arcs), the VFALOS law (paper eqs. 13-15: the vector-field
error ``e_v``, the heading ``psi_d = gamma_p - beta_hat - atan(e_v / Delta)`` and the
adaptation of ``beta_hat``), the heading/speed autopilot and the thrust allocation of
:mod:`usvlos.control`, and the classical RK4 step with the inputs held over a step. Only the
``math`` module is used inside a step, no numpy and no numba, so that every line can be read
next to the equations and stepped through with a debugger.

It is a reference, not a second simulator: it covers the case the tests and the benchmark
compare (a 3-DOF vessel with the default autopilot, VFALOS, a constant current, no
disturbance force and no sensor noise, the global projection; ``kd_r`` and ``turn_ff`` of the
controller must be 0) and refuses the others. The compiled loop gives the same cross-track
error to about 1e-9 m over a 300 s run (``tests/test_reference_simulator.py``), and
``benchmarks/bench_simulate.py`` times it as the per-step Python baseline.

:func:`rk4_replay` replays a vessel's own ``derivatives`` kernel in plain Python (its
``py_func``) over logged steps; :func:`usvlos.testing.check_vessel` uses it on any vessel.
"""

from __future__ import annotations

import math

import numpy as np

from usvlos.paths import ARC, CX, CY, G0, KAPPA, KIND, LAM, LEN, RAD, S0, TH0, X0, X1, Y0, Y1

__all__ = ["derivatives_3dof", "project_rows", "simulate_reference", "rk4_step", "rk4_replay"]


def _thrust(n, k_pos, k_neg):
    """Propeller thrust ``k n |n|`` (``k_pos`` ahead, ``k_neg`` astern), N."""
    return k_pos * n * n if n > 0 else -k_neg * n * n


def derivatives_3dof(vessel, state, n1_cmd, n2_cmd, current_n, current_e):
    """``d/dt [x, y, psi, u, v, r, n1, n2]`` of a :class:`usvlos.vessels.Vessel3DOF`.

    ``M nu_r' + C(nu_r) nu_r + D(nu_r) nu_r = tau`` with ``nu_r = nu - nu_c`` (the current
    ``nu_c`` in body axes, constant in NED), ``tau_u = T1 + T2``, ``tau_r = (a/2)(T1 - T2)``,
    the cross-flow drag summed strip by strip and the shaft speeds following their commands
    with the lag ``T_n``.

    Parameters
    ----------
    vessel : usvlos.vessels.Vessel3DOF
        The model (its fields are read directly).
    state : sequence of 8 floats
        ``[x, y, psi, u, v, r, n1, n2]`` (m, m, rad, m/s, m/s, rad/s, rad/s, rad/s).
    n1_cmd, n2_cmd : float
        Commanded shaft speeds, port and starboard, rad/s.
    current_n, current_e : float
        The current's velocity in NED, m/s.

    Returns
    -------
    list of 8 floats

    Examples
    --------
    >>> import usvlos as ul
    >>> d = derivatives_3dof(ul.vessels.Otter(), [0, 0, 0, 1.829, 0, 0, 80, 80], 80, 80, 0, 0)
    >>> print(f"{d[3]:+.4f} m/s^2")  # near steady: thrust balances linear surge damping
    -0.0003 m/s^2
    """
    o = vessel
    Mi = np.linalg.inv(o.M)
    m11i, m22i, m23i, m33i = float(Mi[0, 0]), float(Mi[1, 1]), float(Mi[1, 2]), float(Mi[2, 2])
    return _derivatives(o, m11i, m22i, m23i, m33i, state, n1_cmd, n2_cmd, current_n, current_e)


def _derivatives(o, m11i, m22i, m23i, m33i, st, n1c, n2c, cn, ce):
    x, y, psi, u, v, r, n1, n2 = st
    c, s = math.cos(psi), math.sin(psi)
    uc, vc = cn * c + ce * s, -cn * s + ce * c            # the current in body axes
    ur, vr = u - uc, v - vc                               # velocities through the water
    T1, T2 = _thrust(n1, o.k_pos, o.k_neg), _thrust(n2, o.k_pos, o.k_neg)
    M = o.mass_matrix
    m11, m22, m23 = M[0][0], M[1][1], M[1][2]
    cx = -(m22 * vr + m23 * r) * r                        # C(nu_r) nu_r (with the Munk moment)
    cy = m11 * ur * r
    cr = (m22 - m11) * ur * vr + m23 * ur * r
    Y = N = 0.0                                           # cross-flow drag, strip by strip
    L, n = o.length, o.n_strips
    dx = L / n
    cf = 0.5 * o.rho * o.draft * o.cd * dx
    for j in range(n + 1):
        xl = -0.5 * L + j * dx
        w = vr + xl * r
        q = abs(w) * w
        Y -= cf * q
        N -= cf * xl * q
    fx = T1 + T2 - cx - o.surge_damping * ur
    fy = -cy - o.sway_damping * vr + Y
    fr = o.propeller_offset * (T1 - T2) - cr - o.yaw_damping * (1 + o.yaw_quadratic * abs(r)) * r + N
    return [u * c - v * s, u * s + v * c, r, m11i * fx + r * vc,
            m22i * fy + m23i * fr - r * uc, m23i * fy + m33i * fr,
            (n1c - n1) / o.shaft_time_constant, (n2c - n2) / o.shaft_time_constant]


def project_rows(rows, x, y):
    """The closest point of a path to ``(x, y)``, over all its segment rows (lines and arcs).

    Parameters
    ----------
    rows : sequence of rows
        The path's segment table (:mod:`usvlos.paths`), one list of floats per row.
    x, y : float
        The position, m (NED).

    Returns
    -------
    (s, x_p, y_p, gamma_p, kappa, y_e)
        Arc length of the closest point, its position, the path-tangential angle there, the
        curvature and the cross-track error ``y_e = -(x - x_p) sin gamma_p + (y - y_p) cos
        gamma_p``.

    Examples
    --------
    >>> import usvlos as ul
    >>> rows = [list(map(float, r)) for r in ul.paths.Line((0, 0), (100, 0)).segments]
    >>> print(", ".join(f"{v:.2f}" for v in project_rows(rows, 30.0, 4.0)))
    30.00, 30.00, 0.00, 0.00, 0.00, 4.00
    """
    best = None
    for row in rows:
        if row[KIND] == ARC:
            phi = math.atan2(y - row[CY], x - row[CX])
            u = (row[LAM] * (phi - row[TH0])) % (2 * math.pi)
            t = min(max(row[RAD] * u, 0.0), row[LEN])
            if row[RAD] * u > row[LEN]:   # past the arc's end: nearer end point
                t = row[LEN] if (row[RAD] * u - row[LEN]) < (2 * math.pi * row[RAD] - row[RAD] * u) else 0.0
            th = row[TH0] + row[LAM] * t / row[RAD]
            xp, yp = row[CX] + row[RAD] * math.cos(th), row[CY] + row[RAD] * math.sin(th)
            g = th + row[LAM] * math.pi / 2
        else:
            ux, uy = (row[X1] - row[X0]) / row[LEN], (row[Y1] - row[Y0]) / row[LEN]
            t = min(max((x - row[X0]) * ux + (y - row[Y0]) * uy, 0.0), row[LEN])
            xp, yp, g = row[X0] + ux * t, row[Y0] + uy * t, row[G0]
        d2 = (x - xp) ** 2 + (y - yp) ** 2
        if best is None or d2 < best[0]:
            best = (d2, row[S0] + t, xp, yp, g, row[KAPPA])
    _, s, xp, yp, g, kap = best
    return s, xp, yp, g, kap, -(x - xp) * math.sin(g) + (y - yp) * math.cos(g)


def simulate_reference(vessel, path, law, *, duration, dt=0.05, speed=1.5, current=None,
                       guidance_rate=10.0, initial=None):
    """One run of a 3-DOF vessel with VFALOS and the default autopilot, in plain Python.

    The same scenario as ``usvlos.simulate(vessel, path, law, duration=..., dt=...,
    speed=..., current=..., guidance_rate=..., initial=...)`` with the default controller,
    computed step by step (see the module docstring for what is covered).

    Parameters
    ----------
    vessel : usvlos.vessels.Vessel3DOF
    path : a usvlos path
        Its segment rows are projected onto globally at each guidance update.
    law : usvlos.guidance.VFALOS
    duration, dt : float
        Run length and integration step, s.
    speed : float
        Constant desired speed, m/s.
    current : usvlos.Current or None
        A constant current (no time history).
    guidance_rate : float
        Guidance and control updates per second (a whole number of steps apart).
    initial : dict or None
        ``x``, ``y``, ``psi`` of the start (the velocities and shaft speeds start at 0).

    Returns
    -------
    pandas.DataFrame
        One row per guidance update: ``t, x, y, psi, u, v, r, y_e, psi_d, beta_hat``.

    Examples
    --------
    >>> import usvlos as ul
    >>> law = ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    >>> df = simulate_reference(ul.vessels.Otter(), ul.paths.Line((0, 0), (200, 0)), law,
    ...                         duration=2.0, initial=dict(x=0.0, y=5.0, psi=0.0))
    >>> print(f"{len(df)} rows, y_e from {df.y_e.iloc[0]:.2f} to {df.y_e.iloc[-1]:.4f} m")
    21 rows, y_e from 5.00 to 4.7096 m
    """
    from usvlos import control, guidance, vessels
    from usvlos._lazy import pandas as pd

    if not isinstance(vessel, vessels.Vessel3DOF):
        raise ValueError(f"vessel={vessel!r}: the reference simulator covers Vessel3DOF models only")
    if not isinstance(law, guidance.VFALOS):
        raise ValueError(f"law={law!r}: the reference simulator covers the VFALOS law only")
    if current is not None and (current._table is not None or current.batch_size is not None
                                or current.speed_std or current.direction_std):
        raise ValueError(f"current={current!r}: the reference simulator covers one constant "
                         "current only (no table, batch or random walk)")
    c = control.default_controller(vessel)
    if c.kd_r != 0.0 or c.turn_ff != 0.0:     # pragma: no cover - the default design has none
        raise ValueError("the reference autopilot has no kd_r or turn_ff term")
    steps = int(round(duration / dt))
    spg = int(round(1.0 / (guidance_rate * dt)))
    tg = spg * dt
    Mi = np.linalg.inv(vessel.M)
    m11i, m22i, m23i, m33i = (float(Mi[0, 0]), float(Mi[1, 1]), float(Mi[1, 2]), float(Mi[2, 2]))
    rows = [list(map(float, r)) for r in path.segments]
    f_min, f_max = vessel.thrust_limits
    half_a = vessel.propeller_offset
    cn = ce = 0.0
    if current is not None:
        cn = current.speed * math.cos(current.direction)
        ce = current.speed * math.sin(current.direction)
    unknown = sorted(set(initial or {}) - {"x", "y", "psi"})
    if unknown:
        raise ValueError(f"initial: {unknown} are not covered; the reference run starts from "
                         "x, y, psi with the velocities and shaft speeds at 0")
    init = {"x": 0.0, "y": 0.0, "psi": 0.0, **(initial or {})}
    st = [float(init["x"]), float(init["y"]), float(init["psi"]), 0.0, 0.0, 0.0, 0.0, 0.0]
    beta = i_r = i_u = r_d = 0.0
    n1c = n2c = 0.0
    log = {k: [] for k in ("t", "x", "y", "psi", "u", "v", "r", "y_e", "psi_d", "beta_hat")}

    def f(state):
        return _derivatives(vessel, m11i, m22i, m23i, m33i, state, n1c, n2c, cn, ce)

    for k in range(steps + 1):
        if k % spg == 0:
            # guidance: the projection and VFALOS
            s, xp, yp, gp, kap, ye = project_rows(rows, st[0], st[1])
            e_v = ye - (2 / math.pi) * law.r_min * math.atan(kap / law.k)
            psi_d = gp - beta - math.atan(e_v / law.delta)
            beta_used = beta
            beta += tg * law.gamma * law.delta * e_v / math.sqrt(law.delta ** 2 + e_v ** 2)
            beta = min(max(beta, -law.beta_max), law.beta_max)
            # the autopilot: desired yaw rate, PI yaw and surge loops with feedforward
            e = (psi_d - st[2] + math.pi) % (2 * math.pi) - math.pi
            rd = min(max(c.k_psi * e, -c.r_max), c.r_max)
            r_d = r_d + min(max(rd - r_d, -c.r_acc * tg), c.r_acc * tg)
            e_r, e_u = r_d - st[5], speed - st[3]
            tau_r = c.ff_r1 * r_d + c.ff_r2 * r_d * abs(r_d) + c.kp_r * e_r + i_r
            tau_u = c.ff_u * speed + c.kp_u * e_u + i_u
            # the allocation: yaw moment first, the surge force in what is left
            d = tau_r / (2 * half_a)
            dmax = 0.5 * (f_max - f_min)
            sat_r = 1.0 if d > dmax else (-1.0 if d < -dmax else 0.0)
            d = min(max(d, -dmax), dmax)
            lo, hi = f_min + abs(d), f_max - abs(d)
            cc = 0.5 * tau_u
            sat_u = 1.0 if cc > hi else (-1.0 if cc < lo else 0.0)
            cc = min(max(cc, lo), hi)
            f1, f2 = cc + d, cc - d
            n1c = math.sqrt(f1 / vessel.k_pos) if f1 > 0 else -math.sqrt(-f1 / vessel.k_neg)
            n2c = math.sqrt(f2 / vessel.k_pos) if f2 > 0 else -math.sqrt(-f2 / vessel.k_neg)
            # the integrators, frozen while their loop saturates in their direction
            if not sat_r * e_r > 0:
                i_r = min(max(i_r + c.ki_r * e_r * tg, -c.i_r_max), c.i_r_max)
            if not sat_u * e_u > 0:
                i_u = min(max(i_u + c.ki_u * e_u * tg, -c.i_u_max), c.i_u_max)
            for key, val in zip(log, (k * dt, *st[:6], ye, psi_d, beta_used)):
                log[key].append(val)
        if k == steps:
            break
        st = rk4_step(f, st, dt)
    return pd.DataFrame(log)


def rk4_step(f, state, dt):
    """One classical Runge-Kutta step of ``state' = f(state)`` (inputs held over the step).

    Examples
    --------
    >>> print(f"{rk4_step(lambda s: [-s[0]], [1.0], 0.1)[0]:.8f}")   # exp(-0.1) = 0.90483742
    0.90483750
    """
    k1 = f(state)
    k2 = f([a + 0.5 * dt * b for a, b in zip(state, k1)])
    k3 = f([a + 0.5 * dt * b for a, b in zip(state, k2)])
    k4 = f([a + dt * b for a, b in zip(state, k3)])
    return [a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(state, k1, k2, k3, k4)]


def rk4_replay(vessel, state, held, dt):
    """One step of any vessel, replayed in Python: RK4 on its ``derivatives``, then its
    ``after_step``, with the inputs held over the step as the loop holds them.

    The two kernels are called through their plain-Python source (numba's ``py_func``), so
    that a step of the compiled loop can be checked against the same equations run by the
    interpreter (the functions they call keep their compiled form).

    Parameters
    ----------
    vessel : usvlos.vessels.VesselModel
    state : sequence of 8 floats
        The state slots (``type(vessel).STATES``) before the step.
    held : sequence of 8 floats
        ``(n1_cmd, n2_cmd, current_n, current_e, tau_u, tau_v, tau_r, psi_d)``: the actuation
        commands, the current (NED, m/s), the disturbance force in body axes and the
        desired heading, held over the step.
    dt : float
        The step, s.

    Returns
    -------
    numpy.ndarray, shape (8,)

    Examples
    --------
    >>> import usvlos as ul
    >>> s = rk4_replay(ul.vessels.Kinematic(), [0, 0, 0, 1.0, 0, 0, 1.0, 1.0],
    ...                (1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.1)
    >>> print(f"x = {s[0]:.3f} m, u = {s[3]:.3f} m/s")
    x = 0.100 m, u = 1.000 m/s
    """
    cls = type(vessel)
    deriv = getattr(cls.derivatives, "py_func", cls.derivatives)
    p = vessel.params()
    n1c, n2c, cn, ce, d0, d1, d2, psi_d = (float(v) for v in held)

    def f(s):
        return list(deriv(p, s[2], s[3], s[4], s[5], s[6], s[7], n1c, n2c, cn, ce, d0, d1, d2,
                          psi_d))

    out = np.array(rk4_step(f, [float(v) for v in state], dt))
    after = getattr(cls, "after_step", None)
    if after is not None:
        getattr(after, "py_func", after)(p, out, psi_d, cn, ce)
    return out
