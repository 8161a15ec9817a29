"""Running one scene through one method: the output loop, checkpoints, interruption.

The method's compiled time loop runs between Python calls; this module decides only when
to call it (every output time, and in chunks short enough to answer a signal or write a
checkpoint within about a second of wall time), records the fields at each output time and
keeps what it has when the run stops early. Chunking never changes the result: a method's
state holds everything its next step needs, so a run resumed from a checkpoint ends bit for
bit where an uninterrupted one does.
"""

from __future__ import annotations

import json
import signal
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import scenes

from . import budget
from .methods import simulation_class

# h, A (mean thickness, concentration) and shear (s^-1) are the elliptical law's (issue 25); a run
# without them records what it has, as before
SNAPSHOT_FIELDS = ("x", "y", "u", "v", "rho", "p", "eta", "r", "omega", "mass", "h", "A", "shear")
CHECKPOINT_NAME = "checkpoint.npz"
CHECKPOINT_VERSION = 1


class Interrupted(Exception):
    """The run was stopped by a signal; a checkpoint was written if a place was given."""

    def __init__(self, signum: int, checkpoint: Path | None):
        self.signum = signum
        self.checkpoint = checkpoint
        name = signal.Signals(signum).name
        where = f"; resume with --resume {checkpoint.parent}" if checkpoint else ""
        super().__init__(f"interrupted by {name}{where}")


class CheckpointError(scenes.SceneError):
    """A checkpoint that cannot be used (corrupt, or made for another run)."""


