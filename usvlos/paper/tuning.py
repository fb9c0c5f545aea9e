"""Tuning apart from evaluation: the laws tuned on a training family, judged elsewhere.

:func:`training_family` holds two scenarios that no family of :mod:`usvlos.paper.families`
uses: the five-leg training path of :func:`usvlos.paper.comparison.training_scenario` (6 m
turns, 0.25 m/s towards 135 deg) and two long legs (300 m north, 200 m west, a 12 m turn) in a
steady 0.3 m/s current towards 45 deg, across both legs, so that an adaptive or integral
action has a crab angle of about 8 deg to learn and a law that switches it off pays for it.
:func:`tune_heldout` runs the same random search for every law (the spaces of
:func:`usvlos.paper.comparison.default_spaces`, the same budget, seed and objective) on the
*mean* objective over the training family; :func:`time_constants` reports each tuned law's
adaptive or integral time constant, so a reader sees whether a comparison of adaptation
against integral action is an empty one. The result is stored with its provenance by
:func:`write_tuning` (``data/results/tuned_heldout.csv`` and ``.json``) and read back by
:func:`read_tuning` / :func:`tuned_laws`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import qmc

from usvlos import lyapunov as _ly
from usvlos import paths as _paths
from usvlos.environment import Current
from usvlos.guidance.laws import make_law
from usvlos.paper import comparison as _cmp

__all__ = [
    "RESULTS", "TUNING_CSV", "TUNING_JSON", "TUNING_ARGS", "training_family", "tune_family",
    "tune_heldout", "time_constants", "tuning_table", "write_tuning", "read_tuning",
    "tuned_laws",
]

RESULTS = Path(__file__).resolve().parents[2] / "data" / "results"
TUNING_CSV = "tuned_heldout.csv"
TUNING_JSON = "tuned_heldout.json"
#: the arguments of the stored tuning
TUNING_ARGS = dict(budget=256, seed=0, effort_weight=0.01, turn_feedforward=(False, True),
                   laws=_cmp.LAW_ORDER)


def training_family(turn_feedforward=False):
    """The training scenarios, ``{name: Scenario}`` (the Otter at 1.5 m/s, no noise).

    Examples
    --------
    >>> fam = training_family()
    >>> {k: round(v.path.length) for k, v in fam.items()}
    {'five_legs': 190, 'long_legs': 495}
    """
    five = _cmp.training_scenario()
    legs = five.replace(
        path=_paths.Waypoints([(0, 0), (300, 0), (300, -200)], turn_radius=12.0),
        current=Current(speed=0.3, direction=math.radians(45.0)), duration=400.0,
        initial=dict(y=-4.0, s=0.0))
    fam = {"five_legs": five, "long_legs": legs}
    return {k: _cmp.configure(v, turn_feedforward=turn_feedforward) for k, v in fam.items()}


def tune_family(scenarios, space, budget=256, seed=0, objective=None, rounds=2, shrink=0.25):
    """:func:`usvlos.paper.comparison.tune` on the mean objective over several scenarios.

    The same search (scrambled Latin hypercube rounds zooming on the best point), each
    round one batch per scenario with the same parameter points.

    Parameters
    ----------
    scenarios : dict
        ``{name: Scenario}``.
    space : Space
    budget, seed, objective, rounds, shrink
        As for :func:`usvlos.paper.comparison.tune`.

    Returns
    -------
    TuneResult
        Its ``table`` has one column ``J_<scenario>`` per scenario besides the mean ``J``.
    """
    if not scenarios:
        raise ValueError("scenarios must hold at least one training scenario")
    rounds = _cmp.check_search(budget, rounds, shrink)
    objective = _cmp.Objective() if objective is None else objective
    budget = int(budget)
    per = [budget // rounds] * rounds
    per[-1] += budget - sum(per)
    rng = np.random.default_rng(seed)
    lo = np.zeros(space.dim)
    units, Js, parts, rnd = [], [], [], []
    best_u, best_J, width = None, np.inf, 1.0
    for k, n in enumerate(per):
        if k > 0:
            width *= shrink
            lo = np.clip(best_u - width / 2, 0.0, 1.0 - width)
        u = lo + qmc.LatinHypercube(d=space.dim, seed=rng).random(n) * width
        law = space.law_at(space.scale(u))
        each = np.array([np.asarray(objective(_cmp._run(sc, law)), dtype=float)
                         for sc in scenarios.values()])
        J = each.mean(axis=0)
        units.append(u)
        Js.append(J)
        parts.append(each)
        rnd.append(np.full(n, k + 1))
        i = int(np.argmin(J))
        if J[i] < best_J or best_u is None:
            best_J, best_u = float(min(J[i], best_J)), u[i].copy()
    each = np.hstack(parts)
    return _cmp.search_result(space, units, rnd, Js,
                              extra={f"J_{name}": each[j] for j, name in enumerate(scenarios)})


def tune_heldout(budget=256, seed=0, effort_weight=0.01, turn_feedforward=False,
                 laws=_cmp.LAW_ORDER):
    """Tune ``laws`` on :func:`training_family`, one budget and seed for all.

    Returns
    -------
    dict
        ``{law: TuneResult}``.

    Examples
    --------
    >>> tr = tune_heldout(budget=8, laws=("los",))
    >>> print(f"Delta = {tr['los'].params['delta']:.2f} m, J = {tr['los'].J:.3f}")
    Delta = 1.47 m, J = 0.531
    """
    fam = training_family(turn_feedforward)
    kappa = min(sc.path.max_curvature for sc in fam.values())
    spaces = _cmp.default_spaces(speed=1.5, kappa_arc=_cmp.KAPPA_ARC_FRACTION * kappa)
    unknown = [n for n in laws if n not in spaces]
    if unknown:
        raise ValueError(f"laws={unknown!r} have no search space; choose among {list(spaces)}")
    obj = _cmp.Objective(effort_weight=effort_weight)
    return {n: tune_family(fam, spaces[n], budget=budget, seed=seed, objective=obj)
            for n in laws}


def time_constants(law, params, speed=1.5):
    """The adaptive / integral time constant of a tuned law, s (NaN for LOS and TLOS).

    ``T = 1 / (g Delta)`` with ``g`` the equivalent ALOS gain (ALOS, VFALOS: ``gamma``;
    ILOS: ``sigma / Delta^2``; VFILOS: ``sigma U / Delta^2``, the linearised equivalences of
    :func:`usvlos.paper.comparison.default_spaces`), and the time constant ``-1 / Re p`` of
    the slow pole of the linearised error dynamics ``s^2 + (U / Delta) s + U g``.

    Returns
    -------
    (T_gain, T_slow) : (float, float)

    Examples
    --------
    >>> T, T_slow = time_constants("vfalos", dict(delta=2.0, gamma=0.00125))
    >>> print(f"{T:.0f} s, {T_slow:.0f} s")
    400 s, 399 s
    """
    d = float(params.get("delta", math.nan))
    if law in ("alos", "vfalos"):
        g = float(params["gamma"])
    elif law == "ilos":
        g = float(params["sigma"]) / d ** 2
    elif law == "vfilos":
        g = float(params["sigma"]) * speed / d ** 2
    else:
        return math.nan, math.nan
    slow = float(_ly.linearized_poles(speed, d, g)[0].real)
    return 1.0 / (g * d), -1.0 / slow


def tuning_table(tuned, turn_feedforward):
    """One row per tuned law: ``turn_ff``, ``law``, ``J``, the training parts ``J_*``, the
    parameters and the time constants ``T_gain_s`` and ``T_slow_s``."""
    rows = []
    for name, tr in tuned.items():
        ib = int(np.argmin(tr.table["J"].to_numpy()))
        row = dict(turn_ff=bool(turn_feedforward), law=name, J=tr.J)
        row.update({c: float(tr.table[c].iloc[ib]) for c in tr.table.columns
                    if c.startswith("J_")})
        row.update(tr.params)
        row["T_gain_s"], row["T_slow_s"] = time_constants(name, tr.params)
        rows.append(row)
    return pd.DataFrame(rows)


def write_tuning(results=None, **overrides):
    """Run :func:`tune_heldout` with :data:`TUNING_ARGS` (and ``overrides``) for both
    autopilots and write the table and its provenance to ``results`` (default
    ``data/results``). Returns the table."""
    args = {**TUNING_ARGS, **overrides}
    tabs = [tuning_table(tune_heldout(budget=args["budget"], seed=args["seed"],
                                      effort_weight=args["effort_weight"], turn_feedforward=ff,
                                      laws=tuple(args["laws"])), ff)
            for ff in args["turn_feedforward"]]
    tab = pd.concat(tabs, ignore_index=True)
    out = Path(RESULTS if results is None else results)
    tab.to_csv(out / TUNING_CSV, index=False, float_format="%.9g")
    prov = dict(function="usvlos.paper.tuning.write_tuning",
                computes="usvlos.paper.tuning.tune_heldout",
                arguments={k: (list(v) if isinstance(v, tuple) else v) for k, v in args.items()},
                training=list(training_family()), csv=TUNING_CSV)
    (out / TUNING_JSON).write_text(json.dumps(prov, indent=2) + "\n")
    return tab


def read_tuning(results=None):
    """The stored table of :func:`write_tuning`."""
    return pd.read_csv(Path(RESULTS if results is None else results) / TUNING_CSV)


def tuned_laws(turn_feedforward=False, results=None, table=None):
    """``{law: GuidanceLaw}`` of the stored held-out tuning for one autopilot.

    Examples
    --------
    >>> laws = tuned_laws()
    >>> sorted(laws)
    ['alos', 'ilos', 'los', 'tlos', 'vfalos', 'vfilos']
    """
    tab = read_tuning(results) if table is None else table
    tab = tab[tab["turn_ff"].astype(str) == str(bool(turn_feedforward))]
    out = {}
    for r in tab.to_dict("records"):
        known = set(make_law(r["law"]).parameter_names())
        out[r["law"]] = make_law(r["law"], **{k: float(v) for k, v in r.items()
                                             if k in known and pd.notna(v)})
    return out
