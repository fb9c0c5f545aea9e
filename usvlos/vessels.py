"""Vessel models: Fossen's 3-DOF maneuvering model (the Otter) and the paper's kinematic model.

Frame and signs follow ``docs/theory.md`` sections 1 and 2: NED, ``nu = [u, v, r]``
(body-fixed velocities over ground), current through the relative velocity
``nu_r = nu - nu_c``, thrust ``tau_u = f1 + f2``, ``tau_r = (a/2)(f1 - f2)`` with ``f1`` the
port propeller (more port thrust turns to starboard).

The simulator never calls Python objects in its hot loop: each model compiles itself to a
flat ``float64`` parameter vector (``params()``) read by the numba kernels in this module
(``_f3dof``, ``_fkinematic``; ``_deriv_3dof`` is the array form for analysis).

References
----------
Fossen, T. I. (2021). *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
Wiley, eqs. 6.31-6.43 (3-DOF model with relative velocities), 6.126 (cross-flow drag).
Fossen's MSS ``otter.m`` (2026 inertia correction) for the Otter parameter values.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
from dataclasses import dataclass, field

import numba
import numpy as np

from usvlos._validate import check_finite, check_positive
from usvlos.paths import _ssa1

__all__ = [
    "VesselModel",
    "VESSELS",
    "register_vessel",
    "vessel_factory",
    "make_vessel",
    "check_contract",
    "Vessel3DOF",
    "Kinematic",
    "Otter",
    "hoerner_cd",
    "thrust",
    "shaft_speed",
]

G = 9.81
KNOT = 0.5144

# Hoerner's 2-D cross-flow drag coefficient versus B/(2T), digitised as in MSS/PVS Hoerner.m.
_HOERNER_X = np.array([0.0109, 0.1766, 0.3530, 0.4519, 0.4728, 0.4929, 0.4933, 0.5585, 0.6464,
                       0.8336, 0.9880, 1.3081, 1.6392, 1.8600, 2.3129, 2.6000, 3.0088, 3.4508,
                       3.7379, 4.0031])
_HOERNER_Y = np.array([1.9661, 1.9657, 1.8976, 1.7872, 1.5837, 1.2786, 1.2108, 1.0836, 0.9986,
                       0.8796, 0.8284, 0.7599, 0.6914, 0.6571, 0.6307, 0.5962, 0.5868, 0.5859,
                       0.5599, 0.5593])


def hoerner_cd(beam, draft):
    """2-D cross-flow drag coefficient from Hoerner's curve at ``beam / (2 draft)``.

    Parameters
    ----------
    beam, draft : float
        Beam and draft of the (pontoon) section, m.

    Returns
    -------
    float
        The drag coefficient, linearly interpolated in Hoerner's digitised curve.

    Examples
    --------
    >>> print(f"{hoerner_cd(0.25, 0.195):.3f}")
    1.004
    """
    check_positive("beam", beam)
    check_positive("draft", draft)
    return float(np.interp(beam / (2.0 * draft), _HOERNER_X, _HOERNER_Y))


# Layout of the flat parameter vector of a 3-DOF vessel (read by the kernels). Slot 0 is
# unused and 0 (it held a kind tag that nothing read): kept, so that the vectors of the
# 3-DOF models, and the fingerprints of the sweep stores made with them, stay the same.
(_P_UNUSED, P_MI11, P_MI22, P_MI23, P_MI33, P_M11, P_M22, P_M23, P_D11, P_D22, P_D33, P_DRQ,
 P_CF, P_L, P_NSTRIP, P_KPOS, P_KNEG, P_NMAX, P_NMIN, P_TN, P_YP, P_M33) = range(22)
# Kinematic model layout (shares P_YP).
P_TPSI, P_RMAX = 2, 3
N_VESSEL_PARAMS = 22
# Floating-point contraction and reassociation in the dynamics kernels; NaN and infinity keep
# their IEEE meaning (no 'nnan'/'ninf'), so a diverging run is still detected.
_FASTMATH = {"contract", "reassoc", "nsz", "arcp", "afn"}


class VesselModel:
    """What a vessel model declares for the simulator (the base of every model).

    A model is a frozen dataclass of its parameters with

    - ``params()``: its flat float parameter vector, read by its kernels;
    - ``derivatives`` (a numba kernel):
      ``(p, psi, u, v, r, n1, n2, n1_cmd, n2_cmd, current_n, current_e, tau_u, tau_v, tau_r,
      psi_d) -> d/dt [x, y, psi, u, v, r, n1, n2]``, integrated by the loop's RK4 with the
      inputs held over the step;
    - ``after_step`` (a numba kernel) ``(p, state, psi_d, current_n, current_e)``: refreshes
      derived entries of the state after a step, or None when nothing is derived (a dynamic
      model); the loop then needs to visit a run only at its guidance and log steps;
    - ``actuation``: ``"module:kernel"``, the kernel that turns the guidance into actuator
      commands at each guidance update,
      ``(p, controller_params, controller_state, state, psi_d, U_d, psi_measured, r_turn,
      current_n, current_e, dt) -> (n1_cmd, n2_cmd, tau_u, tau_r, r_d)``
      (for a 3-DOF vessel the autopilot of :mod:`usvlos.control`);
    - ``controller_design``: ``"module:function"`` giving the default controller parameters
      of a vessel (None: the model has no controller);
    - ``max_speed``, ``max_yaw_rate``, ``max_dt``: its envelope, and
      ``check_initial(states)``: refuses initial states outside it.

    The contract (class attributes, checked by :func:`check_contract` before the loop is
    compiled for the class; the loop, the log and the metrics follow from it):

    - ``STATES``: the names of the loop's eight state slots, in order; the first three are
      the position and heading ``x, y, psi`` (the loop projects them onto the path). The log
      shows the slots as its columns ``x, y, psi, u, v, r, n1, n2``, by position.
    - ``VELOCITY``: the names of the two slots that hold the body-axis surge and sway
      velocity, and ``VELOCITY_FRAME``: ``"ground"`` (over ground) or ``"water"`` (through
      the water: the loop adds the current). The loop's speed ``U`` and crab angle
      ``beta_c`` (the law's inputs, the log's ``U`` and ``beta_c``) are the velocity over
      ground computed from them.
    - ``INPUTS``: the names of the two actuation channels, the first two outputs of the
      actuation kernel (logged as ``n1_cmd``, ``n2_cmd``), and ``INPUT_UNIT`` their unit;
      ``FORCES``: whether its outputs ``tau_u, tau_r`` are the surge force and yaw moment the
      actuators produce.
    - What does not apply to a model is NaN in its results, for the reason
      :meth:`not_applicable` gives: the columns ``tau_u``, ``tau_r`` and the metric
      ``effort_tau_r`` without ``FORCES``; the metric ``tv_n`` (the total variation of the
      shaft-speed commands, rad/s) when the channels are not shaft speeds
      (``INPUT_UNIT != "rad/s"``).

    A model is known by name to :func:`make_vessel`, scenario files (``[vessel] model =
    "name"``) and the command line (``--vessel name``) once registered
    (:func:`register_vessel`), or as ``"package.module:factory"`` without registering.
    :func:`usvlos.testing.check_vessel` checks a model against its contract.
    """

    #: the names of the eight state slots, in order (the first three: ``x, y, psi``)
    STATES = ("x", "y", "psi", "u", "v", "r", "n1", "n2")
    #: the slots of the body-axis surge and sway velocity, and their frame
    VELOCITY = ("u", "v")
    VELOCITY_FRAME = "ground"
    #: the two actuation channels (logged as ``n1_cmd``, ``n2_cmd``) and their unit
    INPUTS = ("n1", "n2")
    INPUT_UNIT = "rad/s"
    #: whether the actuation's ``tau_u, tau_r`` are the actuators' surge force and yaw moment
    FORCES = True

    controller_design = None

    @classmethod
    def not_applicable(cls):
        """``{column or metric: reason}``: what the model's results show as NaN, and why.

        Examples
        --------
        >>> sorted(Kinematic.not_applicable())
        ['effort_tau_r', 'tau_r', 'tau_u', 'tv_n']
        >>> Vessel3DOF.not_applicable()
        {}
        """
        out = {}
        if not cls.FORCES:
            why = (f"the {cls.__name__} model's actuation produces no surge force or yaw "
                   "moment (FORCES = False)")
            out.update(tau_u=why, tau_r=why, effort_tau_r=why)
        if cls.INPUT_UNIT != "rad/s":
            out["tv_n"] = (f"the {cls.__name__} model's actuation channels {cls.INPUTS} are not "
                           f"shaft speeds (INPUT_UNIT = {cls.INPUT_UNIT!r}, not 'rad/s')")
        return out

    def controller_vector(self, controller=None):
        """The flat controller parameters the loop reads (the default design when None)."""
        if self.controller_design is None:
            if controller is not None:
                raise ValueError(f"controller={controller!r}: the {self.name} model has no "
                                 "autopilot; leave controller=None")
            return np.zeros(1)
        from usvlos._names import resolve
        return (controller or resolve(self.controller_design)(self)).params()

    def check_initial(self, states):
        """Raise ValueError if an initial state ``(N, 8)`` lies outside the model's range."""


