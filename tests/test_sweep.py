"""Parameter sweeps: order, equality with direct batches, chunking, executors, store, resume."""

import concurrent.futures as cf
import errno
import importlib
import itertools
import json
import os
import pickle
import re
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import usvlos as ul
from usvlos.metrics import METRICS
from usvlos.simulate import METRIC_COLUMNS, SimulationError

sw = importlib.import_module("usvlos.sweep")   # the module (ul.sweep may be the function)
store_mod = importlib.import_module("usvlos._sweep_store")   # the sweep's CSV store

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
        if counted.interrupt is not None and counted.interrupt(len(calls), args[-1]):
            raise KeyboardInterrupt
        return real(*args)

    counted.interrupt = None                        # (calls so far, first run) -> Ctrl-C?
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


@pytest.mark.slow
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
    assert sorted(counted.calls) == []
    pd.testing.assert_frame_equal(again, reference, check_exact=True)


def test_an_interrupted_sweep_resumes_and_computes_only_the_missing_chunks(reference,
                                                                           tmp_path, counted):
    store = tmp_path / "s.csv"
    counted.interrupt = lambda n, run: run == 20              # Ctrl-C during the third chunk
    with pytest.raises(KeyboardInterrupt):
        run(store=store, chunk_size=10)
    assert [c["index"] for c in manifest(store)] == [0, 1]
    counted.interrupt = None
    counted.calls.clear()
    t = run(store=store)
    assert sorted(counted.calls) == [20, 30]                          # chunks 2 and 3 only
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
    assert sorted(counted.calls) == [30]
    same(t, reference)

    store.write_bytes(data + b"31,0.2,3.0,0.0,3,1.5")        # a chunk in flight, not in manifest
    counted.calls.clear()
    with pytest.warns(UserWarning, match="bytes of an incomplete chunk"):
        t = run(store=store)
    assert sorted(counted.calls) == []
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
    assert sorted(counted.calls) == [10, 20, 30]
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
    assert sorted(counted.calls) == []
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
    (dict(grid=dict(k=["0.3"])), r"grid\['k'\]=\['0.3'\] must be a 1-D sequence of real numbers; "
                                 r"\['0.3'\] is not \(booleans and strings"),
    (dict(grid=dict(k=np.array(["0.3", "0.5"]))), r"grid\['k'\].*\['0.3'\] is not"),
    (dict(grid=dict(k=[True, 0.5])), r"grid\['k'\]=\[True, 0.5\].*\[True\] is not"),
    (dict(grid=dict(k=np.array([True, False]))), r"\[True, False\] are not"),
    (dict(grid=dict(k=[0.3, None])), r"\[None\] is not"),
    (dict(grid=dict(k={0.3, 0.5})), r"grid\['k'\]=\{0.3, 0.5\} must be a 1-D sequence of numbers "
                                    r"\(a list, tuple, range or array, in the order"),
    (dict(grid=dict(k=range(10 ** 20))), r"grid\['k'\] has 100,000,000,000,000,000,000 values"),
    (dict(grid=dict(k=np.linspace(0.1, 1, 10 ** 4), delta=np.linspace(1, 9, 10 ** 4))),
     r"the grid = 10000 k x 10000 delta = 100,000,000 runs; their table would need about "
     r"[0-9.]+ GiB, more than 50% of this machine's"),
    (dict(grid=dict(k=np.linspace(0.1, 1, 10 ** 3), delta=np.linspace(1, 9, 10 ** 3)),
          seeds=range(1000)),
     r"seeds=range\(0, 1000\) has 1,000 values; at most [0-9]+ fit: a sweep's table is held"),
    (dict(fixed=dict(r_min=True)), r"fixed\['r_min'\]=True must be a real number, not a boolean"),
    (dict(law="tlos", grid=dict(delta_min=[1.0]), fixed=dict(arc_min=1.0)),
     r"fixed\['arc_min'\]=1.0: arc_min is an on/off parameter of TLOS; give True or False"),
    (dict(law="tlos", grid=dict(arc_min=[1.0, 0.0]), fixed=None),
     r"grid\['arc_min'\]=\[1.0, 0.0\]: arc_min is an on/off parameter of TLOS; its values must "
     r"be True or False"),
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
    # hostile seeds: never an OverflowError, never a silent acceptance
    (dict(seeds=range(0, 10 ** 20)), r"seeds=range\(0, 100000000000000000000\) has "
                                      r"100,000,000,000,000,000,000 values; at most [0-9,]+ fit"),
    (dict(seeds=range(0, 2 ** 52)), r"seeds=range\(0, 4503599627370496\) has "
                                     r"4,503,599,627,370,496 values"),
    (dict(seeds=range(2 ** 53 - 2, 2 ** 53 + 1)), r"seeds=range.* spans 9007199254740990 to "
                                                  r"9007199254740992; allowed: integers 0 <= seed"),
    (dict(seeds=range(-1, 3)), r"seeds=range\(-1, 3\) spans -1 to 2"),
    (dict(seeds=range(5, 5)), r"seeds=range\(5, 5\) is empty"),
    (dict(seeds=[2 ** 64]), r"seeds has \[18446744073709551616\]; allowed"),
    (dict(seeds=[2 ** 63]), r"seeds has \[9223372036854775808\]"),
    (dict(seeds=np.array([2 ** 63], dtype=np.uint64)),
     r"seeds has \[np.uint64\(9223372036854775808"),
    (dict(seeds=-3), r"seeds has \[-3\]"),
    (dict(seeds=np.array([1.0, 2.0])), r"seeds has dtype float64"),
    (dict(seeds=np.array([True])), r"seeds has dtype bool"),
    (dict(seeds=[np.float64(2.0)]), r"seeds has \[np.float64\(2.0\)\]"),
    (dict(seeds={1, 2}), r"seeds=\{1, 2\} must be an ordered 1-D sequence"),
    (dict(seeds={1: 2}), r"seeds=\{1: 2\} must be an ordered"),
    (dict(seeds=2.0), r"seeds=2.0 must be a 1-D sequence"),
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
    assert sorted(counted.calls) == []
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


