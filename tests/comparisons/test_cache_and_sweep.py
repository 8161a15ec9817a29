"""The run cache and sweeps: computed once, keyed by what matters, never serving a partial run."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import scenes
from comparisons import cache, sweep, version

SHORT = ["time.t_end=3600", "time.output_interval=1800"]


def _scene(*extra):
    return scenes.load("straight_coast", SHORT + list(extra))


def test_second_request_is_served_from_the_cache(tmp_path):
    a = cache.get_run(_scene(), "sph", cache_dir=tmp_path)
    b = cache.get_run(_scene(), "sph", cache_dir=tmp_path)
    assert a.computed and not b.computed and a.path == b.path
    for k in ("x", "v", "p"):
        assert np.array_equal(a.result.fields[k], b.result.fields[k])
    assert b.summary == json.loads((a.path / "summary.json").read_text())
    c = cache.get_run(_scene(), "sph", cache_dir=tmp_path, force=True)
    assert c.computed


def test_key_depends_on_exactly_what_changes_the_run():
    base = cache.key(_scene(), "sph")
    assert cache.key(_scene("sph.C=0.03"), "sph") != base  # the method's numerics
    assert cache.key(_scene("wind.speed=5.0"), "sph") != base  # the physics
    assert cache.key(_scene("time.t_end=7200"), "sph") != base  # the times
    assert cache.key(_scene("dem.K1=1e6"), "sph") == base  # another method's numerics
    assert cache.key(_scene("sph.threads=1"), "sph") == base  # thread count never changes results
    assert cache.key(_scene(), "dem") != base  # the method


def test_an_older_summary_is_derived_again_from_the_snapshots_not_rerun(tmp_path):
    """Editing the code that derives summaries (metrics, gates, the arch rule) must not cost the
    hours of the runs: the key does not depend on it, and a run whose summary is older than that
    code has its summary and tables derived again from its own snapshots when it is read."""
    from comparisons.figures.common import QUICK

    scene = scenes.load("strait", [f"{k}={v}" for k, v in {**QUICK["strait"], "time.t_end": 21600}.items()])
    a = cache.get_run(scene, "sph", cache_dir=tmp_path)
    params = json.loads((a.path / "params.json").read_text())
    assert params["summary_code_version"] == version.summary_code_version()
    gates, edges = (a.path / "gates.csv").read_text(), (a.path / "edges.csv").read_text()
    # What an older summary code left: another verdict, a gate table altered, an edge table not written.
    stale = {**a.summary, "gates": {"mouth": {"arch_regime": "arch"}}}
    (a.path / "summary.json").write_text(json.dumps(stale))
    (a.path / "gates.csv").write_text(gates.replace("mouth", "gate"))
    (a.path / "edges.csv").unlink()
    (a.path / "params.json").write_text(json.dumps({**params, "summary_code_version": "0+older"}))
    assert cache.read_summary(a.path) == a.summary  # without a run
    b = cache.get_run(scene, "sph", cache_dir=tmp_path)
    assert not b.computed and b.path == a.path and b.summary == a.summary
    assert json.loads((a.path / "summary.json").read_text()) == a.summary
    assert (a.path / "gates.csv").read_text() == gates and (a.path / "edges.csv").read_text() == edges
    assert json.loads((a.path / "params.json").read_text())["summary_code_version"] == version.summary_code_version()
    assert not list(a.path.glob(".refresh.tmp-*"))


def test_run_and_summary_code_are_versioned_apart():
    assert not set(version.RUN_HARNESS) & set(version.SUMMARY_HARNESS)
    # Every harness module a run reads on its way from the scene to the snapshots is in the run's
    # version (the resource guard, budget.py, only refuses runs; it never changes one).
    import ast

    imported = set()
    for name in version.RUN_HARNESS:
        tree = ast.parse((Path(cache.__file__).parent / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                imported |= {node.module} if node.module else {a.name for a in node.names}
    assert imported - {"budget"} <= {n.removesuffix(".py") for n in version.RUN_HARNESS}


def test_folder_names_are_readable(tmp_path):
    path = cache.entry_dir(tmp_path, _scene("sph.C=0.05"), "sph", ["sph.C=0.05"])
    assert path.parent == tmp_path / "sph" / "straight_coast"
    assert path.name.startswith("C0.05-")


def test_partial_and_corrupt_entries_are_never_served(tmp_path):
    scene = _scene()
    path = cache.entry_dir(tmp_path, scene, "sph")
    # A temporary or partial folder beside the entry is not the entry.
    (path.parent / f".{path.name}.tmp-123").mkdir(parents=True)
    run = cache.get_run(scene, "sph", cache_dir=tmp_path)
    assert run.computed
    # A damaged entry is refused by name and left in place for the user to inspect.
    (path / "snapshots.npz").write_bytes(b"not a zip")
    with pytest.raises(cache.CacheError, match="corrupt") as err:
        cache.get_run(scene, "sph", cache_dir=tmp_path)
    assert str(path) in str(err.value)
    assert (path / "snapshots.npz").exists()


def test_sweep_grid_is_the_cartesian_product():
    cases = sweep.grid_cases("straight_coast", "sph", ["sph.C=0.05,0.1", "sph.eta_max=5e9,1e11"], SHORT)
    assert len(cases) == 4 and all(c.overrides[:2] == tuple(SHORT) for c in cases)
    with pytest.raises(scenes.SceneError, match="--grid"):
        sweep.grid_cases("straight_coast", "sph", ["sph.C"])


def test_sweep_runs_in_parallel_and_tabulates(tmp_path):
    cases = sweep.grid_cases("straight_coast", "sph", ["sph.C=0.05,0.1"], SHORT)
    results = sweep.run_cases(cases, jobs=2, cache_dir=tmp_path, progress=False)
    df = sweep.table(results)
    assert list(df["sph.C"]) == [0.05, 0.1]
    assert set(df["status"]) == {"ok"} and "v_mean" in df
    # Every case is cached now: the same table comes back without running anything.
    again = sweep.table(sweep.run_cases(cases, jobs=2, cache_dir=tmp_path, progress=False))
    pd.testing.assert_frame_equal(df, again)


def test_sweep_refuses_bad_cases_before_running_any(tmp_path):
    cases = sweep.grid_cases("straight_coast", "sph", ["sph.C=0.05,-1"], SHORT)
    with pytest.raises(scenes.SceneError, match="sph.C"):
        sweep.run_cases(cases, jobs=1, cache_dir=tmp_path, progress=False)
    assert not any(tmp_path.rglob("summary.json"))


def test_dask_cluster_gives_the_same_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    cases = sweep.grid_cases("straight_coast", "sph", ["sph.C=0.05,0.1"], SHORT)
    local = sweep.table(sweep.run_cases(cases, jobs=1, cache_dir=tmp_path / "local", progress=False))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        remote = sweep.table(
            sweep.run_cases(cases, cache_dir=tmp_path / "dask", progress=False, scheduler=cl.scheduler_address)
        )
    # Wall times and thread counts describe how a case ran, not what it computed.
    drop = [c for c in local.columns if "wall_time" in c or "setup_time" in c or "thread" in c or c == "folder"]
    pd.testing.assert_frame_equal(local.drop(columns=drop), remote.drop(columns=drop))


def test_cached_cases_reads_what_is_there_and_computes_nothing(tmp_path):
    done = sweep.Case("straight_coast", "sph", tuple(SHORT))
    other = sweep.Case("straight_coast", "sph", tuple(SHORT + ["sph.C=0.03"]))
    assert sweep.cached_cases([done, other], cache_dir=tmp_path) == {}
    sweep.run_cases([done], jobs=1, cache_dir=tmp_path, progress=False)
    table = sweep.cached_cases([done, other], cache_dir=tmp_path)
    assert list(table) == [done]
    path, summary = table[done]
    assert summary == json.loads((path / "summary.json").read_text())
    assert len([p for p in (tmp_path / "sph" / "straight_coast").iterdir() if not p.name.startswith(".")]) == 1


@pytest.mark.parametrize("jobs", [1, 2])
def test_case_refused_while_running_spares_the_others(tmp_path, jobs):
    """A case refused inside a worker (here: a corrupt checkpoint to resume from) reaches the caller
    as a SceneError naming it, and the sweep's other cases still run and are cached; before, the
    error did not survive pickling and broke the process pool, killing the running cases."""
    good, bad = sweep.grid_cases("straight_coast", "sph", ["sph.C=0.05,0.1"], SHORT)
    entry = cache.entry_dir(tmp_path, bad.load_scene(), bad.method, bad.overrides)
    partial = entry.parent / f".{entry.name}.partial"
    partial.mkdir(parents=True)
    (partial / "checkpoint.npz").write_bytes(b"\x00garbage")
    with pytest.raises(sweep.SweepError, match="1 of 2 cases refused") as info:
        sweep.run_cases([bad, good], jobs=jobs, cache_dir=tmp_path, progress=False)
    assert info.value.value == [bad.label] and "checkpoint" in str(info.value)
    assert set(sweep.cached_cases([bad, good], cache_dir=tmp_path)) == {good}
    assert (partial / "checkpoint.npz").read_bytes() == b"\x00garbage"  # kept, as the CLI keeps it
