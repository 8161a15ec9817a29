"""``broken-ice bench``: speed, scaling and memory of the methods, measured in one run on this machine.

Every figure is a minimum over repetitions (other jobs may share the machine; the load
averages at the start and the end are recorded beside the figures). Nothing here asserts a
time. The figures (issue 7):

1. SPH pair interactions per second per core, strain-rate pass and force pass separately, on a
   100,000-particle patch. A pair interaction is one (i, k) term with |r_i - r_k| < cut-off,
   k != i, counted once per pass per ordered pair (counted exactly with a k-d tree).
2. The parallel speed-up of the two passes on all cores against one, and whether the results
   are the same bits.
3. Cost per particle-step (one core, and all cores) and peak memory per particle for 1e3 ... 1e6
   particles, each size in a fresh process: peak RSS above the process's RSS before the
   simulation was built (``/proc/self/clear_refs``), and tracemalloc's peak of numpy allocations.
4. The straight coast at C = 0.005 for 16 h: wall time and steps (the paper: 7.5 CPU hours).
5. DEM steps per second on the 824-floe corner scene against the pymunk backend, same step.
6. The SPH step against ``comparisons.baselines.sph_numpy`` on the same particles.
7. The two pair loops against PySPH (``comparisons.baselines.pysph_peer``, extra ``[peers]``).
8. Time to the answer: steps of ``sph.dt = "auto"`` against C = 0.005 to the same profile.
9. The grid method (issue 14): cell-steps per second on the corner coast, and the cost ratio
   SPH / grid: the wall time each needs to bring the straight coast's v_mean within 1 % of
   Eq. 41 (the cheapest of SPH at C = 0.3, 0.1, 0.05 and of the grid at 14, 7 km that does).
10. Memory per floe of the DEM and per body of pymunk, and the DEM's packing time per floe, for
   1e3 ... 1e5 floes of 4-10 km in free drift, each size in a fresh process as in 3 (peak RSS
   and tracemalloc's peak; the DEM's contact slots are allocated zeroed, so its RSS stays below
   the allocation until a jammed pack touches them). ``comparisons.budget`` uses these figures.
"""

from __future__ import annotations

import copy
import json
import math
import os
import platform
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import scenes

from . import metrics, runner
from .methods import simulation_class

FULL_SIZES = (1_000, 10_000, 100_000, 1_000_000)
QUICK_SIZES = (1_000, 10_000)


# -- scenes ------------------------------------------------------------------------------------

def patch_scene(n: int, periodic: bool = False, quiet: bool = False, C: float = 0.05) -> scenes.Scene:
    """A square patch of about ``n`` SPH particles at Delta = 7 km, free-drift physics (wind,
    water drag, Coriolis, no coast); periodic in y when asked; ``quiet`` switches the forcing off."""
    side = max(2, round(math.sqrt(n)))
    L = side * 7000.0
    data, label = scenes.read_table("free_drift")
    data = copy.deepcopy(data)
    data["ice"]["region"] = {"kind": "rectangle", "x": [0.0, L], "y": [0.0, L]}
    if periodic:
        data["domain"] = {"periodic_y": L}
    if quiet:
        data["physics"].update({"f": 0.0, "C_a": 0.0, "C_w": 0.0})
    data["sph"] = {"C": C}
    return scenes.Scene.from_dict(data, source=label)


def disordered_sim(scene, threads: int = 0, seed: int = 0, numerics: dict | None = None):
    """An SPH simulation of ``scene`` with jittered positions, random velocities (0.05 m/s) and
    densities 0-3 % above rho_0, so every branch of the passes (pressure, yield) is taken;
    ``numerics`` overrides the scene's SPH numerics."""
    from sph.solver import disordered
    return disordered(scene, {**scene.numerics("sph"), "threads": threads, **(numerics or {})}, seed)


def count_pairs(sim) -> int:
    """Ordered pairs (i, k), k != i, closer than the cut-off (open domain), by a k-d tree."""
    from scipy.spatial import cKDTree
    rc = math.sqrt(sim.prm.cut2) * sim.prm.h
    tree = cKDTree(np.column_stack([sim.x, sim.y]))
    return 2 * len(tree.query_pairs(rc, output_type="ndarray"))


# -- timing helpers ----------------------------------------------------------------------------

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


def _set_threads(k: int) -> None:
    import numba
    numba.set_num_threads(min(k, numba.config.NUMBA_NUM_THREADS))


def _all_threads() -> int:
    import numba
    return numba.config.NUMBA_NUM_THREADS


# -- 1, 2: pair rates and parallel speed-up ----------------------------------------------------

def _passes(sim):
    """Closures running pass 1 and pass 2 of ``sim`` at its current state (lists built)."""
    from sph import kernels
    prm = sim.prm

    def strain():
        kernels.strain_pass(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.vol, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g,
                            prm, sim.drho, sim.p, sim.eta, sim.sxx, sim.syy, sim.txy)

    def force():
        kernels.force_pass(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, prm,
                           sim.sxx, sim.syy, sim.txy, sim.segs, sim.arcs, 1.0, sim.ax, sim.ay)

    return strain, force