@dataclass(frozen=True)
class Vessel3DOF(VesselModel):
    """Fossen's 3-DOF surge-sway-yaw model of a twin-propeller (differential thrust) vessel.

    ``M nu_r' + C(nu_r) nu_r + D(nu_r) nu_r = tau + tau_d`` with ``M`` the rigid-body plus
    added-mass matrix, ``C`` its Coriolis-centripetal matrix (Fossen 2021, eq. 6.43, which
    contains the Munk moment), linear damping plus quadratic yaw damping
    ``D33 (1 + yaw_quadratic |r|) r`` and cross-flow drag by strip theory in sway and yaw.
    Propellers: thrust ``k n |n|`` (``k_pos`` forward, ``k_neg`` astern), shaft speed limited
    to ``[n_min, n_max]`` and following its command with a first-order lag ``T_n``.

    Parameters
    ----------
    mass_matrix : tuple of tuples
        3x3 ``M = M_RB + M_A`` in surge, sway, yaw (kg, kg m, kg m^2), symmetric.
    surge_damping, sway_damping, yaw_damping : float
        Linear damping coefficients ``-X_u``, ``-Y_v``, ``-N_r`` (positive numbers).
    yaw_quadratic : float
        Factor of the quadratic yaw damping ``(1 + yaw_quadratic |r|)``, s/rad.
    length, draft, pontoon_beam : float
        Hull length, draft and beam of one pontoon for the cross-flow drag, m.
    crossflow_cd : float or None
        2-D cross-flow drag coefficient; None reads Hoerner's curve at
        ``pontoon_beam / (2 draft)``.
    rho : float
        Water density, kg/m^3.
    n_strips : int
        Number of strips of the cross-flow drag (stations ``-L/2 .. L/2``, ``n_strips + 1`` of them).
    k_pos, k_neg : float
        Thrust coefficients for positive and negative shaft speed, N s^2/rad^2.
    n_max, n_min : float
        Shaft speed limits, rad/s (``n_min < 0 < n_max``).
    shaft_time_constant : float
        First-order lag of the shaft speed, s.
    propeller_offset : float
        Lateral distance of each propeller from the centre line, m (``a = 2 * offset``).
    name : str
        Label used in tables and plots.
    """

    mass_matrix: tuple = ((85.28, 0.0, 0.0), (0.0, 162.5, 11.0), (0.0, 11.0, 40.49))
    surge_damping: float = 24.4 * G / (6.0 * KNOT)
    sway_damping: float = 162.5
    yaw_damping: float = 40.49
    yaw_quadratic: float = 10.0
    length: float = 2.0
    draft: float = 80.0 / 1025.0 / (2 * 0.4 * 0.25 * 2.0)
    pontoon_beam: float = 0.25
    crossflow_cd: float | None = None
    rho: float = 1025.0
    n_strips: int = 20
    k_pos: float = 0.02216 / 2
    k_neg: float = 0.01289 / 2
    n_max: float = math.sqrt(0.5 * 24.4 * G / (0.02216 / 2))
    n_min: float = -math.sqrt(0.5 * 13.6 * G / (0.01289 / 2))
    shaft_time_constant: float = 0.1
    propeller_offset: float = 0.395
    name: str = "Vessel3DOF"
    _cd: float = field(init=False, repr=False, compare=False)

    #: the kernels the simulation loop uses for this model (see :class:`VesselModel`)
    actuation = "usvlos.control:autopilot_kernel"
    controller_design = "usvlos.control:default_controller"

    def __post_init__(self):
        M = np.asarray(self.mass_matrix, dtype=float)
        if M.shape != (3, 3):
            raise ValueError(f"mass_matrix must be 3x3, got shape {M.shape}")
        check_finite("mass_matrix", M)
        if not np.allclose(M, M.T):
            raise ValueError(f"mass_matrix must be symmetric, got {M.tolist()}")
        if M[0, 1] != 0 or M[0, 2] != 0:
            raise ValueError("mass_matrix: surge must decouple from sway and yaw "
                             f"(M[0,1] = M[0,2] = 0), got {M[0].tolist()}")
        if np.any(np.linalg.eigvalsh(M) <= 0):
            raise ValueError(f"mass_matrix must be positive definite, got {M.tolist()}")
        object.__setattr__(self, "mass_matrix", tuple(tuple(float(x) for x in row) for row in M))
        for name in ("surge_damping", "sway_damping", "yaw_damping", "length", "draft",
                     "pontoon_beam", "rho", "k_pos", "k_neg", "n_max", "shaft_time_constant",
                     "propeller_offset"):
            check_positive(name, getattr(self, name))
        check_finite("yaw_quadratic", self.yaw_quadratic)
        if self.yaw_quadratic < 0:
            raise ValueError(f"yaw_quadratic={self.yaw_quadratic!r} must be >= 0")
        if not (isinstance(self.n_strips, (int, np.integer)) and self.n_strips >= 1):
            raise ValueError(f"n_strips={self.n_strips!r} must be an integer >= 1")
        check_finite("n_min", self.n_min)
        if self.n_min >= 0:
            raise ValueError(f"n_min={self.n_min!r} must be < 0 (astern limit)")
        if self.crossflow_cd is None:
            cd = hoerner_cd(self.pontoon_beam, self.draft)
        else:
            check_finite("crossflow_cd", self.crossflow_cd)
            if self.crossflow_cd < 0:
                raise ValueError(f"crossflow_cd={self.crossflow_cd!r} must be >= 0")
            cd = float(self.crossflow_cd)
        object.__setattr__(self, "_cd", cd)

    # -- derived quantities -------------------------------------------------------------
    @property
    def M(self):
        """Mass matrix as a numpy array."""
        return np.array(self.mass_matrix)

    @property
    def a(self):
        """Distance between the two propellers, m."""
        return 2.0 * self.propeller_offset

    @property
    def cd(self):
        """The cross-flow drag coefficient in use."""
        return self._cd

    @property
    def thrust_limits(self):
        """(f_min, f_max): the thrust of one propeller at ``n_min`` and ``n_max``, N."""
        return -self.k_neg * self.n_min ** 2, self.k_pos * self.n_max ** 2

    @property
    def max_speed(self):
        """Top speed in calm water, m/s: both propellers at ``n_max`` against the linear surge
        damping, ``2 f_max / D11`` (about 3.09 m/s for the Otter).

        Examples
        --------
        >>> print(f"{Otter().max_speed:.2f} m/s")
        3.09 m/s
        """
        return 2.0 * self.thrust_limits[1] / self.surge_damping

    @functools.cached_property
    def max_yaw_rate(self):
        """Largest steady yaw rate, rad/s (computed once per vessel): the full differential moment
        ``(a/2)(f_max - f_min)`` against the yaw damping and cross-flow drag, turning on the
        spot (``u = v = 0``).

        Examples
        --------
        >>> print(f"{Otter().max_yaw_rate:.3f} rad/s")
        0.357 rad/s
        """
        from usvlos._roots import brentq

        p = self.params()
        f_min, f_max = self.thrust_limits
        tau = self.propeller_offset * (f_max - f_min)

        def balance(r):
            return self.yaw_damping * (1.0 + self.yaw_quadratic * r) * r - _crossflow(p, 0.0, r)[1] - tau
        hi = tau / self.yaw_damping + 1.0
        return float(brentq(balance, 0.0, hi, xtol=1e-12))

    @functools.cached_property
    def max_dt(self):
        """Largest integration step accepted for this model, s (computed once per vessel).

        Twice the time constant of the fastest mode inside the vessel's envelope: the shaft
        lag ``T_n`` and the yaw mode at the largest yaw rate,
        ``1 / (M^-1_33 D33 (1 + 2 q r_max))``. Explicit RK4 is stable up to about 2.78 times
        that time constant; the factor 2 keeps a margin for the nonlinear terms. 0.2 s for
        the Otter, where the tests show RK4 converged.

        Examples
        --------
        >>> print(f"{Otter().max_dt:.3f} s")
        0.200 s
        """
        mi33 = np.linalg.inv(self.M)[2, 2]
        t_yaw = 1.0 / (mi33 * self.yaw_damping * (1.0 + 2.0 * self.yaw_quadratic * self.max_yaw_rate))
        return 2.0 * min(self.shaft_time_constant, t_yaw)

    def params(self):
        """The flat parameter vector read by the simulation kernels (a new array each call)."""
        return self._params.copy()

    @functools.cached_property
    def _params(self):
        """:meth:`params`, computed once per vessel (the model is frozen)."""
        p = np.zeros(N_VESSEL_PARAMS)
        M = self.M
        Mi = np.linalg.inv(M)
        p[P_MI11], p[P_MI22], p[P_MI23], p[P_MI33] = Mi[0, 0], Mi[1, 1], Mi[1, 2], Mi[2, 2]
        p[P_M11], p[P_M22], p[P_M23], p[P_M33] = M[0, 0], M[1, 1], M[1, 2], M[2, 2]
        p[P_D11], p[P_D22], p[P_D33] = self.surge_damping, self.sway_damping, self.yaw_damping
        p[P_DRQ] = self.yaw_quadratic
        p[P_CF] = 0.5 * self.rho * self.draft * self._cd * self.length / self.n_strips
        p[P_L] = self.length
        p[P_NSTRIP] = self.n_strips
        p[P_KPOS], p[P_KNEG] = self.k_pos, self.k_neg
        p[P_NMAX], p[P_NMIN] = self.n_max, self.n_min
        p[P_TN] = self.shaft_time_constant
        p[P_YP] = self.propeller_offset
        p.flags.writeable = False
        return p

    def check_initial(self, states):
        for j, key in ((6, "n1"), (7, "n2")):
            bad = (states[:, j] > self.n_max) | (states[:, j] < self.n_min)
            if np.any(bad):
                raise ValueError(f"initial[{key!r}]={states[bad, j][0]!r} must lie in the shaft "
                                 f"speed range [{self.n_min:.2f}, {self.n_max:.2f}] rad/s")

    def state_derivative(self, state, n_cmd, current=(0.0, 0.0), tau_d=(0.0, 0.0, 0.0)):
        """State derivative of one vessel (a convenience for analysis; not used in the loop).

        Parameters
        ----------
        state : array_like, shape (8,)
            ``[x, y, psi, u, v, r, n1, n2]``.
        n_cmd : array_like, shape (2,)
            Commanded shaft speeds (port, starboard), rad/s.
        current : (float, float)
            Current velocity in NED (north, east), m/s.
        tau_d : (float, float, float)
            Disturbance force/moment in body axes (N, N, N m).

        Examples
        --------
        >>> d = Otter().state_derivative([0, 0, 0, 1.829, 0, 0, 80, 80], [80, 80])
        >>> print(f"{d[3]:+.4f} m/s^2")  # near steady: thrust balances linear surge damping
        -0.0003 m/s^2
        """
        out = np.zeros(8)
        s = np.asarray(state, dtype=float)
        _deriv_3dof(self.params(), s, float(n_cmd[0]), float(n_cmd[1]), float(current[0]),
                    float(current[1]), float(tau_d[0]), float(tau_d[1]), float(tau_d[2]), out)
        return out


