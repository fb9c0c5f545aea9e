"""Adaptation against integral action: where VFALOS and VFILOS differ, with gains that matter.

VFALOS adapts an estimate of the crab angle *outside* the arctangent,
``psi_d = gamma_p - beta_hat - atan(e_v / Delta)``, ``beta_hat' = gamma Delta e_v / sqrt(Delta^2
+ e_v^2)``; VFILOS integrates *inside* it, ``psi_d = gamma_p - atan((e_v + sigma y_int) /
Delta)``, ``y_int' = U e_v / sqrt((e_v + sigma y_int)^2 + Delta^2)`` (docs/theory.md,
sections 3.6 "VFALOS" and 3.7 "VFILOS"). Linearised about zero crab angle the two are the
same linear system when ``gamma = sigma U / Delta^2``: a comparison can only find them apart
through what the linearisation leaves out. This module holds the experiments that look for
it, each one batch call of :func:`usvlos.simulate` per law:

:func:`design_gains`
    Gains by a stated principle, not by a search: the linearised error dynamics
    ``s^2 + (U / Delta) s + U gamma = 0`` with damping ratio ``zeta`` give
    ``gamma = U / (4 zeta^2 Delta^2)`` and the VFILOS gain of equal linearised effect
    ``sigma = gamma Delta^2 / U = 1 / (4 zeta^2)``.
:func:`operating_point`, :func:`controller_tf`, :func:`disturbance_tf`
    The linearised view (python-control): at an operating point with heading offset
    ``beta_w`` from the path, VFILOS acts with the proportional gain ``cos^2(beta_w) / Delta``
    and the integral gain ``sigma U cos^3(beta_w) / Delta^2``, VFALOS with ``1 / Delta`` and
    ``gamma`` whatever the offset. The transfer function from the cross-path current
    component (m/s) to the cross-track error (m) closes the loop through the autopilot's
    heading loop.
:func:`sinusoid_response`
    The same quantity measured in simulation: a cross-current component that varies as a
    sinusoid, the amplitude of ``y_e`` fitted at that frequency.
:func:`step_change`, :func:`rotating_current`, :func:`gauss_markov`, :func:`circles`, :func:`strong_current`
    The regimes: a step of current speed and direction, a slowly rotating current,
    Gauss-Markov currents over a range of correlation times, circles in a current (the crab
    angle varies at ``U / R``) and currents close to the strongest the vessel can take.
    Each returns a long table with one row per law and case (:func:`compare` puts VFALOS
    and VFILOS side by side).

The figure functions (:func:`bode_figure`, :func:`regimes_figure`, :func:`strong_current_figure`)
take these results and return a matplotlib Figure drawn in the paper style.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from usvlos import paths as _paths
from usvlos import plotting as _plotting
from usvlos._validate import check_finite, check_nonnegative, check_positive
from usvlos.environment import Current
from usvlos.guidance.laws import VFALOS, VFILOS
from usvlos.metrics import rms as _rms
from usvlos.simulate import simulate
from usvlos.vessels import Kinematic, Vessel3DOF

__all__ = [
    "SPEED", "DELTA", "ZETAS", "BETA_MAX", "LAW_NAMES",
    "design_gains", "make_laws",
    "operating_point", "controller_tf", "disturbance_tf", "heading_loop",
    "sinusoid_response", "LINEAR_POINTS", "CHECK_OMEGAS", "linear_view",
    "step_change", "rotating_current", "gauss_markov", "circles", "strong_current",
    "compare", "default_regimes",
    "STRONG_SPEEDS", "bode_figure", "regimes_figure", "strong_current_figure",
]

#: desired speed of every experiment, m/s
SPEED = 1.5
#: lookahead distance of both laws, m
DELTA = 5.0
#: damping ratios of the linearised error dynamics the gains are designed for: critically
#: damped, and a higher gain (zeta = 0.5, four times the critical gain)
ZETAS = (1.0, 0.5)
#: projection bound of VFALOS' estimate: wide enough for every crab angle met here (the
#: package default of 20 degrees is Fossen's, and binds in strong cross-currents)
BETA_MAX = math.radians(80.0)
LAW_NAMES = ("vfalos", "vfilos")
_LABEL = {n: _plotting.law_label(n) for n in LAW_NAMES}
#: the package's palette (:data:`usvlos.plotting.LAW_STYLES`)
_STYLE = {n: _plotting.law_style(n) for n in LAW_NAMES}
_LINE = (0.0, 0.0)


# ----------------------------------------------------------------------------------------
# Gains by principle


def _whole(duration, period=0.1):
    """``duration`` rounded up to a whole number of logging periods (a Scenario refuses
    durations that are not), to 1e-9 s."""
    return round(math.ceil(duration / period - 1e-9) * period, 9)

def design_gains(zeta, speed=SPEED, delta=DELTA):
    """The adaptive gain for damping ratio ``zeta`` and the VFILOS gain of equal linear effect.

    The linearised ALOS / VFALOS error dynamics ``s^2 + (U/Delta) s + U gamma = 0`` have
    ``zeta = sqrt(U / gamma) / (2 Delta)``, so ``gamma = U / (4 zeta^2 Delta^2)``; VFILOS acts
    linearised like ALOS with ``gamma = sigma U / Delta^2``, so ``sigma = 1 / (4 zeta^2)``.

    Parameters
    ----------
    zeta : float or array
        Damping ratio(s), > 0.
    speed, delta : float
        Speed U (m/s) and lookahead distance (m).

    Returns
    -------
    (gamma, sigma) : tuple of float or ndarray
        Adaptation gain, 1/(m s), and the dimensionless VFILOS gain.

    Examples
    --------
    >>> gamma, sigma = design_gains(1.0)          # critically damped at 1.5 m/s, Delta = 5 m
    >>> print(f"gamma = {gamma:.4f} 1/(m s), sigma = {sigma:.3f}")
    gamma = 0.0150 1/(m s), sigma = 0.250
    """
    z = check_positive("zeta", zeta)
    check_positive("speed", speed)
    check_positive("delta", delta)
    gamma = speed / (4.0 * z * z * delta * delta)
    sigma = gamma * delta * delta / speed
    if np.ndim(z) == 0:
        return float(gamma), float(sigma)
    return gamma, sigma


def make_laws(zeta, speed=SPEED, delta=DELTA, beta_max=BETA_MAX):
    """VFALOS and VFILOS with the gains of :func:`design_gains` (a batch over ``zeta``).

    Examples
    --------
    >>> laws = make_laws(np.array([1.0, 0.5]))
    >>> print(np.round(laws["vfalos"].gamma, 4), np.round(laws["vfilos"].sigma, 3))
    [0.015 0.06 ] [0.25 1.  ]
    """
    gamma, sigma = design_gains(zeta, speed, delta)
    return {"vfalos": VFALOS(delta=delta, gamma=gamma, beta_max=beta_max),
            "vfilos": VFILOS(delta=delta, sigma=sigma)}


# ----------------------------------------------------------------------------------------
# The linearised view

def _water_speed(vessel, c, a, speed):
    """Speed through the water of steady straight motion (see :func:`operating_point`)."""
    if isinstance(vessel, Kinematic):
        return speed
    # body surge over ground: U_w + (current . heading) = U_w - c sin(b) + a cos(b) = speed
    # with U_w sin(b) = c; Newton from a start above the root
    Uw = speed + abs(c) + abs(a)
    for _ in range(60):
        sb = c / Uw
        cb = math.sqrt(max(1.0 - sb * sb, 0.0))
        f = Uw - c * sb + a * cb - speed
        df = 1.0 + c * c / Uw ** 2 + a * (c * c / Uw ** 3) / max(cb, 1e-12)
        step = f / df
        Uw -= step
        if abs(step) < 1e-14:
            break
    return Uw


def operating_point(vessel, cross_current=0.0, along_current=0.0, speed=SPEED):
    """Steady straight-line motion along a path in a constant current.

    The Otter's autopilot holds the surge speed over ground ``u = speed``; the kinematic
    model sails at ``speed`` through the water. With the hull's sway through the water
    neglected, the heading is offset from the path by ``beta_w`` (towards the current:
    ``U_w sin(beta_w) = cross_current``), the speed through the water is ``U_w`` and the ground
    speed ``U_g = U_w cos(beta_w) + along_current``.

    Parameters
    ----------
    vessel : Vessel3DOF or Kinematic
    cross_current, along_current : float
        Current components across the path (to starboard) and along it, m/s.
    speed : float
        Desired speed, m/s.

    Returns
    -------
    dict
        ``water_speed`` U_w, ``heading_offset`` beta_w (rad, > 0 for a current to starboard:
        the bow points to port of the path by beta_w), ``ground_speed`` U_g, and
        ``plant_gain = U_w cos(beta_w)``, the gain from heading to cross-track rate, and
        ``input_gain = 1 - sin(beta_w) dU_w/dc``, the gain from a change of the cross-current
        to the cross-track rate (less than 1 for the Otter: its speed loop raises the speed
        through the water with the cross-current, which pushes back against it).

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> op = operating_point(Otter(), cross_current=0.9)
    >>> print(f"U_w = {op['water_speed']:.3f} m/s, "
    ...       f"beta_w = {np.rad2deg(op['heading_offset']):.1f} deg, "
    ...       f"input gain {op['input_gain']:.3f}")
    U_w = 1.922 m/s, beta_w = 27.9 deg, input gain 0.640
    """
    check_positive("speed", speed)
    if not isinstance(vessel, (Vessel3DOF, Kinematic)):
        raise ValueError(f"vessel={vessel!r} must be a Vessel3DOF or Kinematic")
    c, a = float(cross_current), float(along_current)
    Uw = _water_speed(vessel, c, a, speed)
    if abs(c) >= Uw:
        raise ValueError(f"cross_current={c!r} m/s is not below the speed through the water "
                         f"{Uw:.3f} m/s: no heading holds the path")
    b = math.asin(c / Uw)
    h = 1e-6
    dUw = (_water_speed(vessel, c + h, a, speed) - _water_speed(vessel, c - h, a, speed)) / (2 * h)
    return {"water_speed": Uw, "heading_offset": b, "ground_speed": Uw * math.cos(b) + a,
            "plant_gain": Uw * math.cos(b), "input_gain": 1.0 - math.sin(b) * dUw}


def controller_tf(law, gain, delta=DELTA, heading_offset=0.0, ground_speed=SPEED):
    """The law linearised: ``-delta psi_d / delta y_e = Kp + Ki / s`` at an operating point.

    VFALOS (``gain = gamma``): ``Kp = 1 / Delta``, ``Ki = gamma`` for any heading offset (the
    estimate sits outside the arctangent). VFILOS (``gain = sigma``): at the equilibrium
    ``sigma y_int = Delta tan(beta_w)``, the slope of the arctangent gives
    ``Kp = cos^2(beta_w) / Delta`` and the integrator rate ``U_g cos(beta_w) / Delta``, so
    ``Ki = sigma U_g cos^3(beta_w) / Delta^2``.

    Examples
    --------
    >>> C = controller_tf("vfilos", 0.25, heading_offset=np.deg2rad(30))
    >>> num, den = C.num[0][0], C.den[0][0]
    >>> print(f"Kp = {num[0]:.4f} m^-1, Ki = {num[1]:.6f} 1/(m s); den = {den.tolist()}")
    Kp = 0.1500 m^-1, Ki = 0.009743 1/(m s); den = [1.0, 0.0]
    """
    import control as ct
    check_positive("delta", delta)
    check_nonnegative("gain", gain)
    c = math.cos(heading_offset)
    if law == "vfalos":
        kp, ki = 1.0 / delta, float(gain)
    elif law == "vfilos":
        check_positive("ground_speed", ground_speed)
        kp, ki = c * c / delta, float(gain) * ground_speed * c ** 3 / delta ** 2
    else:
        raise ValueError(f"law={law!r} must be one of {LAW_NAMES}")
    return ct.tf([kp, ki], [1.0, 0.0])


def heading_loop(vessel=None, speed=SPEED):
    """The closed heading loop ``psi / psi_d`` of the autopilot (:func:`usvlos.control.analyze`),
    or 1 for the kinematic model with perfect heading.

    Examples
    --------
    >>> print(f"{heading_loop(Kinematic()).dcgain():.1f}")
    1.0
    """
    import control as ct

    from usvlos.control import analyze
    if vessel is None or isinstance(vessel, Kinematic):
        if vessel is not None and vessel.heading_time_constant is not None:
            return ct.tf([1.0], [vessel.heading_time_constant, 1.0])
        return ct.tf([1.0], [1.0])
    return analyze(vessel, speed=speed)["heading_closed_loop"]


def disturbance_tf(law, gain, heading=None, delta=DELTA, plant_gain=SPEED, heading_offset=0.0,
                   ground_speed=SPEED, input_gain=1.0):
    """Transfer function from the cross-path current component (m/s) to ``y_e`` (m).

    ``y_e' = U_p (psi - gamma_p) + v_c`` linearised (``U_p`` the plant gain of
    :func:`operating_point`), ``psi = H(s) psi_d`` the heading loop and ``psi_d - gamma_p =
    -C(s) y_e`` the law (:func:`controller_tf`): ``y_e / v_c = b / (s + U_p H(s) C(s))``
    (``b`` the ``input_gain`` of :func:`operating_point`; the keywords take its entries).
    Divide by ``U_p`` for the response to a crab-angle disturbance in rad.

    Parameters
    ----------
    law : {"vfalos", "vfilos"}
    gain : float
        ``gamma`` (VFALOS) or ``sigma`` (VFILOS).
    heading : TransferFunction, optional
        ``psi / psi_d`` (default: perfect heading, 1).

    Examples
    --------
    >>> G = disturbance_tf("vfalos", 0.015)
    >>> print(f"|G(j 0.01)| = {abs(G(0.01j)):.3f} s")     # about w / (U gamma) at low frequency
    |G(j 0.01)| = 0.442 s
    """
    import control as ct
    check_positive("plant_gain", plant_gain)
    check_finite("input_gain", input_gain)
    s = ct.tf("s")
    H = ct.tf([1.0], [1.0]) if heading is None else heading
    C = controller_tf(law, gain, delta, heading_offset, ground_speed)
    return ct.minreal(input_gain / (s + plant_gain * H * C), verbose=False)


def sinusoid_response(vessel, laws, omegas, amplitude, mean_cross=0.0, periods=4,
                      settle=300.0, dt=None):
    """The amplitude of ``y_e`` under a sinusoidal cross-current, measured in simulation.

    On a straight line towards north the current flows east with the speed
    ``mean_cross + amplitude sin(omega t)`` (a table, :meth:`usvlos.Current.from_table`;
    ``amplitude <= mean_cross`` keeps it flowing east, ``mean_cross = 0`` makes it reverse).
    After ``settle`` seconds, the sine and cosine at ``omega`` are fitted to ``y_e`` over
    ``periods`` whole periods (least squares, with a constant).

    Returns
    -------
    DataFrame
        One row per law, batch entry and frequency: ``law``, ``run``, ``omega``,
        ``amplitude`` (of y_e, m), ``gain`` = amplitude / current amplitude (s) and
        ``phase`` (rad, of y_e against the current).
    """
    check_positive("amplitude", amplitude)
    check_nonnegative("settle", settle)
    if not (isinstance(periods, (int, np.integer)) and periods >= 1):
        raise ValueError(f"periods={periods!r} must be a whole number >= 1")
    rows = []
    for omega in np.atleast_1d(np.asarray(omegas, dtype=float)):
        check_positive("omegas", omega)
        T = 2.0 * math.pi / omega
        dur = _whole(settle + periods * T, 0.1 if dt is None else dt)
        tt = np.arange(0.0, dur + 20.0, min(T / 64.0, 1.0))
        ce = mean_cross + amplitude * np.sin(omega * tt)
        cur = Current.from_table(tt, np.abs(ce), np.where(ce >= 0, math.pi / 2, -math.pi / 2))
        line = _paths.Line(_LINE, (4.0 * SPEED * dur + 100.0, 0.0))
        kw = dict(duration=dur, speed=SPEED, current=cur, initial=dict(u=SPEED))
        if dt is not None:
            kw.update(dt=dt, guidance_rate=1.0 / dt)
        for name, law in laws.items():
            res = simulate(vessel, line, law, columns=["y_e"], **kw)
            t = res["t"]
            for i in range(res.n_runs):
                m = (t[i] >= dur - periods * T - 1e-9) & np.isfinite(res["y_e"][i])
                X = np.column_stack([np.sin(omega * t[i, m]), np.cos(omega * t[i, m]),
                                     np.ones(m.sum())])
                a, b, _ = np.linalg.lstsq(X, res["y_e"][i, m], rcond=None)[0]
                amp = math.hypot(a, b)
                rows.append(dict(law=name, run=i, omega=float(omega), amplitude=amp,
                                 gain=amp / amplitude, phase=math.atan2(b, a)))
    return pd.DataFrame(rows)


#: the operating points of :func:`linear_view`: ``{name: (mean cross-current, amplitude)}``, m/s
LINEAR_POINTS = {"zero crab angle": (0.0, 0.05), "0.9 m/s cross-current": (0.9, 0.1)}
#: the check frequencies of :func:`linear_view`, rad/s
CHECK_OMEGAS = (0.01, 0.03, 0.1, 0.2)


def linear_view(vessel=None, points=LINEAR_POINTS, omegas=CHECK_OMEGAS, zetas=ZETAS):
    """The linearised cross-current -> cross-track transfer functions of both laws and gains at
    each operating point, and their check in simulation (:func:`sinusoid_response`).

    The heading loop is the autopilot's closed loop at the design speed
    (:func:`heading_loop`); the operating point (:func:`operating_point`) gives the plant
    gain, the heading offset, the ground speed and the input gain.

    Parameters
    ----------
    vessel : Vessel3DOF, optional
        Default: the Otter.
    points : dict
        ``{name: (mean cross-current, amplitude of its sinusoid)}``, m/s.
    omegas : sequence of float
        Check frequencies, rad/s.
    zetas : sequence of float
        Damping ratios of the gains (:func:`design_gains`).

    Returns
    -------
    (curves, checks, operating_points)
        ``curves``: ``{name: {"VFALOS, zeta = 1": TransferFunction, ...}}``; ``checks``:
        ``{name: DataFrame}`` of :func:`sinusoid_response` with the ``predicted`` gain and the
        relative ``error`` of the simulation against it; ``operating_points``: ``{name: dict}``.
    """
    from usvlos.vessels import Otter
    vessel = Otter() if vessel is None else vessel
    zetas = np.atleast_1d(np.asarray(zetas, dtype=float))
    gains = dict(zip(LAW_NAMES, design_gains(zetas)))
    H = heading_loop(vessel)
    laws = make_laws(zetas)
    curves, checks, ops = {}, {}, {}
    for name, (mean, amp) in points.items():
        op = operating_point(vessel, cross_current=mean)
        kw = {k: op[k] for k in ("plant_gain", "heading_offset", "ground_speed", "input_gain")}
        sim = sinusoid_response(vessel, laws, omegas, amp, mean_cross=mean)
        sim["predicted"] = [abs(disturbance_tf(r.law, gains[r.law][r.run], H, **kw)(1j * r.omega))
                            for r in sim.itertuples()]
        sim["error"] = sim["gain"] / sim["predicted"] - 1
        sim["zeta"] = zetas[sim["run"].to_numpy()]
        curves[name] = {f"{_LABEL[law]}, zeta = {z:g}": disturbance_tf(law, gains[law][j], H, **kw)
                        for j, z in enumerate(zetas) for law in LAW_NAMES}
        checks[name] = sim
        ops[name] = op
    return curves, checks, ops


# ----------------------------------------------------------------------------------------
# The regimes

def _line(length=6000.0):
    return _paths.Line(_LINE, (length, 0.0))


def _kw(vessel):
    """Time grid: the Otter at its default 20 Hz steps and 10 Hz guidance; the kinematic
    model (perfect heading, the nominal system) at 50 Hz. Both logged at 10 Hz."""
    if isinstance(vessel, Kinematic):
        return dict(dt=0.02, guidance_rate=50.0, log_rate=10.0)
    return {}


def _window_metrics(res, t_from, t_to=None):
    """RMS and max |y_e| of each run over ``t_from <= t <= t_to``."""
    t, ye = res["t"], res["y_e"]
    if t_to is not None:
        ye = np.where(t <= t_to + 1e-9, ye, np.nan)
    r = _rms(t, ye, t_start=t_from)
    m = (t >= t_from - 1e-9) & np.isfinite(ye)
    mx = np.max(np.where(m, np.abs(ye), -np.inf), axis=1)
    return r, mx


def _run_laws(vessel, path, zetas, case_columns, t_from, t_to=None, laws=None, **options):
    """Run both laws over the zeta batch; a long table with one row per law and run."""
    zetas = np.atleast_1d(np.asarray(zetas, dtype=float))
    laws = make_laws(zetas) if laws is None else laws
    out, results = [], {}
    for name, law in laws.items():
        res = simulate(vessel, path, law,
                       columns=("y_e", "psi", "u", "v") + tuple(type(law).states),
                       **{**_kw(vessel), **options})
        results[name] = res
        r, mx = _window_metrics(res, t_from, t_to)
        n = res.n_runs
        df = pd.DataFrame({"law": name, "vessel": vessel.name,
                           "zeta": np.broadcast_to(zetas, (n,)),
                           "rms_ye": r, "max_abs_ye": mx})
        for k, v in case_columns.items():
            df[k] = np.broadcast_to(np.asarray(v), (n,))
        out.append(df)
    return pd.concat(out, ignore_index=True), results


def step_change(vessel, speeds_after=(0.3, 0.6, 0.9), zetas=ZETAS, before=(0.3, math.radians(60)),
                direction_after=math.radians(-60), t_step=200.0, duration=600.0):
    """A step of the current, from ``before = (speed, direction)`` to each speed of
    ``speeds_after`` towards ``direction_after``, at ``t_step``, on a straight line towards
    north (directions NED: 60 deg pushes to starboard, -60 deg to port, so the crab angle
    changes sign). Metrics over ``t >= t_step``.

    Returns
    -------
    (table, results)
        ``table``: one row per law, zeta and speed (``rms_ye``, ``max_abs_ye``);
        ``results``: ``{speed: {law: Result}}`` (the zeta batch).

    Examples
    --------
    >>> tab, _ = step_change(Kinematic(), speeds_after=[0.6], zetas=[1.0], duration=400.0)
    >>> print(tab[["law", "rms_ye"]].round(3).to_string(index=False))
       law  rms_ye
    vfalos   0.506
    vfilos   0.482
    """
    tables, results = [], {}
    for v_after in speeds_after:
        check_nonnegative("speeds_after", v_after)
        t = np.array([0.0, t_step, t_step + 1e-3, duration + 10.0])
        cur = Current.from_table(t, [before[0], before[0], v_after, v_after],
                                 [before[1], before[1], direction_after, direction_after])
        case = {"regime": "step", "case": f"{v_after:.1f} m/s"}
        tab, res = _run_laws(vessel, _line(), zetas, case, t_step, duration=duration, current=cur,
                             initial=dict(u=SPEED, psi=0.0))
        tab["current_after"] = v_after
        tables.append(tab)
        results[v_after] = res
    return pd.concat(tables, ignore_index=True), results


def rotating_current(vessel, periods=(300.0, 600.0, 1200.0), speed=0.5, zetas=ZETAS,
                     turns=1.5):
    """A current of constant ``speed`` whose direction turns clockwise at ``2 pi / period``,
    on a straight line; metrics over the last full turn (``turns`` >= 1.5 turns in all).

    Returns
    -------
    (table, results)
        ``{period: {law: Result}}``.
    """
    if not turns >= 1.5:
        raise ValueError(f"turns={turns!r} must be >= 1.5 (the metrics use the last full turn "
                         "after half a turn of settling)")
    check_positive("speed", speed)
    tables, results = [], {}
    for T in periods:
        check_positive("periods", T)
        duration = _whole(turns * T)
        t = np.linspace(0.0, duration + 10.0, 2049)
        cur = Current.from_table(t, np.full(t.size, speed), 2.0 * math.pi * t / T)
        tab, res = _run_laws(vessel, _line(4.0 * SPEED * duration + 200.0), zetas,
                             {"regime": "rotating", "case": f"T = {T:.0f} s"},
                             duration - T, duration=duration, current=cur,
                             initial=dict(u=SPEED, psi=0.0))
        tab["period"] = T
        tables.append(tab)
        results[T] = res
    return pd.concat(tables, ignore_index=True), results


def gauss_markov(vessel, time_constants=(5.0, 20.0, 60.0, 200.0, 600.0), seeds=np.arange(32),
                 zetas=ZETAS, mean_speed=0.3, mean_direction=math.pi / 2, speed_std=0.15,
                 direction_std=math.radians(30.0), duration=1200.0, t_from=200.0):
    """Gauss-Markov currents (seeded, one batch over ``seeds`` per law and gain) on a
    straight line, over a range of correlation times; metrics over ``t >= t_from``.

    Returns
    -------
    table : DataFrame
        One row per law, zeta, time constant and seed (common random numbers: both laws see
        the same realisation of each seed).
    """
    seeds = np.asarray(seeds, dtype=np.int64)
    tables = []
    for zeta in np.atleast_1d(zetas):
        laws = make_laws(float(zeta))
        for tau in time_constants:
            cur = Current(speed=mean_speed, direction=mean_direction, speed_std=speed_std,
                          direction_std=direction_std, time_constant=tau)
            tab, _ = _run_laws(vessel, _line(), [float(zeta)],
                               {"regime": "gauss-markov", "case": f"tau = {tau:.0f} s"},
                               t_from, laws=laws, duration=duration, current=cur, seed=seeds,
                               initial=dict(u=SPEED, psi=0.0))
            tab["time_constant"] = tau
            tab["seed"] = np.tile(seeds, 2)
            tables.append(tab)
    return pd.concat(tables, ignore_index=True)


def circles(vessel, radii=(10.0, 20.0, 50.0), current_speeds=(0.3, 0.6), zetas=ZETAS,
            laps=6):
    """Clockwise circles in a current towards north: the crab angle the law must cancel
    varies periodically at ``U / R``. The batch runs over the current speeds; metrics over
    the last half of ``laps`` laps (at the speed through the water).

    Returns
    -------
    (table, results)
        ``{(radius, zeta): {law: Result}}``.
    """
    if not laps >= 2:
        raise ValueError(f"laps={laps!r} must be >= 2 (the metrics use the last half)")
    tables, results = [], {}
    cs = check_nonnegative("current_speeds", current_speeds)
    for R in radii:
        check_positive("radii", R)
        circle = _paths.Circle(center=(0.0, 0.0), radius=R, clockwise=True)
        duration = _whole(laps * 2.0 * math.pi * R / SPEED)
        for zeta in np.atleast_1d(zetas):
            tab, res = _run_laws(vessel, circle, [float(zeta)],
                                 {"regime": "circle", "case": f"R = {R:.0f} m"},
                                 duration / 2.0, laws=make_laws(float(zeta)), duration=duration,
                                 current=Current(speed=cs, direction=0.0),
                                 initial=dict(x=R, y=0.0, psi=math.pi / 2, u=SPEED))
            tab["radius"] = R
            tab["current"] = np.tile(cs, 2)
            tab["case"] = [f"R = {R:.0f} m, {c:.1f} m/s" for c in tab["current"]]
            tables.append(tab)
            results[(R, float(zeta))] = res
    return pd.concat(tables, ignore_index=True), results


def strong_current(vessel, speeds, directions=(math.pi / 2, 3 * math.pi / 4), zetas=ZETAS,
                   duration=600.0, t_from=300.0, threshold=1.0, beta_max=BETA_MAX):
    """Constant currents up to the strongest the vessel can take, on a straight line towards
    north (direction 90 deg: across the path; 135 deg: across and against).

    A run *follows* when it keeps ``|y_e| < threshold`` over ``t >= t_from`` and makes
    headway (``s`` grows by at least 10 m over that window). The batch is the grid
    directions x speeds, one call per law and gain.

    Returns
    -------
    (grid, limits)
        ``grid``: one row per law, zeta, direction and speed (``rms_ye``, ``max_abs_ye``,
        ``follows``); ``limits``: per law, zeta and direction, the largest grid speed up to
        which every run follows (``v_follow``) and the first that does not (``v_fail``, NaN
        if none fails).
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or np.any(np.diff(speeds) <= 0) or np.any(speeds < 0):
        raise ValueError(f"speeds={speeds!r} must be a 1-D increasing array of speeds >= 0")
    dirs = np.atleast_1d(np.asarray(directions, dtype=float))
    D, S = np.meshgrid(dirs, speeds, indexing="ij")
    cur = Current(speed=S.ravel(), direction=D.ravel())
    grids = []
    for zeta in np.atleast_1d(zetas):
        laws = make_laws(float(zeta), beta_max=beta_max)
        for name, law in laws.items():
            res = simulate(vessel, _line(), law, columns=["y_e", "s"], duration=duration,
                           current=cur, initial=dict(u=SPEED, psi=0.0), **_kw(vessel))
            r, mx = _window_metrics(res, t_from)
            t, s = res["t"], res["s"]
            m = t >= t_from - 1e-9
            s_from = np.nanmin(np.where(m, s, np.nan), axis=1)
            s_to = np.nanmax(np.where(m, s, np.nan), axis=1)
            follows = (mx < threshold) & (s_to - s_from > 10.0)
            grids.append(pd.DataFrame({"law": name, "vessel": vessel.name, "zeta": float(zeta),
                                       "direction_deg": np.round(np.rad2deg(D.ravel()), 9),
                                       "speed": S.ravel(), "rms_ye": r, "max_abs_ye": mx,
                                       "follows": follows}))
    grid = pd.concat(grids, ignore_index=True)
    rows = []
    for (name, zeta, d), g in grid.groupby(["law", "zeta", "direction_deg"], sort=False):
        ok = g.sort_values("speed")["follows"].to_numpy()
        n_ok = int(np.cumprod(ok).sum())
        rows.append(dict(law=name, zeta=zeta, direction_deg=d,
                         v_follow=speeds[n_ok - 1] if n_ok else np.nan,
                         v_fail=speeds[n_ok] if n_ok < speeds.size else np.nan))
    return grid, pd.DataFrame(rows)


