"""Figure export: every figure is written, twice gives the same bytes, the style holds."""

import matplotlib.text
import pytest

from usvlos.paper import figures


def test_export_twice_gives_identical_bytes_and_strips_metadata(tmp_path):
    files_a = figures.export_all(tmp_path / "a", ["turning_circle", "vector_field_offset"])
    files_b = figures.export_all(tmp_path / "b", ["turning_circle", "vector_field_offset"])
    assert len(files_a) == 4
    for fa, fb in zip(files_a, files_b):
        assert open(fa, "rb").read() == open(fb, "rb").read()
    pdf = open(files_a[0], "rb").read()
    assert b"CreationDate" not in pdf and b"Matplotlib" not in pdf
    png = open(files_a[1], "rb").read()
    assert b"Software" not in png and png[:8] == b"\x89PNG\r\n\x1a\n"


def test_pdf_uses_truetype_fonts_and_png_is_300_dpi(tmp_path):
    from PIL import Image
    pdf, png = figures.export_all(tmp_path, ["vector_field_offset"])
    assert b"/FontFile2" in open(pdf, "rb").read()         # TrueType (fonttype 42)
    im = Image.open(png)
    assert im.info["dpi"] == pytest.approx((300, 300), abs=0.5)
    assert im.size[0] == pytest.approx(3.5 * 300, abs=2)   # one column wide


def test_turning_circle_figure_draws_the_manoeuvre():
    fig = figures.turning_circle(figures.turning_circles())
    ax = fig.axes[0]
    east, north = ax.lines[0].get_xdata(), ax.lines[0].get_ydata()
    # the (100, 60) turn goes to starboard: east of the start, about 2 R = 13.7 m across
    assert east.max() == pytest.approx(2 * 6.85, rel=0.15)
    assert east.min() > -0.5
    assert north.max() - north.min() == pytest.approx(2 * 6.85, rel=0.15)
    assert "starboard" in fig.legends[0].get_texts()[0].get_text()


def test_unknown_figure_is_refused(tmp_path):
    with pytest.raises(ValueError, match="'nope'"):
        figures.export_all(tmp_path, ["nope"])
    assert figures.main(["nope", "--out", str(tmp_path)]) == 2


# ----------------------------------------------------------------------------------------
# The registry: each experiment computed once, figures only draw

import itertools  # noqa: E402

import pandas as pd  # noqa: E402

import usvlos as ul  # noqa: E402
from usvlos.paper import comparison as cmp  # noqa: E402
from usvlos.paper import sweep_figures as sf  # noqa: E402
from usvlos.plotting import COLUMN, DOUBLE, small_texts  # noqa: E402


def test_frames_figure_draws_the_signs_of_the_theory():
    """The starboard vessel's y_e segment runs from the path (east 0) to the vessel (east 4 m)
    at its north position, and the dashed circle is r_v = r - delta of vf_offset."""
    import numpy as np

    from usvlos.guidance import vf_offset
    fig = figures.frames_and_signs(y_e=4.0, radius=10.0, k=0.3, r_min=3.0)
    try:
        plan, offset = fig.axes
        seg = [ln for ln in plan.lines if len(ln.get_xdata()) == 2
               and ln.get_ydata()[0] == ln.get_ydata()[1]][0]
        assert seg.get_xdata().tolist() == pytest.approx([0.0, 4.0], abs=1e-12)
        assert "+4" in " ".join(t.get_text() for t in plan.texts)
        rv = [ln for ln in offset.lines if ln.get_linestyle() == "--"
              and len(ln.get_xdata()) == 200][0]
        r = np.hypot(np.asarray(rv.get_xdata()) - 10.0, np.asarray(rv.get_ydata()))
        assert r == pytest.approx(10.0 - vf_offset(0.1, 0.3, 3.0), abs=1e-12)
    finally:
        import matplotlib.pyplot as plt
        plt.close(fig)


def test_registry_names_known_experiments_and_figures():
    assert figures.FIGURES == tuple(figures.REGISTRY)
    assert "lake_plan_view" in figures.FIGURES and len(figures.FIGURES) == 20
    for name, (fn, deps) in figures.REGISTRY.items():
        assert callable(fn) and all(d in figures.EXPERIMENTS for d in deps), name
    for name, (fn, deps) in figures.EXPERIMENTS.items():
        assert callable(fn) and all(d in figures.EXPERIMENTS for d in deps), name


def test_export_computes_each_experiment_once_and_hands_it_to_every_figure(tmp_path,
                                                                          monkeypatch):
    calls = []
    fake = {"a": (lambda: calls.append("a") or 2.0, ()),
            "b": (lambda a: calls.append("b") or 3.0 * a, ("a",))}
    drawn = []

    def draw(*data):
        import matplotlib.pyplot as plt
        drawn.append(data)
        fig, ax = plt.subplots(figsize=(COLUMN, 1.0))
        return fig

    monkeypatch.setattr(figures, "EXPERIMENTS", fake)
    monkeypatch.setattr(figures, "REGISTRY", {"f": (draw, ("a",)), "g": (draw, ("b", "a"))})
    monkeypatch.setattr(figures, "FIGURES", ("f", "g"))
    files = figures.export_all(tmp_path, ["f", "g"])
    assert calls == ["a", "b"]                              # once each, "a" reused by "b"
    assert drawn == [(2.0,), (6.0, 2.0)]
    assert len(files) == 4
    monkeypatch.setattr(figures, "EXPERIMENTS", {"c": (lambda c: c, ("c",))})
    with pytest.raises(ValueError, match="depends on itself"):
        figures.compute(["c"])


