"""Analysis helpers for the paper's Theorem 1: the Lyapunov function along simulated runs.

The candidate of the paper (docs/theory.md, section 4.1 "The paper's Theorem 1") is

    V = 1/2 e_v^2 + U / (2 gamma) beta_tilde^2,      beta_tilde = beta - beta_hat,

with ``e_v = y_e - delta(kappa)`` the error VFALOS regulates, ``beta`` the crab (sideslip)
angle the adaptation is meant to learn and ``U`` the speed over ground. Under the paper's
assumptions (constant beta, ``sin(beta_tilde) ~ beta_tilde``, perfect heading tracking, one
path piece of constant curvature) its derivative is ``V' = -U e_v^2 / sqrt(Delta^2 + e_v^2)``.

This module measures V on a :class:`usvlos.Result` (:func:`lyapunov_trace`), finds where and
by how much it increases (:func:`running_increase`, :func:`largest_increase`), fits the
exponential envelope ``V(t) <= A exp(-rate (t - t0))`` of a kappa-exponentially stable
system (:func:`fit_envelope`), compares with the linearised error dynamics
(:func:`linearized_poles`), and lists the jumps of ``e_v`` at line/arc junctions
(:func:`junctions`).

All functions take numpy arrays; a batch is an ``(N, T)`` array with NaN after a run's end,
as ``result["e_v"]`` gives it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from usvlos._lazy import pandas as pd
from usvlos._validate import check_finite, check_positive
from usvlos.paths import ssa

__all__ = [
    "crab_angle",
    "lyapunov_value",
    "nominal_rate",
    "exact_rate",
    "sign_indefinite_width",
    "linearized_poles",
    "LyapunovTrace",
    "lyapunov_trace",
    "running_increase",
    "Increase",
    "largest_increase",
    "Envelope",
    "fit_envelope",
    "holdout_envelope",
    "part_increases",
    "junctions",
]


def crab_angle(u, v):
    """Crab angle over ground ``beta = atan2(v, u)`` from body-axis ground velocities.

    With it the course is ``chi = psi + beta`` (docs/theory.md, section 1 "Frames and sign
    conventions").

    Parameters
    ----------
    u, v : float or ndarray
        Surge and sway velocity over ground in body axes, m/s.

    Returns
    -------
    float or ndarray
        The crab angle, rad.

    Examples
    --------
    >>> print(f"{crab_angle(1.5, 0.15):.4f} rad")
    0.0997 rad
    """
    return np.arctan2(v, u)


def lyapunov_value(e_v, beta_tilde, U, gamma):
    """The paper's Lyapunov candidate ``V = 1/2 e_v^2 + U / (2 gamma) beta_tilde^2``.

    Parameters
    ----------
    e_v : float or ndarray
        Vector-field error ``y_e - delta(kappa)``, m (``y_e`` for ALOS).
    beta_tilde : float or ndarray
        Estimation error ``beta - beta_hat``, rad.
    U : float or ndarray
        Speed over ground, m/s.
    gamma : float or ndarray
        Adaptation gain of the law, 1/(m s).

    Returns
    -------
    float or ndarray
        V in m^2.

    Examples
    --------
    >>> print(f"{lyapunov_value(2.0, 0.1, 1.5, 0.01):.3f} m^2")
    2.750 m^2
    """
    return 0.5 * np.square(e_v) + np.asarray(U) / (2.0 * np.asarray(gamma)) * np.square(beta_tilde)


def nominal_rate(e_v, U, delta):
    """The theorem's derivative ``V' = -U e_v^2 / sqrt(Delta^2 + e_v^2)`` (never positive).

    Parameters
    ----------
    e_v : float or ndarray
        Vector-field error, m.
    U : float or ndarray
        Speed over ground, m/s.
    delta : float
        Lookahead distance Delta, m.

    Returns
    -------
    float or ndarray
        dV/dt in m^2/s.

    Examples
    --------
    >>> print(f"{nominal_rate(5.0, 1.5, 5.0):.4f} m^2/s")
    -5.3033 m^2/s
    """
    e_v = np.asarray(e_v, dtype=float)
    return -np.asarray(U) * e_v * e_v / np.sqrt(np.square(delta) + e_v * e_v)


def exact_rate(e_v, beta_tilde, U, delta):
    """dV/dt along the nominal system *without* the small-angle step ``sin(beta~) ~ beta~``.

    With perfect heading and constant beta, ``e_v' = U sin(beta_tilde - atan(e_v / Delta))``
    and ``beta_tilde' = -gamma Delta e_v / sqrt(Delta^2 + e_v^2)``, so

        V' = U e_v (Delta (sin(beta~) - beta~) - e_v cos(beta~)) / sqrt(Delta^2 + e_v^2),

    which is the theorem's ``-U e_v^2 / sqrt(Delta^2 + e_v^2)`` when ``beta~ = 0`` (it does not
    depend on gamma). It is positive where ``e_v`` lies strictly between 0 and
    ``Delta (sin(beta~) - beta~) / cos(beta~)`` (see :func:`sign_indefinite_width`).

    Examples
    --------
    >>> print(f"{exact_rate(-0.01, 0.3, 1.5, 5.0):+.2e} m^2/s")   # inside the thin region
    +3.85e-05 m^2/s
    >>> print(f"{exact_rate(-0.05, 0.3, 1.5, 5.0):+.2e} m^2/s")   # outside it
    -3.80e-04 m^2/s
    """
    e = np.asarray(e_v, dtype=float)
    b = np.asarray(beta_tilde, dtype=float)
    return (np.asarray(U) * e * (delta * (np.sin(b) - b) - e * np.cos(b))
            / np.sqrt(np.square(delta) + e * e))


def sign_indefinite_width(beta_tilde, delta):
    """Width of the band of ``e_v`` in which the exact dV/dt (:func:`exact_rate`) is positive.

    ``V' > 0`` exactly for ``0 < -sign(beta~) e_v < Delta (|beta~| - sin|beta~|) / cos(beta~)``
    (``|beta~| < pi/2``): a band on the side of the path opposite to the sign of the estimation
    error, of width ``~ Delta |beta~|^3 / 6`` for small ``beta~``.

    Examples
    --------
    >>> w = sign_indefinite_width(np.array([0.1, 0.3]), 5.0)
    >>> print(f"{1e3 * w[0]:.2f} mm, {1e2 * w[1]:.2f} cm")
    0.84 mm, 2.34 cm
    """
    b = np.abs(np.asarray(beta_tilde, dtype=float))
    if np.any(b >= np.pi / 2):
        raise ValueError(f"beta_tilde={beta_tilde!r} must satisfy |beta_tilde| < pi/2")
    check_positive("delta", delta)
    return delta * (b - np.sin(b)) / np.cos(b)


def linearized_poles(U, delta, gamma):
    """Poles of the ALOS / VFALOS error dynamics linearised about ``e_v = beta_tilde = 0``.

    The nominal system ``e_v' = U sin(beta_tilde - atan(e_v / Delta))``,
    ``beta_tilde' = -gamma Delta e_v / sqrt(Delta^2 + e_v^2)`` linearises to
    ``s^2 + (U / Delta) s + U gamma = 0`` (docs/theory.md, section 3.3 "ALOS"). Near the
    equilibrium V decays like ``exp(2 Re(p_slow) t)``, ``p_slow`` the pole closest to the
    imaginary axis.

    Parameters
    ----------
    U : float
        Speed, m/s.
    delta : float
        Lookahead distance, m.
    gamma : float
        Adaptation gain, 1/(m s).

    Returns
    -------
    ndarray, shape (2,)
        The two poles, slowest first (complex dtype).

    Examples
    --------
    >>> p = linearized_poles(1.5, 5.0, 0.01)
    >>> print(np.round(p.real, 4))
    [-0.0634 -0.2366]
    """
    check_positive("U", U)
    check_positive("delta", delta)
    check_positive("gamma", gamma)
    a1 = U / delta
    disc = np.sqrt(complex(a1 * a1 - 4.0 * U * gamma))
    p = np.array([(-a1 + disc) / 2.0, (-a1 - disc) / 2.0])
    return p[np.argsort(-p.real, kind="stable")]


@dataclass(frozen=True, eq=False)
class LyapunovTrace:
    """V(t) and its parts along the runs of a result, ``(N, T)`` arrays (NaN after the end).

    Attributes
    ----------
    t : ndarray
        Time, s.
    V : ndarray
        ``e_term + beta_term``, m^2.
    e_term, beta_term : ndarray
        ``1/2 e_v^2`` and ``U / (2 gamma) beta_tilde^2``, m^2.
    e_v, beta, beta_hat, beta_tilde, U : ndarray
        The ingredients: the regulated error (m), the crab angle used as the true beta, the
        law's estimate and their difference (rad), the speed used (m/s).
    gamma : ndarray, shape (N, 1)
        Adaptation gain of each run.
    """

    t: np.ndarray
    V: np.ndarray
    e_term: np.ndarray
    beta_term: np.ndarray
    e_v: np.ndarray
    beta: np.ndarray
    beta_hat: np.ndarray
    beta_tilde: np.ndarray
    U: np.ndarray
    gamma: np.ndarray

    @property
    def n_runs(self):
        return self.V.shape[0]

    def run(self, i):
        """Run ``i`` as a DataFrame (valid rows only)."""
        if not 0 <= i < self.n_runs:
            raise IndexError(f"run={i} is out of range for {self.n_runs} runs")
        ok = np.isfinite(self.t[i]) & np.isfinite(self.V[i])
        return pd.DataFrame({name: getattr(self, name)[i, ok] for name in
                             ("t", "V", "e_term", "beta_term", "e_v", "beta", "beta_hat",
                              "beta_tilde", "U")})


def _last_valid(a):
    """The last finite value of each row of an (N, T) array, as an (N, 1) array."""
    ok = np.isfinite(a)
    idx = a.shape[1] - 1 - np.argmax(ok[:, ::-1], axis=1)
    out = np.take_along_axis(a, idx[:, None], axis=1)
    out[~ok.any(axis=1)] = np.nan
    return out


def _choose(name, spec, instantaneous, n):
    if isinstance(spec, str):
        if spec == "instantaneous":
            return instantaneous
        if spec == "final":
            return _last_valid(instantaneous)
        raise ValueError(f"{name}={spec!r} must be 'instantaneous', 'final' or a number / "
                         "array of one value per run")
    a = check_finite(name, spec)
    if a.ndim == 0:
        return np.full((n, 1), float(a))
    if a.ndim == 1 and a.size == n:
        return a[:, None].copy()
    raise ValueError(f"{name} has shape {a.shape}; give a number or one value per run (N={n})")


def lyapunov_trace(result, beta="instantaneous", U="instantaneous", gamma=None):
    """Measure the paper's Lyapunov function along the runs of a simulation result.

    Parameters
    ----------
    result : usvlos.Result
        A run of an adaptive law (ALOS or VFALOS) that logged ``t, e_v, beta_hat, u, v``.
    beta : {"instantaneous", "final"} or float or array
        The "true" beta in ``beta_tilde = beta - beta_hat``: the crab angle over ground
        ``atan2(v, u)`` at each sample (``"instantaneous"``), its value at the end of each run
        (``"final"``: the constant the estimate converges to, the paper's "constant beta"),
        or given numbers (one per run).
    U : {"instantaneous", "final"} or float or array
        The speed in the weight ``U / (2 gamma)``: the speed over ground ``hypot(u, v)`` at
        each sample, at the end of each run, or given numbers.
    gamma : float or array, optional
        Adaptation gain; default: the law's ``gamma``.

    Returns
    -------
    LyapunovTrace

    Examples
    --------
    >>> import usvlos as ul
    >>> res = ul.simulate(ul.vessels.Kinematic(), ul.paths.Line((0, 0), (500, 0)),
    ...                   ul.guidance.VFALOS(delta=5.0, gamma=0.01), duration=100.0,
    ...                   dt=0.01, guidance_rate=100.0, initial=dict(y=10.0))
    >>> tr = lyapunov_trace(res)
    >>> d = tr.run(0)
    >>> print(f"V(0) = {d['V'].iloc[0]:.1f} m^2, at {d['t'].iloc[-1]:.0f} s below 1e-3 V(0): "
    ...       f"{d['V'].iloc[-1] < 1e-3 * d['V'].iloc[0]}")
    V(0) = 50.0 m^2, at 100 s below 1e-3 V(0): True
    """
    need = [c for c in ("t", "e_v", "beta_hat", "u", "v") if c not in result.columns]
    if need:
        raise ValueError(f"lyapunov_trace needs the logged columns {need}")
    n = result.n_runs
    if gamma is None:
        params = result.law.params()
        if "gamma" not in params:
            raise ValueError(f"law {result.law.name} has no adaptation gain gamma; the "
                             "Lyapunov function of Theorem 1 is for ALOS and VFALOS")
        gamma = params["gamma"]
    g = np.broadcast_to(check_positive("gamma", gamma), (n,)).astype(float)[:, None]
    t = result["t"]
    e_v = result["e_v"]
    beta_hat = result["beta_hat"]
    u = result["u"]
    v = result["v"]
    beta_arr = np.broadcast_to(_choose("beta", beta, crab_angle(u, v), n), e_v.shape)
    U_arr = np.broadcast_to(_choose("U", U, np.hypot(u, v), n), e_v.shape)
    bt = beta_arr - beta_hat
    e_term = 0.5 * e_v * e_v
    beta_term = U_arr / (2.0 * g) * bt * bt
    return LyapunovTrace(t=t, V=e_term + beta_term, e_term=e_term, beta_term=beta_term,
                         e_v=e_v, beta=np.array(beta_arr), beta_hat=beta_hat, beta_tilde=bt,
                         U=np.array(U_arr), gamma=g)


def running_increase(V):
    """How far V stands above its running minimum, ``V(t) - min_{s <= t} V(s)``.

    Zero wherever V has been non-increasing so far; NaN where V is NaN. Works on a 1-D run
    or an ``(N, T)`` batch (along the last axis).

    Parameters
    ----------
    V : ndarray, shape (T,) or (N, T)

    Returns
    -------
    ndarray
        Same shape as ``V``, m^2.

    Examples
    --------
    >>> print(running_increase(np.array([4.0, 3.0, 3.5, 1.0, 1.2])))
    [0.  0.  0.5 0.  0.2]
    """
    V = np.asarray(V, dtype=float)
    filled = np.where(np.isnan(V), np.inf, V)
    runmin = np.minimum.accumulate(filled, axis=-1)
    return np.where(np.isnan(V), np.nan, V - runmin)


class Increase(NamedTuple):
    """The largest rise of V over a run (see :func:`largest_increase`), arrays of one per run.

    ``absolute = V(t_to) - V(t_from)`` in m^2, ``relative = absolute / max(V(t_from), floor)``,
    ``t_from < t_to`` in s (NaN when V never increases).
    """

    absolute: np.ndarray
    relative: np.ndarray
    t_from: np.ndarray
    t_to: np.ndarray


def largest_increase(t, V, floor=0.0, measure="relative", min_level=None):
    """The largest rise ``V(t2) - V(t1)``, ``t1 <= t2``, of each run.

    Parameters
    ----------
    t, V : ndarray, shape (T,) or (N, T)
        Time and V samples (NaN after a run's end).
    floor : float
        Lower bound of the reference value in the relative rise (guards against dividing by
        a V that has converged to rounding noise).
    measure : {"relative", "absolute"}
        Which rise to maximise: ``V(t2) / max(V(t1), floor) - 1`` or ``V(t2) - V(t1)``.
    min_level : float or array, optional
        Count only rises that start from ``V(t1) >= min_level`` (one value, or one per run):
        a rise from a V that has converged to almost nothing, or from zero, does not count.

    Returns
    -------
    Increase
        One value per run (arrays of shape (N,), also for a 1-D input).

    Examples
    --------
    >>> t = np.arange(5.0)
    >>> inc = largest_increase(t, np.array([4.0, 3.0, 3.5, 1.0, 1.2]))
    >>> print(f"{inc.relative[0]:.3f} from t = {inc.t_from[0]:.0f} s to {inc.t_to[0]:.0f} s")
    0.200 from t = 3 s to 4 s
    >>> inc = largest_increase(t, np.array([4.0, 3.0, 3.5, 1.0, 1.2]), measure="absolute")
    >>> print(f"{inc.absolute[0]:.1f} m^2 from t = {inc.t_from[0]:.0f} s")
    0.5 m^2 from t = 1 s
    >>> inc = largest_increase(t, np.array([4.0, 3.0, 3.5, 1.0, 1.2]), min_level=2.0)
    >>> print(f"{inc.relative[0]:.3f} from t = {inc.t_from[0]:.0f} s")   # not from 1.0
    0.167 from t = 1 s
    """
    if measure not in ("relative", "absolute"):
        raise ValueError(f"measure={measure!r} must be 'relative' or 'absolute'")
    check_finite("floor", floor)
    t = np.atleast_2d(np.asarray(t, dtype=float))
    V = np.atleast_2d(np.asarray(V, dtype=float))
    t, V = np.broadcast_arrays(t, V)
    filled = np.where(np.isnan(V), np.inf, V)
    if min_level is not None:
        lev = np.asarray(check_finite("min_level", min_level), dtype=float)
        if lev.ndim > 1 or (lev.ndim == 1 and lev.size != V.shape[0]):
            raise ValueError(f"min_level has shape {lev.shape}; give one value or one per run "
                             f"(N={V.shape[0]})")
        lev = lev.reshape(-1, 1) if lev.ndim == 1 else lev
        start = np.where(V >= lev, filled, np.inf)        # admissible starting levels
    else:
        start = filled
    runmin = np.minimum.accumulate(start, axis=-1)
    # index of the running minimum (first time it was reached)
    idx = np.arange(V.shape[-1])
    new_min = start <= runmin
    argmin = np.maximum.accumulate(np.where(new_min, idx, 0), axis=-1)
    absolute = np.where(np.isnan(V) | ~np.isfinite(runmin), -np.inf, V - runmin)
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(absolute > 0, absolute / np.maximum(runmin, floor), 0.0)
    relative = np.where(np.isnan(V), -np.inf, relative)
    score = relative if measure == "relative" else absolute
    k = np.argmax(score, axis=-1)
    rows = np.arange(V.shape[0])
    a = absolute[rows, k]
    r = relative[rows, k]
    rises = a > 0
    k0 = argmin[rows, k]
    return Increase(absolute=np.where(rises, a, 0.0), relative=np.where(rises, r, 0.0),
                    t_from=np.where(rises, t[rows, k0], np.nan),
                    t_to=np.where(rises, t[rows, k], np.nan))


class Envelope(NamedTuple):
    """An exponential bound ``V(t) <= A exp(-rate (t - t0))`` of one run.

    ``A`` (m^2) is the smallest constant for which the bound holds at every sample, ``rate``
    (1/s) the decay rate, ``t0`` the start time; ``overshoot = A / V(t0)`` is the factor that
    a kappa-exponential bound lets grow with the initial condition.
    """

    A: float
    rate: float
    t0: float
    overshoot: float

    def __call__(self, t):
        """The envelope at time(s) ``t``."""
        return self.A * np.exp(-self.rate * (np.asarray(t, dtype=float) - self.t0))


def fit_envelope(t, V, rate=None, window=(1e-10, 1e-2)):
    """Fit an exponential envelope ``V(t) <= A exp(-rate (t - t0))`` to one run.

    The rate is the least-squares slope of ``log V`` over the samples where
    ``window[0] < V / V(t0) < window[1]`` (the exponential tail, away from the start and
    from rounding noise), unless it is given. ``A`` is then the smallest constant that makes
    the envelope an upper bound at every sample.

    Parameters
    ----------
    t, V : ndarray, shape (T,)
        One run (NaN samples are ignored).
    rate : float, optional
        Decay rate to use instead of fitting one, 1/s.
    window : (float, float)
        Range of ``V / V(t0)`` used for the fit.

    Returns
    -------
    Envelope

    Examples
    --------
    A run that stays put for 20 s before it decays at 0.1 1/s needs ``A = e^2 V(0)``:

    >>> t = np.linspace(0.0, 200.0, 2001)
    >>> V = 50.0 * np.exp(-0.1 * np.maximum(t - 20.0, 0.0))
    >>> env = fit_envelope(t, V)
    >>> print(f"rate = {env.rate:.3f} 1/s, A / V(0) = {env.overshoot:.2f}")
    rate = 0.100 1/s, A / V(0) = 7.39
    >>> bool(np.all(V <= env(t) * (1 + 1e-12)))
    True
    """
    t = np.asarray(t, dtype=float)
    V = np.asarray(V, dtype=float)
    if t.ndim != 1 or t.shape != V.shape:
        raise ValueError(f"t and V must be 1-D of one length (one run), got shapes {t.shape} "
                         f"and {V.shape}")
    ok = np.isfinite(t) & np.isfinite(V)
    if ok.sum() < 3:
        raise ValueError("fit_envelope needs at least 3 finite samples")
    t, V = t[ok], V[ok]
    t0, V0 = t[0], V[0]
    if not V0 > 0:
        raise ValueError(f"V(t0)={V0!r} must be > 0")
    if rate is None:
        lo, hi = window
        m = (V > lo * V0) & (V < hi * V0)
        if m.sum() < 3:
            raise ValueError(f"fewer than 3 samples with V / V(t0) in {window}; choose another "
                             "window or give the rate")
        rate = -np.polyfit(t[m] - t0, np.log(V[m]), 1)[0]
    rate = float(rate)
    A = float(np.max(V * np.exp(rate * (t - t0))))
    return Envelope(A=A, rate=rate, t0=float(t0), overshoot=A / float(V0))


def holdout_envelope(t, V, split=0.5, window=(1e-10, 1e-2), floor=1e-12):
    """Fit the envelope on the first part of a run and test it on the rest (a check that can
    fail, unlike :func:`fit_envelope`'s bound, which covers every sample by construction).

    The envelope ``A exp(-rate (t - t0))`` is fitted (:func:`fit_envelope`) on the samples with
    ``t <= t0 + split (t_end - t0)``; on the later samples, where the envelope is above
    ``floor * V(t0)`` (below that V is rounding noise), the worst ratio ``V / envelope`` is
    returned: ``<= 1`` means the bound fitted on the past held in the future.

    Returns
    -------
    (Envelope, float)
        The envelope of the first part and the largest ``V / envelope`` on the rest.

    Examples
    --------
    >>> t = np.linspace(0.0, 200.0, 2001)
    >>> env, worst = holdout_envelope(t, 50.0 * np.exp(-0.1 * t))
    >>> print(f"rate {env.rate:.3f} 1/s, worst V/envelope later {worst:.3f}")
    rate 0.100 1/s, worst V/envelope later 1.000
    >>> env, worst = holdout_envelope(t, 50.0 * np.exp(-0.1 * t) + 1e-4 * (t > 150))  # a late rise
    >>> print(f"worst V/envelope later {worst:.1e}")
    worst V/envelope later 9.7e+02
    """
    t = np.asarray(t, dtype=float)
    V = np.asarray(V, dtype=float)
    if not 0.0 < split < 1.0:
        raise ValueError(f"split={split!r} must lie in (0, 1)")
    ok = np.isfinite(t) & np.isfinite(V)
    t, V = t[ok], V[ok]
    if t.size < 6:
        raise ValueError("holdout_envelope needs at least 6 finite samples")
    t_cut = t[0] + split * (t[-1] - t[0])
    first = t <= t_cut
    env = fit_envelope(t[first], V[first], window=window)
    later = ~first & (env(t) > floor * V[0])
    if not later.any():
        raise ValueError("no later sample has an envelope above floor * V(t0); lower floor or "
                         "split")
    return env, float(np.max(V[later] / env(t[later])))


def part_increases(trace, floor_fraction=0.01, min_level=None):
    """The largest rise of each part of V, ``1/2 e_v^2`` and the beta term, run by run.

    Each rise is measured from a level that is not near zero: ``(X(t2) - X(t1)) / X(t1)``,
    maximised over ``t1 <= t2`` with ``X(t1) >= floor_fraction * V(t0)`` (a part that has
    converged to rounding noise does not produce a huge ratio, and a rise from zero, such as
    ``e_v`` crossing the path, does not count).

    Parameters
    ----------
    trace : LyapunovTrace
    floor_fraction : float
        Smallest starting level of a rise, as a fraction of each run's ``V(t0)``.
    min_level : float, optional
        Smallest starting level in m^2 instead (the same for every run and for every way of
        measuring beta, which changes ``V(t0)``).

    Returns
    -------
    pandas.DataFrame
        One row per run and part (``"e_term"``, ``"beta_term"``): ``run``, ``part``,
        ``relative`` (the largest relative rise, 0 if none), ``absolute`` (its size, m^2),
        ``t_from``, ``t_to`` and ``level`` (the part's value at ``t_from``, m^2).

    Examples
    --------
    >>> t = np.arange(6.0)
    >>> class Trace:                      # any object with t, V, e_term and beta_term
    ...     n_runs = 1
    ...     t = t[None]
    ...     e_term = np.array([[4.0, 2.0, 3.0, 1e-9, 1.0, 0.5]])
    ...     beta_term = np.zeros((1, 6))
    ...     V = e_term + beta_term
    >>> inc = part_increases(Trace(), floor_fraction=0.1)
    >>> print(inc.loc[0, ["relative", "t_from", "t_to"]].to_list())   # 2 -> 3; not 1e-9 -> 1
    [0.5, 1.0, 2.0]
    """
    check_finite("floor_fraction", floor_fraction)
    V0 = trace.V[:, 0]
    if min_level is None:
        levels = floor_fraction * V0
    else:
        levels = np.full(trace.n_runs, float(check_positive("min_level", min_level)))
    rows = []
    for part in ("e_term", "beta_term"):
        X = getattr(trace, part)
        inc = largest_increase(trace.t, X, min_level=levels)
        for i in range(trace.n_runs):
            k = np.flatnonzero(trace.t[i] == inc.t_from[i])
            rows.append(dict(run=i, part=part, relative=float(inc.relative[i]),
                             absolute=float(inc.absolute[i]), t_from=float(inc.t_from[i]),
                             t_to=float(inc.t_to[i]),
                             level=float(X[i, k[0]]) if k.size else np.nan))
    return pd.DataFrame(rows)


def junctions(result, run=0):
    """The path junctions a run passed (where the logged curvature changes) and the jumps there.

    At a junction between pieces of curvature ``kappa_before`` and ``kappa_after`` the
    vector-field error ``e_v = y_e - delta(kappa)`` jumps by about ``-(delta_after -
    delta_before)`` (``y_e`` itself is continuous), so the desired heading steps.

    Parameters
    ----------
    result : usvlos.Result
        Logged ``t, s, kappa, y_e, e_v, psi_d``.
    run : int

    Returns
    -------
    pandas.DataFrame
        One row per junction: ``t`` (the first sample on the new piece), ``s``,
        ``kappa_before``, ``kappa_after``, ``y_e`` (the last sample before), and the jumps
        ``d_y_e``, ``d_e_v``, ``d_psi_d`` (rad, wrapped) between the last sample before and
        the first after.

    Examples
    --------
    >>> import usvlos as ul
    >>> path = ul.paths.Waypoints([(0, 0), (60, 0), (60, 60)], turn_radius=10.0)
    >>> res = ul.simulate(ul.vessels.Kinematic(), path, ul.guidance.VFALOS(k=0.3, r_min=1.0),
    ...                   duration=100.0, dt=0.01, guidance_rate=100.0)
    >>> j = junctions(res)
    >>> print(j[["kappa_before", "kappa_after", "d_e_v"]].round(3).to_string(index=False))
     kappa_before  kappa_after  d_e_v
              0.0          0.1 -0.205
              0.1          0.0  0.205
    """
    need = [c for c in ("t", "s", "kappa", "y_e", "e_v", "psi_d") if c not in result.columns]
    if need:
        raise ValueError(f"junctions needs the logged columns {need}")
    d = result.run(run)
    kap = d["kappa"].to_numpy()
    k = np.flatnonzero(np.diff(kap) != 0.0) + 1
    psi_d = d["psi_d"].to_numpy()
    dpsi = ssa(psi_d[k] - psi_d[k - 1])
    return pd.DataFrame({
        "t": d["t"].to_numpy()[k],
        "s": d["s"].to_numpy()[k],
        "kappa_before": kap[k - 1],
        "kappa_after": kap[k],
        "y_e": d["y_e"].to_numpy()[k - 1],
        "d_y_e": d["y_e"].to_numpy()[k] - d["y_e"].to_numpy()[k - 1],
        "d_e_v": d["e_v"].to_numpy()[k] - d["e_v"].to_numpy()[k - 1],
        "d_psi_d": dpsi,
    })
