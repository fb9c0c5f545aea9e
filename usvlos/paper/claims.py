"""The paper's claims, checked: one function per claim computes its evidence and its verdict.

Each function returns one row ``{claim, family, n, effect, verdict, evidence, where}``.

- The accuracy claims are judged over the declared families of
  :mod:`usvlos.paper.families` (:data:`FAMILY_ROWS`): every scenario run with VFALOS and its
  peer, paired, with the laws tuned on the held-out training family of
  :mod:`usvlos.paper.tuning` (``data/results/tuned_heldout.csv``); ``effect`` is the median
  relative difference of the RMS cross-track error with its stratified bootstrap interval,
  and the verdict is :func:`usvlos.paper.stats.verdict` of the sub-families' findings.
- The stability, equilibrium and tracking claims are checked on the runs that show each
  mechanism, the disturbance-rejection claims on the experiments of
  :mod:`usvlos.paper.adaptation`; their words follow from the numbers too.
- The lake row reads notebook 04's tables (``lake_monte_carlo.csv``, ``turn_feedforward.csv``).

``evidence`` states the numbers (fixed decimals); ``where`` names the notebook sections that
print them. :func:`claims_table` collects the rows in a fixed order (``subsample=k`` keeps
every k-th scenario of each family, for tests), :func:`render_markdown` renders them for the
README, and ``python -m usvlos.paper.claims --readme README.md --csv PATH`` rewrites the
README block between the marker lines :data:`START` and :data:`END` and writes the CSV.
``claims_table()`` takes about 1 to 1.5 minutes on the 2-core machine once numba has compiled.
"""

from __future__ import annotations

import argparse
import functools
import inspect
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from usvlos import lyapunov as _ly
from usvlos import paths as _paths
from usvlos.environment import Current
from usvlos.guidance import VFALOS, vf_offset
from usvlos.paper import stats as _st
from usvlos.scenario_files import load_scenario
from usvlos.simulate import simulate
from usvlos.vessels import Kinematic, Otter

__all__ = [
    "VERDICTS", "COLUMNS", "START", "END", "HEADING", "RESULTS",
    "stability_constant_nominal", "stability_constant_otter", "stability_time_varying",
    "equilibrium", "tracking_straight", "tracking_curved",
    "accuracy_vs_tlos", "accuracy_vs_tlos_feedforward", "accuracy_vs_vfilos",
    "accuracy_straight", "FAMILY_ROWS", "family_runs", "family_comparison",
    "family_comparisons", "family_differences",
    "family_figure", "rejection_periodic", "rejection_steps", "rejection_strong",
    "lake", "CLAIMS", "claims_table", "render_markdown", "replace_block", "table_main", "main",
]

#: the allowed verdicts: those of a single setup, and the words of a family row
#: (:data:`usvlos.paper.stats.VERDICT_WORDS`: holds, refuted, tie, depends on the regime,
#: inconclusive)
VERDICTS = ("holds", "holds under stated assumptions", "refuted", "tie", "depends on the regime",
            "inconclusive", "not testable here")
#: the columns of the table and of its CSV: the family a row is judged on (or its setup),
#: its size (paired scenarios, or runs), the median effect with its interval (family rows)
COLUMNS = ("claim", "family", "n", "effect", "verdict", "evidence", "where")
#: the marker lines of the README block
START, END = "<!-- claims:start -->", "<!-- claims:end -->"
HEADING = "## The paper's claims, checked"
#: the tracked result tables of notebook 04 (relative to the repository root)
RESULTS = Path(__file__).resolve().parents[2] / "data" / "results"

_NB02 = "notebooks/02_lyapunov_analysis.ipynb"
_NB04 = "notebooks/04_law_comparison.ipynb"
_NB08 = "notebooks/08_adaptation_vs_integral.ipynb"
_NB09 = "notebooks/09_claims.ipynb"

#: the nominal system of notebook 02: the kinematic model (perfect heading) at 100 Hz
_NOMINAL = dict(dt=0.01, guidance_rate=100.0, speed=1.5)
_DELTA, _GAMMA, _K, _R_MIN = 5.0, 0.01, 0.3, 1.0


def _law():
    return VFALOS(delta=_DELTA, gamma=_GAMMA, k=_K, r_min=_R_MIN)


def _row(claim, verdict, evidence, where, family="", n="", effect=""):
    if verdict not in VERDICTS:
        raise ValueError(f"verdict={verdict!r} must be one of {VERDICTS}")
    return dict(claim=claim, family=family, n=str(n), effect=effect, verdict=verdict,
                evidence=evidence, where=where)


def _table(name, results=None):
    return pd.read_csv(Path(RESULTS if results is None else results) / name)


# ----------------------------------------------------------------------------------------
# Runs shared by several claims (cached: each is simulated once per process)

#: starts of the nominal straight-line runs (m to starboard) and their current speeds (m/s,
#: towards 30 deg)
_Y0 = (2.0, 50.0, 200.0, 2.0, 50.0, 200.0)
_CUR = (0.0, 0.0, 0.0, 0.3, 0.3, 0.3)


@functools.cache
def _nominal_line():
    return simulate(Kinematic(), _paths.Line((0.0, 0.0), (3000.0, 0.0)), _law(), duration=400.0,
                    columns=["e_v", "beta_hat", "u", "v", "y_e"],
                    current=Current(speed=np.array(_CUR), direction=math.radians(30.0)),
                    initial=dict(y=np.array(_Y0), psi=0.0), **_NOMINAL)


@functools.cache
def _nominal_circle(radius=10.0, current=0.0, start=5.0):
    """The nominal model on a clockwise circle from ``start`` m outside it (notebook 02:
    5 m outside the 10 m circle of section 3, 10 m outside the 20 m circle of section 4)."""
    circle = _paths.Circle(center=(0.0, 0.0), radius=radius, clockwise=True)
    return simulate(Kinematic(), circle, _law(), duration=400.0,
                    columns=["x", "y", "y_e", "e_v", "beta_hat", "u", "v"],
                    current=Current(speed=current, direction=math.radians(30.0)),
                    initial=dict(x=radius + start, y=0.0, psi=math.pi / 2, u=1.5), **_NOMINAL)


#: the 20 m circle in a 0.3 m/s current of notebook 02, section 4 (start 10 m outside)
_CIRCLE20 = (20.0, 0.3, 10.0)


