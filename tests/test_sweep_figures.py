"""Sweep figures: the image of a heat map is the pivoted table, refused cells are NaN and
hatched, the lines are the medians, quantiles and minima of the table, and the refused region
is the one the law itself rejects."""

import itertools

import matplotlib
import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

import usvlos as ul
from usvlos.paper import sweep_figures as sf
from usvlos.simulate import METRIC_COLUMNS

UTURN = ul.paths.Waypoints([(0, 0), (60, 0), (60, 20), (0, 20)], turn_radius=10.0)
LAWN = ul.paths.lawnmower(width=24.0, height=50.0, spacing=8.0, turn_radius=4.0)
KS = np.geomspace(0.03, 10.0, 7)


def kr_table(path, ks=KS, r_mins=np.linspace(0.0, 18.0, 6), seeds=(0, 1)):
    """A synthetic sweep table over (k, r_min) x seeds, rows shuffled, with a `refused` column."""
    rows = list(itertools.product(ks, r_mins, seeds))
    t = pd.DataFrame(rows, columns=["k", "r_min", "seed"])
    t["rms_ye"] = np.log(t["k"]) + 0.1 * t["r_min"] + 0.01 * t["seed"]       # distinct values
    t["refused"] = sf.vf_refused(path, t["k"], t["r_min"])
    t.loc[t["refused"], "rms_ye"] = np.nan
    return t.sample(frac=1.0, random_state=3).reset_index(drop=True)


def mesh_of(ax):
    meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
    assert len(meshes) == 1
    return meshes[0]


# ----------------------------------------------------------------------------------------
# helpers

def test_vf_refused_is_the_laws_own_check_cell_by_cell():
    for path, r_mins in ((UTURN, np.linspace(0, 30, 16)), (LAWN, np.linspace(0, 8, 17))):
        K, R = np.meshgrid(KS, r_mins)
        mask = sf.vf_refused(path, K, R)
        assert 0 < mask.sum() < mask.size                 # both kinds occur on this grid
        for k, r, refused in zip(K.ravel(), R.ravel(), mask.ravel()):
            law = ul.guidance.VFALOS(k=k, r_min=r)
            if refused:
                with pytest.raises(ValueError, match="r_v"):
                    law.check_path(path)
            else:
                law.check_path(path)
        # the boundary: r_min below the arc radius is always accepted
        assert not mask[r_mins < 1.0 / float(path.max_curvature)].any()


def test_vf_refused_on_a_straight_line_refuses_nothing_and_broadcasts():
    line = ul.paths.Line((0, 0), (100, 0))
    assert not sf.vf_refused(line, 0.01, 1e6)
    assert sf.vf_refused(UTURN, KS[:, None], np.array([1.0, 50.0])[None, :]).shape == (7, 2)


def test_grid_of_pivots_and_aggregates_over_the_other_columns():
    t = kr_table(UTURN)
    xs, ys, Z = sf.grid_of(t, "k", "r_min", "rms_ye")
    assert np.allclose(xs, KS) and np.allclose(ys, np.linspace(0.0, 18.0, 6))
    assert Z.shape == (6, 7)
    for i, j in itertools.product(range(6), range(7)):
        cell = t[np.isclose(t["k"], xs[j]) & np.isclose(t["r_min"], ys[i])]["rms_ye"]
        if cell.isna().all():
            assert np.isnan(Z[i, j])
        else:
            assert Z[i, j] == pytest.approx(cell.mean(), abs=1e-12)
    _, _, Zmin = sf.grid_of(t, "k", "r_min", "rms_ye", agg="min")
    _, _, Zmax = sf.grid_of(t, "k", "r_min", "rms_ye", agg="max")
    ok = np.isfinite(Zmin)
    assert np.allclose(Zmax[ok] - Zmin[ok], 0.01)          # the two seeds differ by 0.01


def test_grid_of_gives_nan_for_missing_cells_and_checks_its_arguments():
    t = pd.DataFrame(dict(a=[1.0, 2.0, 1.0], b=[1.0, 1.0, 2.0], m=[1.0, 2.0, 3.0]))
    xs, ys, Z = sf.grid_of(t, "a", "b", "m", xs=[1.0, 2.0, 3.0])
    assert np.array_equal(Z, [[1.0, 2.0, np.nan], [3.0, np.nan, np.nan]], equal_nan=True)
    with pytest.raises(ValueError, match="'zz'"):
        sf.grid_of(t, "a", "b", "zz")
    with pytest.raises(ValueError, match="agg"):
        sf.grid_of(t, "a", "b", "m", agg="sum")