def Otter(payload=25.0, **overrides):
    """The Otter USV of Maritime Robotics, parameters as in Fossen's MSS (2026 inertia fix).

    Uses the surge-sway-yaw block of MSS's 2026 mass matrix (rigid body about the combined
    centre of gravity plus added mass, 25 kg payload), ``X_u = -24.4 g / U_max`` with
    ``U_max = 6 kn``, ``Y_v = -M22 / T_sway``, ``N_r = -M33 / T_yaw`` (``T_sway = T_yaw = 1 s``),
    quadratic yaw damping factor ``1 + 10 |r|``, cross-flow drag with Hoerner's coefficient at
    ``B_pont / (2 T)``, the bollard-pull thrust curves and shaft limits of MSS.

    Only the 25 kg payload of the published mass matrix is available; any other payload is
    refused rather than silently approximated. Any field of :class:`Vessel3DOF` may be
    overridden by keyword.

    Examples
    --------
    >>> otter = Otter()
    >>> print(f"a = {otter.a:.2f} m, Cd = {otter.cd:.3f}, n in [{otter.n_min:.1f}, {otter.n_max:.1f}] rad/s")
    a = 0.79 m, Cd = 1.004, n in [-101.7, 103.9] rad/s
    """
    if payload != 25.0:
        raise ValueError(f"payload={payload!r}: only the published 25 kg payload mass matrix is "
                         "available; build Vessel3DOF(mass_matrix=...) for another loading")
    kw = dict(name="Otter")
    kw.update(overrides)
    return Vessel3DOF(**kw)