def bench_pairs(n: int, reps: int, min_total: float) -> dict:
    sim = disordered_sim(patch_scene(n))
    pairs = count_pairs(sim)
    strain, force = _passes(sim)
    out = {"pairs_patch_n": sim.n, "pairs_per_particle": pairs / sim.n,
           "list_entries_per_pair": float(sim.nl_start[-1]) / pairs}
    # One thread and all threads alternate, so that both see the same quiet and busy spells of
    # a shared machine; the minimum of each is kept.
    counts = sorted({1, _all_threads()})
    best = {k: [math.inf, math.inf] for k in counts}
    results = {}
    t_all = time.perf_counter()
    r = 0
    while r < reps or time.perf_counter() - t_all < min_total:
        for k in counts:
            _set_threads(k)
            for which, fn in enumerate((strain, force)):
                t0 = time.perf_counter()
                fn()
                best[k][which] = min(best[k][which], time.perf_counter() - t0)
            results[k] = (*best[k], sim.ax.copy(), sim.ay.copy(), sim.sxx.copy(), sim.drho.copy())
        r += 1
    ts1, tf1 = results[1][:2]
    out["sph_strain_pairs_per_s_per_core"] = pairs / ts1
    out["sph_force_pairs_per_s_per_core"] = pairs / tf1
    out["sph_pairs_per_s_per_core"] = 2 * pairs / (ts1 + tf1)
    kmax = max(results)
    tsk, tfk = results[kmax][:2]
    out["sph_parallel_threads"] = kmax
    out["sph_parallel_speedup"] = (ts1 + tf1) / (tsk + tfk)
    out["sph_parallel_speedup_strain"] = ts1 / tsk
    out["sph_parallel_speedup_force"] = tf1 / tfk
    same = all(np.array_equal(a, b) for a, b in zip(results[1][2:], results[kmax][2:]))
    diff = max(float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300))
               for a, b in zip(results[1][2:], results[kmax][2:]))
    out["sph_parallel_same_bits"] = bool(same)
    out["sph_parallel_max_rel_diff"] = diff
    _set_threads(_all_threads())
    return out


def bench_step_speedup(n: int, min_total: float) -> dict:
    """Whole steps (the compiled loop) on all cores against one, same particles, same bits.
    The two runs alternate in chunks of two steps (see ``bench_pairs``)."""
    scene = patch_scene(n, periodic=True)
    counts = sorted({1, _all_threads()})
    sims = {k: disordered_sim(scene, threads=k) for k in counts}
    best = {k: math.inf for k in counts}
    for sim in sims.values():
        sim.advance(sim.t + 1e9, 2)
    t_all = time.perf_counter()
    while time.perf_counter() - t_all < min_total or math.inf in best.values():
        for k, sim in sims.items():
            t0 = time.perf_counter()
            sim.advance(sim.t + 1e9, 2)
            best[k] = min(best[k], (time.perf_counter() - t0) / 2)
    fields = {}
    for k in counts:   # a fixed number of steps, for the bits
        ref = disordered_sim(scene, threads=k)
        ref.advance(ref.t + 1e9, 10)
        fields[k] = ref.fields()
    kmax = max(counts)
    same = all(np.array_equal(fields[1][f], fields[kmax][f]) for f in ("x", "y", "u", "v", "rho"))
    _set_threads(_all_threads())
    return {"sph_step_parallel_speedup": best[1] / best[kmax], "sph_step_parallel_same_bits": bool(same),
            "sph_step_s_1_thread": best[1], "sph_step_s_all_cores": best[kmax], "step_patch_n": n}


# -- 3: cost and memory per particle, one fresh process per size ---------------------------------

def _rss_bytes(field: str = "VmRSS") -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    return 0