@pytest.mark.slow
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


# ----------------------------------------------------------------------------------------
# The store's format: metadata once, an append-only manifest, rows as pandas writes them

REPO = Path(__file__).resolve().parents[1]


def test_the_metadata_is_written_once_and_the_manifest_only_grows(reference, tmp_path,
                                                                  monkeypatch, counted):
    replaced, synced = [], []
    real_replace, real_fsync = store_mod._replace_file, store_mod.os.fsync
    monkeypatch.setattr(store_mod, "_replace_file", lambda p, d: (replaced.append(p.name),
                                                                  real_replace(p, d)))
    monkeypatch.setattr(store_mod.os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    monkeypatch.setattr(store_mod, "_FSYNC_SECONDS", 1e9)     # only at creation and the end
    store = tmp_path / "s.csv"
    counted.interrupt = lambda n, run: run == 19              # the 20th of 36 chunks
    with pytest.raises(KeyboardInterrupt):
        run(store=store, chunk_size=1)                        # 36 chunks
    assert replaced == ["s.csv.manifest", "s.csv.meta.json"]  # once each, at creation
    # creation: manifest and metadata (file and folder each), the header; Ctrl-C: rows and
    # manifest; whatever the number of chunks
    assert len(synced) == 7
    meta = (tmp_path / "s.csv.meta.json").read_bytes()
    rows = manifest(store)
    assert [c["index"] for c in rows] == list(range(19))
    data = store.read_bytes()
    end = len(data.split(b"\n", 1)[0]) + 1
    for c in rows:                                            # contiguous, hashed, sized
        assert c["offset"] == end and c["rows"] == 1
        assert c["sha256"] == store_mod.hashlib.sha256(data[end:end + c["nbytes"]]).hexdigest()
        end += c["nbytes"]
    assert end == len(data)
    replaced.clear()
    counted.interrupt = None
    counted.calls.clear()
    t = run(store=store)
    assert sorted(counted.calls) == list(range(19, 36))
    assert replaced == [] and (tmp_path / "s.csv.meta.json").read_bytes() == meta
    assert [c["index"] for c in manifest(store)] == list(range(36))
    same(t, reference)
    monkeypatch.setattr(store_mod, "_FSYNC_SECONDS", 0.0)     # fsync after every chunk
    synced.clear()
    run(store=tmp_path / "every.csv", chunk_size=4)
    assert len(synced) == 5 + 2 * 9


def test_a_damaged_manifest_is_cut_at_its_last_whole_record(reference, tmp_path, counted):
    store = tmp_path / "s.csv"
    mpath = Path(str(store) + ".manifest")
    run(store=store, chunk_size=10)
    data, lines = store.read_bytes(), mpath.read_bytes().splitlines(keepends=True)

    mpath.write_bytes(b"".join(lines[:-1]) + lines[-1][:40])   # killed inside the last line
    counted.calls.clear()
    with pytest.warns(UserWarning, match=r"discarding \d+ bytes of an incomplete chunk"):
        t = run(store=store)
    assert sorted(counted.calls) == [30]
    assert store.read_bytes() == data and mpath.read_bytes() == b"".join(lines)
    same(t, reference)

    mpath.write_bytes(b"".join(lines[:2]) + b'{"index":1,"offset":"x"}\n' + b"".join(lines[3:]))
    counted.calls.clear()                                     # a bad record: cut from there
    with pytest.warns(UserWarning, match=r"bytes of an incomplete chunk"):
        t = run(store=store)
    assert sorted(counted.calls) == [10, 20, 30]
    same(t, reference)

    mpath.unlink()                                            # lost: every row is recomputed
    counted.calls.clear()
    with pytest.warns(UserWarning, match=r"bytes of an incomplete chunk"):
        run(store=store)
    assert sorted(counted.calls) == [0, 10, 20, 30]
    assert store.read_bytes() == data and mpath.read_bytes() == b"".join(lines)

    # killed after the metadata, before the header: resumed without a word
    store.write_bytes(b"")
    mpath.write_bytes(lines[0])
    counted.calls.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        same(run(store=store), reference)
    assert store.read_bytes() == data


@pytest.mark.slow
def test_ctrl_c_stops_a_sweep_on_threads_and_it_resumes(reference, tmp_path):
    """A real SIGINT (Ctrl-C) to a sweep whose chunks run on two threads: it stops with
    KeyboardInterrupt soon, the store holds whole chunks in chunk order, and the resumed
    sweep equals the reference."""
    store = tmp_path / "c.csv"
    mpath = Path(str(store) + ".manifest")
    script = ("import sys, time\n"
              f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
              "import test_sweep as t\n"
              "real = t.sw._run_chunk\n"
              "def job(*args):\n"
              "    time.sleep(0.05)\n"
              "    return real(*args)\n"
              "t.sw._run_chunk = job\n"
              "t.sw._chunk_threads = lambda n: 2\n"
              "t.run(store=sys.argv[1], chunk_size=1)\n")
    proc = subprocess.Popen([sys.executable, "-c", script, str(store)],
                            stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if mpath.exists() and mpath.read_bytes().count(b"\n") > 4:
                break
            time.sleep(0.002)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode != 0 and b"KeyboardInterrupt" in err
    indices = [c["index"] for c in manifest(store)]
    assert 4 <= len(indices) < N_RUNS and indices == list(range(len(indices)))
    same(run(store=store), reference)


@pytest.mark.slow
def test_sigkill_at_any_moment_leaves_a_store_that_resumes(reference, tmp_path):
    """A real ``kill -9`` of a sweep writing its store, at three moments; each time the
    resumed sweep equals the reference and the manifest names every chunk once."""
    script = ("import sys, time\n"
              f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
              "import test_sweep as t\n"
              "real = t.sw._run_chunk\n"
              "def job(*args):\n"          # 10 ms more a chunk: room for the poll below
              "    time.sleep(0.01)\n"
              "    return real(*args)\n"
              "t.sw._run_chunk = job\n"
              "t.run(store=sys.argv[1], chunk_size=1)\n")
    for i, after in enumerate((1, 6, 12)):
        store = tmp_path / f"k{i}.csv"
        mpath = Path(str(store) + ".manifest")
        proc = subprocess.Popen([sys.executable, "-c", script, str(store)],
                                stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and proc.poll() is None:
                if mpath.exists() and mpath.read_bytes().count(b"\n") > after:
                    break
                time.sleep(0.002)
            proc.kill()
        finally:
            proc.wait()
        assert proc.returncode == -9, "the sweep ended before it was killed"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)      # an incomplete chunk, maybe
            t = run(store=store)
        same(t, reference)
        indices = [c["index"] for c in manifest(store)]
        assert sorted(indices) == list(range(N_RUNS)) and indices[:after] == list(range(after))


def test_rows_are_written_exactly_as_pandas_writes_them():
    rng = np.random.default_rng(5)
    edge = [np.nan, np.inf, -np.inf, 0.0, -0.0, 5e-324, 1e-300, 1e16, 1e22, 0.1, 1 / 3,
            123456789.125, -2.5e-5, 2.0 ** 53, 1.7976931348623157e308]
    n = 400
    frame = pd.DataFrame({
        "run": np.arange(n, dtype=np.int64) * 10 ** 9,
        "k": rng.choice(edge, n),                             # few distinct: formatted once
        "seed": rng.integers(0, 2 ** 53, n),
        "x": rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n),   # all distinct
        "y": np.where(rng.random(n) < 0.3, np.nan, rng.random(n)),
        "z": np.tile([0.0, -0.0], n // 2),                    # -0.0 stays -0.0
    })
    data = store_mod._csv_bytes(frame)
    assert data == frame.to_csv(header=False, index=False, lineterminator="\n").encode()
    for part in (frame[["run", "seed"]], frame[["x"]], frame[["y", "run"]],
                 pd.DataFrame({"u": np.array([0, 2 ** 64 - 1], dtype=np.uint64)}), frame[:0],
                 pd.DataFrame({"i": np.array([2 ** 63 - 1, -2 ** 63, -1, 2 ** 53 + 1]),
                               "x": [np.inf, -0.0, 1e-7, np.nan]})):
        assert store_mod._csv_bytes(part) == part.to_csv(header=False, index=False,
                                                  lineterminator="\n").encode()
    with pytest.raises(TypeError, match="a column of dtype bool"):   # pandas: True, not 1.0
        store_mod._csv_bytes({"run": np.arange(2), "ok": np.array([True, False])})
    back = pd.read_csv(store_mod.io.BytesIO(data), header=None, names=list(frame.columns),
                       dtype={c: ("int64" if c in ("run", "seed") else "float64")
                              for c in frame.columns})
    for c in frame.columns:                                   # exact, to the bit
        assert np.array_equal(back[c].to_numpy().view(np.int64),
                              frame[c].to_numpy().view(np.int64)), c


def test_the_repository_store_is_format_2_and_intact():
    """data/sweeps/vfalos_4d_uturn.csv (notebook 03, usvlos.paper.sweep_figures): converted
    from format 1 with its rows byte for byte unchanged; they are what this store writes."""
    store = REPO / "data" / "sweeps" / "vfalos_4d_uturn.csv"
    meta = json.loads(Path(str(store) + ".meta.json").read_text())
    assert (meta["format"], meta["format_version"]) == sw.STORE_FORMAT and "chunks" not in meta
    assert meta["fingerprint"] == store_mod._fingerprint(meta["description"])
    data = store.read_bytes()
    header = (",".join(meta["columns"]) + "\n").encode()
    assert data.startswith(header)
    records = manifest(store)
    assert sorted(c["index"] for c in records) == list(range(meta["n_chunks"]))
    end = len(header)
    for c in records:
        assert c["offset"] == end
        assert store_mod.hashlib.sha256(data[end:end + c["nbytes"]]).hexdigest() == c["sha256"]
        end += c["nbytes"]
    assert end == len(data)
    table = pd.read_csv(store, dtype={"run": "int64", "seed": "int64"})
    assert len(table) == meta["n_runs"] == 6 ** 4
    assert store_mod._csv_bytes(table) == data[len(header):]


def to_format_1(store):
    """Rewrite a store in format 1 (the manifest inside the metadata, as usvlos wrote it)."""
    meta_path = Path(str(store) + ".meta.json")
    meta = json.loads(meta_path.read_text())
    meta["format_version"] = 1
    del meta["manifest_file"]
    meta["chunks"] = manifest(store)
    meta_path.write_text(json.dumps(meta, indent=1))
    Path(str(store) + ".manifest").unlink()
    return meta


def test_a_format_1_store_is_read_and_converted_when_it_must_be_written(reference, tmp_path,
                                                                        counted):
    store = tmp_path / "old.csv"
    run(store=store, chunk_size=10)
    data, lines = store.read_bytes(), Path(str(store) + ".manifest").read_bytes()
    meta = to_format_1(store)
    files = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    counted.calls.clear()
    t = run(store=store)                                      # complete: read as it is
    assert sorted(counted.calls) == []
    pd.testing.assert_frame_equal(t, reference, check_exact=True)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == files

    last = meta["chunks"].pop()                               # incomplete: converted, resumed
    Path(str(store) + ".meta.json").write_text(json.dumps(meta, indent=1))
    store.write_bytes(data[:last["offset"]])
    t = run(store=store)
    assert sorted(counted.calls) == [30]
    same(t, reference)
    new = json.loads(Path(str(store) + ".meta.json").read_text())
    assert new["format_version"] == 2 and "chunks" not in new
    assert new["fingerprint"] == meta["fingerprint"]
    assert store.read_bytes() == data and Path(str(store) + ".manifest").read_bytes() == lines


def test_a_store_of_an_unknown_format_is_refused(tmp_path, counted):
    store = tmp_path / "s.csv"
    run(store=store, chunk_size=12)
    meta_path = Path(str(store) + ".meta.json")
    meta = json.loads(meta_path.read_text())
    meta["format_version"] = 99
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"metadata s.csv.meta.json is not a readable "
                                         r"usvlos.sweep.csv v1 or v2 file \(it says "
                                         r"'usvlos.sweep.csv' v99\); delete"):
        run(store=store)
    assert len(counted.calls) == 3


# ----------------------------------------------------------------------------------------
# Read-only stores, store paths

WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC


@pytest.mark.parametrize("code", [errno.EROFS, errno.EACCES])
def test_a_complete_store_is_read_without_write_access(reference, tmp_path, monkeypatch,
                                                       counted, code):
    """A read-only file system (EROFS) or another user's store (EACCES): ``os.open`` refuses
    every write flag, as it would there (root ignores permission bits, so the test refuses
    them itself)."""
    store = tmp_path / "s.csv"
    run(store=store, chunk_size=10)
    files = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    real_open = os.open
    opened = []

    def read_only_open(path, flags, *args, **kwargs):
        opened.append((Path(path).name, flags))
        if flags & WRITE_FLAGS:
            raise OSError(code, os.strerror(code), str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(store_mod.os, "open", read_only_open)
    counted.calls.clear()
    t = run(store=store)
    assert sorted(counted.calls) == []
    pd.testing.assert_frame_equal(t, reference, check_exact=True)
    assert ("s.csv", os.O_RDONLY) in opened
    assert not any(flags & WRITE_FLAGS for _, flags in opened)

    monkeypatch.setattr(store_mod.os, "open", real_open)             # an incomplete store must be
    store.write_bytes(files["s.csv"][:-25])                   # written: a clear refusal
    files = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    monkeypatch.setattr(store_mod.os, "open", read_only_open)
    with pytest.raises(ValueError, match=re.escape(f"store={str(store)!r} needs to be written "
                                                   "(it holds 3 of its 4 chunks) but cannot be: "
                                                   f"{os.strerror(code)}")):
        run(store=store)
    with pytest.raises(ValueError, match=r"new.csv' cannot be created: " + os.strerror(code)):
        run(store=tmp_path / "new.csv")
    assert sorted(counted.calls) == []
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == files


@pytest.mark.skipif(os.geteuid() == 0 if hasattr(os, "geteuid") else True,
                    reason="root ignores file permissions")
def test_a_complete_store_in_a_read_only_folder_is_read(reference, tmp_path):
    store = tmp_path / "ro" / "s.csv"
    run(store=store, chunk_size=10)
    for p in store.parent.iterdir():
        p.chmod(0o444)
    store.parent.chmod(0o555)
    try:
        pd.testing.assert_frame_equal(run(store=store), reference, check_exact=True)
    finally:
        store.parent.chmod(0o755)


def test_readers_share_a_complete_store(reference, tmp_path):
    store = tmp_path / "s.csv"
    run(store=store, chunk_size=10)
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import fcntl, os, sys, time\n"
         f"fd = os.open({str(store)!r}, os.O_RDONLY)\n"
         "fcntl.lockf(fd, fcntl.LOCK_SH)\n"
         "print('locked', flush=True)\n"
         "time.sleep(60)\n"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        pd.testing.assert_frame_equal(run(store=store), reference, check_exact=True)
        store.write_bytes(store.read_bytes()[:-25])          # to resume, it must wait
        with pytest.raises(ValueError, match="is being written by another sweep, or read"):
            run(store=store)
    finally:
        holder.kill()
        holder.wait()


def test_store_paths_that_are_folders_or_under_a_file_are_refused(tmp_path, counted):
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(ValueError, match=r"d.csv' is a directory; a store is the path of a "
                                         r"\.csv file"):
        run(store=tmp_path / "d.csv")
    (tmp_path / "m.csv.meta.json").mkdir()
    with pytest.raises(ValueError, match=r"m.csv.meta.json' is a directory"):
        run(store=tmp_path / "m.csv")
    (tmp_path / "file").write_text("x")
    for store in (tmp_path / "file" / "s.csv", tmp_path / "file" / "a" / "b" / "s.csv"):
        with pytest.raises(ValueError, match=re.escape(f"store={str(store)!r}: "
                                                       f"{str(tmp_path / 'file')!r} is a file, "
                                                       "not a folder")):
            run(store=store)
    assert sorted(counted.calls) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.csv", "file", "m.csv.meta.json"]


# ----------------------------------------------------------------------------------------
# Large sweeps, on/off parameters

def test_a_large_sweep_warns_of_its_size_and_time_before_it_starts(counted):
    counted.interrupt = lambda n, run: n >= 3                 # stop at the first chunk
    grid = dict(k=np.linspace(0.1, 1.0, 50), delta=np.linspace(2.0, 9.0, 50))
    with pytest.warns(UserWarning, match=(
            r"a large sweep: grid x seeds = 50 k x 50 delta x 2000 seeds = 5,000,000 runs of "
            r"801 steps \(4.0[01]e\+09 run-steps\), a table of about [0-9,]+ MiB; estimated "
            r"([0-9.]+) (min|h) in this process \(measured on 249 of its runs here: "
            r"([0-9.]+) us per run-step\)")) as record:
        with pytest.raises(KeyboardInterrupt):
            run(grid=grid, seeds=range(2000), fixed=dict(r_min=1.0, gamma=0.002))
    # the calibration (one run, then 249 x 801 <= 200,000 run-steps) came before any chunk
    assert counted.calls[:2] == [0, 0] and len(counted.calls) >= 3
    message = str(record[0].message)
    cost = float(re.search(r"([0-9.]+) us per run-step", message).group(1)) * 1e-6
    value, unit = re.search(r"estimated ([0-9.]+) (min|h)", message).groups()
    minutes = float(value) * (60 if unit == "h" else 1)
    assert minutes == pytest.approx(5e6 * 801 * cost / 60, rel=0.001, abs=3.0)   # 0.1 h shown
    assert 0.01e-6 < cost < 50e-6                             # s per run-step, any machine
    counted.interrupt = None
    counted.calls.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")                        # a small sweep: no warning,
        run(grid=dict(delta=[4.0]), seeds=[0])                # no calibration
    assert sorted(counted.calls) == [0]


def test_a_sweep_the_calibration_finds_short_is_not_announced(counted, monkeypatch):
    monkeypatch.setattr(sw, "_RUN_STEP_SECONDS", 1.0)         # the screen says: calibrate
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run(chunk_size=12)
    assert sorted(counted.calls) == [0, 0, 0, 12, 24]                 # 1 run, then all 36 timed


def test_an_on_off_parameter_is_swept_as_booleans():
    t = run(law="tlos", grid=dict(arc_min=[True, False]), fixed=None, seeds=[0])
    assert t["arc_min"].tolist() == [1.0, 0.0]
    for flag, row in zip((True, False), t.itertuples()):
        one = ul.simulate(SC.replace(seed=0), ul.guidance.TLOS(arc_min=flag),
                          columns=METRIC_COLUMNS).metrics(t_start=5.0, eps=0.5)
        np.testing.assert_allclose(row.iae, one["iae"].iloc[0], rtol=0, atol=1e-9)
    assert t["iae"].iloc[0] != t["iae"].iloc[1]


@pytest.mark.parametrize("args, match", [
    (("uturn", 10), r"scenario='uturn' must be a usvlos Scenario"),
    ((SC, 0), r"n_runs=0 must be an integer >= 1"),
    ((SC, 2.0), r"n_runs=2.0 must be an integer"),
    ((SC, True), r"n_runs=True must be an integer"),
])
def test_default_chunk_size_refuses_bad_arguments(args, match):
    with pytest.raises(ValueError, match=match):
        sw.default_chunk_size(*args)
    assert sw.default_chunk_size(SC, 100_000) == 2000         # 801 steps: the 2000-run cap


def test_a_store_whose_manifest_cannot_be_written_is_refused_clearly(tmp_path, monkeypatch):
    real_open = os.open

    def no_manifest(path, flags, *args, **kwargs):
        if str(path).endswith(".manifest") and flags & WRITE_FLAGS:
            raise OSError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(store_mod.os, "open", no_manifest)
    with pytest.raises(ValueError, match=r"s.csv': 's.csv.manifest' cannot be written: "
                                         r"Permission denied"):
        run(store=tmp_path / "s.csv", grid=dict(delta=[4.0]), seeds=[0])


def test_floats_are_spelled_as_repr_with_or_without_orjson(monkeypatch):
    """The store's rows are formatted by orjson where it spells a float as repr does, and by
    repr elsewhere: the bytes do not depend on whether orjson is installed."""
    rng = np.random.default_rng(7)
    exps = np.arange(-330, 308)                  # every decimal magnitude, subnormals too
    a = (1.0 + 8.9 * rng.random(exps.size * 8)) * 10.0 ** np.repeat(exps, 8).astype(float)
    with np.errstate(over="ignore"):             # rounding the largest: inf, also a case
        rounded = np.round(a, 3)
    a = np.concatenate([a, -a, rounded, 10.0 ** exps.astype(float), [
        0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, -5e-324, 1.7976931348623157e308, 0.1, 1e16,
        1e-4, np.nextafter(1e-4, 0.0), 1e-5, 1e-10, np.nextafter(1e-10, 0.0), 123456789.0]])
    want = "".join(("" if x != x else repr(x)) + "\n" for x in a.tolist()).encode()
    csv = importlib.import_module("usvlos._csv")
    assert csv._orjson is not None                                # a dependency of usvlos
    assert store_mod._csv_bytes({"v": a}) == want
    ordered = a.copy()
    rng.shuffle(a)                               # odd values spread over rows and blocks
    frame = pd.DataFrame({"run": np.arange(a.size), "v": a, "w": a[::-1].copy(),
                          "seed": np.arange(a.size) * 7, "u": np.roll(a, 3),
                          "x": np.roll(a, 11)})
    fast = store_mod._csv_bytes(frame)
    assert fast == frame.to_csv(header=False, index=False, lineterminator="\n").encode()
    assert store_mod._csv_bytes({c: frame[c].to_numpy() for c in frame.columns}) == fast
    monkeypatch.setattr(csv, "_orjson", None)
    assert store_mod._csv_bytes({"v": ordered}) == want and store_mod._csv_bytes(frame) == fast


def test_chunks_run_on_threads_are_written_in_chunk_order(reference, tmp_path, monkeypatch,
                                                          counted):
    """Without an executor, the chunks run one per core at a time; the store still gets them
    in chunk order, so that the same sweep writes the same bytes."""
    monkeypatch.setattr(sw.numba, "get_num_threads", lambda: 2)
    assert [sw._chunk_threads(n) for n in (1, 3, 4, 100)] == [1, 1, 2, 2]
    threads = set()
    counted_job = sw._run_chunk

    def job(*args):
        threads.add((threading.current_thread().name, args[-2]))   # (thread, parallel)
        return counted_job(*args)

    monkeypatch.setattr(sw, "_run_chunk", job)
    a = run(store=tmp_path / "a.csv", chunk_size=5)
    b = run(store=tmp_path / "b.csv", chunk_size=5)
    same(a, reference)
    same(b, reference)
    assert len(threads) >= 2 and {p for _, p in threads} == {False}   # pool threads, 1 core each
    assert sorted(counted.calls) == sorted(list(range(0, N_RUNS, 5)) * 2)   # each chunk twice
    assert [c["index"] for c in manifest(tmp_path / "a.csv")] == list(range(8))
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert (tmp_path / "a.csv.manifest").read_bytes() == (tmp_path / "b.csv.manifest").read_bytes()
