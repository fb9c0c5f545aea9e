"""Contract checks a user can run on their own declarations (scikit-learn's
``check_estimator`` for usvlos).

:func:`check_law` checks a guidance law class: its declaration (shapes and order of
``rates`` and ``limits``, state names, a frozen dataclass with ``eq=False``), the
validation of its parameters, and then compiles it into the simulation loop and replays the
run's guidance updates in plain Python (:class:`usvlos.guidance.LawState`): the compiled
heading, course, regulated error and states must equal the Python ones, and be finite.
Every failure is reported in one line.

:func:`check_vessel` checks a vessel class the same way: its contract
(:func:`usvlos.vessels.check_contract`: named state slots, velocity slots and frame, actuation
channels), the validation of its parameters and its envelope, and then compiles the loop
for it, runs it with a log row at every step, and replays each step that follows a guidance
update in Python (:func:`usvlos.reference.rk4_replay`: RK4 on the vessel's own
``derivatives``, then its ``after_step``, with the logged commands held): the compiled and
replayed states must agree, and every logged value the vessel declares must be finite.

Examples
--------
>>> from usvlos.guidance import LOS
>>> check_law(LOS, compile=False)
"""

from __future__ import annotations

import math
from dataclasses import MISSING, fields, is_dataclass

import numpy as np

from usvlos.guidance.law import DeclarationError, LawState, check_declaration

__all__ = ["check_law", "LawCheckError", "check_vessel", "VesselCheckError"]


class LawCheckError(AssertionError):
    """A law failed :func:`check_law`; ``failures`` lists one line per failed check."""

    def __init__(self, name, failures):
        self.failures = list(failures)
        super().__init__(f"check_law({name}): {len(self.failures)} failure(s)\n"
                         + "\n".join(f"- {f}" for f in self.failures))