@dataclass(frozen=True)
class Kinematic(VesselModel):
    """The paper's kinematic differential-thrust model (paper eqs. 1-6), the nominal system.

    ``u = (u1 + u2) / 2``, ``r = (u1 - u2) / a``, ``v = 0`` through the water; ground velocity
    adds the current. The heading follows the guidance either perfectly
    (``heading_time_constant=None``: ``psi = psi_d`` at every guidance update, the assumption
    of the paper's Theorem 1) or through a first-order loop
    ``r = clip(ssa(psi_d - psi) / T_psi, -r_max, r_max)``; the surge speed equals the desired
    speed. In the log, ``n1`` and ``n2`` hold ``u1`` and ``u2``.

    Parameters
    ----------
    propeller_spacing : float
        ``a``, the distance between the propellers, m.
    heading_time_constant : float or None
        ``T_psi`` in s, or None for perfect heading tracking.
    max_yaw_rate : float
        ``r_max``, rad/s (used with a finite ``heading_time_constant``).

    Examples
    --------
    >>> Kinematic().a
    0.79
    """

    propeller_spacing: float = 0.79
    heading_time_constant: float | None = None
    max_yaw_rate: float = 0.5
    name: str = "Kinematic"

    actuation = "usvlos.vessels:_kinematic_actuate"
    #: the actuation channels are the propeller speeds u1, u2 (m/s), and there are no forces
    INPUTS = ("u1", "u2")
    INPUT_UNIT = "m/s"
    FORCES = False

    def __post_init__(self):
        check_positive("propeller_spacing", self.propeller_spacing)
        if self.heading_time_constant is not None:
            check_positive("heading_time_constant", self.heading_time_constant)
        check_positive("max_yaw_rate", self.max_yaw_rate)

    @property
    def a(self):
        return self.propeller_spacing

    @property
    def max_speed(self):
        """None: the kinematic model sails at any desired speed."""
        return None

    @property
    def max_dt(self):
        """Twice the heading time constant (RK4 margin, as for 3-DOF models); no limit with
        perfect heading tracking."""
        return math.inf if self.heading_time_constant is None else 2.0 * self.heading_time_constant

    def params(self):
        p = np.zeros(N_VESSEL_PARAMS)
        p[P_TPSI] = 0.0 if self.heading_time_constant is None else self.heading_time_constant
        p[P_RMAX] = self.max_yaw_rate
        p[P_YP] = 0.5 * self.propeller_spacing
        return p


