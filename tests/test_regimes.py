"""Regime maps and robustness families (usvlos.paper.regimes) at reduced sizes."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from usvlos.environment import SensorNoise
from usvlos.paper import regimes as rg
from usvlos.paper.stats import NOT_TESTABLE


def test_tuned_laws_are_the_held_out_tuning_and_beta_max_can_be_widened():
    laws = rg.tuned_laws()
    tab = pd.read_csv(rg.RESULTS / "tuned_heldout.csv")
    tab = tab[tab["turn_ff"].astype(str) == "False"].set_index("law")
    assert laws["vfalos"].gamma == pytest.approx(tab.loc["vfalos", "gamma"], rel=1e-12)
    assert laws["vfilos"].sigma == pytest.approx(tab.loc["vfilos", "sigma"], rel=1e-12)
    assert laws["tlos"].delta_max == pytest.approx(tab.loc["tlos", "delta_max"], rel=1e-12)
    assert math.degrees(laws["vfalos"].beta_max) == pytest.approx(20.0)
    wide = rg.tuned_laws(beta_max=math.radians(80.0))["vfalos"]
    assert math.degrees(wide.beta_max) == pytest.approx(80.0) and wide.gamma == laws["vfalos"].gamma
    with pytest.raises(ValueError, match=r"beta_max=2.0 must be a number in \(0, pi/2\)"):
        rg.tuned_laws(beta_max=2.0)
    text = rg.describe_setting(laws)
    assert f"gamma = {laws['vfalos'].gamma:.5f}" in text and "without turn feed-forward" in text


def test_run_family_refuses_bad_grids():
    paths = {"line": ({}, rg.line())}
    with pytest.raises(ValueError, match=r"speeds=\[-1.0\] must be a non-empty 1-D sequence"):
        rg.run_family(paths, speeds=[-1.0])
    with pytest.raises(ValueError, match=r"directions_deg=\[nan\]"):
        rg.run_family(paths, directions_deg=[float("nan")])
    with pytest.raises(ValueError, match=r"seeds=\[0.5\] must be a non-empty 1-D sequence of int"):
        rg.run_family(paths, seeds=[0.5])


def test_mirror_images_give_the_same_error():
    """A start 5 m to starboard in a current towards theta mirrors a start 5 m to port in a
    current towards -theta (line), and a clockwise circle mirrors a counter-clockwise one."""
    dirs = [30.0, 90.0, 150.0]
    mirror = [-d for d in dirs]
    kw = dict(current_speeds=[0.3], duration=60.0, t_start=10.0)
    a = rg.run_family({"l": ({}, rg.line())}, directions_deg=dirs, start_offset=5.0, **kw)
    b = rg.run_family({"l": ({}, rg.line())}, directions_deg=mirror, start_offset=-5.0, **kw)
    c = rg.run_family({"c": ({}, rg.circle(10.0, True))}, directions_deg=dirs, **kw)
    d = rg.run_family({"c": ({}, rg.circle(10.0, False))}, directions_deg=mirror, **kw)
    for law in rg.LAWS:
        col = f"rms_{law}"
        assert a[col].to_numpy() == pytest.approx(b[col].to_numpy(), rel=1e-6), law
        assert c[col].to_numpy() == pytest.approx(d[col].to_numpy(), rel=1e-6), law
        assert np.all(a[col] > 0.05)                     # a real transient, not 0 = 0


def test_strong_cross_current_offset_is_delta_tan_crab_minus_beta_max():
    st = rg.strong_current(cross_speeds=(0.3, 1.0)).set_index(["law", "cross_speed"])
    onset = rg.strong_onset(math.radians(20.0))
    assert 0.5 < onset < 0.65                         # the crab reaches 20 deg near 0.55 m/s
    sat = st.loc[("vfalos@20", 1.0)]
    assert sat["estimate_deg"] == pytest.approx(20.0, abs=0.01)     # held at the bound
    assert sat["crab_deg"] > 25.0
    assert sat["offset"] == pytest.approx(sat["predicted"], rel=0.05)
    assert sat["offset"] > 0.3
    # VFILOS's integral and VFALOS with a wide bound do not keep that offset
    assert st.loc[("vfilos", 1.0), "offset"] < 0.25 * sat["offset"]
    assert st.loc[("vfalos@80", 1.0), "offset"] < 0.25 * sat["offset"]
    # below the onset the bound does not matter
    assert st.loc[("vfalos@20", 0.3), "offset"] == pytest.approx(
        st.loc[("vfalos@80", 0.3), "offset"], abs=1e-6)


def test_compass_bias_leaves_tlos_an_offset_that_the_adaptive_and_integral_laws_remove():
    with pytest.raises(ValueError, match="heading_bias"):
        SensorNoise(heading_bias=float("nan"))
    b = math.radians(3.0)
    fam = rg.run_family({"line": ({}, rg.line())}, current_speeds=[0.0], directions_deg=[0.0],
                        noise=SensorNoise(heading_bias=b), duration=400.0, t_start=300.0)
    row = fam.iloc[0]
    # LOS holds the measured heading: the true course is off by -b until y_e = Delta tan(b)
    laws = rg.tuned_laws()
    lo = laws["tlos"].delta_min * math.tan(b)
    hi = laws["tlos"].delta_max * math.tan(b)
    assert 0.8 * lo < row["rms_tlos"] < 1.05 * hi
    assert row["rms_vfalos"] < 0.5 * row["rms_tlos"]
    assert row["rms_vfilos"] < 0.5 * row["rms_tlos"]


def test_model_mismatch_changes_the_plant_not_the_autopilot():
    v = rg.mismatched_vessels(0.3)
    nominal = rg.Otter()
    assert v["mass +30 %"].M == pytest.approx(1.3 * nominal.M)
    assert v["damping -30 %"].sway_damping == pytest.approx(0.7 * nominal.sway_damping)
    assert v["damping -30 %"].mass_matrix == nominal.mass_matrix
    with pytest.raises(ValueError, match="fraction=1.5"):
        rg.mismatched_vessels(1.5)
    paths = {"c": ({}, rg.circle(10.0))}
    kw = dict(current_speeds=[0.2], directions_deg=[0.0, 90.0], duration=60.0)
    base = rg.run_family(paths, **kw)
    heavy = rg.model_mismatch(0.3, paths=paths, **{k: kw[k] for k in ("current_speeds",
                                                                       "directions_deg")})
    assert set(heavy["plant"]) == set(v)
    assert len(heavy) == 4 * len(base)
    # a heavier, less damped boat under the same autopilot follows differently
    h = heavy[heavy["plant"] == "mass +30 %"]["rms_vfalos"].to_numpy()
    assert not np.allclose(h, rg.run_family(paths, **kw)["rms_vfalos"].to_numpy(), rtol=1e-3)


def test_a_yaw_rate_limit_below_u_over_r_winds_the_estimates_up():
    fam, wind = rg.saturation(r_max=0.15, radii=(5.0,), current_speeds=(0.2,),
                              directions_deg=(0.0, 180.0))
    assert set(fam["limit"]) == {"nominal", "yaw rate <= 0.15 rad/s", "thrust x 0.6"}
    nom = fam[fam["limit"] == "nominal"]["rms_vfalos"].to_numpy()
    lim = fam[fam["limit"] == "yaw rate <= 0.15 rad/s"]["rms_vfalos"].to_numpy()
    assert np.all(lim > 1.5 * nom)              # U / R = 0.3 rad/s is twice the limit
    w = wind.set_index(["limit", "path"])
    # VFILOS's integral winds up (the heading correction it holds grows by more than 30 %);
    # VFALOS's estimate, bounded by beta_max = 20 deg, sits at the bound under the limit
    lim_w = w.loc["yaw rate <= 0.15 rad/s"]
    assert (lim_w["vfilos_max_deg"] > 1.3 * w.loc["nominal", "vfilos_max_deg"]).all()
    assert (lim_w["share_at_bound"] == 1.0).all()
    assert (lim_w["beta_hat_max_deg"] <= 20.0 + 1e-6).all()
    assert ((w["share_at_bound"] >= 0) & (w["share_at_bound"] <= 1)).all()


def _synthetic(factor, n=60):
    rng = np.random.default_rng(3)
    b = rng.uniform(0.2, 0.4, n)
    return pd.DataFrame({"path": np.repeat(["a", "b"], n // 2), "radius": 10.0,
                         "speed": np.repeat([1.0, 2.0], n // 2), "current_speed": 0.2,
                         "direction_deg": np.arange(n) % 6 * 60.0, "seed": 0,
                         "rms_vfalos": b * np.where(np.arange(n) < n // 2, factor[0], factor[1]),
                         "rms_vfilos": b, "rms_tlos": 2 * b,
                         "failed_vfalos": False, "failed_vfilos": False, "failed_tlos": False})


def test_rows_follow_the_numbers():
    depends = rg.claim_rows({"off_design": _synthetic((0.9, 1.1))})
    holds = rg.claim_rows({"off_design": _synthetic((0.9, 0.95))})
    r1 = next(r for r in depends if "VFILOS off the design" in r["claim"])
    r2 = next(r for r in holds if "VFILOS off the design" in r["claim"])
    assert r1["verdict"] == "depends on the regime" and r2["verdict"] == "holds"
    assert "U = 1 m/s: -10.0 %" in r1["evidence"] and "U = 2 m/s: +10.0 %" in r1["evidence"]
    assert "U = 2 m/s: -5.0 %" in r2["evidence"] and "60 paired scenarios" in r2["evidence"]
    assert r2["evidence"].startswith("Circles of R = 10 m both ways; desired speed 1, 2 m/s; "
                                     "currents 0.2 m/s x 6 directions")
    vs_tlos = next(r for r in holds if "TLOS off the design" in r["claim"])
    assert vs_tlos["verdict"] == "holds" and "-55.0 %" in vs_tlos["evidence"]
    # a failed run is counted and named, not silently dropped
    bad = _synthetic((0.9, 0.95))
    bad.loc[0, "failed_vfalos"] = True
    r3 = next(r for r in rg.claim_rows({"off_design": bad}) if "VFILOS off" in r["claim"])
    assert "1 pairs left out (a run failed)" in r3["evidence"] and "59 paired" in r3["evidence"]
    # the faults the engine cannot model are stated, with the reason
    untestable = [r for r in holds if r["verdict"] == NOT_TESTABLE]
    assert {r["claim"] for r in untestable} == {"robustness to one weaker thruster",
                                                "robustness to GNSS at 1 Hz with latency"}
    assert all(r["evidence"].startswith("Not testable here: ") for r in untestable)
    assert all(set(r) == {"claim", "verdict", "evidence", "where"} for r in holds)


def test_the_default_families_hold_at_least_50_paired_scenarios_per_sub_family_and_row():
    per_condition = len(rg.judgement_paths()) * 2 * len(rg.DIRECTIONS_DEG)
    assert per_condition >= 50                              # per speed, plant or bias
    assert 2 * len(rg.CURRENT_SPEEDS) * len(rg.DIRECTIONS_DEG) >= 50          # per radius
    assert len(rg.POLAR_DIRECTIONS_DEG) >= 50                     # per current speed, the line
    assert 2 * len(rg.RADII) * len(rg.DIRECTIONS_DEG) >= 50                     # per speed


def test_regime_figures_draw_the_ratio_centred_at_1_and_export_the_same_bytes_twice(tmp_path):
    import matplotlib.pyplot as plt

    from usvlos.paper import regime_figures as rgf
    from usvlos.plotting import export

    fam = _synthetic((0.8, 1.25)).assign(radius=np.repeat([5.0, 40.0], 30),
                                         current_speed=np.tile([0.1, 0.3], 30))
    fig = rgf.ratio_maps(fam)
    try:
        mesh = fig.axes[0].collections[0]
        assert mesh.norm.vcenter == 1.0 and mesh.get_cmap().name == rgf.CMAP
        assert mesh.get_array().filled(np.nan).ravel() == pytest.approx([0.8, 0.8, 1.25, 1.25])
    finally:
        plt.close(fig)
    files = []
    for out in ("a", "b"):                    # drawn afresh and exported, as make figures does
        fig = rgf.ratio_maps(fam)
        files.append([open(f, "rb").read() for f in export(fig, "m", tmp_path / out)])
        plt.close(fig)
    assert files[0] == files[1] and b"CreationDate" not in files[0][0]


def test_a_scenario_file_sets_the_compass_bias_in_degrees(tmp_path):
    from usvlos.scenario_files import load_scenario
    f = tmp_path / "biased.toml"
    f.write_text('name = "biased"\nduration = 10.0\n[vessel]\nmodel = "otter"\n[path]\n'
                 'type = "line"\nstart = [0, 0]\nend = [100, 0]\n[noise]\nheading_bias_deg = 2.0\n')
    sc, _ = load_scenario(str(f))
    assert sc.noise.heading_bias == pytest.approx(math.radians(2.0))
    assert sc.noise.position_std == 0.0 and sc.noise.heading_std == 0.0
    f.write_text(f.read_text().replace("heading_bias_deg = 2.0", "heading_offset = 2.0"))
    with pytest.raises(ValueError, match="heading_offset"):
        load_scenario(str(f))


def test_a_compass_bias_leaves_los_at_minus_delta_tan_b():
    """docs/theory.md (the autopilot): psi_m = psi + b; LOS settles where its lookahead makes
    up the bias."""
    import usvlos as ul
    b = math.radians(3.0)
    sc = rg._base().replace(path=rg.line(), duration=300.0, noise=SensorNoise(heading_bias=b),
                            initial=dict(x=0.0, y=0.0, psi=0.0, u=1.5, s=0.0))
    res = ul.simulate(sc, ul.guidance.LOS(delta=5.0), columns=["y_e"])
    tail = res["y_e"][0][res["t"][0] >= 250.0]
    assert np.mean(tail) == pytest.approx(-5.0 * math.tan(b), abs=1e-6)
    assert np.ptp(tail) < 1e-6


def test_readme_regimes_block_is_the_tracked_table():
    """The README's regimes block is data/results/regimes_claims.csv rendered; notebook 10
    fails when that CSV is not the one it computes."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    table = pd.read_csv(rg.TABLE, dtype=str, keep_default_na=False)
    block = rg.render_markdown(table)
    assert block in readme, "README's regimes block is stale: python -m usvlos.paper.regimes " \
        "--from-csv data/results/regimes_claims.csv --readme README.md"
    assert rg.replace_block(readme, block) == readme
    assert len(table) >= 10 and set(table.columns) == set(rg.COLUMNS)


