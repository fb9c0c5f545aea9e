"""The engine computes the numbers it computed when the reference runs were stored.

``tests/fixtures/reference_runs.npz`` holds, for every built-in law and a user's law, on the
Otter and the kinematic model, on a line and on a path with arcs, with a varying current, a
disturbance force and sensor noise, a logged run and a batch of three (metrics only), made
by ``tests/fixtures/make_reference_runs.py`` with the engine of 2026-12-18 (one module
generated per law and vessel). A change of the engine that changes the numbers beyond
rounding fails here.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

FIXTURES = Path(__file__).parent / "fixtures"


def _cases():
    name = "usvlos_reference_runs"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, FIXTURES / "reference_runs.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


CASES = _cases().CASES


@pytest.fixture(scope="module")
def stored():
    with np.load(FIXTURES / "reference_runs.npz") as f:
        return dict(f)


def test_the_reference_covers_every_builtin_law_both_models_and_both_paths(stored):
    import usvlos as ul

    laws = {c[0] for c in CASES}
    assert {cls.__name__.lower() for cls in ul.guidance.BUILTIN_LAWS} | {"user"} == laws
    assert {c[1] for c in CASES} == {"otter", "kinematic", "kinematic_lag"}
    assert {c[2] for c in CASES} == {"line", "arcs"}
    assert all(f"{law}__{v}__{p}__log" in stored for law, v, p in CASES)
    # a few hundred steps each, and the runs went somewhere (not an empty log)
    for law, v, p in CASES:
        log = stored[f"{law}__{v}__{p}__log"]
        assert 50 <= log.shape[2] <= 101
        assert np.isfinite(log).all()


@pytest.mark.parametrize("case", CASES, ids=["-".join(c) for c in CASES])
def test_the_engine_computes_the_stored_numbers(case, stored):
    key = "__".join(case)
    now = _cases().run_case(*case)
    # every stored column is still logged (columns added since are compared elsewhere)
    cols, stored_cols = now["columns"].tolist(), stored[f"{key}__columns"].tolist()
    assert set(stored_cols) <= set(cols)
    now["log"] = now["log"][:, [cols.index(c) for c in stored_cols], :]
    for what in ("status", "batch_status"):
        np.testing.assert_array_equal(now[what], stored[f"{key}__{what}"], err_msg=what)
    for what in ("log", "metrics", "batch_metrics"):
        want = _without_not_applicable(case, what, stored[f"{key}__{what}"],
                                       stored[f"{key}__columns"].tolist())
        np.testing.assert_allclose(now[what], want, rtol=1e-12, atol=1e-12,
                                   equal_nan=True, err_msg=f"{key}: {what}")


def _without_not_applicable(case, what, values, columns):
    """The stored numbers, with NaN where the vessel's contract now declares a column or
    metric not applicable (``VesselModel.not_applicable``: the kinematic model's tau_u,
    tau_r, effort_tau_r, whose stored zeros meant nothing, and tv_n, whose stored value was
    the variation of propeller speeds in m/s); every other number must stay the same."""
    from usvlos._engine import LOOP_METRICS

    vessel = _cases().VESSELS[case[1]]
    out = np.array(values, dtype=float, copy=True)
    for name in type(vessel).not_applicable():
        if what == "log" and name in columns:
            out[:, columns.index(name), :] = np.nan
        elif what != "log" and name in LOOP_METRICS:
            out[:, LOOP_METRICS.index(name)] = np.nan
    return out


def test_only_the_kinematic_model_declares_columns_and_metrics_not_applicable():
    import usvlos as ul

    assert ul.vessels.Vessel3DOF.not_applicable() == {}
    assert set(ul.vessels.Kinematic.not_applicable()) == {"tau_u", "tau_r", "effort_tau_r",
                                                          "tv_n"}
