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
    tuned = cmp.tune_all(sc, {n: sp[n] for n in ("los", "tlos", "vfilos", "vfalos")}, budget=8,
                         seed=0, objective=cmp.Objective(require_complete=False))
    laws = cmp.laws_of(tuned)
    results, table = cmp.evaluate(laws, {"line": sc})
    return tuned, laws, results, table, sc


def test_figures_draw_the_results(small_study):
    tuned, laws, results, table, sc = small_study
    fig = cmp.tuning_figure(tuned)
    assert isinstance(fig, matplotlib.figure.Figure)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["LOS", "TLOS", "VFILOS", "VFALOS"]          # in LAW_ORDER, off the axes
    fig = cmp.paths_figure(results, table, laws=("los", "vfalos"))
    assert len(fig.axes) == 2
    rms = table.loc[table["law"] == "vfalos", "rms_ye"].iloc[0]
    assert f"{rms:.2f} m" in fig.axes[1].get_title()
    fig = cmp.cross_track_figure(results)
    assert len(fig.axes) == 1 and fig.axes[0].get_title() == "line"
    assert fig.axes[0].get_legend() is None and len(fig.legends) == 1
    study = cmp.lake_study(laws, seeds=[0, 1], scenario=LAKE_SHORT)
    fig = cmp.monte_carlo_figure(study.metrics)
    assert len(fig.axes) == 3
    env = {n: cmp.robustness_envelope(sc, law, DIRS, [0.0, 0.2], t_start=20.0,
                                      threshold=5.0)[0] for n, law in laws.items()}
    fig = cmp.envelope_figure(env)
    ax = fig.axes[0]
    assert ax.name == "polar"
    assert "clockwise from north" in ax.get_title() and "towards" in ax.get_title()
    r = ax.lines[0].get_ydata()
    assert r.size == DIRS.size + 1 and r[0] == r[-1]      # closed curve


def test_vfilos_and_vfalos_are_drawn_so_that_both_show_where_they_coincide(small_study):
    _, _, results, _, _ = small_study
    fig = cmp.cross_track_figure(results)
    lines = {ln.get_label(): ln for ln in fig.axes[0].lines}
    vfi, vfa = lines["VFILOS"], lines["VFALOS"]
    # VFILOS dashed, on top of a wider solid VFALOS
    assert vfi.get_linestyle() == "--" and vfa.get_linestyle() == "-"
    assert vfa.get_linewidth() > vfi.get_linewidth() + 0.5
    order = [ln.get_label() for ln in fig.axes[0].lines]
    assert order.index("VFILOS") > order.index("VFALOS")
    styles = {(cmp.LAW_STYLES[n]["color"], str(cmp.LAW_STYLES[n]["ls"])) for n in cmp.LAW_ORDER}
    assert len(styles) == len(cmp.LAW_ORDER)                  # no two laws look alike


# ----------------------------------------------------------------------------------------
# Fair baselines: TLOS on arcs only, the turn feed-forward, noise, the speed law

CURVE = ul.load_scenario("curve")[0]


def test_on_arcs_sets_the_tlos_threshold_from_the_path_and_leaves_other_laws():
    law = cmp.on_arcs(ul.guidance.TLOS(delta_min=0.7), CURVE.path)
    assert law.kappa_arc == pytest.approx(0.5 * CURVE.path.max_curvature, rel=1e-12)
    assert law.delta_min == 0.7
    los = ul.guidance.LOS()
    assert cmp.on_arcs(los, CURVE.path) is los
    assert cmp.on_arcs(ul.guidance.TLOS(), CURVE.path, fraction=None).kappa_arc == 0.0
    with pytest.raises(ValueError, match="fraction"):
        cmp.on_arcs(ul.guidance.TLOS(), CURVE.path, fraction=2.0)
    # on a path of lines and fillets every fillet stays an arc
    uturn = ul.load_scenario("uturn")[0].path
    assert cmp.on_arcs(ul.guidance.TLOS(), uturn).kappa_arc < min(abs(uturn.arc_curvatures()))


def test_tlos_on_the_sampled_curve_uses_delta_min_only_near_the_bends():
    """With kappa_arc = 0 every chord of the sampled curve is an 'arc' and TLOS weaves with its
    minimum lookahead along the whole curve; on the arcs only it tracks better."""
    tlos = ul.guidance.TLOS(delta_min=0.7, delta_max=2.6, k_delta=0.013)
    _, table = cmp.evaluate({"tlos": tlos}, {"curve": CURVE}, kappa_arc_fraction=None)
    _, fair = cmp.evaluate({"tlos": tlos}, {"curve": CURVE})
    assert fair["rms_ye"][0] < 0.8 * table["rms_ye"][0]
    assert fair["effort_tau_r"][0] < 0.5 * table["effort_tau_r"][0]
    kap = np.abs(CURVE.path.segments[:, ul.paths.KAPPA])
    share = float(np.mean(kap > 0.5 * kap.max()))
    assert 0.2 < share < 0.8                                   # the rule applies on part of it