@pytest.fixture(scope="module")
def small_data():
    """Small stand-ins for every experiment of the registry (real runs, short and few)."""
    sc = ul.Scenario(ul.vessels.Otter(), ul.paths.Waypoints([(0, 0), (40, 0), (40, 20)],
                                                           turn_radius=6.0),
                     duration=50.0, initial=dict(u=1.5, y=2.0))
    sp = cmp.default_spaces()
    tuning = cmp.tune_all(sc, sp, budget=4, seed=0,
                          objective=cmp.Objective(require_complete=False))
    laws = cmp.laws_of(tuning)
    paths = cmp.evaluate(laws, {"a": sc, "b": sc.replace(current=ul.Current(0.2, 1.0))})
    lake = cmp.lake_study(laws, seeds=[0, 1],
                          scenario=ul.load_scenario("lake")[0].replace(duration=60.0))
    env = cmp.default_envelopes(laws, scenario=sc, directions_deg=(0, 90, 180, 270),
                                speeds=(0.0, 0.3), t_start=10.0)[0]
    kr = pd.DataFrame(list(itertools.product(sf.KR_K[:3], [0.0, 2.0, 30.0])),
                      columns=["k", "r_min"])
    kr["rms_ye"] = 1.0 + kr["k"] + kr["r_min"]
    kr["tv_n"] = 10.0 + kr["r_min"]
    kr["refused"] = kr["r_min"] > 20.0
    kr.attrs["kappa"] = 0.1
    dg = pd.DataFrame(list(itertools.product(sf.DG_DELTA[:3], sf.DG_GAMMA[:3])),
                      columns=["delta", "gamma"])
    dg["rms_ye"], dg["tv_n"] = dg["delta"] * (1 + dg["gamma"]), 1.0 / dg["delta"]
    s4 = pd.DataFrame(list(itertools.product([0.1, 1.0], [0.0, 4.0], [2.0, 5.0], [1e-3, 1e-2])),
                      columns=["k", "r_min", "delta", "gamma"])
    for m in ("rms_ye", "max_abs_ye", "overshoot", "settling_time", "effort_tau_r", "tv_n"):
        s4[m] = 1.0 + s4["delta"] * s4["gamma"] + s4["r_min"] / 10
    s4 = sf._with_bias(s4)
    from usvlos.paper import adaptation as ada
    from usvlos.paper import regimes as rg
    return {"turning_circles": figures.turning_circles(duration=40.0), "tuning": tuning,
            "paths": paths, "lake": lake, "envelopes": env, "kr_tables": {"uturn": kr},
            "dg_tables": {"uturn": dg}, "sweep_4d": s4, "heading_lag": 18.0,
            "adaptation_linear": ada.linear_view()[:2],
            "adaptation_regimes": ada.default_regimes(),
            "adaptation_strong": ada.strong_current(ul.vessels.Otter(), (0.0, 1.0, 2.0))[0],
            "regime_radius_current": rg.radius_current_map(radii=(5.0, 20.0),
                                                           current_speeds=(0.0, 0.3),
                                                           directions_deg=(0, 180), duration=40.0),
            "regime_direction": rg.direction_map(current_speeds=(0.2,),
                                                 directions_deg=(0, 90, 180, 270), duration=40.0),
            "regime_speed_radius": rg.speed_radius_map(speeds=(1.0, 2.0), radii=(10.0,),
                                                       directions_deg=(0, 180), duration=40.0),
            "regime_strong": rg.strong_current(cross_speeds=(0.0, 0.8), duration=60.0,
                                               t_from=40.0)}


@pytest.mark.parametrize("name", figures.FIGURES)
def test_every_figure_prints_at_column_or_page_width_with_fonts_of_7_pt_or_more(name,
                                                                               small_data):
    import matplotlib.pyplot as plt
    fn, deps = figures.REGISTRY[name]
    fig = fn(*[small_data[d] for d in deps])
    try:
        width, height = fig.get_size_inches()
        assert min(abs(width - COLUMN), abs(width - DOUBLE)) < 1e-9, (name, width)
        assert height <= 9.0, (name, height)                   # fits a page
        assert small_texts(fig, 7.0) == [], name
        canvas = fig.bbox
        ticks = {id(t) for ax in fig.axes for t in ax.get_xticklabels(which="both")
                 + ax.get_yticklabels(which="both")}      # (off-range tick labels are not drawn)
        for t in fig.findobj(matplotlib.text.Text):              # nothing cut off at the edges
            if t.get_visible() and t.get_text().strip() and id(t) not in ticks:
                bb = t.get_window_extent()
                assert (bb.x0 >= canvas.x0 - 1 and bb.x1 <= canvas.x1 + 1 and bb.y0 >= canvas.y0 - 1
                        and bb.y1 <= canvas.y1 + 1), (name, t.get_text())
        for ax in fig.axes:                                    # legends off the data
            leg = ax.get_legend()
            if leg is not None and ax.name != "polar":
                bb, ab = leg.get_window_extent(), ax.get_window_extent()
                inside = (bb.x0 > ab.x0 + 1 and bb.x1 < ab.x1 - 1 and bb.y0 > ab.y0 + 1
                          and bb.y1 < ab.y1 - 1)
                assert not inside or name == "vector_field_offset", (name, ax.get_title())
    finally:
        plt.close(fig)
