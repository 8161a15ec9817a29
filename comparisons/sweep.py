"""Many runs at once: cases, parallel execution through the cache, and the summary table.

A :class:`Case` is a scene, a method and a tuple of ``section.key=value`` overrides. Cases run
in worker processes (``concurrent.futures``, the ``spawn`` start method, which is safe with
numba's threads), each through :func:`comparisons.cache.get_run`, so a case already in the
cache costs a file read and a sweep interrupted half-way resumes where it stopped. With a
Dask scheduler address the same function runs on a ``distributed`` cluster instead
(optional extra ``[distributed]``); the table is the same either way.

Workers die with the process that started them, whatever killed it (SIGKILL included, which
no handler in the parent can see). On Linux each worker asks the kernel for a parent-death
signal (``prctl(PR_SET_PDEATHSIG, SIGKILL)``) first thing in its initializer and then checks
``os.getppid()``, which closes the race of a parent that died before the request was made.
The kernel delivers the signal however busy the worker is (inside a compiled loop, say), and
SIGKILL because a worker's only reader is gone: nothing it computes further can be returned,
and what it has is safe without a word from it (the cache's periodic checkpoints, and entries
that appear whole or not at all, :mod:`comparisons.cache`). Elsewhere, or where ``prctl`` is
refused, a daemon thread polls ``os.getppid()`` twice a second and ends the worker once it
changed (the orphan was adopted). A process group would not do: a group is signalled only by
whoever signals the group (a terminal's Ctrl-C), not when its leader is killed alone. The
parent-death signal follows the *thread* that started the worker; the pool here lives and is
waited on inside one call of :func:`run_cases`, in the caller's thread, so the two coincide.
Dask's workers are the cluster's to manage.

Two sweeps (or a sweep and a figure call) sharing one cache each take a case's entry lock
before computing it (:func:`comparisons.cache.get_run`): the second finds the case being
computed, says ``waiting for another process computing <case>`` on its progress line, and
reads the entry when the first has written it.
"""

from __future__ import annotations

import ctypes
import itertools
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import pandas as pd

import scenes

from . import budget, cache
from .methods import simulation_class
from .progress import Progress

THREADED_METHODS = ("sph", "dem")
#: A case prints progress lines once it has run this long, then every 10 % or this often, s.
CASE_PROGRESS_DELAY_S = 5.0
CASE_PROGRESS_EVERY_S = 30.0
#: How often a worker without a parent-death signal looks for its parent, s.
PARENT_POLL_S = 0.5
PR_SET_PDEATHSIG = 1  # linux/prctl.h


@dataclass(frozen=True)
class Case:
    """One run to make: scene name or path, method, overrides."""

    scene: str
    method: str
    overrides: tuple[str, ...] = ()

    def load_scene(self) -> scenes.Scene:
        """The case's scene, refused (before its lattice is built) if the run would exceed the
        scene's ``[run]`` caps (:mod:`comparisons.budget`)."""
        return budget.load(self.scene, list(self.overrides), self.method)

    @property
    def label(self) -> str:
        return f"{self.method}:{self.scene}:{cache.label(self.overrides)}"


def grid_cases(scene: str, method: str, grids: Sequence[str], base: Sequence[str] = ()) -> list[Case]:
    """The Cartesian product of ``--grid section.key=v1,v2,...`` options."""
    axes = []
    for g in grids:
        if "=" not in g:
            raise scenes.SceneError("--grid", g, "must look like section.key=v1,v2,... e.g. sph.C=0.01,0.05")
        k, _, values = g.partition("=")
        vals = [v.strip() for v in values.split(",") if v.strip()]
        if not vals:
            raise scenes.SceneError("--grid", g, "gives no values")
        axes.append([f"{k.strip()}={v}" for v in vals])
    combos = itertools.product(*axes) if axes else [()]
    return [Case(scene, method, tuple(base) + tuple(c)) for c in combos]


class SweepError(scenes.SceneError):
    """Cases of a sweep refused while running (a foreign checkpoint, say), after the others ran."""

    def __init__(self, labels: list[str], allowed: str):
        super().__init__("cases", labels, allowed)


