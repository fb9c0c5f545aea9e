"""A malformed law declaration is refused when the class is first used, the mistake named in
one line (as a LawCompileError, a ValueError); LawState gives the same messages."""

import math
from dataclasses import dataclass

import pytest

from usvlos import _engine
from usvlos.guidance import BUILTIN_LAWS, GuidanceLaw, LawState, param
from usvlos.guidance.law import DeclarationError, LawCompileError, check_declaration
from usvlos.testing import LawCheckError, check_law


def _line(exc):
    text = str(exc.value)
    assert "\n" not in text
    return text


def law(states=(), rates=None, limits=None, heading=None, deco="law", **fields):
    """A law class made on the spot (one parameter ``delta`` unless fields are given);
    ``deco``: the dataclass options ("law": frozen=True, eq=False; None: no dataclass)."""
    deco = dict(frozen=True, eq=False) if deco == "law" else deco
    ns = {"__annotations__": {}, "states": states}
    for k, v in (fields or {"delta": param(4.0, low=0.0, low_open=True)}).items():
        ns["__annotations__"][k] = float
        ns[k] = v
    ns["heading"] = staticmethod(heading or (lambda p, x, g: g.gamma_p - math.atan(g.y_e)))
    if rates is not None:
        ns["rates"] = staticmethod(rates)
    if limits is not None:
        ns["limits"] = staticmethod(limits)
    cls = type("Bad", (GuidanceLaw,), ns)
    return dataclass(**deco)(cls) if deco is not None else cls


@pytest.mark.parametrize("make, match", [
    (lambda: law(("z",), rates=lambda p, x, g: (g.y_e, 1.0)),
     r"Bad\.rates returned 2 values for its 1 state \('z',\)"),
    (lambda: law(("z", "w"), rates=lambda p, x, g: g.y_e),
     r"Bad\.rates returned 1 values for its 2 states"),
    (lambda: law(("z",), rates=lambda p, x, g: g.y_e, limits=lambda p: ((1.0, -1.0),)),
     r"Bad\.limits: the bounds of z \(1\.0, -1\.0\) must satisfy low <= high"),
    (lambda: law(("z",), rates=lambda p, x, g: g.y_e, limits=lambda p: (-1.0, 1.0)),
     r"Bad\.limits returned \(-1\.0, 1\.0\); return one \(low, high\) pair per state"),
    (lambda: law(("z",), rates=lambda p, x, g: g.y_e, limits=lambda p: ((math.nan, 1.0),)),
     r"must satisfy low <= high \(no NaN\)"),
    (lambda: law(heading=lambda p, x, g: (g.gamma_p, 0.0)),
     r"Bad\.heading returned a tuple of 2; return psi_d or \(psi_d, chi_d, e_v\)"),
    (lambda: law("beta_hat", rates=lambda p, x, g: g.y_e),
     r"Bad\.states='beta_hat' is a string; give a tuple of names, e\.g\. states = "
     r"\('beta_hat',\)"),
    (lambda: law(("z", "z"), rates=lambda p, x, g: (1.0, 1.0)), r"appear twice"),
    (lambda: law(("z",)), r"Bad: a law with states \('z',\) must declare rates\(p, x, g\)"),
    (lambda: law(deco=None), r"Bad is not a dataclass: declare it with "
                             r"@dataclass\(frozen=True, eq=False\)"),
    (lambda: law(deco=dict(frozen=True)), r"Bad is declared @dataclass without eq=False"),
    (lambda: law(deco=dict(eq=False)), r"Bad is declared @dataclass without frozen=True"),
    (lambda: law(deco=dict()), r"without frozen=True and eq=False"),
])
def test_each_mistake_is_named_in_one_line(make, match):
    cls = make()
    with pytest.raises(DeclarationError, match=match) as e:
        cls()
    _line(e)
    assert issubclass(DeclarationError, LawCompileError) and issubclass(LawCompileError,
                                                                        ValueError)
    assert _engine.LawCompileError is LawCompileError


@pytest.mark.parametrize("state", ["y_e", "run", "psi_d"])
def test_a_state_named_like_a_log_column_is_refused_before_compiling(state):
    cls = law((state,), rates=lambda p, x, g: g.y_e)
    with pytest.raises(LawCompileError, match=rf"state names \['{state}'\] are taken by the "
                                              "simulation log's columns") as e:
        _engine.engine(cls, type(None))
    _line(e)
    with pytest.raises(LawCheckError, match=rf"- declaration: .*\['{state}'\] are taken"):
        check_law(cls, compile=False)


def test_the_engine_and_lawstate_check_the_same_way():
    cls = law(("z",), rates=lambda p, x, g: (g.y_e, 1.0))
    with pytest.raises(LawCompileError, match="returned 2 values"):
        _engine.engine(cls, type(None))           # before any compilation
    with pytest.raises(DeclarationError, match="returned 2 values"):
        check_declaration(cls)
    good = law(("z",), rates=lambda p, x, g: g.y_e)()
    object.__setattr__(good, "delta", 4.0)
    assert LawState(good).update(gamma_p=0.0, kappa=0.0, y_e=0.0, U=1.5, dt=0.1) == 0.0


