"""The package's plain-Python reference simulator (usvlos.reference) and the compiled loop
simulate the same thing: the equations written twice, once readable, once fast."""

import math

import numpy as np
import pytest

import usvlos as ul
from usvlos import reference

PATH = ul.paths.Waypoints([(0, 0), (150, 0), (150, 150), (0, 150), (0, 300)], turn_radius=10.0)
KW = dict(duration=300.0, dt=0.05, speed=1.5, guidance_rate=10.0,
          current=ul.Current(speed=0.3, direction=math.radians(30.0)),
          initial=dict(x=0.0, y=20.0, psi=0.0))


def test_the_reference_run_agrees_with_the_compiled_loop_over_a_whole_run():
    """300 s on lines and arcs in a current: the cross-track error, position, surge speed
    and the adaptive state agree to 1e-9 (rounding: the loop's fast cos/sin and closed-form
    cross-flow drag against math.cos and the strip sum)."""
    otter = ul.vessels.Otter()
    law = ul.guidance.VFALOS(delta=5.0, gamma=0.002, k=0.3, r_min=1.0)
    base = reference.simulate_reference(otter, PATH, law, **KW)
    ref = ul.simulate(otter, PATH, law, **KW).df
    assert len(base) == 3001 == len(ref)
    for col in ("x", "y", "u", "y_e", "beta_hat"):
        np.testing.assert_allclose(ref[col].to_numpy(), base[col].to_numpy(), rtol=0,
                                   atol=1e-9, err_msg=col)
    for col in ("psi", "psi_d"):                 # angles: equal up to whole turns
        d = ul.ssa(ref[col].to_numpy() - base[col].to_numpy())
        np.testing.assert_allclose(d, 0.0, atol=1e-9, err_msg=col)
    assert base.y_e.iloc[0] == pytest.approx(20.0, abs=1e-12)   # and it did follow the path:
    assert abs(base.y_e.iloc[-1]) < 0.1 * base.y_e.iloc[0]      # the 20 m start offset shrank


def test_the_reference_projection_is_the_kernels_projection():
    rows = [list(map(float, r)) for r in PATH.segments]
    rng = np.random.default_rng(3)
    pts = rng.uniform(-20.0, 170.0, size=(200, 2))
    got = np.array([reference.project_rows(rows, x, y) for x, y in pts])
    proj = ul.paths.project(PATH, pts[:, 0], pts[:, 1], track=False)
    np.testing.assert_allclose(got[:, 0], proj.s, atol=1e-9)
    np.testing.assert_allclose(got[:, 5], proj.y_e, atol=1e-9)


def test_the_reference_equations_are_the_models_derivative():
    otter = ul.vessels.Otter()
    rng = np.random.default_rng(4)
    for _ in range(20):
        s = rng.normal(size=8) * [10, 10, 2, 1, 0.3, 0.2, 50, 50]
        n = rng.uniform(-90, 90, size=2)
        c = rng.normal(size=2) * 0.3
        want = otter.state_derivative(s, n, current=c)
        got = reference.derivatives_3dof(otter, s, n[0], n[1], c[0], c[1])
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_the_reference_refuses_what_it_does_not_cover():
    law = ul.guidance.VFALOS()
    with pytest.raises(ValueError, match="Vessel3DOF models only"):
        reference.simulate_reference(ul.vessels.Kinematic(), PATH, law, duration=1.0)
    with pytest.raises(ValueError, match="VFALOS law only"):
        reference.simulate_reference(ul.vessels.Otter(), PATH, ul.guidance.LOS(), duration=1.0)
    with pytest.raises(ValueError, match="one constant current only"):
        reference.simulate_reference(ul.vessels.Otter(), PATH, law, duration=1.0,
                                     current=ul.Current(speed=0.3, speed_std=0.1))
