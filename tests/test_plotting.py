"""Figure helpers: what is drawn is the data, in the NED plan-view convention (east right)."""

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import usvlos as ul  # noqa: E402
from usvlos import plotting as up  # noqa: E402


@pytest.fixture(scope="module")
def result():
    path = ul.paths.Waypoints([(0, 0), (60, 0), (60, 60)], turn_radius=10.0)
    return ul.simulate(ul.vessels.Otter(), path, ul.guidance.VFALOS(), duration=60.0,
                       speed=1.5, initial=dict(y=np.array([5.0, -5.0]), u=1.5))


def test_trajectory_line_is_the_logged_track_east_right_north_up(result):
    fig, ax = plt.subplots()
    out = up.plot_trajectory(result, run=1, ax=ax, color="r")
    assert out is ax
    path_line, track = ax.lines
    d = result.run(1)
    np.testing.assert_array_equal(track.get_xdata(), d["y"].to_numpy())
    np.testing.assert_array_equal(track.get_ydata(), d["x"].to_numpy())
    # the result's own path is drawn underneath, from its samples
    s = result.scenario.path.sample(0.25)
    np.testing.assert_array_equal(path_line.get_xdata(), s["y"].to_numpy())
    np.testing.assert_array_equal(path_line.get_ydata(), s["x"].to_numpy())
    assert ax.get_xlabel().startswith("east") and ax.get_ylabel().startswith("north")
    assert ax.get_aspect() == 1.0


def test_trajectory_without_path_and_from_a_table(result):
    ax = up.plot_trajectory(result.run(0), path=False)
    assert len(ax.lines) == 1
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), result.run(0)["y"].to_numpy())
    ax = up.plot_trajectory(result, run=0, path=False)
    assert len(ax.lines) == 1
    with pytest.raises(ValueError, match="path=True"):
        up.plot_trajectory(result.run(0), path=True)


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.radians(210.0)])
def test_arrow_points_along_the_ned_heading(heading):
    ax = up.plot_arrow(3.0, -2.0, heading, length=2.0)
    ann = ax.texts[0]
    tip, tail = np.asarray(ann.xy), np.asarray(ann.xyann)
    np.testing.assert_allclose(tail, [-2.0, 3.0])                     # (east, north)
    # tip - tail, read back as (north, east), has the heading's direction
    d_east, d_north = tip - tail
    assert math.isclose(math.atan2(d_east, d_north) % (2 * math.pi), heading % (2 * math.pi),
                        abs_tol=1e-12)
    assert math.hypot(d_east, d_north) == pytest.approx(2.0)


def test_closed_path_is_drawn_closed():
    c = ul.paths.Circle(center=(5.0, -3.0), radius=10.0)
    ax = up.plot_path(c, ds=1.0)
    east, north = ax.lines[0].get_xdata(), ax.lines[0].get_ydata()
    assert (east[0], north[0]) == (east[-1], north[-1])
    np.testing.assert_allclose(np.hypot(north - 5.0, east + 3.0), 10.0, rtol=1e-12)


@pytest.mark.parametrize("psi", [0.0, math.pi / 2, -2.0])
def test_vessel_outline_points_its_bow_along_the_heading(psi):
    ax = up.plot_vessel(10.0, 20.0, psi, length=2.0, beam=1.0)
    xy = ax.patches[0].get_xy()                  # (east, north) vertices, bow first
    bow = xy[0]
    np.testing.assert_allclose(bow, [20.0 + math.sin(psi), 10.0 + math.cos(psi)], atol=1e-12)
    # the starboard side of the hull lies to the right of the heading (y_e > 0 side)
    stbd = xy[1]
    ye = -(stbd[1] - 10.0) * math.sin(psi) + (stbd[0] - 20.0) * math.cos(psi)
    assert ye == pytest.approx(0.5)


def test_cross_track_plots_each_run_without_the_nan_tail(result):
    ax = up.plot_cross_track(result, labels=["a", "b"])
    runs = [ln for ln in ax.lines if ln.get_label() in ("a", "b")]
    assert len(runs) == 2
    for i, ln in enumerate(runs):
        d = result.run(i)
        np.testing.assert_array_equal(ln.get_ydata(), d["y_e"].to_numpy())
        np.testing.assert_array_equal(ln.get_xdata(), d["t"].to_numpy())
    assert runs[0].get_ydata()[0] == pytest.approx(5.0)     # starts 5 m to starboard


def test_time_series_scale_and_runs(result):
    ax = up.plot_time_series(result, "psi", runs=[1], scale=180 / math.pi)
    assert len(ax.lines) == 1
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.rad2deg(result.run(1)["psi"]))


def test_heading_is_unwrapped_in_degrees(result):
    ax = up.plot_heading(result, run=0)
    psi, psi_d = ax.lines
    np.testing.assert_allclose(psi.get_ydata(), np.rad2deg(np.unwrap(result.run(0)["psi"])))
    assert np.max(np.abs(np.diff(psi_d.get_ydata()))) < 90.0


