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

:func:`check_environment` checks an environment element class
(:class:`usvlos.environment.EnvironmentElement`) the same way: its declaration, the
validation of its parameters, its table (shape, finite values, one realisation per seed, a
constant element constant), and then runs it in the simulation loop and replays the run's
dynamics in plain Python: two RK4 steps of the vessel's own ``state_derivative`` from each
logged row, with the element's force (rotated from NED with each stage's heading) or current
held as the loop holds them, must reach the next row.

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

__all__ = ["check_law", "LawCheckError", "check_vessel", "VesselCheckError", "check_environment",
           "EnvironmentCheckError"]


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


class EnvironmentCheckError(AssertionError):
    """An element failed :func:`check_environment`; ``failures`` lists one line per failed
    check."""

    def __init__(self, name, failures):
        self.failures = list(failures)
        super().__init__(f"check_environment({name}): {len(self.failures)} failure(s)\n"
                         + "\n".join(f"- {f}" for f in self.failures))


def _refusal_failures(cls, name, bad, accepted=""):
    """``cls(name=value)`` for each ``(shown, value)`` of ``bad`` must raise a ValueError
    naming ``name``: one line per value that does not (``accepted`` ends the line of a value
    that is accepted)."""
    out = []
    for shown, value in bad:
        try:
            cls(**{name: value})
        except ValueError as e:
            if name not in str(e):
                out.append(f"parameters: {name}={shown} is refused, but the message does not "
                           f"name {name}: {e}")
        except Exception as e:                          # noqa: BLE001 (reported)
            out.append(f"parameters: {name}={shown} raised {type(e).__name__} ({e}), not a "
                       "ValueError naming the parameter")
        else:
            out.append(f"parameters: {name}={shown} is accepted{accepted}")
    return out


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
        out += _refusal_failures(cls, f.name, bad, "; it is outside what param(...) allows")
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
        out += _refusal_failures(cls, f.name, (("nan", math.nan), ("'1'", "1")))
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


