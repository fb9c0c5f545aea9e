"""The law dispatcher used by the simulator's hot loop (numba; flat arrays and floats only).

``_law_step`` evaluates one law at one guidance update and advances its state by explicit
Euler over the guidance period ``dt`` (as the boat's 10 Hz loop does). State layout per run:
``st[0] = beta_hat`` (adaptive laws), ``st[1] = y_int`` (integral laws).
"""

from __future__ import annotations

import math

import numba

from usvlos.guidance.kernels import (_alos, _alos_rate, _ilos, _ilos_rate, _los,
                                     _nelson_line, _nelson_orbit, _tlos_delta, _vf_offset)

LOS_ID, ILOS_ID, ALOS_ID, TLOS_ID, VFILOS_ID, VFALOS_ID, NELSON_ID = range(7)
N_LAW_PARAMS = 6
N_LAW_STATE = 2


@numba.njit(cache=True)
def _law_step(law, p, st, gamma_p, kappa, y_e, U, beta_c, x, y, x_p, y_p, dt):
    """One guidance update. Returns (psi_d, chi_d, e_v); advances ``st`` in place.

    ``chi_d`` is the course over ground the law asks for (its LOS course, before any crab
    compensation); ``e_v`` the error the law regulates (``y_e`` except for vector fields).
    """
    if law == LOS_ID:
        psi_d = _los(gamma_p, y_e, p[0])
        return psi_d, psi_d, y_e
    if law == ILOS_ID:
        delta, sigma = p[0], p[1]
        psi_d = _ilos(gamma_p, y_e, st[1], delta, sigma)
        st[1] += dt * _ilos_rate(y_e, st[1], delta, sigma)
        return psi_d, _los(gamma_p, y_e, delta), y_e
    if law == ALOS_ID:
        delta, gamma, beta_max = p[0], p[1], p[2]
        psi_d = _alos(gamma_p, y_e, st[0], delta)
        st[0] = min(max(st[0] + dt * _alos_rate(y_e, delta, gamma), -beta_max), beta_max)
        return psi_d, _los(gamma_p, y_e, delta), y_e
    if law == TLOS_ID:
        if p[3] > 0.0 and abs(kappa) > p[4]:
            delta = p[0]
        else:
            delta = _tlos_delta(y_e, p[0], p[1], p[2])
        psi_d = _los(gamma_p, y_e, delta)
        return psi_d, psi_d, y_e
    if law == VFILOS_ID:
        delta, sigma = p[0], p[1]
        e_v = y_e - _vf_offset(kappa, p[2], p[3])
        psi_d = _ilos(gamma_p, e_v, st[1], delta, sigma)
        e = e_v + sigma * st[1]
        st[1] += dt * U * e_v / math.sqrt(e * e + delta * delta)
        return psi_d, _los(gamma_p, e_v, delta), e_v
    if law == VFALOS_ID:
        delta, gamma, beta_max = p[0], p[1], p[4]
        e_v = y_e - _vf_offset(kappa, p[2], p[3])
        psi_d = _alos(gamma_p, e_v, st[0], delta)
        st[0] = min(max(st[0] + dt * _alos_rate(e_v, delta, gamma), -beta_max), beta_max)
        return psi_d, _los(gamma_p, e_v, delta), e_v
    # NELSON_ID: course field, heading = course - measured crab angle when p[3] > 0
    if kappa == 0.0:
        chi_d = _nelson_line(gamma_p, y_e, p[0], p[2])
    else:
        rho = 1.0 / abs(kappa)
        lam = 1.0 if kappa > 0.0 else -1.0
        # centre of curvature lies on the starboard normal for kappa > 0
        cx = x_p - math.sin(gamma_p) / kappa
        cy = y_p + math.cos(gamma_p) / kappa
        d = math.hypot(x - cx, y - cy)
        gamma_c = math.atan2(y - cy, x - cx)
        chi_d = _nelson_orbit(gamma_c, d, rho, lam, p[1])
    psi_d = chi_d - beta_c if p[3] > 0.0 else chi_d
    return psi_d, chi_d, y_e
