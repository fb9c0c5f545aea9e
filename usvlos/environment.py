"""Environment: ocean current, disturbance forces and sensor noise, seeded and batch-aware.

Every element is a declaration (a frozen dataclass subclassing :class:`EnvironmentElement`):
what it acts on (``acts_on``: a force, the current or the measurements), the frame of a force
(``frame``: body axes or NED, which the simulation loop rotates into body axes at each RK4
stage), whether it varies in time (``varies_in_time``) and how it is sampled (``table``, a
function of the run's guidance times and its seeded generator). The simulation samples each
element on the guidance-time grid and sums the elements of each kind into the tables the
loop reads: ``(N, K, 2)`` current velocity in NED (north, east), ``(N, K, 3)`` force and
moment in body axes, ``(N, K, 2)`` force in NED, ``(N, K, 3)`` measurement noise on
``(x, y, psi)``. ``K = 1`` means constant in time. Random quantities come from
``numpy.random.Generator`` streams derived from one integer seed per run, with separate
child streams for current, disturbance and noise (so switching noise on does not change the
current a run sees) and one more for each element of a scenario's ``environment``.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from usvlos._validate import (
    as_batch,
    as_real_array,
    check_angle,
    check_angle_history,
    check_finite,
    check_nonnegative,
    check_positive,
)

__all__ = ["EnvironmentElement", "Current", "Disturbance", "SensorNoise", "run_generators",
           "ACTS_ON", "FRAMES", "FIRST_ELEMENT_STREAM"]

_STREAM_CURRENT, _STREAM_DISTURBANCE, _STREAM_NOISE = 0, 1, 2
#: the stream of the first element of a scenario's ``environment`` (the next ones follow)
FIRST_ELEMENT_STREAM = 3
#: what an element acts on, and the width of its table: a force (surge or north N, sway or
#: east N, yaw moment N m), the current (north, east velocity m/s) or the measurements
#: (noise on x m, y m, psi rad)
ACTS_ON = {"force": 3, "current": 2, "noise": 3}
#: the frames a force may act in: body axes, or NED (rotated into body axes by the loop)
FRAMES = ("body", "ned")


def run_generators(seed, stream):
    """The generator of one run's ``stream`` (0 current, 1 disturbance, 2 noise, 3 and
    above the elements of a scenario's ``environment``).

    Examples
    --------
    >>> a = run_generators(7, 2).normal()
    >>> b = run_generators(7, 2).normal()
    >>> a == b
    True
    """
    if (isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral)
            or not 0 <= seed < 2 ** 63):
        raise ValueError(f"seed={seed!r} must be an integer in [0, 2**63)")
    if (isinstance(stream, (bool, np.bool_)) or not isinstance(stream, numbers.Integral)
            or not 0 <= stream < 2 ** 32):
        raise ValueError(f"stream={stream!r} must be an integer in [0, 2**32): 0 (current), 1 "
                         "(disturbance), 2 (noise), 3 and above (a scenario's environment "
                         "elements, in order)")
    # the child ``stream`` of the run's seed (what SeedSequence(seed).spawn gives)
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(stream),)))


def _gauss_markov(rng, n, alpha, sigma):
    """Stationary first-order Gauss-Markov sequence, ``x_0 ~ N(0, sigma^2)``,
    ``x_k+1 = alpha x_k + sqrt(1 - alpha^2) sigma w_k`` (``0 <= alpha < 1``)."""
    b = np.sqrt(1.0 - alpha * alpha)
    w = rng.standard_normal(n)
    w[0] /= b                       # so that x_0 = sigma w_0: the process starts stationary
    from scipy.signal import lfilter  # imported here: scipy.signal costs 1-2 s to import

    return sigma * b * lfilter([1.0], [1.0, -alpha], w)


def _scalar(check, name, value):
    """A validated single number (not an array)."""
    a = check(name, value)
    if a.ndim != 0:
        raise ValueError(f"{name}={value!r} must be a single number, not an array")
    return float(a)


def _per_run(seeds, stream, make):
    """Call make(rng) for every run; a run shares the realisation of an equal seed."""
    cache = {}
    out = []
    for s in seeds:
        s = int(s)
        if s not in cache:
            cache[s] = make(run_generators(s, stream))
        out.append(cache[s])
    return np.stack(out)


class EnvironmentElement:
    """The base of an environment element: one declaration says what it acts on, in which
    frame, whether it varies in time and how it is sampled.

    A subclass is a frozen dataclass (``@dataclass(frozen=True, eq=False)``, its parameters
    validated in ``__post_init__``) that declares

    - ``acts_on`` (class attribute, one of :data:`ACTS_ON`): ``"force"`` (default),
      ``"current"`` or ``"noise"``;
    - ``frame`` (class attribute, one of :data:`FRAMES`, for a force): ``"body"`` (default)
      or ``"ned"``: the loop rotates a NED force into body axes with the heading at each
      RK4 stage (the yaw moment is the same in both frames);
    - ``varies_in_time`` (a property): True when its table changes over a run. The
      simulation gives every element the whole guidance-time grid and refuses a table that
      changes from an element declared constant;
    - ``table(times, rng)``: its values at the guidance times ``times`` (s, from 0) of one
      run, drawn from the run's generator ``rng`` when random: ``(len(times), width)``, or
      ``(width,)`` for a constant, ``width`` from :data:`ACTS_ON`. A run shares the table
      of a run with the same seed.

    Elements are given to :class:`usvlos.Scenario` as ``environment=(...)``; the elements of
    one kind add up.

    Examples
    --------
    A steady wave-drift force of 20 N towards the east (NED), the same for every run:

    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True, eq=False)
    ... class Drift(EnvironmentElement):
    ...     force: float = 20.0
    ...     frame = "ned"
    ...     varies_in_time = False
    ...     def table(self, times, rng):
    ...         return np.array([0.0, self.force, 0.0])
    >>> Drift().sample(np.array([1, 2]), np.arange(3) * 0.1, 2, 3).shape
    (2, 1, 3)
    """

    acts_on: ClassVar[str] = "force"
    frame: ClassVar[str] = "body"

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.acts_on not in ACTS_ON:
            raise ValueError(f"{cls.__name__}.acts_on={cls.acts_on!r} must be one of "
                             f"{sorted(ACTS_ON)}")
        if cls.frame not in FRAMES:
            raise ValueError(f"{cls.__name__}.frame={cls.frame!r} must be one of {FRAMES}")
        if cls.frame == "ned" and cls.acts_on != "force":
            raise ValueError(f"{cls.__name__}.frame='ned' is for a force; acts_on="
                             f"{cls.acts_on!r} has no frame to choose (keep 'body')")

    @property
    def width(self):
        """The number of values of the element's table at one time (:data:`ACTS_ON`)."""
        return ACTS_ON[self.acts_on]

    @property
    def batch_size(self):
        """The number of runs its parameters give (None: any batch)."""
        return None

    @property
    def varies_in_time(self):
        raise NotImplementedError(f"{type(self).__name__} must declare varies_in_time "
                                  "(True or False)")

    def table(self, times, rng):
        raise NotImplementedError(f"{type(self).__name__} must declare table(times, rng)")

    def sample(self, seeds, times, n, stream=FIRST_ELEMENT_STREAM):
        """The element's table for each of ``n`` runs: ``(n, K, width)``, ``K`` 1 or
        ``len(times)``, each run's from its seed's generator of ``stream``."""
        k, w = times.size, self.width

        def make(rng):
            a = np.asarray(self.table(times, rng), dtype=float)
            given = a.shape
            if a.ndim == 1:
                a = a[None, :]
            if a.ndim != 2 or a.shape[1] != w or a.shape[0] not in (1, k):
                raise ValueError(f"{self!r}.table(times, rng) gave shape {given}; expected "
                                 f"({w},), (1, {w}) or ({k}, {w}) for {k} guidance times")
            return a
        return _per_run(seeds, stream, make)


