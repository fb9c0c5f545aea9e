"""The scenario: everything held fixed while a law's parameters vary, validated up front.

A :class:`Scenario` names the vessel, the path, the time grid (``duration``, ``dt``, the
guidance and logging rates), the desired speed, the environment (current, disturbance, sensor
noise), the initial state and the seeds. :func:`usvlos.simulate` runs a law on it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace

import numpy as np

from usvlos._validate import check_angle, check_finite, check_positive
from usvlos.control import ControllerParams
from usvlos.environment import Current, Disturbance, EnvironmentElement, SensorNoise
from usvlos.guidance.speed import SpeedLaw
from usvlos.vessels import VesselModel
from usvlos.waypoints import (
    AcceptanceRadius,
    AlongTrackSwitch,
    ClosestPoint,
    LOSObserver,
    WaypointRadii,
)

__all__ = ["Scenario", "INITIAL_KEYS", "ENVELOPE_FACTOR", "SEED_LIMIT"]

#: the most steps a run may have: step numbers are exact integers in a float up to 2**53
MAX_STEPS = 2 ** 53

#: the entries of ``Scenario.initial``: the vessel state and ``s``, the arc length from
#: which the projection starts
INITIAL_KEYS = ("x", "y", "psi", "u", "v", "r", "n1", "n2", "s")

#: initial ``|u|``, ``|v|`` may be at most this times ``vessel.max_speed`` and ``|r|`` this
#: times ``vessel.max_yaw_rate`` (a vessel pushed or spun faster than it can go by itself:
#: beyond that the model is outside the data it was fitted to and the step may blow up)
ENVELOPE_FACTOR = 1.5

#: seeds are integers in ``[0, SEED_LIMIT)``: they are stored as int64 and fed to
#: ``numpy.random.SeedSequence``
SEED_LIMIT = 2 ** 63

# the leg-switching rules a scenario may follow a path by
_FOLLOW_RULES = (ClosestPoint, AlongTrackSwitch, AcceptanceRadius, WaypointRadii)

# relative tolerance of "a whole number of steps"
_WHOLE_RTOL = 1e-9


def _whole(ratio):
    """Is ``ratio`` (>= 1) a whole number, to rounding?"""
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= _WHOLE_RTOL * max(1.0, ratio)


def _scalar_positive(name, value):
    """A finite number > 0 (a scalar: not a bool, string, list or array)."""
    a = check_positive(name, value)
    if a.ndim != 0:
        raise ValueError(f"{name}={value!r} must be a single number, not an array")
    return float(a)


def _check_seed(seed):
    """Seeds: an integer or a 1-D array of integers in [0, SEED_LIMIT)."""
    def refused(got=""):                       # the message is made only when it is needed
        return ValueError(f"seed={seed!r} must be an integer in [0, 2**63) or a 1-D array "
                          f"of them{got}")
    if isinstance(seed, (bool, np.bool_, str, bytes)) or seed is None:
        raise refused()
    try:
        raw = np.asarray(seed)
    except (TypeError, ValueError):
        raise refused() from None
    if raw.ndim > 1 or raw.size == 0:
        raise refused()
    if isinstance(seed, np.ndarray) and raw.dtype.kind in "iu":   # checked as a whole (a
        bad = (raw < 0) | (raw >= SEED_LIMIT)      # list goes below: [1, True] is int64 too)
        if bad.any():
            raise refused(f" (got {raw[bad][0].item()!r})")
        return
    elems = list(seed) if isinstance(seed, (list, tuple)) else raw.ravel().tolist()
    for v in elems:                            # Python ints: exact, whatever the dtype
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or not 0 <= v < SEED_LIMIT:
            raise refused(f" (got {v!r})")


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything held fixed while a law's parameters vary.

    Parameters
    ----------
    vessel : VesselModel (Vessel3DOF, e.g. Otter(), or Kinematic)
    path : a path of :mod:`usvlos.paths`
    duration, dt : float
        Simulated time and integration step, s. ``dt`` is at most ``vessel.max_dt`` (the
        largest stable RK4 step of the vessel's dynamics); ``duration`` is a whole multiple
        of ``dt`` and of the logging period and covers at least one guidance period (two
        guidance updates). Nothing is rounded: other values are refused with the nearest
        allowed ones.
    speed : float, array or SpeedLaw
        Desired speed (constant, per run) or a speed law. Refused when above the vessel's
        top speed ``vessel.max_speed`` (for a speed law: its ``peak``); the kinematic model
        has none.
    current : Current, optional
    initial : dict, optional
        Initial state entries among ``x, y, psi, u, v, r, n1, n2`` and ``s`` (the arc length
        from which the projection starts following the path; default: 0, the start, on an
        open path, and the point closest to the vessel on a closed path).
        ``|u|`` and ``|v|`` are at most :data:`ENVELOPE_FACTOR` times ``vessel.max_speed``,
        ``|r|`` at most that times ``vessel.max_yaw_rate``.
    guidance_rate : float
        Rate of the guidance and control loop, Hz; ``1 / (guidance_rate dt)`` must be a whole
        number of integration steps.
    controller : ControllerParams, optional
        Autopilot tuning; default: :func:`usvlos.control.default_controller` of the vessel.
    disturbance : Disturbance, optional
    noise : SensorNoise, optional
    seed : int or array of int
        Seed of the random elements, integers in ``[0, 2**63)``. One integer gives every
        run of a batch the same realisation (common random numbers: fair comparisons of
        parameters); an array gives one seed per run.
    log_rate : float, optional
        Logging rate, Hz (default: the guidance rate). Must divide the step rate.
    stop_at_end : bool
        Stop a run when it reaches the end of an open path.
    search_window : (float, float)
        How far back and ahead (m of arc length) the projection may move per update (> 0).
    follow : ClosestPoint, AlongTrackSwitch, AcceptanceRadius or WaypointRadii, optional
        How the path is followed (:mod:`usvlos.waypoints`): by projection onto the closest
        point (None, the default, is :class:`usvlos.waypoints.ClosestPoint`), or leg by leg
        on a :class:`usvlos.paths.Waypoints` path of straight legs with a switching rule.
    observer : LOSObserver, optional
        The LOS observer between the law and the autopilot (None: the law's heading goes to
        the autopilot as it is).
    environment : sequence of EnvironmentElement
        More environment elements (declarations of
        :class:`usvlos.environment.EnvironmentElement`: forces in body axes or NED,
        currents, measurement noise), added to ``current``, ``disturbance`` and ``noise``;
        the element at position ``j`` draws its random numbers from stream ``3 + j`` of each
        run's seed.
    """

    vessel: object
    path: object
    duration: float = 300.0
    dt: float = 0.05
    speed: object = 1.5
    current: Current | None = None
    initial: dict = field(default_factory=dict)
    guidance_rate: float = 10.0
    controller: ControllerParams | None = None
    disturbance: Disturbance | None = None
    noise: SensorNoise | None = None
    seed: object = 0
    log_rate: float | None = None
    stop_at_end: bool = True
    search_window: tuple = (5.0, 5.0)
    follow: object = None
    observer: LOSObserver | None = None
    environment: tuple = ()

    def __post_init__(self):
        if not isinstance(self.vessel, VesselModel):
            raise ValueError(f"vessel={self.vessel!r} must be a vessel model of usvlos.vessels "
                             "(e.g. Otter(), Vessel3DOF(...), Kinematic())")
        if not hasattr(self.path, "segments"):
            raise ValueError(f"path={self.path!r} must be a path of usvlos.paths")
        dt = _scalar_positive("dt", self.dt)
        duration = _scalar_positive("duration", self.duration)
        rate = _scalar_positive("guidance_rate", self.guidance_rate)
        max_dt = self.vessel.max_dt
        if dt > max_dt:
            raise ValueError(f"dt={self.dt!r} s is too large for the vessel's dynamics: its "
                             f"fastest mode needs dt <= {max_dt:.6g} s (vessel.max_dt) for a "
                             "stable RK4 step")
        spg = 1.0 / (rate * dt)
        if not _whole(spg):
            raise ValueError(f"guidance_rate={self.guidance_rate!r} Hz is not a whole number of "
                             f"steps dt={self.dt!r} s (1/(rate dt) = {spg:.6g}); choose dt that "
                             "divides the guidance period")
        period = round(spg) * dt
        if self.log_rate is not None:
            log_rate = _scalar_positive("log_rate", self.log_rate)
            le = 1.0 / (log_rate * dt)
            if not _whole(le):
                raise ValueError(f"log_rate={self.log_rate!r} Hz is not a whole number of "
                                 f"steps dt={self.dt!r} s (1/(rate dt) = {le:.6g})")
            log_period = round(le) * dt
        else:
            log_period = period
        if duration < period * (1.0 - 1e-9):
            raise ValueError(f"duration={self.duration!r} s is shorter than one guidance period "
                             f"({period:.6g} s at guidance_rate={self.guidance_rate!r} Hz): the "
                             "run would have a single guidance update; at least two are needed")
        if duration / dt > MAX_STEPS:
            raise ValueError(f"duration={self.duration!r} s at dt={self.dt!r} s is "
                             f"{duration / dt:.3g} steps, more than the simulator can count "
                             f"({MAX_STEPS:.3g}, 2**53); shorten the duration")
        # the logging period is a whole number of steps: one check covers dt too
        ratio = duration / log_period
        if not _whole(ratio):
            lo = math.floor(ratio) * log_period
            hi = math.ceil(ratio) * log_period
            nearest = f"{hi:.10g} s" if lo <= 0 else f"{lo:.10g} s or {hi:.10g} s"
            raise ValueError(f"duration={self.duration!r} s is not a whole multiple of the "
                             f"logging period {log_period:.10g} s ({round(log_period / dt)} "
                             f"step(s) of dt={self.dt!r} s); the nearest allowed durations are "
                             f"{nearest}")
        for name, cls in (("current", Current), ("disturbance", Disturbance),
                          ("noise", SensorNoise), ("controller", ControllerParams)):
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise ValueError(f"{name}={v!r} must be a {cls.__name__} or None")
        self._check_environment()
        self._check_speed()
        self._check_initial()
        _check_seed(self.seed)
        sw = self.search_window
        if (isinstance(sw, (str, bytes, dict)) or not hasattr(sw, "__len__")
                or len(sw) != 2):
            raise ValueError(f"search_window={sw!r} must be a pair (back, ahead) of distances "
                             "> 0 m along the path")
        for name, v in zip(("back", "ahead"), sw):
            _scalar_positive(f"search_window {name}", v)
        if not isinstance(self.stop_at_end, (bool, np.bool_)):
            raise ValueError(f"stop_at_end={self.stop_at_end!r} must be True or False")
        if self.follow is not None:
            if not isinstance(self.follow, _FOLLOW_RULES):
                raise ValueError(f"follow={self.follow!r} must be None or one of "
                                 f"{[c.__name__ for c in _FOLLOW_RULES]} (usvlos.waypoints)")
            self.follow.check_path(self.path)
        if self.observer is not None and not isinstance(self.observer, LOSObserver):
            raise ValueError(f"observer={self.observer!r} must be a LOSObserver "
                             "(usvlos.waypoints) or None")

    def _check_environment(self):
        env = self.environment
        if isinstance(env, (str, bytes, dict, EnvironmentElement)) or not hasattr(env, "__len__"):
            raise ValueError(f"environment={env!r} must be a sequence (a tuple or list) of "
                             "environment elements (instances of "
                             "usvlos.environment.EnvironmentElement)")
        env = tuple(env)
        for j, el in enumerate(env):
            if not isinstance(el, EnvironmentElement):
                raise ValueError(f"environment[{j}]={el!r} must be an environment element "
                                 "(an instance of usvlos.environment.EnvironmentElement)")
        object.__setattr__(self, "environment", env)

    def _check_speed(self):
        vmax = self.vessel.max_speed
        if isinstance(self.speed, SpeedLaw):
            peak, what = self.speed.peak, "the speed law's peak"
        else:
            sp = check_positive("speed", self.speed)
            if sp.ndim > 1:
                raise ValueError(f"speed has shape {sp.shape}; give a number or a 1-D array "
                                 "of one speed per run")
            peak, what = float(sp.max()), "speed"
        if vmax is not None and peak > vmax:
            raise ValueError(f"{what} {peak:.6g} m/s is above the vessel's top speed "
                             f"{vmax:.6g} m/s (vessel.max_speed); the vessel cannot reach it")

    def _check_initial(self):
        if not isinstance(self.initial, dict):
            raise ValueError(f"initial={self.initial!r} must be a dict of initial-state "
                             f"entries among {list(INITIAL_KEYS)}")
        unknown = set(self.initial) - set(INITIAL_KEYS)
        if unknown:
            raise ValueError(f"initial has unknown entries {sorted(unknown, key=str)}; allowed: "
                             f"{list(INITIAL_KEYS)}")
        vmax = self.vessel.max_speed
        rmax = self.vessel.max_yaw_rate
        for key, v in self.initial.items():
            a = (check_angle("initial['psi']", v, "psi_deg") if key == "psi"
                 else check_finite(f"initial[{key!r}]", v))
            if a.ndim > 1:
                raise ValueError(f"initial[{key!r}] has shape {a.shape}; give a number or a 1-D "
                                 "array of one value per run")
            limit = None
            if key in ("u", "v") and vmax is not None:
                limit, unit, what = ENVELOPE_FACTOR * vmax, "m/s", "vessel.max_speed"
            elif key == "r":
                limit, unit, what = ENVELOPE_FACTOR * rmax, "rad/s", "vessel.max_yaw_rate"
            if limit is not None and np.any(np.abs(a) > limit):
                bad = float(a[np.abs(a) > limit].ravel()[0])
                raise ValueError(f"initial[{key!r}]={bad!r} {unit} is outside the vessel's "
                                 f"envelope: |{key}| <= {ENVELOPE_FACTOR} x {what} = "
                                 f"{limit:.4g} {unit}")
            if key == "s":
                plen = self.path.length
                if np.any(a < 0) or (not self.path.closed and np.any(a > plen)):
                    raise ValueError(f"initial['s']={v!r} must lie in [0, path length "
                                     f"{plen:.6g}] m")

    @property
    def steps_per_update(self):
        return int(round(1.0 / (self.guidance_rate * self.dt)))

    @property
    def log_every(self):
        if self.log_rate is None:
            return self.steps_per_update
        return int(round(1.0 / (self.log_rate * self.dt)))

    @property
    def nsteps(self):
        return int(round(self.duration / self.dt))

    def replace(self, **changes):
        """A copy with some fields changed."""
        return replace(self, **changes)

    def batch_size(self, law=None):
        """The number of runs implied by the array entries (and the law's), or 1."""
        sizes = {}
        if law is not None and law.batch_size is not None:
            sizes["law parameters"] = law.batch_size
        for key, v in self.initial.items():
            if np.ndim(v) == 1:
                sizes[f"initial[{key!r}]"] = np.size(v)
        if self.current is not None and self.current.batch_size is not None:
            sizes["current"] = self.current.batch_size
        for j, el in enumerate(self.environment):
            if el.batch_size is not None:
                sizes[f"environment[{j}]"] = el.batch_size
        if not isinstance(self.speed, SpeedLaw) and np.ndim(self.speed) == 1:
            sizes["speed"] = np.size(self.speed)
        if np.ndim(self.seed) == 1:
            sizes["seed"] = np.size(self.seed)
        for name in ("follow", "observer"):
            rule = getattr(self, name)
            if rule is not None and rule.batch_size is not None:
                sizes[name] = rule.batch_size
        if len(set(sizes.values())) > 1:
            raise ValueError(f"batch entries have different lengths: {sizes}")
        return next(iter(sizes.values()), 1)
