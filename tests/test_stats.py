"""Paired statistics and the verdict words, on synthetic paired data with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from usvlos.paper import stats as st


def _family(effect, n=60, spread=0.005, seed=0):
    """Paired metrics whose relative difference is ``effect`` +/- ``spread`` (uniform)."""
    rng = np.random.default_rng(seed)
    b = rng.uniform(0.1, 1.0, n)
    return b * (1.0 + effect + rng.uniform(-spread, spread, n)), b


def test_relative_difference_sign_and_errors():
    d = st.relative_difference([0.8, 1.5], [1.0, 1.0])
    np.testing.assert_allclose(d, [-0.2, 0.5], atol=1e-15)
    with pytest.raises(ValueError, match="same shape"):
        st.relative_difference([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match=r"b\[1\] = 0.0 must be > 0"):
        st.relative_difference([1.0, 1.0], [1.0, 0.0])
    with pytest.raises(ValueError, match=r"a\[0\] = nan is not finite"):
        st.relative_difference([np.nan], [1.0])


def test_summary_matches_the_distribution():
    a, b = _family(-0.05, n=200, spread=0.02)
    s = st.paired_summary(a, b, seed=3)
    d = (a - b) / b
    assert s.n == 200
    assert s.median == pytest.approx(np.median(d), abs=1e-15)
    assert s.p05 == pytest.approx(np.percentile(d, 5), abs=1e-15)
    assert s.share_better == 1.0 and s.share_worse == 0.0
    # the interval holds the median and is narrow: the effect's spread is 2 %, n = 200
    assert s.ci_low <= s.median <= s.ci_high
    assert s.ci_high - s.ci_low < 0.01
    # seeded: the same seed gives the same interval, another seed a (slightly) different one
    assert st.paired_summary(a, b, seed=3) == s
    assert st.paired_summary(a, b, seed=4).ci_low != s.ci_low


def test_stratified_bootstrap_keeps_each_stratum_weight():
    # two strata of 30 at -10 % and +10 %: a stratified resample always holds 30 of each,
    # so every bootstrap median lies between the two (exactly 0 up to the noise), while an
    # unstratified resample can draw 40 of one and move the median to +/-10 %
    a1, b1 = _family(-0.10, n=30, spread=0.001, seed=1)
    a2, b2 = _family(+0.10, n=30, spread=0.001, seed=2)
    a, b = np.r_[a1, a2], np.r_[b1, b2]
    labels = np.repeat(["minus", "plus"], 30)
    strat = st.paired_summary(a, b, strata=labels, n_boot=500)
    plain = st.paired_summary(a, b, n_boot=500)
    assert strat.n_strata == 2 and plain.n_strata == 1
    assert strat.ci_high - strat.ci_low <= 0.2 + 1e-9
    assert plain.ci_low < -0.09 and plain.ci_high > 0.09


@pytest.mark.parametrize("effects, word", [
    ((-0.05, -0.03), "holds"),
    ((0.04, 0.06), "refuted"),
    ((0.001, -0.002), "tie"),
    ((-0.05, 0.04), "depends on the regime"),
    ((-0.05, 0.0), "depends on the regime"),
    ((0.05, 0.0), "refuted"),
])
def test_verdict_words(effects, word):
    sums = {f"R = {5 * (i + 1)} m": st.paired_summary(*_family(e, seed=i))
            for i, e in enumerate(effects)}
    got, text = st.verdict(sums)
    assert got == word
    for name in sums:
        assert name in text


def test_inconclusive_when_noise_swamps_the_band():
    # a median near 0 with a 40 % spread on 60 scenarios: the interval reaches past +/-1 %
    s = st.paired_summary(*_family(0.0, spread=0.4, seed=5))
    assert st.classify(s) == "unclear"
    assert st.verdict({"all": s})[0] == "inconclusive"


def test_depends_names_the_boundary_with_its_numbers():
    sums = {"R = 5 m": st.paired_summary(*_family(0.03, spread=1e-4, seed=1)),
            "R = 40 m": st.paired_summary(*_family(-0.04, spread=1e-4, seed=2))}
    word, text = st.verdict(sums)
    assert word == "depends on the regime"
    assert text.startswith("better in R = 40 m (-4.0 %); worse in R = 5 m (+3.0 %)")


def test_changed_number_changes_the_text():
    a, b = _family(-0.04, spread=1e-4, seed=0)
    s1 = st.paired_summary(a, b)
    s2 = st.paired_summary(a * 1.02, b)           # the candidate 2 % worse everywhere
    assert s1.text() != s2.text()
    assert s1.text().startswith("median -4.0 %") and s2.text().startswith("median -2.1 %"), s2.text()
    assert st.verdict({"x": s1})[1] != st.verdict({"x": s2})[1]


def test_bad_arguments_name_the_parameter():
    a, b = _family(0.0)
    with pytest.raises(ValueError, match="n_boot=10 must be an integer >= 100"):
        st.paired_summary(a, b, n_boot=10)
    with pytest.raises(ValueError, match="confidence=1.5"):
        st.paired_summary(a, b, confidence=1.5)
    with pytest.raises(ValueError, match="tie=1.0"):
        st.paired_summary(a, b, tie=1.0)
    with pytest.raises(ValueError, match="strata must hold one label per scenario"):
        st.paired_summary(a, b, strata=["x"])
    with pytest.raises(ValueError, match="at least one sub-family"):
        st.verdict({})
    with pytest.raises(ValueError, match="share_better=1.5"):
        st.PairedSummary(n=1, median=0.0, p05=0.0, p95=0.0, share_better=1.5, share_worse=0.0,
                         ci_low=0.0, ci_high=0.0)
