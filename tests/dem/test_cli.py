"""Every scene runs through both discrete methods via the harness and the command line."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import scenes
from comparisons import metrics, runner

EXE = str(Path(sys.executable).with_name("broken-ice"))
SHORT = {"straight_coast": 7200.0, "corner_coast": 7200.0, "free_drift": 7200.0, "two_floes": 6000.0}


@pytest.mark.parametrize("method", ["dem", "pymunk"])
@pytest.mark.parametrize("name", sorted(SHORT))
def test_every_scene_runs(name, method):
    t_end = SHORT[name]
    scene = scenes.load(name, {"time.t_end": t_end, "time.output_interval": min(1800.0, t_end)})
    summary = metrics.summarize(runner.execute(scene, method))
    assert summary["status"] == "ok", summary["reason"]
    assert summary["n_floes"] == summary["n_particles"] > 0
    for key in ("max_overlap_ratio", "dt_s", "concentration", "steps", "wall_time_s"):
        assert key in summary
    if name == "straight_coast":
        assert {"v_mean", "v_rel_error", "u_mean", "v_analytic"} <= set(summary)
    if name == "corner_coast":
        assert summary["n_floes"] == 824 and "P140_220" in summary["probes"]
        assert "edge_area_m2" in summary
    if name == "free_drift":
        assert summary["drift_rel_error"] < 0.01
    if name == "two_floes":
        assert summary["restitution"] == pytest.approx(0.7, rel=0.01 if method == "dem" else 0.05)


@pytest.mark.parametrize("method", ["dem", "pymunk"])
def test_command_line_json_and_out(tmp_path, method):
    out = tmp_path / "run"
    proc = subprocess.run(
        [EXE, "run", "two_floes", "--method", method, "--json", "--quiet", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "ok" and summary["method"] == method
    assert summary["n_floes"] == 2 and "max_overlap_ratio" in summary
    with np.load(out / "snapshots.npz") as snap:
        assert {"t", "x", "y", "u", "v", "r", "omega", "p", "area"} <= set(snap.files)
        assert snap["r"].shape == (len(snap["t"]), 2)
    params = json.loads((out / "params.json").read_text())
    assert params["method"] == method and params["numerics"]["n_floes"] == 2