#: the disturbance-rejection families (gains by damping ratio, notebook 08): circles on the
#: Otter (radii, m, x current speeds, m/s), rotating currents on the nominal model and the Otter
#: (periods, s, x speeds, m/s), steps of the current on the Otter (the speed after, m/s, x the
#: direction after, deg; before: 0.3 m/s towards 60 deg), each for both damping ratios
_PERIODIC_RADII = (5.0, 10.0, 20.0, 40.0)
_PERIODIC_CURRENTS = (0.2, 0.3, 0.4, 0.5, 0.6)
_ROTATING_PERIODS = (300.0, 600.0)
_ROTATING_SPEEDS = (0.3, 0.5)
_STEP_SPEEDS = (0.1, 0.3, 0.5, 0.7, 0.9)
_STEP_DIRECTIONS = (-90.0, -60.0, -30.0, 0.0, 30.0)
_ZETAS = (1.0, 0.5)


@functools.cache
def _adaptation_regimes():
    """The paired VFALOS / VFILOS tables (:func:`usvlos.paper.adaptation.compare`) of the
    circles, the rotating currents (nominal model, Otter) and the current steps; each ``case``
    names one scenario (a few seconds warm: one batch per radius, period and step direction)."""
    from usvlos.paper import adaptation as ad
    otter, kin = Otter(), Kinematic()
    circ, _ = ad.circles(otter, radii=list(_PERIODIC_RADII),
                         current_speeds=list(_PERIODIC_CURRENTS), zetas=list(_ZETAS))
    rot = {}
    for name, vessel in (("kin", kin), ("otter", otter)):
        frames = []
        for sp in _ROTATING_SPEEDS:
            tab, _ = ad.rotating_current(vessel, periods=list(_ROTATING_PERIODS), speed=sp,
                                         zetas=list(_ZETAS))
            tab["current"] = sp
            tab["case"] = [f"{sp:.1f} m/s, T = {T:.0f} s" for T in tab["period"]]
            frames.append(tab)
        rot[name] = pd.concat(frames, ignore_index=True)
    frames = []
    for d in _STEP_DIRECTIONS:
        tab, _ = ad.step_change(otter, speeds_after=list(_STEP_SPEEDS), zetas=list(_ZETAS),
                                direction_after=math.radians(d))
        tab["direction_after"] = d
        tab["case"] = [f"to {v:.1f} m/s towards {d:+.0f} deg" for v in tab["current_after"]]
        frames.append(tab)
    step = pd.concat(frames, ignore_index=True)
    return (ad.compare(circ), ad.compare(rot["kin"]), ad.compare(rot["otter"]),
            ad.compare(step))


def _small(x, floor=1e-9):
    """``x`` in the format ``1.2e-07``, or ``"1e-09"`` below ``floor`` (rounding noise, which
    would change with the platform)."""
    return f"{x:.1e}" if x >= floor else f"{floor:.0e}"


def _window(t, x, t_from, t_to=np.inf):
    m = (t >= t_from - 1e-9) & (t <= t_to + 1e-9) & np.isfinite(x)
    return x[m]


# ----------------------------------------------------------------------------------------
# Stability


def stability_constant_nominal():
    """kappa-exponential stability under a constant current, on the nominal system.

    The kinematic model with perfect heading on a straight line, six starts (2, 50 and 200 m
    off the path, without current and in 0.3 m/s towards 30 deg), the paper's V with the
    equilibrium crab angle: V must never rise (to 1e-5 V(0)), decay at twice the slow
    linearised pole, and an envelope fitted on the first half must bound the second half.

    Examples
    --------
    >>> row = stability_constant_nominal()
    >>> row["verdict"]
    'holds under stated assumptions'
    """
    tr = _ly.lyapunov_trace(_nominal_line(), beta="final", U="final")
    inc = _ly.largest_increase(tr.t, tr.V, measure="absolute")
    rise = float(np.max(inc.absolute / tr.V[:, 0]))
    slow = float(_ly.linearized_poles(1.5, _DELTA, _GAMMA)[0].real)
    rates, worst, over = [], [], []
    for i in range(tr.n_runs):
        env = _ly.fit_envelope(tr.t[i], tr.V[i])
        env_1, w = _ly.holdout_envelope(tr.t[i], tr.V[i], split=0.5)
        rates.append(env_1.rate)
        worst.append(w)
        over.append(env.overshoot)
    rates, worst, over = np.array(rates), np.array(worst), np.array(over)
    rate_err = float(np.max(np.abs(rates / (-2.0 * slow) - 1.0)))
    ok = rise <= 1e-5 and np.all(worst <= 1.0) and rate_err < 0.05 and over[2] > 1e3 * over[0]
    return _row(
        "kappa-exponential stability under a constant disturbance (nominal model)",
        "holds under stated assumptions" if ok else "refuted",
        f"Kinematic model (perfect heading), straight line, constant current 0 or 0.3 m/s, "
        f"starts 2 to 200 m off: V never rises by more than {rise:.1e} V(0); the rate fitted on "
        f"the first 200 s is {rates.min():.4f} to {rates.max():.4f} 1/s against "
        f"{-2.0 * slow:.4f} 1/s linearised (within {100 * rate_err:.1f} %), and that bound "
        f"covers the last 200 s (max V / bound {worst.max():.3f}); A / V(0) grows from "
        f"{over[0]:.2f} to {over[2]:.3g} with the start: kappa-exponential, not globally "
        f"exponential. Assumes perfect heading and a constant crab angle.",
        f"{_NB09}, section '2. The single-setup rows'; {_NB02}, section '2. V along the "
        f"nominal system' ('The kappa-exponential envelope')",
        family="nominal line, 6 starts", n=str(len(_Y0)))


@functools.cache
def _otter_square():
    square = _paths.Waypoints([(0, 0), (100, 0), (100, 100), (0, 100)], turn_radius=10.0)
    law = _law()
    return simulate(Otter(), square, law, duration=400.0, speed=1.5,
                    columns=["e_v", "beta_hat", "u", "v", "y_e"],
                    current=Current(speed=0.3, direction=math.radians(30.0)),
                    initial=dict(x=0.0, y=10.0, psi=0.0, u=1.5))