def _compute(case: Case, cache_dir: str, force: bool, threads: int, progress: bool = False) -> tuple[Case, str, dict]:
    """Worker: one case through the cache. Returns the case, its folder and its summary.

    With ``progress``, a case running longer than a few seconds writes progress lines of its own
    (simulated time, steps per second, time left) to stderr.
    """
    scene = case.load_scene()
    numerics = scene.numerics(case.method)
    if case.method in THREADED_METHODS and threads:
        numerics["threads"] = threads
    bar = Progress(
        f"  {case.label}",
        enabled=progress,
        lines=True,
        delay_s=CASE_PROGRESS_DELAY_S,
        every_s=CASE_PROGRESS_EVERY_S,
    )
    run = cache.get_run(
        scene,
        case.method,
        overrides=case.overrides,
        numerics=numerics,
        cache_dir=Path(cache_dir),
        force=force,
        progress=bar,
    )
    return case, str(run.path), run.summary


def validate(cases: Iterable[Case]) -> tuple[dict[Case, scenes.Demand], float]:
    """Load every case's scene and numerics, and check what each run would ask of the machine,
    before anything runs, so bad input and runs too large for the machine cost nothing.

    Returns each case's estimate (:func:`comparisons.budget.estimate`) and the smallest of the
    cases' memory caps, B.
    """
    demands = {}
    cap = float("inf")
    for case in cases:
        scene = case.load_scene()  # refuses bad scenes and runs above the caps
        simulation_class(case.method)  # importable
        demands[case] = budget.estimate(scene, case.method)
        cap = min(cap, scene.run.memory_cap()[0])
    return demands, cap


def memory_jobs(demands: dict[Case, scenes.Demand], cap: float, jobs: int) -> int:
    """At most ``jobs`` workers, and only as many as the largest cases fit in ``cap`` bytes side
    by side (each case alone fits: :func:`validate` checked it)."""
    largest = sorted((d.bytes for d in demands.values()), reverse=True)
    k = 1
    while k < jobs and sum(largest[: k + 1]) <= cap:
        k += 1
    return k


