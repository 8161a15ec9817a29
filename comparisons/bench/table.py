"""The table of ``broken-ice bench``: every benchmark run in one call, printed, and written as JSON
(``--json``; docs/bench.json is one such file)."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

from scenes import SceneError

from . import dem, grid, peers, roofline, sph
from .timing import all_threads

#: SPH patch sizes of the cost and memory table (particles)
FULL_SIZES = (1_000, 10_000, 100_000, 1_000_000)
QUICK_SIZES = (1_000, 10_000)


ROWS = [
    # key, label, unit, format
    ("sph_pairs_per_s_per_core", "SPH pair interactions per core (both passes)", "1/s", ".3g"),
    ("sph_strain_pairs_per_s_per_core", "  strain-rate pass", "1/s", ".3g"),
    ("sph_force_pairs_per_s_per_core", "  force pass", "1/s", ".3g"),
    ("list_entries_per_pair", "  list entries per real pair", "", ".3f"),
    ("roofline_reachable_pairs_per_s", "  roofline: the best reachable, both passes, 1 core", "1/s", ".3g"),
    ("roofline_fraction", "  reached", "", ".2f"),
    ("roofline_strain_reachable_pairs_per_s", "  strain-rate pass: its ceiling", "1/s", ".3g"),
    ("roofline_strain_bound", "    set by", "", ""),
    ("roofline_strain_fraction", "    reached", "", ".2f"),
    ("roofline_strain_flops_per_pair", "    flop per pair (counted in its machine code)", "", ".1f"),
    ("roofline_strain_bytes_per_pair", "    bytes of memory traffic per pair", "B", ".1f"),
    ("roofline_force_reachable_pairs_per_s", "  force pass: its ceiling", "1/s", ".3g"),
    ("roofline_force_bound", "    set by", "", ""),
    ("roofline_force_fraction", "    reached", "", ".2f"),
    ("roofline_force_flops_per_pair", "    flop per pair (counted in its machine code)", "", ".1f"),
    ("roofline_force_bytes_per_pair", "    bytes of memory traffic per pair", "B", ".1f"),
    ("roofline_implicit_gradient_pairs_per_s", "  implicit product: gradient pass, 1 core", "1/s", ".3g"),
    ("roofline_implicit_gradient_fraction", "    of its ceiling (gathers or compute)", "", ".2f"),
    ("roofline_implicit_divergence_pairs_per_s", "  implicit product: divergence pass, 1 core", "1/s", ".3g"),
    ("roofline_implicit_divergence_fraction", "    of its ceiling (gathers or compute)", "", ".2f"),
    ("roofline_peak_flops_per_s_1_core", "  machine: FMA peak, 1 core", "flop/s", ".3g"),
    ("roofline_peak_flops_per_s_all_cores", "    all cores", "flop/s", ".3g"),
    ("roofline_triad_bytes_per_s_1_core", "    STREAM triad, 1 core", "B/s", ".3g"),
    ("roofline_triad_bytes_per_s_all_cores", "    all cores", "B/s", ".3g"),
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
    ("dem_vs_pymunk_per_day", "  per simulated day (each at its own step)", "x", ".2f"),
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
    ("grid_vs_veris_speedup", "grid mEVP step / veris's (its faster backend), mehlmann_box", "x", ".1f"),
    ("veris_numpy_step_s", "  veris numpy, per step (64 x 64, 400 its; --quick 32 x 32, 100)", "s", ".3g"),
    ("veris_jax_step_s", "  veris JAX, per step", "s", ".3g"),
    ("grid_mevp_step_s", "  our grid, per step", "s", ".3g"),
    ("veris_jax_vs_numpy_max_rel_diff", "  veris: max |speed_jax - speed_numpy| / max speed", "", ".1e"),
    ("auto_steps", "dt = auto: steps to the C = 0.005 profile", "", "d"),
    ("cfl_0005_steps", "  C = 0.005 steps", "", "d"),
    ("auto_step_ratio", "  ratio", "x", ".1f"),
    ("auto_v_rel_diff", "  |v_mean(auto) - v_mean(C = 0.005)| / v_mean", "", ".2e"),
    ("dem_bytes_per_floe", "DEM memory per floe (allocated), largest size", "B", ".0f"),
    ("dem_setup_s_per_floe", "  packing and set-up per floe", "s", ".2g"),
    ("pymunk_bytes_per_floe", "pymunk memory per body (RSS), largest size", "B", ".0f"),
    ("sph_implicit_jam_speedup", "implicit SPH: speed-up on a short jam (own reference, side by side)", "x", ".1f"),
    ("sph_implicit_jam_runs", "  the runs", "", ""),
    ("sph_implicit_corner_priced_speedup", "implicit SPH: the corner's 4 days priced by step costs", "x", ".1f"),
    ("sph_implicit_corner_priced_runs", "  the runs", "", ""),
    ("sph_implicit_corner_figure_speedup", "  the --long figure's own value (cached runs)", "x", ".1f"),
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
        lines.append(
            f"{'n':>9s} {'threads':>7s} {'ns/particle-step':>17s} {'RSS B/particle':>15s} {'numpy B/particle':>17s}"
        )
        for r in res["sizes"]:
            if "error" in r:
                lines.append(f"{r['n']:>9d} {r['threads']:>7d}  failed: {r['error']}")
                continue
            lines.append(
                f"{r['n']:>9d} {r['threads']:>7d} {1e9 * r['s_per_particle_step']:>17.1f} "
                f"{r['rss_bytes_per_particle']:>15.0f} {r['numpy_peak_bytes_per_particle']:>17.0f}"
            )
    return "\n".join(lines)


def main(args) -> int:
    quick = bool(getattr(args, "quick", False))
    res: dict = {
        "quick": quick,
        "machine": {
            "cpu": platform.processor() or platform.machine(),
            "cores": os.cpu_count(),
            "numba_threads": all_threads(),
            "python": platform.python_version(),
            **roofline.cpu(),
        },
        "load_average_start": os.getloadavg(),
    }
    t0 = time.perf_counter()
    reps = 3 if quick else 15
    n_pairs = 10_000 if quick else 100_000
    steps = [
        ("pairs", lambda: sph.bench_pairs(n_pairs, reps, 2.0 if quick else 20.0)),
        ("roofline", lambda: roofline.bench_roofline(res, n_pairs, quick)),
        (
            "step_speedup",
            lambda: sph.bench_step_speedup(10_000 if quick else 100_000, 1.0 if quick else 20.0),
        ),
        (
            "sizes",
            lambda: sph.bench_sizes(QUICK_SIZES if quick else FULL_SIZES, (1,) if quick else (1, all_threads())),
        ),
        ("straight_coast", lambda: sph.bench_straight_coast(quick)),
        ("dem", lambda: peers.bench_dem(quick)),
        ("numpy", lambda: peers.bench_numpy(2_500 if quick else 100_000, reps)),
        ("pysph", lambda: peers.bench_pysph(2_500 if quick else 100_000, reps, 1.0 if quick else 10.0)),
        ("veris", lambda: peers.bench_veris(quick)),
        ("floe_sizes", lambda: dem.bench_floe_sizes((1_000,) if quick else (1_000, 10_000, 100_000))),
        ("grid", lambda: grid.bench_grid(quick)),
        ("implicit", lambda: sph.bench_implicit(quick)),
    ]
    only = getattr(args, "only", None)
    if only:
        wanted = [w.strip() for w in only.split(",") if w.strip()]
        known = [name for name, _ in steps]
        unknown = [w for w in wanted if w not in known]
        if unknown:
            raise SceneError("--only", only, f"parts are {', '.join(known)}")
        if "roofline" in wanted and "pairs" not in wanted:
            raise SceneError("--only", only, "the roofline places the pair rates of 'pairs': ask for both")
        steps = [(name, fn) for name, fn in steps if name in wanted]
        res["parts"] = wanted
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
    print(
        f"\nload averages (1, 5, 15 min): start {res['load_average_start']}, end {res['load_average_end']}; "
        f"{res['bench_wall_s']:.0f} s in all"
    )
    if getattr(args, "json", None):
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(res, indent=1, default=float) + "\n")
        if "roofline" in res:
            figure = Path(args.json).with_name("roofline.png")
            roofline.draw(res, figure)
            print(f"roofline figure: {figure}")
    return 0