# ----------------------------------------------------------------------------------------
# Kernels (numba). Everything below takes flat arrays and floats only.

# cos and sin without a library call, so that a loop over runs can be vectorised: the
# argument is reduced by multiples of pi/2 (Cody and Waite: pi/2 in three parts, the first two
# with 33 significant bits, so that q * part is exact for |q| < 2**20, i.e. |x| < 1.6e6 rad),
# then fdlibm's minimax polynomials (__kernel_sin, __kernel_cos) on [-pi/4, pi/4]; within a
# few units in the last place of the C library's values.
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624879595063154e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@numba.njit(cache=True, error_model="numpy", inline="always")
def _sincos(x):
    """``(cos x, sin x)`` from polynomials, branch-free (see the comment above)."""
    q = np.floor(x * 0.63661977236758134308 + 0.5)      # nearest multiple of pi/2
    r = ((x - q * _PIO2_1) - q * _PIO2_2) - q * _PIO2_3
    z = r * r
    sn = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    cs = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    m = q - 4.0 * np.floor(0.25 * q)                    # quadrant 0..3
    odd = (m == 1.0) or (m == 3.0)
    s0 = cs if odd else sn
    c0 = sn if odd else cs
    s1 = -s0 if m >= 2.0 else s0
    c1 = -c0 if (m == 1.0 or m == 2.0) else c0
    return c1, s1


@numba.njit(cache=True, fastmath=_FASTMATH, error_model="numpy", inline="always")
def _thrust(n, k_pos, k_neg):
    """Propeller thrust k n|n| with k_pos for n > 0 and k_neg otherwise (branch-free: a
    select, which the compiler keeps out of the branch predictor)."""
    k = k_pos if n > 0.0 else -k_neg
    return k * n * n


def thrust(vessel, n):
    """Thrust of one propeller at shaft speed ``n`` (array or scalar), N.

    Examples
    --------
    >>> print(f"{thrust(Otter(), 80.0):.2f} N")
    70.91 N
    """
    n = np.asarray(n, dtype=float)
    f = np.where(n > 0, vessel.k_pos * n * n, -vessel.k_neg * n * n)
    return float(f) if f.ndim == 0 else f


def shaft_speed(vessel, f):
    """Inverse of :func:`thrust`: the shaft speed that gives thrust ``f``, rad/s.

    Examples
    --------
    >>> print(f"{shaft_speed(Otter(), thrust(Otter(), -50.0)):.3f}")
    -50.000
    """
    f = np.asarray(f, dtype=float)
    n = np.where(f > 0, np.sqrt(np.abs(f) / vessel.k_pos), -np.sqrt(np.abs(f) / vessel.k_neg))
    return float(n) if n.ndim == 0 else n