def run_cases(
    cases: Sequence[Case],
    *,
    jobs: int | None = None,
    cache_dir: Path | None = None,
    force: bool = False,
    progress: bool = True,
    scheduler: str | None = None,
) -> dict[Case, tuple[Path, dict]]:
    """Run every case (cached ones are only read) and return ``{case: (folder, summary)}``."""
    cases = list(dict.fromkeys(cases))
    cache_dir = cache.default_dir() if cache_dir is None else Path(cache_dir)
    demands, cap = validate(cases)
    bar = _Bar(len(cases), enabled=progress)
    out: dict[Case, tuple[Path, dict]] = {} if force else cached_cases(cases, cache_dir)  # read cheaply, in order
    for case in out:
        bar.tick(case, out[case][1], cached=True)
    todo = [case for case in cases if case not in out]
    cores = os.cpu_count() or 1
    jobs = memory_jobs({c: demands[c] for c in todo}, cap, max(1, min(jobs or cores, len(todo) or 1)))
    threads = max(1, cores // jobs)
    refused: list[tuple[Case, scenes.SceneError]] = []
    if todo and scheduler:
        out.update(_run_dask(todo, scheduler, cache_dir, force, bar))
    elif todo and jobs == 1:
        for case in todo:
            try:
                c, path, summary = _compute(case, str(cache_dir), force, threads, progress)
            except scenes.SceneError as err:
                refused.append((case, err))
                continue
            out[c] = (Path(path), summary)
            bar.tick(c, summary)
    elif todo:
        with ProcessPoolExecutor(
            max_workers=jobs,
            mp_context=get_context("spawn"),
            initializer=die_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
            futures = {pool.submit(_compute, case, str(cache_dir), force, threads, progress): case for case in todo}
            for fut in as_completed(futures):
                try:
                    c, path, summary = fut.result()
                except scenes.SceneError as err:  # the other cases run on
                    refused.append((futures[fut], err))
                    continue
                out[c] = (Path(path), summary)
                bar.tick(c, summary)
    bar.close()
    if refused:
        case, err = refused[0]
        others = "; ".join(f"{c.label}: {e}" for c, e in refused[1:])
        raise SweepError(
            [c.label for c, _ in refused],
            f"{len(refused)} of {len(cases)} cases refused while "
            f"running, the other {len(out)} computed and cached; {case.label}: {err}"
            + (f"; {others}" if others else ""),
        ) from err
    return {case: out[case] for case in cases}


def die_with_parent(parent: int, *, prctl: bool = True) -> str:
    """Make this process end when process ``parent`` (its parent) ends, however that ends: the
    kernel's parent-death signal on Linux, else a thread polling the parent (module docstring).
    The initializer of every sweep worker. Returns ``"pdeathsig"`` or ``"watchdog"``."""
    how = "watchdog"
    if prctl and sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0:
                how = "pdeathsig"
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the signal was asked for
        os._exit(1)
    if how == "watchdog":
        threading.Thread(target=_watch_parent, args=(parent,), name="parent-watchdog", daemon=True).start()
    return how


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def cached_cases(cases: Sequence[Case], cache_dir: Path | None = None) -> dict[Case, tuple[Path, dict]]:
    """The cases already in the cache, ``{case: (folder, summary)}``, computing nothing (the others
    are left out)."""
    cache_dir = cache.default_dir() if cache_dir is None else Path(cache_dir)
    out = {}
    for case in dict.fromkeys(cases):
        path = cache.entry_dir(cache_dir, case.load_scene(), case.method, case.overrides)
        if path.exists():
            out[case] = (path, cache.read_summary(path))
    return out


def _run_dask(cases, address, cache_dir, force, bar):
    try:
        from distributed import Client  # optional extra [distributed]
        from distributed import as_completed as dask_completed
    except ImportError:
        raise scenes.SceneError(
            "--scheduler", address, "needs the optional extra: pip install 'broken-ice[distributed]'"
        ) from None
    out = {}
    with Client(address) as client:
        threads = 1
        futures = [client.submit(_compute, case, str(cache_dir), force, threads, pure=False) for case in cases]
        for fut in dask_completed(futures):
            c, path, summary = fut.result()
            out[c] = (Path(path), summary)
            bar.tick(c, summary)
    return out


def table(results: dict[Case, tuple[Path, dict]]) -> pd.DataFrame:
    """One row per case: its overrides as columns, then every scalar summary key."""
    rows = []
    for case, (path, summary) in results.items():
        row = {"scene": case.scene, "method": case.method}
        for item in case.overrides:
            k, _, v = item.partition("=")
            row[k] = _number(v)
        row.update(_flatten(summary))
        row["folder"] = str(path)
        rows.append(row)
    return pd.DataFrame(rows)


def _number(text: str):
    try:
        x = float(text)
        return int(x) if x.is_integer() and "." not in text and "e" not in text.lower() else x
    except ValueError:
        return text


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, name + "."))
        elif isinstance(v, list):
            out[name] = json.dumps(v)
        else:
            out[name] = v
    return out


class _Bar:
    """Cases done out of all, with an estimate of the time left, on stderr: one whole line per
    case (the cases' own progress lines come from the workers in between)."""

    def __init__(self, total: int, enabled: bool = True):
        self.total = total
        self.done = 0
        self.enabled = enabled and total > 0
        self.start = time.perf_counter()

    def tick(self, case: Case, summary: dict, cached: bool = False) -> None:
        self.done += 1
        if not self.enabled:
            return
        wall = time.perf_counter() - self.start
        left = wall / self.done * (self.total - self.done)
        status = "cached" if cached else f"{summary.get('status')} in {summary.get('wall_time_s') or 0:.1f} s"
        filled = int(20 * self.done / self.total)
        line = (
            f"[{'#' * filled}{'.' * (20 - filled)}] {self.done}/{self.total}  {case.label}: {status}"
            f"  (elapsed {wall:.0f} s, left ~{left:.0f} s)"
        )
        sys.stderr.write(line + "\n")
        sys.stderr.flush()

    def close(self) -> None:
        pass