def stability_constant_otter():
    """The same claim on the Otter with its autopilot (the system the paper simulates).

    A square of 100 m legs (10 m fillets) in the constant 0.3 m/s current: the rise of V and
    of its cross-track part alone (``lyapunov.part_increases``, from at least 0.5 m^2).

    Examples
    --------
    >>> stability_constant_otter()["verdict"]
    'refuted'
    """
    tr = _ly.lyapunov_trace(_otter_square())
    rel = _ly.largest_increase(tr.t, tr.V, min_level=0.01 * tr.V[:, 0])
    parts = _ly.part_increases(tr, min_level=0.5).set_index("part")
    e_rise = float(parts.loc["e_term", "relative"])
    v_rise = float(rel.relative[0])
    refuted = v_rise > 1.0 and e_rise > 1.0
    return _row(
        "kappa-exponential stability under a constant disturbance (Otter with autopilot)",
        "refuted" if refuted else "holds under stated assumptions",
        f"Otter, square path with 10 m fillets, constant 0.3 m/s current: V (instantaneous "
        f"crab angle and ground speed) rises {v_rise:.1f}-fold from a level of at least 1 % of "
        f"V(0) = {tr.V[0, 0]:.2f} m^2; its cross-track part 1/2 e_v^2 alone (free of any choice "
        f"of beta) rises {e_rise:.2f}-fold from {parts.loc['e_term', 'level']:.2f} m^2, in the "
        f"turns (heading lag, sideslip). "
        + ("The theorem does not cover the vessel with its heading loop." if refuted else
           "V does not rise on this vessel either."),
        f"{_NB09}, section '2. The single-setup rows'; "
        f"{_NB02}, section '4. Where the assumptions break: the Otter in a current' "
        f"('The rise in two parts')", family="Otter, square path", n="1")


@functools.cache
def _rotating_nominal(period=300.0, turns=3):
    duration = turns * period
    t = np.linspace(0.0, duration + 10.0, 4097)
    cur = Current.from_table(t, np.full(t.size, 0.3), 2.0 * math.pi * t / period)
    return simulate(Kinematic(), _paths.Line((0.0, 0.0), (4000.0, 0.0)), _law(),
                    duration=duration, columns=["e_v", "beta_hat", "u", "v", "y_e"],
                    current=cur, initial=dict(y=5.0, psi=0.0), **_NOMINAL)


def stability_time_varying():
    """Stability under a time-varying disturbance: does the error converge, does V decrease?

    The nominal system on a straight line in a 0.3 m/s current whose direction turns once in
    300 s (three turns), and on a 20 m circle in a constant current (the crab angle varies at
    ``U / R``).

    Examples
    --------
    >>> stability_time_varying()["verdict"]
    'refuted'
    """
    res = _rotating_nominal()
    t, ye = res["t"][0], res["y_e"][0]
    m2 = np.max(np.abs(_window(t, ye, 300.0, 600.0)))
    m3 = np.max(np.abs(_window(t, ye, 600.0, 900.0)))
    tr = _ly.lyapunov_trace(res)
    rise = float(_ly.largest_increase(tr.t, tr.V, min_level=0.01 * tr.V[:, 0]).relative[0])
    circ = _nominal_circle(*_CIRCLE20)
    tc = circ["t"][0]
    ev = circ["e_v"][0]
    ev_tail = np.max(np.abs(_window(tc, ev, 300.0)))
    trc = _ly.lyapunov_trace(circ)
    rise_c = float(_ly.largest_increase(trc.t, trc.V, min_level=0.01 * trc.V[:, 0]).relative[0])
    converges = m3 < 1e-3 or m3 < 0.5 * m2
    return _row(
        "kappa-exponential stability under a time-varying disturbance",
        "holds" if converges and rise < 1e-5 else "refuted",
        f"Nominal model, straight line, 0.3 m/s current turning once in 300 s: max abs y_e "
        f"{m2:.4f} m over the second turn and {m3:.4f} m over the third ("
        + ("it shrinks: converging" if converges else
           f"{100 * abs(m3 / m2 - 1):.1f} % apart: bounded, not converging") +
        f"); V (with the instantaneous crab angle) rises {rise:.1f}-fold. On a 20 m circle in a "
        f"constant 0.3 m/s current (start 10 m outside): max abs e_v {ev_tail:.4f} m after "
        f"300 s, V rises {rise_c:.1f}-fold. The proof assumes a constant crab angle.",
        f"{_NB09}, section '2. The single-setup rows' (rotating current); {_NB02}, section "
        f"'4. Where the assumptions break' (nominal circle in a current)",
        family="nominal line, rotating current; nominal 20 m circle", n="2")


# ----------------------------------------------------------------------------------------
# Equilibrium and tracking


def equilibrium():
    """The equilibrium ``d = r`` of the paper's theorem, on a 10 m circle (nominal model).

    Examples
    --------
    >>> equilibrium()["verdict"]
    'refuted'
    """
    res = _nominal_circle(10.0, 0.0)
    t = res["t"][0]
    d = np.hypot(res["x"][0], res["y"][0])
    tail = _window(t, d, 300.0) - 10.0
    delta = float(vf_offset(1.0 / 10.0, _K, _R_MIN))
    off = float(np.mean(tail))
    dev = float(np.max(np.abs(tail + delta)))
    refuted = dev < 1e-4 and delta > 1e-2
    return _row(
        "equilibrium d = r (the vessel settles on the circle)",
        "refuted" if refuted else "holds",
        f"Nominal model, clockwise 10 m circle, no current: after 300 s d - r = {off:.4f} m, "
        f"against -delta(kappa) = {-delta:.4f} m (apart by {dev:.1e} m): "
        + (f"the equilibrium is d = r_v = r - delta = {10.0 - delta:.3f} m, inside the circle "
           f"(the theorem's own V contains (d - r_v)^2), not d = r." if refuted else
           "the vessel settles on the circle itself."),
        f"{_NB02}, section '3. The equilibrium is d = r_v, not d = r'; "
        f"figures/vector_field_offset.pdf", family="nominal 10 m circle", n="1")


#: the Otter's straight-line tracking family: currents (m/s) x directions (deg, 90 = across)
_TRACK_SPEEDS = tuple(round(0.1 * i, 1) for i in range(1, 11))
_TRACK_DIRS = (30.0, 60.0, 90.0, 120.0, 150.0)
#: converged: max |y_e| over 300-400 s below this, m
_TRACK_TOL = 0.01