@numba.njit(cache=True, error_model="numpy")
def _crossflow_strips(p, vr, r):
    """Cross-flow drag by strip theory, summed strip by strip (the reference form).

    Stations ``x_j = -L/2 + j L/n``, ``j = 0..n``; relative sway speed ``w = v_r + x r``;
    ``Y = -sum c |w| w``, ``N = -sum c x |w| w`` with ``c = rho T C_d dx / 2``.
    """
    n = int(p[P_NSTRIP])
    L = p[P_L]
    dx = L / n
    Y = 0.0
    N = 0.0
    for j in range(n + 1):
        xl = -0.5 * L + j * dx
        w = vr + xl * r
        q = abs(w) * w
        Y -= q
        N -= xl * q
    return p[P_CF] * Y, p[P_CF] * N


@numba.njit(cache=True, fastmath=_FASTMATH, error_model="numpy", inline="always")
def _power_sums(m):
    """sum_{j=0}^{m-1} j^k for k = 0..3."""
    s1 = m * (m - 1) / 2.0
    s2 = (m - 1) * m * (2 * m - 1) / 6.0
    return float(m), s1, s2, s1 * s1


@numba.njit(cache=True, fastmath=_FASTMATH, error_model="numpy", inline="always")
def _strip_sums(a, b, x0, h, j0, j1):
    """sum over j in [j0, j1) of w^2 and x w^2 with w = a + b j, x = x0 + h j (0 if empty)."""
    A0, A1, A2, A3 = _power_sums(j1)
    B0, B1, B2, B3 = _power_sums(j0)
    S0, S1, S2, S3 = A0 - B0, A1 - B1, A2 - B2, A3 - B3
    w2 = a * a * S0 + 2.0 * a * b * S1 + b * b * S2
    xw2 = (x0 * a * a * S0 + (2.0 * x0 * a * b + h * a * a) * S1
           + (x0 * b * b + 2.0 * a * b * h) * S2 + h * b * b * S3)
    some = j1 > j0
    return (w2 if some else 0.0), (xw2 if some else 0.0)


@numba.njit(cache=True, fastmath=_FASTMATH, error_model="numpy", inline="always")
def _crossflow(p, vr, r):
    """Cross-flow drag, the same strip sum as :func:`_crossflow_strips` in closed form.

    ``w_j = a + b j`` changes sign at most once along the hull, at strip ``js``: the strips
    below it have one sign (negative if ``b >= 0``) and those from it on the other, so the sum
    splits into two runs, each a polynomial in ``j`` summed with Faulhaber's formulas: about
    30 operations instead of a loop over the strips (the simulator's hottest function). The
    code has no branches (selects only): the sign of ``r`` changes often along a run and a
    mispredicted branch here cost more than the arithmetic. ``js`` is clamped to ``[0, n+1]``
    as a float before it becomes an integer, so a tiny ``r`` (``|a / b|`` beyond the integer
    range) cannot overflow the conversion and flip the drag's sign.
    """
    n = int(p[P_NSTRIP])
    L = p[P_L]
    h = L / n
    x0 = -0.5 * L
    a = vr + x0 * r
    b = h * r
    m = n + 1
    mf = float(m)
    q = -a / b
    j_up = min(max(np.ceil(q), 0.0), mf)            # b > 0: w >= 0 from j_up on
    j_down = min(max(np.floor(q) + 1.0, 0.0), mf)   # b < 0: w >= 0 below j_down
    j_flat = 0.0 if a >= 0.0 else mf                # b = 0: one sign, that of a
    js = int(j_up if b > 0.0 else (j_down if b < 0.0 else j_flat))
    lo_w2, lo_xw2 = _strip_sums(a, b, x0, h, 0, js)
    up_w2, up_xw2 = _strip_sums(a, b, x0, h, js, m)
    rising = b >= 0.0
    pos_w2 = up_w2 if rising else lo_w2
    neg_w2 = lo_w2 if rising else up_w2
    pos_xw2 = up_xw2 if rising else lo_xw2
    neg_xw2 = lo_xw2 if rising else up_xw2
    c = p[P_CF]
    return -c * (pos_w2 - neg_w2), -c * (pos_xw2 - neg_xw2)


@numba.njit(cache=True, fastmath=_FASTMATH, error_model="numpy", inline="always")
def _f3dof(p, psi, u, v, r, n1, n2, n1c, n2c, cn, ce, td_u, td_v, td_r):
    """d/dt of [x, y, psi, u, v, r, n1, n2] for the 3-DOF model (``docs/theory.md`` section 2).

    Scalars in, a tuple out (keeps the RK4 stages in registers).
    """
    cpsi, spsi = _sincos(psi)
    # current in body axes and its body-frame derivative (irrotational, constant in NED)
    uc = cn * cpsi + ce * spsi
    vc = -cn * spsi + ce * cpsi
    ur = u - uc
    vr = v - vc
    # propellers (shaft speeds are states; limits are applied to the commands)
    T1 = _thrust(n1, p[P_KPOS], p[P_KNEG])
    T2 = _thrust(n2, p[P_KPOS], p[P_KNEG])
    tau_u = T1 + T2 + td_u
    tau_r = p[P_YP] * (T1 - T2) + td_r
    # Coriolis-centripetal C(nu_r) nu_r (Fossen 2021, eq. 6.43; contains the Munk moment)
    m11 = p[P_M11]
    m22 = p[P_M22]
    m23 = p[P_M23]
    cx = -(m22 * vr + m23 * r) * r
    cy = m11 * ur * r
    cr = (m22 - m11) * ur * vr + m23 * ur * r
    # damping: linear + quadratic yaw + cross-flow
    yc, nc = _crossflow(p, vr, r)
    fx = tau_u - cx - p[P_D11] * ur
    fy = td_v - cy - p[P_D22] * vr + yc
    fr = tau_r - cr - p[P_D33] * (1.0 + p[P_DRQ] * abs(r)) * r + nc
    tn = p[P_TN]
    return (u * cpsi - v * spsi,
            u * spsi + v * cpsi,
            r,
            p[P_MI11] * fx + r * vc,
            p[P_MI22] * fy + p[P_MI23] * fr - r * uc,
            p[P_MI23] * fy + p[P_MI33] * fr,
            (n1c - n1) / tn,
            (n2c - n2) / tn)


