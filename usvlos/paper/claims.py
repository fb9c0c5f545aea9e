"""The paper's claims, checked: one function per claim computes its evidence and its verdict.

Each function returns one row ``{claim, verdict, evidence, where}``: ``verdict`` is one of
:data:`VERDICTS`, decided from the numbers the function computes (small runs of
:func:`usvlos.simulate` and of the experiments of :mod:`usvlos.paper.adaptation`, or the
tracked result tables of notebook 04 in ``data/results/`` where the evidence is that
notebook's tuned comparison); ``evidence`` states the numbers (fixed decimals); ``where``
names the notebook section (and figure) that shows them at length.

:func:`claims_table` collects the rows in a fixed order, :func:`render_markdown` renders
them for the README, and ``python -m usvlos.paper.claims --readme README.md --csv PATH``
rewrites the README block between the marker lines :data:`START` and :data:`END` and writes
the CSV. ``claims_table()`` takes about 5 s (about 25 s when numba compiles the kernels first).
"""

from __future__ import annotations

import argparse
import functools
import math
from pathlib import Path

import numpy as np
import pandas as pd

from usvlos import lyapunov as _ly
from usvlos import paths as _paths
from usvlos.environment import Current
from usvlos.guidance import VFALOS, make_law, vf_offset
from usvlos.scenario_files import load_scenario
from usvlos.simulate import simulate
from usvlos.vessels import Kinematic, Otter

__all__ = [
    "VERDICTS", "COLUMNS", "START", "END", "HEADING", "RESULTS",
    "stability_constant_nominal", "stability_constant_otter", "stability_time_varying",
    "equilibrium", "tracking_straight", "tracking_curved",
    "accuracy_vs_tlos", "accuracy_vs_tlos_feedforward", "accuracy_vs_vfilos",
    "accuracy_straight", "rejection_periodic", "rejection_steps", "rejection_strong",
    "lake", "CLAIMS", "claims_table", "render_markdown", "replace_block", "main",
]

#: the allowed verdicts
VERDICTS = ("holds", "holds under stated assumptions", "refuted", "not testable here")
#: the columns of the table and of its CSV
COLUMNS = ("claim", "verdict", "evidence", "where")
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


def _row(claim, verdict, evidence, where):
    if verdict not in VERDICTS:
        raise ValueError(f"verdict={verdict!r} must be one of {VERDICTS}")
    return dict(claim=claim, verdict=verdict, evidence=evidence, where=where)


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
def _nominal_circle(radius=10.0, current=0.0):
    circle = _paths.Circle(center=(0.0, 0.0), radius=radius, clockwise=True)
    return simulate(Kinematic(), circle, _law(), duration=400.0,
                    columns=["x", "y", "y_e", "e_v", "beta_hat", "u", "v"],
                    current=Current(speed=current, direction=math.radians(30.0)),
                    initial=dict(x=radius + 5.0, y=0.0, psi=math.pi / 2, u=1.5), **_NOMINAL)


