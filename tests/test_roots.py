"""The plain-Python Brent root finder returns scipy's floats, bit for bit."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq

import usvlos as ul
from usvlos import _roots
from usvlos.control import _crossflow, steady_turn_moment


def _cubics(seed=20, n=300):
    """Random cubics with a sign change over a random bracket (some with a root at an end)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        c = rng.normal(size=4)
        a, b = np.sort(rng.uniform(-3.0, 3.0, size=2))
        f = np.polynomial.Polynomial(c[::-1])
        if f(a) * f(b) < 0:
            out.append((lambda x, f=f: float(f(x)), float(a), float(b)))
    return out


@pytest.mark.parametrize("xtol", [2e-12, 1e-12, 1e-6, 0.1])
def test_the_same_root_as_scipy_bit_for_bit(xtol):
    for f, a, b in _cubics():
        assert _roots.brentq(f, a, b, xtol=xtol) == scipy_brentq(f, a, b, xtol=xtol)
    for f, a, b in [(math.cos, 0.0, 3.0), (lambda x: x**3 - 0.5, -1.0, 2.0), (math.tanh, -5.0, 1e-3),
                    (lambda x: math.exp(x) - 10.0, -20.0, 20.0), (lambda x: x - 1.0, 1.0, 4.0)]:
        assert _roots.brentq(f, a, b, xtol=xtol) == scipy_brentq(f, a, b, xtol=xtol)


def test_the_vessel_equations_give_scipys_roots():
    otter = ul.vessels.Otter()
    p = otter.params()
    tau = otter.propeller_offset * (otter.thrust_limits[1] - otter.thrust_limits[0])

    def balance(r):
        return (otter.yaw_damping * (1.0 + otter.yaw_quadratic * r) * r
                - _crossflow(p, 0.0, r)[1] - tau)

    hi = tau / otter.yaw_damping + 1.0
    r_max = scipy_brentq(balance, 0.0, hi, xtol=1e-12)
    assert _roots.brentq(balance, 0.0, hi, xtol=1e-12) == r_max
    assert otter.max_yaw_rate == r_max
    assert abs(balance(r_max)) < 1e-9                 # N m: the moments balance
    for speed, r in [(1.848, 0.2718), (1.0, -0.1), (2.5, 0.05)]:
        def sway(v, speed=speed, r=r):
            yc, _ = _crossflow(p, v, r)
            return -otter.M[0, 0] * speed * r - otter.sway_damping * v + yc
        span = 10.0 * (abs(speed * r) + 1.0)
        assert (_roots.brentq(sway, -span, span, xtol=1e-12)
                == scipy_brentq(sway, -span, span, xtol=1e-12))
    assert steady_turn_moment(otter, 1.848, 0.2718) == pytest.approx(28.0, abs=0.05)


def test_bad_brackets_and_tolerances_are_refused():
    with pytest.raises(ValueError, match=r"f\(a\) = 1.0 and f\(b\) = 4.0 must have different"):
        _roots.brentq(lambda x: x * x, 1.0, 2.0)
    with pytest.raises(ValueError, match="xtol = 0.0 must be > 0"):
        _roots.brentq(math.sin, -1.0, 1.0, xtol=0.0)
    with pytest.raises(ValueError, match="rtol = 1e-17 must be >="):
        _roots.brentq(math.sin, -1.0, 1.0, rtol=1e-17)
    with pytest.raises(RuntimeError, match="not converged in 3 iterations"):
        _roots.brentq(lambda x: x**3 - 0.3, 0.0, 1e6, maxiter=3)
    # a triple root at 0 with xtol=2e-12: scipy does not converge in 100 iterations either
    with pytest.raises(RuntimeError, match="not converged in 100 iterations"):
        _roots.brentq(lambda x: x**3, -1.0, 2.0)
    with pytest.raises(RuntimeError, match="Failed to converge after 100 iterations"):
        scipy_brentq(lambda x: x**3, -1.0, 2.0)