def test_cell_edges_are_midpoints_linear_or_geometric():
    e = sf.cell_edges([0.0, 2.0, 6.0])
    assert np.allclose(e, [-1.0, 1.0, 4.0, 8.0])
    v = np.geomspace(0.01, 1.0, 3)
    e = sf.cell_edges(v, log=True)
    assert np.allclose(e[1:-1], np.sqrt(v[1:] * v[:-1]))
    assert np.allclose(e[1:] / e[:-1], 10.0)
    assert np.allclose(sf.cell_edges([3.0]), [1.5, 4.5])
    with pytest.raises(ValueError, match="increasing"):
        sf.cell_edges([2.0, 1.0])
    with pytest.raises(ValueError, match="positive"):
        sf.cell_edges([0.0, 1.0], log=True)


# ----------------------------------------------------------------------------------------
# heat maps

def test_heatmap_image_is_the_pivoted_table_with_refused_cells_nan_and_hatched():
    t = kr_table(UTURN)
    fig = sf.heatmap(t, "k", "r_min", "rms_ye")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    img = mesh_of(ax).get_array()
    xs, ys, Z = sf.grid_of(t, "k", "r_min", "rms_ye")
    refused = sf.vf_refused(UTURN, xs[None, :], ys[:, None])
    assert refused.sum() >= 3
    assert img.shape == Z.shape
    assert np.array_equal(np.ma.filled(img, np.nan), Z, equal_nan=True)
    assert np.array_equal(np.ma.getmaskarray(img), np.isnan(Z))
    assert np.all(np.isnan(np.ma.filled(img, np.nan))[refused])
    assert np.array_equal(ax.heatmap["refused"], refused)
    hatched = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch()]
    assert len(hatched) == refused.sum()
    # log axes for geometric k, cell edges at the geometric midpoints
    assert ax.get_xscale() == "log" and ax.get_yscale() == "linear"
    assert ax.get_xlim() == pytest.approx(tuple(sf.cell_edges(xs, log=True)[[0, -1]]))


def test_heatmap_masks_refused_cells_even_when_the_table_has_values_there():
    t = kr_table(UTURN)
    t["rms_ye"] = t["rms_ye"].fillna(99.0)                 # a table that ran them anyway
    img = mesh_of(sf.heatmap(t, "k", "r_min", "rms_ye").axes[0]).get_array()
    xs, ys, _ = sf.grid_of(t, "k", "r_min", "rms_ye")
    refused = sf.vf_refused(UTURN, xs[None, :], ys[:, None])
    assert np.ma.getmaskarray(img)[refused].all() and not np.ma.getmaskarray(img)[~refused].any()
    assert np.nanmax(np.ma.filled(img, np.nan)) < 99.0
    mask = np.zeros_like(refused)
    mask[0, 0] = True                                      # an explicit mask instead of the column
    img = mesh_of(sf.heatmap(t, "k", "r_min", "rms_ye", refused=mask).axes[0]).get_array()
    assert np.array_equal(np.ma.getmaskarray(img), mask)
    with pytest.raises(ValueError, match="shape"):
        sf.heatmap(t, "k", "r_min", "rms_ye", refused=mask[:2])


def test_heatmap_marks_the_best_cell_and_the_best_of_each_column():
    t = kr_table(UTURN)
    fig = sf.heatmap(t, "k", "r_min", "rms_ye", best="min", best_per_x=True)
    ax = fig.axes[0]
    xs, ys, Z = ax.heatmap["xs"], ax.heatmap["ys"], ax.heatmap["Z"]
    i, j = np.unravel_index(np.nanargmin(Z), Z.shape)
    star = [l for l in ax.lines if l.get_marker() == "*"][0]
    assert star.get_xdata()[0] == xs[j] and star.get_ydata()[0] == ys[i]
    circles = [l for l in ax.lines if l.get_marker() == "o"][0]
    assert np.allclose(circles.get_ydata(), ys[np.nanargmin(Z, axis=0)])
    fig = sf.heatmap(t, "k", "r_min", "rms_ye", best="max")
    star = [l for l in fig.axes[0].lines if l.get_marker() == "*"][0]
    i, j = np.unravel_index(np.nanargmax(Z), Z.shape)
    assert star.get_xdata()[0] == xs[j] and star.get_ydata()[0] == ys[i]
    with pytest.raises(ValueError, match="best"):
        sf.heatmap(t, "k", "r_min", "rms_ye", best="median")


