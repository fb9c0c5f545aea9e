"""Fair comparison: the search finds known optima, the spaces are equivalent, the Monte Carlo
is reproducible, the envelope ranks compensating laws above plain LOS, the figures draw."""

import math

import matplotlib
import numpy as np
import pandas as pd
import pytest

import usvlos as ul
from usvlos.paper import comparison as cmp
from usvlos.simulate import METRIC_COLUMNS

# a scenario so short that an evaluation costs nothing: for objectives that read the law only
TINY = ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (100, 0)), duration=0.5)
LINE = ul.Scenario(ul.vessels.Otter(), ul.paths.Line((0, 0), (150, 0)), duration=200.0,
                   initial=dict(u=1.5))


def quadratic(target):
    """An objective with its minimum at ``target`` (log coordinates), read off the law."""
    def f(res):
        return sum((np.log(np.asarray(getattr(res.law, k))) - np.log(v)) ** 2
                   for k, v in target.items())
    return f


# ----------------------------------------------------------------------------------------
# tune

def test_tune_finds_the_optimum_of_a_known_objective():
    space = cmp.Space("alos", {"delta": (1.0, 20.0, "log"), "gamma": (1e-4, 1e-1, "log")})
    target = {"delta": 7.0, "gamma": 3e-3}
    best = cmp.tune(TINY, space, budget=200, seed=3, objective=quadratic(target), rounds=3)
    assert best.budget == 200 and len(best.table) == 200
    assert best.table["round"].value_counts().sort_index().tolist() == [66, 66, 68]
    assert best.params["delta"] == pytest.approx(7.0, rel=0.03)
    assert best.params["gamma"] == pytest.approx(3e-3, rel=0.05)
    assert best.J == pytest.approx(best.table["J"].min(), abs=0) and best.J < 1e-3
    assert isinstance(best.law, ul.guidance.ALOS) and best.law.batch_size is None
    # zooming in helps: the best of round 3 beats the best of round 1
    by_round = best.table.groupby("round")["J"].min()
    assert by_round[3] < by_round[1]


def test_tune_is_deterministic_and_its_seed_matters():
    space = cmp.Space("los", {"delta": (1.0, 20.0, "log")})
    obj = quadratic({"delta": 4.0})
    a = cmp.tune(TINY, space, budget=16, seed=1, objective=obj)
    b = cmp.tune(TINY, space, budget=16, seed=1, objective=obj)
    c = cmp.tune(TINY, space, budget=16, seed=2, objective=obj)
    pd.testing.assert_frame_equal(a.table, b.table)
    assert not np.array_equal(a.table["delta"], c.table["delta"])


def test_tune_on_a_real_run_prefers_compensation_in_a_cross_current():
    """ALOS tuned on a line in a cross-current finds a gain that removes LOS' offset."""
    sc = LINE.replace(duration=120.0, current=ul.Current(speed=0.3, direction=math.pi / 2))
    obj = cmp.Objective(t_start=60.0, effort_weight=0.0, require_complete=False)
    space = cmp.Space("alos", {"c": (1e-3, 4.0, "log")}, fixed={"delta": 5.0},
                      to_params=lambda c: {"gamma": c["c"] * 1.5 / (4 * 5.0 ** 2)})
    best = cmp.tune(sc, space, budget=24, seed=0, objective=obj)
    los = obj(ul.simulate(sc, ul.guidance.LOS(delta=5.0), columns=METRIC_COLUMNS))[0]
    assert los == pytest.approx(1.0, abs=0.1)   # Delta tan(beta), tan(beta) ~ 0.3 / 1.5
    assert best.J < 0.1 * los
    assert best.coords["c"] > 0.05          # a real gain, not the lower end of the range


@pytest.mark.parametrize("bad, match", [
    (dict(law="nope", bounds={"delta": (1, 2, "lin")}), "law="),
    (dict(law="los", bounds={}), "at least one"),
    (dict(law="los", bounds={"delta": (2, 1, "lin")}), "lo < hi"),
    (dict(law="los", bounds={"delta": (0, 1, "log")}), "log scale"),
    (dict(law="los", bounds={"delta": (1, 2, "cubic")}), "'lin' | 'log'"),
])
def test_space_rejects_bad_bounds_naming_them(bad, match):
    with pytest.raises(ValueError, match=match):
        cmp.Space(**bad)


def test_tune_rejects_a_budget_below_two_per_round():
    with pytest.raises(ValueError, match="budget"):
        cmp.tune(TINY, cmp.Space("los", {"delta": (1, 2, "lin")}), budget=3, rounds=2,
                 objective=quadratic({"delta": 1.5}))


