"""The compile cache filled ahead of use: ``usvlos cache warm``, which ``make`` runs.

After the environment is installed, ``make`` compiles the built-in laws and the loops of the
built-in vessel classes once, so that the README's commands (and the test suite's workers)
find them cached instead of each compiling them on first use; when they are cached already
nothing is compiled or loaded (:func:`usvlos._engine.is_cached` reads the files only).
"""

from __future__ import annotations

from usvlos import _engine, paths
from usvlos.simulate import simulate

__all__ = ["warm"]


def _builtin_vessels():
    from usvlos import vessels
    return (vessels.Otter(), vessels.Kinematic())


def warm(laws=None, vessels=None):
    """Compile, once, each law's step and each vessel class's loop that the on-disk cache does
    not hold yet, by a 2 s run of each (law, vessel) pair not cached.

    Parameters
    ----------
    laws : sequence of GuidanceLaw classes, optional
        Default: the built-in laws (:data:`usvlos.guidance.laws.BUILTIN_LAWS`), each with its
        default parameters.
    vessels : sequence of VesselModel instances, optional
        Default: an Otter and a Kinematic vessel (the loops of both vessel classes).

    Returns
    -------
    list of tuple
        The ``(law class name, vessel class name)`` pairs that were run; empty when everything
        was cached (then nothing is compiled or loaded).

    Examples
    --------
    >>> from usvlos import _warm, vessels
    >>> from usvlos.guidance import LOS
    >>> _ = _warm.warm([LOS], [vessels.Kinematic()])   # compiles what is not cached
    >>> _warm.warm([LOS], [vessels.Kinematic()])       # cached now: nothing to do
    []
    """
    from usvlos.guidance.laws import BUILTIN_LAWS  # read here: tests may replace it
    laws = BUILTIN_LAWS if laws is None else tuple(laws)
    vessels = _builtin_vessels() if vessels is None else tuple(vessels)
    line = paths.Line((0.0, 0.0), (100.0, 0.0))
    ran = []
    for vessel in vessels:
        for law in laws:
            if _engine.is_cached(law, type(vessel)):
                continue
            simulate(vessel, line, law(), duration=2.0, initial=dict(y=1.0))
            ran.append((law.__name__, type(vessel).__name__))
    return ran
