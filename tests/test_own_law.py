"""A law is one declaration: user laws run in the compiled loop like built-in ones, the
compiled loop agrees with the law's own functions evaluated in Python, errors name the law,
and the on-disk cache serves a law declared in a module."""

import importlib
import inspect
import math
import subprocess
import sys
import textwrap
from dataclasses import dataclass

import numpy as np
import pytest

import usvlos as ul
from usvlos import _engine
from usvlos.guidance import GuidanceLaw, LawInputs, param

LINE = ul.paths.Line((0.0, 0.0), (300.0, 0.0))
ARCS = ul.paths.Waypoints([(0, 0), (60, 0), (60, 40), (0, 40)], turn_radius=12.0)


@dataclass(frozen=True, eq=False)
class MyALOS(GuidanceLaw):
    """ALOS written from scratch by a 'user': must equal the built-in ALOS bit for bit."""

    delta: float = param(10.0, low=0.0, low_open=True)
    gamma: float = param(0.001, low=0.0)
    beta_max: float = param(math.radians(20.0), low=0.0, high=math.pi / 2, low_open=True)
    states = ("beta_hat",)

    @staticmethod
    def heading(p, x, g):
        return (g.gamma_p - x.beta_hat - np.arctan(g.y_e / p.delta),
                g.gamma_p - np.arctan(g.y_e / p.delta), g.y_e)

    @staticmethod
    def rates(p, x, g):
        return p.gamma * p.delta * g.y_e / np.sqrt(p.delta * p.delta + g.y_e * g.y_e)

    @staticmethod
    def limits(p):
        return ((-p.beta_max, p.beta_max),)


@dataclass(frozen=True, eq=False)
class CurvatureLOS(GuidanceLaw):
    """LOS plus a curvature feed-forward of the heading: aims inside arcs by ``k_ff``."""

    delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead, m")
    k_ff: float = param(1.0, low=0.0, doc="feed-forward gain")

    @staticmethod
    def heading(p, x, g):
        return g.gamma_p - math.atan(g.y_e / p.delta) + p.k_ff * math.atan(g.kappa * p.delta)


def _run(law, path=LINE, vessel=None, **kw):
    opts = dict(duration=120.0, speed=1.5, initial=dict(y=8.0),
                current=ul.Current(0.3, np.deg2rad(60.0)), seed=0)
    opts.update(kw)
    return ul.simulate(vessel or ul.vessels.Otter(), path, law, **opts)


def test_user_law_equals_the_builtin_it_copies():
    a = _run(ul.guidance.ALOS(gamma=0.004))
    b = _run(MyALOS(gamma=0.004))
    assert a.columns == b.columns
    np.testing.assert_array_equal(a.log, b.log)          # bit for bit


def test_user_law_batches_and_reports_its_parameters():
    law = CurvatureLOS(k_ff=np.array([0.0, 0.5, 1.0]))
    res = _run(law, path=ARCS, duration=100.0)
    par = res.parameters()
    assert par["k_ff"].tolist() == [0.0, 0.5, 1.0]
    assert par["delta"].tolist() == [5.0] * 3
    m = res.metrics(t_start=40.0)
    # k_ff = 0 is plain LOS: the same numbers as the built-in
    plain = _run(ul.guidance.LOS(delta=5.0), path=ARCS, duration=100.0).metrics(t_start=40.0)
    assert m["rms_ye"][0] == pytest.approx(plain["rms_ye"][0], rel=1e-12)
    # aiming inside the arcs reduces the error on a path that is mostly arcs
    assert m["rms_ye"][2] < m["rms_ye"][0]


def test_validation_comes_from_the_declaration():
    with pytest.raises(ValueError, match=r"k_ff=-1.0 must be >= 0 \(CurvatureLOS\)"):
        CurvatureLOS(k_ff=-1.0)
    with pytest.raises(ValueError, match=r"delta=True must be a real number"):
        CurvatureLOS(delta=True)
    with pytest.raises(ValueError, match=r"delta='abc' must be a real number"):
        CurvatureLOS(delta="abc")
    with pytest.raises(ValueError, match=r"delta=None must be a real number"):
        CurvatureLOS(delta=None)
    with pytest.raises(ValueError, match=r"course=2 must be True or False"):
        ul.guidance.Nelson(course=2)
    with pytest.raises(ValueError, match=r"k=True must be a real number"):
        ul.guidance.VFALOS(k=True)
    with pytest.raises(ValueError, match="different lengths"):
        CurvatureLOS(delta=np.ones(2), k_ff=np.ones(3))


