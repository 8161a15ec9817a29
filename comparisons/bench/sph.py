"""Benchmarks of the SPH method: pair rates and parallel speed-up of the two passes, whole steps on
one core and on all, cost and memory per particle by size, the straight coast at C = 0.005 and
``sph.dt = "auto"``, and the implicit step's linear solve against scipy.sparse."""

from __future__ import annotations

import copy
import inspect
import math
import time
import tracemalloc

import numpy as np
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

import scenes
import sph
from sph import implicit as I
from sph import implicit_operator as op
from sph import kernels, stepping
from sph.gmres import gmres
from sph.solver import disordered, on_threads

from .. import jam, metrics, runner, sweep
from ..baselines import sph_sparse
from .timing import all_threads, best_time, in_fresh_process, reset_peak_rss, rss_bytes, set_threads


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
    return disordered(scene, {**scene.numerics("sph"), "threads": threads, **(numerics or {})}, seed)


def count_pairs(sim) -> int:
    """Ordered pairs (i, k), k != i, closer than the cut-off (open domain), by a k-d tree."""
    rc = math.sqrt(sim.prm.cut2) * sim.prm.h
    tree = cKDTree(np.column_stack([sim.x, sim.y]))
    return 2 * len(tree.query_pairs(rc, output_type="ndarray"))


def passes(sim):
    """Closures running pass 1 and pass 2 of ``sim`` at its current state (lists built)."""
    prm = sim.prm

    def strain():
        kernels.strain_pass(
            sim.x,
            sim.y,
            sim.u,
            sim.v,
            sim.rho,
            sim.vol,
            sim.nl_start,
            sim.nl,
            sim.nl_img,
            sim.nl_g,
            prm,
            sim.drho,
            sim.p,
            sim.eta,
            sim.sxx,
            sim.syy,
            sim.txy,
        )

    def force():
        kernels.force_pass(
            sim.x,
            sim.y,
            sim.u,
            sim.v,
            sim.rho,
            sim.nl_start,
            sim.nl,
            sim.nl_img,
            sim.nl_g,
            prm,
            sim.sxx,
            sim.syy,
            sim.txy,
            sim.segs,
            sim.arcs,
            1.0,
            sim.ax,
            sim.ay,
        )

    return strain, force


def bench_pairs(n: int, reps: int, min_total: float) -> dict:
    sim = disordered_sim(patch_scene(n))
    pairs = count_pairs(sim)
    strain, force = passes(sim)
    out = {
        "pairs_patch_n": sim.n,
        "pairs_per_particle": pairs / sim.n,
        "list_entries_per_pair": float(sim.nl_start[-1]) / pairs,
    }
    # One thread and all threads alternate, so that both see the same quiet and busy spells of
    # a shared machine; the minimum of each is kept.
    counts = sorted({1, all_threads()})
    best = {k: [math.inf, math.inf] for k in counts}
    results = {}
    t_all = time.perf_counter()
    r = 0
    while r < reps or time.perf_counter() - t_all < min_total:
        for k in counts:
            set_threads(k)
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
    diff = max(
        float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300)) for a, b in zip(results[1][2:], results[kmax][2:])
    )
    out["sph_parallel_same_bits"] = bool(same)
    out["sph_parallel_max_rel_diff"] = diff
    set_threads(all_threads())
    return out


def bench_step_speedup(n: int, min_total: float) -> dict:
    """Whole steps (the compiled loop) on all cores against one, same particles, same bits.
    The two runs alternate in chunks of two steps (see ``bench_pairs``)."""
    scene = patch_scene(n, periodic=True)
    counts = sorted({1, all_threads()})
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
    for k in counts:  # a fixed number of steps, for the bits
        ref = disordered_sim(scene, threads=k)
        ref.advance(ref.t + 1e9, 10)
        fields[k] = ref.fields()
    kmax = max(counts)
    same = all(np.array_equal(fields[1][f], fields[kmax][f]) for f in ("x", "y", "u", "v", "rho"))
    set_threads(all_threads())
    return {
        "sph_step_parallel_speedup": best[1] / best[kmax],
        "sph_step_parallel_same_bits": bool(same),
        "sph_step_s_1_thread": best[1],
        "sph_step_s_all_cores": best[kmax],
        "step_patch_n": n,
    }