@numba.njit(cache=True, error_model="numpy")
def _deriv_3dof(p, s, n1c, n2c, cn, ce, td_u, td_v, td_r, out):
    """Array form of :func:`_f3dof`: writes d/dt of the state ``s`` into ``out``."""
    d = _f3dof(p, s[2], s[3], s[4], s[5], s[6], s[7], n1c, n2c, cn, ce, td_u, td_v, td_r)
    for j in range(8):
        out[j] = d[j]


@numba.njit(cache=True, error_model="numpy")
def _kinematic_yaw_rate_psi(p, psi, psi_d):
    """Yaw rate of the kinematic model: first-order heading loop, or 0 with perfect heading."""
    if p[P_TPSI] <= 0.0:
        return 0.0
    d = _ssa1(psi_d - psi)
    r = d / p[P_TPSI]
    rmax = p[P_RMAX]
    return min(max(r, -rmax), rmax)


@numba.njit(cache=True, error_model="numpy")
def _fkinematic(p, psi, u1, u2, psi_d, cn, ce):
    """d/dt of (x, y, psi) for the kinematic model (paper eqs. 1-6); u1, u2 held."""
    uw = 0.5 * (u1 + u2)
    return (uw * math.cos(psi) + cn, uw * math.sin(psi) + ce,
            _kinematic_yaw_rate_psi(p, psi, psi_d))


@numba.njit(cache=True, error_model="numpy")
def _kinematic_outputs(p, s, psi_d, cn, ce):
    """Refresh u, v (ground velocity in body axes) and r of the kinematic state in place."""
    c = math.cos(s[2])
    sn = math.sin(s[2])
    s[3] = 0.5 * (s[6] + s[7]) + cn * c + ce * sn
    s[4] = -cn * sn + ce * c
    s[5] = _kinematic_yaw_rate_psi(p, s[2], psi_d)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _f3dof_model(p, psi, u, v, r, n1, n2, n1c, n2c, cn, ce, td_u, td_v, td_r, psi_d):
    """The 3-DOF model's ``derivatives`` kernel (:class:`VesselModel`): ``_f3dof``."""
    return _f3dof(p, psi, u, v, r, n1, n2, n1c, n2c, cn, ce, td_u, td_v, td_r)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _kinematic_derivatives(p, psi, u, v, r, n1, n2, n1c, n2c, cn, ce, td_u, td_v, td_r, psi_d):
    """The kinematic model's ``derivatives`` kernel: (x, y, psi) move, the propeller speeds
    ``u1 = n1``, ``u2 = n2`` are held, ``u, v, r`` are outputs (see ``_kinematic_outputs``)."""
    a = _fkinematic(p, psi, n1, n2, psi_d, cn, ce)
    return a[0], a[1], a[2], 0.0, 0.0, 0.0, 0.0, 0.0


@numba.njit(cache=True, error_model="numpy")
def _kinematic_actuate(p, cp, cs, s, psi_d, U_d, psi_m, r_turn, cn, ce, dt):
    """The kinematic model's actuation: perfect heading (``psi = psi_d``) or the heading
    loop's yaw rate, and the propeller speeds ``u1,2 = U_d +- (a/2) r``."""
    if p[P_TPSI] <= 0.0:
        s[2] = psi_d
        r_d = 0.0
    else:
        r_d = s[5]
    half_a = p[P_YP]
    n1c = U_d + half_a * r_d
    n2c = U_d - half_a * r_d
    s[6] = n1c
    s[7] = n2c
    _kinematic_outputs(p, s, psi_d, cn, ce)
    return n1c, n2c, 0.0, 0.0, r_d


Vessel3DOF.derivatives = staticmethod(_f3dof_model)
Vessel3DOF.after_step = None            # a dynamic model derives nothing after a step
Kinematic.derivatives = staticmethod(_kinematic_derivatives)
Kinematic.after_step = staticmethod(_kinematic_outputs)


# ----------------------------------------------------------------------------------------
# The contract and the registry

_FRAMES = ("ground", "water")


