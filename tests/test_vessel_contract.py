"""A vessel is one declaration: its state slots, velocity frame and actuation channels are
named, the loop, the log and the metrics follow, and a new vessel declared here (outside the
package) runs in a single run, a batch, a sweep and a scenario file."""

import math
from dataclasses import dataclass

import numba
import numpy as np
import pytest

import usvlos as ul
from usvlos.testing import VesselCheckError, check_vessel
from usvlos.vessels import VesselModel, check_contract, make_vessel, register_vessel


@numba.njit(cache=True)
def _nomoto_derivatives(p, psi, u, v, r, delta, n2, delta_c, u_c, cn, ce, d0, d1, d2, psi_d):
    """First-order (Nomoto) yaw ``T r' + r = K delta`` with a rudder lag and a surge lag;
    ``u, v`` through the water, the current added to the position."""
    c = math.cos(psi)
    s = math.sin(psi)
    return (u * c - v * s + cn, u * s + v * c + ce, r, (u_c - u) / p[2], 0.0,
            (p[0] * delta - r) / p[1], (delta_c - delta) / p[3], 0.0)


@numba.njit(cache=True)
def _nomoto_actuate(p, cp, cs, s, psi_d, U_d, psi_m, r_turn, cn, ce, dt):
    """Rudder command ``k_psi ssa(psi_d - psi) - k_r r`` within +-delta_max; surge command U_d."""
    e = math.atan2(math.sin(psi_d - psi_m), math.cos(psi_d - psi_m))
    dc = min(max(p[5] * e - p[6] * s[5], -p[4]), p[4])
    return dc, U_d, 0.0, 0.0, 0.0


@dataclass(frozen=True)
class Nomoto(VesselModel):
    """A rudder boat with first-order yaw: not the 8 slots of a twin-propeller hull."""

    K: float = 0.4
    T: float = 3.0
    surge_time_constant: float = 4.0
    rudder_time_constant: float = 0.5
    max_rudder: float = 0.6
    k_psi: float = 3.0
    k_r: float = 4.0
    name: str = "Nomoto"

    STATES = ("x", "y", "psi", "u_w", "v_w", "r", "delta", "spare")
    VELOCITY = ("u_w", "v_w")
    VELOCITY_FRAME = "water"
    INPUTS = ("delta", "u_ref")
    INPUT_UNIT = "rad, m/s"
    FORCES = False
    actuation = f"{__name__}:_nomoto_actuate"
    derivatives = staticmethod(_nomoto_derivatives)
    after_step = None

    def __post_init__(self):
        for f in ("K", "T", "surge_time_constant", "rudder_time_constant", "max_rudder",
                  "k_psi", "k_r"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
                    and math.isfinite(v)):
                raise ValueError(f"{f}={v!r} must be a finite number > 0")

    @property
    def max_speed(self):
        return None

    @property
    def max_yaw_rate(self):
        return self.K * self.max_rudder

    @property
    def max_dt(self):
        return 0.5 * min(self.T, self.surge_time_constant, self.rudder_time_constant)

    def params(self):
        return np.array([self.K, self.T, self.surge_time_constant, self.rudder_time_constant,
                         self.max_rudder, self.k_psi, self.k_r])


register_vessel(Nomoto, "nomoto_test")
PATH = ul.paths.Waypoints([(0, 0), (80, 0), (80, 60)], turn_radius=15.0)
LAW = ul.guidance.VFALOS(delta=6.0, gamma=0.002, k=0.3, r_min=1.0)
KW = dict(duration=60.0, dt=0.05, speed=1.0, current=ul.Current(speed=0.2, direction=0.7))


@pytest.mark.parametrize("cls", [ul.vessels.Vessel3DOF, ul.vessels.Kinematic],
                         ids=["Vessel3DOF", "Kinematic"])
def test_the_builtin_vessels_pass_check_vessel(cls):
    check_vessel(cls)


def test_a_vessel_declared_outside_the_package_passes_check_vessel():
    check_vessel(Nomoto)


def test_check_vessel_reports_each_failure_in_one_line():
    @dataclass(frozen=True)
    class Lax(Nomoto):
        def __post_init__(self):       # accepts anything
            pass

    with pytest.raises(VesselCheckError) as e:
        check_vessel(Lax, compile=False)
    lines = e.value.failures
    assert len(lines) == 14            # 7 float parameters x (NaN, a string)
    assert all(line.startswith("parameters: ") and "\n" not in line for line in lines)