def test_heatmap_draws_curves_contours_and_a_log_colour_scale():
    t = kr_table(UTURN)
    t["rms_ye"] = np.exp(t["rms_ye"])                      # positive, for the log scale
    curve = dict(x=KS, y=2.0 * np.ones_like(KS), label="a line", color="k")
    fig = sf.heatmap(t, "k", "r_min", "rms_ye", lognorm=True, best=None, curves=[curve],
                     contours=dict(func=lambda K, R: ul.guidance.vf_offset(0.1, K, R),
                                   levels=[0.5, 1.0]))
    ax = fig.axes[0]
    assert isinstance(mesh_of(ax).norm, matplotlib.colors.LogNorm)
    assert [l.get_label() for l in ax.lines] == ["a line"]
    assert len(ax.collections) >= 2                       # the mesh and the contour set
    assert "serif" in ax.xaxis.label.get_fontfamily()     # drawn with the paper style


def test_heatmaps_share_one_colour_scale_per_row_and_mask_each_panel():
    a, b = kr_table(UTURN), kr_table(LAWN, r_mins=np.linspace(0.0, 7.0, 6))
    b["rms_ye"] = 3.0 * b["rms_ye"]
    fig = sf.heatmaps({"uturn": a, "lawnmower": b}, "k", "r_min", ["rms_ye"])
    axes = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in axes] == ["uturn", "lawnmower"]
    meshes = [mesh_of(ax) for ax in axes]
    lo = min(np.nanmin(sf.grid_of(t, "k", "r_min", "rms_ye")[2]) for t in (a, b))
    hi = max(np.nanmax(sf.grid_of(t, "k", "r_min", "rms_ye")[2]) for t in (a, b))
    for m in meshes:
        assert (m.norm.vmin, m.norm.vmax) == pytest.approx((lo, hi))
    for ax, t, path in zip(axes, (a, b), (UTURN, LAWN)):
        xs, ys, Z = sf.grid_of(t, "k", "r_min", "rms_ye")
        img = mesh_of(ax).get_array()
        assert np.array_equal(np.ma.filled(img, np.nan), Z, equal_nan=True)
        assert np.ma.getmaskarray(img)[sf.vf_refused(path, xs[None, :], ys[:, None])].all()
    # separate scales when not shared
    fig = sf.heatmaps({"uturn": a, "lawnmower": b}, "k", "r_min", ["rms_ye"], shared=False)
    meshes = [mesh_of(ax) for ax in fig.axes if ax.get_title()]
    assert meshes[0].norm.vmax != pytest.approx(meshes[1].norm.vmax)


def test_grid_table_runs_the_accepted_cells_as_one_batch_and_keeps_refused_ones_as_nan():
    sc = ul.Scenario(vessel=ul.vessels.Otter(), path=UTURN, duration=20.0, speed=1.5,
                     initial=dict(y=2.0, s=0.0))
    grid = dict(k=[0.05, 0.5, 5.0], r_min=[0.0, 8.0, 20.0])
    t = sf.grid_table(sc, grid, t_start=5.0, delta=4.0)
    assert list(t["k"]) == [0.05] * 3 + [0.5] * 3 + [5.0] * 3          # first parameter slowest
    assert t["refused"].tolist() == [False, False, True] + [False] * 6  # k = 0.05, r_min = 20 m
    assert t.loc[t["refused"], "iae"].isna().all() and t.loc[~t["refused"], "iae"].notna().all()
    direct = ul.simulate(sc, ul.guidance.VFALOS(delta=4.0, k=t["k"][~t["refused"]].to_numpy(),
                                                r_min=t["r_min"][~t["refused"]].to_numpy()),
                         columns=METRIC_COLUMNS).metrics(t_start=5.0)
    assert np.array_equal(t.loc[~t["refused"], "rms_ye"].to_numpy(), direct["rms_ye"].to_numpy())
    assert t.attrs["kappa"] == pytest.approx(0.1) and t.attrs["speed"] == 1.5
    assert t.attrs["k_psi"] == ul.control.default_controller(sc.vessel).k_psi
    # the heat map of it: the refused cell masked, the r_min = 0 row ALOS whatever k
    img = mesh_of(sf.heatmap(t, "k", "r_min", "iae").axes[0]).get_array()
    Z = np.ma.filled(img, np.nan)
    assert np.isnan(Z[2, 0]) and np.ma.count_masked(img) == 1
    assert np.ptp(Z[0, :]) == 0.0
    with pytest.raises(ValueError, match="'nope'"):
        sf.grid_table(sc, grid, law="nope")
    los = sf.grid_table(sc, dict(delta=[3.0, 6.0]), law="los", t_start=10.0)   # no vector field
    assert not los["refused"].any() and los["iae"].notna().all()