@pytest.mark.parametrize("kw, match", [
    (dict(low=math.nan), r"param\(1\.0, low=nan\): a bound must be finite; give low=None"),
    (dict(high=math.inf), r"a bound must be finite; give high=None for no bound"),
    (dict(low="0"), r"param\(1\.0, low='0'\): a bound is a real number or None \(no bound\), "
                    r"not str"),
    (dict(low=True), r"not bool"),
    (dict(low=2.0, high=1.0), r"the interval is empty; low must be below high"),
    (dict(low=1.0, high=1.0, low_open=True), r"the interval is empty"),
    (dict(low_open="yes"), r"low_open='yes'\) must be True or False"),
    (dict(doc=3), r"doc and unit are strings"),
])
def test_param_checks_its_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        param(1.0, **kw)


def test_a_frozen_law_cannot_be_mutated_after_validation():
    cls = law()
    inst = cls(delta=2.0)
    with pytest.raises(AttributeError):
        inst.delta = -1.0


def test_a_law_whose_function_raises_at_the_probe_point_is_not_refused():
    """heading divides by y_e - 1, which is 0 at the probe; numba's numpy error model gives
    inf there, the simulator reports a non-finite heading if it happens: not a declaration
    mistake."""
    cls = law(heading=lambda p, x, g: g.gamma_p - 1.0 / (g.y_e - 1.0))
    assert cls().delta == 4.0


@pytest.mark.parametrize("cls", BUILTIN_LAWS, ids=lambda c: c.__name__)
def test_every_builtin_declaration_passes(cls):
    check_declaration(cls)
    LawState(cls())


def test_check_law_reports_unvalidated_parameters_one_line_each():
    @dataclass(frozen=True, eq=False)
    class Unchecked(GuidanceLaw):
        delta: float = param(4.0, low=0.0, low_open=True)
        k: float = param(1.0, low=0.0, high=2.0)

        def __post_init__(self):                     # forgets the base class's validation
            pass

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - p.k * math.atan(g.y_e / p.delta)

    with pytest.raises(LawCheckError) as e:
        check_law(Unchecked, compile=False)
    lines = e.value.failures
    assert "parameters: delta=0 is accepted; it is outside what param(...) allows" in lines
    assert "parameters: k=2 + 1 is accepted; it is outside what param(...) allows" in lines
    assert len(lines) == 7 and all("\n" not in x for x in lines)   # nan, '1', bound: 2 + 3


def test_check_law_reports_a_non_finite_heading_of_the_compiled_loop():
    @dataclass(frozen=True, eq=False)
    class Blows(GuidanceLaw):
        delta: float = param(4.0, low=0.0, low_open=True)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - math.atan(g.y_e / p.delta) + (math.nan if g.t > 2.0 else 0.0)

    with pytest.raises(LawCheckError, match=r"- simulation: Blows returned a non-finite heading "
                                            r"in run 0 at t = 2\.100 s"):
        check_law(Blows, duration=5.0)


@pytest.mark.slow
@pytest.mark.parametrize("cls", BUILTIN_LAWS, ids=lambda c: c.__name__)
def test_every_builtin_law_passes_check_law(cls):
    """Compiled and replayed in Python on the kinematic boat (one compile per law)."""
    check_law(cls)


def test_a_compile_error_ends_with_numbas_reason_and_the_users_file_and_line():
    import usvlos as ul

    @dataclass(frozen=True, eq=False)
    class Typo(GuidanceLaw):
        delta: float = param(4.0, low=0.0, low_open=True)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - math.atan(g.y_ee / p.delta)    # y_ee: misspelt

    line = Typo.heading.__code__.co_firstlineno + 2
    with pytest.raises(LawCompileError) as e:
        ul.simulate(ul.vessels.Kinematic(), ul.paths.Line((0, 0), (50, 0)), Typo(),
                    duration=1.0)
    text = _line(e)
    assert text.startswith("Typo: its heading/rates could not be compiled")
    assert text.endswith(f"Unknown attribute 'y_ee' of type LawInputs(float64 x 12) "
                         f"({__file__}, line {line})"), text
    assert "Failed in nopython mode" not in text


def test_a_law_with_too_many_parameters_is_refused_before_a_long_compile():
    from usvlos.guidance.law import MAX_PARAMETERS
    many = {f"k{i}": param(1.0) for i in range(MAX_PARAMETERS + 1)}
    with pytest.raises(DeclarationError, match=rf"Bad has {MAX_PARAMETERS + 1} parameters, more "
                                               rf"than {MAX_PARAMETERS}: the compiled loop"):
        law(**many)()
    assert len(law(**dict(list(many.items())[:MAX_PARAMETERS]))().parameter_names()) == 512
