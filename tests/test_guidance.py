"""Guidance laws: the equations, their reductions, and the facts docs/theory.md lists."""

import math

import numpy as np
import pytest

import usvlos as ul
from usvlos import guidance as g


def test_vf_offset_table_of_the_equation_sheet():
    r = np.array([1.5, 3, 5, 10, 20, 50])
    expected = [0.73, 0.53, 0.37, 0.21, 0.105, 0.04]
    np.testing.assert_allclose(g.vf_offset(1 / r, 0.3, 1.0), expected, atol=0.006)
    # delta = r - r_v, odd in kappa, bounded by r_min, zero on lines
    np.testing.assert_allclose(r - g.vf_radius(r, 0.3, 1.0), g.vf_offset(1 / r, 0.3, 1.0),
                               rtol=1e-12)
    assert g.vf_offset(-0.1, 0.3, 1.0) == -g.vf_offset(0.1, 0.3, 1.0)
    assert g.vf_offset(0.0, 0.3, 1.0) == 0.0
    assert abs(g.vf_offset(1e9, 0.3, 1.0)) < 1.0


@pytest.mark.parametrize("ye", [-30.0, -1.0, 0.0, 0.5, 12.0])
def test_vfalos_is_alos_on_straight_lines(ye):
    assert g.vfalos_heading(0.3, ye, 0.0, 0.05, 5.0, 0.3, 1.0) == \
        g.alos_heading(0.3, ye, 0.05, 5.0)
    assert g.vfalos_rate(ye, 0.0, 5.0, 0.002, 0.3, 1.0) == g.alos_rate(ye, 5.0, 0.002)


def test_vfalos_is_paper_eq_16_17_on_a_counter_clockwise_circle():
    """Paper: psi_d = gamma_c - pi/2 - beta_hat - atan((d - r_v)/Delta) (CCW circle)."""
    rng = np.random.default_rng(1)
    r, k, r_min, delta, gamma = 8.0, 0.3, 1.0, 5.0, 0.002
    for _ in range(50):
        d = rng.uniform(0.5, 30.0)
        gamma_c = rng.uniform(-math.pi, math.pi)
        beta_hat = rng.uniform(-0.2, 0.2)
        r_v = g.vf_radius(r, k, r_min)
        paper = gamma_c - math.pi / 2 - beta_hat - math.atan((d - r_v) / delta)
        paper_rate = gamma * delta * (d - r_v) / math.sqrt(delta ** 2 + (d - r_v) ** 2)
        # our form: CCW -> gamma_p = gamma_c - pi/2, y_e = d - r (outside is starboard), kappa = -1/r
        ours = g.vfalos_heading(gamma_c - math.pi / 2, d - r, -1 / r, beta_hat, delta, k, r_min)
        assert ours == pytest.approx(paper, abs=1e-12)
        assert g.vfalos_rate(d - r, -1 / r, delta, gamma, k, r_min) == \
            pytest.approx(paper_rate, abs=1e-15)


def test_paper_sign_on_a_clockwise_circle_would_be_positive_feedback():
    """Mirror image for CW: the vessel outside (y_e < 0) must turn to starboard (psi_d up)."""
    r = 10.0
    outside = g.vfalos_heading(0.0, -3.0, 1 / r, 0.0, 5.0, 0.3, 1.0)
    assert outside > 0
    assert g.vfalos_rate(-3.0, 1 / r, 5.0, 0.002, 0.3, 1.0) < 0   # beta_hat turns it further in


def test_ilos_linearises_to_alos_with_gain_sigma_over_delta_squared():
    delta, sigma = 5.0, 0.05
    ye = 1e-4
    # d/dt(sigma y_int / Delta) vs beta_hat' for small errors
    ilos = sigma / delta * g.ilos_rate(ye, 0.0, delta, sigma)
    alos = g.alos_rate(ye, delta, sigma / delta ** 2)
    assert ilos == pytest.approx(alos, rel=1e-6)


def test_tlos_lookahead_limits():
    assert g.tlos_lookahead(0.0, 1.0, 4.0, 1.0) == 4.0
    assert g.tlos_lookahead(100.0, 1.0, 4.0, 1.0) == pytest.approx(1.0)
    assert g.tlos_lookahead(1.0, 1.0, 4.0, 1.0) == pytest.approx(3 * math.exp(-1) + 1)


def test_nelson_line_with_chi_inf_90_deg_is_los_with_delta_one_over_k():
    for ye in (-7.0, 0.3, 40.0):
        assert g.nelson_line_course(0.2, ye, 0.25, math.pi / 2) == \
            pytest.approx(g.los_heading(0.2, ye, 4.0), abs=1e-12)


