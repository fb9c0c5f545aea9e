"""Guidance laws: LOS, ILOS, ALOS, TLOS, VFILOS, VFALOS, Nelson's vector field and, as a
baseline, ArduPilot's L1 controller.

Each law exists as pure functions (:mod:`usvlos.guidance.kernels`, numpy in, numpy out) and
as one declaration (:mod:`usvlos.guidance.law`): a validated parameter dataclass with its
states, heading and rates, which the simulator compiles and runs in batch. A user's law is
declared the same way (see :mod:`usvlos.guidance.law`).
"""

from usvlos.guidance.course import CourseLOS
from usvlos.guidance.kernels import (
                                     alos_heading,
                                     alos_rate,
                                     ilos_heading,
                                     ilos_rate,
                                     l1_course,
                                     l1_distance,
                                     l1_lateral_acceleration,
                                     lenes_speed_law,
                                     los_heading,
                                     nelson_line_course,
                                     nelson_orbit_course,
                                     speed_law,
                                     tlos_lookahead,
                                     vf_offset,
                                     vf_radius,
                                     vfalos_heading,
                                     vfalos_rate,
                                     vfilos_heading,
                                     vfilos_rate,
)
from usvlos.guidance.law import (
                                     LAWS,
                                     GuidanceLaw,
                                     LawInputs,
                                     LawState,
                                     law_class,
                                     make_law,
                                     param,
                                     register,
)
from usvlos.guidance.laws import ALOS, BUILTIN_LAWS, ILOS, L1, LOS, TLOS, VFALOS, VFILOS, Nelson
from usvlos.guidance.speed import SpeedLaw

__all__ = [
    "GuidanceLaw", "LawInputs", "LawState", "param", "register", "law_class",
    "LOS", "ILOS", "ALOS", "TLOS", "VFILOS", "VFALOS", "Nelson", "L1", "BUILTIN_LAWS",
    "CourseLOS",
    "LAWS", "make_law", "SpeedLaw",
    "los_heading", "ilos_heading", "ilos_rate", "alos_heading", "alos_rate", "tlos_lookahead",
    "vf_offset", "vf_radius", "vfalos_heading", "vfalos_rate", "vfilos_heading", "vfilos_rate",
    "nelson_line_course", "nelson_orbit_course", "speed_law", "lenes_speed_law",
    "l1_distance", "l1_course", "l1_lateral_acceleration",
]
