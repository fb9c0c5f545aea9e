"""Contract checks a user can run on their own declarations (scikit-learn's
``check_estimator`` for usvlos).

:func:`check_law` checks a guidance law class: its declaration (shapes and order of
``rates`` and ``limits``, state names, a frozen dataclass with ``eq=False``), the
validation of its parameters, and then compiles it into the simulation loop and replays the
run's guidance updates in plain Python (:class:`usvlos.guidance.LawState`): the compiled
heading, course, regulated error and states must equal the Python ones, and be finite.
Every failure is reported in one line.

Examples
--------
>>> from usvlos.guidance import LOS
>>> check_law(LOS, compile=False)
"""

from __future__ import annotations

import math
from dataclasses import MISSING, fields

import numpy as np

from usvlos.guidance.law import DeclarationError, LawState, check_declaration

__all__ = ["check_law", "LawCheckError"]


class LawCheckError(AssertionError):
    """A law failed :func:`check_law`; ``failures`` lists one line per failed check."""

    def __init__(self, name, failures):
        self.failures = list(failures)
        super().__init__(f"check_law({name}): {len(self.failures)} failure(s)\n"
                         + "\n".join(f"- {f}" for f in self.failures))


def _parameter_failures(cls):
    """Each bounded parameter must refuse a value beyond its bound, NaN and a string."""
    out = []
    for f in fields(cls):
        if not f.init or f.default is MISSING:
            continue
        meta = f.metadata
        if meta.get("switch"):
            bad = [("2.0", 2.0), ("'yes'", "yes")]
        else:
            bad = [("nan", math.nan), ("'1'", "1")]
            lo, hi = meta.get("low"), meta.get("high")
            if lo is not None:
                bad.append((f"{lo:g} - 1" if not meta.get("low_open") else f"{lo:g}",
                            lo - 1.0 if not meta.get("low_open") else lo))
            if hi is not None:
                bad.append((f"{hi:g} + 1" if not meta.get("high_open") else f"{hi:g}",
                            hi + 1.0 if not meta.get("high_open") else hi))
        for shown, value in bad:
            try:
                cls(**{f.name: value})
            except ValueError as e:
                if f.name not in str(e):
                    out.append(f"parameters: {f.name}={shown} is refused, but the message "
                               f"does not name {f.name}: {e}")
            except Exception as e:                      # noqa: BLE001 (reported)
                out.append(f"parameters: {f.name}={shown} raised {type(e).__name__} ({e}), "
                           "not a ValueError naming the parameter")
            else:
                out.append(f"parameters: {f.name}={shown} is accepted; it is outside what "
                           "param(...) allows")
    return out


def _replay_failures(law, vessel, path, duration, rtol):
    """Simulate, then replay every guidance update in Python and compare."""
    import usvlos as ul
    from usvlos.simulate import SimulationError

    try:
        # one log row per guidance update: every update is replayed
        res = ul.simulate(vessel, path, law, duration=duration, speed=1.5,
                          initial=dict(y=6.0), seed=0, log_rate=10.0, guidance_rate=10.0)
    except SimulationError as e:
        return [f"simulation: {e}"]
    except ValueError as e:          # LawCompileError included
        return [f"compile: {e}"]
    d = res.run(0)
    if not np.all(np.isfinite(d[["psi_d", "chi_d", "e_v"]].to_numpy())):
        return ["outputs: the compiled heading, course or error is not finite"]
    states = type(law).states
    st = LawState(law)
    for j in range(len(d)):
        row = d.iloc[j]
        for name in states:
            got, want = row[name], getattr(st, name)
            if not math.isfinite(got):
                return [f"outputs: state {name} = {got!r} at t = {row['t']:.2f} s"]
            if not math.isclose(got, want, rel_tol=rtol, abs_tol=rtol):
                return [f"replay: state {name} is {got!r} in the compiled loop and {want!r} "
                        f"in Python (LawState) at t = {row['t']:.2f} s"]
        psi_d = st.update(gamma_p=row["gamma_p"], kappa=row["kappa"], y_e=row["y_e"],
                          U=row["U"], dt=res.scenario.steps_per_update * res.scenario.dt,
                          beta_c=row["beta_c"], x=row["x"], y=row["y"], x_p=row["x_p"],
                          y_p=row["y_p"], s=row["s"], t=row["t"])
        for name, want in (("psi_d", psi_d), ("chi_d", st.chi_d), ("e_v", st.e_v)):
            if not math.isclose(row[name], want, rel_tol=rtol, abs_tol=rtol):
                return [f"replay: {name} is {row[name]!r} in the compiled loop and {want!r} in "
                        f"Python (LawState) at t = {row['t']:.2f} s"]
    return []


def check_law(law_cls, *, law=None, compile=True, vessel=None, path=None, duration=30.0,
              rtol=1e-9):
    """Check a guidance law class against the contract of a declaration.

    Parameters
    ----------
    law_cls : type
        The law class (a :class:`usvlos.guidance.GuidanceLaw` subclass).
    law : GuidanceLaw, optional
        The instance to simulate (default: ``law_cls()``).
    compile : bool
        Also compile the law into the loop and replay the run in Python (tens of seconds
        the first time, cached afterwards for a law declared in a module).
    vessel, path : optional
        The boat and the path of the replay (default: the kinematic boat on a path with
        straight legs and 12 m arcs, starting 6 m off it).
    duration : float
        Length of the replay, s.
    rtol : float
        Relative (and absolute) tolerance of the compiled and Python values.

    Raises
    ------
    LawCheckError
        Listing every failed check, one line each.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> from usvlos.guidance import GuidanceLaw, param
    >>> @dataclass(frozen=True, eq=False)
    ... class Loose(GuidanceLaw):
    ...     k: float = param(1.0, doc="gain")
    ...     states = ("z",)
    ...     @staticmethod
    ...     def heading(p, x, g):
    ...         return g.gamma_p - p.k * g.y_e
    ...     @staticmethod
    ...     def rates(p, x, g):
    ...         return (g.y_e, g.y_e)
    >>> check_law(Loose, compile=False)
    Traceback (most recent call last):
    ...
    usvlos.testing.LawCheckError: check_law(Loose): 1 failure(s)
    - declaration: Loose.rates returned 2 values for its 1 state ('z',); return one rate per state, in the order of states
    """
    name = getattr(law_cls, "__name__", repr(law_cls))
    from usvlos._engine import RESERVED

    try:
        check_declaration(law_cls, law, reserved=RESERVED)
    except DeclarationError as e:
        raise LawCheckError(name, [f"declaration: {e}"]) from None
    failures = _parameter_failures(law_cls)
    if compile:
        import usvlos as ul

        if law is None:
            try:
                law = law_cls()
            except Exception as e:                      # noqa: BLE001 (reported)
                failures.append(f"defaults: {name}() raised {type(e).__name__}: {e}")
        if law is not None:
            vessel = ul.vessels.Kinematic() if vessel is None else vessel
            path = (ul.paths.Waypoints([(0, 0), (60, 0), (60, 40), (0, 40)], turn_radius=12.0)
                    if path is None else path)
            failures += _replay_failures(law, vessel, path, duration, rtol)
    if failures:
        raise LawCheckError(name, failures)