def compare(table, keys=("regime", "vessel", "zeta", "case")):
    """VFALOS and VFILOS side by side: one row per case (mean over seeds where there are
    several), with ``ratio = rms_vfalos / rms_vfilos`` (< 1: adaptation wins), the winner
    (within 1 %: ``tie``) and, for seeded cases, the fraction of seeds VFALOS wins.

    Examples
    --------
    >>> t = pd.DataFrame({"law": ["vfalos", "vfilos"], "regime": "x", "vessel": "v",
    ...                   "zeta": 1.0, "case": "c", "rms_ye": [0.9, 1.0], "max_abs_ye": [2.0, 2.0]})
    >>> print(compare(t)[["ratio", "winner"]].to_string(index=False))
     ratio winner
       0.9 VFALOS
    """
    keys = list(keys)
    a = table[table["law"] == "vfalos"].reset_index(drop=True)
    i = table[table["law"] == "vfilos"].reset_index(drop=True)
    if len(a) != len(i):
        raise ValueError(f"table has {len(a)} VFALOS rows but {len(i)} VFILOS rows")
    both = a[keys].copy()
    both["rms_A"], both["rms_I"] = a["rms_ye"], i["rms_ye"]
    both["max_A"], both["max_I"] = a["max_abs_ye"], i["max_abs_ye"]
    both["A_wins"] = (a["rms_ye"] < i["rms_ye"]).astype(float)
    out = both.groupby(keys, sort=False).mean().reset_index()
    out["ratio"] = out["rms_A"] / out["rms_I"]
    out["winner"] = np.where(out["ratio"] < 0.99, "VFALOS",
                             np.where(out["ratio"] > 1.01, "VFILOS", "tie"))
    return out