def test_registering_is_one_line_and_names_are_unique():
    ul.guidance.register(CurvatureLOS)
    try:
        assert ul.guidance.make_law("curvaturelos", k_ff=0.5).k_ff == 0.5
        assert ul.guidance.law_class(f"{__name__}:CurvatureLOS") is CurvatureLOS

        @dataclass(frozen=True, eq=False)
        class CurvatureLOS2(GuidanceLaw):
            name = "CurvatureLOS"

            @staticmethod
            def heading(p, x, g):
                return g.gamma_p
        with pytest.raises(ValueError, match="already registered"):
            ul.guidance.register(CurvatureLOS2)
        with pytest.raises(ValueError, match=r"has no parameters \['kff'\]"):
            ul.guidance.make_law("curvaturelos", kff=1.0)
    finally:
        ul.guidance.LAWS.pop("curvaturelos", None)


def test_a_non_finite_heading_is_reported_with_the_law_name():
    @dataclass(frozen=True, eq=False)
    class Broken(GuidanceLaw):
        delta: float = param(5.0)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - math.atan(g.y_e / p.delta) + (math.inf if g.t > 2.0 else 0.0)

    with pytest.raises(ul.SimulationError, match=r"Broken returned a non-finite heading in run 0 "
                                                 r"at t = 2\.100 s") as e:
        _run(Broken(), duration=10.0)
    assert e.value.result.n_runs == 1


def test_a_law_that_cannot_be_compiled_is_reported_with_the_reason():
    @dataclass(frozen=True, eq=False)
    class Uncompilable(GuidanceLaw):
        delta: float = param(5.0)

        @staticmethod
        def heading(p, x, g):
            return {"psi": g.gamma_p}["psi"] + object.__sizeof__(p)

    with pytest.raises(_engine.LawCompileError, match=r"Uncompilable: its heading/rates could "
                                                     r"not be compiled"):
        _run(Uncompilable(), duration=1.0)

    @dataclass(frozen=True, eq=False)
    class NoRates(GuidanceLaw):
        states = ("z",)

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p
    with pytest.raises(_engine.LawCompileError, match="must declare rates"):
        _run(NoRates(), duration=1.0)


@pytest.mark.parametrize("vessel", [ul.vessels.Otter(), ul.vessels.Kinematic(),
                                    ul.vessels.Kinematic(heading_time_constant=1.0)],
                         ids=["otter", "kinematic", "kinematic-lag"])
@pytest.mark.parametrize("law", [ul.guidance.LOS(), ul.guidance.ILOS(sigma=0.2),
                                 ul.guidance.ALOS(gamma=0.01), ul.guidance.TLOS(kappa_arc=0.05),
                                 ul.guidance.VFILOS(sigma=0.2), ul.guidance.VFALOS(gamma=0.01),
                                 ul.guidance.Nelson(), CurvatureLOS()],
                         ids=lambda law: law.name)
def test_compiled_law_step_equals_its_python_form(law, vessel):
    """Replay every guidance update of a run through the law's own functions in Python
    (LawState): the heading, course, error and states agree with the compiled loop."""
    res = _run(law, path=ARCS, vessel=vessel, duration=60.0)
    d = res.run(0)
    st = law.state()
    for j in range(len(d)):
        row = d.iloc[j]
        for name in type(law).states:
            assert getattr(st, name) == pytest.approx(row[name], rel=1e-12, abs=1e-15)
        psi_d = st.update(gamma_p=row["gamma_p"], kappa=row["kappa"], y_e=row["y_e"],
                          U=row["U"], dt=0.1, beta_c=row["beta_c"], x=row["x"], y=row["y"],
                          x_p=row["x_p"],
                          y_p=row["y_p"], s=row["s"], t=row["t"])
        assert psi_d == pytest.approx(row["psi_d"], rel=1e-12, abs=1e-12)
        assert st.chi_d == pytest.approx(row["chi_d"], rel=1e-12, abs=1e-12)
        assert st.e_v == pytest.approx(row["e_v"], rel=1e-12, abs=1e-12)


def test_law_inputs_record_is_documented():
    doc = LawInputs.__doc__
    for name in LawInputs._fields:
        assert f"{name} :" in doc or f", {name} :" in doc or f"{name}, " in doc


