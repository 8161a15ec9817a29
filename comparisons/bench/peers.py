"""Benchmarks against peers: the DEM against the pymunk rigid-body baseline, the SPH step against a
plain numpy step (:mod:`comparisons.baselines.sph_numpy`) and the SPH pair loops against PySPH's
(:mod:`comparisons.baselines.pysph_peer`, the optional extra ``[peers]``), and the grid's mEVP step
against veris's (:mod:`comparisons.baselines.veris_peer`, the optional extra ``[veris]``)."""

from __future__ import annotations

import math
import time

import numpy as np

import scenes

from .. import peer_compare
from ..baselines import pysph_peer, sph_numpy, veris_peer
from ..methods import simulation_class
from .sph import count_pairs, disordered_sim, passes, patch_scene
from .timing import all_threads, set_threads


def bench_dem(quick: bool) -> dict:
    """DEM against pymunk steps per second on the 824-floe corner scene, same step for both.

    Both backends are timed in a representative state: after one simulated day (``--quick``:
    2 h), when the pack has formed its contacts against the coast, not from t = 0, when no floe
    touches another. Each backend steps at its own default step: the DEM's ``dt = "auto"``, which
    follows its contact stiffness (at ``dem.K1 = "auto"`` 1.56 s on the corner), pymunk's own
    (rigid bodies have no contact period; at the DEM's step pymunk goes unstable within a day).
    ``dem_vs_pymunk_speedup`` compares the cost of a step; ``dem_vs_pymunk_per_day`` the cost of a
    simulated day (each at its step). The timed blocks of the two alternate so that both see the
    same busy spells of a shared machine; best of three.
    """
    dem_cls = simulation_class("dem")
    pym_cls = simulation_class("pymunk")
    scene = scenes.load("corner_coast")
    warmup = 7200.0 if quick else 86400.0
    steps = 50 if quick else 500
    sims = {}
    for name, cls in (("dem", dem_cls), ("pymunk", pym_cls)):
        sim = cls(scene, scene.numerics(name))
        sim.advance(warmup, 10**9)  # compile, then form the contacts of a day's pack
        sims[name] = sim
    dts = {name: float(sim.dt) for name, sim in sims.items()}
    out = {"dem_dt_s": dts["dem"], "pymunk_dt_s": dts["pymunk"], "dem_n_floes": sims["dem"].n, "dem_warmup_s": warmup}
    best = {name: math.inf for name in sims}
    for _ in range(3):
        for name, sim in sims.items():
            t0 = time.perf_counter()
            sim.advance(sim.t + steps * dts[name] * (1 + 1e-9), steps)
            best[name] = min(best[name], (time.perf_counter() - t0) / steps)
    for name, sim in sims.items():
        out[f"{name}_steps_per_s"] = 1.0 / best[name]
        out[f"{name}_status"] = sim.status
    out["dem_contacts"] = sims["dem"].diagnostics().get("n_contacts")
    out["dem_vs_pymunk_speedup"] = out["dem_steps_per_s"] / out["pymunk_steps_per_s"]
    out["dem_vs_pymunk_per_day"] = (out["dem_steps_per_s"] * dts["dem"]) / (out["pymunk_steps_per_s"] * dts["pymunk"])
    return out


def bench_numpy(n: int, reps: int) -> dict:
    """Our step (the compiled loop, lists reused between sorts, on one core and on all) and our
    evaluation from scratch (lists rebuilt, both passes, every force term, one core) against the
    numpy step, which builds its k-d tree and evaluates everything each step (its kicks, about
    1 % of it, are not timed). All alternate, ``reps`` rounds, minimum of each."""
    scene = patch_scene(n, periodic=True)
    sim = disordered_sim(scene)
    counts = sorted({1, all_threads()})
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
        set_threads(1)
        t0 = time.perf_counter()
        sim.evaluate(1.0)
        best["scratch"] = min(best["scratch"], time.perf_counter() - t0)
        for k, st in steppers.items():
            t0 = time.perf_counter()
            st.advance(st.t + 1e9, 2)
            best[k] = min(best[k], (time.perf_counter() - t0) / 2)
    set_threads(all_threads())
    sim.evaluate(1.0)
    scale = np.abs(ref["ax"]).max() + np.abs(ref["ay"]).max()
    kmax = max(counts)
    return {
        "numpy_patch_n": sim.n,
        "numpy_step_s": best["numpy"],
        "sph_step_s_1_core": best[1],
        "sph_step_s_all_cores": best[kmax],
        "sph_evaluate_from_scratch_s_1_core": best["scratch"],
        "sph_vs_numpy_max_rel_diff": float(
            max(np.abs(sim.ax - ref["ax"]).max(), np.abs(sim.ay - ref["ay"]).max()) / scale
        ),
        "sph_vs_numpy_speedup": best["numpy"] / best[kmax],
        "sph_vs_numpy_speedup_1_core": best["numpy"] / best[1],
        "sph_vs_numpy_speedup_from_scratch_1_core": best["numpy"] / best["scratch"],
    }


