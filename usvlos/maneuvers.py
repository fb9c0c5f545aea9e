"""Standard manoeuvres for model validation: turning circle, speed trial, zig-zag.

The propeller commands are applied open loop (turning circle, speed trial) or by a bang-bang
heading rule (zig-zag), integrated by the same RK4 kernel as the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from usvlos._lazy import pandas as pd
from usvlos._validate import check_finite, check_positive
from usvlos.vessels import Vessel3DOF, _f3dof

__all__ = ["Maneuver", "turning_circle", "speed_trial", "zigzag"]


@dataclass(frozen=True, eq=False)
class Maneuver:
    """A manoeuvre run: ``df`` (t, x, y, psi, u, v, r, n1, n2) and its steady figures.

    ``steady_speed`` (m/s), ``steady_yaw_rate`` (rad/s) and ``turning_radius`` (m, ``U / |r|``,
    inf on a straight course) average the last ``steady_fraction`` of the run;
    ``direction`` is ``"starboard"``, ``"port"`` or ``"straight"``.
    """

    df: pd.DataFrame
    steady_speed: float
    steady_yaw_rate: float
    turning_radius: float
    tactical_diameter: float

    @property
    def direction(self):
        if abs(self.steady_yaw_rate) < 1e-6:
            return "straight"
        return "starboard" if self.steady_yaw_rate > 0 else "port"


@numba.njit(cache=True, error_model="numpy")
def _rk4_open_loop(vp, s, n1c, n2c, cn, ce, h):
    """One classical RK4 step of the 3-DOF state ``s`` with the commands and the current
    (north, east) held."""
    psi, u, v, r, n1, n2 = s[2], s[3], s[4], s[5], s[6], s[7]
    h2 = 0.5 * h
    a = _f3dof(vp, psi, u, v, r, n1, n2, n1c, n2c, cn, ce, 0.0, 0.0, 0.0)
    b = _f3dof(vp, psi + h2 * a[2], u + h2 * a[3], v + h2 * a[4], r + h2 * a[5],
               n1 + h2 * a[6], n2 + h2 * a[7], n1c, n2c, cn, ce, 0.0, 0.0, 0.0)
    c = _f3dof(vp, psi + h2 * b[2], u + h2 * b[3], v + h2 * b[4], r + h2 * b[5],
               n1 + h2 * b[6], n2 + h2 * b[7], n1c, n2c, cn, ce, 0.0, 0.0, 0.0)
    d = _f3dof(vp, psi + h * c[2], u + h * c[3], v + h * c[4], r + h * c[5],
               n1 + h * c[6], n2 + h * c[7], n1c, n2c, cn, ce, 0.0, 0.0, 0.0)
    for j in range(8):
        s[j] += h / 6.0 * (a[j] + 2.0 * b[j] + 2.0 * c[j] + d[j])


@numba.njit(cache=True, error_model="numpy")
def _open_loop(vp, s0, n1c, n2c, dt, nsteps, zig, out):
    """Integrate with fixed commands; zig > 0: zig-zag (swap the commands at +-zig rad)."""
    s = s0.copy()
    a, b = n1c, n2c
    psi0 = s0[2]
    for k in range(nsteps + 1):
        out[k, 0] = k * dt
        for j in range(8):
            out[k, 1 + j] = s[j]
        if k == nsteps:
            break
        if zig > 0.0:
            e = s[2] - psi0
            if e > zig and a > b:
                a, b = b, a
            elif e < -zig and a < b:
                a, b = b, a
        _rk4_open_loop(vp, s, a, b, 0.0, 0.0, dt)


def _run(vessel, n, duration, dt, zig=0.0, initial_speed=0.0):
    if not isinstance(vessel, Vessel3DOF):
        raise ValueError(f"vessel={vessel!r}: manoeuvres need a Vessel3DOF model")
    check_positive("duration", duration)
    check_positive("dt", dt)
    n = check_finite("n", n)
    if n.shape != (2,):
        raise ValueError(f"n={n.tolist()!r} must be a pair (n1, n2) of shaft speeds")
    if np.any(n > vessel.n_max) or np.any(n < vessel.n_min):
        raise ValueError(f"n={tuple(n.tolist())} must lie in [{vessel.n_min:.2f}, "
                         f"{vessel.n_max:.2f}] rad/s")
    nsteps = int(round(duration / dt))
    out = np.zeros((nsteps + 1, 9))
    s0 = np.zeros(8)
    s0[3] = initial_speed
    _open_loop(vessel.params(), s0, float(n[0]), float(n[1]), float(dt), nsteps, zig, out)
    if not np.all(np.isfinite(out)):
        k = int(np.argmax(~np.all(np.isfinite(out), axis=1)))
        raise RuntimeError(f"the manoeuvre became non-finite at t = {k * dt:.3f} s (dt={dt})")
    return pd.DataFrame(out, columns=["t", "x", "y", "psi", "u", "v", "r", "n1", "n2"])


def _summary(df, steady_fraction):
    tail = df[df["t"] >= df["t"].iloc[-1] * (1.0 - steady_fraction)]
    U = float(np.hypot(tail["u"], tail["v"]).mean())
    r = float(tail["r"].mean())
    R = U / abs(r) if abs(r) > 1e-9 else math.inf
    # tactical diameter: lateral displacement when the heading has changed by 180 deg
    psi = df["psi"].to_numpy()
    turned = np.flatnonzero(np.abs(psi - psi[0]) >= math.pi)
    if turned.size:
        k = turned[0]
        h = psi[0]
        lat = -(df["x"].iloc[k] - df["x"].iloc[0]) * math.sin(h) + \
            (df["y"].iloc[k] - df["y"].iloc[0]) * math.cos(h)
        td = float(abs(lat))
    else:
        td = math.nan
    return U, r, R, td


def turning_circle(vessel, n=(100.0, 60.0), duration=200.0, dt=0.05, steady_fraction=0.25):
    """Turning circle from rest with fixed shaft speeds ``n = (n1, n2)`` (port, starboard).

    Returns
    -------
    Maneuver

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> m = turning_circle(Otter(), n=(100, 60))
    >>> print(f"R = {m.turning_radius:.2f} m at {m.steady_speed:.2f} m/s, to {m.direction}")
    R = 6.83 m at 1.86 m/s, to starboard
    """
    df = _run(vessel, n, duration, dt)
    return Maneuver(df, *_summary(df, steady_fraction))


def speed_trial(vessel, n=80.0, duration=120.0, dt=0.05, steady_fraction=0.25):
    """Straight run from rest with both shafts at ``n`` rad/s.

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> print(f"{speed_trial(Otter(), 80.0).steady_speed:.2f} m/s")
    1.83 m/s
    """
    df = _run(vessel, (n, n), duration, dt)
    return Maneuver(df, *_summary(df, steady_fraction))


def zigzag(vessel, n=(100.0, 60.0), angle=math.radians(20.0), duration=120.0, dt=0.05):
    """Zig-zag manoeuvre: swap the shaft speeds whenever the heading passes +-``angle``.

    Starts at the steady speed of the mean shaft speed. Returns a :class:`Maneuver` whose
    ``df`` shows the overshoot angles.

    Examples
    --------
    >>> from usvlos.vessels import Otter
    >>> z = zigzag(Otter(), angle=np.deg2rad(20))
    >>> print(f"first overshoot {np.rad2deg(z.df['psi'].max()) - 20:.1f} deg")
    first overshoot 4.8 deg
    """
    check_positive("angle", angle)
    u0 = speed_trial(vessel, 0.5 * (n[0] + n[1])).steady_speed
    df = _run(vessel, n, duration, dt, zig=float(angle), initial_speed=u0)
    return Maneuver(df, *_summary(df, 0.25))
