"""NUMBA_DISABLE_JIT=1 runs the same loop and law step as plain Python (to debug a law)."""

import os
import subprocess
import sys
import textwrap

import numpy as np

SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    import usvlos as ul
    res = ul.simulate(ul.vessels.Kinematic(), ul.paths.Circle((0.0, 0.0), 20.0),
                      ul.guidance.VFALOS(), duration=20.0, speed=1.5, initial=dict(y=25.0),
                      current=ul.Current(0.2, 0.5))
    np.save(sys.argv[1], res.df[["x", "y", "psi", "y_e", "psi_d", "beta_hat"]].to_numpy())
""")
# waypoint mode: leg switching and the LOS observer in the loop
WAYPOINT_SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    import usvlos as ul
    from usvlos.waypoints import AlongTrackSwitch, LOSObserver
    res = ul.simulate(ul.vessels.Kinematic(heading_time_constant=1.5),
                      ul.paths.Waypoints([(0, 0), (15, 0), (15, 15)]), ul.guidance.ALOS(),
                      duration=30.0, speed=1.5, initial=dict(y=2.0),
                      follow=AlongTrackSwitch(3.0), observer=LOSObserver(0.3))
    np.save(sys.argv[1], res.df[["x", "y", "leg", "y_e", "psi_ref", "psi_d", "r_ff"]].to_numpy())
""")


def _run(tmp_path, name, disable, script=SCRIPT):
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    if disable:
        env["NUMBA_DISABLE_JIT"] = "1"
    out = tmp_path / f"{name}.npy"
    subprocess.run([sys.executable, "-c", script, str(out)], check=True, env=env, timeout=600)
    return np.load(out)


def test_disabled_jit_runs_the_same_numbers_in_python(tmp_path):
    plain = _run(tmp_path, "plain", True)
    compiled = _run(tmp_path, "compiled", False)
    assert plain.shape == compiled.shape == (201, 6)
    # the same operations, in Python's math and numpy's instead of LLVM's: last bits only
    np.testing.assert_allclose(plain, compiled, rtol=0, atol=1e-9)
    assert np.ptp(plain[:, 5]) > 1e-4            # the adaptive state moved: the law ran


def test_disabled_jit_runs_the_waypoint_mode_the_same(tmp_path):
    plain = _run(tmp_path, "plain_wp", True, WAYPOINT_SCRIPT)
    compiled = _run(tmp_path, "compiled_wp", False, WAYPOINT_SCRIPT)
    assert plain.shape == compiled.shape
    np.testing.assert_array_equal(plain[:, 2], compiled[:, 2])      # the same legs
    assert set(plain[:, 2]) == {0.0, 1.0}                          # it switched
    np.testing.assert_allclose(plain, compiled, rtol=0, atol=1e-9)