@functools.cache
def _adaptation_regimes():
    from usvlos.paper import adaptation as ad
    otter, kin = Otter(), Kinematic()
    circ, _ = ad.circles(otter, radii=[10.0], current_speeds=[0.3, 0.6], zetas=[1.0, 0.5])
    rot_k, _ = ad.rotating_current(kin, periods=[300.0, 600.0], zetas=[1.0, 0.5])
    rot_o, _ = ad.rotating_current(otter, periods=[600.0], zetas=[1.0, 0.5])
    step, _ = ad.step_change(otter, speeds_after=[0.3, 0.9], zetas=[1.0, 0.5])
    return (ad.compare(circ), ad.compare(rot_k), ad.compare(rot_o), ad.compare(step))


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
        f"{_NB02}, section '2. V along the nominal system' and 'The kappa-exponential envelope'")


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
    tr = _ly.lyapunov_trace(_otter_square(), beta="final", U="final")
    rel = _ly.largest_increase(tr.t, tr.V, min_level=0.01 * tr.V[:, 0])
    parts = _ly.part_increases(tr, min_level=0.5).set_index("part")
    e_rise = float(parts.loc["e_term", "relative"])
    v_rise = float(rel.relative[0])
    refuted = v_rise > 1.0 and e_rise > 1.0
    return _row(
        "kappa-exponential stability under a constant disturbance (Otter with autopilot)",
        "refuted" if refuted else "holds under stated assumptions",
        f"Otter, square path with 10 m fillets, constant 0.3 m/s current: V rises "
        f"{v_rise:.1f}-fold from a level of at least 1 % of V(0) = {tr.V[0, 0]:.1f} m^2; its "
        f"cross-track part 1/2 e_v^2 alone (free of any choice of beta) rises {e_rise:.1f}-fold "
        f"from {parts.loc['e_term', 'level']:.2f} m^2 in the turns (heading lag, sideslip). "
        f"The theorem does not cover the vessel with its heading loop.",
        f"{_NB02}, section '4. Where the assumptions break: the Otter in a current' "
        f"('The rise in two parts')")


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
    circ = _nominal_circle(20.0, 0.3)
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
        f"{m2:.4f} m over the second turn and {m3:.4f} m over the third (bounded, but it does not "
        f"converge to zero); V (with the instantaneous crab angle) rises {rise:.1f}-fold. On a "
        f"20 m circle in a constant 0.3 m/s current: max abs e_v {ev_tail:.4f} m after 300 s, V "
        f"rises {rise_c:.1f}-fold. The proof assumes a constant crab angle.",
        f"{_NB09} (rotating current); {_NB02}, section '4. Where the assumptions break' "
        f"(nominal circle in a current); {_NB08}, section '3. The regimes'")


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
        f"which is -delta(kappa) = {-delta:.4f} m to {dev:.1e} m: the equilibrium is "
        f"d = r_v = r - delta = {10.0 - delta:.3f} m, inside the circle (the theorem's own V "
        f"contains (d - r_v)^2), not d = r.",
        f"{_NB02}, section '3. The equilibrium is d = r_v, not d = r'; "
        f"figures/vector_field_offset.pdf")


@functools.cache
def _otter_line():
    return simulate(Otter(), _paths.Line((0.0, 0.0), (1500.0, 0.0)),
                    VFALOS(delta=_DELTA, gamma=0.015, k=_K, r_min=_R_MIN), duration=400.0,
                    speed=1.5, columns=["y_e"], current=Current(speed=0.3, direction=math.pi / 2),
                    initial=dict(y=10.0, psi=0.0, u=1.5))


def tracking_straight():
    """Asymptotic tracking on straight paths: the nominal model and the Otter.

    Examples
    --------
    >>> tracking_straight()["verdict"]
    'holds'
    """
    nom = _nominal_line()
    final = float(np.max(np.abs(nom["y_e"][:, -1])))
    ot = _otter_line()
    tail = float(np.max(np.abs(_window(ot["t"][0], ot["y_e"][0], 300.0))))
    ok = final < 1e-6 and tail < 1e-2
    return _row(
        "asymptotic tracking on straight paths",
        "holds" if ok else "refuted",
        f"Straight line in a constant current: the nominal model ends (400 s) within {final:.1e} m "
        f"of the path from starts 2 to 200 m off; the Otter with its autopilot (0.3 m/s across "
        f"the path, start 10 m off, gamma = 0.015) stays within {_small(tail)} m over 300-400 s.",
        f"{_NB02}, section '2. V along the nominal system'; {_NB09}")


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
    circ = _nominal_circle(20.0, 0.3)
    ye_c = _window(circ["t"][0], circ["y_e"][0], 300.0)
    refuted = np.min(np.abs(ye)) > 0.1 or np.max(np.abs(ye_c)) > 0.01
    return _row(
        "asymptotic tracking on curved paths",
        "refuted" if refuted else "holds",
        f"Nominal model, 10 m circle, no current: y_e settles at {np.mean(ye):.4f} m = delta "
        f"({delta:.4f} m), not 0 (it tracks the circle of radius r_v); on a 20 m circle in a "
        f"constant 0.3 m/s current y_e keeps swinging between {np.min(ye_c):.4f} and "
        f"{np.max(ye_c):.4f} m after 300 s.",
        f"{_NB02}, sections '3. The equilibrium is d = r_v' and '4. Where the assumptions "
        f"break'")