@dataclass(frozen=True, eq=False)
class Current(EnvironmentElement):
    """Irrotational ocean current, ``direction`` = the NED direction the water flows towards.

    Constant by default; ``speed_std`` / ``direction_std`` add a stationary first-order
    Gauss-Markov variation with correlation time ``time_constant`` (seeded per run), and
    :meth:`from_table` gives a prescribed time history. ``speed`` and ``direction`` may be 1-D
    arrays (one value per run).

    Parameters
    ----------
    speed : float or array
        Mean current speed, m/s (>= 0).
    direction : float or array
        Direction the current flows towards, rad (NED, from north towards east).
    speed_std, direction_std : float
        Standard deviations of the random variation, m/s and rad.
    time_constant : float
        Correlation time of the random variation, s.

    Examples
    --------
    >>> c = Current(speed=0.3, direction=np.deg2rad(30))
    >>> v = c.sample(np.zeros(1), np.arange(3) * 0.1, 1)
    >>> print(np.round(v[0, 0], 4))
    [0.2598 0.15  ]
    """

    acts_on: ClassVar[str] = "current"
    speed: float = 0.0
    direction: float = 0.0
    speed_std: float = 0.0
    direction_std: float = 0.0
    time_constant: float = 100.0
    _table: tuple | None = None

    def __post_init__(self):
        check_nonnegative("speed", self.speed)
        check_angle("direction", self.direction)
        for name in ("speed", "direction"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.ndim > 1:
                raise ValueError(f"{name} has shape {v.shape}; a scalar or 1-D array is allowed")
            object.__setattr__(self, name, float(v) if v.ndim == 0 else v.copy())
        _scalar(check_nonnegative, "speed_std", self.speed_std)
        _scalar(check_nonnegative, "direction_std", self.direction_std)
        check_angle("direction_std", self.direction_std)
        _scalar(check_positive, "time_constant", self.time_constant)

    @classmethod
    def from_table(cls, t, speed, direction):
        """A current that follows a time history, linearly interpolated in its NED components.

        Examples
        --------
        >>> c = Current.from_table([0, 100], [0.0, 0.4], [0.0, 0.0])
        >>> print(f"{c.sample(np.zeros(1), np.array([50.0]), 1)[0, 0, 0]:.2f}")
        0.20
        """
        t = check_finite("t", t)
        sp = check_nonnegative("speed", speed)
        di = check_angle_history("direction", direction)
        if t.ndim != 1 or t.size < 2 or sp.shape != t.shape or di.shape != t.shape:
            raise ValueError(f"t, speed and direction must be 1-D of one length >= 2, got "
                             f"shapes {t.shape}, {sp.shape}, {di.shape}")
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"t={t.tolist()} must be strictly increasing")
        c = cls(speed=float(sp[0]), direction=float(di[0]))
        object.__setattr__(c, "_table", (t, sp * np.cos(di), sp * np.sin(di)))
        return c

    @property
    def batch_size(self):
        for v in (self.speed, self.direction):
            if np.ndim(v) == 1:
                return int(np.size(v))
        return None

    @property
    def is_constant(self):
        return self._table is None and self.speed_std == 0 and self.direction_std == 0

    @property
    def varies_in_time(self):
        """Whether the current changes over a run (a time history or a random variation):
        the simulation then samples it on the whole guidance-time grid."""
        return not self.is_constant

    def sample(self, seeds, times, n, stream=None):
        """NED current velocity per run on the time grid: ``(n, K, 2)``, ``K = 1`` if constant
        (from stream 0 of each run's seed, whatever ``stream``)."""
        if self._table is not None:
            t, cn, ce = self._table
            v = np.stack([np.interp(times, t, cn), np.interp(times, t, ce)], axis=-1)
            return np.broadcast_to(v, (n,) + v.shape).copy()
        sp = as_batch("current speed", self.speed, n)
        di = as_batch("current direction", self.direction, n)
        if self.is_constant:
            return np.stack([sp * np.cos(di), sp * np.sin(di)], axis=-1)[:, None, :]
        dtg = times[1] - times[0] if times.size > 1 else 1.0
        alpha = np.exp(-dtg / self.time_constant)
        k = times.size

        def make(rng):
            return np.stack([_gauss_markov(rng, k, alpha, self.speed_std),
                             _gauss_markov(rng, k, alpha, self.direction_std)], axis=-1)
        var = _per_run(seeds, _STREAM_CURRENT, make)
        speed = np.abs(sp[:, None] + var[:, :, 0])
        dirn = di[:, None] + var[:, :, 1]
        return np.stack([speed * np.cos(dirn), speed * np.sin(dirn)], axis=-1)


