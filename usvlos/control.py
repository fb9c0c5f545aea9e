"""Heading and speed control and thrust allocation, as on the paper's ArduPilot boat.

The behaviour controller (ArduPilot Rover's steering and throttle controllers):

    heading error  e = ssa(psi_d - psi)                       (wrapped, always)
    desired rate   r_d = clip(K_psi e, +-r_max), rate-limited by r_acc per second
    yaw moment     tau_r = FF(r_d) + Kp_r (r_d - r) + Ki_r int (r_d - r) + Kd_r d/dt (r_d - r)
    surge force    tau_u = D11 U_d + Kp_u (U_d - u) + Ki_u int (U_d - u)
    allocation     f = B^-1 [tau_u, tau_r],   B = [[1, 1], [a/2, -a/2]]   (paper eqs. 9-11)

Saturation keeps steering authority: the yaw moment is honoured first (up to what the two
propellers can give), and the surge force is reduced until both propeller thrusts fit
(ArduPilot's "steering priority"). Integrators stop while their output is saturated.

The default tuning is *derived* from the vessel by :func:`design_autopilot`: the sway-yaw
model linearised at the cruise speed gives a first-order Nomoto model ``K / (T s + 1)``
(for the Otter at 1.5 m/s it is open-loop unstable: the Munk moment beats the linear
damping), the yaw-rate PI places the closed-loop poles of the rate loop at a chosen
bandwidth and damping, the heading gain is a fraction of that bandwidth, and the
feedforward is the steady-turn yaw moment of the nonlinear model. :func:`analyze` checks
the design with python-control (margins, step responses).
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, fields

import numba
import numpy as np

from usvlos._validate import check_finite, check_nonnegative, check_positive
from usvlos.paths import _ssa1
from usvlos.vessels import P_KNEG, P_KPOS, P_NMAX, P_NMIN, P_YP, Vessel3DOF, _crossflow

__all__ = [
    "ControllerParams",
    "design_autopilot",
    "default_controller",
    "nomoto",
    "linearize_sway_yaw",
    "steady_turn_moment",
    "allocate",
    "analyze",
]

# Controller state per run: yaw-rate integral, speed integral, previous r_d, previous rate error.
N_CONTROLLER_STATE = 4


@dataclass(frozen=True)
class ControllerParams:
    """Gains and limits of the heading/speed autopilot (see the module docstring).

    Parameters
    ----------
    k_psi : float
        Heading gain, (rad/s) per rad.
    r_max : float
        Largest desired yaw rate, rad/s.
    r_acc : float
        Largest change of the desired yaw rate, rad/s^2.
    turn_ff : float
        Gain of the turn feed-forward: the desired yaw rate gets ``turn_ff * U * kappa``, the
        rate at which the path tangent turns under a vessel sailing at ground speed ``U``
        (0: off, the ArduPilot behaviour; 1: on). Without it a heading loop lags the desired
        heading by ``r / k_psi`` in a steady turn.
    kp_r, ki_r, kd_r : float
        Yaw-rate PID gains, N m per (rad/s), N m per rad, N m per (rad/s^2).
    ff_r1, ff_r2 : float
        Yaw feedforward ``ff_r1 r_d + ff_r2 r_d |r_d|``, N m s / rad and N m s^2 / rad^2
        (``ff_r1`` may be negative for a course-unstable hull).
    kp_u, ki_u : float
        Speed PI gains, N per (m/s) and N per m.
    ff_u : float
        Speed feedforward, N per (m/s).
    i_r_max, i_u_max : float
        Limits of the integral terms, N m and N.
    """

    k_psi: float
    r_max: float
    r_acc: float
    kp_r: float
    ki_r: float
    kd_r: float
    ff_r1: float
    ff_r2: float
    kp_u: float
    ki_u: float
    ff_u: float
    i_r_max: float
    i_u_max: float
    turn_ff: float = 0.0

    def __post_init__(self):
        for name in ("k_psi", "r_max", "r_acc"):
            check_positive(name, getattr(self, name))
        check_finite("ff_r1", self.ff_r1)
        for name in ("kp_r", "ki_r", "kd_r", "ff_r2", "kp_u", "ki_u", "ff_u",
                     "i_r_max", "i_u_max", "turn_ff"):
            check_nonnegative(name, getattr(self, name))

    def params(self):
        """The flat parameter vector read by the controller kernel: the fields in declaration
        order (the kernel's index constants ``C_*`` are derived from the same order)."""
        return np.array([getattr(self, f.name) for f in fields(self)], dtype=float)

    def to_dict(self):
        return asdict(self)


#: index of each field of :class:`ControllerParams` in the flat parameter vector
CONTROLLER_LAYOUT = {f.name: j for j, f in enumerate(fields(ControllerParams))}
N_CONTROLLER_PARAMS = len(CONTROLLER_LAYOUT)
(C_KPSI, C_RMAX, C_RACC, C_KPR, C_KIR, C_KDR, C_FF1, C_FF2, C_KPU, C_KIU, C_FFU, C_IRMAX,
 C_IUMAX, C_TURNFF) = (CONTROLLER_LAYOUT[k] for k in (
    "k_psi", "r_max", "r_acc", "kp_r", "ki_r", "kd_r", "ff_r1", "ff_r2", "kp_u", "ki_u", "ff_u",
    "i_r_max", "i_u_max", "turn_ff"))


def linearize_sway_yaw(vessel, speed):
    """Sway-yaw model linearised about straight motion at surge speed ``speed``.

    Returns ``(A, b)`` of ``[v, r]' = A [v, r] + b tau_r`` (cross-flow drag and quadratic yaw
    damping vanish to first order about ``v = r = 0``; the Coriolis-centripetal terms give the
    speed-dependent part, including the destabilising Munk moment ``(m22 - m11) u v``).

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> A, b = linearize_sway_yaw(Otter(), 1.5)
    >>> print(np.round(np.sort(np.linalg.eigvals(A).real), 3))
    [-2.396  0.359]
    """
    check_positive("speed", speed)
    M = vessel.M
    m11, m22, m23 = M[0, 0], M[1, 1], M[1, 2]
    M2 = M[1:, 1:]
    N = np.array([[vessel.sway_damping, m11 * speed],
                  [(m22 - m11) * speed, m23 * speed + vessel.yaw_damping]])
    A = -np.linalg.solve(M2, N)
    b = np.linalg.solve(M2, np.array([0.0, 1.0]))
    return A, b


def nomoto(vessel, speed):
    """First-order Nomoto model ``r / tau_r = K / (T s + 1)`` of the vessel at ``speed``.

    From the second-order transfer function ``(b1 s + b0) / (s^2 + a1 s + a0)`` of the
    linearised sway-yaw model: ``K = b0 / a0`` and ``T = T1 + T2 - T3 = a1 / a0 - b1 / b0``
    (Nomoto 1957; Fossen 2021, section 7.2). ``T < 0`` means course-unstable.

    Returns
    -------
    (K, T) : tuple of float
        Gain (rad/s per N m) and time constant (s).

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> K, T = nomoto(Otter(), 1.5)
    >>> print(f"K = {K:.4f} rad/s/(N m), T = {T:.2f} s")
    K = -0.0292 rad/s/(N m), T = -3.37 s
    """
    b1, b0, a1, a0 = _yaw_rate_tf(vessel, speed)
    return float(b0 / a0), float(a1 / a0 - b1 / b0)


def steady_turn_moment(vessel, speed, r):
    """Yaw moment that holds a steady turn at yaw rate ``r`` and surge speed ``speed``.

    Solves the sway equation of the nonlinear model (Coriolis, linear and cross-flow drag)
    for the steady sway speed, then returns the yaw moment that balances the yaw equation.
    Used for the yaw feedforward.

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> print(f"{steady_turn_moment(Otter(), 1.848, 0.2718):.1f} N m")  # (100, 60) rad/s turn
    28.0 N m
    """
    from usvlos._roots import brentq

    p = vessel.params()
    M = vessel.M
    m11, m22, m23 = M[0, 0], M[1, 1], M[1, 2]

    def sway(v):
        yc, _ = _crossflow(p, v, r)
        return -m11 * speed * r - vessel.sway_damping * v + yc

    span = 10.0 * (abs(speed * r) + 1.0)
    v = brentq(sway, -span, span, xtol=1e-12)
    _, nc = _crossflow(p, v, r)
    cr = (m22 - m11) * speed * v + m23 * speed * r
    return float(cr + vessel.yaw_damping * (1.0 + vessel.yaw_quadratic * abs(r)) * r - nc)


def _yaw_rate_tf(vessel, speed):
    """Coefficients of ``r / tau_r = (b1 s + b0) / (s^2 + a1 s + a0)``, linearised model."""
    A, b = linearize_sway_yaw(vessel, speed)
    # numerator c (sI - A)^-1 b with c = [0, 1]; denominator det(sI - A)
    return b[1], A[1, 0] * b[0] - A[0, 0] * b[1], -np.trace(A), np.linalg.det(A)


def _rate_plant(vessel, speed, control_period):
    """Frequency response tau_r -> r with the shaft lag and the half-sample hold delay."""
    b1, b0, a1, a0 = _yaw_rate_tf(vessel, speed)
    tn = vessel.shaft_time_constant

    def P(s):
        return ((b1 * s + b0) / (s * s + a1 * s + a0) / (tn * s + 1.0)
                * np.exp(-0.5 * control_period * s))
    return P


def design_autopilot(vessel, speed=1.5, rate_bandwidth=2.0, integral_ratio=0.25,
                     heading_ratio=0.25, speed_bandwidth=0.5, r_max=0.4, r_acc=1.0,
                     control_rate=10.0, turn_feedforward=False):
    """Derive the autopilot tuning from the vessel model (loop shaping on the Nomoto model).

    - Yaw rate: the plant is the second-order Nomoto model of the linearised sway-yaw
      dynamics, ``K (1 + T3 s) / ((1 + T1 s)(1 + T2 s))`` (course-unstable for the Otter at
      1.5 m/s), times the shaft lag ``1 / (T_n s + 1)`` and the half-period delay of the
      sample-and-hold at ``control_rate``. The PI ``kp_r (1 + w_i / s)`` with
      ``w_i = integral_ratio * w_c`` is scaled for a loop crossover at ``w_c = rate_bandwidth``.
    - Heading: ``k_psi = heading_ratio * w_c``, an outer loop a few times slower.
    - Speed: surge ``m11 u' = tau_u - D11 u``, PI placing a double closed-loop pole at
      ``-speed_bandwidth``, and feedforward ``D11``. The PI zero at ``-ki_u / kp_u`` (about
      ``-speed_bandwidth / 2``) makes a speed step from rest overshoot by about 16 %.
    - Yaw feedforward: least-squares fit of ``ff_r1 r + ff_r2 r |r|`` to
      :func:`steady_turn_moment` for ``|r| <= r_max`` at ``speed`` (``ff_r1`` comes out
      negative for a course-unstable hull: a gentle steady turn needs counter-moment).

    :func:`analyze` verifies the result with python-control (margins, step response).

    Parameters
    ----------
    vessel : Vessel3DOF
    speed : float
        Design (cruise) speed, m/s.
    rate_bandwidth : float
        Crossover frequency of the yaw-rate loop, rad/s.
    integral_ratio, heading_ratio : float
        PI corner and heading-loop crossover as fractions of ``rate_bandwidth``, in (0, 1).
    speed_bandwidth : float
        Natural frequency of the closed speed loop, rad/s.
    r_max, r_acc : float
        Limits of the desired yaw rate (rad/s) and of its rate of change (rad/s^2).
    control_rate : float
        Sampling rate of the autopilot, Hz.
    turn_feedforward : bool
        Add the turn feed-forward ``U kappa`` to the desired yaw rate (``turn_ff = 1``);
        off by default, as in ArduPilot.

    Returns
    -------
    ControllerParams

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> c = design_autopilot(Otter())
    >>> print(f"k_psi={c.k_psi:.2f} kp_r={c.kp_r:.1f} ki_r={c.ki_r:.1f} kp_u={c.kp_u:.1f}")
    k_psi=0.50 kp_r=111.5 ki_r=55.8 kp_u=7.7
    """
    if not isinstance(vessel, Vessel3DOF):
        raise ValueError(f"vessel={vessel!r}: the autopilot is designed for a Vessel3DOF model")
    for name, val in (("speed", speed), ("rate_bandwidth", rate_bandwidth),
                      ("speed_bandwidth", speed_bandwidth), ("r_max", r_max),
                      ("r_acc", r_acc), ("control_rate", control_rate)):
        check_positive(name, val)
    if not isinstance(turn_feedforward, (bool, np.bool_)):
        raise ValueError(f"turn_feedforward={turn_feedforward!r} must be True or False")
    for name, val in (("integral_ratio", integral_ratio), ("heading_ratio", heading_ratio)):
        if not 0.0 < val < 1.0:
            raise ValueError(f"{name}={val!r} must lie in (0, 1)")
    P = _rate_plant(vessel, speed, 1.0 / control_rate)
    wc = rate_bandwidth
    wi = integral_ratio * wc
    kp_r = 1.0 / abs(P(1j * wc) * (1.0 + wi / (1j * wc)))
    ki_r = kp_r * wi
    m11 = vessel.M[0, 0]
    ws = speed_bandwidth
    kp_u = 2.0 * ws * m11 - vessel.surge_damping
    if kp_u < 0:
        raise ValueError(f"speed_bandwidth={speed_bandwidth!r} is below the open-loop surge "
                         f"bandwidth D11/m11 = {vessel.surge_damping / m11:.3f} rad/s")
    ki_u = ws * ws * m11
    rs = np.linspace(-r_max, r_max, 41)
    tau = np.array([steady_turn_moment(vessel, speed, r) for r in rs])
    X = np.column_stack([rs, rs * np.abs(rs)])
    ff1, ff2 = np.linalg.lstsq(X, tau, rcond=None)[0]
    f_min, f_max = vessel.thrust_limits
    return ControllerParams(
        k_psi=heading_ratio * wc, r_max=r_max, r_acc=r_acc,
        kp_r=float(kp_r), ki_r=float(ki_r), kd_r=0.0,
        ff_r1=float(ff1), ff_r2=float(ff2),
        kp_u=float(kp_u), ki_u=float(ki_u), ff_u=float(vessel.surge_damping),
        i_r_max=float(vessel.propeller_offset * (f_max - f_min)),
        i_u_max=float(2.0 * f_max), turn_ff=1.0 if turn_feedforward else 0.0)


@functools.lru_cache(maxsize=32)
def default_controller(vessel):
    """The derived default tuning of :func:`design_autopilot` for ``vessel`` (cached)."""
    return design_autopilot(vessel)


def allocate(vessel, tau_u, tau_r):
    """Thrust allocation ``f = B^-1 tau`` with steering priority, and the shaft speeds.

    Parameters
    ----------
    vessel : Vessel3DOF
    tau_u, tau_r : float
        Desired surge force (N) and yaw moment (N m).

    Returns
    -------
    (n1, n2, tau_u_achieved, tau_r_achieved) : tuple of float
        Port and starboard shaft speeds (rad/s) and the force and moment they give.

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> n1, n2, tu, tr = allocate(Otter(), 400.0, 30.0)   # too much thrust: surge gives way
    >>> print(f"n1={n1:.1f} n2={n2:.1f} tau_u={tu:.1f} tau_r={tr:.1f}")
    n1=103.9 n2=62.8 tau_u=163.4 tau_r=30.0
    """
    out = _allocate(vessel.params(), float(tau_u), float(tau_r))
    return out[0], out[1], out[2], out[3]


def analyze(vessel, params=None, speed=1.5, control_rate=10.0):
    """Check a tuning with python-control on the linearised model.

    The loop is the linearised sway-yaw model (second-order Nomoto), the shaft lag and a
    second-order Pade approximation of the half-period sample-and-hold delay. The yaw
    feedforward is left out: it does not change the margins, but the nonlinear heading step
    overshoots a little more (about 2 %) than the step figures returned here. Returns a dict
    with the Nomoto model, the open and closed loops of the yaw-rate and heading loops, their
    gain margins (absolute), phase margins (degrees) and crossover frequencies (rad/s), and the
    closed-loop heading step response (rise time, overshoot in percent, settling time).

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> a = analyze(Otter())
    >>> print(f"rate PM {a['rate_pm']:.0f} deg at {a['rate_wc']:.2f} rad/s, "
    ...       f"heading PM {a['heading_pm']:.0f} deg")
    rate PM 72 deg at 2.00 rad/s, heading PM 65 deg
    """
    import control as ct

    params = default_controller(vessel) if params is None else params
    A, b = linearize_sway_yaw(vessel, speed)
    s = ct.tf("s")
    plant = ct.tf(ct.ss(A, b.reshape(2, 1), np.array([[0.0, 1.0]]), 0.0))   # tau_r -> r
    num, den = ct.pade(0.5 / control_rate, 2)
    actuator = ct.tf(num, den) / (vessel.shaft_time_constant * s + 1)
    C = params.kp_r + params.ki_r / s + params.kd_r * s / (0.05 * s + 1)
    L_rate = ct.minreal(C * actuator * plant, verbose=False)
    rate_cl = ct.feedback(L_rate, 1)
    L_head = ct.minreal(params.k_psi * rate_cl / s, verbose=False)
    head_cl = ct.feedback(L_head, 1)
    gm_r, pm_r, wg_r, wp_r = ct.margin(L_rate)
    gm_h, pm_h, wg_h, wp_h = ct.margin(L_head)
    info = ct.step_info(head_cl)
    K, T = nomoto(vessel, speed)
    return dict(
        nomoto_K=K, nomoto_T=T, plant=plant, rate_open_loop=L_rate, heading_open_loop=L_head,
        rate_closed_loop=rate_cl, heading_closed_loop=head_cl,
        rate_pm=float(pm_r), rate_gm=float(gm_r), rate_wc=float(wp_r),
        heading_pm=float(pm_h), heading_gm=float(gm_h), heading_wc=float(wp_h),
        rate_closed_poles=np.sort_complex(ct.poles(rate_cl)),
        heading_closed_poles=np.sort_complex(ct.poles(head_cl)),
        heading_rise_time=float(info["RiseTime"]), heading_overshoot=float(info["Overshoot"]),
        heading_settling_time=float(info["SettlingTime"]))


# ----------------------------------------------------------------------------------------
# Kernels

@numba.njit(cache=True, error_model="numpy", inline="always")
def _shaft(f, k_pos, k_neg):
    if f > 0.0:
        return math.sqrt(f / k_pos)
    return -math.sqrt(-f / k_neg)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _allocate(vp, tau_u, tau_r):
    """Steering-priority allocation. Returns (n1, n2, tau_u, tau_r, sat_u, sat_r)."""
    k_pos = vp[P_KPOS]
    k_neg = vp[P_KNEG]
    f_max = k_pos * vp[P_NMAX] * vp[P_NMAX]
    f_min = -k_neg * vp[P_NMIN] * vp[P_NMIN]
    half_a = vp[P_YP]
    d = tau_r / (2.0 * half_a)                # f1 - f2 = 2 d
    d_max = 0.5 * (f_max - f_min)
    sat_r = 0.0
    if d > d_max:
        d = d_max
        sat_r = 1.0
    elif d < -d_max:
        d = -d_max
        sat_r = -1.0
    c = 0.5 * tau_u                           # f1 + f2 = 2 c
    lo = f_min + abs(d)
    hi = f_max - abs(d)
    sat_u = 0.0
    if c > hi:
        c = hi
        sat_u = 1.0
    elif c < lo:
        c = lo
        sat_u = -1.0
    f1 = c + d
    f2 = c - d
    n1 = _shaft(f1, k_pos, k_neg)
    n2 = _shaft(f2, k_pos, k_neg)
    return n1, n2, 2.0 * c, 2.0 * half_a * d, sat_u, sat_r


@numba.njit(cache=True, error_model="numpy", inline="always")
def _clip(x, lim):
    return min(max(x, -lim), lim)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _controller_step(cp, vp, cs, psi_d, U_d, psi, r, u, r_turn, dt):
    """One update of the autopilot. Updates the controller state ``cs`` in place.

    ``r_turn = U kappa`` is the turn rate of the path under the vessel (used with
    ``turn_ff``). Returns (n1_cmd, n2_cmd, tau_u, tau_r, r_d).
    """
    e = _ssa1(psi_d - psi)
    r_d = _clip(cp[C_KPSI] * e + cp[C_TURNFF] * r_turn, cp[C_RMAX])
    r_d = cs[2] + _clip(r_d - cs[2], cp[C_RACC] * dt)
    e_r = r_d - r
    e_u = U_d - u
    d_e = (e_r - cs[3]) / dt
    tau_r = (cp[C_FF1] * r_d + cp[C_FF2] * r_d * abs(r_d) + cp[C_KPR] * e_r + cs[0]
             + cp[C_KDR] * d_e)
    tau_u = cp[C_FFU] * U_d + cp[C_KPU] * e_u + cs[1]
    n1, n2, tu, tr, sat_u, sat_r = _allocate(vp, tau_u, tau_r)
    # conditional integration: stop an integrator that would push further into saturation
    if not (sat_r * e_r > 0.0):
        cs[0] = _clip(cs[0] + cp[C_KIR] * e_r * dt, cp[C_IRMAX])
    if not (sat_u * e_u > 0.0):
        cs[1] = _clip(cs[1] + cp[C_KIU] * e_u * dt, cp[C_IUMAX])
    cs[2] = r_d
    cs[3] = e_r
    return n1, n2, tu, tr, r_d


@numba.njit(cache=True, error_model="numpy", inline="always")
def autopilot_kernel(vp, cp, cs, s, psi_d, U_d, psi_m, r_turn, cn, ce, dt):
    """The actuation kernel of a 3-DOF vessel (:class:`usvlos.vessels.VesselModel`): the
    autopilot step on the measured heading and the true yaw rate and surge speed."""
    return _controller_step(cp, vp, cs, psi_d, U_d, psi_m, s[5], s[3], r_turn, dt)