# ----------------------------------------------------------------------------------------
# Accuracy (notebook 04's tuned comparison)

def _pct(a, b):
    return 100.0 * (a / b - 1.0)


def accuracy_vs_tlos(results=None):
    """Better accuracy than TLOS, with the autopilot as the paper has it (no turn feed-forward).

    Examples
    --------
    >>> accuracy_vs_tlos()["verdict"]
    'holds under stated assumptions'
    """
    tab = _table("comparison_paths.csv", results).set_index(["path", "law"])["rms_ye"]
    paths = list(dict.fromkeys(p for p, _ in tab.index))
    diffs = {p: _pct(tab[(p, "vfalos")], tab[(p, "tlos")]) for p in paths}
    ok = all(d < 0 for d in diffs.values())
    text = "; ".join(f"{p} {tab[(p, 'vfalos')]:.3f} vs {tab[(p, 'tlos')]:.3f} m "
                     f"({diffs[p]:+.1f} %)" for p in paths)
    return _row(
        "better accuracy than TLOS on the paper-style paths of lines and turns (autopilot "
        "without turn feed-forward)",
        "holds under stated assumptions" if ok else "refuted",
        f"Tuned laws (same budget), RMS y_e VFALOS vs TLOS on the paper-style paths: {text}. "
        f"Assumes a heading loop without turn feed-forward, in which every law that does not "
        f"aim inside the arc lags.",
        f"{_NB04}, section '2. The paper's three paths'; figures/law_comparison_paths.pdf")


def accuracy_vs_tlos_feedforward(results=None):
    """The same comparison with the autopilot's turn feed-forward ``U kappa``.

    Examples
    --------
    >>> accuracy_vs_tlos_feedforward()["verdict"]
    'refuted'
    """
    tab = _table("turn_feedforward.csv", results)
    ff = tab[tab["turn_ff"].astype(str) == "True"].set_index("law")
    cols = [c for c in ff.columns if c.startswith("rms_")]
    better_t = [c for c in cols if ff.loc["vfalos", c] < ff.loc["tlos", c]]
    better_l = [c for c in cols if ff.loc["vfalos", c] < ff.loc["los", c]]
    text = "; ".join(f"{c[4:]} {ff.loc['vfalos', c]:.3f} vs TLOS {ff.loc['tlos', c]:.3f} vs "
                     f"LOS {ff.loc['los', c]:.3f} m" for c in cols)
    refuted = len(better_t) < len(cols)
    return _row(
        "better accuracy than TLOS (and LOS) on the paper-style paths, with the autopilot's "
        "turn feed-forward",
        "refuted" if refuted else "holds",
        f"With the turn feed-forward, each law retuned, RMS y_e of VFALOS: {text}. VFALOS beats "
        f"TLOS on {len(better_t)} of {len(cols)} scenarios and LOS on {len(better_l)} of "
        f"{len(cols)}: the advantage disappears once the heading loop does not lag.",
        f"{_NB04}, section '5. Fair baselines: the turn feed-forward'")