def test_kr_and_delta_gamma_maps_draw_the_tables_with_their_overlays():
    a = kr_table(UTURN)
    a.attrs["kappa"] = 0.1
    fig = sf.kr_maps({"uturn": a}, values=["rms_ye"])
    ax = fig.axes[0]
    img = mesh_of(ax).get_array()
    assert np.array_equal(np.ma.filled(img, np.nan), sf.grid_of(a, "k", "r_min", "rms_ye")[2],
                          equal_nan=True)
    assert len(ax.collections) >= 2                        # the delta contours
    assert any(p.get_hatch() for p in ax.patches)
    rows = list(itertools.product(sf.DG_DELTA, sf.DG_GAMMA))
    t = pd.DataFrame(rows, columns=["delta", "gamma"])
    t["rms_ye"] = t["delta"] * (1 + t["gamma"])
    t["tv_n"] = 1.0 / t["delta"]
    fig = sf.delta_gamma_maps({"x": t}, speed=1.5, k_psi=0.5)
    ax = fig.axes[0]
    gc, gm = [l for l in ax.lines if l.get_label().startswith(r"$\gamma")]
    assert np.allclose(gc.get_ydata(), 1.5 / (4 * sf.DG_DELTA ** 2))
    assert np.allclose(gm.get_ydata(), 0.5 / sf.DG_DELTA)


def test_the_4d_figures_read_the_store_and_refuse_a_missing_one(tmp_path):
    rows = list(itertools.product([0.1, 1.0], [0.0, 4.0], [2.0, 5.0], [0.001, 0.01]))
    t = pd.DataFrame(rows, columns=["k", "r_min", "delta", "gamma"])
    for m in ("rms_ye", "max_abs_ye", "overshoot", "settling_time", "effort_tau_r", "tv_n"):
        t[m] = 1.0 + t["delta"] * t["gamma"] + t["r_min"] / 10
    f = tmp_path / "s.csv"
    t.to_csv(f, index=False)
    back = sf.load_sweep_4d(f)
    assert np.allclose(back["d_arc"], ul.guidance.vf_offset(0.1, t["k"], t["r_min"]))
    assert np.allclose(np.tan(np.deg2rad(back["bias_deg"])) * back["delta"], back["d_arc"])
    fig = sf.sweep_4d_lines(back)
    assert len(fig.axes) == 6 * 4
    assert np.allclose(fig.axes[0].lines[0].get_ydata(), t.groupby("k")["rms_ye"].median())
    fig = sf.bias_collapse(back, lag_deg=18.0)
    assert len(fig.axes[0].collections) == 2               # one colour per Delta
    assert any(l.get_xdata()[0] == 18.0 for l in fig.axes[0].lines)
    with pytest.raises(ValueError, match="does not exist"):
        sf.load_sweep_4d(tmp_path / "missing.csv")


# ----------------------------------------------------------------------------------------
# lines and scatter

def sweep_table():
    rng = np.random.default_rng(0)
    rows = list(itertools.product([1.0, 2.0, 4.0], [0.1, 0.2], [10.0, 20.0, 30.0]))
    t = pd.DataFrame(rows, columns=["p", "q", "w"])
    t["m"] = t["p"] * t["q"] + rng.normal(0.0, 0.01, len(t))
    t["n"] = t["w"] - t["p"]
    return t