def _section_outputs(notebook, section):
    """The text outputs of the code cells of ``notebook`` under its heading '## N.'."""
    import json
    import re
    cur, out = None, []
    for c in json.loads((rg.RESULTS.parents[1] / notebook).read_text())["cells"]:
        src = "".join(c["source"])
        if c["cell_type"] == "markdown":
            m = re.match(r"## (\d+)\.", src)
            cur = int(m.group(1)) if m else (None if src.startswith("## ") else cur)
            continue
        if cur == section:
            out += ["".join(o.get("text", "")) + "".join(o.get("data", {}).get("text/plain", ""))
                    for o in c.get("outputs", [])]
    return "\n".join(out)


def test_every_number_of_a_regimes_row_is_printed_by_the_section_it_cites():
    import re
    number = re.compile(r"\d+\.\d+(?:e[-+]?\d+)?|\d+e[-+]?\d+")
    table = pd.read_csv(rg.TABLE, dtype=str, keep_default_na=False)
    for r in table.itertuples(index=False):
        m = re.search(r"(notebooks/\S+?\.ipynb), section '(\d+)\.", r.where)
        assert m, r.where
        printed = set(number.findall(_section_outputs(m.group(1), int(m.group(2)))))
        missing = sorted(set(number.findall(r.evidence)) - printed)
        assert not missing, f"{r.claim}: {missing} are not printed by {r.where}"


