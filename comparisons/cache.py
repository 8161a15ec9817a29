"""The one way to get a run: from the cache when it is there, computed when it is not.

Key: a hash of the resolved scene's physical sections, the method, the method's numerics
section (without ``threads``, which never changes a result: SPH and DEM are bit-identical on
any thread count) and the version of the code that computes the method's runs
(:func:`comparisons.version.run_code_version`). Changing any scene or numerics value therefore
re-runs exactly the runs that depend on it, and editing a solver re-runs that solver's runs only.
Editing the code that derives summaries from outputs (:func:`comparisons.version.summary_code_version`:
the metrics, probes, gates, edges, the arch rule) re-runs nothing: a run whose summary is older
than that code has its summary and tables derived again from its snapshots when it is read
(:func:`load_run`, :func:`read_summary`), and its ``params.json`` then records both versions.

Layout: ``<cache>/<method>/<scene>/<label>-<hash>/`` holding the common run format
(``params.json``, ``summary.json``, ``run.json``, ``snapshots.npz``, ...). The label is made of
the overrides that define the case (``C0.05-eta_max5e9``), so a folder says what it holds.
Entries are written under a temporary name (``.<label>-<hash>.tmp-<pid>``) and renamed, so a
half-written run is never served, however its writer died (SIGKILL included); an interrupted
computation leaves ``.<label>-<hash>.partial/checkpoint.npz`` and the next request resumes
from it, and the temporaries a killed writer left beside the entry are removed by the next
computation of that entry.

Several processes may share one cache (two sweeps, a sweep and a figure call, runs from
Python). An entry is computed under an exclusive lock on ``.<label>-<hash>.lock`` beside it
(``fcntl.flock``), held from the check that the entry is missing until it is written. A second
caller of the same entry finds the lock taken, says ``waiting for another process computing
<entry>`` through its progress callback's ``note`` (a sweep's or figure call's progress lines;
nothing without one), waits, and then reads the entry the first wrote instead of computing it
again. The kernel drops a lock whose holder died, however it died, so a killed computation
never blocks the next one (a pid file could be left naming a dead or reused pid); the next
holder resumes from the checkpoint. The lock files stay (empty): removing one while another
process waits on it would let a third lock a new file of the same name beside them.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import json
import os
import re
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import scenes

try:
    import fcntl
except ImportError:  # not POSIX: entries are still written atomically, but not locked
    fcntl = None

from . import metrics, output, runner
from .progress import compile_note
from .version import run_code_version, summary_code_version

ENV = "BROKEN_ICE_CACHE"
DEFAULT = Path(".broken-ice-cache")
IGNORED_NUMERICS = ("threads",)


class CacheError(scenes.SceneError):
    """A cache entry that cannot be read."""


def default_dir() -> Path:
    return Path(os.environ.get(ENV, DEFAULT))


@dataclass
class CachedRun:
    """A run as read back from the cache."""

    path: Path
    result: runner.RunResult
    summary: dict
    computed: bool  # True when this call computed it

    @property
    def wall_time_s(self) -> float:
        return float(self.summary.get("wall_time_s") or 0.0)


def key(scene: scenes.Scene, method: str, numerics: dict | None = None) -> str:
    numerics = scene.numerics(method) if numerics is None else dict(numerics)
    for k in IGNORED_NUMERICS:
        numerics.pop(k, None)
    doc = {
        "scene": json.loads(scene.for_method(method).physical_key()),
        "method": method,
        "numerics": numerics,
        "code": run_code_version(method),
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()


def label(overrides) -> str:
    """A readable folder label from ``section.key=value`` overrides (``default`` for none); the
    ``[run]`` caps are left out, as they never change a result."""
    parts = []
    for item in overrides or ():
        k, _, v = item.partition("=")
        if k.split(".")[0] == "run":
            continue
        k = k.split(".", 1)[1] if k.split(".")[0] in scenes.scene.METHOD_SECTIONS else k
        parts.append(f"{k}{v}")
    text = "-".join(parts) or "default"
    text = re.sub(r"[^A-Za-z0-9._+-]+", "_", text)
    return text[:80]


def entry_dir(cache_dir: Path, scene: scenes.Scene, method: str, overrides=(), numerics=None) -> Path:
    return Path(cache_dir) / method / scene.name / f"{label(overrides)}-{key(scene, method, numerics)[:12]}"


def get_run(
    scene: scenes.Scene,
    method: str,
    *,
    overrides=(),
    numerics: dict | None = None,
    cache_dir: Path | None = None,
    force: bool = False,
    progress=None,
    checkpoint_every_s: float = 300.0,
) -> CachedRun:
    """The run of ``scene`` with ``method``: read from the cache, or computed and stored.

    ``progress`` (optional) is called as the run advances (:class:`comparisons.progress.Progress`);
    its ``note`` method, when it has one, is given a line before a wait for another process
    computing the same entry and before the kernels compile in a cold numba cache.
    """
    cache_dir = default_dir() if cache_dir is None else Path(cache_dir)
    path = entry_dir(cache_dir, scene, method, overrides, numerics)
    if path.exists() and not force:
        result, summary = load_run(path)
        return CachedRun(path, result, summary, computed=False)
    before = _entry_stamp(path)
    with entry_lock(path, progress):
        # Another process may have written the entry while this one waited for the lock: read
        # it (with ``force`` too, since it was computed after this request by the current code).
        if path.exists() and (not force or _entry_stamp(path) != before):
            result, summary = load_run(path)
            return CachedRun(path, result, summary, computed=False)
        _remove_debris(path)
        partial = path.parent / f".{path.name}.partial"
        _note(progress, compile_note(method, scene.numerics(method) if numerics is None else numerics))
        result = runner.execute(
            scene,
            method,
            numerics,
            progress=progress,
            checkpoint_dir=partial,
            checkpoint_every_s=checkpoint_every_s,
            resume=not force,
        )
        summary = metrics.summarize(result)
        output.write_run(result, summary, path, run_code_version(method))
        if partial.exists():
            shutil.rmtree(partial, ignore_errors=True)
    return CachedRun(path, result, summary, computed=True)


@contextlib.contextmanager
def entry_lock(path: Path, progress=None):
    """Hold the exclusive lock of the cache entry ``path`` (module docstring), waiting for it with
    a note through ``progress`` when another process holds it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if fcntl is None:
        yield
        return
    with open(path.parent / f".{path.name}.lock", "a+b") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            _note(progress, f"waiting for another process computing {path.parent.name}/{path.name}")
            fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _entry_stamp(path: Path):
    """What tells one written entry from the next: the folder's inode and change time (a new entry
    is a new folder renamed into place), or None when there is none."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_ino, st.st_ctime_ns


def _remove_debris(path: Path) -> None:
    """Remove what killed writers of entry ``path`` left beside it: the temporary folders of
    :func:`comparisons.output.write_run` (``.<name>.tmp-<pid>``, ``.<name>.old-<pid>``). Called
    with the entry's lock held, so no living writer owns them; they are never read either way."""
    for kind in ("tmp", "old"):
        for stale in path.parent.glob(f".{glob.escape(path.name)}.{kind}-*"):
            shutil.rmtree(stale, ignore_errors=True)