@dataclass
class RunResult:
    """What a run produced: output-time fields, status and run information (SI units)."""

    scene: scenes.Scene
    method: str
    params: dict
    t: np.ndarray
    fields: dict[str, np.ndarray]
    area: np.ndarray
    status: str
    reason: str
    steps: int
    wall_time_s: float  # stepping only; set-up and compilation are in diagnostics["setup_time_s"]
    diagnostics: dict = field(default_factory=dict)

    @classmethod
    def from_outputs(cls, scene, method: str, params: dict, arrays: dict, info: dict, diagnostics: dict):
        """The result a run folder holds: ``arrays`` the snapshots (with ``t`` and ``area``, taken out
        of the fields), ``info`` its run.json (status, reason, steps, stepping wall time)."""
        fields = dict(arrays)
        t = fields.pop("t")
        area = fields.pop("area")
        return cls(
            scene=scene,
            method=method,
            params=params,
            t=t,
            fields=fields,
            area=area,
            status=info["status"],
            reason=info["reason"],
            steps=int(info["steps"]),
            wall_time_s=float(info["wall_time_s"]),
            diagnostics=diagnostics,
        )

    @property
    def n(self) -> int:
        return int(self.fields["x"].shape[1]) if self.fields else 0

    @property
    def t_end_s(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


class _SignalGuard:
    """Turn SIGINT and SIGTERM into a flag checked between chunks, while the run lasts."""

    def __init__(self):
        self.signum: int | None = None
        self._old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: leave signals alone
                pass
        return self

    def _handle(self, signum, frame):
        self.signum = signum

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        return False


def execute(
    scene: scenes.Scene,
    method: str,
    numerics: dict | None = None,
    *,
    progress: Callable[[float, float, int], None] | None = None,
    checkpoint_dir: Path | None = None,
    checkpoint_every_s: float = 300.0,
    resume: bool = False,
    chunk_wall_s: float = 0.5,
) -> RunResult:
    """Run ``scene`` through ``method`` to the scene's end time for that method
    (:meth:`scenes.Scene.for_method`).

    Parameters
    ----------
    numerics : dict, optional
        The method's numerics; defaults to the scene's own section for the method.
    progress : callable, optional
        Called as ``progress(t, t_end, steps)`` after every chunk.
    checkpoint_dir : Path, optional
        Where ``checkpoint.npz`` is written every ``checkpoint_every_s`` seconds of wall
        time and when a signal stops the run.
    resume : bool
        Continue from ``checkpoint_dir/checkpoint.npz`` if it exists.

    Raises
    ------
    Interrupted
        On SIGINT or SIGTERM, after writing the checkpoint.
    CheckpointError
        When the checkpoint to resume from is corrupt or belongs to another run.
    scenes.ResourceError
        Before anything is built, when the run's estimate exceeds the scene's ``[run]`` caps
        (:mod:`comparisons.budget`).
    """
    scene = scene.for_method(method)  # the method's own end time, if the scene gives one
    numerics = scene.numerics(method) if numerics is None else numerics
    budget.check(scene, method, numerics)
    s0 = time.perf_counter()
    sim = simulation_class(method)(scene, numerics)
    # A zero-step call compiles the method's loop, so the wall time below is the run's own.
    sim.advance(0.0, 0)
    setup = time.perf_counter() - s0
    times = scene.time.output_times()
    recorded: list[dict[str, np.ndarray]] = []
    area = None
    wall_before = 0.0
    ckpt_path = Path(checkpoint_dir) / CHECKPOINT_NAME if checkpoint_dir is not None else None
    identity = _identity(scene, method, sim.params)
    if resume and ckpt_path is not None and ckpt_path.exists():
        recorded, wall_before = _load_checkpoint(ckpt_path, sim, identity)
    t0 = time.perf_counter()
    last_ckpt = t0
    chunk = 64
    next_index = len(recorded)
    with _SignalGuard() as guard:
        while next_index < len(times) and sim.status == "ok":
            target = float(times[next_index])
            if next_index == 0 or sim.t >= target:
                fields = sim.fields()
                area = fields.pop("area", area)
                recorded.append({k: np.array(fields[k]) for k in SNAPSHOT_FIELDS if k in fields})
                next_index += 1
                continue
            c0 = time.perf_counter()
            steps0 = sim.steps
            sim.advance(target, chunk)
            elapsed = time.perf_counter() - c0
            taken = sim.steps - steps0
            if taken >= chunk and elapsed < 0.5 * chunk_wall_s:
                chunk = min(chunk * 2, 1 << 22)
            elif elapsed > 2 * chunk_wall_s and chunk > 1:
                chunk = max(1, chunk // 2)
            if progress is not None:
                progress(sim.t, float(times[-1]), sim.steps)
            now = time.perf_counter()
            if guard.signum is not None:
                if ckpt_path is not None:
                    _write_checkpoint(ckpt_path, sim, identity, recorded, wall_before + now - t0)
                raise Interrupted(guard.signum, ckpt_path)
            if ckpt_path is not None and now - last_ckpt >= checkpoint_every_s:
                _write_checkpoint(ckpt_path, sim, identity, recorded, wall_before + now - t0)
                last_ckpt = now
    if area is None:
        area = sim.fields()["area"]
    wall = wall_before + time.perf_counter() - t0
    stacked = {k: np.stack([r[k] for r in recorded]) for k in recorded[0]} if recorded else {}
    return RunResult(
        scene=scene,
        method=method,
        params=dict(sim.params),
        t=np.asarray(times[: len(recorded)], dtype=float),
        fields=stacked,
        area=np.asarray(area, dtype=float),
        status=sim.status,
        reason=sim.reason,
        steps=int(sim.steps),
        wall_time_s=float(wall),
        diagnostics={**sim.diagnostics(), "setup_time_s": setup},
    )


# -- checkpoints ---------------------------------------------------------------------------

#: Parameters that say how a run is executed, not what it computes: every method gives the same
#: bits on any number of threads (tests/*/test_run_properties.py), so a run checkpointed on one
#: thread may resume on two.
EXECUTION_ONLY = ("threads", "loop_threads")


def _identity(scene: scenes.Scene, method: str, params: dict) -> str:
    numerics = {k: v for k, v in params.items() if k not in EXECUTION_ONLY}
    return json.dumps(
        {"scene": json.loads(scene.physical_key()), "method": method, "params": numerics},
        sort_keys=True,
        default=str,
    )


def _write_checkpoint(path: Path, sim, identity: str, recorded: list, wall: float) -> None:
    """Write atomically: a reader sees the previous checkpoint or this one, never a torn file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"state__{k}": np.asarray(v) for k, v in sim.state().items()}
    for i, rec in enumerate(recorded):
        for k, v in rec.items():
            arrays[f"out{i}__{k}"] = v
    meta = {
        "version": CHECKPOINT_VERSION,
        "identity": identity,
        "n_outputs": len(recorded),
        "wall_time_s": wall,
        "state_keys": sorted(sim.state()),
    }
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
    tmp.replace(path)


def _load_checkpoint(path: Path, sim, identity: str) -> tuple[list, float]:
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(bytes(data["meta"]).decode())
            if meta.get("version") != CHECKPOINT_VERSION:
                raise CheckpointError(
                    str(path),
                    meta.get("version"),
                    f"checkpoint format {meta.get('version')} is not {CHECKPOINT_VERSION}",
                )
            if meta["identity"] != identity:
                raise CheckpointError(
                    str(path),
                    "checkpoint",
                    "was written by a run of another scene, method or numerics; "
                    "resume with the same --set options, or start afresh",
                )
            state = {k: data[f"state__{k}"] for k in meta["state_keys"]}
            recorded = []
            for i in range(meta["n_outputs"]):
                prefix = f"out{i}__"
                recorded.append({k[len(prefix) :]: data[k] for k in data.files if k.startswith(prefix)})
            wall = float(meta["wall_time_s"])
    except CheckpointError:
        raise
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError, EOFError) as err:
        raise CheckpointError(
            str(path), "checkpoint", f"is corrupt or unreadable ({type(err).__name__}: {err})"
        ) from None
    try:
        sim.restore(state)
    except (KeyError, ValueError) as err:
        raise CheckpointError(str(path), "checkpoint", f"does not fit this run: {err}") from None
    return recorded, wall
