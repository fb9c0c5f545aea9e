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


def _run(tmp_path, name, disable):
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    if disable:
        env["NUMBA_DISABLE_JIT"] = "1"
    out = tmp_path / f"{name}.npy"
    subprocess.run([sys.executable, "-c", SCRIPT, str(out)], check=True, env=env, timeout=600)
    return np.load(out)


def test_disabled_jit_runs_the_same_numbers_in_python(tmp_path):
    plain = _run(tmp_path, "plain", True)
    compiled = _run(tmp_path, "compiled", False)
    assert plain.shape == compiled.shape == (201, 6)
    # the same operations, in Python's math and numpy's instead of LLVM's: last bits only
    np.testing.assert_allclose(plain, compiled, rtol=0, atol=1e-9)
    assert np.ptp(plain[:, 5]) > 1e-4            # the adaptive state moved: the law ran
