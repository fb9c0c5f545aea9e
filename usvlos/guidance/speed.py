"""Desired-speed laws: a constant speed, the paper's eq. 30, or Lenes' variant."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usvlos._validate import as_batch, check_positive

__all__ = ["SpeedLaw", "SPEED_CONSTANT", "SPEED_PAPER", "SPEED_LENES"]

SPEED_CONSTANT, SPEED_PAPER, SPEED_LENES = 0, 1, 2


@dataclass(frozen=True, eq=False)
class SpeedLaw:
    """Cross-track and course-error dependent desired speed (paper eq. 30).

    ``U_d = max(U_max (1 - |y_e|/y_max - |chi_err|/chi_max) + U_min, U_min)``, implemented as
    written (peak ``U_max + U_min``); ``variant="lenes"`` drops the ``+ U_min`` (Lenes 2019).
    The course error is ``ssa(chi - chi_d)``: measured course over ground against the law's
    LOS course.

    Examples
    --------
    >>> SpeedLaw(u_max=1.0, u_min=0.5).peak
    1.5
    """

    u_max: float = 1.5
    u_min: float = 0.5
    y_max: float = 5.0
    chi_max: float = math.pi / 2
    variant: str = "paper"

    def __post_init__(self):
        for name in ("u_max", "u_min", "y_max", "chi_max"):
            check_positive(name, getattr(self, name))
        if self.variant not in ("paper", "lenes"):
            raise ValueError(f"variant={self.variant!r} must be 'paper' or 'lenes'")

    @property
    def mode(self):
        return SPEED_PAPER if self.variant == "paper" else SPEED_LENES

    @property
    def peak(self):
        return self.u_max + self.u_min if self.variant == "paper" else self.u_max

    def matrix(self, n):
        return np.column_stack([as_batch(k, getattr(self, k), n)
                                for k in ("u_max", "u_min", "y_max", "chi_max")])