def test_speed_law_as_written_and_lenes():
    assert g.speed_law(0.0, 0.0, 1.5, 0.5, 5.0, math.pi / 2) == pytest.approx(2.0)
    assert g.speed_law(10.0, 0.0, 1.5, 0.5, 5.0, math.pi / 2) == pytest.approx(0.5)
    assert g.speed_law(1.0, 0.2, 1.5, 0.5, 5.0, math.pi / 2) == \
        pytest.approx(1.5 * (1 - 0.2 - 0.2 / (math.pi / 2)) + 0.5)
    assert g.lenes_speed_law(0.0, 0.0, 1.5, 0.5, 5.0, math.pi / 2) == pytest.approx(1.5)


def test_law_state_object_matches_pure_functions():
    law = g.VFALOS(delta=5.0, gamma=0.01, k=0.3, r_min=1.0).state()
    beta = 0.0
    for ye, kap in [(2.0, 0.0), (1.0, 0.1), (-0.5, -0.2)]:
        psi = law.update(0.1, kap, ye, 1.5, 0.1)
        assert psi == pytest.approx(g.vfalos_heading(0.1, ye, kap, beta, 5.0, 0.3, 1.0))
        beta += 0.1 * g.vfalos_rate(ye, kap, 5.0, 0.01, 0.3, 1.0)
        assert law.beta_hat == pytest.approx(beta)


def test_projection_keeps_beta_hat_bounded():
    law = g.ALOS(delta=1.0, gamma=1.0, beta_max=math.radians(10)).state()
    for _ in range(100):
        law.update(0.0, 0.0, 50.0, 1.5, 0.1)
    assert law.beta_hat == pytest.approx(math.radians(10))


@pytest.mark.parametrize("cls, kw, name", [
    (g.LOS, dict(delta=0.0), "delta"),
    (g.LOS, dict(delta=-2.0), "delta"),
    (g.ALOS, dict(gamma=-0.1), "gamma"),
    (g.ALOS, dict(delta=float("nan")), "delta"),
    (g.VFALOS, dict(k=0.0), "k"),
    (g.VFALOS, dict(r_min=-1.0), "r_min"),
    (g.VFALOS, dict(beta_max=2.0), "beta_max"),
    (g.ILOS, dict(sigma=-1.0), "sigma"),
    (g.TLOS, dict(delta_min=5.0, delta_max=4.0), "delta_max"),
    (g.VFILOS, dict(delta=np.array([1.0, np.inf])), "delta"),
    (g.Nelson, dict(k_line=-0.1), "k_line"),
])
def test_bad_law_parameters_are_refused(cls, kw, name):
    with pytest.raises(ValueError, match=name):
        cls(**kw)


def test_r_min_that_makes_r_v_nonpositive_is_refused():
    path = ul.paths.Circle(center=(0, 0), radius=1.0)
    with pytest.raises(ValueError, match="r_min"):
        g.VFALOS(k=0.3, r_min=2.0).check_path(path)
    g.VFALOS(k=0.3, r_min=0.5).check_path(path)          # r_v = 0.67 m > 0 is fine
    with pytest.raises(ValueError, match="r_min"):
        ul.simulate(ul.vessels.Otter(), path, g.VFALOS(r_min=np.array([0.5, 3.0])),
                    duration=1.0)


def test_make_law_by_name():
    assert isinstance(g.make_law("VFALOS", delta=3.0), g.VFALOS)
    with pytest.raises(ValueError, match="'pid'"):
        g.make_law("pid")


def test_tlos_kappa_arc_applies_lenes_rule_on_arcs_only():
    """TLOS uses Delta_min where |kappa| > kappa_arc and the time-varying lookahead elsewhere:
    on a gently curved stretch (kappa below the threshold) the heading equals the plain
    time-varying-lookahead LOS; on a tight arc it is LOS with Delta_min."""
    law, plain = g.TLOS(kappa_arc=0.05).state(), g.TLOS(kappa_arc=0.05)
    y_e = 0.5
    d_tv = g.tlos_lookahead(y_e, plain.delta_min, plain.delta_max, plain.k_delta)
    gentle = law.update(gamma_p=0.0, kappa=0.01, y_e=y_e, U=1.5, dt=0.1)
    tight = law.update(gamma_p=0.0, kappa=-0.1, y_e=y_e, U=1.5, dt=0.1)
    assert gentle == pytest.approx(g.los_heading(0.0, y_e, d_tv), abs=1e-15)
    assert tight == pytest.approx(g.los_heading(0.0, y_e, plain.delta_min), abs=1e-15)
    # the default threshold 0: any curvature is an arc (Lenes' rule as before)
    assert g.TLOS().state().update(gamma_p=0.0, kappa=0.01, y_e=y_e, U=1.5, dt=0.1) == \
        pytest.approx(g.los_heading(0.0, y_e, plain.delta_min), abs=1e-15)
    with pytest.raises(ValueError, match="kappa_arc"):
        g.TLOS(kappa_arc=-0.1)
