"""The code versions that cache keys and outputs record.

A run folder holds two kinds of files: what the method computed (``snapshots.npz``, ``run.json``)
and what the harness derives from it (``summary.json`` and the probe, gate and edge tables). They
are versioned apart:

- :func:`run_code_version` (``code_version`` in ``params.json``, and the cache key): the package
  version plus a hash of the files that decide what a method computes: ``scenes/``, the method's
  own package and the harness that runs it (``runner.py``, ``methods.py``). Editing a solver
  re-runs that solver's runs only.
- :func:`summary_code_version` (``summary_code_version`` in ``params.json``): a hash of the files
  that turn the outputs into numbers: ``scenes/`` (the probes, gates and coasts they read), the
  summary, probe, gate, edge, arch and output modules and ``analytic/`` (the straight coast's
  reference). Editing one of them does not re-run anything: a cached run whose summary is older
  has it derived again from its own snapshots when it is next read (:func:`comparisons.cache.get_run`),
  seconds instead of the hours of the runs.
"""

from __future__ import annotations

import hashlib
from functools import cache
from importlib import metadata
from pathlib import Path

from .methods import package_of

_ROOT = Path(__file__).resolve().parent.parent
#: The harness files that decide what a run computes.
RUN_HARNESS = ("runner.py", "methods.py")
#: The harness files that derive the summary and the tables from a run's outputs.
SUMMARY_HARNESS = ("metrics.py", "probes.py", "edges.py", "gates.py", "arch.py", "output.py", "results.py")


def package_version() -> str:
    try:
        return metadata.version("broken-ice")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def _hash(files: list[Path]) -> str:
    h = hashlib.sha256(package_version().encode())
    for f in files:
        h.update(str(f.relative_to(_ROOT)).encode())
        h.update(f.read_bytes())
    return f"{package_version()}+{h.hexdigest()[:12]}"


def _scenes() -> list[Path]:
    return sorted((_ROOT / "scenes").rglob("*.py"))


@cache
def run_code_version(method: str) -> str:
    """The version of the code that decides what ``method`` computes."""
    files = _scenes() + sorted((_ROOT / package_of(method)).rglob("*.py"))
    return _hash(files + [_ROOT / "comparisons" / name for name in RUN_HARNESS])


@cache
def summary_code_version() -> str:
    """The version of the code that derives a run's summary and tables from its outputs."""
    files = _scenes() + [_ROOT / "comparisons" / name for name in SUMMARY_HARNESS]
    return _hash(files + sorted((_ROOT / "analytic").rglob("*.py")))
