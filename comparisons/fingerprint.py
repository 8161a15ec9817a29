"""Fingerprints of the shipped scenes: a hash of every output of short runs, method by method.

A refactoring that must not change the physics ("every shipped run the same bits") is checked by
computing these before and after it and comparing the two tables::

    python -m comparisons.fingerprint --json before.json
    ... change ...
    python -m comparisons.fingerprint --json after.json --compare before.json

Each case is a shipped scene cut short (``time.t_end``) so that the whole table costs about a
minute and a half of one core; every case still takes hundreds to thousands of steps through
every term its scene switches on. The hash covers the output times, every snapshot field
(bit for bit, ``float64`` bytes), the status, the number of steps and the diagnostics that are
numbers of the physics (not wall times). Hashes are of this machine's floating point: SPH's pair
sums are vectorised at the width the CPU offers, so two machines may differ; compare tables made
on one machine.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time

import numpy as np

import scenes

from . import runner

#: (name, scene, method, overrides): the shipped scenes through every method that runs them.
CASES: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    ("straight_coast/sph", "straight_coast", "sph", ("time.t_end=7200",)),
    ("straight_coast/sph_implicit", "straight_coast", "sph", ("time.t_end=7200", "sph.stress=implicit")),
    ("straight_coast/dem", "straight_coast", "dem", ("time.t_end=21600",)),
    ("straight_coast/pymunk", "straight_coast", "pymunk", ("time.t_end=7200",)),
    ("straight_coast/grid", "straight_coast", "grid", ("time.t_end=7200",)),
    ("corner_coast/sph", "corner_coast", "sph", ("time.t_end=21600",)),
    ("corner_coast/sph_implicit", "corner_coast", "sph", ("time.t_end=21600", "sph.stress=implicit")),
    ("corner_coast/dem", "corner_coast", "dem", ("time.t_end=21600",)),
    ("corner_coast/pymunk", "corner_coast", "pymunk", ("time.t_end=7200",)),
    ("corner_coast/grid", "corner_coast", "grid", ("time.t_end=172800",)),
    ("strait/sph", "strait", "sph", ("time.t_end=21600",)),
    ("strait/sph_implicit", "strait", "sph", ("time.t_end=21600", "sph.stress=implicit")),
    ("strait/dem", "strait", "dem", ("time.t_end=21600",)),
    ("strait/grid", "strait", "grid", ("time.t_end=86400",)),
    ("two_floes/sph", "two_floes", "sph", ()),
    ("two_floes/dem", "two_floes", "dem", ()),
    ("two_floes/pymunk", "two_floes", "pymunk", ()),
    ("free_drift/sph", "free_drift", "sph", ("time.t_end=21600",)),
    ("free_drift/grid", "free_drift", "grid", ("time.t_end=21600",)),
)

#: Fields a method does not reproduce bit for bit from run to run, hashed to 9 significant digits:
#: pymunk's pressure sums its contacts' impulses in the order its space hands them out, which
#: varies between runs by round-off (docs/performance.md); its positions and velocities do not.
ROUNDED = {"pymunk": ("p",)}

#: Diagnostics that time or count the machine's work, or are texts for the reader (a note), not the
#: physics: left out of the hash.
_NOT_PHYSICS = ("time", "wall", "threads", "compile", "setup", "note")


def _physics_diagnostics(diagnostics: dict) -> dict:
    return {k: v for k, v in sorted(diagnostics.items()) if not any(w in k for w in _NOT_PHYSICS)}


def fingerprint(result: runner.RunResult) -> str:
    """A sha256 of a run's outputs: times, fields, status, steps and physics diagnostics."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(result.t, dtype=np.float64).tobytes())
    for name in sorted(result.fields):
        values = np.ascontiguousarray(result.fields[name], dtype=np.float64)
        if name in ROUNDED.get(result.method, ()):
            values = np.array([float(f"{v:.9g}") for v in values.ravel()])
        h.update(name.encode())
        h.update(values.tobytes())
    h.update(np.ascontiguousarray(result.area, dtype=np.float64).tobytes())
    info = {
        "status": result.status,
        "steps": result.steps,
        "diagnostics": _physics_diagnostics(result.diagnostics),
    }
    h.update(json.dumps(info, sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def table(names: list[str] | None = None, log=print) -> dict[str, str]:
    """Run the cases (all, or those named) and return ``{case: fingerprint}``."""
    out = {}
    for name, scene_name, method, overrides in CASES:
        if names and name not in names:
            continue
        t0 = time.perf_counter()
        result = runner.execute(scenes.load(scene_name, list(overrides)), method)
        out[name] = fingerprint(result)
        log(f"{name:30s} {out[name]}  {result.steps:7d} steps  {time.perf_counter() - t0:6.1f} s")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m comparisons.fingerprint", description=__doc__.split("\n")[0])
    parser.add_argument("--json", help="write the table to this file")
    parser.add_argument("--compare", help="a table written before: list the cases whose bits changed")
    parser.add_argument("--only", action="append", help="one case (repeatable), e.g. corner_coast/grid")
    args = parser.parse_args(argv)
    result = table(args.only)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=1, sort_keys=True)
    if args.compare:
        with open(args.compare) as fh:
            before = json.load(fh)
        changed = [k for k in result if before.get(k) != result[k]]
        for k in changed:
            print(f"CHANGED {k}: {before.get(k)} -> {result[k]}")
        print(f"{len(result) - len(changed)} of {len(result)} cases the same bits")
        return 1 if changed else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