@dataclass(frozen=True, eq=False)
class Disturbance(EnvironmentElement):
    """Random (wind- and wave-like) disturbance forces in body axes, Gauss-Markov, seeded.

    ``tau_d = mean + e``, each component of ``e`` a stationary first-order Gauss-Markov process
    with standard deviation ``std`` and correlation time ``time_constant``.

    Parameters
    ----------
    std : (float, float, float)
        Standard deviations of surge force, sway force (N) and yaw moment (N m).
    time_constant : float
        Correlation time, s.
    mean : (float, float, float)
        Constant part, same units.

    Examples
    --------
    >>> d = Disturbance(std=(5.0, 5.0, 2.0), time_constant=5.0)
    >>> x = d.sample(np.array([1]), np.arange(20000) * 0.1, 1)
    >>> print(f"{x[0, :, 0].std():.0f} N")
    5 N
    """

    std: tuple = (0.0, 0.0, 0.0)
    time_constant: float = 10.0
    mean: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for name in ("std", "mean"):
            v = as_real_array(name, getattr(self, name))
            if v.shape != (3,):
                raise ValueError(f"{name}={getattr(self, name)!r} must have 3 entries "
                                 "(surge N, sway N, yaw N m)")
            object.__setattr__(self, name, tuple(float(x) for x in v))
        check_nonnegative("std", self.std)
        check_finite("mean", self.mean)
        _scalar(check_positive, "time_constant", self.time_constant)

    @property
    def varies_in_time(self):
        """Whether the force changes over a run (some ``std`` is not zero). A subclass whose
        ``sample`` varies in time otherwise must say so here: the simulation refuses a table
        that changes in time from an element that declares itself constant."""
        return any(self.std)

    def sample(self, seeds, times, n, stream=None):
        """Body-axis force and moment per run on the time grid: ``(n, K, 3)``, ``K = 1`` if
        constant (from stream 1 of each run's seed, whatever ``stream``)."""
        mean = np.asarray(self.mean)
        if not any(self.std):
            return np.broadcast_to(mean, (n, 1, 3)).copy()
        dtg = times[1] - times[0] if times.size > 1 else 1.0
        alpha = np.exp(-dtg / self.time_constant)
        k = times.size

        def make(rng):
            return np.stack([_gauss_markov(rng, k, alpha, s) for s in self.std], axis=-1)
        return _per_run(seeds, _STREAM_DISTURBANCE, make) + mean