@functools.cache
def _otter_line():
    """VFALOS (gamma = 0.015, the package's beta_max = 20 deg) on a line from 10 m off, in
    every current of :data:`_TRACK_SPEEDS` x :data:`_TRACK_DIRS`: one batch."""
    S, D = np.meshgrid(_TRACK_SPEEDS, _TRACK_DIRS, indexing="ij")
    res = simulate(Otter(), _paths.Line((0.0, 0.0), (1500.0, 0.0)),
                   VFALOS(delta=_DELTA, gamma=0.015, k=_K, r_min=_R_MIN), duration=400.0,
                   speed=1.5, columns=["y_e"],
                   current=Current(speed=S.ravel(), direction=np.radians(D.ravel())),
                   initial=dict(y=10.0, psi=0.0, u=1.5))
    t, ye = res["t"], res["y_e"]
    tail = np.nanmax(np.where(t >= 300.0 - 1e-9, np.abs(ye), np.nan), axis=1)
    return pd.DataFrame(dict(current=S.ravel(), direction=D.ravel(),
                             cross=S.ravel() * np.sin(np.radians(D.ravel())), tail=tail))


def tracking_straight():
    """Asymptotic tracking on straight paths: the nominal model, and the Otter in currents up
    to 1.0 m/s from five directions (the package's bound beta_max = 20 deg on the estimate).

    Examples
    --------
    >>> tracking_straight()["verdict"]
    'depends on the regime'
    """
    nom = _nominal_line()
    final = float(np.max(np.abs(nom["y_e"][:, -1])))
    ot = _otter_line()
    ok = ot["tail"] < _TRACK_TOL
    beta_cap = math.radians(20.0)
    c_cap = 1.5 * math.sin(beta_cap)
    if ok.all():
        word = "holds" if final < 1e-6 else "refuted"
        otter = (f"the Otter converges in all {len(ot)} currents (max abs y_e over 300-400 s "
                 f"{_small(ot['tail'].max())} m or less)")
    elif not ok.any():
        word = "refuted"
        otter = f"the Otter converges in none of the {len(ot)} currents"
    else:
        word = "depends on the regime"
        per = ok.groupby(ot["current"]).agg(["sum", "size"])
        all_ok = per.index[per["sum"] == per["size"]]
        v_ok = float(all_ok[all_ok < per.index[per["sum"] < per["size"]].min()].max())
        v_fail = float(per.index[per["sum"] < per["size"]].min())
        n_dirs = len(_TRACK_DIRS)
        worst = ot.loc[ot["tail"].idxmax()]
        fails = ", ".join(f"{v:.1f} m/s: {int(n - s)} of {n_dirs}"
                          for v, (s, n) in per.iterrows() if s < n)
        otter = (f"the Otter (start 10 m off, gamma = 0.015) converges to below "
                 f"{_TRACK_TOL:.2f} m over 300-400 s in {int(ok.sum())} of {len(ot)} currents "
                 f"(0.1-1.0 m/s towards {n_dirs} directions from 30 to 150 deg): in every "
                 f"direction up to {v_ok:.1f} m/s; from {v_fail:.1f} m/s a steady offset remains "
                 f"in some (directions that fail: {fails}; largest {worst['tail']:.3f} m at "
                 f"{worst['current']:.1f} m/s towards {worst['direction']:.0f} deg). The estimate "
                 f"is capped at beta_max = 20 deg, the crab angle a cross-current of "
                 f"{c_cap:.3f} m/s needs at 1.5 m/s through the water")
    return _row(
        "asymptotic tracking on straight paths",
        word,
        f"Straight line in a constant current: the nominal model ends (400 s) within {final:.1e} m "
        f"of the path from starts 2 to 200 m off; {otter}.",
        f"{_NB02}, section '2. V along the nominal system'; {_NB09}, section '2. The "
        f"single-setup rows'", family="nominal line; Otter line, 50 currents",
        n=str(len(_Y0) + len(ot)))


def tracking_curved():
    """Asymptotic tracking on curved paths: a circle without and with a current.

    Examples
    --------
    >>> tracking_curved()["verdict"]
    'refuted'
    """
    res = _nominal_circle(10.0, 0.0)
    ye = _window(res["t"][0], res["y_e"][0], 300.0)
    delta = float(vf_offset(1.0 / 10.0, _K, _R_MIN))
    circ = _nominal_circle(*_CIRCLE20)
    ye_c = _window(circ["t"][0], circ["y_e"][0], 300.0)
    refuted = np.min(np.abs(ye)) > 0.1 or np.max(np.abs(ye_c)) > 0.01
    return _row(
        "asymptotic tracking on curved paths",
        "refuted" if refuted else "holds",
        f"Nominal model, 10 m circle, no current: y_e settles at {np.mean(ye):.4f} m against "
        f"delta = {delta:.4f} m"
        + (" (it tracks the circle of radius r_v, not the path)" if np.min(np.abs(ye)) > 0.1
           else "") +
        "; on a 20 m circle in a constant 0.3 m/s current y_e "
        + ("keeps swinging" if np.max(np.abs(ye_c)) > 0.01 else "stays") +
        f" between {np.min(ye_c):.4f} and {np.max(ye_c):.4f} m after 300 s.",
        f"{_NB09}, section '2. The single-setup rows'; "
        f"{_NB02}, sections '3. The equilibrium is d = r_v' and '4. Where the assumptions "
        f"break'", family="nominal circles of 10 and 20 m", n="2")


# ----------------------------------------------------------------------------------------
# Accuracy over the declared families (usvlos.paper.families), laws tuned on the held-out
# training family (usvlos.paper.tuning), paired statistics (usvlos.paper.stats)

#: the laws run on every family (VFALOS and its peers)
_FAMILY_LAWS = ("los", "tlos", "vfilos", "vfalos")
#: the families of paths with turns
_TURNING = ("circles", "uturn", "lawnmowers", "curves")
_LABEL = {"los": "LOS", "tlos": "TLOS", "vfilos": "VFILOS", "vfalos": "VFALOS"}
_SECTION_FAMILIES = f"{_NB09}, section '3. Accuracy over the families'"