def check_contract(cls):
    """Refuse a vessel class whose contract (:class:`VesselModel`) is malformed.

    Raises ValueError naming the attribute, its value and what is allowed; returns the
    class.

    Examples
    --------
    >>> check_contract(Kinematic) is Kinematic
    True
    """
    name = getattr(cls, "__qualname__", repr(cls))
    if not (isinstance(cls, type) and issubclass(cls, VesselModel)):
        raise ValueError(f"{cls!r} is not a vessel class (a subclass of VesselModel)")
    states = cls.STATES
    if (not isinstance(states, tuple) or len(states) != 8
            or not all(isinstance(s, str) and s.isidentifier() for s in states)
            or len(set(states)) != 8):
        raise ValueError(f"{name}.STATES={states!r} must be a tuple of 8 distinct names")
    if states[:3] != ("x", "y", "psi"):
        raise ValueError(f"{name}.STATES={states!r} must start with ('x', 'y', 'psi'): the "
                         "loop projects the first three slots onto the path")
    vel = cls.VELOCITY
    if (not isinstance(vel, tuple) or len(vel) != 2 or vel[0] == vel[1]
            or not all(v in states[3:] for v in vel)):
        raise ValueError(f"{name}.VELOCITY={vel!r} must name two slots of STATES after "
                         f"x, y, psi: {states[3:]}")
    if cls.VELOCITY_FRAME not in _FRAMES:
        raise ValueError(f"{name}.VELOCITY_FRAME={cls.VELOCITY_FRAME!r} must be one of "
                         f"{_FRAMES}")
    inputs = cls.INPUTS
    if (not isinstance(inputs, tuple) or len(inputs) != 2
            or not all(isinstance(s, str) and s.isidentifier() for s in inputs)
            or inputs[0] == inputs[1]):
        raise ValueError(f"{name}.INPUTS={inputs!r} must be a tuple of 2 distinct names")
    if not (isinstance(cls.INPUT_UNIT, str) and cls.INPUT_UNIT):
        raise ValueError(f"{name}.INPUT_UNIT={cls.INPUT_UNIT!r} must be a unit (a string)")
    if not isinstance(cls.FORCES, bool):
        raise ValueError(f"{name}.FORCES={cls.FORCES!r} must be True or False")
    for attr in ("derivatives", "actuation"):
        if getattr(cls, attr, None) is None:
            raise ValueError(f"{name}.{attr} is missing: see VesselModel")
    return cls


#: the registered vessel factories, by lower-case name: ``(factory, keys it takes)``
VESSELS = {}


def _keys_of(factory, fields):
    if fields is not None:
        return frozenset(fields)
    if isinstance(factory, type) and dataclasses.is_dataclass(factory):
        return frozenset(f.name for f in dataclasses.fields(factory) if f.init)
    sig = inspect.signature(factory)
    return frozenset(n for n, q in sig.parameters.items()
                     if q.kind in (q.POSITIONAL_OR_KEYWORD, q.KEYWORD_ONLY))


def register_vessel(factory, name=None, *, fields=None):
    """Register a vessel under ``name`` (default: the factory's name, case-insensitive).

    One line makes a vessel known to :func:`make_vessel`, scenario files (``[vessel] model
    = "<name>"``, its other keys the factory's keywords) and the command line
    (``--vessel <name>``), as :func:`usvlos.guidance.law.register` does for a law. Returns
    the factory, so it also works as a decorator.

    Parameters
    ----------
    factory : VesselModel subclass or callable
        A vessel class, or a function returning a vessel (e.g. :func:`Otter`).
    name : str, optional
    fields : iterable of str, optional
        The keywords the factory takes (default: a dataclass's fields, else the names in
        its signature).

    Examples
    --------
    >>> register_vessel(Kinematic, "kinematic") is Kinematic
    True
    >>> make_vessel("kinematic", propeller_spacing=1.0).a
    1.0
    """
    if not callable(factory):
        raise ValueError(f"register_vessel({factory!r}): a vessel factory is a VesselModel "
                         "subclass or a function returning a vessel")
    if isinstance(factory, type):
        check_contract(factory)
    key = str(name or factory.__name__).lower()
    old = VESSELS.get(key)
    if old is not None and old[0] is not factory and (
            (old[0].__module__, old[0].__qualname__) != (factory.__module__, factory.__qualname__)):
        raise ValueError(f"a vessel named {key!r} is already registered ({old[0].__module__}."
                         f"{old[0].__qualname__}); choose another name")
    VESSELS[key] = (factory, _keys_of(factory, fields))
    return factory


def vessel_factory(name):
    """``(factory, keys it takes)`` of a registered vessel name or ``"package.module:name"``.

    Examples
    --------
    >>> vessel_factory("otter")[0].__name__
    'Otter'
    >>> vessel_factory("usvlos.vessels:Kinematic")[0].__name__
    'Kinematic'
    """
    text = str(name)
    if ":" in text:
        from usvlos._names import named_object

        obj = named_object("vessel", text)
        if isinstance(obj, type):
            check_contract(obj)
        elif not callable(obj):
            raise ValueError(f"vessel={text!r} is not a vessel class or factory")
        known = [v for v in VESSELS.values() if v[0] is obj]
        return known[0] if known else (obj, _keys_of(obj, None))
    try:
        return VESSELS[text.lower()]
    except KeyError:
        raise ValueError(f"vessel={name!r} is not known; choose one of {sorted(VESSELS)} or "
                         "give 'package.module:Factory'") from None


def make_vessel(name, **params):
    """Build a vessel from its registered name or ``"package.module:Factory"``; unknown
    keywords are refused, naming the vessel and the keys it takes.

    Examples
    --------
    >>> make_vessel("otter").name
    'Otter'
    """
    factory, keys = vessel_factory(name)
    unknown = sorted(set(params) - keys)
    if unknown:
        raise ValueError(f"vessel {name!r} takes no {unknown}; it takes {sorted(keys)}")
    v = factory(**params)
    if not isinstance(v, VesselModel):
        raise ValueError(f"vessel {name!r}: its factory returned {v!r}, not a VesselModel")
    return v


register_vessel(Otter, "otter",
                fields=[f.name for f in dataclasses.fields(Vessel3DOF) if f.init] + ["payload"])
register_vessel(Vessel3DOF, "vessel3dof")
register_vessel(Kinematic, "kinematic")
