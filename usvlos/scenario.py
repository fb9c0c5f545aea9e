"""The scenario: everything held fixed while a law's parameters vary, validated up front.

A :class:`Scenario` names the vessel, the path, the time grid (``duration``, ``dt``, the
guidance and logging rates), the desired speed, the environment (current, disturbance, sensor
noise), the initial state and the seeds. :func:`usvlos.simulate` runs a law on it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from usvlos._validate import check_finite, check_positive
from usvlos.control import ControllerParams
from usvlos.environment import Current, Disturbance, SensorNoise
from usvlos.guidance.speed import SpeedLaw
from usvlos.vessels import Kinematic, Vessel3DOF

__all__ = ["Scenario", "INITIAL_KEYS"]

#: the entries of ``Scenario.initial``: the vessel state and ``s``, the arc length from
#: which the projection starts
INITIAL_KEYS = ("x", "y", "psi", "u", "v", "r", "n1", "n2", "s")


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything held fixed while a law's parameters vary.

    Parameters
    ----------
    vessel : Vessel3DOF or Kinematic
    path : a path of :mod:`usvlos.paths`
    duration, dt : float
        Simulated time and integration step, s.
    speed : float, array or SpeedLaw
        Desired speed (constant, per run) or a speed law.
    current : Current, optional
    initial : dict, optional
        Initial state entries among ``x, y, psi, u, v, r, n1, n2`` and ``s`` (the arc length
        from which the projection starts following the path; default: the closest point).
    guidance_rate : float
        Rate of the guidance and control loop, Hz; ``1 / (guidance_rate dt)`` must be a whole
        number of integration steps.
    controller : ControllerParams, optional
        Autopilot tuning; default: :func:`usvlos.control.default_controller` of the vessel.
    disturbance : Disturbance, optional
    noise : SensorNoise, optional
    seed : int or array of int
        Seed of the random elements. One integer gives every run of a batch the same
        realisation (common random numbers: fair comparisons of parameters); an array gives
        one seed per run.
    log_rate : float, optional
        Logging rate, Hz (default: the guidance rate). Must divide the step rate.
    stop_at_end : bool
        Stop a run when it reaches the end of an open path.
    search_window : (float, float)
        How far back and ahead (m of arc length) the projection may move per update.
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

    def __post_init__(self):
        if not isinstance(self.vessel, (Vessel3DOF, Kinematic)):
            raise ValueError(f"vessel={self.vessel!r} must be a Vessel3DOF (e.g. Otter()) or "
                             "a Kinematic model")
        if not hasattr(self.path, "segments"):
            raise ValueError(f"path={self.path!r} must be a path of usvlos.paths")
        check_positive("dt", self.dt)
        check_positive("duration", self.duration)
        check_positive("guidance_rate", self.guidance_rate)
        if self.duration < self.dt:
            raise ValueError(f"duration={self.duration!r} must be at least one step dt={self.dt!r}")
        spg = 1.0 / (self.guidance_rate * self.dt)
        if abs(spg - round(spg)) > 1e-9 * spg or round(spg) < 1:
            raise ValueError(f"guidance_rate={self.guidance_rate!r} Hz is not a whole number of "
                             f"steps dt={self.dt!r} s (1/(rate dt) = {spg:.6g}); choose dt that "
                             "divides the guidance period")
        if self.log_rate is not None:
            check_positive("log_rate", self.log_rate)
            le = 1.0 / (self.log_rate * self.dt)
            if abs(le - round(le)) > 1e-9 * le or round(le) < 1:
                raise ValueError(f"log_rate={self.log_rate!r} Hz is not a whole number of "
                                 f"steps dt={self.dt!r} s")
        for name, cls in (("current", Current), ("disturbance", Disturbance),
                          ("noise", SensorNoise), ("controller", ControllerParams)):
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise ValueError(f"{name}={v!r} must be a {cls.__name__} or None")
        if not isinstance(self.speed, SpeedLaw):
            check_positive("speed", self.speed)
        unknown = set(self.initial) - set(INITIAL_KEYS)
        if unknown:
            raise ValueError(f"initial has unknown entries {sorted(unknown)}; allowed: "
                             f"{list(INITIAL_KEYS)}")
        for key, v in self.initial.items():
            check_finite(f"initial[{key!r}]", v)
        seeds = np.asarray(self.seed)
        if seeds.ndim > 1 or not np.issubdtype(seeds.dtype, np.integer) or np.any(seeds < 0):
            raise ValueError(f"seed={self.seed!r} must be a non-negative integer or a 1-D "
                             "array of them")
        back, ahead = self.search_window
        check_positive("search_window", [back, ahead])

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
        if not isinstance(self.speed, SpeedLaw) and np.ndim(self.speed) == 1:
            sizes["speed"] = np.size(self.speed)
        if np.ndim(self.seed) == 1:
            sizes["seed"] = np.size(self.seed)
        if len(set(sizes.values())) > 1:
            raise ValueError(f"batch entries have different lengths: {sizes}")
        return next(iter(sizes.values()), 1)
