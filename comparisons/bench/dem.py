"""Benchmarks of the discrete floes: memory per floe of the DEM and per body of pymunk, and the
DEM's packing time per floe, by size, each size in a fresh process (:mod:`comparisons.budget`
uses these figures)."""

from __future__ import annotations

import copy
import math
import time
import tracemalloc

import scenes
from dem.floes import expected_floe_area

from ..methods import simulation_class
from .timing import in_fresh_process, reset_peak_rss, rss_bytes


def floe_scene(n: int) -> scenes.Scene:
    """A square of about ``n`` floes of 4-10 km at concentration 0.795 in free drift (no coast)."""
    side = math.sqrt(n * expected_floe_area(4000.0, 10000.0) / 0.795)
    data, label = scenes.read_table("free_drift")
    data = copy.deepcopy(data)
    data["ice"]["region"] = {"kind": "rectangle", "x": [0.0, side], "y": [0.0, side]}
    data["ice"]["concentration"] = 0.795
    return scenes.Scene.from_dict(data, source=label)


def floe_size_probe(method: str, n: int) -> dict:
    """Run in a fresh process: peak memory per floe (body), set-up and step time of ``method``."""
    cls = simulation_class(method)
    warm = cls(floe_scene(200))
    warm.advance(600.0, 10)  # compile
    del warm
    base = rss_bytes()
    hwm_ok = reset_peak_rss()
    # tracemalloc sees the DEM's numpy arrays; pymunk's bodies live in Chipmunk's memory, and
    # tracing its many small Python objects would inflate the RSS it measures (docs/performance.md).
    traced_run = method == "dem"
    if traced_run:
        tracemalloc.start()
    t0 = time.perf_counter()
    sim = cls(floe_scene(n))
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.advance(sim.t + 1e9, 5)
    step = (time.perf_counter() - t0) / 5
    sim.fields()
    traced = tracemalloc.get_traced_memory()[1] if traced_run else None
    tracemalloc.stop()
    peak = (rss_bytes("VmHWM") if hwm_ok else rss_bytes()) - base
    return {
        "method": method,
        "n": sim.n,
        "rss_bytes_per_floe": peak / sim.n,
        "numpy_peak_bytes_per_floe": None if traced is None else traced / sim.n,
        "setup_s_per_floe": setup / sim.n,
        "s_per_floe_step": step / sim.n,
        "hwm_reset": hwm_ok,
    }


def bench_floe_sizes(sizes) -> dict:
    rows = []
    for method in ("dem", "pymunk"):
        for n in sizes:
            rows.append(in_fresh_process("dem", f"floe_size_probe({method!r}, {n})", {"method": method, "n": n}))
    out = {"floe_sizes": rows}
    for method, key in (("dem", "numpy_peak_bytes_per_floe"), ("pymunk", "rss_bytes_per_floe")):
        good = [r for r in rows if r.get("method") == method and "error" not in r]
        if good:
            largest = max(good, key=lambda r: r["n"])
            out[f"{method}_bytes_per_floe"] = largest[key]
            out[f"{method}_setup_s_per_floe"] = largest["setup_s_per_floe"]
    return out
