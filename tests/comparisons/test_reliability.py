"""Interruptions, resumes, corrupt files: no work lost, nothing partial served (issue 8)."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

CLI = [sys.executable, "-m", "comparisons.cli"]
LONG = ["straight_coast", "--method", "sph", "--set", "sph.C=0.01", "--quiet"]


def _run(args, **kw):
    return subprocess.run(CLI + args, capture_output=True, text=True, **kw)


def _start(args):
    return subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(path, proc, timeout=120):
    t0 = time.time()
    while not path.exists():
        if proc.poll() is not None:
            raise AssertionError(f"run ended before writing {path}: {proc.stderr.read()}")
        if time.time() - t0 > timeout:
            proc.kill()
            raise AssertionError("no checkpoint in time")
        time.sleep(0.05)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    proc = _run(["run", *LONG, "--out", str(out)])
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_killed_run_resumes_bit_for_bit(tmp_path, uninterrupted, sig):
    out = tmp_path / "run"
    proc = _start(["run", *LONG, "--out", str(out), "--checkpoint-every", "0.3"])
    _wait_for(out / "checkpoint.npz", proc)
    time.sleep(0.5)
    proc.send_signal(sig)
    proc.wait(timeout=60)
    assert proc.returncode == 128 + sig, proc.stderr.read()
    # Interrupted: a checkpoint, and no half-written outputs.
    assert (out / "checkpoint.npz").exists()
    assert not (out / "snapshots.npz").exists() and not (out / "summary.json").exists()
    done = _run(["run", *LONG, "--resume", str(out)])
    assert done.returncode == 0, done.stderr
    a, b = np.load(uninterrupted / "snapshots.npz"), np.load(out / "snapshots.npz")
    assert set(a.files) == set(b.files)
    for k in a.files:
        assert np.array_equal(a[k], b[k]), k
    assert not (out / "checkpoint.npz").exists()
    sa = json.loads((uninterrupted / "summary.json").read_text())
    sb = json.loads((out / "summary.json").read_text())
    assert sa["steps"] == sb["steps"] and sa["v_mean"] == sb["v_mean"]


def test_resume_with_other_numerics_is_refused(tmp_path):
    out = tmp_path / "run"
    proc = _start(["run", *LONG, "--out", str(out), "--checkpoint-every", "0.3"])
    _wait_for(out / "checkpoint.npz", proc)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    bad = _run(["run", "straight_coast", "--method", "sph", "--set", "sph.C=0.02", "--quiet", "--resume", str(out)])
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "another scene, method or numerics" in bad.stderr
    assert (out / "checkpoint.npz").exists()


def test_resume_on_another_thread_count_is_bit_for_bit(tmp_path, uninterrupted):
    """The thread count says how a run is executed, not what it computes (the same bits on one and
    two threads): a run checkpointed on one thread resumes on two. Before, the checkpoint's
    identity held the count and refused the resume, which lost a sweep's long runs resumed
    outside the sweep."""
    out = tmp_path / "run"
    proc = _start(["run", *LONG, "--set", "sph.threads=1", "--out", str(out), "--checkpoint-every", "0.3"])
    _wait_for(out / "checkpoint.npz", proc)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    done = _run(["run", *LONG, "--set", "sph.threads=2", "--resume", str(out)])
    assert done.returncode == 0, done.stderr
    a, b = np.load(uninterrupted / "snapshots.npz"), np.load(out / "snapshots.npz")
    for k in a.files:
        assert np.array_equal(a[k], b[k]), k


def test_corrupt_checkpoint_is_refused_and_kept(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.npz").write_bytes(b"\x00garbage")
    proc = _run(["run", *LONG, "--resume", str(out)])
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "corrupt" in proc.stderr
    assert (out / "checkpoint.npz").read_bytes() == b"\x00garbage"


def test_out_folder_with_foreign_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    proc = _run(["run", "two_floes", "--method", "sph", "--quiet", "--out", str(tmp_path)])
    assert proc.returncode == 2 and "holds other files" in proc.stderr
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_bad_cli_arguments_exit_2_without_traceback(tmp_path):
    for args in (
        ["run", "straight_coast", "--method", "fem"],
        ["run", "straight_coast"],
        ["run", "straight_coast", "--method", "sph", "--checkpoint-every", "-1"],
        ["run", "straight_coast", "--method", "sph", "--resume", str(tmp_path / "none")],
        ["sweep", "straight_coast", "--method", "sph", "--grid", "sph.C"],
        ["figures", "--only", "fig99"],
        ["nonsense"],
    ):
        proc = _run(args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert "Traceback" not in proc.stderr


def test_rerun_is_identical_bit_for_bit(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        proc = _run(
            [
                "run",
                "corner_coast",
                "--method",
                "sph",
                "--set",
                "time.t_end=21600",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        assert proc.returncode == 0, proc.stderr
    sa, sb = np.load(a / "snapshots.npz"), np.load(b / "snapshots.npz")
    for k in sa.files:
        assert np.array_equal(sa[k], sb[k]), k
