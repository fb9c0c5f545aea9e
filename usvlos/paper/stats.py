"""Paired statistics of a comparison of two laws over a family of scenarios.

A claim "law A is better than law B" is judged on *paired* runs: the same scenario (path,
speed, current, seed) run with both laws. For a metric where lower is better (an RMS
cross-track error, say) the per-scenario effect is the relative difference

    d_i = (a_i - b_i) / b_i,

negative where the candidate ``a`` (VFALOS in the claims) is better than the peer ``b``.
Following the practice of rliable (Agarwal et al. 2021, "Deep reinforcement learning at the
edge of the statistical precipice", NeurIPS), a family is summarised by its whole
distribution (median, 5-95 % range, the shares better and worse by more than the tie band)
and an interval estimate of the median by a *stratified* bootstrap: each resample draws,
with replacement, as many scenarios from each stratum (a sub-family) as it holds, so every
sub-family keeps its weight. The bootstrap here is a plain seeded numpy percentile bootstrap
of the median (:func:`paired_summary`); ``scipy.stats.bootstrap`` would give the same kind
of interval but has no strata and is slower on these sizes.

:func:`verdict` turns the summaries of a claim's sub-families into one of the words of
:data:`VERDICT_WORDS` and a sentence naming where the sign changes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = [
    "VERDICT_WORDS", "NOT_TESTABLE", "relative_difference", "PairedSummary", "paired_summary",
    "paired_by", "classify", "word_of", "verdict", "summary_table",
]

#: the verdict words of a family row (:func:`word_of`): better in every sub-family; worse in
#: one or more and better in none; within the tie band in every one; better in one or more but
#: not in all; no sub-family significant while not all of them are ties
VERDICT_WORDS = ("holds", "refuted", "tie", "depends on the regime", "inconclusive")
#: the word for a claim that cannot be tested with the means of this package
NOT_TESTABLE = "not testable here"


def _as_array(name, x):
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array of numbers, got shape "
                         f"{arr.shape}")
    return arr


def relative_difference(a, b):
    """Per-scenario relative difference ``(a - b) / b`` of a lower-is-better metric.

    Parameters
    ----------
    a : array_like
        The candidate's metric per scenario (VFALOS in the claims).
    b : array_like
        The peer's metric on the same scenarios, in the same order; positive.

    Returns
    -------
    ndarray
        Negative where the candidate is better.

    Raises
    ------
    ValueError
        If the shapes differ, a value is not finite, or a value of ``b`` is not positive.

    Examples
    --------
    >>> relative_difference([0.9, 1.1], [1.0, 1.0]).round(3).tolist()
    [-0.1, 0.1]
    """
    a, b = _as_array("a", a), _as_array("b", b)
    if a.shape != b.shape:
        raise ValueError(f"a and b must have the same shape (paired runs), got {a.shape} and "
                         f"{b.shape}")
    for name, x in (("a", a), ("b", b)):
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise ValueError(f"{name}[{bad[0]}] = {x[bad[0]]} is not finite; a failed run must "
                             f"be judged before the statistics, not dropped here")
    bad = np.flatnonzero(b <= 0.0)
    if bad.size:
        raise ValueError(f"b[{bad[0]}] = {b[bad[0]]} must be > 0 (the peer's metric divides)")
    return (a - b) / b


@dataclass(frozen=True)
class PairedSummary:
    """The distribution of the paired relative differences of one family (fractions, not %).

    Attributes
    ----------
    n : int
        Number of paired scenarios.
    median, p05, p95 : float
        Median and 5th / 95th percentiles of ``(a - b) / b``.
    share_better, share_worse : float
        Share of scenarios where the candidate is better (``d < -tie``) or worse
        (``d > tie``) by more than the tie band.
    ci_low, ci_high : float
        The bootstrap confidence interval of the median.
    confidence : float
        Its level.
    tie : float
        The tie band (0.01: 1 %).
    n_strata : int
        Number of strata the bootstrap kept apart.
    n_boot : int
        Number of bootstrap resamples.
    seed : int
        The bootstrap's seed.

    Examples
    --------
    >>> s = paired_summary([0.95, 0.97, 0.92, 0.94], [1.0, 1.0, 1.0, 1.0], n_boot=200)
    >>> s.text()
    'median -5.5 % [-8.0, -3.0] (5-95 %: -7.7 to -3.3 %; better in 100 %, worse in 0 %; n = 4)'
    """

    n: int
    median: float
    p05: float
    p95: float
    share_better: float
    share_worse: float
    ci_low: float
    ci_high: float
    confidence: float = 0.95
    tie: float = 0.01
    n_strata: int = 1
    n_boot: int = 2000
    seed: int = 0

    def __post_init__(self):
        if int(self.n) != self.n or self.n < 1:
            raise ValueError(f"n={self.n!r} must be a positive integer")
        for name in ("median", "p05", "p95", "ci_low", "ci_high"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name}={getattr(self, name)!r} must be finite")
        for name in ("share_better", "share_worse"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name}={getattr(self, name)!r} must lie in [0, 1]")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence={self.confidence!r} must lie in (0, 1)")
        if not 0.0 <= self.tie < 1.0:
            raise ValueError(f"tie={self.tie!r} must lie in [0, 1)")
        if not self.ci_low <= self.ci_high:
            raise ValueError(f"ci_low={self.ci_low!r} must not exceed ci_high={self.ci_high!r}")

    def text(self, decimals=1):
        """The summary as the evidence states it, in per cent with ``decimals`` decimals."""
        f = f"{{:+.{decimals}f}}"
        g = f"{{:.{decimals}f}}"
        med = f.format(100 * self.median)
        return (f"median {med} % [{g.format(100 * self.ci_low)}, {g.format(100 * self.ci_high)}]"
                f" (5-95 %: {g.format(100 * self.p05)} to {g.format(100 * self.p95)} %; better "
                f"in {100 * self.share_better:.0f} %, worse in {100 * self.share_worse:.0f} %; "
                f"n = {self.n})")

    def short(self, decimals=1):
        """Median and interval only: ``-4.5 % [-6.0, -3.0]``."""
        return (f"{100 * self.median:+.{decimals}f} % [{100 * self.ci_low:.{decimals}f}, "
                f"{100 * self.ci_high:.{decimals}f}]")


def _check_bootstrap(n_boot, confidence, seed, tie):
    if int(n_boot) != n_boot or n_boot < 100:
        raise ValueError(f"n_boot={n_boot!r} must be an integer >= 100")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence={confidence!r} must lie in (0, 1)")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed={seed!r} must be a non-negative integer")
    if not 0.0 <= tie < 1.0:
        raise ValueError(f"tie={tie!r} must lie in [0, 1) (a fraction: 0.01 is 1 %)")


def _strata_codes(strata, n):
    if strata is None:
        return np.zeros(n, dtype=int), 1
    labels = np.asarray(strata)
    if labels.shape != (n,):
        raise ValueError(f"strata must hold one label per scenario ({n}), got shape "
                         f"{labels.shape}")
    _, codes = np.unique(labels, return_inverse=True)
    return codes.ravel(), int(codes.max()) + 1


def paired_summary(a, b, strata=None, n_boot=2000, confidence=0.95, seed=0, tie=0.01):
    """Summarise the paired relative differences of a family of scenarios.

    Parameters
    ----------
    a, b : array_like
        Lower-is-better metric of the candidate and of the peer, one value per scenario.
    strata : array_like, optional
        A label per scenario (its sub-family); the bootstrap resamples within each label.
    n_boot : int
        Number of bootstrap resamples (>= 100).
    confidence : float
        Level of the percentile interval of the median.
    seed : int
        Seed of the bootstrap's ``numpy.random.Generator``.
    tie : float
        The tie band as a fraction (0.01 = 1 %) for the shares better / worse.

    Returns
    -------
    PairedSummary

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> b = rng.uniform(0.2, 0.4, 60)
    >>> s = paired_summary(b * 0.9, b, strata=np.repeat(["x", "y"], 30))
    >>> print(f"{s.median:.3f} {s.ci_low:.3f} {s.ci_high:.3f} {s.n_strata}")
    -0.100 -0.100 -0.100 2
    """
    _check_bootstrap(n_boot, confidence, seed, tie)
    d = relative_difference(a, b)
    codes, n_strata = _strata_codes(strata, d.size)
    rng = np.random.default_rng(seed)
    parts = []
    for k in range(n_strata):
        dk = d[codes == k]
        parts.append(dk[rng.integers(0, dk.size, size=(int(n_boot), dk.size))])
    boot = np.median(np.concatenate(parts, axis=1), axis=1)
    alpha = 0.5 * (1.0 - confidence)
    lo, hi = np.quantile(boot, [alpha, 1.0 - alpha])
    return PairedSummary(
        n=int(d.size), median=float(np.median(d)), p05=float(np.percentile(d, 5)),
        p95=float(np.percentile(d, 95)), share_better=float(np.mean(d < -tie)),
        share_worse=float(np.mean(d > tie)), ci_low=float(lo), ci_high=float(hi),
        confidence=float(confidence), tie=float(tie), n_strata=n_strata, n_boot=int(n_boot),
        seed=int(seed))


def paired_by(a, b, groups, strata=None, **kwargs):
    """:func:`paired_summary` per group label, in the order the labels first appear.

    Parameters
    ----------
    a, b : array_like
        As for :func:`paired_summary`.
    groups : array_like
        The sub-family label of each scenario.
    strata : array_like, optional
        Strata within each group (e.g. the seed or the path).
    **kwargs
        Passed to :func:`paired_summary` (``n_boot``, ``confidence``, ``seed``, ``tie``).

    Returns
    -------
    dict
        ``{label: PairedSummary}``.

    Examples
    --------
    >>> out = paired_by([0.9, 0.9, 1.1, 1.1], [1.0] * 4, ["R5", "R5", "R40", "R40"], n_boot=100)
    >>> {k: round(v.median, 2) for k, v in out.items()}
    {'R5': -0.1, 'R40': 0.1}
    """
    a, b = _as_array("a", a), _as_array("b", b)
    labels = np.asarray(groups)
    if labels.shape != a.shape:
        raise ValueError(f"groups must hold one label per scenario ({a.size}), got shape "
                         f"{labels.shape}")
    st = None if strata is None else np.asarray(strata)
    if st is not None and st.shape != a.shape:
        raise ValueError(f"strata must hold one label per scenario ({a.size}), got shape "
                         f"{st.shape}")
    out = {}
    for g in dict.fromkeys(labels.tolist()):
        m = labels == g
        out[str(g)] = paired_summary(a[m], b[m], None if st is None else st[m], **kwargs)
    return out


def classify(summary, tie=0.01):
    """One sub-family's finding: ``"better"``, ``"worse"``, ``"tie"`` or ``"unclear"``.

    Better: the median below ``-tie`` and the whole interval below 0; worse, the mirror; a
    tie: the whole interval inside ``[-tie, tie]``; otherwise unclear (the interval reaches
    past the band but does not exclude 0).

    Examples
    --------
    >>> s = PairedSummary(n=50, median=-0.03, p05=-0.05, p95=0.0, share_better=0.9,
    ...                   share_worse=0.0, ci_low=-0.035, ci_high=-0.025)
    >>> classify(s), classify(s, tie=0.05)
    ('better', 'tie')
    """
    if not 0.0 <= tie < 1.0:
        raise ValueError(f"tie={tie!r} must lie in [0, 1) (a fraction: 0.01 is 1 %)")
    if summary.median < -tie and summary.ci_high < 0.0:
        return "better"
    if summary.median > tie and summary.ci_low > 0.0:
        return "worse"
    if summary.ci_low >= -tie and summary.ci_high <= tie:
        return "tie"
    return "unclear"


def _names(findings, word, summaries):
    return ", ".join(f"{k} ({100 * summaries[k].median:+.1f} %)"
                     for k, v in findings.items() if v == word)


def word_of(findings):
    """The verdict word of ``{sub-family: finding}`` (findings of :func:`classify`).

    ``"holds"``: better in every sub-family; ``"refuted"``: worse in at least one and better
    in none (the claim says "better"; it is never true here and sometimes false; the mirror
    case "better in some, no clear difference elsewhere" is not "holds" either, see next);
    ``"depends on the regime"``: better in at least one sub-family and not in another;
    ``"tie"``: within the tie band in every one; ``"inconclusive"``: none significant, not all
    ties.

    Examples
    --------
    >>> word_of({"a": "better", "b": "tie"}), word_of({"a": "worse", "b": "tie"})
    ('depends on the regime', 'refuted')
    """
    kinds = set(findings.values())
    unknown = kinds - {"better", "worse", "tie", "unclear"}
    if unknown or not kinds:
        raise ValueError(f"findings={findings!r} must map sub-families to 'better', 'worse', "
                         "'tie' or 'unclear'")
    if kinds == {"better"}:
        return "holds"
    if "better" in kinds:
        return "depends on the regime"
    if "worse" in kinds:
        return "refuted"
    if kinds == {"tie"}:
        return "tie"
    return "inconclusive"


def verdict(summary_by_subfamily: Mapping[str, PairedSummary], tie=0.01):
    """The verdict of a family row from the summaries of its sub-families.

    Parameters
    ----------
    summary_by_subfamily : mapping of str to PairedSummary
        One summary per sub-family (a label such as ``"R = 5 m"``), candidate against peer.
    tie : float
        The tie band as a fraction.

    Returns
    -------
    word : str
        :func:`word_of` the sub-families' findings (:func:`classify`): ``"holds"`` (better
        in every sub-family), ``"refuted"`` (worse in one or more, better in none), ``"tie"``
        (within the band in every one), ``"depends on the regime"`` (better in one or more,
        not in all) or ``"inconclusive"``.
    boundary : str
        Where the sign changes: the sub-families of each finding with their medians.

    Examples
    --------
    >>> def s(m):
    ...     return PairedSummary(n=50, median=m, p05=m - 0.01, p95=m + 0.01,
    ...                          share_better=float(m < 0), share_worse=float(m > 0),
    ...                          ci_low=m - 0.002, ci_high=m + 0.002)
    >>> verdict({"R = 5 m": s(0.03), "R = 40 m": s(-0.04)})
    ('depends on the regime', 'better in R = 40 m (-4.0 %); worse in R = 5 m (+3.0 %)')
    >>> verdict({"a": s(-0.05), "b": s(-0.02)})[0]
    'holds'
    """
    if not summary_by_subfamily:
        raise ValueError("summary_by_subfamily must hold at least one sub-family")
    findings = {str(k): classify(v, tie) for k, v in summary_by_subfamily.items()}
    sums = {str(k): v for k, v in summary_by_subfamily.items()}
    kinds = set(findings.values())
    phrases = {"better": "better in", "worse": "worse in", "tie": "within +/-"
               f"{100 * tie:.0f} % in", "unclear": "no clear sign in"}
    parts = [f"{phrases[w]} {_names(findings, w, sums)}"
             for w in ("better", "worse", "tie", "unclear") if w in kinds]
    return word_of(findings), "; ".join(parts)


def summary_table(summaries: Mapping[str, PairedSummary], decimals=1):
    """Summaries as a table in per cent, one row per label (for notebooks and reports).

    Examples
    --------
    >>> s = paired_summary([0.95, 0.97, 0.92, 0.94], [1.0] * 4, n_boot=200)
    >>> print(summary_table({"all": s}).to_string(index=False))
    subfamily  n  median %  ci_low %  ci_high %  p05 %  p95 %  better %  worse % finding
          all  4      -5.5      -8.0       -3.0   -7.7   -3.3     100.0      0.0  better
    """
    import pandas as pd
    rows = [{"subfamily": k, "n": s.n, "median %": round(100 * s.median, decimals),
             "ci_low %": round(100 * s.ci_low, decimals),
             "ci_high %": round(100 * s.ci_high, decimals),
             "p05 %": round(100 * s.p05, decimals), "p95 %": round(100 * s.p95, decimals),
             "better %": round(100 * s.share_better, 0), "worse %": round(100 * s.share_worse, 0),
             "finding": classify(s, s.tie)} for k, s in summaries.items()]
    return pd.DataFrame(rows)