def _element_parameter_failures(cls, element):
    """Each numeric parameter (a number or a tuple of numbers, not private) must refuse NaN
    and a string with a ValueError naming it."""
    out = []
    for f in fields(cls):
        if not f.init or f.name.startswith("_"):
            continue
        value = getattr(element, f.name)
        if isinstance(value, (bool, np.bool_)):
            continue
        if isinstance(value, (int, float, np.floating, np.integer)):
            bad = [("nan", math.nan), ("'1'", "1")]
        elif (isinstance(value, tuple) and value
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            bad = [(f"({', '.join(['nan'] * len(value))})", (math.nan,) * len(value)),
                   ("'1'", "1")]
        else:
            continue
        out += _refusal_failures(cls, f.name, bad, "; a parameter must refuse what it cannot mean")
    return out


def _table_failures(element, times):
    """The element's table on a guidance grid: its shape, finite values, one realisation
    per seed (and another for another seed is allowed), a constant one constant."""
    from usvlos.environment import FIRST_ELEMENT_STREAM
    from usvlos.simulate import _sample_element

    seeds = np.array([0, 0, 1], dtype=np.int64)
    try:
        table = _sample_element("element", element, seeds, times, 3, element.width,
                                stream=FIRST_ELEMENT_STREAM)
    except Exception as e:                              # noqa: BLE001 (reported)
        return [f"table: sampling raised {type(e).__name__}: {e}"]
    out = []
    if not np.all(np.isfinite(table)):
        out.append("table: a value is not finite")
    if not np.array_equal(table[0], table[1]):
        out.append("table: two runs with the same seed have different tables (draw every "
                   "random number from the generator rng)")
    again = _sample_element("element", element, seeds, times, 3, element.width,
                            stream=FIRST_ELEMENT_STREAM)
    if not np.array_equal(table, again, equal_nan=True):
        out.append("table: sampling twice gives two tables (draw every random number from "
                   "the generator rng)")
    return out


def _environment_replay_failures(element, vessel, path, duration, rtol):
    """Simulate with the element, then replay each logged guidance period in Python."""
    import usvlos as ul
    from usvlos.environment import FIRST_ELEMENT_STREAM
    from usvlos.simulate import SimulationError, _sample_element

    try:
        res = ul.simulate(vessel, path, ul.guidance.LOS(), duration=duration, speed=1.5,
                          initial=dict(y=6.0), seed=0, log_rate=10.0, guidance_rate=10.0,
                          environment=(element,))
    except SimulationError as e:
        return [f"simulation: {e}"]
    except ValueError as e:
        return [f"simulation: {e}"]
    sc = res.scenario
    d = res.run(0)
    cols = ["x", "y", "psi", "u", "v", "r", "n1", "n2"]
    if not np.all(np.isfinite(d[cols].to_numpy())):
        return ["outputs: the run's state is not finite"]
    if element.acts_on == "noise" or getattr(vessel, "after_step", None) is not None:
        return []                    # the measurements or a derived state: no force to replay
    spg, dt = sc.steps_per_update, sc.dt
    times = np.arange(sc.nsteps // spg + 2) * (spg * dt)
    table = _sample_element("element", element, np.zeros(1, dtype=np.int64), times, 1,
                            element.width, stream=FIRST_ELEMENT_STREAM)[0]
    states = d[cols].to_numpy()
    cmds = d[["n1_cmd", "n2_cmd"]].to_numpy()
    k = table.shape[0]
    for g in range(len(d) - 1):
        s = states[g].copy()
        for kg in range(spg):
            row = table[min(g, k - 1)]
            current, force = (0.0, 0.0), (0.0, 0.0, 0.0)
            if element.acts_on == "current":
                if k > 1 and g + 1 < k:
                    w = kg / spg
                    row = (1.0 - w) * table[g] + w * table[g + 1]
                current = (row[0], row[1])

            def f(x, row=row, current=current, force=force, cmd=cmds[g]):
                if element.acts_on == "force":
                    if element.frame == "ned":
                        c, sn = math.cos(x[2]), math.sin(x[2])
                        force = (c * row[0] + sn * row[1], c * row[1] - sn * row[0], row[2])
                    else:
                        force = tuple(row)
                return vessel.state_derivative(x, cmd, current, force)
            k1 = f(s)
            k2 = f(s + 0.5 * dt * k1)
            k3 = f(s + 0.5 * dt * k2)
            k4 = f(s + dt * k3)
            s = s + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        err = np.abs(s - states[g + 1])
        if not np.all(err <= rtol * (1.0 + np.abs(states[g + 1]))):
            j = int(np.argmax(err))
            return [f"replay: {cols[j]} is {states[g + 1, j]!r} in the compiled loop and "
                    f"{s[j]!r} in Python at t = {d['t'].iloc[g + 1]:.2f} s (the element's "
                    "table, frame or varies_in_time is not what the loop applied)"]
    return []


def check_environment(element_cls, *, element=None, compile=True, vessel=None, path=None,
                      duration=10.0, rtol=1e-9):
    """Check an environment element class against the contract of a declaration.

    Parameters
    ----------
    element_cls : type
        The element class (a :class:`usvlos.environment.EnvironmentElement` subclass).
    element : EnvironmentElement, optional
        The instance to check (default: ``element_cls()``).
    compile : bool
        Also run it in the simulation loop and replay the run's dynamics in Python.
    vessel, path : optional
        The boat and the path of the replay (default: the Otter on a straight line, starting
        6 m off it).
    duration : float
        Length of the replay, s.
    rtol : float
        Relative tolerance of the compiled and Python states.

    Raises
    ------
    EnvironmentCheckError
        Listing every failed check, one line each.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> from usvlos.environment import EnvironmentElement
    >>> @dataclass(frozen=True, eq=False)
    ... class Push(EnvironmentElement):
    ...     force: float = 10.0
    ...     varies_in_time = False
    ...     def table(self, times, rng):
    ...         return np.array([self.force, 0.0, 0.0])
    >>> check_environment(Push, compile=False)
    Traceback (most recent call last):
    ...
    usvlos.testing.EnvironmentCheckError: check_environment(Push): 2 failure(s)
    - parameters: force=nan is accepted; a parameter must refuse what it cannot mean
    - parameters: force='1' is accepted; a parameter must refuse what it cannot mean
    """
    import dataclasses

    from usvlos.environment import EnvironmentElement

    name = getattr(element_cls, "__name__", repr(element_cls))
    if not (isinstance(element_cls, type) and issubclass(element_cls, EnvironmentElement)):
        raise EnvironmentCheckError(name, [
            f"declaration: {name} is not a subclass of usvlos.environment.EnvironmentElement"])
    failures = []
    params = getattr(element_cls, "__dataclass_params__", None)
    if not dataclasses.is_dataclass(element_cls) or not params.frozen or params.eq:
        failures.append(f"declaration: {name} must be a frozen dataclass with eq=False "
                        "(@dataclass(frozen=True, eq=False))")
        raise EnvironmentCheckError(name, failures)
    if element is None:
        try:
            element = element_cls()
        except Exception as e:                          # noqa: BLE001 (reported)
            raise EnvironmentCheckError(name, [
                f"defaults: {name}() raised {type(e).__name__}: {e}"]) from None
    try:
        varies = element.varies_in_time
    except Exception as e:                              # noqa: BLE001 (reported)
        varies = None
        failures.append(f"declaration: varies_in_time raised {type(e).__name__}: {e}")
    if varies is not None and not isinstance(varies, (bool, np.bool_)):
        failures.append(f"declaration: varies_in_time is {varies!r}; it must be True or False")
    failures += _element_parameter_failures(element_cls, element)
    if not failures:
        failures += _table_failures(element, np.arange(50) * 0.1)
    if compile and not failures:
        import usvlos as ul

        vessel = ul.vessels.Otter() if vessel is None else vessel
        path = ul.paths.Line((0.0, 0.0), (300.0, 0.0)) if path is None else path
        failures += _environment_replay_failures(element, vessel, path, duration, rtol)
    if failures:
        raise EnvironmentCheckError(name, failures)