def test_metric_lines_are_median_quantile_band_and_minimum_over_the_rest():
    t = sweep_table()
    fig = sf.metric_lines(t, ["p", "q"], ["m", "n"], band=(0.25, 0.75))
    assert isinstance(fig, Figure)
    axes = np.array(fig.axes).reshape(2, 2)
    for r, metric in enumerate(["m", "n"]):
        for c, x in enumerate(["p", "q"]):
            ax = axes[r, c]
            g = t.groupby(x)[metric]
            med, best = ax.lines[0], ax.lines[1]
            assert np.allclose(med.get_xdata(), np.unique(t[x]))
            assert np.allclose(med.get_ydata(), g.median().to_numpy())
            assert np.allclose(best.get_ydata(), g.min().to_numpy())
            band = ax.collections[0].get_paths()[0].vertices
            lo, hi = g.quantile(0.25).to_numpy(), g.quantile(0.75).to_numpy()
            assert band[:, 1].min() == pytest.approx(lo.min())
            assert band[:, 1].max() == pytest.approx(hi.max())
    # one shared y scale per metric row
    assert axes[0, 0].get_ylim() == axes[0, 1].get_ylim()


def test_metric_lines_with_hue_wrap_marks_and_nan_values():
    t = sweep_table()
    t.loc[t["w"] == 30.0, "m"] = np.nan                     # e.g. never settled
    fig = sf.metric_lines(t, "p", ["m", "n", "m"], hue="q", band=None, ncols=2,
                          marks={"p": [(2.0, "here")]})
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == 3 and len(fig.axes) == 4
    ax = visible[0]
    medians = [l for l in ax.lines if l.get_linestyle() == "-"]
    assert len(medians) == 2                               # one per hue value
    for line, q in zip(medians, [0.1, 0.2]):
        sub = t[t["q"] == q]
        assert np.allclose(line.get_ydata(), sub.groupby("p")["m"].median().to_numpy())
    assert any(l.get_linestyle() == "--" and l.get_xdata()[0] == 2.0 for l in ax.lines)


def test_metric_scatter_plots_every_row_of_every_table():
    t = sweep_table()
    fig = sf.metric_scatter({"A": t, "B": t.assign(m=2 * t["m"])}, "p", ["m", "n"], logy={"n"})
    ax0, ax1 = fig.axes[:2]
    assert len(ax0.collections) == 2
    assert np.allclose(ax0.collections[1].get_offsets(), np.column_stack([t["p"], 2 * t["m"]]))
    assert ax1.get_yscale() == "log"
    assert ax0.get_legend() is None                        # the legend is the figure's, off the data
    assert [x.get_text() for x in fig.legends[0].get_texts()] == ["A", "B"]


def test_sweep_4d_table_is_one_sweep_with_the_offset_and_bias_added(tmp_path):
    sc = ul.Scenario(vessel=ul.vessels.Otter(), path=UTURN, duration=40.0, speed=1.5,
                     initial=dict(y=2.0, s=0.0))
    grid = dict(k=[0.1, 1.0], r_min=[0.0, 4.0], delta=[3.0], gamma=[0.002])
    t = sf.sweep_4d_table(sc, grid=grid, store=tmp_path / "s.csv")
    direct = ul.sweep(sc, "vfalos", grid=grid, seeds=[0], t_start=sf.T_START, progress=False)
    assert len(t) == 4
    np.testing.assert_array_equal(t[direct.columns].to_numpy(float), direct.to_numpy(float))
    np.testing.assert_allclose(t["d_arc"], ul.guidance.vf_offset(0.1, t["k"], t["r_min"]), rtol=1e-12)
    np.testing.assert_allclose(np.tan(np.deg2rad(t["bias_deg"])) * t["delta"], t["d_arc"],
                               rtol=1e-9, atol=1e-12)
    back = sf.load_sweep_4d(tmp_path / "s.csv", kappa=0.1).sort_values("run")
    np.testing.assert_allclose(back["rms_ye"], t.sort_values("run")["rms_ye"], rtol=0, atol=0)
    # the grid of notebook 03 and of `make figures`: 6 values each, all accepted on the uturn
    assert [len(v) for v in sf.GRID_4D.values()] == [6, 6, 6, 6]
    K, R = np.meshgrid(sf.GRID_4D["k"], sf.GRID_4D["r_min"])
    assert not sf.vf_refused(UTURN, K, R).any()
