"""The held-out tuning: the stored table is what usvlos.paper.tuning computes, and its
adaptive and integral actions are alive (time constants well inside the runs)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from usvlos.paper import comparison as cmp
from usvlos.paper import families as fm
from usvlos.paper import tuning as tu


@pytest.fixture(scope="module")
def stored():
    return tu.read_tuning()


def test_provenance_names_the_function_and_its_arguments():
    prov = json.loads((tu.RESULTS / tu.TUNING_JSON).read_text())
    assert prov["function"] == "usvlos.paper.tuning.write_tuning"
    assert prov["computes"] == "usvlos.paper.tuning.tune_heldout"
    args = {k: (list(v) if isinstance(v, tuple) else v) for k, v in tu.TUNING_ARGS.items()}
    assert prov["arguments"] == args
    assert prov["training"] == list(tu.training_family())


def test_stored_objective_is_the_objective_of_the_stored_laws(stored):
    # every stored J is the mean objective of the stored parameters over the training family
    obj = cmp.Objective(effort_weight=tu.TUNING_ARGS["effort_weight"])
    for ff in (False, True):
        fam = tu.training_family(ff)
        laws = tu.tuned_laws(ff, table=stored)
        rows = stored[stored["turn_ff"] == ff].set_index("law")
        for name, law in laws.items():
            parts = [float(obj(cmp._run(sc, law))[0]) for sc in fam.values()]
            assert np.mean(parts) == pytest.approx(rows.loc[name, "J"], rel=1e-6), (ff, name)
            assert parts[1] == pytest.approx(rows.loc[name, "J_long_legs"], rel=1e-6)


def test_reduced_size_search_reproduces_the_stored_optimum(stored):
    # the full search of two laws (no turn feed-forward): the same parameters and objective
    tuned = tu.tune_heldout(budget=tu.TUNING_ARGS["budget"], seed=tu.TUNING_ARGS["seed"],
                            effort_weight=tu.TUNING_ARGS["effort_weight"], laws=("los", "alos"))
    rows = stored[stored["turn_ff"] == False].set_index("law")      # noqa: E712
    for name, tr in tuned.items():
        assert tr.J == pytest.approx(rows.loc[name, "J"], rel=1e-4)
        for k, v in tr.params.items():
            assert v == pytest.approx(rows.loc[name, k], rel=1e-3), (name, k)


def test_adaptation_and_integral_action_are_alive(stored):
    # time constants recomputed from the parameters, and far below the 150-600 s runs of the
    # families (the earlier tuning of notebook 04 had 1/(gamma Delta) ~ 420 s: switched off)
    for r in stored.itertuples(index=False):
        T, T_slow = tu.time_constants(r.law, r._asdict())
        if r.law in ("ilos", "alos", "vfilos", "vfalos"):
            assert T == pytest.approx(r.T_gain_s, rel=1e-6)
            assert T_slow == pytest.approx(r.T_slow_s, rel=1e-6)
            assert T < 120.0, (r.law, r.turn_ff, T)
        else:
            assert np.isnan(T) and pd.isna(r.T_gain_s)


def test_training_is_held_out_from_the_families():
    # no training path is a path of a judged family (lengths differ from every family path)
    train = [sc.path.length for sc in tu.training_family().values()]
    judged = [p.build().length for f in fm.FAMILIES for p in f.paths]
    assert min(abs(a - b) for a in train for b in judged) > 1.0
