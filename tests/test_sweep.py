"""Parameter sweeps: order, equality with direct batches, chunking, executors, store, resume."""

import concurrent.futures as cf
import importlib
import itertools
import json
import pickle
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import usvlos as ul
from usvlos.metrics import METRICS
from usvlos.simulate import METRIC_COLUMNS, SimulationError

sw = importlib.import_module("usvlos.sweep")   # the module (ul.sweep may be the function)

PATH = ul.paths.Waypoints([(0, 0), (30, 0), (30, 100)], turn_radius=8.0)
SC = ul.Scenario(vessel=ul.vessels.Otter(), path=PATH, duration=40.0, dt=0.05, speed=1.5,
                 current=ul.Current(speed=0.3, direction=np.deg2rad(30), direction_std=0.2,
                                    time_constant=20.0),
                 noise=ul.SensorNoise(position_std=0.1), initial=dict(y=5.0))
GRID = dict(k=[0.2, 0.6], delta=[3.0, 5.0, 8.0], gamma=[0.0, 0.004])      # 12 combinations
SEEDS = [3, 0, 7]                                                          # 36 runs
KW = dict(fixed=dict(r_min=1.0), t_start=5.0, eps=0.5, progress=False)
N_RUNS = 36


def run(**kw):
    args = dict(KW, seeds=SEEDS)
    args.update(kw)
    return sw.sweep(args.pop("scenario", SC), args.pop("law", "vfalos"),
                    args.pop("grid", GRID), **args)


def same(a, b):
    pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=0.0, atol=1e-9)


def manifest(store):
    """The chunk records of a store's manifest (its first line is the header)."""
    lines = Path(str(store) + ".manifest").read_text().splitlines()
    head = json.loads(lines[0])
    assert (head["format"], head["format_version"]) == sw.STORE_FORMAT
    return [json.loads(line) for line in lines[1:]]


@pytest.fixture(scope="module")
def reference():
    return run()


@pytest.fixture
def counted(monkeypatch):
    """Count (and optionally interrupt) the chunk jobs run in this process."""
    calls = []
    real = sw._run_chunk

    def job(*args):
        calls.append(args[-1])                      # first run of the chunk
        if counted.interrupt_at is not None and len(calls) == counted.interrupt_at:
            raise KeyboardInterrupt
        return real(*args)

    counted.interrupt_at = None
    counted.calls = calls
    monkeypatch.setattr(sw, "_run_chunk", job)
    return counted


def test_table_has_one_row_per_run_in_grid_then_seed_order(reference):
    t = reference
    assert t.shape == (N_RUNS, 3 + 1 + len(METRICS))
    assert list(t.columns) == ["k", "delta", "gamma", "seed", *METRICS]
    assert t.index.equals(pd.RangeIndex(N_RUNS, name="run"))
    expected = list(itertools.product(*GRID.values(), SEEDS))
    got = list(zip(t["k"], t["delta"], t["gamma"], t["seed"]))
    assert got == expected
    assert t["seed"].dtype == np.int64
    assert t.attrs["sweep"]["law"] == "VFALOS"
    assert t.attrs["sweep"]["fixed"]["r_min"] == 1.0
    # the seeds matter here (random current, sensor noise) and so do the parameters
    assert t.groupby(["k", "delta", "gamma"])["iae"].nunique().eq(3).all()
    assert t["iae"].nunique() == N_RUNS
    assert np.isfinite(t[["iae", "rms_ye", "effort_tau_r", "tv_n"]].to_numpy()).all()


def test_table_equals_a_direct_batch_simulation(reference):
    combos = np.array(list(itertools.product(*GRID.values(), SEEDS)))
    law = ul.guidance.VFALOS(k=combos[:, 0], delta=combos[:, 1], gamma=combos[:, 2], r_min=1.0)
    res = ul.simulate(SC.replace(seed=combos[:, 3].astype(np.int64)), law,
                      columns=METRIC_COLUMNS)
    m = res.metrics(t_start=5.0, eps=0.5)
    direct = m[["k", "delta", "gamma", "seed", *METRICS]].rename_axis("run")
    direct["seed"] = direct["seed"].astype(np.int64)
    same(reference, direct)


def test_same_table_whatever_the_chunk_size_and_executor(reference, tmp_path):
    for size in (1, 5, 36, 100):
        t = run(chunk_size=size)
        same(t, reference)
        assert t.attrs["sweep"]["chunk_size"] == size
    with cf.ProcessPoolExecutor(2) as ex:
        same(run(executor=ex, chunk_size=5), reference)
        same(run(executor=ex, chunk_size=4, store=tmp_path / "pool.csv"), reference)
    # the store holds the chunks in completion order; the table is sorted all the same
    stored = pd.read_csv(tmp_path / "pool.csv")
    assert sorted(stored["run"]) == list(range(N_RUNS))
    same(run(store=tmp_path / "pool.csv"), reference)      # complete: read back, nothing run