def test_off_design_rows_recomputed_at_reduced_size_agree_with_the_table():
    # every second current direction of notebook 10 (0, 120, 240 deg instead of six): each
    # sub-family's median of the paired differences lies within the tracked row's interval
    # widened by 5 percentage points, for both peers
    import re
    table = pd.read_csv(rg.TABLE, dtype=str, keep_default_na=False).set_index("claim")
    dirs = rg.NOTEBOOK_DIRECTIONS_DEG[::2]
    runs = {"off the design speed (tuned at 1.5 m/s)": (rg.off_design_speed(directions_deg=dirs),
                                                        "speed")}
    cell = re.compile(r"([^:;]+): ([-+]\d+\.\d) % \[(-?\d+\.\d), (-?\d+\.\d)\]")
    for what, (fam, by) in runs.items():
        for peer, label in (("vfilos", "VFILOS"), ("tlos", "TLOS")):
            ev = table.loc[f"VFALOS more accurate than {label} {what}", "evidence"]
            part = ev.split("per sub-family: ")[1].split(". ")[0]
            full = {m.group(1).strip(): tuple(float(x) for x in m.groups()[1:])
                    for m in cell.finditer(part)}
            subs, failed = rg.summaries(fam, by, peer)
            assert failed == 0 and set(subs) == set(full), (what, peer)
            for k, s in subs.items():
                _, lo, hi = full[k]
                assert lo - 5.0 <= 100 * s.median <= hi + 5.0, (what, peer, k, s.median)
