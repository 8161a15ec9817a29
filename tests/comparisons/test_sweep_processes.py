"""Processes around the cache: sweep workers that die with a killed parent, two callers of one
entry at once, and the line that says the kernels are compiling."""

import csv
import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import scenes
from comparisons import cache

CLI = [sys.executable, "-m", "comparisons.cli"]
#: two floes in pymunk: quick to compile and about two seconds a case (20000 steps)
TWO_FLOES = ["two_floes", "--method", "pymunk", "--set", "time.output_interval=20000"]
KILL_CASES = "time.t_end=120000,120100,120200,120300,120400,120500"
COMPILE_LINE = "compiling kernels (first run of this method in this environment, about "


def _children(pid: int) -> list[int]:
    """The pids whose parent is ``pid``, from /proc."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _alive(pid: int) -> bool:
    """Running, that is: not gone and not a zombie waiting for a parent to reap it."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _entries(cache_dir: Path) -> list[Path]:
    folder = cache_dir / "pymunk" / "two_floes"
    return sorted(p for p in folder.iterdir() if not p.name.startswith(".")) if folder.exists() else []


def _wait(condition, timeout: float, proc=None, what: str = ""):
    t0 = time.time()
    while not condition():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"ended before {what}: {proc.stderr.read()}")
        if time.time() - t0 > timeout:
            if proc is not None:
                proc.kill()
            raise AssertionError(f"no {what} within {timeout} s")
        time.sleep(0.05)