def size_probe(n: int, threads: int, steps: int) -> dict:
    """Run in a fresh process: cost per particle-step and peak memory of an n-particle run."""
    warm = disordered_sim(patch_scene(1000, periodic=True), threads=threads)
    warm.advance(warm.t + 1e9, 3)
    del warm
    base = _rss_bytes()
    try:
        with open("/proc/self/clear_refs", "w") as f:   # reset the peak RSS to the current RSS
            f.write("5")
        hwm_ok = True
    except OSError:
        hwm_ok = False
    tracemalloc.start()
    sim = disordered_sim(patch_scene(n, periodic=True), threads=threads)
    sim.advance(sim.t + 1e9, 2)
    best = math.inf
    done = 0
    t_all = time.perf_counter()
    # At least 3 s of timed blocks: the 1e6 case takes 0.25 s a step, and with only the 4 blocks
    # of 1 s its minimum was a busy spell's (1.45x against 1.2x in quiet repeats) while the 1e3
    # case had thousands of blocks to find a quiet one.
    while done < steps or time.perf_counter() - t_all < 3.0:
        k = max(1, steps // 4)
        t0 = time.perf_counter()
        sim.advance(sim.t + 1e9, k)
        best = min(best, (time.perf_counter() - t0) / k)
        done += k
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    peak = (_rss_bytes("VmHWM") if hwm_ok else _rss_bytes()) - base
    return {"n": sim.n, "threads": threads, "s_per_particle_step": best / sim.n, "steps": done,
            "sorts": sim.diagnostics()["sorts"], "status": sim.status, "peak_rss_bytes": peak,
            "rss_bytes_per_particle": peak / sim.n, "numpy_peak_bytes_per_particle": traced_peak / sim.n,
            "hwm_reset": hwm_ok}


def _in_fresh_process(call: str, row: dict) -> dict:
    """The JSON result of ``comparisons.bench.<call>`` run in a fresh Python process (so its
    peak memory is its own), or ``row`` with the error."""
    code = f"import json; from comparisons import bench; print(json.dumps(bench.{call}))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if proc.returncode != 0:
        return {**row, "error": proc.stderr.strip().splitlines()[-1:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def bench_sizes(sizes, threads_list) -> dict:
    rows = []
    for threads in threads_list:
        for n in sizes:
            steps = max(3, int(2e6 // n))
            rows.append(_in_fresh_process(f"size_probe({n}, {threads}, {steps})", {"n": n, "threads": threads}))
    out = {"sizes": rows}
    for threads, key in ((1, "sph_cost_ratio_1e6_vs_1e3"), (_all_threads(), "sph_cost_ratio_1e6_vs_1e3_all_cores")):
        by_n = {r["n"]: r for r in rows if r.get("threads") == threads and "error" not in r}
        if by_n:
            lo, hi = by_n[min(by_n)], by_n[max(by_n)]
            out[key] = hi["s_per_particle_step"] / lo["s_per_particle_step"]
            out[key + "_sizes"] = [lo["n"], hi["n"]]
    good = [r for r in rows if "error" not in r]
    if good:
        largest = max(good, key=lambda r: r["n"])
        out["sph_bytes_per_particle"] = largest["rss_bytes_per_particle"]
        out["sph_bytes_per_particle_n"] = largest["n"]
        out["sph_numpy_bytes_per_particle"] = largest["numpy_peak_bytes_per_particle"]
    return out


# -- 9: memory per floe ---------------------------------------------------------------------------

def floe_scene(n: int) -> scenes.Scene:
    """A square of about ``n`` floes of 4-10 km at concentration 0.795 in free drift (no coast)."""
    from dem.floes import expected_floe_area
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
    warm.advance(600.0, 10)   # compile
    del warm
    base = _rss_bytes()
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        hwm_ok = True
    except OSError:
        hwm_ok = False
    # tracemalloc sees the DEM's numpy arrays; pymunk's bodies live in Chipmunk's memory, and
    # tracing its many small Python objects would inflate the RSS (6.4 against 3.7 kB a body).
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
    peak = (_rss_bytes("VmHWM") if hwm_ok else _rss_bytes()) - base
    return {"method": method, "n": sim.n, "rss_bytes_per_floe": peak / sim.n,
            "numpy_peak_bytes_per_floe": None if traced is None else traced / sim.n,
            "setup_s_per_floe": setup / sim.n, "s_per_floe_step": step / sim.n, "hwm_reset": hwm_ok}


def bench_floe_sizes(sizes) -> dict:
    rows = []
    for method in ("dem", "pymunk"):
        for n in sizes:
            rows.append(_in_fresh_process(f"floe_size_probe({method!r}, {n})", {"method": method, "n": n}))
    out = {"floe_sizes": rows}
    for method, key in (("dem", "numpy_peak_bytes_per_floe"), ("pymunk", "rss_bytes_per_floe")):
        good = [r for r in rows if r.get("method") == method and "error" not in r]
        if good:
            largest = max(good, key=lambda r: r["n"])
            out[f"{method}_bytes_per_floe"] = largest[key]
            out[f"{method}_setup_s_per_floe"] = largest["setup_s_per_floe"]
    return out


# -- 4, 8: the straight coast ----------------------------------------------------------------

def _straight(overrides):
    result = runner.execute(scenes.load("straight_coast", overrides), "sph")
    return result, metrics.summarize(result)


def bench_straight_coast(quick: bool) -> dict:
    t_end = 7200.0 if quick else 57600.0
    result, s = _straight(["sph.C=0.005", f"time.t_end={t_end}"])
    out = {"straight_coast_wall_s": result.wall_time_s, "straight_coast_steps": result.steps,
           "straight_coast_t_end_s": t_end, "straight_coast_status": result.status,
           "straight_coast_us_per_step": 1e6 * result.wall_time_s / max(result.steps, 1),
           "straight_coast_threads": result.diagnostics.get("loop_threads")}
    t_auto = 7200.0 if quick else 72000.0
    fine_res, fine = _straight(["sph.C=0.005", f"time.t_end={t_auto}"])
    auto_res, auto = _straight(["sph.dt=auto", f"time.t_end={t_auto}"])
    out.update({"auto_t_end_s": t_auto, "cfl_0005_steps": fine["steps"], "auto_steps": auto["steps"],
                "auto_step_ratio": fine["steps"] / max(auto["steps"], 1),
                "auto_v_rel_diff": abs(auto["v_mean"] - fine["v_mean"]) / abs(fine["v_mean"]),
                "auto_status": auto["status"], "auto_wall_s": auto_res.wall_time_s,
                "cfl_0005_wall_s": fine_res.wall_time_s})
    return out


# -- 9: the grid ---------------------------------------------------------------------------------

GRID_TARGET = 0.01   # |v_mean - Eq. 41| / Eq. 41 both methods must reach


def bench_grid(quick: bool) -> dict:
    """Grid cell-steps per second (corner coast, default numerics) and the SPH / grid wall-time
    ratio to the same straight-coast error (see the module docstring)."""
    t_corner = 10800.0 if quick else 86400.0
    corner = runner.execute(scenes.load("corner_coast", [f"time.t_end={t_corner}"]), "grid")
    ice_cells = int(np.count_nonzero(corner.fields["rho"][-1] > 0))
    out = {"grid_corner_t_end_s": t_corner, "grid_corner_steps": corner.steps, "grid_corner_wall_s": corner.wall_time_s,
           "grid_corner_ice_cells": ice_cells, "grid_corner_status": corner.status,
           "grid_corner_iterations_per_step": corner.diagnostics.get("iterations_per_step"),
           "grid_cell_steps_per_s": ice_cells * corner.steps / max(corner.wall_time_s, 1e-9)}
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
        out["grid_vs_sph_cost_runs"] = f"SPH {costs['sph'][1]} ({100 * costs['sph'][2]:.2f} %, {costs['sph'][0]:.2f} s), " \
                                       f"grid {costs['grid'][1]} ({100 * costs['grid'][2]:.2f} %, {costs['grid'][0]:.2f} s)"
    else:
        out["grid_note"] = f"cost ratio not measured: runs reaching {100 * GRID_TARGET:g} % were {sorted(costs)}"
    return out


# -- the implicit SPH step -----------------------------------------------------------------------

def implicit_linearisation(sim, C: float = 1.0):
    """``sim`` (implicit stress) linearised at its current velocities for a step of Courant number
    C, as the first Newton iteration of a step sees it: ``(dt, step)`` with ``step`` holding the
    residual (``ru, rv``) and the work vectors; the preconditioner's blocks are set."""
    from sph import implicit as I
    from sph import implicit_operator as op
    from sph import stepping
    dt = float(stepping.cfl_step(sim.rho, sim.u, sim.v, sim.prm, C))
    v = sim.vec
    step = {name: v[k] for name, k in (("un", I.V_UN), ("vn", I.V_VN), ("ru", I.V_RU), ("rv", I.V_RV),
                                        ("du", I.V_DU), ("dv", I.V_DV), ("zu", I.V_ZU), ("zv", I.V_ZV),
                                        ("wu", I.V_WU), ("wv", I.V_WV), ("sxx", I.V_SXX), ("syy", I.V_SYY),
                                        ("txy", I.V_TXY), ("up", I.V_UP), ("vp", I.V_VP))}
    op.kernel_gradients(sim.x, sim.y, sim.nl_start, sim.nl, sim.nl_img, sim.prm, sim.nl_g)
    I.start_step(sim.rho, sim.prm.mass, sim.vol, sim.u, sim.v, step["un"], step["vn"], step["up"], step["vp"])
    I.evaluate_residual(sim.x, sim.y, sim.u, sim.v, step["up"], step["vp"], step["un"], step["vn"], sim.rho,
                        sim.vol, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, sim.segs, sim.arcs, dt, sim.co,
                        step["sxx"], step["syy"], step["txy"], step["ru"], step["rv"], sim.red)
    op.diagonal_blocks(sim.x, sim.y, sim.vol, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, dt, sim.co)
    return dt, step


def _linear_solvers(sim, dt, step, rtol: float, direct: bool) -> dict:
    """Wall time of one linear solve ``A d = R`` to a residual reduction ``rtol``: the compiled
    matrix-free GMRES of ``sph.gmres`` against scipy.sparse with the assembled matrix."""
    import scipy.sparse.linalg as spla

    from sph.gmres import gmres

    from .baselines import sph_sparse
    n = sim.n
    r = np.concatenate([step["ru"], step["rv"]])
    out = {}
    kdim = sim.kb.shape[0] - 1

    def matrix_free():
        return gmres(sim.x, sim.y, sim.rho, sim.vol, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, sim.segs,
                     sim.arcs, dt, sim.co, step["ru"], step["rv"], step["du"], step["dv"], step["zu"], step["zv"],
                     step["wu"], step["wv"], step["sxx"], step["syy"], step["txy"], sim.kb, sim.hs, sim.red, rtol)
    its = matrix_free()
    out["matrix_free_s"] = best_time(matrix_free, 3)
    out["matrix_free_iterations"] = int(its)
    out["matrix_free_krylov_dim"] = int(kdim)
    t0 = time.perf_counter()
    A = sph_sparse.assemble(sim, dt)
    out["assemble_s"] = time.perf_counter() - t0
    out["nnz_per_row"] = A.nnz / (2 * n)
    d_mf = np.concatenate([step["du"], step["dv"]])
    out["matrix_free_residual"] = float(np.linalg.norm(r - A @ d_mf) / np.linalg.norm(r))
    M = sph_sparse.block_jacobi(sim)
    for name, make in (("scipy_gmres_block_jacobi", lambda: M), ("scipy_gmres_ilu", None), ("pyamg", None)):
        try:
            t0 = time.perf_counter()
            if name == "scipy_gmres_ilu":
                ilu = spla.spilu(A.tocsc(), drop_tol=1e-4, fill_factor=10)
                prec = spla.LinearOperator(A.shape, ilu.solve)
            elif name == "pyamg":
                import pyamg
                ml = pyamg.smoothed_aggregation_solver(A, symmetry="nonsymmetric")
                prec = ml.aspreconditioner()
            else:
                prec = make()
            setup = time.perf_counter() - t0
            t0 = time.perf_counter()
            count = [0]
            d, info = spla.gmres(A, r, rtol=rtol, restart=kdim, maxiter=20, M=prec,
                                 callback=lambda *_: count.__setitem__(0, count[0] + 1), callback_type="pr_norm")
            out[f"{name}_setup_s"] = setup
            out[f"{name}_solve_s"] = time.perf_counter() - t0
            out[f"{name}_iterations"] = count[0]
            out[f"{name}_residual"] = float(np.linalg.norm(r - A @ d) / np.linalg.norm(r))
        except ImportError:
            out[f"{name}_note"] = "not installed (pip install pyamg)"
        except Exception as err:   # a preconditioner that cannot be built is itself a result
            out[f"{name}_note"] = f"failed: {type(err).__name__}: {err}"[:200]
    if direct:
        t0 = time.perf_counter()
        d = spla.spsolve(A.tocsc(), r)
        out["scipy_direct_s"] = time.perf_counter() - t0
        out["scipy_direct_residual"] = float(np.linalg.norm(r - A @ d) / np.linalg.norm(r))
    return out


def bench_implicit(quick: bool) -> dict:
    """The implicit SPH step (``sph.stress = "implicit"``): one Newton linear solve on the corner's
    jammed pack (839 particles, eta_max = 1e11, C = 1) and on a patch of 1e5 particles, matrix-free
    against scipy.sparse; the chatter of the jammed pack for both schemes; and the corner speed-up
    of issue 13 from the runs of the ``corner_speed_vs_accuracy`` figure, when they are cached."""
    import sph
    res = {}
    t_jam = 21600.0 if quick else 86400.0
    corner = scenes.load("corner_coast", ["sph.stress=implicit", "sph.C=1", "time.t_end=%g" % t_jam])
    from sph.solver import on_threads
    sim = sph.Simulation(corner)
    sim.advance(t_jam, 10**9)
    with on_threads(sim.loop_threads):   # one thread below sph.solver.PARALLEL_MIN_PARTICLES, as in a run
        dt, step = implicit_linearisation(sim)
        for k, v in _linear_solvers(sim, dt, step, 1e-2, direct=True).items():
            res[f"sph_implicit_la_corner_{k}"] = v
    n_patch = 2_500 if quick else 100_000   # --quick: ILU's set-up alone takes a minute at 1e4
    psim = disordered_sim(patch_scene(n_patch, periodic=True), numerics={"stress": "implicit", "C": 1.0})
    with on_threads(psim.loop_threads):
        dt, step = implicit_linearisation(psim)
        for k, v in _linear_solvers(psim, dt, step, 1e-2, direct=False).items():
            res[f"sph_implicit_la_patch_{k}"] = v
    res["sph_implicit_la_patch_n"] = psim.n
    res.update(bench_chatter(quick))
    res.update(corner_speedup())
    return res


def chatter(scene, numerics: dict, t_start: float, steps: int = 200, box: str = "jammed") -> dict:
    """Step-to-step velocity noise of the ice in ``box``: from ``t_start``, the mean over particles
    and steps of |v_{n+1} - v_n| (m/s per step), its rate per second, and the box's mean speed."""
    import sph
    sim = sph.Simulation(scene, numerics)
    sim.advance(t_start, 10**9)
    b = {bx.name: bx for bx in scene.boxes}[box]
    prev = sim.fields()
    sel = b.contains(prev["x"], prev["y"])
    jumps, dts = [], []
    for _ in range(steps):
        t0 = sim.t
        sim.advance(sim.t + 1e6, 1)
        f = sim.fields()
        jumps.append(np.mean(np.hypot(f["u"][sel] - prev["u"][sel], f["v"][sel] - prev["v"][sel])))
        dts.append(sim.t - t0)
        prev = f
    speed = float(np.mean(np.hypot(prev["u"][sel], prev["v"][sel])))
    return {"per_step_m_s": float(np.mean(jumps)), "per_s_m_s2": float(np.mean(jumps) / np.mean(dts)),
            "dt_s": float(np.mean(dts)), "n": int(sel.sum()), "box_speed_m_s": speed, "status": sim.status}


def bench_chatter(quick: bool) -> dict:
    """``chatter`` of the corner's jammed pack from day 3 (quick: day 0.25), explicit at the paper's
    C = 0.1 and implicit at C = 1 (eta_max = 1e11)."""
    out = {}
    t0 = 21600.0 if quick else 3 * 86400.0
    for name, sets in (("explicit", ["sph.C=0.1"]), ("implicit", ["sph.C=1", "sph.stress=implicit"])):
        scene = scenes.load("corner_coast", sets)
        c = chatter(scene, scene.numerics("sph"), t0, steps=20 if quick else 200)
        for k, v in c.items():
            out[f"sph_chatter_{name}_{k}"] = v
    return out


def corner_speedup() -> dict:
    """``sph_implicit_corner_speedup`` from the cached runs of the ``corner_speed_vs_accuracy``
    figure (``broken-ice figures --long`` computes them: hours); None when they are missing."""
    from . import sweep
    from .figures import corner_speed_vs_accuracy as fig
    from .figures.common import Runs
    cases = fig.cases(False)
    table = sweep.cached_cases(cases)
    if len(table) < len(set(cases)):
        return {"sph_implicit_corner_speedup": None,
                "sph_implicit_corner_note": "runs of corner_speed_vs_accuracy not cached: broken-ice figures --long"}
    out = {}
    for eta, sp in fig.speedups(Runs(table), False).items():
        key = f"sph_implicit_corner_speedup_eta{eta:g}"
        out[key] = sp["speedup"]
        out[key + "_runs"] = (f"explicit {sp['explicit'].overrides if sp['explicit'] else None} "
                              f"{sp['explicit_wall_s']:.0f} s, implicit {sp['implicit'].overrides if sp['implicit'] else None} "
                              f"{sp['implicit_wall_s']:.0f} s")
    out["sph_implicit_corner_speedup"] = out.get("sph_implicit_corner_speedup_eta1e+11")
    return out


# -- 5: DEM against pymunk -----------------------------------------------------------------------

def bench_dem(quick: bool) -> dict:
    """DEM against pymunk steps per second on the 824-floe corner scene, same step for both.

    Both backends are timed in a representative state: after one simulated day (``--quick``:
    2 h), when the pack has formed its contacts against the coast, not from t = 0, when no floe
    touches another. The step is the DEM's own (its ``dt = "auto"``), given to both as a fixed
    step. The timed blocks of the two alternate so that both see the same busy spells of a
    shared machine; best of three.
    """
    try:
        dem_cls = simulation_class("dem")
        pym_cls = simulation_class("pymunk")
    except Exception as err:  # the DEM backends are still being written
        return {"dem_note": f"skipped: the DEM backends are not importable ({type(err).__name__}: {err})"}
    scene = scenes.load("corner_coast")
    probe = dem_cls(scene, scene.numerics("dem"))
    # The DEM's own step (its "auto" resolves it), given to both backends as a fixed step.
    dt = probe.params.get("dt_s", probe.params.get("dt"))
    dt = float(dt) if isinstance(dt, (int, float)) else 10.0
    warmup = 7200.0 if quick else 86400.0
    steps = 50 if quick else 500
    out = {"dem_dt_s": dt, "dem_n_floes": probe.n, "dem_warmup_s": warmup}
    sims = {}
    for name, cls in (("dem", dem_cls), ("pymunk", pym_cls)):
        sim = cls(scene, {**scene.numerics(name), "dt": dt})
        sim.advance(warmup, 10**9)   # compile, then form the contacts of a day's pack
        sims[name] = sim
    best = {name: math.inf for name in sims}
    for _ in range(3):
        for name, sim in sims.items():
            t0 = time.perf_counter()
            sim.advance(sim.t + steps * dt * (1 + 1e-9), steps)
            best[name] = min(best[name], (time.perf_counter() - t0) / steps)
    for name, sim in sims.items():
        out[f"{name}_steps_per_s"] = 1.0 / best[name]
        out[f"{name}_status"] = sim.status
    out["dem_contacts"] = sims["dem"].diagnostics().get("n_contacts")
    out["dem_vs_pymunk_speedup"] = out["dem_steps_per_s"] / out["pymunk_steps_per_s"]
    return out


# -- 6: against the numpy step --------------------------------------------------------------------

def bench_numpy(n: int, reps: int) -> dict:
    """Our step (the compiled loop, lists reused between sorts, on one core and on all) and our
    evaluation from scratch (lists rebuilt, both passes, every force term, one core) against the
    numpy step, which builds its k-d tree and evaluates everything each step (its kicks, about
    1 % of it, are not timed). All alternate, ``reps`` rounds, minimum of each."""
    from comparisons.baselines import sph_numpy
    scene = patch_scene(n, periodic=True)
    sim = disordered_sim(scene)
    counts = sorted({1, _all_threads()})
    steppers = {k: disordered_sim(scene, threads=k) for k in counts}
    for st in steppers.values():
        st.advance(st.t + 1e9, 2)

    def theirs():
        return sph_numpy.evaluate(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.prm, sim.segs, sim.arcs, 1.0)

    ref = theirs()
    best = {"numpy": math.inf, "scratch": math.inf, **{k: math.inf for k in counts}}
    for _ in range(reps):
        t0 = time.perf_counter()
        theirs()
        best["numpy"] = min(best["numpy"], time.perf_counter() - t0)
        _set_threads(1)
        t0 = time.perf_counter()
        sim.evaluate(1.0)
        best["scratch"] = min(best["scratch"], time.perf_counter() - t0)
        for k, st in steppers.items():
            t0 = time.perf_counter()
            st.advance(st.t + 1e9, 2)
            best[k] = min(best[k], (time.perf_counter() - t0) / 2)
    _set_threads(_all_threads())
    sim.evaluate(1.0)
    scale = np.abs(ref["ax"]).max() + np.abs(ref["ay"]).max()
    kmax = max(counts)
    return {"numpy_patch_n": sim.n, "numpy_step_s": best["numpy"], "sph_step_s_1_core": best[1],
            "sph_step_s_all_cores": best[kmax], "sph_evaluate_from_scratch_s_1_core": best["scratch"],
            "sph_vs_numpy_max_rel_diff": float(max(np.abs(sim.ax - ref["ax"]).max(),
                                                   np.abs(sim.ay - ref["ay"]).max()) / scale),
            "sph_vs_numpy_speedup": best["numpy"] / best[kmax],
            "sph_vs_numpy_speedup_1_core": best["numpy"] / best[1],
            "sph_vs_numpy_speedup_from_scratch_1_core": best["numpy"] / best["scratch"]}


# -- 7: against PySPH -----------------------------------------------------------------------------

def bench_pysph(n: int, reps: int, min_total: float) -> dict:
    from comparisons.baselines import pysph_peer
    if not pysph_peer.available():
        return {"pysph_note": "skipped: PySPH is not installed (pip install '.[peers]')"}
    sim = disordered_sim(patch_scene(n, quiet=True))
    pairs = count_pairs(sim)
    peer = pysph_peer.Peer(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.vol, sim.prm)
    ref = peer.evaluate()
    strain, force = _passes(sim)
    _set_threads(1)
    strain()
    force()
    t_peer = t_ours = math.inf
    t_all = time.perf_counter()
    r = 0
    while r < reps or time.perf_counter() - t_all < min_total:   # alternate, keep the minima
        t0 = time.perf_counter()
        peer.evaluate()
        t_peer = min(t_peer, time.perf_counter() - t0)
        t0 = time.perf_counter()
        strain()
        force()
        t_ours = min(t_ours, time.perf_counter() - t0)
        r += 1
    _set_threads(_all_threads())
    scale = np.abs(ref["ax"]).max() + np.abs(ref["ay"]).max()
    return {"pysph_patch_n": sim.n, "pysph_pairs_per_s_per_core": 2 * pairs / t_peer,
            "sph_pairs_per_s_per_core_same_run": 2 * pairs / t_ours, "sph_vs_pysph_speedup": t_peer / t_ours,
            "sph_vs_pysph_max_rel_diff": float(max(np.abs(sim.ax - ref["ax"]).max(),
                                                   np.abs(sim.ay - ref["ay"]).max()) / scale),
            "sph_vs_pysph_drho_max_rel_diff": float(np.abs(sim.drho - ref["drho"]).max()
                                                    / np.abs(ref["drho"]).max())}


# -- before / after: the same measurement on another checkout -----------------------------------

_TREE_PROBE = r"""
import json, math, sys, time
import numba, numpy as np
from comparisons import bench
from sph import kernels
sim = bench.disordered_sim(bench.patch_scene(100_000))
pairs = bench.count_pairs(sim)
prm = sim.prm
if hasattr(sim, "nl"):                      # neighbour lists (this tree)
    lists = (sim.nl_start, sim.nl, sim.nl_img) + ((sim.nl_g,) if hasattr(sim, "nl_g") else ())
    strain = lambda: kernels.strain_pass(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.vol, *lists, prm, sim.drho,
                                         sim.p, sim.eta, sim.sxx, sim.syy, sim.txy)
    force = lambda: kernels.force_pass(sim.x, sim.y, sim.u, sim.v, sim.rho, *lists, prm, sim.sxx, sim.syy, sim.txy,
                                       sim.segs, sim.arcs, 1.0, sim.ax, sim.ay)
else:                                       # cell ranges (b3fbcd0)
    g = sim.grid_i
    cs = sim.cell_start[: g[3] + 1]
    strain = lambda: kernels.strain_pass(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.vol, sim.pcell, cs, g[0], g[1],
                                         g[4], g[2], prm, sim.drho, sim.p, sim.eta, sim.sxx, sim.syy, sim.txy)
    force = lambda: kernels.force_pass(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.pcell, cs, g[0], g[1], g[4], g[2],
                                       prm, sim.sxx, sim.syy, sim.txy, sim.segs, sim.arcs, 1.0, sim.ax, sim.ay)
best = {}
for _ in range(20):
    for k in (1, 2):
        numba.set_num_threads(k)
        for name, fn in (("strain", strain), ("force", force)):
            t0 = time.perf_counter()
            fn()
            best[f"{name}_{k}"] = min(best.get(f"{name}_{k}", math.inf), time.perf_counter() - t0)
import scenes, sph
for k in (1, 2):
    s = sph.Simulation(scenes.load("straight_coast", [f"sph.threads={k}"]))
    s.advance(60.0, 10**9)
    t = math.inf
    for _ in range(3):
        n0, t0 = s.steps, time.perf_counter()
        s.advance(s.t + 600.0, 10**9)
        t = min(t, (time.perf_counter() - t0) / (s.steps - n0))
    best[f"straight_coast_s_per_step_{k}"] = t
print(json.dumps({"pairs": pairs, **best}))
"""


def before_after(old_root: str, rounds: int = 3) -> dict:
    """Pass rates (100k open patch) and straight-coast step times of the checkout at
    ``old_root`` (for example ``git worktree add /tmp/before b3fbcd0``) and of this one, each in
    its own process, alternating ``rounds`` times; minima. Not part of ``main``."""
    import tempfile
    here = str(Path(__file__).resolve().parents[1])
    out: dict = {}
    for _ in range(rounds):
        for label, root in (("before", old_root), ("after", here)):
            env = {**os.environ, "PYTHONPATH": root,
                   "NUMBA_CACHE_DIR": os.path.join(tempfile.gettempdir(), f"numba-cache-{label}")}
            proc = subprocess.run([sys.executable, "-c", _TREE_PROBE], cwd=root, env=env, capture_output=True,
                                  text=True, check=True)
            res = json.loads(proc.stdout.strip().splitlines()[-1])
            for k, v in res.items():
                key = f"{label}_{k}"
                out[key] = v if k == "pairs" else min(out.get(key, math.inf), v)
    for label in ("before", "after"):
        for k in (1, 2):
            for name in ("strain", "force"):
                out[f"{label}_{name}_pairs_per_s_{k}"] = out[f"{label}_pairs"] / out[f"{label}_{name}_{k}"]
    return out


# -- the table ------------------------------------------------------------------------------------

ROWS = [
    # key, label, unit, format
    ("sph_pairs_per_s_per_core", "SPH pair interactions per core (both passes)", "1/s", ".3g"),
    ("sph_strain_pairs_per_s_per_core", "  strain-rate pass", "1/s", ".3g"),
    ("sph_force_pairs_per_s_per_core", "  force pass", "1/s", ".3g"),
    ("list_entries_per_pair", "  list entries per real pair", "", ".3f"),
    ("sph_parallel_speedup", "parallel speed-up of the passes, all cores vs 1", "x", ".2f"),
    ("sph_parallel_same_bits", "  same bits as one thread", "", ""),
    ("sph_step_parallel_speedup", "parallel speed-up of whole steps", "x", ".2f"),
    ("sph_cost_ratio_1e6_vs_1e3", "cost per particle-step, largest / smallest size, 1 core", "x", ".2f"),
    ("sph_cost_ratio_1e6_vs_1e3_all_cores", "  the same on all cores", "x", ".2f"),
    ("sph_bytes_per_particle", "peak memory per particle (RSS), largest size", "B", ".0f"),
    ("sph_numpy_bytes_per_particle", "  numpy allocations (tracemalloc)", "B", ".0f"),
    ("straight_coast_wall_s", "straight coast, C = 0.005, 16 h: wall time", "s", ".2f"),
    ("straight_coast_steps", "  steps", "", "d"),
    ("straight_coast_us_per_step", "  per step", "us", ".1f"),
    ("dem_vs_pymunk_speedup", "DEM / pymunk steps per second, corner scene after warm-up", "x", ".2f"),
    ("dem_warmup_s", "  warm-up, simulated (1 day; --quick 2 h)", "s", ".0f"),
    ("dem_steps_per_s", "  DEM", "1/s", ".1f"),
    ("pymunk_steps_per_s", "  pymunk", "1/s", ".1f"),
    ("sph_vs_numpy_speedup", "SPH step (all cores) / numpy step", "x", ".1f"),
    ("sph_vs_numpy_speedup_1_core", "  SPH on one core", "x", ".1f"),
    ("sph_vs_numpy_speedup_from_scratch_1_core", "  SPH evaluation from scratch (lists rebuilt), 1 core", "x", ".1f"),
    ("sph_vs_numpy_max_rel_diff", "  max |a - a_numpy| / max |a|", "", ".1e"),
    ("sph_vs_pysph_speedup", "SPH pair loops / PySPH's, 1 core", "x", ".1f"),
    ("pysph_pairs_per_s_per_core", "  PySPH pair interactions per core", "1/s", ".3g"),
    ("sph_vs_pysph_max_rel_diff", "  max |a - a_pysph| / max |a|", "", ".1e"),
    ("auto_steps", "dt = auto: steps to the C = 0.005 profile", "", "d"),
    ("cfl_0005_steps", "  C = 0.005 steps", "", "d"),
    ("auto_step_ratio", "  ratio", "x", ".1f"),
    ("auto_v_rel_diff", "  |v_mean(auto) - v_mean(C = 0.005)| / v_mean", "", ".2e"),
    ("dem_bytes_per_floe", "DEM memory per floe (allocated), largest size", "B", ".0f"),
    ("dem_setup_s_per_floe", "  packing and set-up per floe", "s", ".2g"),
    ("pymunk_bytes_per_floe", "pymunk memory per body (RSS), largest size", "B", ".0f"),
    ("grid_cell_steps_per_s", "grid: ice-cell steps per second, corner coast (1 day; --quick 3 h)", "1/s", ".3g"),
    ("grid_corner_iterations_per_step", "  nonlinear iterations per step", "", ".1f"),
    ("grid_vs_sph_cost_ratio", "grid: SPH / grid wall time to v_mean within 1 % of Eq. 41", "x", ".1f"),
    ("grid_vs_sph_cost_runs", "  the runs", "", ""),
]


def table(res: dict) -> str:
    lines = []
    for key, label, unit, fmt in ROWS:
        if key not in res:
            continue
        v = res[key]
        text = format(v, fmt) if fmt and isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
        lines.append(f"{label:58s} {text:>12s} {unit}")
    for key in sorted(k for k in res if k.endswith("_note")):
        lines.append(f"note: {res[key]}")
    if "sizes" in res:
        lines.append("")
        lines.append(f"{'n':>9s} {'threads':>7s} {'ns/particle-step':>17s} {'RSS B/particle':>15s} "
                     f"{'numpy B/particle':>17s}")
        for r in res["sizes"]:
            if "error" in r:
                lines.append(f"{r['n']:>9d} {r['threads']:>7d}  failed: {r['error']}")
                continue
            lines.append(f"{r['n']:>9d} {r['threads']:>7d} {1e9 * r['s_per_particle_step']:>17.1f} "
                         f"{r['rss_bytes_per_particle']:>15.0f} {r['numpy_peak_bytes_per_particle']:>17.0f}")
    return "\n".join(lines)


def main(args) -> int:
    quick = bool(getattr(args, "quick", False))
    res: dict = {"quick": quick, "machine": {"cpu": platform.processor() or platform.machine(),
                                              "cores": os.cpu_count(), "numba_threads": _all_threads(),
                                              "python": platform.python_version()},
                 "load_average_start": os.getloadavg()}
    t0 = time.perf_counter()
    reps = 3 if quick else 15
    steps = [
        ("pairs", lambda: bench_pairs(10_000 if quick else 100_000, reps, 2.0 if quick else 20.0)),
        ("step_speedup", lambda: bench_step_speedup(10_000 if quick else 100_000, 1.0 if quick else 20.0)),
        ("sizes", lambda: bench_sizes(QUICK_SIZES if quick else FULL_SIZES, (1,) if quick else (1, _all_threads()))),
        ("straight_coast", lambda: bench_straight_coast(quick)),
        ("dem", lambda: bench_dem(quick)),
        ("numpy", lambda: bench_numpy(2_500 if quick else 100_000, reps)),
        ("pysph", lambda: bench_pysph(2_500 if quick else 100_000, reps, 1.0 if quick else 10.0)),
        ("floe_sizes", lambda: bench_floe_sizes((1_000,) if quick else (1_000, 10_000, 100_000))),
        ("grid", lambda: bench_grid(quick)),
        ("implicit", lambda: bench_implicit(quick)),
    ]
    for name, fn in steps:
        t_part = time.perf_counter()
        try:
            res.update(fn())
        except Exception as err:  # one failing figure must not lose the others
            res[f"{name}_note"] = f"failed: {type(err).__name__}: {err}"
        res.setdefault("part_wall_s", {})[name] = time.perf_counter() - t_part
        print(f"  [{name}: {time.perf_counter() - t_part:.1f} s]", file=sys.stderr, flush=True)
    res["load_average_end"] = os.getloadavg()
    res["bench_wall_s"] = time.perf_counter() - t0
    print(table(res))
    print(f"\nload averages (1, 5, 15 min): start {res['load_average_start']}, end {res['load_average_end']}; "
          f"{res['bench_wall_s']:.0f} s in all")
    if getattr(args, "json", None):
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(res, indent=1, default=float) + "\n")
    return 0