def accuracy_vs_vfilos(results=None):
    """Better accuracy than VFILOS: notebook 04's tuned comparison, the effort-weight x noise
    grid and the lake Monte Carlo.

    Examples
    --------
    >>> accuracy_vs_vfilos()["verdict"]
    'refuted'
    """
    paths = _table("comparison_paths.csv", results).set_index(["path", "law"])["rms_ye"]
    names = list(dict.fromkeys(p for p, _ in paths.index))
    d_paths = {p: _pct(paths[(p, "vfalos")], paths[(p, "vfilos")]) for p in names}
    sens = _table("sensitivity.csv", results)
    a = sens[sens["law"] == "vfalos"].reset_index(drop=True)
    i = sens[sens["law"] == "vfilos"].reset_index(drop=True)
    d_sens = _pct(a["J_paths"], i["J_paths"])
    mc = _table("lake_monte_carlo.csv", results)
    mc = mc[mc["metric"] == "rms_ye"].set_index("law")["mean"]
    d_lake = _pct(mc["vfalos"], mc["vfilos"])
    wins = int(np.sum(d_sens < 0))
    refuted = not (all(d < -1.0 for d in d_paths.values()) and np.all(d_sens < -1.0))
    text = ", ".join(f"{p} {d:+.2f} %" for p, d in d_paths.items())
    return _row(
        "better accuracy than VFILOS on the paper-style paths and the modelled lake",
        "refuted" if refuted else "holds",
        f"Tuned, RMS y_e of VFALOS relative to VFILOS: {text}; lake Monte Carlo {d_lake:+.2f} %; "
        f"over the {len(d_sens)} tunings of the effort-weight x noise grid the objective on the "
        f"paths differs by {d_sens.min():+.2f} to {d_sens.max():+.2f} % (VFALOS lower in {wins}): "
        f"indistinguishable when both are tuned.",
        f"{_NB04}, sections '2. The paper's three paths', '3. The lake' and '6. Effort weight "
        f"and sensor noise'")


@functools.cache
def _straight_comparison(results=None):
    tuned = _table("tuned_parameters.csv", results)
    base, _ = load_scenario("uturn")
    sc = base.replace(path=_paths.Line((0.0, 0.0), (300.0, 0.0)), duration=150.0,
                      initial=dict(y=5.0, s=0.0))
    out = {}
    for r in tuned.itertuples(index=False):
        if r.law not in ("tlos", "vfilos", "vfalos"):
            continue
        known = set(make_law(r.law).parameter_names())      # (the search's own coordinates,
        params = {k: float(v) for k, v in r._asdict().items()    # such as TLOS' ratio, are not)
                  if k in known and pd.notna(v)}
        res = simulate(sc, make_law(r.law, **params), log=False, t_start=20.0)
        out[r.law] = float(res.metrics(t_start=20.0, parameters=False)["rms_ye"].iloc[0])
    return out


def accuracy_straight(results=None):
    """Accuracy on a straight line alone: notebook 04's tuned laws on a 300 m line (the Otter,
    start 5 m off, the U-turn scenario's 0.2 m/s current towards 60 deg).

    Examples
    --------
    >>> accuracy_straight()["verdict"]
    'holds under stated assumptions'
    """
    rms = _straight_comparison(None if results is None else str(results))
    vs_t, vs_i = _pct(rms["vfalos"], rms["tlos"]), _pct(rms["vfalos"], rms["vfilos"])
    ok = vs_t < -1.0 and vs_i < -1.0
    return _row(
        "better accuracy than TLOS and VFILOS on a straight path",
        "holds under stated assumptions" if ok else "refuted",
        f"Tuned laws of notebook 04, Otter on a 300 m line from 5 m off in a 0.2 m/s current, "
        f"RMS y_e after 20 s: VFALOS {rms['vfalos']:.3f}, VFILOS {rms['vfilos']:.3f}, TLOS "
        f"{rms['tlos']:.3f} m (VFALOS {vs_t:+.1f} % against TLOS, {vs_i:+.1f} % against VFILOS; "
        f"on a line VFALOS is ALOS, delta(0) = 0). One line, one current, the tuning "
        f"without turn feed-forward.",
        f"{_NB09}; tuned parameters from {_NB04}, section '1. Fair tuning'")


# ----------------------------------------------------------------------------------------
# Disturbance rejection (notebook 08)


def _range(df, mask):
    r = df.loc[mask, "ratio"]
    return float(r.min()), float(r.max())