def test_default_spaces_use_the_linearised_equivalences():
    U = 1.5
    sp = cmp.default_spaces(speed=U)
    delta, c = np.array([2.0, 5.0, 10.0]), np.array([0.01, 1.0, 4.0])
    g = sp["alos"].params({"delta": delta, "c": c})["gamma"]
    np.testing.assert_allclose(g, c * U / (4 * delta ** 2), rtol=1e-12)
    # c = 1 is the critically damped ALOS, zeta = sqrt(U / gamma) / (2 Delta) = 1
    np.testing.assert_allclose(np.sqrt(U / g[1]) / (2 * delta[1]), 1.0, rtol=1e-12)
    vf = {"delta": delta, "c": c, "k": np.full(3, 0.3), "r_min": np.ones(3)}
    np.testing.assert_allclose(sp["vfalos"].params(vf)["gamma"], g, rtol=1e-12)
    np.testing.assert_allclose(sp["ilos"].params({"delta": delta, "c": c})["sigma"] / delta ** 2,
                               g, rtol=1e-12)                        # ILOS: gamma = sigma / D^2
    np.testing.assert_allclose(sp["vfilos"].params(vf)["sigma"] * U / delta ** 2, g,
                               rtol=1e-12)                           # VFILOS: sigma U / D^2
    assert [sp[n].dim for n in cmp.LAW_ORDER] == [1, 2, 2, 3, 4, 4]


def test_objective_is_rms_plus_weighted_mean_yaw_moment_and_inf_when_incomplete():
    sc = LINE.replace(duration=40.0, initial=dict(u=1.5, y=3.0))     # 150 m: not completed
    res = ul.simulate(sc, ul.guidance.LOS(delta=5.0), columns=METRIC_COLUMNS)
    assert np.isinf(cmp.Objective()(res)[0])
    J = cmp.Objective(t_start=10.0, effort_weight=0.5, require_complete=False)(res)[0]
    m = res.metrics(t_start=10.0)
    assert J == pytest.approx(m["rms_ye"][0] + 0.5 * m["effort_tau_r"][0] / 30.0, rel=1e-12)


# ----------------------------------------------------------------------------------------
# Monte Carlo

LAKE_SHORT = ul.load_scenario("lake")[0].replace(duration=60.0)


def test_monte_carlo_with_equal_seeds_is_reproducible_and_seeds_differ():
    laws = {"los": ul.guidance.LOS(delta=3.0), "vfalos": ul.guidance.VFALOS()}
    a = cmp.monte_carlo(LAKE_SHORT, laws, [0, 1, 2, 3])
    b = cmp.monte_carlo(LAKE_SHORT, laws, [0, 1, 2, 3])
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert a["law"].tolist() == ["los"] * 4 + ["vfalos"] * 4
    rms = a.loc[a["law"] == "los", "rms_ye"].to_numpy()
    assert np.unique(rms).size == 4                          # each seed its own realisation
    # the same seed gives the same run inside another batch (to the last bits of the sums)
    c = cmp.monte_carlo(LAKE_SHORT, laws, [2, 9])
    np.testing.assert_allclose(c.loc[c["seed"] == 2, "rms_ye"],
                               a.loc[a["seed"] == 2, "rms_ye"], rtol=1e-12)


def test_summarize_gives_mean_std_and_percentiles():
    mc = pd.DataFrame({"law": ["a"] * 5 + ["b"] * 5, "rms_ye": np.r_[1:6, 10:60:10.0]})
    s = cmp.summarize(mc, metrics=("rms_ye",), percentiles=(0, 50, 100)).set_index("law")
    assert s.loc["a", "mean"] == 3.0 and s.loc["a", "std"] == pytest.approx(np.std([1, 2, 3, 4, 5], ddof=1))
    assert (s.loc["b", "p0"], s.loc["b", "p50"], s.loc["b", "p100"]) == (10.0, 30.0, 50.0)
    assert s.loc["a", "n"] == 5


# ----------------------------------------------------------------------------------------
# Robustness envelope

DIRS = np.deg2rad([0.0, 90.0, 180.0, 270.0])
SPEEDS = np.round(np.arange(0.0, 0.81, 0.1), 6)


@pytest.fixture(scope="module")
def envelopes():
    out = {}
    for law in (ul.guidance.LOS(delta=5.0), ul.guidance.ALOS(delta=5.0, gamma=0.01)):
        out[law.name] = cmp.robustness_envelope(LINE, law, DIRS, SPEEDS, threshold=0.5,
                                                t_start=60.0)
    return out


