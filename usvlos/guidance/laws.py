"""Guidance laws as frozen parameter dataclasses (validated), batch-aware.

Each field may be a scalar or a 1-D array of length N (a batch of N runs). ``matrix(n)``
broadcasts them to the ``(n, N_LAW_PARAMS)`` array read by :func:`usvlos.guidance.step._law_step`.
``law.state()`` gives the same algorithm as an object that holds its state (filterpy style).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from usvlos._validate import as_batch, check_nonnegative, check_positive, check_range
from usvlos.guidance.kernels import vf_offset
from usvlos.guidance.step import (ALOS_ID, ILOS_ID, LOS_ID, N_LAW_PARAMS, N_LAW_STATE,
                                  NELSON_ID, TLOS_ID, VFALOS_ID, VFILOS_ID, _law_step)

__all__ = ["GuidanceLaw", "LOS", "ILOS", "ALOS", "TLOS", "VFILOS", "VFALOS", "Nelson",
           "LawState", "LAWS", "make_law"]


class GuidanceLaw:
    """Common behaviour of the laws (not instantiated directly)."""

    law_id: int = -1
    name: str = ""
    #: names of the fields, in the order of the parameter matrix columns
    _columns: tuple = ()
    #: law state columns that appear in the simulation log
    state_columns: tuple = ()

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            a = np.asarray(v, dtype=float) if not isinstance(v, bool) else np.asarray(float(v))
            if a.ndim > 1:
                raise ValueError(f"{f.name} has shape {a.shape}; a law parameter is a scalar "
                                 "or a 1-D array (one value per run)")
            if a.ndim == 1 and a.size == 0:
                raise ValueError(f"{f.name} is an empty array")
            object.__setattr__(self, f.name, float(a) if a.ndim == 0 else a.copy())
        sizes = {np.size(getattr(self, f.name)) for f in fields(self)
                 if np.ndim(getattr(self, f.name)) == 1}
        if len(sizes) > 1:
            raise ValueError(f"{self.name}: array parameters have different lengths {sorted(sizes)}")
        self._validate()

    def _validate(self):  # pragma: no cover - every law overrides it
        raise NotImplementedError

    @property
    def batch_size(self):
        """Length of the array parameters, or None when every parameter is a scalar."""
        for f in fields(self):
            if np.ndim(getattr(self, f.name)) == 1:
                return int(np.size(getattr(self, f.name)))
        return None

    def matrix(self, n):
        """Parameters broadcast to an ``(n, N_LAW_PARAMS)`` float array."""
        P = np.zeros((n, N_LAW_PARAMS))
        for j, name in enumerate(self._columns):
            P[:, j] = as_batch(name, getattr(self, name), n)
        return P

    def params(self):
        """The parameters as a dict (values may be arrays)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def check_path(self, path):
        """Raise ValueError if the law cannot be used on ``path`` (default: any path is fine)."""

    def state(self):
        """A :class:`LawState`: the law as an object that holds its state."""
        if self.batch_size not in (None, 1):
            raise ValueError(f"state() needs scalar parameters; {self.name} has a batch of "
                             f"{self.batch_size}")
        return LawState(self)

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name))
                   for f in fields(self))

    __hash__ = None


