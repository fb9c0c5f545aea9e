"""The claims table: the tracked CSV, its verdicts, and the README block rendered from it.

``data/results/claims.csv`` is written by ``notebooks/09_claims.ipynb`` (which asserts that
the computed table equals it); the README block between the claims markers must be
``render_markdown`` of that CSV, so a README left stale after the table changes fails here.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from usvlos.paper import claims as cl

ROOT = Path(__file__).resolve().parents[1]
CSV = ROOT / "data" / "results" / "claims.csv"
README = ROOT / "README.md"


@pytest.fixture(scope="module")
def tracked():
    return pd.read_csv(CSV, dtype=str, keep_default_na=False)


def test_csv_has_exactly_the_four_columns(tracked):
    assert list(tracked.columns) == ["claim", "verdict", "evidence", "where"]
    assert list(cl.COLUMNS) == ["claim", "verdict", "evidence", "where"]


def test_one_row_per_claim_function_no_blanks(tracked):
    assert len(tracked) == len(cl.CLAIMS) == 14
    assert tracked["claim"].is_unique
    for col in cl.COLUMNS:
        assert (tracked[col].str.strip() != "").all(), col


def test_verdicts_are_from_the_allowed_set(tracked):
    assert set(cl.VERDICTS) == {"holds", "holds under stated assumptions", "refuted",
                                "not testable here"}
    assert set(tracked["verdict"]) <= set(cl.VERDICTS)
    # every verdict but "holds" is used: the table is not one-sided
    assert {"holds under stated assumptions", "refuted", "not testable here"} <= set(tracked["verdict"])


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


def test_render_markdown_escapes_pipes_and_checks_verdicts():
    t = pd.DataFrame([dict(claim="c", verdict="refuted", evidence="max |y_e| 1.0 m", where="w")])
    md = cl.render_markdown(t).splitlines()
    assert md[0] == cl.START and md[-1] == cl.END
    assert md[3] == "| c | **refuted** | max \\|y_e\\| 1.0 m | w |"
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