def test_store_round_trips_exactly_and_a_complete_store_runs_nothing(reference, tmp_path,
                                                                     counted):
    store = tmp_path / "sub" / "dir" / "s.csv"               # parents are created
    first = run(store=store, chunk_size=10)
    assert len(counted.calls) == 4
    pd.testing.assert_frame_equal(first, reference, check_exact=True)
    meta = json.loads((tmp_path / "sub" / "dir" / "s.csv.meta.json").read_text())
    assert meta["chunk_size"] == 10 and meta["n_runs"] == N_RUNS and meta["n_chunks"] == 4
    assert (meta["format"], meta["format_version"]) == ("usvlos.sweep.csv", 2)
    assert "chunks" not in meta                               # the manifest is its own file
    assert sorted(c["index"] for c in manifest(store)) == [0, 1, 2, 3]
    assert meta["description"]["grid"] == [[k, v] for k, v in GRID.items()]
    counted.calls.clear()
    again = run(store=store)                                  # chunk size read from the store
    assert counted.calls == []
    pd.testing.assert_frame_equal(again, reference, check_exact=True)


def test_an_interrupted_sweep_resumes_and_computes_only_the_missing_chunks(reference,
                                                                           tmp_path, counted):
    store = tmp_path / "s.csv"
    counted.interrupt_at = 3                                  # Ctrl-C during the third chunk
    with pytest.raises(KeyboardInterrupt):
        run(store=store, chunk_size=10)
    assert [c["index"] for c in manifest(store)] == [0, 1]
    counted.interrupt_at = None
    counted.calls.clear()
    t = run(store=store)
    assert counted.calls == [20, 30]                          # chunks 2 and 3 only
    same(t, reference)


def test_a_truncated_or_corrupt_chunk_is_discarded_and_recomputed(reference, tmp_path,
                                                                  counted):
    store = tmp_path / "s.csv"
    run(store=store, chunk_size=10)
    data = store.read_bytes()

    store.write_bytes(data[:-25])                             # killed inside the last line
    counted.calls.clear()
    with pytest.warns(UserWarning, match=r"discarding chunks \[3\]"):
        t = run(store=store)
    assert counted.calls == [30]
    same(t, reference)

    store.write_bytes(data + b"31,0.2,3.0,0.0,3,1.5")        # a chunk in flight, not in manifest
    counted.calls.clear()
    with pytest.warns(UserWarning, match="bytes of an incomplete chunk"):
        t = run(store=store)
    assert counted.calls == []
    assert store.read_bytes() == data
    same(t, reference)

    c1 = next(c for c in manifest(store) if c["index"] == 1)
    pos = c1["offset"] + c1["nbytes"] // 2
    digit = chr(data[pos])
    bad = data[:pos] + (b"1" if digit != "1" else b"2") + data[pos + 1:]
    store.write_bytes(bad)                                    # a changed byte in chunk 1
    counted.calls.clear()
    with pytest.warns(UserWarning, match=r"discarding chunks \[1, 2, 3\]"):
        t = run(store=store)
    assert counted.calls == [10, 20, 30]
    same(t, reference)

    store.write_bytes(b"")                                    # emptied: header rewritten
    counted.calls.clear()
    with pytest.warns(UserWarning, match=r"discarding chunks \[0, 1, 2, 3\]"):
        t = run(store=store)
    assert len(counted.calls) == 4
    same(t, reference)


@pytest.mark.parametrize("change, what", [
    (dict(scenario=SC.replace(duration=41.0)), "scenario.duration"),
    (dict(scenario=SC.replace(current=ul.Current(speed=0.3, direction=0.5))), "scenario.current"),
    (dict(scenario=SC.replace(path=ul.paths.Waypoints([(0, 0), (30, 0), (30, 90)],
                                                      turn_radius=8.0))), "scenario.path"),
    (dict(grid=dict(GRID, gamma=[0.0, 0.005])), "grid"),
    (dict(grid=dict(delta=GRID["delta"], k=GRID["k"], gamma=GRID["gamma"])), "grid"),
    (dict(seeds=[3, 0, 8]), "seeds"),
    (dict(eps=0.4), "metrics"),
    (dict(t_start=None), "metrics"),
    (dict(fixed=dict(r_min=1.5)), "law"),
    (dict(law="vfilos", grid=dict(k=[0.2, 0.6], delta=[3.0, 5.0, 8.0], sigma=[0.0, 0.004])),
     "grid, law"),
])
def test_a_store_of_another_sweep_is_refused(tmp_path, counted, change, what):
    store = tmp_path / "other.csv"
    run(store=store, chunk_size=12)
    counted.calls.clear()
    before = store.read_bytes()
    with pytest.raises(ValueError, match=re.escape(f"store={str(store)!r}") + ".*" + what):
        run(store=store, **change)
    assert counted.calls == []
    assert store.read_bytes() == before


