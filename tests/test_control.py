"""The autopilot: derived tuning (numbers checked with python-control) and allocation."""

import numpy as np
import pytest

import usvlos as ul
from usvlos.control import allocate, analyze, design_autopilot, nomoto


def test_nomoto_model_of_the_otter_is_course_unstable_at_cruise(otter):
    K, T = nomoto(otter, 1.5)
    assert K == pytest.approx(-0.02925, rel=1e-3)
    assert T == pytest.approx(-3.368, rel=1e-3)
    K1, T1 = nomoto(otter, 1.0)   # stable at low speed: the Munk moment grows with u
    assert K1 > 0 and T1 > 0


def test_default_tuning_margins_and_step_response(otter):
    c = design_autopilot(otter)
    a = analyze(otter, c)
    # the rate loop crosses over where it was placed, with a comfortable phase margin
    assert a["rate_wc"] == pytest.approx(2.0, rel=1e-6)
    assert a["rate_pm"] > 60.0
    # the plant is open-loop unstable: the gain margin is a lower one (gain may drop ~4x)
    assert 0.15 < a["rate_gm"] < 0.35
    assert np.all(np.real(a["rate_closed_poles"]) < 0)
    assert np.all(np.real(a["heading_closed_poles"]) < 0)
    assert a["heading_pm"] > 60.0
    assert a["heading_gm"] > 6.0
    assert a["heading_overshoot"] < 5.0
    assert a["heading_settling_time"] < 15.0


def test_feedforward_is_the_steady_turn_moment(otter):
    c = design_autopilot(otter)
    r = 0.27
    tau = ul.control.steady_turn_moment(otter, 1.5, r)
    assert c.ff_r1 * r + c.ff_r2 * r * abs(r) == pytest.approx(tau, rel=0.05)


def test_allocation_keeps_steering_authority(otter):
    n1, n2, tu, tr = allocate(otter, 400.0, 30.0)
    assert tr == pytest.approx(30.0)            # the yaw moment is honoured in full
    assert tu < 400.0                            # surge gives way
    assert n1 == pytest.approx(otter.n_max)
    f1, f2 = ul.vessels.thrust(otter, n1), ul.vessels.thrust(otter, n2)
    assert f1 + f2 == pytest.approx(tu) and 0.395 * (f1 - f2) == pytest.approx(tr)


def test_allocation_inverts_B_when_feasible(otter):
    n1, n2, tu, tr = allocate(otter, 100.0, -10.0)
    f1, f2 = ul.vessels.thrust(otter, n1), ul.vessels.thrust(otter, n2)
    assert (f1, f2) == pytest.approx((50.0 - 10.0 / 0.79, 50.0 + 10.0 / 0.79))


def test_heading_error_is_wrapped(otter):
    """A desired heading of 179 deg from -179 deg is a 2 deg turn to port, not 358 to starboard."""
    from usvlos.control import _controller_step
    c = design_autopilot(otter)
    cs = np.zeros(4)
    out = _controller_step(c.params(), otter.params(), cs, np.deg2rad(179), 1.5,
                           np.deg2rad(-179), 0.0, 1.5, 0.0, 0.1)
    assert out[4] == pytest.approx(-c.k_psi * np.deg2rad(2), rel=1e-9)   # below r_acc dt


@pytest.mark.parametrize("kw", [dict(rate_bandwidth=-1.0), dict(heading_ratio=1.5),
                                dict(speed_bandwidth=0.1), dict(r_max=float("nan"))])
def test_design_rejects_bad_choices(otter, kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        design_autopilot(otter, **kw)


def test_turn_feedforward_adds_the_path_turn_rate(otter):
    """With the turn feed-forward the desired yaw rate is ``k_psi e + U kappa``; off, the
    path's curvature does not enter the autopilot at all."""
    from usvlos.control import _controller_step
    off = design_autopilot(otter)
    on = design_autopilot(otter, turn_feedforward=True)
    assert (off.turn_ff, on.turn_ff) == (0.0, 1.0)
    r_turn = 1.5 * 0.05                       # U kappa on a 20 m arc at 1.5 m/s
    outs = [_controller_step(c.params(), otter.params(), np.zeros(4), 0.01, 1.5, 0.0, 0.0, 1.5,
                             r_turn, 0.1) for c in (off, on)]
    assert outs[0][4] == pytest.approx(off.k_psi * 0.01, rel=1e-12)
    assert r_turn + off.k_psi * 0.01 < 0.1 * on.r_acc          # below the rate limit
    assert outs[1][4] - outs[0][4] == pytest.approx(r_turn, rel=1e-9)
    with pytest.raises(ValueError, match="turn_feedforward"):
        design_autopilot(otter, turn_feedforward=1)


def test_turn_feedforward_removes_the_heading_lag_on_an_arc(otter):
    """On a circle the plain autopilot lags the desired heading by about r / k_psi; with the
    turn feed-forward the steady heading error of LOS nearly vanishes, so LOS sails closer
    to the arc."""
    import usvlos as ul
    path = ul.paths.Circle((0.0, 0.0), 20.0, clockwise=True)
    errs = {}
    for ff in (False, True):
        res = ul.simulate(otter, path, ul.guidance.LOS(delta=5.0), duration=200.0, speed=1.5,
                          initial=dict(x=20.0, psi=np.pi / 2),
                          controller=design_autopilot(otter, turn_feedforward=ff))
        d = res.run(0)
        late = d["t"] >= 120.0
        e = np.rad2deg(np.abs(ul.ssa(d["psi_d"][late] - d["psi"][late]))).mean()
        errs[ff] = (e, np.abs(d["y_e"][late]).mean())
    lag = np.rad2deg(1.5 / 20.0 / off_k_psi(otter))
    assert errs[False][0] == pytest.approx(lag, rel=0.25)        # the r / k_psi lag
    assert errs[True][0] < 0.2 * errs[False][0]
    assert errs[True][1] < 0.5 * errs[False][1]


def off_k_psi(otter):
    return design_autopilot(otter).k_psi