@dataclass(frozen=True, eq=False)
class SensorNoise(EnvironmentElement):
    """White Gaussian measurement noise on position (each axis) and heading, seeded, plus a
    constant compass bias.

    The guidance and the autopilot see ``x + n_x, y + n_y, psi + heading_bias + n_psi``, the
    noise drawn once per guidance update (GNSS and compass at the loop rate). The bias is a
    sensor fault: the same offset of the measured heading for the whole run.

    Parameters
    ----------
    position_std : float
        Standard deviation of the position noise on each axis, m (>= 0).
    heading_std : float
        Standard deviation of the heading noise, rad (>= 0).
    heading_bias : float
        Constant error of the measured heading, rad (finite; > 0: the compass reads more
        than the true heading).

    Examples
    --------
    >>> SensorNoise(position_std=0.5, heading_std=np.deg2rad(1)).position_std
    0.5
    >>> table = SensorNoise(heading_bias=0.05).sample(np.array([0, 1]), np.zeros(1), 2)
    >>> print(table.shape, table[:, 0, 2])
    (2, 1, 3) [0.05 0.05]
    """

    acts_on: ClassVar[str] = "noise"
    position_std: float = 0.0
    heading_std: float = 0.0
    heading_bias: float = 0.0

    def __post_init__(self):
        _scalar(check_nonnegative, "position_std", self.position_std)
        _scalar(check_nonnegative, "heading_std", self.heading_std)
        _scalar(check_finite, "heading_bias", self.heading_bias)

    @property
    def varies_in_time(self):
        """Whether the noise changes over a run (a standard deviation is not zero; the bias
        alone is constant)."""
        return self.position_std > 0 or self.heading_std > 0

    def sample(self, seeds, times, n, stream=None):
        """Noise on ``(x, y, psi)`` per run on the time grid: ``(n, K, 3)``, ``K = 1`` if
        constant (from stream 2 of each run's seed, whatever ``stream``)."""
        bias = np.array([0.0, 0.0, float(self.heading_bias)])
        if self.position_std == 0 and self.heading_std == 0:
            return np.zeros((n, 1, 3)) + bias
        std = np.array([self.position_std, self.position_std, self.heading_std])
        return _per_run(seeds, _STREAM_NOISE,
                        lambda rng: rng.standard_normal((times.size, 3)) * std) + bias