class LawState:
    """A guidance law with its internal state (``beta_hat``, ``y_int``), one run.

    Examples
    --------
    >>> law = ALOS(delta=10.0, gamma=0.001).state()
    >>> for _ in range(10):
    ...     psi_d = law.update(gamma_p=0.0, kappa=0.0, y_e=2.0, U=1.5, dt=0.1)
    >>> print(f"beta_hat = {law.beta_hat:.6f} rad, psi_d = {psi_d:.4f} rad")
    beta_hat = 0.001961 rad, psi_d = -0.1992 rad
    """

    def __init__(self, law):
        self.law = law
        self._p = law.matrix(1)[0]
        self._st = np.zeros(N_LAW_STATE)
        self.e_v = 0.0
        self.chi_d = 0.0

    @property
    def beta_hat(self):
        return float(self._st[0])

    @property
    def y_int(self):
        return float(self._st[1])

    def reset(self, beta_hat=0.0, y_int=0.0):
        self._st[:] = (beta_hat, y_int)

    def update(self, gamma_p, kappa, y_e, U, dt, beta_c=0.0, x=0.0, y=0.0, x_p=0.0, y_p=0.0):
        """Desired heading now; then the state advances by ``dt`` (explicit Euler)."""
        psi_d, self.chi_d, self.e_v = _law_step(self.law.law_id, self._p, self._st,
                                                float(gamma_p), float(kappa), float(y_e),
                                                float(U), float(beta_c), float(x), float(y),
                                                float(x_p), float(y_p), float(dt))
        return psi_d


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
    >>> LOS(delta=5.0).law_id
    0
    """

    delta: float = 5.0
    law_id = LOS_ID
    name = "LOS"
    _columns = ("delta",)

    def _validate(self):
        check_positive("delta", self.delta)


@dataclass(frozen=True, eq=False)
class ILOS(GuidanceLaw):
    """Integral LOS (Borhaug, Pavlov, Pettersen 2008). ``sigma`` in m/s; linearised it acts
    like ALOS with gain ``sigma / Delta^2`` (the default matches ALOS' gamma = 0.002 at
    Delta = 5 m).

    Examples
    --------
    >>> ILOS(delta=5.0, sigma=0.05).state_columns
    ('y_int',)
    """

    delta: float = 5.0
    sigma: float = 0.05
    law_id = ILOS_ID
    name = "ILOS"
    _columns = ("delta", "sigma")
    state_columns = ("y_int",)

    def _validate(self):
        check_positive("delta", self.delta)
        check_nonnegative("sigma", self.sigma)


@dataclass(frozen=True, eq=False)
class ALOS(GuidanceLaw):
    """Adaptive LOS (Fossen 2023), with the projection ``|beta_hat| <= beta_max``.

    Defaults are MSS's for the Otter (Delta = 10 m, gamma = 0.001).

    Examples
    --------
    >>> ALOS().delta, ALOS().gamma
    (10.0, 0.001)
    """

    delta: float = 10.0
    gamma: float = 0.001
    beta_max: float = math.radians(20.0)
    law_id = ALOS_ID
    name = "ALOS"
    _columns = ("delta", "gamma", "beta_max")
    state_columns = ("beta_hat",)

    def _validate(self):
        check_positive("delta", self.delta)
        check_nonnegative("gamma", self.gamma)
        check_range("beta_max", self.beta_max, 0.0, math.pi / 2, lo_open=True, hi_open=True)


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

    delta_min: float = 1.0
    delta_max: float = 4.0
    k_delta: float = 1.0
    arc_min: bool = True
    kappa_arc: float = 0.0
    law_id = TLOS_ID
    name = "TLOS"
    _columns = ("delta_min", "delta_max", "k_delta", "arc_min", "kappa_arc")

    def _validate(self):
        check_positive("delta_min", self.delta_min)
        check_positive("delta_max", self.delta_max)
        check_nonnegative("k_delta", self.k_delta)
        check_nonnegative("kappa_arc", self.kappa_arc)
        if np.any(np.asarray(self.delta_max) < np.asarray(self.delta_min)):
            raise ValueError(f"delta_max={self.delta_max!r} must be >= delta_min={self.delta_min!r}")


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

    delta: float = 5.0
    sigma: float = 0.0333
    k: float = 0.3
    r_min: float = 1.0
    law_id = VFILOS_ID
    name = "VFILOS"
    _columns = ("delta", "sigma", "k", "r_min")
    state_columns = ("y_int",)

    def _validate(self):
        check_positive("delta", self.delta)
        check_nonnegative("sigma", self.sigma)
        check_positive("k", self.k)
        check_nonnegative("r_min", self.r_min)

    def check_path(self, path):
        _check_vf_path(self, path)


@dataclass(frozen=True, eq=False)
class VFALOS(GuidanceLaw):
    """Vector-field adaptive LOS (the paper, eqs. 15-17, in the form valid for both turn
    directions; EQUATIONS.md section 3), with the projection ``|beta_hat| <= beta_max``.

    Examples
    --------
    >>> law = VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    >>> law.state_columns
    ('beta_hat',)
    """

    delta: float = 5.0
    gamma: float = 0.002
    k: float = 0.3
    r_min: float = 1.0
    beta_max: float = math.radians(20.0)
    law_id = VFALOS_ID
    name = "VFALOS"
    _columns = ("delta", "gamma", "k", "r_min", "beta_max")
    state_columns = ("beta_hat",)

    def _validate(self):
        check_positive("delta", self.delta)
        check_nonnegative("gamma", self.gamma)
        check_positive("k", self.k)
        check_nonnegative("r_min", self.r_min)
        check_range("beta_max", self.beta_max, 0.0, math.pi / 2, lo_open=True, hi_open=True)

    def check_path(self, path):
        _check_vf_path(self, path)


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

    k_line: float = 0.2
    k_orbit: float = 2.0
    chi_inf: float = math.pi / 2
    course: bool = True
    law_id = NELSON_ID
    name = "Nelson"
    _columns = ("k_line", "k_orbit", "chi_inf", "course")

    def _validate(self):
        check_positive("k_line", self.k_line)
        check_positive("k_orbit", self.k_orbit)
        check_range("chi_inf", self.chi_inf, 0.0, math.pi / 2, lo_open=True)


LAWS = {cls.name.lower(): cls for cls in (LOS, ILOS, ALOS, TLOS, VFILOS, VFALOS, Nelson)}


def make_law(name, **params):
    """Build a law from its (case-insensitive) name.

    Examples
    --------
    >>> make_law("vfalos", delta=4.0).delta
    4.0
    """
    try:
        cls = LAWS[str(name).lower()]
    except KeyError:
        raise ValueError(f"law={name!r} is not known; choose one of {sorted(LAWS)}") from None
    return cls(**params)