def default_regimes():
    """The three cases of :func:`regimes_figure`: a circle where adaptation wins, a rotating
    current where it wins on the nominal model, and a step where integral action wins.

    Returns
    -------
    (results, runs, titles, t_window)
        The arguments of :func:`regimes_figure`.
    """
    from usvlos.vessels import Otter
    otter = Otter()
    _, circ = circles(otter, radii=[10.0], current_speeds=[0.6], zetas=[0.5])
    _, rot = rotating_current(Kinematic(), periods=[600.0], zetas=[1.0])
    _, step = step_change(otter, speeds_after=[0.9], zetas=[0.5])
    lap = 2.0 * math.pi * 10.0 / SPEED
    return ([circ[(10.0, 0.5)], rot[600.0], step[0.9]], [0, 0, 0],
            ["Otter, circle R = 10 m, 0.6 m/s current, $\\zeta$ = 0.5: VFALOS better",
             "nominal model, 0.5 m/s current turning once in 600 s, $\\zeta$ = 1: VFALOS better",
             "Otter, current step to 0.9 m/s at 200 s, $\\zeta$ = 0.5: VFILOS better"],
            [(3.0 * lap, 6.0 * lap), (300.0, 900.0), (150.0, 600.0)])


# ----------------------------------------------------------------------------------------
# Figures

