"""Runs that would exhaust the machine are refused before they start (issue 15)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import scenes
from comparisons import budget, runner, sweep
from comparisons.methods import simulation_class

# The slips of issue 15: kilometres meant, metres read.
SLIPS = [
    ("corner_coast", "sph", ["ice.spacing=7.1"]),
    ("corner_coast", "dem", ["ice.floe_diameter=[4,10]"]),
    ("corner_coast", "grid", ["grid.dx=7.1"]),
]

# Runs the command in a fresh wrapper process, so that RUSAGE_CHILDREN sees only the command.
WRAPPER = r"""
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
proc = subprocess.run(sys.argv[1:], capture_output=True, text=True)
wall = time.perf_counter() - t0
usage = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"rc": proc.returncode, "stderr": proc.stderr, "stdout": proc.stdout, "wall_s": wall,
                  "cpu_s": usage.ru_utime + usage.ru_stime, "peak_bytes": usage.ru_maxrss * 1024}))  # Linux: kB
"""


def _tree(path):
    """Every file under ``path`` with its size, mtime and bytes."""
    out = {}
    for root, _, files in os.walk(path):
        for f in files:
            p = os.path.join(root, f)
            st_ = os.stat(p)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, path)] = (st_.st_size, st_.st_mtime_ns, fh.read())
    return out


@pytest.mark.parametrize("scene,method,sets", SLIPS)
def test_unit_slips_are_refused_fast_small_and_touch_nothing(tmp_path, scene, method, sets):
    # An earlier run's folder given as --out, and a cache folder: neither may change.
    out = tmp_path / "earlier_run"
    out.mkdir()
    (out / "params.json").write_text('{"earlier": true}\n')
    (out / "snapshots.npz").write_bytes(b"not really")
    (tmp_path / ".broken-ice-cache").mkdir()
    before = _tree(tmp_path)
    cmd = [sys.executable, "-m", "comparisons.cli", "run", scene, "--method", method, "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.run(
        [sys.executable, "-c", WRAPPER] + cmd, capture_output=True, text=True, cwd=tmp_path, timeout=120
    )
    res = json.loads(proc.stdout)
    assert res["rc"] == 2, res["stderr"][-2000:]
    err = res["stderr"]
    assert err.count("broken-ice: error:") == 1 and "Traceback" not in err
    # The count, the estimate, what the machine has, the key that raises the cap, the hint.
    assert "would need 8." in err and ("particles" in err or "floes" in err or "cells" in err)
    assert "of memory" in err and "this machine has" in err
    assert "--set run.max_memory_gb=" in err
    assert "Scene lengths are in metres" in err
    assert res["peak_bytes"] < 500e6, res["peak_bytes"]
    # Within 5 s: of CPU time, which other jobs on a shared machine do not stretch (1.4-2.7 s of
    # wall time measured on a quiet one); building the lattice or the floes would take minutes.
    assert res["cpu_s"] < 5.0, res["cpu_s"]
    assert res["wall_s"] < 60.0, res["wall_s"]
    assert _tree(tmp_path) == before


def test_the_metres_hint_names_only_lengths_a_thousand_times_too_small():
    scene = scenes.load("corner_coast")
    assert "kilometres meant? then --set ice.spacing=7100" in scenes.limits.metres_hint(scene, {"ice.spacing": 7.1})
    assert scenes.limits.metres_hint(scene, {"ice.spacing": 700.0}) == ""
    assert "[4000, 10000]" in scenes.limits.metres_hint(scene, {"ice.floe_diameter": (4.0, 10.0)})


def test_a_lattice_too_large_is_refused_by_the_scene_itself():
    # Without the harness's precheck the scene still refuses to build 1.25e10 sites.
    with pytest.raises(scenes.ResourceError, match="lattice sites") as err:
        scenes.load("straight_coast", ["ice.spacing=1"])
    assert err.value.field == "run.max_memory_gb"
    assert "Scene lengths are in metres" in str(err.value)


def _cap_sets(demand, memory_factor, hours_factor):
    return [
        f"run.max_memory_gb={demand.bytes / 1e9 * memory_factor!r}",
        f"run.max_hours={demand.seconds / 3600 * hours_factor!r}",
    ]


@pytest.mark.parametrize("method", ["sph", "dem"])
def test_a_scene_just_under_the_cap_runs_and_just_over_is_refused(method):
    base = ["time.t_end=1800", "time.output_interval=900"]
    demand = budget.estimate(scenes.load("straight_coast", base), method)
    under = scenes.load("straight_coast", base + _cap_sets(demand, 1.01, 1.01))
    result = runner.execute(under, method)
    assert result.status == "ok" and result.t[-1] == 1800.0
    for mem, hours, key in ((0.99, 1.01, "run.max_memory_gb"), (1.01, 0.99, "run.max_hours")):
        with pytest.raises(scenes.ResourceError) as err:
            budget.load("straight_coast", base + _cap_sets(demand, mem, hours), method)
        assert err.value.field == key
        # runner.execute checks too (the Python path), before building anything.
        with pytest.raises(scenes.ResourceError):
            runner.execute(scenes.load("straight_coast", base + _cap_sets(demand, mem, hours)), method)


def _allocated(sim) -> int:
    """Bytes of the numpy arrays a simulation holds (attributes, and tuples of them)."""
    total = 0
    for v in vars(sim).values():
        items = v if isinstance(v, tuple) else (v,)
        total += sum(a.nbytes for a in items if isinstance(a, np.ndarray))
    return total


# Small caps keep every scene that passes small and quick; the scene either is refused with the
# message, or is built and steps, holding no more than its estimate.
TEST_CAPS = ["run.max_memory_gb=0.3", "run.max_hours=0.001"]


def _refused_or_runs(name, method, sets):
    try:
        scene = budget.load(name, sets + TEST_CAPS, method)
    except scenes.ResourceError as err:
        text = str(err)
        assert "would need" in text and "--set run.max_" in text
        return "refused"
    demand = budget.check(scene, method)
    sim = simulation_class(method)(scene, scene.numerics(method))
    assert sim.n <= demand.count
    if method != "pymunk":  # pymunk's bodies live in Chipmunk's memory, not in numpy arrays
        assert _allocated(sim) <= demand.bytes
    sim.advance(scene.time.t_end, 2)
    assert sim.status == "ok" and sim.steps == 2
    return "ran"


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spacing=st.floats(min_value=0.5, max_value=5.6e4))
def test_any_spacing_is_refused_with_the_message_or_runs(spacing):
    _refused_or_runs("straight_coast", "sph", [f"ice.spacing={spacing!r}", "time.t_end=3600"])


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    d_min=st.floats(min_value=0.5, max_value=6000.0),
    ratio=st.floats(min_value=1.0, max_value=3.0),
    method=st.sampled_from(["dem", "pymunk"]),
)
def test_any_floe_size_is_refused_with_the_message_or_runs(d_min, ratio, method):
    sets = [
        f"ice.floe_diameter=[{d_min!r}, {d_min * ratio!r}]",
        "ice.concentration=0.6",
        "time.t_end=3600",
        "time.output_interval=3600",
    ]
    _refused_or_runs("free_drift", method, sets)


def test_both_outcomes_occur():
    """The property tests above see both refusals and runs on their ranges."""
    assert _refused_or_runs("straight_coast", "sph", ["ice.spacing=70", "time.t_end=3600"]) == "refused"
    assert _refused_or_runs("straight_coast", "sph", ["ice.spacing=14000", "time.t_end=3600"]) == "ran"
    assert _refused_or_runs("free_drift", "dem", ["ice.floe_diameter=[40, 100]", "ice.concentration=0.6"]) == "refused"
    assert (
        _refused_or_runs(
            "free_drift",
            "dem",
            [
                "ice.floe_diameter=[4000, 6000]",
                "ice.concentration=0.6",
                "time.t_end=3600",
                "time.output_interval=3600",
            ],
        )
        == "ran"
    )


def test_a_sweep_checks_every_case_before_any_starts(tmp_path):
    cases = sweep.grid_cases("straight_coast", "sph", ["ice.spacing=7000,7.1"], ["time.t_end=3600"])
    with pytest.raises(scenes.ResourceError, match="ice.spacing = 7.1 m"):
        sweep.run_cases(cases, jobs=1, cache_dir=tmp_path, progress=False)
    assert list(tmp_path.iterdir()) == []  # the good case did not run either


def test_figures_check_every_case_before_drawing(tmp_path, monkeypatch):
    from comparisons import figures
    from comparisons.figures import fig05_initial_straight as fig

    monkeypatch.setattr(fig, "cases", lambda quick: [sweep.Case("straight_coast", "sph", ("ice.spacing=7.1",))])
    with pytest.raises(scenes.ResourceError):
        figures.draw_all(
            tmp_path / "figs", only=["fig05_initial_straight"], cache_dir=tmp_path / "cache", progress=False
        )
    assert not (tmp_path / "figs").exists() and not (tmp_path / "cache").exists()


def test_parallel_workers_are_limited_to_what_fits_side_by_side():
    d = {i: scenes.Demand("sph", 1, "particles", b) for i, b in enumerate((6e9, 5e9, 1e9))}
    assert sweep.memory_jobs(d, 20e9, 2) == 2
    assert sweep.memory_jobs(d, 10e9, 2) == 1
    assert sweep.memory_jobs(d, 10e9, 1) == 1


def test_run_limits_are_validated():
    for key, value in (("run.max_memory_gb", -1.0), ("run.max_hours", 0.0), ("run.max_memory_gb", "lots")):
        with pytest.raises(scenes.SceneError) as err:
            scenes.load("straight_coast", {key: value})
        assert err.value.field == key
    with pytest.raises(scenes.SceneError, match="unknown key"):
        scenes.load("straight_coast", ["run.max_cpus=2"])


def test_the_caps_do_not_change_the_cache_key():
    from comparisons import cache

    a = scenes.load("straight_coast")
    b = scenes.load("straight_coast", ["run.max_memory_gb=100", "run.max_hours=1000"])
    assert cache.key(a, "sph") == cache.key(b, "sph")
    assert cache.label(["run.max_hours=1000", "sph.C=0.05"]) == cache.label(["sph.C=0.05"])


def test_available_memory_falls_back_without_proc(monkeypatch):
    import builtins

    real_open = builtins.open

    def no_proc(path, *a, **k):
        if str(path) == "/proc/meminfo":
            raise OSError("no /proc here")
        return real_open(path, *a, **k)

    monkeypatch.setattr(builtins, "open", no_proc)
    avail, how = scenes.limits.available_memory()
    assert avail > 0 and "MemAvailable" not in how


def test_the_progress_line_shows_simulated_time_rate_and_time_left():
    import io

    from comparisons.progress import Progress

    out = io.StringIO()
    bar = Progress("sph test", stream=out, lines=True)
    for k in range(1, 11):
        bar(k * 7200.0, 72000.0, 100 * k)
    lines = out.getvalue().splitlines()
    assert len(lines) == 10
    assert "t = 20.00 / 20.00 h" in lines[-1] and "steps/s" in lines[-1] and "left ~" in lines[-1]


def test_the_unit_slip_message_leads_with_the_field_and_the_fix():
    with pytest.raises(scenes.ResourceError) as err:
        budget.load("corner_coast", ["ice.spacing=7"], "sph")
    text = str(err.value)
    assert err.value.field == "run.max_memory_gb"
    assert text.startswith("corner_coast (shipped scene): ice.spacing = 7 m would need ")
    fix = text.index("Scene lengths are in metres: kilometres meant? then --set ice.spacing=7000")
    assert fix < text.index("of memory") < text.index("this machine has")
    assert text.index("this machine has") < text.index("--set run.max_memory_gb=")
    assert len(text) < 700