def _note(progress, text: str | None) -> None:
    if text and progress is not None and hasattr(progress, "note"):
        progress.note(text)


def _corrupt(path: Path, err: Exception) -> CacheError:
    return CacheError(
        str(path),
        "cache entry",
        f"is corrupt or incomplete ({type(err).__name__}: {err}); re-run with --force to recompute it",
    )


def read_summary(path: Path) -> dict:
    """The summary of a run folder, without reading its snapshots unless the summary is older than
    the code that derives it (then derived again, as :func:`load_run` does)."""
    path = Path(path)
    try:
        params = json.loads((path / "params.json").read_text())
        if params.get("summary_code_version") == summary_code_version():
            return json.loads((path / "summary.json").read_text())
    except (OSError, ValueError) as err:
        raise _corrupt(path, err) from None
    return load_run(path)[1]


def load_run(path: Path) -> tuple[runner.RunResult, dict]:
    """Read a run folder back into a :class:`runner.RunResult` and its summary; a summary older
    than the code that derives it is derived again from the snapshots, and the folder's summary
    and tables rewritten (:func:`refresh_summary`)."""
    path = Path(path)
    try:
        params = json.loads((path / "params.json").read_text())
        summary = json.loads((path / "summary.json").read_text())
        info = json.loads((path / "run.json").read_text())
        with np.load(path / "snapshots.npz", allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as err:
        raise _corrupt(path, err) from None
    method = params.get("method")
    try:
        scene = scenes.Scene.from_dict(params["scene"], source=str(path / "params.json"))
    except (scenes.SceneError, KeyError) as err:
        raise CacheError(str(path), "cache entry", f"holds an unreadable scene ({err}); re-run with --force") from None
    result = runner.RunResult.from_outputs(
        scene, method, params.get("numerics", {}), arrays, info, info.get("diagnostics", {})
    )
    if params.get("summary_code_version") != summary_code_version():
        summary = refresh_summary(path, result, params)
    return result, summary


def refresh_summary(path: Path, result: runner.RunResult, params: dict) -> dict:
    """Derive the summary and tables of the run in ``path`` again from ``result`` (its own
    snapshots) with the current code, and write them in place: each file is written beside its
    target and renamed over it, ``params.json`` (which says which code derived them) last, so an
    interruption leaves a folder that is refreshed again when next read. A folder that cannot be
    written (a read-only cache) is left as it is and the summary returned all the same."""
    summary = metrics.summarize(result)
    tmp = path / f".refresh.tmp-{os.getpid()}"
    try:
        tmp.mkdir(exist_ok=True)
    except OSError:
        return summary
    try:
        written = {f.name for f in output.write_derived(result, summary, tmp)}
        for name in output.DERIVED:
            if name in written:
                (tmp / name).replace(path / name)
            elif (path / name).exists():
                (path / name).unlink()  # a table the current code no longer writes for this run
        params = {**params, "summary_code_version": summary_code_version()}
        output.dump_json(tmp / "params.json", params)
        (tmp / "params.json").replace(path / "params.json")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return summary
