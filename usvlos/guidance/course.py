"""Course-based LOS: the law steers the course over ground, not the heading.

Heading-based LOS commands the heading ``psi_d = gamma_p - atan(y_e / Delta)``; in a current
the course over ground differs from the heading by the crab angle ``beta_c``, so the vessel
settles off the path (LOS) or must learn the crab angle (ALOS, ILOS). A course-based law
commands the course ``chi_d = gamma_p - atan(y_e / Delta)`` (MSS ``LOSchi``) and turns it
into the heading that the autopilot needs with the crab angle *measured* from the velocity
over ground, ``beta_c = atan2(v, u)`` (:class:`usvlos.guidance.LawInputs`):
``psi_d = chi_d - beta_c``.
"""

from __future__ import annotations

from dataclasses import dataclass

from usvlos.guidance.kernels import _los
from usvlos.guidance.law import GuidanceLaw, param

__all__ = ["CourseLOS"]


@dataclass(frozen=True, eq=False)
class CourseLOS(GuidanceLaw):
    """LOS on the course over ground: ``chi_d = gamma_p - atan(y_e / Delta)`` and the
    heading command ``psi_d = chi_d - beta_c``, with the crab angle ``beta_c`` measured from
    the velocity over ground (0 at rest). No state: the measured crab angle stands in for
    ALOS' estimate.

    Examples
    --------
    >>> law = CourseLOS(delta=10.0)
    >>> st = law.state()
    >>> psi_d = st.update(gamma_p=0.0, kappa=0.0, y_e=0.0, U=1.5, dt=0.1, beta_c=0.2)
    >>> print(f"{psi_d:.3f} {st.chi_d:.3f}")
    -0.200 0.000
    """

    delta: float = param(10.0, low=0.0, low_open=True, doc="lookahead distance Delta, m")

    @staticmethod
    def heading(p, x, g):
        chi_d = _los(g.gamma_p, g.y_e, p.delta)
        return chi_d - g.beta_c, chi_d, g.y_e
