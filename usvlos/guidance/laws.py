"""The built-in guidance laws, each one declaration (see :mod:`usvlos.guidance.law`).

Each field may be a scalar or a 1-D array of length N (a batch of N runs). The heading and
rate functions call the pure functions of :mod:`usvlos.guidance.kernels` (their compiled
forms, ``_los`` ...), so that an analysis and the simulator share one formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usvlos.guidance.kernels import (
    _alos,
    _alos_rate,
    _ilos,
    _ilos_rate,
    _l1_course,
    _los,
    _nelson_line,
    _nelson_orbit,
    _tlos_delta,
    _vf_offset,
    vf_offset,
)
from usvlos.guidance.law import LAWS, GuidanceLaw, make_law, param, register

__all__ = ["LOS", "ILOS", "ALOS", "TLOS", "VFILOS", "VFALOS", "Nelson", "L1", "BUILTIN_LAWS",
           # re-exported from usvlos.guidance.law for the modules that import them from here
           "LAWS", "GuidanceLaw", "make_law"]

_BETA_MAX = math.radians(20.0)


def _check_vf_path(law, path):
    """Reject a path on which the vector-field radius r_v = r - delta(r) is <= 0."""
    kmax = float(path.max_curvature)
    if kmax == 0.0:
        return
    r = 1.0 / kmax
    r_v = r - vf_offset(kmax, np.asarray(law.k), np.asarray(law.r_min))
    if np.any(r_v <= 0):
        bad = np.atleast_1d(np.asarray(law.r_min) * np.ones_like(r_v))[np.atleast_1d(r_v <= 0)]
        kk = np.atleast_1d(np.asarray(law.k) * np.ones_like(r_v))[np.atleast_1d(r_v <= 0)]
        raise ValueError(f"{law.name}: r_min={float(bad[0])!r} (with k={float(kk[0])!r}) makes the "
                         f"vector-field radius r_v = {np.min(r_v):.3f} m <= 0 on the tightest "
                         f"arc of the path (r = {r:.3f} m); r_min must be smaller there")


@dataclass(frozen=True, eq=False)
class LOS(GuidanceLaw):
    """Lookahead-based LOS, ``psi_d = gamma_p - atan(y_e / Delta)`` (Fossen 2021, eq. 12.79).

    Examples
    --------
    >>> LOS(delta=5.0).delta
    5.0
    """

    delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead distance Delta, m")

    @staticmethod
    def heading(p, x, g):
        return _los(g.gamma_p, g.y_e, p.delta)


@dataclass(frozen=True, eq=False)
class ILOS(GuidanceLaw):
    """Integral LOS (Borhaug, Pavlov, Pettersen 2008). ``sigma`` in m/s; linearised it acts
    like ALOS with gain ``sigma / Delta^2`` (the default matches ALOS' gamma = 0.002 at
    Delta = 5 m).

    Examples
    --------
    >>> ILOS(delta=5.0, sigma=0.05).states
    ('y_int',)
    """

    delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead distance Delta, m")
    sigma: float = param(0.05, low=0.0, doc="integral gain sigma, m/s")
    states = ("y_int",)

    @staticmethod
    def heading(p, x, g):
        return (_ilos(g.gamma_p, g.y_e, x.y_int, p.delta, p.sigma),
                _los(g.gamma_p, g.y_e, p.delta), g.y_e)

    @staticmethod
    def rates(p, x, g):
        return _ilos_rate(g.y_e, x.y_int, p.delta, p.sigma)


@dataclass(frozen=True, eq=False)
class ALOS(GuidanceLaw):
    """Adaptive LOS (Fossen 2023), with the projection ``|beta_hat| <= beta_max``.

    Defaults are MSS's for the Otter (Delta = 10 m, gamma = 0.001).

    Examples
    --------
    >>> ALOS().delta, ALOS().gamma
    (10.0, 0.001)
    """

    delta: float = param(10.0, low=0.0, low_open=True, doc="lookahead distance Delta, m")
    gamma: float = param(0.001, low=0.0, doc="adaptation gain gamma, 1/(m s)")
    beta_max: float = param(_BETA_MAX, low=0.0, high=math.pi / 2, low_open=True, high_open=True,
                            doc="bound of the crab-angle estimate", unit="rad")
    states = ("beta_hat",)

    @staticmethod
    def heading(p, x, g):
        return (_alos(g.gamma_p, g.y_e, x.beta_hat, p.delta), _los(g.gamma_p, g.y_e, p.delta),
                g.y_e)

    @staticmethod
    def rates(p, x, g):
        return _alos_rate(g.y_e, p.delta, p.gamma)

    @staticmethod
    def limits(p):
        return ((-p.beta_max, p.beta_max),)


@dataclass(frozen=True, eq=False)
class TLOS(GuidanceLaw):
    """LOS with time-varying lookahead (Lekkas and Fossen 2012; Lenes 2019, defaults).

    ``arc_min=True`` uses ``Delta_min`` on the arcs of the path, as Lenes does: where
    ``|kappa| > kappa_arc`` (1/m). With the default ``kappa_arc = 0`` every curved segment
    counts as an arc, which on a sampled curve (every chord has some curvature) means the
    whole curve; a threshold such as half the curvature of the path's real arcs applies the
    rule on arcs only.

    Examples
    --------
    >>> TLOS().delta_max
    4.0
    >>> TLOS(kappa_arc=0.05).kappa_arc
    0.05
    """

    delta_min: float = param(1.0, low=0.0, low_open=True, doc="smallest lookahead, m")
    delta_max: float = param(4.0, low=0.0, low_open=True, doc="largest lookahead, m")
    k_delta: float = param(1.0, low=0.0, doc="decay of the lookahead with y_e^2, 1/m^2")
    arc_min: bool = param(True, doc="Delta = Delta_min on arcs (Lenes 2019)")
    kappa_arc: float = param(0.0, low=0.0, doc="curvature above which a segment is an arc, 1/m")

    def validate(self):
        if np.any(np.asarray(self.delta_max) < np.asarray(self.delta_min)):
            raise ValueError(f"TLOS: delta_max={self.delta_max!r} must be >= "
                             f"delta_min={self.delta_min!r}")

    @staticmethod
    def heading(p, x, g):
        if p.arc_min and abs(g.kappa) > p.kappa_arc:
            delta = p.delta_min
        else:
            delta = _tlos_delta(g.y_e, p.delta_min, p.delta_max, p.k_delta)
        return _los(g.gamma_p, g.y_e, delta)


@dataclass(frozen=True, eq=False)
class VFILOS(GuidanceLaw):
    """Vector-field integral LOS (after Wang et al. 2023; reconstructed, see
    :func:`usvlos.guidance.vfilos_heading`). ``sigma`` is dimensionless; linearised it acts
    like ALOS with gain ``sigma U / Delta^2`` (the default matches gamma = 0.002 at
    U = 1.5 m/s, Delta = 5 m).

    Examples
    --------
    >>> VFILOS().sigma
    0.0333
    """

    delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead distance Delta, m")
    sigma: float = param(0.0333, low=0.0, doc="integral gain sigma (dimensionless)")
    k: float = param(0.3, low=0.0, low_open=True, doc="vector-field gain k, 1/m")
    r_min: float = param(1.0, low=0.0, doc="vector-field radius parameter r_min, m")
    states = ("y_int",)

    def check_path(self, path):
        _check_vf_path(self, path)

    @staticmethod
    def heading(p, x, g):
        e_v = g.y_e - _vf_offset(g.kappa, p.k, p.r_min)
        return (_ilos(g.gamma_p, e_v, x.y_int, p.delta, p.sigma), _los(g.gamma_p, e_v, p.delta),
                e_v)

    @staticmethod
    def rates(p, x, g):
        e_v = g.y_e - _vf_offset(g.kappa, p.k, p.r_min)
        e = e_v + p.sigma * x.y_int
        return g.U * e_v / math.sqrt(e * e + p.delta * p.delta)


@dataclass(frozen=True, eq=False)
class VFALOS(GuidanceLaw):
    """Vector-field adaptive LOS (the paper, eqs. 16-18, in the form valid for both turn
    directions; ``docs/theory.md`` section 7), with the projection ``|beta_hat| <= beta_max``.

    Examples
    --------
    >>> law = VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    >>> law.states
    ('beta_hat',)
    """

    delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead distance Delta, m")
    gamma: float = param(0.002, low=0.0, doc="adaptation gain gamma, 1/(m s)")
    k: float = param(0.3, low=0.0, low_open=True, doc="vector-field gain k, 1/m")
    r_min: float = param(1.0, low=0.0, doc="vector-field radius parameter r_min, m")
    beta_max: float = param(_BETA_MAX, low=0.0, high=math.pi / 2, low_open=True, high_open=True,
                            doc="bound of the crab-angle estimate", unit="rad")
    states = ("beta_hat",)

    def check_path(self, path):
        _check_vf_path(self, path)

    @staticmethod
    def heading(p, x, g):
        e_v = g.y_e - _vf_offset(g.kappa, p.k, p.r_min)
        return (_alos(g.gamma_p, e_v, x.beta_hat, p.delta), _los(g.gamma_p, e_v, p.delta), e_v)

    @staticmethod
    def rates(p, x, g):
        e_v = g.y_e - _vf_offset(g.kappa, p.k, p.r_min)
        return _alos_rate(e_v, p.delta, p.gamma)

    @staticmethod
    def limits(p):
        return ((-p.beta_max, p.beta_max),)


@dataclass(frozen=True, eq=False)
class Nelson(GuidanceLaw):
    """Nelson et al. (2007) vector field: the straight-line field on lines (``k_line``, 1/m)
    and the orbit field on arcs (``k_orbit``, dimensionless). It asks for a course; with
    ``course=True`` the heading command subtracts the measured crab angle.

    Examples
    --------
    >>> Nelson().chi_inf == np.pi / 2
    True
    """

    k_line: float = param(0.2, low=0.0, low_open=True, doc="straight-line field gain, 1/m")
    k_orbit: float = param(2.0, low=0.0, low_open=True, doc="orbit field gain")
    chi_inf: float = param(math.pi / 2, low=0.0, high=math.pi / 2, low_open=True,
                           doc="approach angle far from a line", unit="rad")
    course: bool = param(True, doc="command the course (subtract the crab angle)")

    @staticmethod
    def heading(p, x, g):
        if g.kappa == 0.0:
            chi_d = _nelson_line(g.gamma_p, g.y_e, p.k_line, p.chi_inf)
        else:
            rho = 1.0 / abs(g.kappa)
            lam = 1.0 if g.kappa > 0.0 else -1.0
            # centre of curvature lies on the starboard normal for kappa > 0
            cx = g.x_p - math.sin(g.gamma_p) / g.kappa
            cy = g.y_p + math.cos(g.gamma_p) / g.kappa
            d = math.hypot(g.x - cx, g.y - cy)
            gamma_c = math.atan2(g.y - cy, g.x - cx)
            chi_d = _nelson_orbit(gamma_c, d, rho, lam, p.k_orbit)
        psi_d = chi_d - g.beta_c if p.course else chi_d
        return psi_d, chi_d, g.y_e


_XTRACK_I_BAND = math.radians(5.0)


@dataclass(frozen=True, eq=False)
class L1(GuidanceLaw):
    """ArduPilot's L1 controller as a heading law (Park, Deyst and How 2004, as ArduPilot
    implements it in ``libraries/AP_L1_Control/AP_L1_Control.cpp``, ``update_waypoint``,
    read at commit 002d3f08f63dbab209b7afd9c8098a9550f471e3; its Rover and boats steered
    with it before the S-curve navigator).

    ArduPilot computes the L1 distance ``L1 = damping period U / pi`` (``NAVL1_DAMPING``,
    ``NAVL1_PERIOD``, ``U`` the ground speed, at least 0.1 m/s), the angle ``Nu1`` of the
    L1 point from the leg, ``sin Nu1 = -y_e / L1`` limited to 45 deg, plus the cross-track
    integrator (``NAVL1_XTRACK_I``: ``Nu1 gain`` integrated while ``|Nu1| < 5 deg``, kept
    in ``+-0.1`` rad), and asks for the lateral acceleration
    ``a = 4 damping^2 U^2 sin(Nu) / L1`` with ``Nu = Nu1 + Nu2`` (``Nu2`` the angle of the
    leg from the velocity over ground, ``|Nu| <= pi/2``); Rover's steering controller
    turns ``a`` into the turn rate ``a / U = 4 pi damping sin(Nu) / period``, which a rate
    PID follows (:func:`usvlos.guidance.l1_lateral_acceleration` computes ``a``).

    In usvlos the law returns the course of the L1 point, ``chi_d = gamma_p + Nu1``
    (:func:`usvlos.guidance.l1_course`), and the heading ``psi_d = chi_d - beta_c``
    that gives that course over ground; the usvlos autopilot's heading loop
    ``r_d = k_psi ssa(psi_d - psi)`` (clipped to ``r_max``) stands in for ArduPilot's
    ``r = 4 pi damping sin(Nu) / period``: the two agree to first order in ``Nu`` when
    ``k_psi = 4 pi damping / period`` (0.471 rad/s at the defaults; the Otter's designed
    ``k_psi`` is 0.50). ArduPilot's other branches of ``update_waypoint`` (steering to the
    leg's start when behind it, to its end when 3 s past it) and its ``_prevent_indecision``
    are not modelled: usvlos follows the path by its closest point, where neither arises.

    Defaults are ``AP_L1_Control``'s (``PERIOD`` 20 s, ``DAMPING`` 0.75, ``XTRACK_I``
    0.02). The formulas in usvlos' signs: ``docs/theory.md`` section 3.10.

    Examples
    --------
    >>> law = L1(period=10.0)
    >>> psi_d = law.state().update(gamma_p=0.0, kappa=0.0, y_e=2.0, U=1.5, dt=0.1)
    >>> print(f"L1 = {0.75 * 10.0 * 1.5 / math.pi:.3f} m, psi_d = {math.degrees(psi_d):.2f} deg")
    L1 = 3.581 m, psi_d = -33.95 deg
    """

    period: float = param(20.0, low=0.0, low_open=True, doc="L1 period NAVL1_PERIOD, s")
    damping: float = param(0.75, low=0.0, low_open=True, doc="L1 damping ratio NAVL1_DAMPING")
    xtrack_i: float = param(0.02, low=0.0, doc="cross-track integrator gain NAVL1_XTRACK_I, 1/s")
    states = ("nu_i",)

    @staticmethod
    def heading(p, x, g):
        chi_d = _l1_course(g.gamma_p, g.y_e, g.U, p.period, p.damping, x.nu_i)
        return chi_d - g.beta_c, chi_d, g.y_e

    @staticmethod
    def rates(p, x, g):
        nu1 = _l1_course(g.gamma_p, g.y_e, g.U, p.period, p.damping, 0.0) - g.gamma_p
        if abs(nu1) < _XTRACK_I_BAND:
            return nu1 * p.xtrack_i
        return 0.0

    @staticmethod
    def limits(p):
        return ((-0.1, 0.1),)


#: the laws of the package, registered by name
BUILTIN_LAWS = (LOS, ILOS, ALOS, TLOS, VFILOS, VFALOS, Nelson)
for _cls in BUILTIN_LAWS:
    register(_cls)
#: ArduPilot's L1 controller, a baseline: registered by name ("l1") like the laws above, but
#: not (yet) among BUILTIN_LAWS, whose members each have stored reference runs
#: (``tests/fixtures/reference_runs.npz``)
register(L1)
