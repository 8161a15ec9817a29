"""Helpers for the tests of every package."""

import subprocess
import sys


def run_cli(*args: str, timeout: float | None = None) -> subprocess.CompletedProcess:
    """``broken-ice ARGS`` (``python -m comparisons.cli``) in a fresh interpreter, which imports the
    tree PYTHONPATH names; its output captured as text, its return code left to the caller."""
    return subprocess.run(
        [sys.executable, "-m", "comparisons.cli", *args], capture_output=True, text=True, timeout=timeout
    )