@functools.cache
def _family_runs(name, turn_ff=False, subsample=1):
    """One family run with the held-out tuned laws (cached per process)."""
    from usvlos.paper import families as fm
    from usvlos.paper import tuning as tu
    from usvlos.paper.comparison import configure
    laws = tu.tuned_laws(turn_ff)
    base = configure(load_scenario("uturn")[0], turn_feedforward=turn_ff)
    return fm.run_family(fm.family(name), {k: laws[k] for k in _FAMILY_LAWS}, base=base,
                         subsample=subsample)


def family_runs(families, turn_ff=False, subsample=1):
    """The paired runs of ``families`` (one row per scenario, ``rms_<law>`` per law), with
    a column ``family`` and ``stratum`` = ``"family: sub-family"``.

    Examples
    --------
    >>> df = family_runs(("uturn",), subsample=5)
    >>> print(len(df), sorted(df["stratum"].unique()))
    15 ['uturn: 1.0 m/s', 'uturn: 1.5 m/s', 'uturn: 2.0 m/s']
    """
    frames = [_family_runs(f, bool(turn_ff), int(subsample)).assign(family=f) for f in families]
    df = pd.concat(frames, ignore_index=True)
    df["stratum"] = df["family"] + ": " + df["subfamily"]
    return df


def _failed_pairs(df, peer):
    return df["failed_vfalos"] | df[f"failed_{peer}"]


def family_comparison(families, peer, turn_ff=False, subsample=1, by="stratum", seed=0):
    """VFALOS against ``peer`` over ``families``: the overall paired summary (stratified by
    sub-family), one per family and one per ``by`` group.

    Returns
    -------
    dict
        ``overall`` (PairedSummary), ``by_family`` and ``by_group`` (``{label: summary}``),
        ``n_failed`` (pairs where a run failed: not in the statistics, stated in the row).
    """
    df = family_runs(families, turn_ff, subsample)
    bad = _failed_pairs(df, peer)
    ok = df[~bad]
    a, b = ok["rms_vfalos"].to_numpy(), ok[f"rms_{peer}"].to_numpy()
    return dict(
        overall=_st.paired_summary(a, b, strata=ok["stratum"].to_numpy(), seed=seed),
        by_family=_st.paired_by(a, b, ok["family"].to_numpy(),
                                strata=ok["stratum"].to_numpy(), seed=seed),
        by_group=_st.paired_by(a, b, ok[by].to_numpy(), seed=seed),
        n_failed=int(bad.sum()))


def _family_row(claim, comps, assumption, families, subsample):
    """A family row from ``{peer: family_comparison}``: the verdict over every sub-family
    of every peer."""
    groups, effect, parts = {}, [], []
    n = 0
    for peer, c in comps.items():
        lab = _LABEL[peer]
        prefix = f"vs {lab}, " if len(comps) > 1 else ""
        groups.update({f"{prefix}{k}": v for k, v in c["by_group"].items()})
        effect.append(f"{lab}: {c['overall'].short()}" if len(comps) > 1
                      else c["overall"].short())
        fams = "; ".join(f"{k} {v.short()}" for k, v in c["by_family"].items())
        failed = (f"; {c['n_failed']} pairs with a failed run left out" if c["n_failed"]
                  else "")
        parts.append(f"VFALOS against {lab}: {c['overall'].text()}{failed}. By family: {fams}")
        n = max(n, c["overall"].n + c["n_failed"])
    word, boundary = _st.verdict(groups)
    evidence = (f"RMS y_e after the approach, per scenario (VFALOS - peer) / peer, paired; "
                f"{'; '.join(parts)}. Sub-families: {boundary}. {assumption}")
    row = _row(claim, word, evidence, _SECTION_FAMILIES)
    row.update(family=", ".join(families), n=str(n), effect="; ".join(effect))
    return row


_HELDOUT = ("Laws tuned on the held-out training family (data/results/tuned_heldout.csv); "
            "beta_max = 20 deg")


_ALL = ("lines", "circles", "uturn", "lawnmowers", "curves", "noise")

#: the family rows: their families, the peers VFALOS is paired with, the autopilot (turn
#: feed-forward or not) and the grouping of the verdict ("stratum": each sub-family of each
#: family; "family": each family)
FAMILY_ROWS = {
    "accuracy_vs_tlos": dict(families=_TURNING, peers=("tlos",), turn_ff=False, by="stratum"),
    "accuracy_vs_tlos_feedforward": dict(families=_TURNING, peers=("tlos", "los"),
                                         turn_ff=True, by="family"),
    "accuracy_vs_vfilos": dict(families=_ALL, peers=("vfilos",), turn_ff=False, by="stratum"),
    "accuracy_straight": dict(families=("lines",), peers=("tlos", "vfilos"), turn_ff=False,
                              by="stratum"),
}


def family_comparisons(key, subsample=1):
    """``{peer: family_comparison}`` of the family row ``key`` of :data:`FAMILY_ROWS`.

    Examples
    --------
    >>> c = family_comparisons("accuracy_straight", subsample=10)
    >>> sorted(c), c["tlos"]["overall"].n
    (['tlos', 'vfilos'], 10)
    """
    if key not in FAMILY_ROWS:
        raise ValueError(f"key={key!r} is not a family row; choose one of {list(FAMILY_ROWS)}")
    spec = FAMILY_ROWS[key]
    return {p: family_comparison(spec["families"], p, spec["turn_ff"], subsample, by=spec["by"])
            for p in spec["peers"]}


def accuracy_vs_tlos(subsample=1):
    """Better accuracy than TLOS on paths with turns, autopilot without turn feed-forward.

    Examples
    --------
    >>> accuracy_vs_tlos(subsample=10)["verdict"] in VERDICTS
    True
    """
    return _family_row(
        "better accuracy than TLOS on paths with turns (autopilot without turn feed-forward)",
        family_comparisons("accuracy_vs_tlos", subsample),
        f"{_HELDOUT}; an autopilot without turn feed-forward.", _TURNING, subsample)


def accuracy_vs_tlos_feedforward(subsample=1):
    """The same comparison, and against LOS, with the autopilot's turn feed-forward
    ``U kappa`` (every law retuned with it on the training family).

    Examples
    --------
    >>> accuracy_vs_tlos_feedforward(subsample=10)["verdict"] in VERDICTS
    True
    """
    return _family_row(
        "better accuracy than TLOS (and LOS) on paths with turns, with the autopilot's turn "
        "feed-forward", family_comparisons("accuracy_vs_tlos_feedforward", subsample),
        f"{_HELDOUT}; the autopilot with turn feed-forward.", _TURNING, subsample)


