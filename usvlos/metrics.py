"""Path-following metrics (``docs/theory.md`` section 5), vectorised over runs.

All functions take ``(N, T)`` arrays of samples (NaN after a run's end) and return one value
per run. Integrals use the trapezoidal rule on the logged samples.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from usvlos._lazy import pandas as pd

__all__ = ["compute", "check_options", "iae", "ise", "itae", "rms", "overshoot", "overshoot_split",
           "settling_time",
           "total_variation", "METRICS", "WINDOW_METRICS"]

METRICS = ("iae", "ise", "itae", "mean_abs_ye", "rms_ye", "max_abs_ye", "overshoot",
           "overshoot_approach", "overshoot_exit",
           "settling_time", "effort_tau_r", "tv_n", "time_to_complete")
#: the metrics taken over the window ``t >= t_start``: NaN for a run whose window is empty
#: (it ended before ``t_start``), never 0, which a tuning would read as perfect tracking
#: (overshoot, settling time and the time to complete use the whole run)
WINDOW_METRICS = ("iae", "ise", "itae", "mean_abs_ye", "rms_ye", "max_abs_ye", "effort_tau_r",
                  "tv_n")


def _valid(t, x):
    return np.isfinite(t) & np.isfinite(x)


def _weights(t, mask):
    """Trapezoid weights: ``sum(w * f)`` is the trapezoidal integral of ``f`` over ``mask``."""
    dt = np.where(mask[..., 1:] & mask[..., :-1], np.diff(t, axis=-1), 0.0)
    w = np.zeros_like(t)
    w[..., 1:] += 0.5 * dt
    w[..., :-1] += 0.5 * dt
    return w


def _trapz(t, f, mask):
    """Trapezoidal integral of f over the samples where mask holds (per row)."""
    return (_weights(t, mask) * np.where(mask, f, 0.0)).sum(axis=-1)


def _check_eps(eps):
    """The settling band: a finite real number > 0 (m)."""
    if (isinstance(eps, (bool, np.bool_)) or not isinstance(eps, numbers.Real)
            or not math.isfinite(eps) or eps <= 0):
        raise ValueError(f"eps={eps!r} must be a finite settling band > 0 m")
    return float(eps)


def check_options(t_start, eps):
    """Check the metric options before any sample exists (as :func:`usvlos.simulate` does):
    ``t_start`` None or a finite time >= 0 s, ``eps`` a finite band > 0 m.

    Examples
    --------
    >>> check_options(20.0, 0.5)
    >>> check_options(-5.0, 0.5)
    Traceback (most recent call last):
    ...
    ValueError: t_start=-5.0 must be None or a finite time >= 0 s
    """
    _check_eps(eps)
    if t_start is None:
        return
    if (isinstance(t_start, (bool, np.bool_)) or not isinstance(t_start, numbers.Real)
            or not math.isfinite(t_start) or t_start < 0):
        raise ValueError(f"t_start={t_start!r} must be None or a finite time >= 0 s")


def _check_t_start(t_start, t):
    """None, or a time inside the logged samples: ``t_first <= t_start < t_last`` (of the
    longest run). A window that starts after every run has ended would give NaN metrics; one
    that starts before the first sample is the whole run under another name."""
    if t_start is None:
        return None
    if (isinstance(t_start, (bool, np.bool_)) or not isinstance(t_start, numbers.Real)
            or not math.isfinite(t_start)):
        raise ValueError(f"t_start={t_start!r} must be None or a finite time in s")
    tf = t[np.isfinite(t)]
    if tf.size == 0:
        return float(t_start)
    lo, hi = float(tf.min()), float(tf.max())
    if not lo - 1e-9 <= t_start < hi:
        raise ValueError(f"t_start={t_start!r} s must lie in [{lo:.6g}, {hi:.6g}) s, the time "
                         "span of the samples (the metrics window would be empty or start "
                         "before the first sample)")
    return float(t_start)


def _check_shapes(t, y, what="y_e"):
    t = np.atleast_2d(np.asarray(t, dtype=float))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    if t.shape != y.shape:
        raise ValueError(f"t has shape {t.shape} and {what} has shape {y.shape}; they must be "
                         "the same (N, T)")
    return t, y


def _window(t, y, t_start):
    m = _valid(t, y)
    if t_start is not None:
        m &= t >= t_start - 1e-9
    return m


def iae(t, y, t_start=None):
    """Integral of absolute error, ``int |y| dt``.

    Examples
    --------
    >>> t = np.linspace(0, 1, 101)[None]
    >>> print(f"{iae(t, np.ones_like(t))[0]:.3f}")
    1.000
    """
    t_start = _check_t_start(t_start, np.asarray(t, dtype=float))
    return _trapz(t, np.abs(y), _window(t, y, t_start))


def ise(t, y, t_start=None):
    """Integral of squared error, ``int y^2 dt``."""
    t_start = _check_t_start(t_start, np.asarray(t, dtype=float))
    return _trapz(t, y * y, _window(t, y, t_start))


def itae(t, y, t_start=None):
    """Integral of time-weighted absolute error, ``int (t - t0) |y| dt`` (t0 = start of window).

    Examples
    --------
    >>> t = np.linspace(0, 2, 201)[None]
    >>> print(f"{itae(t, np.ones_like(t))[0]:.3f}")
    2.000
    """
    t_start = _check_t_start(t_start, np.asarray(t, dtype=float))
    m = _window(t, y, t_start)
    t0 = np.min(np.where(m, t, np.inf), axis=-1, keepdims=True)
    return _trapz(t, np.where(m, t - t0, 0.0) * np.abs(y), m)


def rms(t, y, t_start=None):
    """Root mean square over the window (time-weighted)."""
    t_start = _check_t_start(t_start, np.asarray(t, dtype=float))
    m = _window(t, y, t_start)
    dur = _trapz(t, np.ones_like(y), m)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt(_trapz(t, y * y, m) / dur)


def overshoot(y):
    """Largest excursion on the far side of the path after the first crossing (0 if none).

    Examples
    --------
    >>> print(overshoot(np.array([[5.0, 2.0, -0.5, -1.2, 0.1, 0.0]]))[0])
    1.2
    """
    y = np.asarray(y, dtype=float)
    side = np.sign(np.where(np.isfinite(y[:, 0]), y[:, 0], 0.0))
    far = -side[:, None] * y                  # > 0 on the far side
    beyond = far > 0                          # NaN compares False
    first = np.argmax(beyond, axis=1)         # first crossing (0 when none)
    crossed = np.arange(y.shape[1])[None, :] >= first[:, None]
    ex = np.where(crossed & beyond, far, 0.0).max(axis=1)
    return np.where((side != 0) & beyond.any(axis=1), ex, 0.0)


def overshoot_split(y, kappa):
    """The overshoot split in two: on the approach, and on leaving the arcs.

    A junction is a sample where the logged curvature changes. ``overshoot_approach`` is
    :func:`overshoot` taken over the samples before the first junction (the approach to the
    first segment). ``overshoot_exit`` is the largest excursion to the outside of a turn
    while the vessel is on a straight segment that follows an arc: after a junction from
    ``kappa_prev != 0`` to ``kappa = 0``, until the next junction, ``max(-sign(kappa_prev)
    y_e)`` (outside of a starboard turn is port, ``y_e < 0``); 0 where there is none.

    Examples
    --------
    >>> y = np.array([[3.0, -0.5, 0.2, 0.1, -0.8, 0.3]])
    >>> k = np.array([[0.0, 0.0, 0.1, 0.1, 0.0, 0.0]])   # line, starboard arc, line
    >>> a, e = overshoot_split(y, k)
    >>> print(a[0], e[0])
    0.5 0.8
    """
    y = np.asarray(y, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    if kappa.shape != y.shape:
        raise ValueError(f"kappa has shape {kappa.shape} and y_e has shape {y.shape}; they "
                         "must be the same (N, T)")
    n, T = y.shape
    valid = np.isfinite(y) & np.isfinite(kappa)
    junction = np.zeros_like(valid)
    junction[:, 1:] = (kappa[:, 1:] != kappa[:, :-1]) & valid[:, 1:]
    approach = valid & (np.cumsum(junction, axis=1) == 0)
    approach_y = np.where(approach, y, np.nan)
    first = np.where(valid[:, 0], y[:, 0], 0.0)[:, None]
    a = overshoot(np.concatenate([first, approach_y[:, 1:]], axis=1) if T else approach_y)
    # the last junction at or before each sample, and the curvature it came from
    k_idx = np.maximum.accumulate(np.where(junction, np.arange(T)[None, :], 0), axis=1)
    rows = np.arange(n)[:, None]
    k_from = kappa[rows, np.maximum(k_idx - 1, 0)]
    k_to = kappa[rows, k_idx]
    exiting = valid & (k_idx >= 1) & (k_to == 0.0) & (k_from != 0.0)
    far = -np.sign(k_from) * y
    e = np.where(exiting & (far > 0), far, 0.0).max(axis=1) if T else np.zeros(n)
    return a, e


def settling_time(t, y, eps):
    """First time after which ``|y| < eps`` for the rest of the run (NaN if never).

    Examples
    --------
    >>> t = np.arange(6.0)[None]
    >>> print(settling_time(t, np.array([[3.0, 1.0, 0.2, 0.6, 0.1, 0.0]]), 0.5)[0])
    4.0
    """
    eps = _check_eps(eps)
    y = np.asarray(y, dtype=float)
    valid = np.isfinite(y)
    outside = valid & (np.abs(y) >= eps)
    last = np.where(outside.any(axis=1),
                    y.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1), -1)
    nvalid = valid.sum(axis=1)
    idx = last + 1
    ok = idx < nvalid
    ts = np.take_along_axis(t, np.clip(idx, 0, y.shape[1] - 1)[:, None], axis=1)[:, 0]
    return np.where(ok, ts, np.nan)


def total_variation(x, t=None, t_start=None):
    """Total variation ``sum |x_k+1 - x_k|`` over the valid samples."""
    if t is not None:
        t_start = _check_t_start(t_start, np.asarray(t, dtype=float))
    x = np.asarray(x, dtype=float)
    d = np.abs(np.diff(x, axis=-1))
    m = np.isfinite(d)
    if t is not None and t_start is not None:
        m &= t[..., 1:] > t_start - 1e-9
    return np.sum(np.where(m, d, 0.0), axis=-1)


def compute(t, y_e, *, tau_r=None, n_cmd=None, t_start=None, eps=0.5, end_time=None,
            kappa=None):
    """All metrics per run as a DataFrame (columns :data:`METRICS`).

    The integrals are those of :func:`iae`, :func:`ise`, :func:`itae` and :func:`rms`,
    computed with one set of trapezoid weights (one pass per metric, for large batches).

    Parameters
    ----------
    t, y_e : ndarray, shape (N, T)
        Time and cross-track error samples (NaN after a run's end).
    tau_r : ndarray, optional
        Commanded yaw moment, for the control effort ``int |tau_r| dt``.
    n_cmd : (ndarray, ndarray), optional
        Commanded shaft speeds, for their total variation (rad/s, summed over both).
    t_start : float, optional
        Start of the window of the integral and average metrics, s: within the time span of
        the samples (``t_first <= t_start < t_last`` of the longest run), else ValueError.
        In a batch, a run that ended before ``t_start`` has an empty window: NaN for every
        metric of :data:`WINDOW_METRICS` (integrals, averages, effort, total variation).
    eps : float
        Settling band, m (> 0).
    end_time : ndarray, optional
        Time each run completed the path (NaN: it did not).
    kappa : ndarray, optional
        Path curvature at the samples, for :func:`overshoot_split` (NaN without it).

    Examples
    --------
    >>> t = np.linspace(0, 10, 101)[None]
    >>> m = compute(t, np.exp(-t), t_start=0.0, eps=0.1)
    >>> print(f"{m['iae'][0]:.3f} {m['settling_time'][0]:.1f}")
    1.001 2.4
    """
    t, y = _check_shapes(t, y_e)
    t_start = _check_t_start(t_start, t)
    eps = _check_eps(eps)
    n = y.shape[0]
    m = _window(t, y, t_start)
    w = _weights(t, m)
    ay = np.where(m, np.abs(y), 0.0)
    dur = w.sum(axis=-1)
    t0 = np.min(np.where(m, t, np.inf), axis=-1, keepdims=True)
    out = {"iae": (w * ay).sum(axis=-1), "ise": (w * ay * ay).sum(axis=-1),
           "itae": (w * np.where(m, t - t0, 0.0) * ay).sum(axis=-1)}
    has = dur > 0
    safe = np.where(has, dur, 1.0)
    out["mean_abs_ye"] = np.where(has, out["iae"] / safe, np.nan)
    out["rms_ye"] = np.where(has, np.sqrt(out["ise"] / safe), np.nan)
    out["max_abs_ye"] = np.where(m.any(axis=-1), np.max(np.where(m, ay, -np.inf), axis=-1),
                                 np.nan)
    out["overshoot"] = overshoot(y)
    if kappa is not None:
        out["overshoot_approach"], out["overshoot_exit"] = overshoot_split(y, kappa)
    else:
        out["overshoot_approach"] = out["overshoot_exit"] = np.full(n, np.nan)
    out["settling_time"] = settling_time(t, y, eps)
    if tau_r is not None:
        out["effort_tau_r"] = (w * np.where(m, np.abs(np.nan_to_num(tau_r)), 0.0)).sum(axis=-1)
    else:
        out["effort_tau_r"] = np.full(n, np.nan)
    out["tv_n"] = (total_variation(n_cmd[0], t, t_start) + total_variation(n_cmd[1], t, t_start)
                   if n_cmd is not None else np.full(n, np.nan))
    out["time_to_complete"] = (np.asarray(end_time, dtype=float) if end_time is not None
                               else np.full(n, np.nan))
    empty = ~m.any(axis=-1)
    if empty.any():
        for name in WINDOW_METRICS:
            out[name] = np.where(empty, np.nan, out[name])
    return pd.DataFrame(out)