def bench_pysph(n: int, reps: int, min_total: float) -> dict:
    if not pysph_peer.available():
        return {"pysph_note": "skipped: PySPH is not installed (pip install '.[peers]')"}
    sim = disordered_sim(patch_scene(n, quiet=True))
    pairs = count_pairs(sim)
    peer = pysph_peer.Peer(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.vol, sim.prm)
    ref = peer.evaluate()
    strain, force = passes(sim)
    set_threads(1)
    strain()
    force()
    t_peer = t_ours = math.inf
    t_all = time.perf_counter()
    r = 0
    while r < reps or time.perf_counter() - t_all < min_total:  # alternate, keep the minima
        t0 = time.perf_counter()
        peer.evaluate()
        t_peer = min(t_peer, time.perf_counter() - t0)
        t0 = time.perf_counter()
        strain()
        force()
        t_ours = min(t_ours, time.perf_counter() - t0)
        r += 1
    set_threads(all_threads())
    scale = np.abs(ref["ax"]).max() + np.abs(ref["ay"]).max()
    return {
        "pysph_patch_n": sim.n,
        "pysph_pairs_per_s_per_core": 2 * pairs / t_peer,
        "sph_pairs_per_s_per_core_same_run": 2 * pairs / t_ours,
        "sph_vs_pysph_speedup": t_peer / t_ours,
        "sph_vs_pysph_max_rel_diff": float(
            max(np.abs(sim.ax - ref["ax"]).max(), np.abs(sim.ay - ref["ay"]).max()) / scale
        ),
        "sph_vs_pysph_drho_max_rel_diff": float(np.abs(sim.drho - ref["drho"]).max() / np.abs(ref["drho"]).max()),
    }


def bench_veris(quick: bool) -> dict:
    """Our grid's mEVP step against veris's at equal cells, step and iterations on
    ``mehlmann_box`` (64 x 64 cells of 8 km, 400 iterations; ``--quick``: 32 x 32, 100), against
    the faster of veris's numpy and JAX backends.

    Each code is timed over steps after the first (veris's first compiles on JAX; ours compiles
    before it is timed), from rest: the cost of a fixed number of mEVP iterations does not depend
    on the state. veris runs in a child process per backend (veros fixes its backend at import).
    """
    if not veris_peer.available():  # the key is left out (the bench's keys are never None) with the reason
        return {"veris_note": "skipped: veris is not installed (pip install '.[veris]')"}
    num = peer_compare.Numerics(iterations=100, dx=16000.0) if quick else peer_compare.Numerics()
    steps = 3 if quick else 10
    scene = peer_compare.load_scene(num)
    spec = peer_compare.veris_spec(scene, num)
    out = {
        "veris_version": veris_peer.version(),
        "veris_cells": spec["n"] ** 2,
        "veris_iterations": num.iterations,
    }
    per_step, speeds = {}, {}
    for backend in veris_peer.backends():
        res = veris_peer.run_child(scene.to_dict(), spec, [0.0, (steps + 1) * num.dt], backend)
        per_step[backend] = res["info"]["wall_per_step_s"]
        speeds[backend] = np.hypot(res["arrays"]["u"][-1], res["arrays"]["v"][-1])
        out[f"veris_{backend}_step_s"] = per_step[backend]
    if len(speeds) == 2:  # the two backends compute the same steps (to round-off)
        out["veris_jax_vs_numpy_max_rel_diff"] = float(
            np.abs(speeds["jax"] - speeds["numpy"]).max() / speeds["numpy"].max()
        )
    fastest = min(per_step, key=per_step.get)
    out["veris_fastest_backend"] = fastest
    sim = simulation_class("grid")(scene, scene.numerics("grid"))
    sim.advance(num.dt, 1)  # compile, and the first step
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        s0 = sim.steps
        sim.advance(sim.t + steps * num.dt, steps)
        best = min(best, (time.perf_counter() - t0) / max(sim.steps - s0, 1))
    out["grid_mevp_step_s"] = best
    out["grid_vs_veris_speedup"] = per_step[fastest] / best
    return out