def accuracy_vs_vfilos(subsample=1):
    """Better accuracy than VFILOS, both tuned on the training family: every family.

    Examples
    --------
    >>> accuracy_vs_vfilos(subsample=10)["verdict"] in VERDICTS
    True
    """
    return _family_row(
        "better accuracy than VFILOS when both are tuned (lines, turns, curves, noise)",
        family_comparisons("accuracy_vs_vfilos", subsample),
        f"{_HELDOUT}; an autopilot without turn feed-forward.", _ALL, subsample)


def accuracy_straight(subsample=1):
    """Better accuracy than TLOS and VFILOS on a straight line: the ``lines`` family, split
    by where the current pushes relative to the start side.

    Examples
    --------
    >>> accuracy_straight(subsample=10)["verdict"] in VERDICTS
    True
    """
    return _family_row(
        "better accuracy than TLOS and VFILOS on a straight path",
        family_comparisons("accuracy_straight", subsample),
        f"{_HELDOUT}; on a line VFALOS is ALOS (delta(0) = 0).", ("lines",), subsample)


def family_differences(families, peer, turn_ff=False, subsample=1):
    """Per-scenario relative differences (VFALOS - peer) / peer, %, with the family and
    stratum of each scenario (the pairs with a failed run left out)."""
    df = family_runs(families, turn_ff, subsample)
    ok = df[~_failed_pairs(df, peer)]
    d = 100.0 * _st.relative_difference(ok["rms_vfalos"], ok[f"rms_{peer}"])
    return pd.DataFrame(dict(family=ok["family"].to_numpy(), stratum=ok["stratum"].to_numpy(),
                             diff_pct=d))


def _minor_label(v, _pos=None):
    """Minor log ticks labelled at 2 and 5 times a power of ten only."""
    if v <= 0:
        return ""
    lead = round(v / 10 ** math.floor(math.log10(v)))
    return f"{v:g}" if lead in (2, 5) else ""


def family_figure(panels):
    """The whole distribution of the paired differences: a box (5-95 % whiskers, the
    scenarios beyond them as dots) per family and panel, as the ratio VFALOS / peer of the
    RMS cross-track error on a log axis (a halving and a doubling equally far from 1), in the
    paper style; the band marks +/-1 %.

    Parameters
    ----------
    panels : dict
        ``{title: DataFrame of family_differences}``.

    Returns
    -------
    Figure
    """
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    from usvlos.plotting import style
    with style():
        fig, axes = plt.subplots(len(panels), 1, figsize=(3.5, 1.7 * len(panels)),
                                 squeeze=False)
        for ax, (title, df) in zip(axes[:, 0], panels.items()):
            fams = list(dict.fromkeys(df["family"]))
            data = [1.0 + df.loc[df["family"] == f, "diff_pct"].to_numpy() / 100.0
                    for f in fams]
            ax.boxplot(data, whis=(5, 95), showfliers=True, flierprops=dict(markersize=1.5))
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            span = max(np.max(d) for d in data) / min(np.min(d) for d in data)
            ax.yaxis.set_minor_formatter(FuncFormatter(
                (lambda v, _: f"{v:g}") if span < 3.0 else _minor_label))
            ax.set_xticks(range(1, len(fams) + 1), fams, rotation=20)
            ax.axhspan(0.99, 1.01, color="0.8", zorder=0)
            ax.axhline(1.0, color="0.4", lw=0.6)
            ax.set_title(title, fontsize=7)
            ax.set_ylabel("RMS VFALOS / peer")
    return fig


# ----------------------------------------------------------------------------------------
# Disturbance rejection (notebook 08)


def _paired_rejection(table, groups):
    """Paired summaries of VFALOS against VFILOS over the rows of a :func:`_adaptation_regimes`
    table: the overall one (stratified by ``groups``) and one per group label."""
    a, b, g = table["rms_A"].to_numpy(), table["rms_I"].to_numpy(), np.asarray(groups)
    return _st.paired_summary(a, b, strata=g), _st.paired_by(a, b, g)


def _rejection_row(claim, family_text, overall, subs, where, family):
    """A disturbance-rejection row from its paired summaries: the verdict over the
    sub-families, the evidence from their numbers."""
    word, boundary = _st.verdict(subs)
    parts = "; ".join(f"{k} {v.short()}" for k, v in subs.items())
    return _row(
        claim, word,
        f"{family_text}. RMS y_e per scenario (VFALOS - VFILOS) / VFILOS, paired: "
        f"{overall.text()}. Per sub-family: {parts}. {boundary[0].upper() + boundary[1:]}. Gains "
        f"by damping ratio (zeta = 1 and 0.5, notebook 08), not tuned away.",
        where, family=family, n=str(overall.n), effect=overall.short())


def _periodic_groups():
    circ, rot_k, rot_o, _ = _adaptation_regimes()
    table = pd.concat([circ, rot_k, rot_o], ignore_index=True)
    radius = circ["case"].str.extract(r"R = (\d+) m")[0].astype(float)
    groups = ([f"Otter, R = {R:.0f} m" for R in radius]
              + ["nominal, rotating current"] * len(rot_k)
              + ["Otter, rotating current"] * len(rot_o))
    return table, groups


def rejection_periodic():
    """Better disturbance rejection than VFILOS where the crab angle varies periodically:
    circles of 5 to 40 m in a current (Otter) and rotating currents (nominal model and
    Otter), gains by design (zeta = 1, 0.5), paired per scenario.

    Examples
    --------
    >>> rejection_periodic()["verdict"]
    'depends on the regime'
    """
    table, groups = _periodic_groups()
    overall, subs = _paired_rejection(table, groups)
    return _rejection_row(
        "better anti-interference than VFILOS: periodically varying disturbance",
        f"Clockwise circles of R = {', '.join(f'{r:.0f}' for r in _PERIODIC_RADII)} m on the "
        f"Otter in currents of {', '.join(f'{c:.1f}' for c in _PERIODIC_CURRENTS)} m/s; "
        f"currents of {' and '.join(f'{c:.1f}' for c in _ROTATING_SPEEDS)} m/s turning once in "
        f"{' or '.join(f'{T:.0f}' for T in _ROTATING_PERIODS)} s on a straight line (nominal "
        f"model and Otter)", overall, subs,
        f"{_NB09}, section '2. The single-setup rows'; {_NB08}, section '3. The regimes'",
        "circles 5-40 m, rotating currents")


