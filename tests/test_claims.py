"""The claims table: its verdicts recomputed at reduced size, its evidence generated from the
numbers and printed by the notebook sections it cites, and the README block rendered from it.

``data/results/claims.csv`` is written by ``notebooks/09_claims.ipynb`` (which asserts that
the computed table equals it); the README block between the claims markers must be
``render_markdown`` of that CSV, so a README left stale after the table changes fails here.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest

from usvlos.paper import claims as cl
from usvlos.paper import families as fm
from usvlos.paper import stats as st

ROOT = Path(__file__).resolve().parents[1]
CSV = ROOT / "data" / "results" / "claims.csv"
README = ROOT / "README.md"
#: a number as the evidence states a result: with decimals, or in exponent form
NUMBER = re.compile(r"\d+\.\d+(?:e[-+]?\d+)?|\d+e[-+]?\d+")
#: the rows judged over families (their index in the table)
FAMILY_ROWS = {"accuracy_vs_tlos": 6, "accuracy_vs_tlos_feedforward": 7,
               "accuracy_vs_vfilos": 8, "accuracy_straight": 9}
#: the disturbance-rejection rows, each judged over a family of its own (notebook 08's setups)
REJECTION_ROWS = {"rejection_periodic": 10, "rejection_steps": 11, "rejection_strong": 12}


@pytest.fixture(scope="module")
def tracked():
    return pd.read_csv(CSV, dtype=str, keep_default_na=False)


def test_csv_has_the_columns_of_the_table(tracked):
    assert list(tracked.columns) == list(cl.COLUMNS) == [
        "claim", "family", "n", "effect", "verdict", "evidence", "where"]


def test_one_row_per_claim_no_blanks(tracked):
    assert len(tracked) == len(cl.CLAIMS) == 14
    assert tracked["claim"].is_unique
    for col in ("claim", "family", "n", "verdict", "evidence", "where"):
        assert (tracked[col].str.strip() != "").all(), col


def test_verdicts_are_from_the_allowed_set(tracked):
    assert set(tracked["verdict"]) <= set(cl.VERDICTS)
    assert set(st.VERDICT_WORDS) | {st.NOT_TESTABLE} <= set(cl.VERDICTS)
    for key, i in FAMILY_ROWS.items():
        assert tracked.loc[i, "verdict"] in st.VERDICT_WORDS, key


def test_family_rows_name_declared_families_of_at_least_50_pairs(tracked):
    names = {f.name: f for f in fm.FAMILIES}
    for key, i in FAMILY_ROWS.items():
        fams = tracked.loc[i, "family"].split(", ")
        assert fams == list(cl.FAMILY_ROWS[key]["families"])
        assert int(tracked.loc[i, "n"]) == sum(names[f].size for f in fams) >= 50
        assert re.search(r"[-+]\d+\.\d % \[-?\d+\.\d, -?\d+\.\d\]", tracked.loc[i, "effect"])


def test_every_family_row_rests_on_at_least_50_pairs_and_shows_its_effect(tracked):
    for key, i in {**FAMILY_ROWS, **REJECTION_ROWS}.items():
        assert int(tracked.loc[i, "n"]) >= 50, key
        assert tracked.loc[i, "effect"].strip(), key
    for key in ("rejection_periodic", "rejection_steps"):
        n = int(tracked.loc[REJECTION_ROWS[key], "n"])
        assert f"n = {n})" in tracked.loc[REJECTION_ROWS[key], "evidence"], key
    assert int(tracked.loc[REJECTION_ROWS["rejection_strong"], "n"]) == (
        len(cl._STRONG_SPEEDS) * len(cl._STRONG_DIRECTIONS) * len(cl._ZETAS))


def test_no_fixed_result_words(tracked):
    # words that once stated a result whatever the numbers were
    for phrase in ("(a tie)", "(VFILOS better)", "integral action is the more robust",
                   "indistinguishable when both are tuned", "does not converge"):
        assert not tracked["evidence"].str.contains(phrase, regex=False).any(), phrase


def _outputs(notebook, sections):
    """The text outputs of the code cells of ``notebook`` under the headings '## N.' of
    ``sections`` (all cells if empty)."""
    cur, out = None, []
    for c in json.loads((ROOT / notebook).read_text())["cells"]:
        src = "".join(c["source"])
        if c["cell_type"] == "markdown":
            m = re.match(r"## (\d+)\.", src)
            cur = int(m.group(1)) if m else (None if src.startswith("## ") else cur)
            continue
        if sections and cur not in sections:
            continue
        for o in c.get("outputs", []):
            out.append("".join(o.get("text", "")) + "".join(o.get("data", {}).get("text/plain", "")))
    return "\n".join(out)


def _cited(where):
    for part in where.split(";"):
        m = re.search(r"notebooks/\S+?\.ipynb", part)
        if m:
            yield m.group(0), {int(s) for s in re.findall(r"'(\d+)\.", part)}


def test_every_number_of_a_row_is_printed_by_the_sections_it_cites(tracked):
    for r in tracked.itertuples(index=False):
        text = "\n".join(_outputs(nb, secs) for nb, secs in _cited(r.where))
        missing = sorted(set(NUMBER.findall(r.evidence)) - set(NUMBER.findall(text)))
        assert not missing, f"{r.claim}: {missing} are not printed by {r.where}"


def test_where_cites_tracked_notebooks(tracked):
    for where in tracked["where"]:
        assert "notebooks/" in where
        for word in where.replace(";", " ").replace(",", " ").split():
            if word.startswith(("notebooks/", "figures/")):
                assert (ROOT / word).is_file(), word


def test_readme_block_is_the_rendered_csv(tracked):
    text = README.read_text()
    assert text.count(cl.START) == 1 and text.count(cl.END) == 1
    block = text[text.index(cl.START):text.index(cl.END) + len(cl.END)]
    assert block == cl.render_markdown(tracked), (
        "README's claims block is stale: run python -m usvlos.paper.claims --readme README.md "
        "--from-csv data/results/claims.csv")
    assert cl.HEADING in text[:text.index(cl.START)]


def _effects(effect):
    """``{peer or '': (median, lo, hi)}`` in % from the effect column."""
    out = {}
    for part in effect.split("; "):
        name, _, rest = part.rpartition(": ")
        m = re.match(r"([-+]\d+\.\d) % \[(-?\d+\.\d), (-?\d+\.\d)\]", rest)
        out[name] = tuple(float(x) for x in m.groups())
    return out


def test_family_rows_recomputed_at_reduced_size_agree_with_the_table(tracked):
    # every 4th scenario of each family: the median of each peer's paired differences lies
    # within the full table's interval widened by 5 percentage points, and the verdict is
    # one of the family words
    for key, i in FAMILY_ROWS.items():
        full = _effects(tracked.loc[i, "effect"])
        comps = cl.family_comparisons(key, subsample=4)
        for peer, c in comps.items():
            med, lo, hi = full[cl._LABEL[peer] if len(comps) > 1 else ""]
            assert lo - 5.0 <= 100 * c["overall"].median <= hi + 5.0, (key, peer)
            assert c["n_failed"] == 0
        row = getattr(cl, key)(subsample=4)
        assert row["verdict"] in st.VERDICT_WORDS


@pytest.mark.parametrize("name", ["stability_constant_nominal", "stability_constant_otter",
                                  "stability_time_varying", "equilibrium", "tracking_straight",
                                  "tracking_curved", "rejection_periodic", "rejection_steps",
                                  "rejection_strong"])
def test_single_setup_and_rejection_rows_recomputed_equal_the_table(tracked, name):
    # the same words, and the same numbers to 2 % (or 1e-6 absolute: the last digits of the
    # tiny residuals follow the CPU's floating point, as the figures' bytes do)
    row = getattr(cl, name)()
    got = tracked.set_index("claim").loc[row["claim"]]
    for col in ("verdict", "where", "family", "n"):
        assert row[col] == got[col], col
    num = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
    assert num.sub("#", row["evidence"]) == num.sub("#", got["evidence"])
    for x, y in zip(num.findall(row["evidence"]), num.findall(got["evidence"])):
        assert float(x) == pytest.approx(float(y), rel=0.02, abs=1e-6), (x, y)


def _summary(median, half=0.005, n=60):
    return st.PairedSummary(n=n, median=median, p05=median - 0.05, p95=median + 0.05,
                            share_better=float(median < -0.01), share_worse=float(median > 0.01),
                            ci_low=median - half, ci_high=median + half)


def _comparison(medians):
    groups = {k: _summary(m) for k, m in medians.items()}
    return dict(overall=_summary(sorted(medians.values())[len(medians) // 2]),
                by_family={"circles": _summary(min(medians.values()))}, by_group=groups,
                n_failed=0)


def test_a_changed_number_changes_the_evidence_and_the_verdict():
    base = _comparison({"R = 5 m": -0.04, "R = 40 m": -0.03})
    row = cl._family_row("c", {"tlos": base}, "Assumed.", ("circles",), 1)
    assert row["verdict"] == "holds" and "better in R = 5 m (-4.0 %), R = 40 m (-3.0 %)" in row[
        "evidence"]
    moved = _comparison({"R = 5 m": -0.04, "R = 40 m": +0.03})
    row2 = cl._family_row("c", {"tlos": moved}, "Assumed.", ("circles",), 1)
    assert row2["verdict"] == "depends on the regime"
    assert "worse in R = 40 m (+3.0 %)" in row2["evidence"] and row2["evidence"] != row["evidence"]
    tie = _comparison({"R = 5 m": 0.002, "R = 40 m": -0.001})
    assert cl._family_row("c", {"tlos": tie}, "", ("circles",), 1)["verdict"] == "tie"


def test_rejection_rows_follow_their_paired_numbers():
    # synthetic paired tables: VFALOS 10 % better on one sub-family and 10 % worse on
    # another depends on the regime; worse on one and equal on the other is refuted
    tab = pd.DataFrame({"rms_A": [0.9] * 30 + [1.1] * 30, "rms_I": [1.0] * 60})
    groups = ["a"] * 30 + ["b"] * 30
    overall, subs = cl._paired_rejection(tab, groups)
    row = cl._rejection_row("c", "Family", overall, subs, "nb", "f")
    assert row["verdict"] == "depends on the regime" and row["n"] == "60"
    assert "better in a (-10.0 %); worse in b (+10.0 %)" in row["evidence"].lower()
    tab2 = tab.assign(rms_A=[1.0] * 30 + [1.1] * 30)
    row2 = cl._rejection_row("c", "Family", *cl._paired_rejection(tab2, groups), "nb", "f")
    assert row2["verdict"] == "refuted" and row2["evidence"] != row["evidence"]
    assert row2["effect"] == cl._paired_rejection(tab2, groups)[0].short()


def test_render_markdown_escapes_pipes_and_checks_verdicts():
    t = pd.DataFrame([dict(claim="c", family="f", n="1", effect="", verdict="refuted",
                           evidence="max |y_e| 1.0 m", where="w")])
    md = cl.render_markdown(t).splitlines()
    assert md[0] == cl.START and md[-1] == cl.END
    assert md[3] == "| c | f | 1 |  | **refuted** | max \\|y_e\\| 1.0 m | w |"
    with pytest.raises(ValueError, match="verdicts \\['maybe'\\]"):
        cl.render_markdown(t.assign(verdict="maybe"))
    with pytest.raises(ValueError, match="lacks the columns \\['where'\\]"):
        cl.render_markdown(t.drop(columns="where"))


def test_replace_block_touches_only_the_block():
    old = "intro\n" + cl.START + "\nold\n" + cl.END + "\noutro\n"
    new = cl.replace_block(old, cl.START + "\nnew\n" + cl.END)
    assert new == "intro\n" + cl.START + "\nnew\n" + cl.END + "\noutro\n"
    appended = cl.replace_block("intro\n", "B")
    assert appended == "intro\n\n" + cl.HEADING + "\n\nB\n"
    with pytest.raises(ValueError, match="once each"):
        cl.replace_block(cl.END + "\n" + cl.START, "B")
    with pytest.raises(ValueError, match="found 2 and 1"):
        cl.replace_block(cl.START + cl.START + cl.END, "B")


def test_main_rewrites_readme_block_from_csv(tmp_path, tracked):
    readme = tmp_path / "README.md"
    readme.write_text("# title\n\nbody\n")
    out = tmp_path / "claims.csv"
    assert cl.main(["--readme", str(readme), "--from-csv", str(CSV), "--csv", str(out)]) == 0
    text = readme.read_text()
    assert text.startswith("# title\n\nbody\n\n" + cl.HEADING + "\n\n" + cl.START)
    pd.testing.assert_frame_equal(pd.read_csv(out, dtype=str, keep_default_na=False), tracked)
    before = text.replace(cl.START, "X" + cl.START)       # a second run changes only the block
    readme.write_text(before)
    cl.main(["--readme", str(readme), "--from-csv", str(CSV)])
    assert readme.read_text() == before


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="subsample=0 must be a positive integer"):
        cl.claims_table(subsample=0)
    with pytest.raises(ValueError, match="key='x' is not a family row"):
        cl.family_comparisons("x")


def test_family_figure_draws_one_log_panel_per_comparison():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    diffs = cl.family_differences(("uturn", "curves"), "tlos", subsample=5)
    fig = cl.family_figure({"a": diffs, "b": diffs.assign(diff_pct=0.5 * diffs["diff_pct"])})
    try:
        assert len(fig.axes) == 2 and all(ax.get_yscale() == "log" for ax in fig.axes)
        assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["uturn", "curves"]
    finally:
        plt.close(fig)