def test_a_store_with_another_chunk_size_or_without_metadata_is_refused(tmp_path, counted):
    store = tmp_path / "s.csv"
    run(store=store, chunk_size=12)
    with pytest.raises(ValueError, match=r"chunk_size=10.*written with chunk_size=12"):
        run(store=store, chunk_size=10)
    (tmp_path / "s.csv.meta.json").unlink()
    with pytest.raises(ValueError, match=r"exists but has no metadata"):
        run(store=store)
    (tmp_path / "s.csv.meta.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"not a readable"):
        run(store=store)
    assert len(counted.calls) == 3


def test_a_store_in_use_by_another_sweep_is_refused(tmp_path):
    store = tmp_path / "s.csv"
    run(store=store, grid=dict(delta=[4.0]), seeds=[0])
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import fcntl, os, sys, time\n"
         f"fd = os.open({str(store)!r}, os.O_RDWR)\n"
         "fcntl.lockf(fd, fcntl.LOCK_EX)\n"
         "print('locked', flush=True)\n"
         "time.sleep(60)\n"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(ValueError, match="is being written by another sweep"):
            run(store=store, grid=dict(delta=[4.0]), seeds=[0])
    finally:
        holder.kill()
        holder.wait()
    run(store=store, grid=dict(delta=[4.0]), seeds=[0])       # released with its process


BAD = [
    (dict(grid={}), r"grid={} is empty"),
    (dict(grid=dict(k=[])), r"grid\['k'\] is empty"),
    (dict(grid=dict(kk=[1.0], delta=[2.0])),
     r"unknown VFALOS parameters \['kk'\]; allowed: \['delta', 'gamma', 'k', 'r_min', "
     r"'beta_max'\]"),
    (dict(grid=dict(k=[0.3, np.nan])), r"grid\['k'\] has non-finite values \[nan\]"),
    (dict(grid=dict(k=[0.3, np.inf])), r"non-finite"),
    (dict(grid=dict(k=[0.3, 0.5, 0.3])), r"grid\['k'\] has duplicate values \[0.3\]"),
    (dict(grid=dict(k=0.3)), r"grid\['k'\]=0.3 must be a 1-D sequence"),
    (dict(grid=dict(k=["a"])), r"grid\['k'\].*real numbers"),
    (dict(grid=dict(k=[0.3, -0.3])), r"VFALOS rejects the combination k=-0.3.*k=-0.3 must be > 0"),
    (dict(grid=dict(delta=[5.0], gamma=[0.002, -1.0])), r"combination delta=5.0, gamma=-1.0"),
    (dict(grid=dict(r_min=[1.0, 40.0]), fixed=None), r"combination r_min=40.0.*vector-field radius"),
    (dict(grid=[("k", [0.3])]), r"must be a dict"),
    (dict(seeds=[0, -1]), r"seeds has \[-1\]; allowed: integers 0 <= seed"),
    (dict(seeds=[0, 1.5]), r"seeds has \[1.5\]"),
    (dict(seeds=[True]), r"seeds has \[True\]"),
    (dict(seeds=[2 ** 53]), r"seeds has \[9007199254740992\]"),
    (dict(seeds=[1, 2, 1]), r"seeds has duplicate values \[1\]"),
    (dict(seeds=[]), r"seeds is empty"),
    (dict(seeds="01"), r"seeds='01' must be"),
    (dict(fixed=dict(k=0.3, r_min=1.0)), r"\['k'\] are both in grid and in fixed"),
    (dict(fixed=dict(foo=1.0)), r"fixed has unknown VFALOS parameters \['foo'\]"),
    (dict(fixed=dict(r_min=[1.0, 2.0])), r"fixed\['r_min'\]=\[1.0, 2.0\] must be a scalar"),
    (dict(fixed=dict(r_min=np.nan)), r"fixed\['r_min'\]=nan must be finite"),
    (dict(fixed=dict(beta_max=2.0)), r"beta_max=2.0 must lie in \(0.0, 1.57"),
    (dict(law="nope"), r"law='nope' is not known; choose one of \['alos'"),
    (dict(law=ul.guidance.VFALOS()), r"not an instance"),
    (dict(t_start=40.0), r"t_start=40.0 must be None or a time in \[0, duration=40.0\)"),
    (dict(eps=0.0), r"eps=0.0 must be a finite settling band > 0"),
    (dict(chunk_size=0), r"chunk_size=0 must be None or an integer >= 1"),
    (dict(chunk_size=2.5), r"chunk_size=2.5"),
    (dict(store="results.txt"), r"store='results.txt' must be None or the path of a .csv"),
    (dict(executor="pool"), r"executor='pool' must be None or a concurrent.futures"),
    (dict(progress="yes"), r"progress='yes' must be True or False"),
    (dict(scenario=SC.replace(initial=dict(y=np.array([1.0, 2.0])))),
     r"scenario has per-run \(array\) entries \[\"initial\['y'\]\"\]"),
    (dict(scenario=SC.replace(seed=np.array([1, 2]))), r"seeds=\[3, 0, 7\] and the scenario"),
]


@pytest.mark.parametrize("kw, match", BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_arguments_are_refused_before_any_run(tmp_path, counted, kw, match):
    kw = dict(kw)
    kw.setdefault("store", tmp_path / "never.csv")
    with pytest.raises(ValueError, match=match):
        run(**kw)
    assert counted.calls == []
    assert list(tmp_path.iterdir()) == []                     # the store was not touched


def test_seeds_default_to_the_scenario_seed(reference):
    t = run(seeds=None, scenario=SC.replace(seed=7), grid=dict(delta=[5.0]),
            fixed=dict(k=0.6, r_min=1.0, gamma=0.004))
    assert t["seed"].tolist() == [7]
    row = reference[(reference["k"] == 0.6) & (reference["delta"] == 5.0)
                    & (reference["gamma"] == 0.004) & (reference["seed"] == 7)]
    np.testing.assert_allclose(t[list(METRICS)].to_numpy(), row[list(METRICS)].to_numpy(),
                               rtol=0, atol=1e-9)
    t = run(seeds=None, scenario=SC.replace(seed=np.array([5, 2])), grid=dict(delta=[5.0]))
    assert t["seed"].tolist() == [5, 2]


def test_law_by_class_and_other_laws():
    a = run(law=ul.guidance.ALOS, grid=dict(delta=[4.0, 6.0]), fixed=dict(gamma=0.002))
    b = run(law="ALOS", grid=dict(delta=[4.0, 6.0]), fixed=dict(gamma=0.002))
    same(a, b)
    t = run(law="tlos", grid=dict(delta_min=[1.0, 2.0], delta_max=[4.0, 6.0]), fixed=None,
            seeds=[0])
    assert list(t.columns[:3]) == ["delta_min", "delta_max", "seed"]
    with pytest.raises(ValueError, match=r"TLOS rejects the combination delta_min=5.0, "
                                         r"delta_max=4.0.*must be >= delta_min"):
        run(law="tlos", grid=dict(delta_min=[1.0, 5.0], delta_max=[4.0, 6.0]), fixed=None)


def test_progress_bar_goes_to_stderr(capsys):
    run(progress=True, chunk_size=12)
    out = capsys.readouterr()
    assert out.out == ""
    assert "36/36" in out.err and "run/s" in out.err


def test_a_failing_run_stops_the_sweep_with_its_parameters(monkeypatch):
    class Failed:
        status = np.array([[-1, -1, 5], [-1, 12, 3]])

    def simulate(*args, **kwargs):
        raise SimulationError("run 1 became non-finite at t = 0.600 s", Failed())

    monkeypatch.setattr(sw, "simulate", simulate)
    with pytest.raises(sw.SweepError, match=r"run 1 \(k=0.2, delta=3.0, gamma=0.0, seed=0\) "
                                            r"of the VFALOS sweep failed: run 1 became"):
        run(chunk_size=2, grid=dict(k=[0.2], delta=[3.0, 5.0], gamma=[0.0]), seeds=[3, 0])
    err = sw.SweepError("message")
    assert str(pickle.loads(pickle.dumps(err))) == "message"   # travels back from workers


def test_dask_distributed_executor_gives_the_same_table(reference, tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed "
                                                            "(pip install usvlos[dask])")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        ex = client.get_executor()
        t = run(executor=ex, chunk_size=5, store=tmp_path / "dask.csv")
        same(t, reference)
        # resume through dask too: drop the last two chunks written
        store = tmp_path / "dask.csv"
        keep = manifest(store)[:-2]
        data = store.read_bytes()
        store.write_bytes(data[:keep[-1]["offset"] + keep[-1]["nbytes"]])
        lines = Path(str(store) + ".manifest").read_text().splitlines(keepends=True)
        Path(str(store) + ".manifest").write_text("".join(lines[:-2]))
        same(run(executor=ex, store=store), reference)
        assert sorted(c["index"] for c in manifest(store)) == list(range(8))