def test_sweep_workers_die_with_a_killed_parent_and_a_rerun_completes(tmp_path):
    cache_dir, table = tmp_path / "cache", tmp_path / "sweep.csv"
    args = [
        "sweep",
        *TWO_FLOES,
        "--grid",
        KILL_CASES,
        "--jobs",
        "2",
        "--cache",
        str(cache_dir),
        "--out",
        str(table),
        "--quiet",
    ]
    proc = subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    workers: list[int] = []

    def mid_sweep():
        workers[:] = [p for p in _children(proc.pid) if b"spawn_main" in _cmdline(p)]
        return len(workers) == 2 and len(_entries(cache_dir)) >= 1

    _wait(mid_sweep, 60, proc, "two workers and a finished case")
    done = {p: p.stat() for p in _entries(cache_dir)}
    assert len(done) < 6
    children = _children(proc.pid)  # the workers and multiprocessing's resource tracker
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    t0 = time.time()
    while any(_alive(p) for p in children) and time.time() - t0 < 5:
        time.sleep(0.05)
    assert not [p for p in children if _alive(p)], "processes outlived their SIGKILLed parent"
    # No entry is half-written: every folder there is a whole run.
    for path in _entries(cache_dir):
        cache.load_run(path)
    # What a killed writer leaves beside an entry is removed when that entry is computed.
    overrides = ["time.output_interval=20000", "time.t_end=120500"]  # the last case
    last = cache.entry_dir(cache_dir, scenes.load("two_floes", overrides), "pymunk", overrides)
    debris = last.parent / f".{last.name}.tmp-1"
    if not last.exists():
        debris.mkdir(parents=True, exist_ok=True)
        (debris / "params.json").write_text("{")
    rerun = subprocess.run(CLI + args, check=False, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    with open(table) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 and {r["status"] for r in rows} == {"ok"}
    assert len(_entries(cache_dir)) == 6
    for path, stat in done.items():  # finished before the kill: read, not computed again
        assert path.stat().st_ino == stat.st_ino and path.stat().st_mtime_ns == stat.st_mtime_ns
    assert not debris.exists()
    assert not list(cache_dir.rglob(".*.tmp-*"))


def test_a_worker_without_the_parent_death_signal_polls_its_parent(tmp_path):
    """The fallback where ``prctl`` is not there: a thread that ends the worker once its parent
    is gone."""
    worker = (
        "import sys, time; from comparisons.sweep import die_with_parent; "
        "print(die_with_parent(int(sys.argv[1]), prctl=False), flush=True); time.sleep(60)"
    )
    parent = (
        "import os, subprocess, sys, time; "
        f"p = subprocess.Popen([sys.executable, '-c', {worker!r}, str(os.getpid())]); "
        "print(p.pid, flush=True); time.sleep(60)"
    )
    proc = subprocess.Popen([sys.executable, "-c", parent], stdout=subprocess.PIPE, text=True)
    child = int(proc.stdout.readline())
    assert proc.stdout.readline().strip() == "watchdog"  # the worker's, through the same pipe
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    t0 = time.time()
    while _alive(child) and time.time() - t0 < 5:
        time.sleep(0.05)
    assert not _alive(child)


class _Notes:
    """A progress callback that keeps its notes."""

    def __init__(self):
        self.notes = []

    def __call__(self, t, t_end, steps):
        pass

    def note(self, text):
        self.notes.append(text)


def test_two_concurrent_runs_of_one_case_compute_it_once(tmp_path):
    overrides = ["time.t_end=600000", "time.output_interval=60000"]
    scene = scenes.load("two_floes", overrides)
    entry = cache.entry_dir(tmp_path, scene, "pymunk", overrides)
    lock = entry.parent / f".{entry.name}.lock"
    first = subprocess.Popen(
        CLI
        + ["sweep", "two_floes", "--method", "pymunk", "--jobs", "1", "--cache", str(tmp_path), "--quiet"]
        + [a for o in overrides for a in ("--set", o)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )

    def first_holds_the_lock():
        if not lock.exists():
            return False
        with open(lock, "a+b") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return True
            fcntl.flock(fh, fcntl.LOCK_UN)
            return False

    _wait(first_holds_the_lock, 60, first, "lock taken")
    progress = _Notes()
    second = cache.get_run(scene, "pymunk", overrides=overrides, cache_dir=tmp_path, progress=progress)
    out, err = first.communicate(timeout=60)
    assert first.returncode == 0, err
    assert not second.computed and second.path == entry
    assert f"waiting for another process computing two_floes/{entry.name}" in progress.notes
    # Both have the entry the first wrote, whole.
    _, summary = cache.load_run(entry)
    assert summary == second.summary and summary["status"] == "ok"
    (row,) = csv.DictReader(out.splitlines())
    assert float(row["wall_time_s"]) == summary["wall_time_s"]  # the first computed it
    assert [p.name for p in _entries(tmp_path)] == [entry.name]


def test_the_compile_line_comes_before_a_cold_first_run(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    args = CLI + ["run", "two_floes", "--method", "pymunk", "--set", "time.t_end=600"]
    cold = subprocess.run(args, check=False, capture_output=True, text=True, env=env, timeout=120)
    assert cold.returncode == 0, cold.stderr
    lines = cold.stderr.splitlines()
    at = [i for i, line in enumerate(lines) if COMPILE_LINE in line]
    assert len(at) == 1, cold.stderr
    assert "estimate" in lines[at[0] - 1] and all("%" not in line for line in lines[: at[0]])
    warm = subprocess.run(args, check=False, capture_output=True, text=True, env=env, timeout=120)
    assert warm.returncode == 0 and COMPILE_LINE not in warm.stderr, warm.stderr


def test_a_scheme_whose_kernels_live_apart_is_judged_by_its_module(monkeypatch):
    """The explicit SPH's kernels cached, the implicit stress's not: a first implicit run says so."""
    from comparisons import progress

    monkeypatch.setattr(progress, "kernels_cold", lambda method, module=None: module == "sph.implicit")
    assert progress.compile_note("sph", {"stress": "explicit"}) is None
    note = progress.compile_note("sph", {"stress": "implicit"})
    assert note == f"{COMPILE_LINE}{progress.COLD_PARTS[('sph', 'stress', 'implicit')][1]:.0f} s)"
    monkeypatch.setattr(progress, "kernels_cold", lambda method, module=None: True)
    assert progress.compile_note("dem", {}) == f"{COMPILE_LINE}{progress.COMPILE_S['dem']:.0f} s)"
