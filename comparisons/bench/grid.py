"""Benchmarks of the grid method: ice-cell steps per second on the corner coast, and the wall time
SPH and the grid each need to bring the straight coast's v_mean within 1 % of Eq. 41."""

from __future__ import annotations

import numpy as np

import scenes

from .. import metrics, runner

GRID_TARGET = 0.01  # |v_mean - Eq. 41| / Eq. 41 both methods must reach


def bench_grid(quick: bool) -> dict:
    """Grid cell-steps per second (corner coast, default numerics) and the SPH / grid wall-time
    ratio to the same straight-coast error (see the module docstring)."""
    t_corner = 10800.0 if quick else 86400.0
    corner = runner.execute(scenes.load("corner_coast", [f"time.t_end={t_corner}"]), "grid")
    ice_cells = int(np.count_nonzero(corner.fields["rho"][-1] > 0))
    out = {
        "grid_corner_t_end_s": t_corner,
        "grid_corner_steps": corner.steps,
        "grid_corner_wall_s": corner.wall_time_s,
        "grid_corner_ice_cells": ice_cells,
        "grid_corner_status": corner.status,
        "grid_corner_iterations_per_step": corner.diagnostics.get("iterations_per_step"),
        "grid_cell_steps_per_s": ice_cells * corner.steps / max(corner.wall_time_s, 1e-9),
    }
    t_end = 7200.0 if quick else 72000.0
    costs = {}
    for method, key, values in (("sph", "sph.C", (0.3, 0.1, 0.05)), ("grid", "grid.dx", (14000.0, 7000.0))):
        for value in values:
            result = runner.execute(scenes.load("straight_coast", [f"{key}={value}", f"time.t_end={t_end}"]), method)
            s = metrics.summarize(result)
            err = s.get("v_rel_error_late")
            out[f"{method}_straight_{key.split('.')[1]}{value:g}_v_rel_error"] = err
            out[f"{method}_straight_{key.split('.')[1]}{value:g}_wall_s"] = result.wall_time_s
            if s["status"] == "ok" and err is not None and err <= GRID_TARGET:
                costs[method] = (result.wall_time_s, f"{key}={value:g}", err)
                break
    if "sph" in costs and "grid" in costs:
        out["grid_vs_sph_cost_ratio"] = costs["sph"][0] / max(costs["grid"][0], 1e-9)
        out["grid_vs_sph_cost_runs"] = (
            f"SPH {costs['sph'][1]} ({100 * costs['sph'][2]:.2f} %, {costs['sph'][0]:.2f} s), "
            f"grid {costs['grid'][1]} ({100 * costs['grid'][2]:.2f} %, {costs['grid'][0]:.2f} s)"
        )
    else:
        out["grid_note"] = f"cost ratio not measured: runs reaching {100 * GRID_TARGET:g} % were {sorted(costs)}"
    return out