def rejection_periodic():
    """Better disturbance rejection than VFILOS where the crab angle varies periodically:
    circles in a current (Otter) and a rotating current, gains by design (zeta = 1, 0.5).

    Examples
    --------
    >>> rejection_periodic()["verdict"]
    'holds under stated assumptions'
    """
    circ, rot_k, rot_o, _ = _adaptation_regimes()
    c_lo, c_hi = _range(circ, np.ones(len(circ), bool))
    k_lo, k_hi = _range(rot_k, np.ones(len(rot_k), bool))
    o_lo, o_hi = _range(rot_o, np.ones(len(rot_o), bool))
    ok = c_hi < 0.99 and k_hi < 0.99 and o_hi < 0.99
    return _row(
        "better anti-interference than VFILOS: periodically varying disturbance",
        "holds under stated assumptions" if ok else "refuted",
        f"RMS y_e ratio VFALOS / VFILOS (gains by damping ratio, not tuned away): Otter on a "
        f"10 m circle in 0.3 and 0.6 m/s currents {c_lo:.3f} to {c_hi:.3f} (up to "
        f"{100 * (1 - c_lo):.0f} % lower); nominal model in a current turning once in 300 or "
        f"600 s {k_lo:.3f} to {k_hi:.3f}; Otter, 600 s {o_lo:.3f} to {o_hi:.3f}. Holds where the "
        f"crab angle varies smoothly and periodically.",
        f"{_NB08}, section '3. The regimes' (regimes figure, circles and rotating current)")


def rejection_steps():
    """Disturbance rejection after a step of the current (Otter), both gains.

    Examples
    --------
    >>> rejection_steps()["verdict"]
    'refuted'
    """
    step = _adaptation_regimes()[3]
    z1 = _range(step, step["zeta"] == 1.0)
    z5 = _range(step, step["zeta"] == 0.5)
    refuted = z5[1] > 1.01 or z1[1] > 1.01
    return _row(
        "better anti-interference than VFILOS: step change of the current",
        "refuted" if refuted else "holds",
        f"Otter, current stepping from 0.3 m/s towards 60 deg to 0.3 or 0.9 m/s towards -60 deg: "
        f"RMS ratio VFALOS / VFILOS {z1[0]:.3f} to {z1[1]:.3f} at zeta = 1 (a tie) and "
        f"{z5[0]:.3f} to {z5[1]:.3f} at the higher gain zeta = 0.5 (VFILOS better).",
        f"{_NB08}, section '3. The regimes'")


#: the speeds of the strong-current check, m/s (around the limits notebook 08 finds; the
#: speeds below 1.7 m/s, which every law follows, are not rerun)
_STRONG_SPEEDS = (1.7, 1.8, 2.3, 2.4, 2.5, 2.6)


@functools.cache
def _strong():
    from usvlos.paper import adaptation as ad
    _, limits = ad.strong_current(Otter(), speeds=_STRONG_SPEEDS,
                                  directions=[math.pi / 2], zetas=[1.0, 0.5])
    return limits


def rejection_strong():
    """Strong currents across the path (Otter): the largest current each law still follows.

    Examples
    --------
    >>> rejection_strong()["verdict"]
    'refuted'
    """
    lim = _strong().set_index(["law", "zeta"])["v_follow"]
    a1, i1 = lim[("vfalos", 1.0)], lim[("vfilos", 1.0)]
    a5, i5 = lim[("vfalos", 0.5)], lim[("vfilos", 0.5)]
    refuted = a5 < i5 or a1 < i1
    return _row(
        "better anti-interference than VFILOS: strong currents",
        "refuted" if refuted else "holds",
        f"Otter, constant current across the path, keeps abs y_e < 1 m after 300 s up to (grid "
        f"{', '.join(f'{v:.1f}' for v in _STRONG_SPEEDS)} m/s): VFALOS {a1:.1f} m/s, VFILOS {i1:.1f} m/s at zeta = 1; VFALOS {a5:.1f} "
        f"m/s, VFILOS {i5:.1f} m/s at zeta = 0.5: integral action is the more robust.",
        f"{_NB08}, section '4. Currents close to the strongest the Otter can take'")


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
        f"{_NB04}, section '3. The lake: Monte Carlo over 100 seeds'; "
        f"figures/lake_plan_view.pdf, figures/lake_monte_carlo.pdf")