def _plt():
    import matplotlib.pyplot as plt
    return plt


def bode_figure(curves, checks=None, omega=np.geomspace(1e-3, 2.0, 400),
                title_format="Otter, {}: cross-current to $y_e$"):
    """Bode magnitude of the cross-current -> cross-track error transfer functions, one panel
    per operating point, with the simulated gains as markers.

    Parameters
    ----------
    curves : dict, optional
        ``{panel name: {label: TransferFunction}}`` (labels starting with "VFALOS" or "VFILOS"
        take the law's colour; the second gain is drawn thinner), e.g. from
        :func:`linear_view`.
    checks : dict, optional
        ``{panel name: DataFrame}`` from :func:`sinusoid_response` (``law``, ``omega``,
        ``gain``), drawn as markers.
    omega : array
        Frequencies, rad/s.
    title_format : str
        Panel title, ``{}`` taking the panel name.
    """
    import control as ct

    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    with style():
        fig, axes = plt.subplots(1, len(curves), figsize=(DOUBLE, 2.9), squeeze=False,
                                 sharey=True)
        for ax, (name, tfs) in zip(axes[0], curves.items()):
            for j, (label, G) in enumerate(tfs.items()):
                law = "vfalos" if label.upper().startswith("VFALOS") else "vfilos"
                mag = np.abs(ct.frequency_response(G, omega).frdata[0, 0])
                st = dict(_STYLE[law])
                if j >= 2:
                    st["lw"] = 0.8
                    st["ls"] = ":" if law == "vfilos" else "-."
                ax.loglog(omega, mag, label=label.replace("zeta", r"$\zeta$"), **st)
            if checks is not None and name in checks:
                for law, mk in (("vfalos", "o"), ("vfilos", "x")):
                    c = checks[name][checks[name]["law"] == law]
                    ax.loglog(c["omega"], c["gain"], mk, color=_STYLE[law]["color"], ms=4,
                              mfc="none", label=f"{_LABEL[law]}, simulation")
            ax.set_xlabel(r"$\omega$ [rad/s]")
            ax.set_title(title_format.format(name))
        axes[0, 0].set_ylabel(r"$|y_e / v_c|$ [s]")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=3)
    return fig