@pytest.mark.slow
def test_on_disk_cache_serves_a_law_declared_in_a_module(tmp_path):
    """A law in an importable module is compiled once; a new process loads the loop from
    numba's cache (no compilation: cache hits, and it starts in well under the compile time)."""
    pkg = tmp_path / "mylaws.py"
    pkg.write_text(textwrap.dedent('''
        import math
        from dataclasses import dataclass
        from usvlos.guidance import GuidanceLaw, param

        @dataclass(frozen=True, eq=False)
        class SoftLOS(GuidanceLaw):
            delta: float = param(4.0, low=0.0, low_open=True)
            @staticmethod
            def heading(p, x, g):
                return g.gamma_p - 0.8 * math.atan(g.y_e / p.delta)
    '''))
    script = textwrap.dedent(f'''
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        import usvlos as ul
        from mylaws import SoftLOS
        res = ul.simulate(ul.vessels.Kinematic(), ul.paths.Line((0, 0), (100, 0)), SoftLOS(),
                          duration=20.0, initial=dict(y=3.0))
        loop = ul._engine.engine(SoftLOS, ul.vessels.Kinematic)
        stats = loop.loop.run_serial.stats
        print(f"{{res['y_e'][0, -1]:.12f}} {{sum(stats.cache_hits.values())}} "
              f"{{sum(stats.cache_misses.values())}} {{loop.step.cache_hits}}")
    ''')
    env_run = [sys.executable, "-c", script]
    first = subprocess.run(env_run, capture_output=True, text=True, check=True).stdout.split()
    second = subprocess.run(env_run, capture_output=True, text=True, check=True).stdout.split()
    assert first[0] == second[0]                  # the same numbers
    # the second process compiles nothing: the loop and the law's step come from the cache
    # (the time it takes is measured by benchmarks/bench_first_run.py, not here)
    assert int(second[1]) >= 1 and int(second[2]) == 0, second
    assert int(second[3]) >= 1, second


def test_engine_module_layout_is_derived_from_the_declarations():
    from usvlos import _loop

    cols = _engine.log_columns(ul.guidance.VFALOS)
    assert cols == _loop.COLUMNS + ("beta_hat",)
    for j, c in enumerate(_engine.COLUMNS):
        assert getattr(_loop, f"C_{c}") == j
    assert [_loop.ST_END, _loop.ST_FAIL, _loop.ST_ROWS, _loop.ST_LAW] == list(range(4))
    # every logged value is written once, by name (the vessel state through C_x + j)
    src = inspect.getsource(_loop._run_block)
    state = ("x", "y", "psi", "u", "v", "r", "n1", "n2")
    assert _engine.COLUMNS[1:9] == state
    for c in _engine.COLUMNS:
        if c not in state:
            assert src.count(f"vals[C_{c}] = ") == 1, c
    # the carried variables are loaded and kept in the order of CARRIED
    names = [v for v, _ in _loop.CARRIED]
    store = inspect.signature(_loop._store).parameters
    assert list(store)[2:] == names
    load = inspect.getsource(_loop._load)
    assert load.count("W[o") == len(names)
    assert [v for v, kind in _loop.CARRIED if kind == "i"] == ["row", "i_prev", "m_nwin",
                                                               "m_phase", "leg", "leg_used"]
    assert src.count(") = _load(W, b)") == 1 and src.count("_store(W, b, ") == 2
    importlib.import_module("usvlos.simulate")


def test_a_user_law_in_a_scenario_file_and_on_the_command_line(tmp_path, monkeypatch, capsys):
    """``law = "package.module:ClassName"`` in a scenario file, and ``--law module:Class`` on
    the command line, run a user's law declared in a module."""
    (tmp_path / "mylaws_cli.py").write_text(textwrap.dedent('''
        import math
        from dataclasses import dataclass
        from usvlos.guidance import GuidanceLaw, param

        @dataclass(frozen=True, eq=False)
        class SoftLOS(GuidanceLaw):
            delta: float = param(4.0, low=0.0, low_open=True)
            gain_deg: float = param(0.8, low=0.0)
            turn: float = param(0.1, unit="rad")
            @staticmethod
            def heading(p, x, g):
                return g.gamma_p - p.gain_deg * math.atan(g.y_e / p.delta) + 0.0 * p.turn
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    f = tmp_path / "s.toml"
    f.write_text(textwrap.dedent('''
        duration = 30.0
        [path]
        type = "line"
        start = [0, 0]
        end = [100, 0]
        [initial]
        y = 3.0
        [laws.soft]
        law = "mylaws_cli:SoftLOS"
        delta = 6.0
        turn_deg = 90.0
    '''))
    scenario, laws = ul.load_scenario(f)
    law = laws["soft"]
    assert type(law).__name__ == "SoftLOS" and law.delta == 6.0
    assert law.turn == pytest.approx(math.pi / 2)          # declared unit="rad": degrees allowed
    f.write_text(f.read_text().replace("turn_deg", "delta_deg"))
    with pytest.raises(ValueError, match="delta_deg"):
        ul.load_scenario(f)
    f.write_text(f.read_text().replace("delta_deg = 90.0", ""))
    from usvlos import cli
    assert cli.main(["simulate", str(f), "--law", "soft", "--out", str(tmp_path / "a.csv")]) == 0
    assert cli.main(["simulate", str(f), "--law", "mylaws_cli:SoftLOS", "--set", "delta=5",
                     "--out", str(tmp_path / "b.csv")]) == 0
    import pandas as pd
    a, b = pd.read_csv(tmp_path / "a.csv"), pd.read_csv(tmp_path / "b.csv")
    assert len(a) == len(b) == 301 and a["y_e"].iloc[-1] != b["y_e"].iloc[-1]
