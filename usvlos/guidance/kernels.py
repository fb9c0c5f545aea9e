"""The guidance laws as pure functions (``docs/theory.md`` section 3), one short unit per equation.

They take floats or numpy arrays (they are written with numpy ufuncs only), so they serve an
analysis as they are; numba compiles the same functions for the simulator's hot loop.

Sign conventions: ``y_e > 0`` to starboard of the path, ``kappa > 0`` for a starboard turn,
angles in radians. A law returns the desired heading ``psi_d``; rates are time derivatives
of the law's state (``beta_hat``, ``y_int``).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = [
    "los_heading",
    "ilos_heading",
    "ilos_rate",
    "alos_heading",
    "alos_rate",
    "tlos_lookahead",
    "vf_offset",
    "vf_radius",
    "vfalos_heading",
    "vfalos_rate",
    "vfilos_heading",
    "vfilos_rate",
    "nelson_line_course",
    "nelson_orbit_course",
    "speed_law",
    "lenes_speed_law",
    "l1_distance",
    "l1_course",
    "l1_lateral_acceleration",
]

#: ArduPilot's bounds in ``AP_L1_Control::update_waypoint``: the sine of the capture angle
#: Nu1 (45 deg), the smallest ground speed and L1 distance (m/s, m), the bound of Nu.
L1_SINE_CAPTURE, L1_U_MIN, L1_DIST_MIN, L1_NU_MAX = 0.7071, 0.1, 0.1, 1.5708


def los_heading(gamma_p, y_e, delta):
    """Lookahead-based LOS: ``psi_d = gamma_p - atan(y_e / Delta)``.

    Examples
    --------
    >>> print(f"{np.rad2deg(los_heading(0.0, 5.0, 5.0)):.1f}")
    -45.0
    """
    return gamma_p - np.arctan(y_e / delta)


def ilos_heading(gamma_p, y_e, y_int, delta, sigma):
    """Integral LOS (Borhaug, Pavlov and Pettersen 2008, eq. 12):
    ``psi_d = gamma_p - atan((y_e + sigma y_int) / Delta)``.

    Examples
    --------
    >>> print(f"{ilos_heading(0.0, 0.0, 0.0, 5.0, 0.05):.3f}")
    0.000
    """
    return gamma_p - np.arctan((y_e + sigma * y_int) / delta)


def ilos_rate(y_e, y_int, delta, sigma):
    """ILOS integrator ``y_int' = Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)`` (Borhaug
    2008, eq. 13): the rate vanishes far from the path (built-in anti-windup).

    Examples
    --------
    >>> print(f"{ilos_rate(1.0, 0.0, 5.0, 0.05):.4f}")
    0.1923
    """
    e = y_e + sigma * y_int
    return delta * y_e / (delta * delta + e * e)


def alos_heading(gamma_p, y_e, beta_hat, delta):
    """Adaptive LOS (Fossen 2023, IEEE TCST 31:2887; paper eq. 14):
    ``psi_d = gamma_p - beta_hat - atan(y_e / Delta)``.

    Examples
    --------
    >>> print(f"{alos_heading(0.0, 0.0, 0.1, 10.0):.3f}")
    -0.100
    """
    return gamma_p - beta_hat - np.arctan(y_e / delta)


def alos_rate(y_e, delta, gamma):
    """ALOS adaptation ``beta_hat' = gamma Delta y_e / sqrt(Delta^2 + y_e^2)`` (paper eq. 15).

    Examples
    --------
    >>> print(f"{alos_rate(10.0, 10.0, 0.001):.6f}")
    0.007071
    """
    return gamma * delta * y_e / np.sqrt(delta * delta + y_e * y_e)


def tlos_lookahead(y_e, delta_min, delta_max, k_delta):
    """Time-varying lookahead (Lekkas and Fossen 2012; Lenes 2019):
    ``Delta(y_e) = (Delta_max - Delta_min) exp(-k_Delta y_e^2) + Delta_min``.

    Examples
    --------
    >>> print(f"{tlos_lookahead(0.0, 1.0, 4.0, 1.0):.2f} {tlos_lookahead(3.0, 1.0, 4.0, 1.0):.2f}")
    4.00 1.00
    """
    return (delta_max - delta_min) * np.exp(-k_delta * y_e * y_e) + delta_min


def vf_offset(kappa, k, r_min):
    """Inward offset of the vector field, ``delta(kappa) = (2/pi) r_min atan(kappa / k)``.

    The paper's vector-field radius (eq. 18) written in signed curvature:
    ``r_v = r - delta``; odd in kappa, ``|delta| < r_min``, ``delta(0) = 0``.

    Examples
    --------
    >>> r = np.array([1.5, 3, 5, 10, 20, 50])
    >>> print(np.round(vf_offset(1 / r, 0.3, 1.0), 3))
    [0.731 0.533 0.374 0.205 0.105 0.042]
    """
    return (2.0 / np.pi) * r_min * np.arctan(kappa / k)


def vf_radius(r, k, r_min):
    """The paper's vector-field radius (eq. 18): ``r_v = atan(k r) (2/pi) r_min + (r - r_min)``.

    Examples
    --------
    >>> print(f"{vf_radius(10.0, 0.3, 1.0):.3f}")
    9.795
    """
    return np.arctan(k * r) * (2.0 / np.pi) * r_min + (r - r_min)


def vfalos_heading(gamma_p, y_e, kappa, beta_hat, delta, k, r_min):
    """VFALOS for both turn directions and straight lines (``docs/theory.md`` section 7):
    ``e_v = y_e - delta(kappa)``, ``psi_d = gamma_p - beta_hat - atan(e_v / Delta)``.

    On a straight line it is ALOS; on a counter-clockwise circle it is the paper's eq. 16
    (there ``e_v = d - r_v``); on a clockwise circle its mirror image.

    Examples
    --------
    >>> # counter-clockwise circle of radius 10 m, vessel on the path: it aims inside
    >>> print(f"{vfalos_heading(0.0, 0.0, -0.1, 0.0, 5.0, 0.3, 1.0):.4f}")
    -0.0409
    """
    e_v = y_e - vf_offset(kappa, k, r_min)
    return gamma_p - beta_hat - np.arctan(e_v / delta)


def vfalos_rate(y_e, kappa, delta, gamma, k, r_min):
    """VFALOS adaptation ``beta_hat' = gamma Delta e_v / sqrt(Delta^2 + e_v^2)`` (paper eq. 17
    in the form valid for both turn directions).

    Examples
    --------
    >>> print(f"{vfalos_rate(1.0, 0.0, 5.0, 0.002, 0.3, 1.0):.6f}")
    0.001961
    """
    e_v = y_e - vf_offset(kappa, k, r_min)
    return gamma * delta * e_v / np.sqrt(delta * delta + e_v * e_v)


def vfilos_heading(gamma_p, y_e, kappa, y_int, delta, sigma, k, r_min):
    """VFILOS (after Wang, Su, Wu et al. 2023, Ocean Eng. 285:115462; reconstructed, the
    original text was not available): the vector field with a Lekkas-Fossen integral,
    ``psi_d = gamma_p - atan((e_v + sigma y_int) / Delta)``.

    Examples
    --------
    >>> print(f"{vfilos_heading(0.0, 0.0, 0.0, 0.0, 5.0, 0.03, 0.3, 1.0):.3f}")
    0.000
    """
    e_v = y_e - vf_offset(kappa, k, r_min)
    return gamma_p - np.arctan((e_v + sigma * y_int) / delta)


def vfilos_rate(y_e, kappa, y_int, U, delta, sigma, k, r_min):
    """VFILOS integrator ``y_int' = U e_v / sqrt((e_v + sigma y_int)^2 + Delta^2)``.

    Examples
    --------
    >>> print(f"{vfilos_rate(1.0, 0.0, 0.0, 1.5, 5.0, 0.03, 0.3, 1.0):.4f}")
    0.2942
    """
    e_v = y_e - vf_offset(kappa, k, r_min)
    e = e_v + sigma * y_int
    return U * e_v / np.sqrt(e * e + delta * delta)


def nelson_line_course(gamma_p, y_e, k, chi_inf):
    """Nelson et al. (2007) straight-line vector field (NED):
    ``chi_d = gamma_p - chi_inf (2/pi) atan(k y_e)``.

    Examples
    --------
    >>> print(f"{nelson_line_course(0.0, 1e6, 0.2, np.pi / 2):.4f}")  # far away: chi_inf
    -1.5708
    """
    return gamma_p - chi_inf * (2.0 / np.pi) * np.arctan(k * y_e)


def nelson_orbit_course(gamma_c, d, rho, lam, k):
    """Nelson et al. (2007) orbit vector field (NED, ``lam = +1`` clockwise):
    ``chi_d = gamma_c + lam (pi/2 + atan(k (d - rho) / rho))``.

    Examples
    --------
    >>> print(f"{nelson_orbit_course(0.0, 10.0, 10.0, 1.0, 2.0):.4f}")  # on the orbit: tangent
    1.5708
    """
    return gamma_c + lam * (np.pi / 2 + np.arctan(k * (d - rho) / rho))


def speed_law(y_e, chi_err, u_max, u_min, y_max, chi_max):
    """The paper's speed law (eq. 30), implemented as written:
    ``U_d = max(U_max (1 - |y_e|/y_max - |chi_err|/chi_max) + U_min, U_min)``.

    As written its peak is ``U_max + U_min`` (on the path with no course error).

    Examples
    --------
    >>> print(f"{speed_law(0.0, 0.0, 1.5, 0.5, 5.0, np.pi / 2):.2f}")
    2.00
    """
    return np.maximum(u_max * (1.0 - np.abs(y_e) / y_max - np.abs(chi_err) / chi_max) + u_min,
                      u_min)


def lenes_speed_law(y_e, chi_err, u_max, u_min, y_max, chi_max):
    """Lenes (2019): ``U_d = max(U_max (1 - |y_e|/y_max - |chi_err|/chi_max), U_min)``
    (Lenes uses ``y_max = 5 m``, ``chi_max = pi/2``).

    Examples
    --------
    >>> print(f"{lenes_speed_law(0.0, 0.0, 1.5, 0.5, 5.0, np.pi / 2):.2f}")
    1.50
    """
    return np.maximum(u_max * (1.0 - np.abs(y_e) / y_max - np.abs(chi_err) / chi_max), u_min)


def l1_distance(U, period, damping):
    """ArduPilot's L1 distance ``L1 = damping period U / pi`` (m), with the ground speed ``U``
    taken as at least 0.1 m/s (``AP_L1_Control::update_waypoint``).

    Examples
    --------
    >>> print(f"{l1_distance(1.5, 20.0, 0.75):.4f}")
    7.1620
    """
    return damping * period * np.maximum(U, L1_U_MIN) / np.pi


def l1_course(gamma_p, y_e, U, period, damping, xtrack_i=0.0):
    """The bearing of ArduPilot's L1 point: ``chi_d = gamma_p + Nu1 + xtrack_i``.

    ``sin Nu1 = -y_e / max(L1, 0.1)`` limited to ``+-0.7071`` (a 45 deg capture angle);
    ArduPilot's cross-track error ``A_air % AB`` is ``-y_e`` in usvlos' sign (``y_e > 0``
    to starboard). ``xtrack_i`` is the cross-track integrator (``NAVL1_XTRACK_I``), rad.

    Examples
    --------
    >>> print(f"{np.rad2deg(l1_course(0.0, 3.0, 1.5, 20.0, 0.75)):.3f}")
    -24.764
    >>> print(f"{np.rad2deg(l1_course(0.0, 30.0, 1.5, 20.0, 0.75)):.3f}")   # capture limit
    -44.999
    """
    L1 = np.maximum(damping * period * np.maximum(U, L1_U_MIN) / np.pi, L1_DIST_MIN)
    sine = np.minimum(np.maximum(-y_e / L1, -L1_SINE_CAPTURE), L1_SINE_CAPTURE)
    return gamma_p + np.arcsin(sine) + xtrack_i


def l1_lateral_acceleration(gamma_p, y_e, chi, U, period, damping, xtrack_i=0.0):
    """ArduPilot's L1 lateral acceleration on a straight leg, ``a = 4 damping^2 U^2 sin(Nu) / L1``
    (m/s^2, ``> 0`` turning to starboard), and ``Nu`` (rad).

    ``Nu = Nu1 + Nu2``: ``Nu1`` the angle of the L1 point from the leg (:func:`l1_course`),
    ``Nu2 = atan2(sin(gamma_p - chi), cos(gamma_p - chi))`` the angle of the leg from the
    course over ground ``chi``; ``Nu`` is limited to ``+-pi/2`` (1.5708). The turn rate it
    asks for is ``a / U = 4 pi damping sin(Nu) / period``, whatever the speed.

    Examples
    --------
    >>> a, nu = l1_lateral_acceleration(0.0, 3.0, 0.0, 1.5, 20.0, 0.75)
    >>> print(f"{a:.4f} m/s^2, Nu = {np.rad2deg(nu):.3f} deg")
    -0.2961 m/s^2, Nu = -24.764 deg
    """
    nu1 = l1_course(gamma_p, y_e, U, period, damping, xtrack_i) - gamma_p
    nu = nu1 + np.arctan2(np.sin(gamma_p - chi), np.cos(gamma_p - chi))
    nu = np.minimum(np.maximum(nu, -L1_NU_MAX), L1_NU_MAX)
    Ug = np.maximum(U, L1_U_MIN)
    return 4.0 * damping * damping * Ug * Ug / l1_distance(U, period, damping) * np.sin(nu), nu


_nj = numba.njit(cache=True, inline="always")
_los = _nj(los_heading)
_ilos = _nj(ilos_heading)
_ilos_rate = _nj(ilos_rate)
_alos = _nj(alos_heading)
_alos_rate = _nj(alos_rate)
_tlos_delta = _nj(tlos_lookahead)
_vf_offset = _nj(vf_offset)
_nelson_line = _nj(nelson_line_course)
_nelson_orbit = _nj(nelson_orbit_course)
_speed_law = _nj(speed_law)
_lenes_speed_law = _nj(lenes_speed_law)
_l1_distance = _nj(l1_distance)
_l1_course = _nj(l1_course)
