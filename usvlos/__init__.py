"""usvlos: line-of-sight path following of underactuated unmanned surface vehicles.

The data flow, one module per box::

    paths -> guidance -> control -> (allocation) -> vessels
      ^                                               |
      +------------- state (x, y, psi, u, v, r) <-----+
                          |
                log -> metrics -> figures

Examples
--------
>>> import usvlos as ul
>>> res = ul.simulate(ul.vessels.Otter(), ul.paths.Line((0, 0), (200, 0)),
...                   ul.guidance.ALOS(), duration=60.0, speed=1.5,
...                   initial=dict(y=10.0))
>>> print(f"{res.df['y_e'].iloc[0]:.1f} m")
10.0 m
"""

from usvlos import _jit_cache

_jit_cache.configure()          # before any module with kernels is imported

from usvlos import control, environment, guidance, maneuvers, metrics, missions, paths, vessels  # noqa: E402,E501
from usvlos.environment import Current, Disturbance, SensorNoise  # noqa: E402
from usvlos.paths import ssa
from usvlos.scenario_files import list_scenarios, load_scenario
from usvlos.simulate import (
    COLUMNS,
    Result,
    Scenario,
    SimulationError,
    SimulationInterrupted,
    simulate,
)
from usvlos.sweep import SweepError, sweep

__version__ = "0.1.0"

__all__ = [
    "simulate", "Scenario", "Result", "SimulationError", "SimulationInterrupted", "COLUMNS",
    "sweep", "SweepError",
    "load_scenario", "list_scenarios",
    "Current", "Disturbance", "SensorNoise", "ssa",
    "paths", "guidance", "control", "vessels", "environment", "metrics", "maneuvers", "missions",
]
