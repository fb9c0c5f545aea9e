"""Plain-Python transcriptions of the waypoint guidance of Fossen's MSS, for tests.

The slow, readable reference that a compiled waypoint mode is checked against (as the
naive module of stumpy is for its kernels): the leg switching, ALOS and ILOS updates of MSS's
``GNC/ALOSpsi.m`` and ``GNC/ILOSpsi.m`` and the discretised LOS observer of
``GNC/LOSobserver.m``, written from their equations, one call per guidance sample.
What the MSS functions do, and these too:

* The active leg runs from waypoint ``k`` to ``k + 1`` (past the last waypoint: on along
  the last leg's bearing). Each sample computes the leg's tangent ``pi_h``, the
  along-track and cross-track errors ``x_e, y_e`` from waypoint ``k``, and switches to the
  next leg when the along-track distance left, ``d - x_e``, is below ``R_switch``. The
  command of that sample still uses the leg it started on. ``R_switch`` larger than the
  shortest leg is refused.
* ALOS: ``psi_ref = pi_h - beta_hat - atan(y_e / Delta)``, then
  ``beta_hat += h gamma Delta y_e / sqrt(Delta^2 + y_e^2)`` (forward Euler, after the
  command). ILOS: ``psi_ref = pi_h - atan((y_e + kappa y_int) / Delta)``, then
  ``y_int += h Delta y_e / (Delta^2 + (y_e + kappa y_int)^2)``.
* Observer: ``T_f = 1 / (K_f + 2 sqrt(K_f) + 1)``; the angle advances by
  ``h (rate + K_f ssa(command - angle))`` and a first-order filter ``xi`` (pole
  ``exp(-h / T_f)``) of the previous angle gives ``rate = angle - xi``. The angle is not
  wrapped.
"""

from __future__ import annotations

import math

__all__ = ["MSSWaypointLOS", "los_observer"]


def _ssa(a):
    """``(a + pi) mod 2 pi - pi`` with a floored modulo, as MATLAB's ``mod``."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class MSSWaypointLOS:
    """Leg switching with ALOS or ILOS heading guidance, one ``step`` per sample."""

    def __init__(self, waypoints, delta, r_switch, h, *, gamma=None, kappa=None):
        self.wx = [float(p[0]) for p in waypoints]
        self.wy = [float(p[1]) for p in waypoints]
        legs = [math.hypot(self.wx[i + 1] - self.wx[i], self.wy[i + 1] - self.wy[i])
                for i in range(len(self.wx) - 1)]
        if r_switch > min(legs):
            raise ValueError(f"r_switch={r_switch!r} exceeds the shortest leg ({min(legs)!r} m)")
        if (gamma is None) == (kappa is None):
            raise ValueError("give gamma (ALOS) or kappa (ILOS), not both")
        self.delta, self.r_switch, self.h = float(delta), float(r_switch), float(h)
        self.gamma, self.kappa = gamma, kappa
        self.k = 0                      # active waypoint, 0-based (MSS: k - 1)
        self.estimate = 0.0             # beta_hat (ALOS) or y_int (ILOS)

    def _leg(self):
        n = len(self.wx)
        xk, yk = self.wx[self.k], self.wy[self.k]
        if self.k < n - 1:
            return xk, yk, self.wx[self.k + 1], self.wy[self.k + 1]
        bearing = math.atan2(self.wy[-1] - self.wy[-2], self.wx[-1] - self.wx[-2])
        return xk, yk, xk + 1e10 * math.cos(bearing), yk + 1e10 * math.sin(bearing)

    def step(self, x, y):
        """One sample: ``(psi_ref, y_e, estimate before the update, active index 0-based)``."""
        xk, yk, xn, yn = self._leg()
        pi_h = math.atan2(yn - yk, xn - xk)
        x_e = (x - xk) * math.cos(pi_h) + (y - yk) * math.sin(pi_h)
        y_e = -(x - xk) * math.sin(pi_h) + (y - yk) * math.cos(pi_h)
        d = math.sqrt((xn - xk) ** 2 + (yn - yk) ** 2)
        if d - x_e < self.r_switch and self.k < len(self.wx) - 1:
            self.k += 1
        est = self.estimate
        D = self.delta
        if self.gamma is not None:
            psi_ref = pi_h - est - math.atan(y_e / D)
            self.estimate = est + self.h * self.gamma * D * y_e / math.sqrt(D ** 2 + y_e ** 2)
        else:
            psi_ref = pi_h - math.atan((1.0 / D) * (y_e + self.kappa * est))
            self.estimate = est + self.h * D * y_e / (D ** 2 + (y_e + self.kappa * est) ** 2)
        return psi_ref, y_e, est, self.k


def los_observer(angle, rate, command, h, k_f):
    """One step of MSS's LOS observer: the new ``(angle, rate)``."""
    t_f = 1.0 / (k_f + 2.0 * math.sqrt(k_f) + 1.0)
    xi = angle - rate
    new_angle = angle + h * (rate + k_f * _ssa(command - angle))
    phi = math.exp(-h / t_f)
    xi = phi * xi + (1.0 - phi) * angle
    return new_angle, new_angle - xi