def test_lyapunov_plot_shades_exactly_the_increasing_steps():
    t = np.arange(6.0)
    V = np.array([4.0, 3.0, 3.5, 1.0, 0.8, np.nan])
    ax = up.plot_lyapunov(t, V, envelope=lambda s: 4.0 * np.exp(-0.1 * s))
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), V[:5])
    np.testing.assert_allclose(ax.lines[1].get_ydata(), 4.0 * np.exp(-0.1 * t[:5]))
    assert ax.get_yscale() == "log"
    (shade,) = ax.collections
    verts = np.vstack([p.vertices for p in shade.get_paths()])
    assert verts[:, 0].min() == 1.0 and verts[:, 0].max() == 2.0    # only [t1, t2] rises
    ax = up.plot_lyapunov(t, V, shade_increase=False, logy=False)
    assert len(ax.collections) == 0 and ax.get_yscale() == "linear"


# ----------------------------------------------------------------------------------------
# One palette: each law's colour and line style are defined once, in plotting, and used by
# every figure, the animation and the command line's plots


def test_every_law_has_one_style_and_the_laws_are_told_apart():
    assert set(up.LAW_STYLES) == set(ul.guidance.LAWS) == set(up.LAW_LABELS)
    assert set(up.DRAW_ORDER) == set(up.LAW_STYLES)
    keys = {(s["color"], str(s["ls"]), s["lw"]) for s in up.LAW_STYLES.values()}
    assert len({k[0] for k in keys}) == len(up.LAW_STYLES)          # a colour each
    assert all(up.LAW_STYLES[n]["color"] == up.LAW_COLORS[n] for n in up.LAW_STYLES)
    a, i = up.LAW_STYLES["vfalos"], up.LAW_STYLES["vfilos"]
    # VFILOS dashed and narrower, drawn after (over) a wider solid VFALOS: both show
    assert a["ls"] == "-" and i["ls"] != "-" and a["lw"] >= 1.5 * i["lw"]
    assert up.draw_order(["VFILOS", "VFALOS"]) == ["VFALOS", "VFILOS"]
    assert up.law_style("VFALOS") == up.law_style("vfalos") == a
    assert up.law_style("VFALOS") is not a                          # a copy, not the palette
    assert up.law_style("mine", 0)["ls"] != up.law_style("mine", 1)["ls"]


def test_paper_figures_take_the_palette_from_plotting():
    from usvlos.paper import adaptation, comparison
    assert comparison.LAW_STYLES is up.LAW_STYLES and comparison.LAW_COLORS is up.LAW_COLORS
    for n in ("vfalos", "vfilos"):
        assert adaptation._STYLE[n] == up.LAW_STYLES[n]


def _hex(color):
    from matplotlib.colors import to_hex
    return to_hex(color)


def test_command_line_plot_uses_the_palette_and_says_law_gains_and_current(tmp_path, monkeypatch):
    from usvlos import cli
    sc, laws = ul.load_scenario("uturn")
    sc = sc.replace(duration=30.0)
    results = {n.upper(): (ul.simulate(sc, laws[n]), "nominal gains") for n in ("vfilos", "vfalos")}
    figs = []
    monkeypatch.setattr(plt, "close", lambda fig=None: figs.append(fig))
    cli._plot_runs(results, tmp_path / "c.png", t_start=20.0)
    fig = figs[-1]
    a1, a2 = fig.axes
    for ax in (a1, a2):
        drawn = {ln.get_label(): ln for ln in ax.lines if ln.get_label() in results}
        assert list(drawn) == ["VFALOS", "VFILOS"]                   # VFILOS drawn last, on top
        for name, ln in drawn.items():
            st = up.LAW_STYLES[name.lower()]
            assert _hex(ln.get_color()) == st["color"] and ln.get_linewidth() == st["lw"]
    assert a2.get_xlabel() == "t [s]" and a2.get_ylabel() == "y_e [m] (> 0 starboard)"
    title = fig._suptitle.get_text()
    assert "VFALOS (nominal gains: delta=5 m, gamma=0.002 1/(m s), k=0.3 1/m" in title
    assert title.endswith("current 0.20 m/s towards 60 deg")
    assert any("t < 20 s" in t.get_text() for t in a2.get_legend().get_texts())


def test_law_gains_and_current_in_words():
    assert up.law_gains(ul.guidance.ALOS(beta_max=np.deg2rad(15.0))).endswith("beta_max=15 deg")
    assert up.law_gains(ul.guidance.Nelson(course=False)).endswith("course=false")
    with pytest.raises(ValueError, match="k holds 2 values"):
        up.law_gains(ul.guidance.VFALOS(k=np.array([0.1, 0.2])))
    assert up.current_text(ul.Current(0.3, np.deg2rad(-30.0))) == "current 0.30 m/s towards 330 deg"
    assert up.current_text(ul.Current(0.0, 0.0)) == "no current"