def regimes_figure(results, runs=None, titles=None, t_window=None):
    """Cross-track error of both laws in a few cases, one panel each.

    Parameters
    ----------
    results : list of dict
        ``{law: Result}`` per panel, e.g. from :func:`default_regimes` (which gives all four
        arguments).
    runs : list of int
        The run (batch entry) shown in each panel.
    titles : list of str
    t_window : list of (float, float), optional
        Time range shown in each panel.
    """
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    with style():
        fig, axes = plt.subplots(len(results), 1, figsize=(DOUBLE, 1.5 * len(results)),
                                 squeeze=False)
        for k, (res, run, title) in enumerate(zip(results, runs, titles)):
            ax = axes[k, 0]
            for law, r in res.items():
                ax.plot(r["t"][run], r["y_e"][run], label=_LABEL[law], **_STYLE[law])
            ax.set_ylabel("$y_e$ [m]")
            ax.set_title(title)
            if t_window is not None:
                ax.set_xlim(*t_window[k])
        axes[-1, 0].set_xlabel("t [s]")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=2)
    return fig


#: the current speeds of the strong-current experiment on the Otter, m/s
STRONG_SPEEDS = tuple(round(0.1 * i, 6) for i in range(27))      # 0 to 2.6 m/s


def strong_current_figure(grid, threshold=1.0, linthresh=0.01):
    """Largest |y_e| (after the transient) against the current speed, per direction and gain,
    both laws; the dotted line is the following threshold.

    The axis is logarithmic above ``linthresh`` and linear below it (symlog), so that runs
    that follow the path exactly (0 m in a weak current) are drawn at 0, not clipped to a floor.

    Parameters
    ----------
    grid : DataFrame
        From :func:`strong_current`, e.g. of the Otter over :data:`STRONG_SPEEDS`.
    threshold : float
        The following threshold drawn, m.
    linthresh : float
        Where the axis turns from linear (below) to logarithmic (above), m.
    """
    from usvlos.plotting import DOUBLE, style
    plt = _plt()
    check_positive("linthresh", linthresh)
    dirs = list(dict.fromkeys(grid["direction_deg"]))
    with style():
        fig, axes = plt.subplots(1, len(dirs), figsize=(DOUBLE, 2.4), squeeze=False, sharey=True)
        for ax, d in zip(axes[0], dirs):
            for (law, zeta), g in grid[grid["direction_deg"] == d].groupby(["law", "zeta"],
                                                                         sort=False):
                st = dict(_STYLE[law])
                st["marker"] = "o" if zeta == 1.0 else "s"
                ax.plot(g["speed"], g["max_abs_ye"], ms=3,
                        label=rf"{_LABEL[law]}, $\zeta$ = {zeta:g}", **st)
            ax.set_yscale("symlog", linthresh=linthresh, linscale=0.5)
            ax.axhspan(0.0, linthresh, color="0.92", zorder=0, lw=0)
            ax.axhline(threshold, color="0.4", lw=0.8, ls=":")
            ax.set_xlabel("current speed [m/s]")
            ax.set_title(f"Otter at 1.5 m/s, current towards {d:.0f}° from the path")
        axes[0, 0].set_ylabel(r"max $|y_e|$ over $t \geq$ 300 s [m]" + "\n"
                              + f"(shaded: linear below {linthresh:g} m)")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=4)
    return fig