def test_configure_sets_autopilot_noise_and_speed():
    sc = cmp.configure(LINE, turn_feedforward=True, noise_scale=2.0, speed=cmp.PAPER_SPEED_LAW)
    assert sc.controller.turn_ff == 1.0 and cmp.configure(LINE, turn_feedforward=False).controller.turn_ff == 0.0
    assert sc.noise.position_std == pytest.approx(0.6) and sc.noise.heading_std == pytest.approx(math.radians(2))
    assert sc.speed.peak == pytest.approx(1.5) and sc.speed.variant == "paper"
    assert cmp.configure(LINE, noise_scale=0.0).noise is None
    assert cmp.configure(LINE) .controller is None          # nothing asked, nothing changed
    with pytest.raises(ValueError, match="scale"):
        cmp.noise_at(-1.0)


def test_turn_feedforward_removes_most_of_the_los_lag_on_an_arc():
    """The reason to repeat the comparison with it: LOS on the U-turn's arc runs outside by the
    heading loop's lag; with U kappa fed forward to the yaw rate most of that is gone."""
    sc = ul.load_scenario("uturn")[0].replace(current=None, initial=dict(y=0.0, s=0.0, u=1.5))
    arc = {}
    for ff in (False, True):
        d = ul.simulate(cmp.configure(sc, turn_feedforward=ff), ul.guidance.LOS(delta=3.0)).run(0)
        on = d[d["kappa"] != 0]
        arc[ff] = float(np.mean(on["y_e"] * np.sign(on["kappa"])))
    assert arc[False] < -0.3                                    # outside the arc
    assert abs(arc[True]) < 0.5 * abs(arc[False])


def test_sensitivity_table_and_winners_on_a_small_grid():
    t = cmp.sensitivity(effort_weights=(0.0, 1.0), noise_scales=(0.0,), turn_feedforward=(False,),
                        budget=4, judge=("uturn",))
    assert len(t) == 2 * len(cmp.LAW_ORDER)
    assert set(t.columns) >= {"turn_ff", "effort_weight", "noise_scale", "law", "J_train",
                              "rms_train", "rms_paths", "J_paths"}
    w0 = t[t["effort_weight"] == 0.0]
    np.testing.assert_allclose(w0["J_train"], w0["rms_train"], rtol=1e-9)   # no effort term
    w = cmp.winners(t)
    assert len(w) == 2
    for _, row in w.iterrows():
        g = t[t["effort_weight"] == row["effort_weight"]]
        assert row["winner"] == g.loc[g["J_train"].idxmin(), "law"]
        assert row["margin"] >= 0


# ----------------------------------------------------------------------------------------
# The lake Monte Carlo with spread bands

def test_spread_bands_are_percentiles_of_y_e_along_the_path_and_drawn_around_it():
    sc = LAKE_SHORT.replace(duration=40.0, seed=np.arange(4))
    res = ul.simulate(sc, ul.guidance.LOS(delta=3.0))
    b = cmp.spread_bands(res, ds=2.0, percentiles=(0, 50, 100))
    s, ye = res["s"].ravel(), res["y_e"].ravel()
    ok = np.isfinite(s)
    first = (s[ok] < 2.0)
    assert b["s"].iloc[0] == 1.0 and b["n"].iloc[0] == first.sum()
    assert b["ye_p0"].iloc[0] == ye[ok][first].min() and b["ye_p100"].iloc[0] == ye[ok][first].max()
    assert (b["ye_p0"] <= b["ye_p50"]).all() and (b["ye_p50"] <= b["ye_p100"]).all()
    # the plan-view points lie |y_e| from the path point, to starboard for y_e > 0
    dist = np.hypot(b["x_p100"] - b["x0"], b["y_p100"] - b["y0"])
    np.testing.assert_allclose(dist, np.abs(b["ye_p100"]), rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="ds"):
        cmp.spread_bands(res, ds=0.0)


def test_lake_study_keeps_metrics_and_bands_of_the_same_runs():
    laws = {"los": ul.guidance.LOS(delta=3.0), "vfalos": ul.guidance.VFALOS()}
    st = cmp.lake_study(laws, seeds=[0, 1, 2], scenario=LAKE_SHORT)
    pd.testing.assert_frame_equal(st.metrics, cmp.monte_carlo(LAKE_SHORT, laws, [0, 1, 2]),
                                  check_exact=False, rtol=1e-12)
    assert set(st.bands) == {"los", "vfalos"} and list(st.summary["law"].unique()) == ["los", "vfalos"]
    fig = cmp.lake_figure(st, laws=("los", "vfalos"))
    assert len(fig.axes) == 2
    patch = fig.axes[0].patches[0]
    assert patch.get_xy().shape[0] == 2 * len(st.bands["los"]) + 1   # closed band polygon
    rms = st.summary.set_index(["law", "metric"]).loc[("vfalos", "rms_ye"), "mean"]
    assert f"{rms:.2f} m" in fig.axes[1].get_title()


def test_notebook_04s_tuning_table_is_the_output_of_its_search():
    # notebook 04's own record (not the package's tuned set, which is the held-out tuning):
    # it must be what default_tuning() finds now (written to 6 significant digits)
    tuned = cmp.default_tuning()
    table = cmp.tuned_parameters(cmp.NOTEBOOK04_TUNING)
    assert set(table) == set(tuned)
    for name, params in table.items():
        assert params.keys() <= tuned[name].params.keys()
        for k, v in params.items():
            assert v == pytest.approx(tuned[name].params[k], rel=5.01e-6, abs=1e-12), (name, k)
    J = pd.read_csv(cmp.NOTEBOOK04_TUNING).set_index("law")["J"]
    for name, tr in tuned.items():
        assert J[name] == pytest.approx(tr.J, rel=5.01e-6)