def rejection_steps():
    """Disturbance rejection after a step of the current (Otter), both gains, paired per
    step (speed and direction after it), split by the gains.

    Examples
    --------
    >>> rejection_steps()["verdict"]
    'refuted'
    """
    step = _adaptation_regimes()[3]
    overall, subs = _paired_rejection(step, [f"zeta = {z:g}" for z in step["zeta"]])
    return _rejection_row(
        "better anti-interference than VFILOS: step change of the current",
        f"Otter on a straight line, current stepping at 200 s from 0.3 m/s towards 60 deg to "
        f"{', '.join(f'{v:.1f}' for v in _STEP_SPEEDS)} m/s towards "
        f"{', '.join(f'{d:+.0f}' for d in _STEP_DIRECTIONS)} deg, metrics after the step",
        overall, subs,
        f"{_NB09}, section '2. The single-setup rows'; {_NB08}, section '3. The regimes'",
        "current steps (Otter)")


#: the strong-current family: current speeds (m/s) x directions (deg: 90 across the path,
#: 135 across and against it), both damping ratios
_STRONG_SPEEDS = tuple(round(0.1 * i, 6) for i in range(1, 27))
_STRONG_DIRECTIONS = (90.0, 135.0)


@functools.cache
def _strong():
    from usvlos.paper import adaptation as ad
    _, limits = ad.strong_current(Otter(), speeds=_STRONG_SPEEDS,
                                  directions=[math.radians(d) for d in _STRONG_DIRECTIONS],
                                  zetas=list(_ZETAS))
    return limits


def _follow_text(v_follow, v_fail):
    if not np.isfinite(v_follow):
        return f"none (fails from {v_fail:.1f} m/s)"
    return f"{v_follow:.1f} m/s" + ("" if np.isfinite(v_fail) else " (the whole grid)")


def rejection_strong():
    """Strong currents (Otter): the largest current of the grid up to which each law keeps
    following, per damping ratio and direction (a larger one is better).

    Examples
    --------
    >>> rejection_strong()["verdict"]
    'refuted'
    """
    lim = _strong().set_index(["law", "zeta", "direction_deg"])
    findings, parts, diffs = {}, [], []
    for z in _ZETAS:
        for d in _STRONG_DIRECTIONS:
            a, i = lim.loc[("vfalos", z, d)], lim.loc[("vfilos", z, d)]
            va, vi = (float(np.nan_to_num(x["v_follow"], nan=0.0)) for x in (a, i))
            key = f"zeta = {z:g}, towards {d:.0f} deg"
            findings[key] = "better" if va > vi else "worse" if va < vi else "tie"
            diffs.append(va - vi)
            parts.append(f"{key}: VFALOS {_follow_text(a['v_follow'], a['v_fail'])}, VFILOS "
                         f"{_follow_text(i['v_follow'], i['v_fail'])}")
    word = _st.word_of(findings)
    names = {"better": "VFALOS follows stronger currents in", "worse": "VFILOS follows "
             "stronger currents in", "tie": "both follow the same in"}
    found = "; ".join(f"{names[w]} " + ", ".join(k for k, v in findings.items() if v == w)
                      for w in ("better", "worse", "tie") if w in findings.values())
    from usvlos.paper.adaptation import BETA_MAX
    n = len(_STRONG_SPEEDS) * len(_STRONG_DIRECTIONS) * len(_ZETAS)
    return _row(
        "better anti-interference than VFILOS: strong currents",
        word,
        f"Otter, constant current of {_STRONG_SPEEDS[0]:.1f} to {_STRONG_SPEEDS[-1]:.1f} m/s "
        f"(step 0.1) towards {' and '.join(f'{d:.0f}' for d in _STRONG_DIRECTIONS)} deg (the "
        f"path points to 0 deg); the largest current up to which a law keeps abs y_e < 1 m "
        f"after 300 s: {'; '.join(parts)}. {found[0].upper() + found[1:]}. Assumes the bound "
        f"beta_max = {math.degrees(BETA_MAX):.0f} deg on VFALOS' estimate (the package's "
        f"default is 20 deg, see the row on straight-path tracking).",
        f"{_NB09}, section '2. The single-setup rows'; {_NB08}, section '4. Currents close to "
        f"the strongest the Otter can take'", family="strong currents (Otter)", n=str(n),
        effect=f"VFALOS - VFILOS: {min(diffs):+.1f} to {max(diffs):+.1f} m/s")


def lake(results=None):
    """The lake experiment: no measured data here; the modelled lake is evidence of a model.

    Examples
    --------
    >>> lake()["verdict"]
    'not testable here'
    """
    mc = _table("lake_monte_carlo.csv", results)
    mc = mc[mc["metric"] == "rms_ye"].set_index("law")
    ff = _table("turn_feedforward.csv", results)
    ff = ff[ff["turn_ff"].astype(str) == "True"].set_index("law")["rms_lake"]
    return _row(
        "the lake experiment",
        "not testable here",
        f"No measured data. The modelled lake (Otter, {int(mc.loc['vfalos', 'n'])} seeds) gives "
        f"mean RMS y_e VFALOS {mc.loc['vfalos', 'mean']:.3f}, VFILOS {mc.loc['vfilos', 'mean']:.3f}, "
        f"TLOS {mc.loc['tlos', 'mean']:.3f} m without turn feed-forward and {ff['vfalos']:.3f}, "
        f"{ff['vfilos']:.3f}, {ff['tlos']:.3f} m with it: evidence about the model, not the lake.",
        f"{_NB04}, section '3. The lake: Monte Carlo over 100 seeds'; {_NB04}, section "
        f"'5. Fair baselines: the turn feed-forward'; "
        f"figures/lake_plan_view.pdf, figures/lake_monte_carlo.pdf", family="modelled lake",
        n=str(int(mc.loc['vfalos', 'n'])))


# ----------------------------------------------------------------------------------------
# The table

#: the claims in the order of the table
CLAIMS = (stability_constant_nominal, stability_constant_otter, stability_time_varying,
          equilibrium, tracking_straight, tracking_curved, accuracy_vs_tlos,
          accuracy_vs_tlos_feedforward, accuracy_vs_vfilos, accuracy_straight,
          rejection_periodic, rejection_steps, rejection_strong, lake)


