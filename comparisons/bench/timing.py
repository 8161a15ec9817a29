"""What every benchmark shares: the minimum of repeated timings, the thread count, the peak memory
of a process, and a measurement run in a fresh process (so its peak memory is its own)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numba


def best_time(fn, reps: int, min_total: float = 0.0) -> float:
    """Minimum wall time of ``fn()`` over ``reps`` calls (and at least ``min_total`` s in all)."""
    best = math.inf
    t_all = time.perf_counter()
    k = 0
    while k < reps or time.perf_counter() - t_all < min_total:
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
        k += 1
    return best


def set_threads(k: int) -> None:
    numba.set_num_threads(min(k, numba.config.NUMBA_NUM_THREADS))


def all_threads() -> int:
    return numba.config.NUMBA_NUM_THREADS


def rss_bytes(field: str = "VmRSS") -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    return 0


def reset_peak_rss() -> bool:
    """Reset the peak RSS (``VmHWM``) to the current RSS; False where the kernel does not allow it."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def in_fresh_process(module: str, call: str, row: dict) -> dict:
    """The JSON result of ``comparisons.bench.<module>.<call>`` run in a fresh Python process (so
    its peak memory is its own), or ``row`` with the error."""
    code = f"import json; from comparisons.bench import {module}; print(json.dumps({module}.{call}))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if proc.returncode != 0:
        return {**row, "error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])