class VesselCheckError(AssertionError):
    """A vessel failed :func:`check_vessel`; ``failures`` lists one line per failed check."""

    def __init__(self, name, failures):
        self.failures = list(failures)
        super().__init__(f"check_vessel({name}): {len(self.failures)} failure(s)\n"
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


def _vessel_parameter_failures(cls):
    """Each float parameter of a vessel dataclass must refuse NaN and a string, naming
    itself."""
    out = []
    if not is_dataclass(cls):
        return out
    for f in fields(cls):
        if not f.init or f.default is MISSING or isinstance(f.default, bool) or not isinstance(
                f.default, (int, float)):
            continue
        for shown, value in (("nan", math.nan), ("'1'", "1")):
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
                out.append(f"parameters: {f.name}={shown} is accepted")
    return out


def _envelope_failures(vessel):
    out = []
    p = vessel.params()
    if not (isinstance(p, np.ndarray) and p.ndim == 1 and p.dtype == np.float64
            and np.all(np.isfinite(p))):
        out.append(f"params: params() must be a 1-D float64 array of finite values, got {p!r}")
    dt = vessel.max_dt
    if not (isinstance(dt, (int, float)) and dt > 0):
        out.append(f"envelope: max_dt={dt!r} must be a number > 0 (math.inf: no limit)")
    vmax = vessel.max_speed
    if vmax is not None and not (isinstance(vmax, (int, float)) and math.isfinite(vmax)
                                 and vmax > 0):
        out.append(f"envelope: max_speed={vmax!r} must be None or a finite number > 0")
    return out


def _vessel_replay_failures(vessel, law, path, duration, rtol):
    """Simulate with a log row at every step; replay each step after a guidance update."""
    import usvlos as ul
    from usvlos.reference import rk4_replay
    from usvlos.simulate import SimulationError

    cls = type(vessel)
    dt = min(0.05, 0.5 * vessel.max_dt)
    current = ul.Current(speed=0.2, direction=math.radians(40.0))
    speed = 1.0 if vessel.max_speed is None else min(1.0, 0.5 * vessel.max_speed)
    try:
        res = ul.simulate(vessel, path, law, duration=round(duration / (2 * dt)) * 2 * dt,
                          dt=dt, speed=speed, current=current, initial=dict(y=4.0), seed=0,
                          log_rate=1.0 / dt, guidance_rate=0.5 / dt)
    except SimulationError as e:
        return [f"simulation: {e}"]
    except ValueError as e:
        return [f"simulate: {e}"]
    d = res.run(0)
    skip = set(cls.not_applicable())
    shown = [c for c in d.columns if c not in skip and c != "run"]
    bad = [c for c in shown if not np.all(np.isfinite(d[c].to_numpy()))]
    if bad:
        return [f"outputs: the logged {bad} are not all finite"]
    for c in skip & set(d.columns):
        if not np.all(np.isnan(d[c].to_numpy())):
            return [f"outputs: {c} does not apply ({cls.not_applicable()[c]}) but is not NaN"]
    slots = ["x", "y", "psi", "u", "v", "r", "n1", "n2"]
    S = d[slots].to_numpy()
    cn = current.speed * math.cos(current.direction)
    ce = current.speed * math.sin(current.direction)
    cmd = d[["n1_cmd", "n2_cmd", "psi_d"]].to_numpy()
    for j in range(0, len(d) - 1, 2):                   # the rows of the guidance updates
        held = (cmd[j, 0], cmd[j, 1], cn, ce, 0.0, 0.0, 0.0, cmd[j, 2])
        want = rk4_replay(vessel, S[j], held, dt)
        err = np.abs(S[j + 1] - want) / np.maximum(1.0, np.abs(want))
        if np.any(err > rtol):
            k = int(np.argmax(err))
            return [f"replay: slot {k} ({cls.STATES[k]}) is {S[j + 1, k]!r} in the compiled "
                    f"loop and {want[k]!r} in Python (reference.rk4_replay) at t = "
                    f"{d['t'].iloc[j + 1]:.2f} s"]
    return []


def check_vessel(vessel_cls, *, vessel=None, compile=True, law=None, path=None,
                 duration=10.0, rtol=1e-9):
    """Check a vessel class against the contract of :class:`usvlos.vessels.VesselModel`.

    Parameters
    ----------
    vessel_cls : type
        The vessel class (a :class:`usvlos.vessels.VesselModel` subclass).
    vessel : VesselModel, optional
        The instance to simulate (default: ``vessel_cls()``).
    compile : bool
        Also compile the loop for the class and replay its steps in Python (tens of seconds
        the first time for a new class, cached afterwards for a class declared in a module).
    law, path : optional
        The law and path of the replay (default: VFALOS on a path with straight legs and
        12 m arcs, starting 4 m off it, in a 0.2 m/s current).
    duration : float
        Length of the replay, s.
    rtol : float
        Tolerance of the compiled and replayed states, relative to ``max(1, |value|)``.

    Raises
    ------
    VesselCheckError
        Listing every failed check, one line each.

    Examples
    --------
    >>> from usvlos.vessels import Kinematic
    >>> check_vessel(Kinematic, compile=False)
    >>> class Broken(Kinematic):
    ...     VELOCITY = ("u", "speed")
    >>> check_vessel(Broken, compile=False)
    Traceback (most recent call last):
    ...
    usvlos.testing.VesselCheckError: check_vessel(Broken): 1 failure(s)
    - contract: Broken.VELOCITY=('u', 'speed') must name two slots of STATES after x, y, psi: ('u', 'v', 'r', 'n1', 'n2')
    """
    from usvlos.vessels import check_contract

    name = getattr(vessel_cls, "__name__", repr(vessel_cls))
    try:
        check_contract(vessel_cls)
    except ValueError as e:
        raise VesselCheckError(name, [f"contract: {e}"]) from None
    failures = _vessel_parameter_failures(vessel_cls)
    if vessel is None:
        try:
            vessel = vessel_cls()
        except Exception as e:                          # noqa: BLE001 (reported)
            failures.append(f"defaults: {name}() raised {type(e).__name__}: {e}")
    if vessel is not None:
        failures += _envelope_failures(vessel)
        if compile and not failures:
            import usvlos as ul

            law = ul.guidance.VFALOS() if law is None else law
            path = (ul.paths.Waypoints([(0, 0), (60, 0), (60, 40), (0, 40)], turn_radius=12.0)
                    if path is None else path)
            failures += _vessel_replay_failures(vessel, law, path, duration, rtol)
    if failures:
        raise VesselCheckError(name, failures)