def claims_table(subsample=1):
    """All claims, one row each, in the order of :data:`CLAIMS`.

    Parameters
    ----------
    subsample : int
        Keep every k-th scenario of each family (tests at reduced size; the table of the
        README and of notebook 09 uses 1, every scenario).

    Returns
    -------
    DataFrame
        Columns :data:`COLUMNS`.

    Examples
    --------
    >>> tab = claims_table(subsample=10)
    >>> print(len(tab), list(tab.columns)[:4], set(tab["verdict"]) <= set(VERDICTS))
    14 ['claim', 'family', 'n', 'effect'] True
    """
    if int(subsample) != subsample or subsample < 1:
        raise ValueError(f"subsample={subsample!r} must be a positive integer")
    rows = [f(subsample=int(subsample)) if "subsample" in inspect.signature(f).parameters
            else f() for f in CLAIMS]
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def _slug(heading):
    """The anchor of a Markdown heading, as GitHub and MyST make it: lower case, spaces to
    hyphens, other punctuation dropped (``'2. V along the nominal system'`` ->
    ``'2-v-along-the-nominal-system'``)."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower().replace(" ", "-"))


_CITED = re.compile(r"(notebooks/[\w.-]+\.ipynb)(?:, section '([^']+)')?|(figures/[\w.-]+\.(?:pdf|png))")


@functools.lru_cache(maxsize=32)
def _headings(notebook):
    """The Markdown headings of a tracked notebook (none when it is not there)."""
    import json
    f = RESULTS.parents[1] / notebook
    if not f.is_file():
        return ()
    cells = json.loads(f.read_text(encoding="utf-8"))["cells"]
    return tuple(line.lstrip("#").strip() for c in cells if c["cell_type"] == "markdown"
                 for line in "".join(c["source"]).splitlines() if line.startswith("#"))


def _anchor(notebook, section):
    """The anchor of the heading of ``notebook`` that ``section`` cites (its full text when
    the citation gives only its start)."""
    full = next((h for h in _headings(notebook) if h == section), None) or next(
        (h for h in _headings(notebook) if h.startswith(section)), section)
    return _slug(full)


def _linked(where):
    """``where`` with each notebook section and figure it names as a Markdown link (to the
    section's anchor), for the README and the documentation site."""
    def link(m):
        if m.group(3):
            return f"[{m.group(3)}]({m.group(3)})"
        target = m.group(1) + (f"#{_anchor(m.group(1), m.group(2))}" if m.group(2) else "")
        return f"[{m.group(0)}]({target})"
    return _CITED.sub(link, str(where))


def render_markdown(table, columns=COLUMNS, start=START, end=END):
    """The table as Markdown, between the marker lines ``start`` and ``end`` (default
    :data:`START` and :data:`END`), the columns ``columns`` (default :data:`COLUMNS`).

    Examples
    --------
    >>> t = pd.DataFrame([dict(claim="a", family="lines", n="98", effect="-1.0 % [-2.0, 0.0]",
    ...                        verdict="holds", evidence="x | y", where="nb")])
    >>> print(render_markdown(t))
    <!-- claims:start -->
    | claim | family | n | effect | verdict | evidence | where |
    |---|---|---|---|---|---|---|
    | a | lines | 98 | -1.0 % [-2.0, 0.0] | **holds** | x \\| y | nb |
    <!-- claims:end -->
    """
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"table lacks the columns {missing}; it needs {list(columns)}")
    bad = sorted(set(table["verdict"]) - set(VERDICTS))
    if bad:
        raise ValueError(f"verdicts {bad} are not among {VERDICTS}")
    lines = [start, "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in table.to_dict("records"):
        cells = [f"**{_cell(r[c])}**" if c == "verdict" else
                 _linked(_cell(r[c])) if c == "where" else _cell(r[c]) for c in columns]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append(end)
    return "\n".join(lines)


def replace_block(text, block, start=START, end=END, heading=HEADING):
    """``text`` with the lines from ``start`` to ``end`` (default :data:`START` to
    :data:`END`) replaced by ``block``; if the markers are absent, ``block`` is appended
    under ``heading`` (default :data:`HEADING`).

    Examples
    --------
    >>> print(replace_block("a\\n" + START + "\\nold\\n" + END + "\\nb\\n", START + "\\nnew\\n" + END))
    a
    <!-- claims:start -->
    new
    <!-- claims:end -->
    b
    <BLANKLINE>
    """
    n_start, n_end = text.count(start), text.count(end)
    if n_start == 0 and n_end == 0:
        return text.rstrip("\n") + f"\n\n{heading}\n\n{block}\n"
    if n_start != 1 or n_end != 1 or text.index(start) > text.index(end):
        raise ValueError(f"the text must hold the markers {start!r} and {end!r} once each, in "
                         f"that order (found {n_start} and {n_end})")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return head + block + tail


def table_main(argv, prog, what, compute, render, replace):
    """The command line of a README table (claims here, regimes in
    :mod:`usvlos.paper.regimes`): ``--readme`` rewrites its block, ``--csv`` writes the table,
    ``--from-csv`` renders a CSV instead of computing (``compute()``)."""
    ap = argparse.ArgumentParser(prog=prog, description=f"Compute the {what} table, write it "
                                 "as CSV and rewrite the README's block.")
    ap.add_argument("--readme", type=Path, help=f"README whose {what} block is rewritten")
    ap.add_argument("--csv", type=Path, help="where to write the table as CSV")
    ap.add_argument("--from-csv", type=Path,
                    help="render this CSV instead of computing the table")
    args = ap.parse_args(argv)
    table = (pd.read_csv(args.from_csv, dtype=str, keep_default_na=False)
             if args.from_csv else compute())
    if args.csv:
        table.to_csv(args.csv, index=False)
    if args.readme:
        args.readme.write_text(replace(args.readme.read_text(), render(table)))
    if not (args.csv or args.readme):
        print(render(table))
    return 0


def main(argv=None):
    """``python -m usvlos.paper.claims [--readme README.md] [--csv PATH] [--from-csv PATH]``."""
    return table_main(argv, "python -m usvlos.paper.claims", "claims", claims_table,
                      render_markdown, replace_block)


if __name__ == "__main__":
    raise SystemExit(main())