# ----------------------------------------------------------------------------------------
# The table

#: the claims in the order of the table
CLAIMS = (stability_constant_nominal, stability_constant_otter, stability_time_varying,
          equilibrium, tracking_straight, tracking_curved, accuracy_vs_tlos,
          accuracy_vs_tlos_feedforward, accuracy_vs_vfilos, accuracy_straight,
          rejection_periodic, rejection_steps, rejection_strong, lake)


def claims_table():
    """All claims, one row each, in the order of :data:`CLAIMS`.

    Returns
    -------
    DataFrame
        Columns :data:`COLUMNS`.

    Examples
    --------
    >>> tab = claims_table()
    >>> print(len(tab), list(tab.columns), set(tab["verdict"]) <= set(VERDICTS))
    14 ['claim', 'verdict', 'evidence', 'where'] True
    """
    return pd.DataFrame([f() for f in CLAIMS], columns=list(COLUMNS))


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def render_markdown(table):
    """The table as Markdown, between the marker lines :data:`START` and :data:`END`.

    Examples
    --------
    >>> t = pd.DataFrame([dict(claim="a", verdict="holds", evidence="x | y", where="nb")])
    >>> print(render_markdown(t))
    <!-- claims:start -->
    | claim | verdict | evidence | where |
    |---|---|---|---|
    | a | **holds** | x \\| y | nb |
    <!-- claims:end -->
    """
    missing = [c for c in COLUMNS if c not in table.columns]
    if missing:
        raise ValueError(f"table lacks the columns {missing}; it needs {list(COLUMNS)}")
    bad = sorted(set(table["verdict"]) - set(VERDICTS))
    if bad:
        raise ValueError(f"verdicts {bad} are not among {VERDICTS}")
    lines = [START, "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in table.itertuples(index=False):
        lines.append(f"| {_cell(r.claim)} | **{_cell(r.verdict)}** | {_cell(r.evidence)} | "
                     f"{_cell(r.where)} |")
    lines.append(END)
    return "\n".join(lines)


def replace_block(text, block):
    """``text`` with the lines from :data:`START` to :data:`END` replaced by ``block``; if the
    markers are absent, ``block`` is appended under :data:`HEADING`.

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
    n_start, n_end = text.count(START), text.count(END)
    if n_start == 0 and n_end == 0:
        return text.rstrip("\n") + f"\n\n{HEADING}\n\n{block}\n"
    if n_start != 1 or n_end != 1 or text.index(START) > text.index(END):
        raise ValueError(f"the text must hold the markers {START!r} and {END!r} once each, in "
                         f"that order (found {n_start} and {n_end})")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return head + block + tail


def main(argv=None):
    """``python -m usvlos.paper.claims [--readme README.md] [--csv PATH]``."""
    ap = argparse.ArgumentParser(prog="python -m usvlos.paper.claims", description=__doc__)
    ap.add_argument("--readme", type=Path, help="README whose claims block is rewritten")
    ap.add_argument("--csv", type=Path, help="where to write the table as CSV")
    ap.add_argument("--from-csv", type=Path,
                    help="render this CSV instead of computing the table")
    args = ap.parse_args(argv)
    table = (pd.read_csv(args.from_csv, dtype=str, keep_default_na=False)
             if args.from_csv else claims_table())
    if args.csv:
        table.to_csv(args.csv, index=False)
    if args.readme:
        args.readme.write_text(replace_block(args.readme.read_text(), render_markdown(table)))
    if not (args.csv or args.readme):
        print(render_markdown(table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