def test_envelope_of_los_without_compensation_is_smaller_than_alos(envelopes):
    los, _ = envelopes["LOS"]
    alos, _ = envelopes["ALOS"]
    assert (los["v_max"] <= alos["v_max"]).all()
    cross = los["direction_deg"].isin([90.0, 270.0])
    assert (alos.loc[cross, "v_max"] >= los.loc[cross, "v_max"] + 0.5).all()
    # LOS' standing offset Delta tan(beta) crosses 0.5 m near tan(beta) = 0.1: V_c ~ 0.15 m/s
    assert (los.loc[cross, "v_max"] == 0.1).all() and (los.loc[cross, "v_fail"] == 0.2).all()
    # a current along the line causes no offset: LOS follows to the top of the grid
    assert (los.loc[~cross, "v_max"] == 0.8).all() and los.loc[~cross, "v_fail"].isna().all()


def test_envelope_grid_holds_every_run_and_the_first_failure_ends_the_envelope(envelopes):
    env, grid = envelopes["LOS"]
    assert len(grid) == DIRS.size * SPEEDS.size
    assert list(env["direction_deg"]) == [0.0, 90.0, 180.0, 270.0]
    for _, row in env.iterrows():
        g = grid[grid["direction_deg"] == row["direction_deg"]]
        below = g[g["speed"] <= row["v_max"]]
        assert below["ok"].all() and (below["max_abs_ye"] < 0.5).all()
        if np.isfinite(row["v_fail"]):
            assert not g.loc[g["speed"] == row["v_fail"], "ok"].iloc[0]
    assert (grid["kappa_worst"] == 0.0).all()             # a line has no arcs


def test_envelope_rejects_decreasing_speeds():
    with pytest.raises(ValueError, match="increasing"):
        cmp.robustness_envelope(LINE, ul.guidance.LOS(), DIRS, [0.2, 0.1])


# ----------------------------------------------------------------------------------------
# Study settings and figures

def test_training_scenario_is_none_of_the_judged_paths():
    train = cmp.training_scenario()
    assert train.path.length == pytest.approx(189.699, abs=1e-3)
    assert 1.0 / train.path.max_curvature == pytest.approx(6.0)
    for name in cmp.PAPER_PATHS + ("lake",):
        other = ul.load_scenario(name)[0]
        assert other.path.length != pytest.approx(train.path.length, abs=1.0)
    # turns of both signs
    kap = train.path.arc_curvatures()
    assert (np.asarray(kap) > 0).any() and (np.asarray(kap) < 0).any()


@pytest.fixture(scope="module")
def small_study():
    sc = LINE.replace(duration=60.0, current=ul.Current(speed=0.2, direction=1.0),
                      initial=dict(u=1.5, y=2.0))
    sp = cmp.default_spaces()
    tuned = cmp.tune_all(sc, {n: sp[n] for n in ("los", "vfalos")}, budget=8, seed=0,
                         objective=cmp.Objective(require_complete=False))
    laws = {n: tr.law for n, tr in tuned.items()}
    results, table = cmp.evaluate(laws, {"line": sc})
    return tuned, laws, results, table, sc


def test_figures_draw_the_results(small_study):
    tuned, laws, results, table, sc = small_study
    fig = cmp.tuning_figure(tuned)
    assert isinstance(fig, matplotlib.figure.Figure)
    assert [ln.get_label() for ln in fig.axes[0].lines[:2]] == ["LOS", "VFALOS"]
    fig = cmp.paths_figure(results, table, laws=("los", "vfalos"))
    assert len(fig.axes) == 2
    rms = table.loc[table["law"] == "vfalos", "rms_ye"].iloc[0]
    assert f"{rms:.2f} m" in fig.axes[1].get_title()
    fig = cmp.cross_track_figure(results)
    assert len(fig.axes) == 1 and fig.axes[0].get_title() == "line"
    mc = cmp.monte_carlo(LAKE_SHORT.replace(duration=20.0), laws, [0, 1])
    fig = cmp.monte_carlo_figure(mc)
    assert len(fig.axes) == 3
    env = {n: cmp.robustness_envelope(sc, law, DIRS, [0.0, 0.2], t_start=20.0,
                                      threshold=5.0)[0] for n, law in laws.items()}
    fig = cmp.envelope_figure(env)
    ax = fig.axes[0]
    assert ax.name == "polar"
    r = ax.lines[0].get_ydata()
    assert r.size == DIRS.size + 1 and r[0] == r[-1]      # closed curve