def test_a_malformed_contract_is_refused_naming_the_attribute():
    for attr, value, what in (("STATES", ("x", "y", "u", "psi", "v", "r", "a", "b"), "start with"),
                              ("VELOCITY_FRAME", "air", "must be one of"),
                              ("INPUTS", ("a",), "2 distinct names"),
                              ("FORCES", 1, "True or False")):
        bad = type("Bad", (Nomoto,), {attr: value})
        with pytest.raises(ValueError, match=f"Bad.{attr}=.*{what}"):
            check_contract(bad)


def test_the_new_vessel_in_a_single_run_follows_the_path_with_its_own_speed_over_ground():
    res = ul.simulate(Nomoto(), PATH, LAW, initial=dict(y=5.0), **KW)
    d = res.df
    assert abs(d.y_e.iloc[-1]) < 0.5 and abs(d.y_e.iloc[0]) == pytest.approx(5.0)
    # U and beta_c are over ground: the declared through-water velocity plus the current
    cn, ce = 0.2 * math.cos(0.7), 0.2 * math.sin(0.7)
    ug = d.u + cn * np.cos(d.psi) + ce * np.sin(d.psi)
    vg = d.v - cn * np.sin(d.psi) + ce * np.cos(d.psi)
    np.testing.assert_allclose(d.U, np.hypot(ug, vg), rtol=1e-12)
    np.testing.assert_allclose(d.beta_c, np.arctan2(vg, ug), atol=1e-12)
    assert d.U.iloc[-1] == pytest.approx(math.hypot(1.0 + cn * math.cos(d.psi.iloc[-1]) + ce
                                                    * math.sin(d.psi.iloc[-1]),
                                                    vg.iloc[-1]), rel=1e-3)
    # what does not apply to a rudder boat is NaN, with the declared reason
    assert set(Nomoto.not_applicable()) == {"tau_u", "tau_r", "effort_tau_r", "tv_n"}
    assert d.tau_u.isna().all() and d.tau_r.isna().all()
    m = res.metrics()
    assert m.effort_tau_r.isna().all() and m.tv_n.isna().all()
    assert np.isfinite(m.iae).all()


def test_the_new_vessel_in_a_batch_and_a_sweep():
    res = ul.simulate(Nomoto(), PATH, LAW, initial=dict(y=np.array([-4.0, 2.0, 6.0])),
                      log=False, t_start=20.0, **KW)
    m = res.metrics(t_start=20.0)
    assert len(m) == 3 and (m.max_abs_ye < 3.0).all()
    one = ul.simulate(Nomoto(), PATH, LAW, initial=dict(y=2.0), log=False, t_start=20.0, **KW)
    assert one.metrics(t_start=20.0).iae[0] == pytest.approx(m.iae[1], rel=1e-12)
    sc = ul.Scenario(vessel=Nomoto(), path=PATH, initial=dict(y=3.0), **KW)
    table = ul.sweep(sc, "vfalos", {"delta": [4.0, 8.0]}, seeds=[0, 1], progress=False,
                     t_start=20.0)
    assert len(table) == 4 and np.isfinite(table.iae).all() and table.tv_n.isna().all()


def test_the_new_vessel_is_found_by_name_in_a_scenario_file_and_by_the_cli(tmp_path, capsys):
    from usvlos import cli
    from usvlos.scenario_files import load_scenario

    for model in ("nomoto_test", f"{__name__}:Nomoto"):
        f = tmp_path / "nomoto.toml"
        f.write_text(f'name = "nomoto"\nduration = 20.0\nspeed = 1.0\n[vessel]\nmodel = "{model}"\n'
                     'K = 0.5\n[path]\ntype = "line"\nstart = [0, 0]\nend = [200, 0]\n'
                     '[initial]\ny = 3.0\n[laws.vfalos]\ndelta = 6.0\n')
        scenario, laws = load_scenario(f)
        assert isinstance(scenario.vessel, Nomoto) and scenario.vessel.K == 0.5
    f.write_text(f.read_text().replace("K = 0.5", "Kp = 0.5"))
    with pytest.raises(ValueError, match="Kp"):
        load_scenario(f)
    assert make_vessel("nomoto_test", T=2.0).T == 2.0
    with pytest.raises(ValueError, match="vessel='boat' is not known"):
        make_vessel("boat")
    out = tmp_path / "run.csv"
    assert cli.main(["simulate", "uturn", "--vessel", "nomoto_test", "--duration", "30",
                     "--t-start", "0", "--out", str(out), "--quiet"]) == 0
    assert out.exists()