def size_probe(n: int, threads: int, steps: int) -> dict:
    """Run in a fresh process: cost per particle-step and peak memory of an n-particle run."""
    warm = disordered_sim(patch_scene(1000, periodic=True), threads=threads)
    warm.advance(warm.t + 1e9, 3)
    del warm
    base = rss_bytes()
    hwm_ok = reset_peak_rss()
    tracemalloc.start()
    sim = disordered_sim(patch_scene(n, periodic=True), threads=threads)
    sim.advance(sim.t + 1e9, 2)
    best = math.inf
    done = 0
    t_all = time.perf_counter()
    # At least 3 s of timed blocks: a large patch fits only a few blocks in the steps asked for, and
    # the minimum of a few can be a busy spell's, where a small patch has thousands to find a quiet
    # one (docs/performance.md).
    while done < steps or time.perf_counter() - t_all < 3.0:
        k = max(1, steps // 4)
        t0 = time.perf_counter()
        sim.advance(sim.t + 1e9, k)
        best = min(best, (time.perf_counter() - t0) / k)
        done += k
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    peak = (rss_bytes("VmHWM") if hwm_ok else rss_bytes()) - base
    return {
        "n": sim.n,
        "threads": threads,
        "s_per_particle_step": best / sim.n,
        "steps": done,
        "sorts": sim.diagnostics()["sorts"],
        "status": sim.status,
        "peak_rss_bytes": peak,
        "rss_bytes_per_particle": peak / sim.n,
        "numpy_peak_bytes_per_particle": traced_peak / sim.n,
        "hwm_reset": hwm_ok,
    }


def bench_sizes(sizes, threads_list) -> dict:
    rows = []
    for threads in threads_list:
        for n in sizes:
            steps = max(3, int(2e6 // n))
            rows.append(in_fresh_process("sph", f"size_probe({n}, {threads}, {steps})", {"n": n, "threads": threads}))
    out = {"sizes": rows}
    for threads, key in (
        (1, "sph_cost_ratio_1e6_vs_1e3"),
        (all_threads(), "sph_cost_ratio_1e6_vs_1e3_all_cores"),
    ):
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


def _straight(overrides):
    result = runner.execute(scenes.load("straight_coast", overrides), "sph")
    return result, metrics.summarize(result)


def bench_straight_coast(quick: bool) -> dict:
    t_end = 7200.0 if quick else 57600.0
    result, s = _straight(["sph.C=0.005", f"time.t_end={t_end}"])
    out = {
        "straight_coast_wall_s": result.wall_time_s,
        "straight_coast_steps": result.steps,
        "straight_coast_t_end_s": t_end,
        "straight_coast_status": result.status,
        "straight_coast_us_per_step": 1e6 * result.wall_time_s / max(result.steps, 1),
        "straight_coast_threads": result.diagnostics.get("loop_threads"),
    }
    t_auto = 7200.0 if quick else 72000.0
    fine_res, fine = _straight(["sph.C=0.005", f"time.t_end={t_auto}"])
    auto_res, auto = _straight(["sph.dt=auto", f"time.t_end={t_auto}"])
    out.update(
        {
            "auto_t_end_s": t_auto,
            "cfl_0005_steps": fine["steps"],
            "auto_steps": auto["steps"],
            "auto_step_ratio": fine["steps"] / max(auto["steps"], 1),
            "auto_v_rel_diff": abs(auto["v_mean"] - fine["v_mean"]) / abs(fine["v_mean"]),
            "auto_status": auto["status"],
            "auto_wall_s": auto_res.wall_time_s,
            "cfl_0005_wall_s": fine_res.wall_time_s,
        }
    )
    return out


def work_vectors(sim) -> dict:
    """The implicit step's work vectors of ``sim`` (rows of ``sim.vec``) by the names the step's
    compiled passes give them (``un, vn, ru, rv, ..., up, vp``)."""
    v = sim.vec
    return {
        name: v[k]
        for name, k in (
            ("un", I.V_UN),
            ("vn", I.V_VN),
            ("ru", I.V_RU),
            ("rv", I.V_RV),
            ("du", I.V_DU),
            ("dv", I.V_DV),
            ("zu", I.V_ZU),
            ("zv", I.V_ZV),
            ("wu", I.V_WU),
            ("wv", I.V_WV),
            ("sxx", I.V_SXX),
            ("syy", I.V_SYY),
            ("txy", I.V_TXY),
            ("up", I.V_UP),
            ("vp", I.V_VP),
        )
    }


def args_by_name(kernel, *spaces, **given) -> tuple:
    """The arguments of ``kernel`` (a compiled pass of the implicit step), each of its parameters
    found by name: in ``given``, else in the first of ``spaces`` (dicts, or objects by attribute)
    that has it. The passes take 20 to 30 arrays by position; by name none can go to the wrong place."""

    def value(name):
        if name in given:
            return given[name]
        for space in spaces:
            if isinstance(space, dict) and name in space:
                return space[name]
            if not isinstance(space, dict) and hasattr(space, name):
                return getattr(space, name)
        raise TypeError(f"{kernel.__name__}: no value for its parameter {name!r}")

    return tuple(value(name) for name in inspect.signature(kernel.py_func).parameters)


def by_name(kernel, *spaces, **given):
    """``kernel`` called with the arguments of :func:`args_by_name`."""
    return kernel(*args_by_name(kernel, *spaces, **given))


def implicit_linearisation(sim, C: float = 1.0):
    """``sim`` (implicit stress) linearised at its current velocities for a step of Courant number
    C, as the first Newton iteration of a step sees it: ``(dt, step)`` with ``step`` holding the
    residual (``ru, rv``) and the work vectors; the preconditioner's blocks are set."""
    dt = float(stepping.cfl_step(sim.rho, sim.u, sim.v, sim.prm, C))
    step = work_vectors(sim)
    op.kernel_gradients(sim.x, sim.y, sim.nl_start, sim.nl, sim.nl_img, sim.prm, sim.nl_g)
    I.start_step(sim.rho, sim.prm.mass, sim.vol, sim.u, sim.v, step["un"], step["vn"], step["up"], step["vp"])
    by_name(I.evaluate_residual, step, sim, dt=dt)
    op.diagonal_blocks(sim.x, sim.y, sim.vol, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, dt, sim.co)
    return dt, step


def _linear_solvers(sim, dt, step, rtol: float, direct: bool) -> dict:
    """Wall time of one linear solve ``A d = R`` to a residual reduction ``rtol``: the compiled
    matrix-free GMRES of ``sph.gmres`` against scipy.sparse with the assembled matrix."""
    n = sim.n
    r = np.concatenate([step["ru"], step["rv"]])
    out = {}
    kdim = sim.kb.shape[0] - 1

    def matrix_free():
        # fmt: off
        return gmres(sim.x, sim.y, sim.rho, sim.vol, sim.vpm, sim.apm, sim.nl_start, sim.nl, sim.nl_img, sim.nl_g, sim.prm, sim.segs,
                     sim.arcs, dt, sim.co, step["ru"], step["rv"], step["du"], step["dv"], step["zu"], step["zv"],
                     step["wu"], step["wv"], step["sxx"], step["syy"], step["txy"], sim.kb, sim.hs, sim.red, rtol)
        # fmt: on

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
                import pyamg  # optional: measured when installed

                ml = pyamg.smoothed_aggregation_solver(A, symmetry="nonsymmetric")
                prec = ml.aspreconditioner()
            else:
                prec = make()
            setup = time.perf_counter() - t0
            t0 = time.perf_counter()
            count = [0]
            d, info = spla.gmres(
                A,
                r,
                rtol=rtol,
                restart=kdim,
                maxiter=20,
                M=prec,
                callback=lambda *_, count=count: count.__setitem__(0, count[0] + 1),
                callback_type="pr_norm",
            )
            out[f"{name}_setup_s"] = setup
            out[f"{name}_solve_s"] = time.perf_counter() - t0
            out[f"{name}_iterations"] = count[0]
            out[f"{name}_residual"] = float(np.linalg.norm(r - A @ d) / np.linalg.norm(r))
        except ImportError:
            out[f"{name}_note"] = "not installed (pip install pyamg)"
        except Exception as err:  # a preconditioner that cannot be built is itself a result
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
    against scipy.sparse; the chatter of the jammed pack for both schemes; and the implicit step's
    speed-up, on a short jam computed with its own reference (:func:`bench_jam_speedup`) and on the
    --long figure's corner priced by step costs measured side by side (:func:`bench_corner_step_costs`)."""
    res = {}
    t_jam = 21600.0 if quick else 86400.0
    corner = scenes.load("corner_coast", ["sph.stress=implicit", "sph.C=1", f"time.t_end={t_jam:g}"])
    sim = sph.Simulation(corner)
    sim.advance(t_jam, 10**9)
    with on_threads(sim.loop_threads):  # one thread below sph.solver.PARALLEL_MIN_PARTICLES, as in a run
        dt, step = implicit_linearisation(sim)
        for k, v in _linear_solvers(sim, dt, step, 1e-2, direct=True).items():
            res[f"sph_implicit_la_corner_{k}"] = v
    n_patch = 2_500 if quick else 100_000  # --quick: ILU's set-up alone takes a minute at 1e4
    psim = disordered_sim(patch_scene(n_patch, periodic=True), numerics={"stress": "implicit", "C": 1.0})
    with on_threads(psim.loop_threads):
        dt, step = implicit_linearisation(psim)
        for k, v in _linear_solvers(psim, dt, step, 1e-2, direct=False).items():
            res[f"sph_implicit_la_patch_{k}"] = v
    res["sph_implicit_la_patch_n"] = psim.n
    res.update(bench_chatter(quick))
    res.update(bench_jam_speedup(quick))
    res.update(bench_corner_step_costs(quick))
    return res


class _Summaries:
    """Summaries by case, as :mod:`comparisons.jam` reads them (``summary(case)``, ``case in``)."""

    def __init__(self, table: dict):
        self.table = table

    def summary(self, c):
        return self.table[c]

    def __contains__(self, c):
        return c in self.table


def bench_jam_speedup(quick: bool) -> dict:
    """The implicit step's speed-up on a jam, every run of it computed here, one after the other
    in this process on the same threads: :data:`comparisons.jam.BENCH_PLAN` (the coarse corner,
    eta_max = 1e11, two days; ``--quick``: the figure's quick plan, one day at 1e10). The reference
    is the explicit sequence below Eq. 34 extrapolated to dt = 0 (its finest run where the
    sequence is not geometric), and the speed-up the wall time of the cheapest explicit run within
    15 % of it over that of the cheapest implicit run within 15 % (:func:`comparisons.jam.speedups`)."""
    mode = True if quick else jam.BENCH
    table = {}
    for c in jam.cases(mode):
        result = runner.execute(c.load_scene(), c.method)
        table[c] = metrics.summarize(result)
    runs = _Summaries(table)
    out = {}
    for eta, sp in jam.speedups(runs, mode).items():
        ref = jam.reference(runs, mode, eta)
        out["sph_implicit_jam_speedup"] = sp["speedup"]
        out["sph_implicit_jam_eta_max"] = eta
        out["sph_implicit_jam_runs"] = (
            f"explicit {_numerics_label(sp['explicit'])} {sp['explicit_wall_s']:.1f} s, "
            f"{_numerics_label(sp['implicit'])} {sp['implicit_wall_s']:.1f} s "
            f"(reference: explicit dt = {', '.join(f'{d:g}' for d in jam.plan(mode)[eta]['dt'])} s, "
            f"{'extrapolated' if jam.extrapolated(ref) else 'the finest run'})"
        )
        out["sph_implicit_jam_errors"] = {_numerics_label(c): jam.error(runs.summary(c), ref) for c in table}
    return out


def _numerics_label(c) -> str:
    if c is None:
        return "none within 15 %"
    sets = dict(o.split("=", 1) for o in c.overrides)
    kind = "implicit " if sets.get("sph.stress") == "implicit" else ""
    return kind + (f"dt = {sets['sph.dt']} s" if "sph.dt" in sets else f"C = {sets['sph.C']}")


#: The --long figure's pair at eta_max = 1e11 (the corner, four days): the explicit scheme at
#: dt = 0.36 s, just below Eq. 34, and the implicit at C = 2, the cheapest runs within 15 % of
#: the reference there (figures/REPORT.md, corner_speed_vs_accuracy).
CORNER_EXPLICIT_DT, CORNER_IMPLICIT_C, CORNER_ETA = 0.36, 2.0, 1e11


def bench_corner_step_costs(quick: bool) -> dict:
    """The --long figure's speed-up priced from step costs measured side by side: the implicit
    run of the figure (the corner, eta_max = 1e11, C = 2, four days; ``--quick``: six hours)
    computed whole, and the explicit scheme at dt = 0.36 s timed over 20,000 steps (``--quick``:
    2,000) from the state of an explicit run at C = 0.1 after three days (``--quick``: six hours),
    when the pack is jammed as it is over most of the figure's run; the explicit run's cost is
    its step count over four days times that cost per step (its steps do not iterate, so their
    cost does not depend on the state). Beside it, the figure's own value when its runs are cached."""
    t_end = 21600.0 if quick else jam.FOUR_DAYS
    t_warm = 21600.0 if quick else 3 * 86400.0
    n_steps = 2_000 if quick else 20_000
    base = [f"sph.eta_max={CORNER_ETA:g}", f"time.t_end={t_end:g}"]
    implicit = runner.execute(
        scenes.load("corner_coast", base + ["sph.stress=implicit", f"sph.C={CORNER_IMPLICIT_C:g}"]), "sph"
    )
    warm = sph.Simulation(scenes.load("corner_coast", base + ["sph.C=0.1"]))
    warm.advance(t_warm, 10**9)
    explicit = sph.Simulation(scenes.load("corner_coast", base + [f"sph.dt={CORNER_EXPLICIT_DT:g}"]))
    explicit.restore(warm.state())
    explicit.advance(explicit.t + 10 * CORNER_EXPLICIT_DT, 10)  # the first steps after a restore re-sort
    t0 = time.perf_counter()
    steps0 = explicit.steps
    explicit.advance(explicit.t + 1e9, n_steps)
    per_step = (time.perf_counter() - t0) / max(explicit.steps - steps0, 1)
    explicit_steps = math.ceil(t_end / CORNER_EXPLICIT_DT)
    out = {
        "sph_implicit_corner_priced_speedup": explicit_steps * per_step / implicit.wall_time_s,
        "sph_implicit_corner_priced_runs": (
            f"explicit dt = {CORNER_EXPLICIT_DT:g} s: {explicit_steps} steps x {1e3 * per_step:.3f} ms "
            f"(timed over {explicit.steps - steps0}); implicit C = {CORNER_IMPLICIT_C:g}: {implicit.steps} steps "
            f"in {implicit.wall_time_s:.1f} s; {t_end / 86400:g} days, eta_max = {CORNER_ETA:g}"
        ),
        "sph_implicit_corner_priced_status": f"{implicit.status} / {explicit.status}",
    }
    cached = sweep.cached_cases(jam.cases(False))
    if len(cached) == len(set(jam.cases(False))):
        runs = _Summaries({c: summary for c, (_, summary) in cached.items()})
        sp = jam.speedups(runs, False).get(CORNER_ETA, {})
        out["sph_implicit_corner_figure_speedup"] = sp.get("speedup")
    else:
        out["sph_implicit_corner_figure_note"] = (
            "the --long figure's own speed-up is not cached here (broken-ice figures --long computes its runs: "
            "hours); the priced value above is measured"
        )
    return out


def chatter(scene, numerics: dict, t_start: float, steps: int = 200, box: str = "jammed") -> dict:
    """Step-to-step velocity noise of the ice in ``box``: from ``t_start``, the mean over particles
    and steps of |v_{n+1} - v_n| (m/s per step), its rate per second, and the box's mean speed."""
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
    return {
        "per_step_m_s": float(np.mean(jumps)),
        "per_s_m_s2": float(np.mean(jumps) / np.mean(dts)),
        "dt_s": float(np.mean(dts)),
        "n": int(sel.sum()),
        "box_speed_m_s": speed,
        "status": sim.status,
    }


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
