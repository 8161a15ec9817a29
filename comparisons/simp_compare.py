"""SIMP (Marquis et al.'s SPH, :mod:`comparisons.baselines.simp_peer`) beside our SPH on one scene
and the same particles, in one call: the first simulated minutes SIMP can afford here (issue 26).

:func:`compare` runs both codes from the same initial particles (our lattice is SIMP's mask,
tests/scenes/test_nares_marquis.py) to ``t_end`` with the scene's elliptical law, our SPH on its
explicit path, and reports at each of our output times, with SIMP's nearest output:

- the speed ``|u|``, the mean thickness h and the concentration A at matched particles (column j
  of both is particle j of our initial field): each code's mean, the rms and largest difference,
  the rms difference over the rms of ours, and the pattern correlation of the speeds;
- the mass flux across each gate (``comparisons.gates``, the same code for both);
- each code's cost: wall time (and SIMP's CPU time) per particle-step and per simulated day.

:func:`self_difference` is the floor under those differences: SIMP's own shipped experiment
against SIMP run from our scene (the same particles, walls and constants; only the particles'
order differs), at the same time.

``python -m comparisons.simp_compare --t-end 300 --json out.json`` (SIMP's checkout from
``--simp`` or ``$BROKEN_ICE_SIMP``). Measured numbers: docs/strait.md.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import sys

import numpy as np

import scenes
from comparisons import gates, runner
from comparisons.baselines import simp_peer


def _stats(ours: np.ndarray, theirs: np.ndarray) -> dict:
    d = theirs - ours
    rms_ours = float(np.sqrt(np.mean(ours**2)))
    corr = float(np.corrcoef(ours, theirs)[0, 1]) if np.std(ours) > 0 and np.std(theirs) > 0 else None
    return {
        "mean_sph": float(np.mean(ours)),
        "mean_simp": float(np.mean(theirs)),
        "rms_diff": float(np.sqrt(np.mean(d**2))),
        "max_abs_diff": float(np.max(np.abs(d))),
        "rms_diff_over_rms_sph": float(np.sqrt(np.mean(d**2)) / rms_ours) if rms_ours > 0 else None,
        "correlation": corr,
    }


def fields_side_by_side(sph: runner.RunResult, simp: runner.RunResult) -> list[dict]:
    """At each of ``sph``'s output times after 0, the differences of speed, h and A at matched
    particles against ``simp``'s nearest output (its time offset ``dt_simp_s``)."""
    rows = []
    for k, t in enumerate(sph.t):
        if t <= 0:
            continue
        j = int(np.argmin(np.abs(simp.t - t)))
        row = {"t_s": float(t), "dt_simp_s": float(simp.t[j] - t)}
        for name, f in (
            ("speed", lambda r, i: np.hypot(r.fields["u"][i], r.fields["v"][i])),
            ("h", lambda r, i: r.fields["h"][i]),
            ("A", lambda r, i: r.fields["A"][i]),
        ):
            row[name] = _stats(f(sph, k), f(simp, j))
        rows.append(row)
    return rows


def cost(result: runner.RunResult) -> dict:
    """Wall time per particle-step (s) and per simulated day (s), and SIMP's CPU time per
    particle-step when the result has it."""
    n, steps, t = result.n, max(result.steps, 1), max(result.t_end_s, 1e-30)
    out = {
        "steps": int(result.steps),
        "n_particles": n,
        "wall_s": float(result.wall_time_s),
        "wall_per_particle_step_s": result.wall_time_s / (steps * n),
        "wall_per_simulated_day_s": result.wall_time_s / t * 86400.0,
        "mean_dt_s": t / steps,
    }
    cpu = result.diagnostics.get("cpu_time_s")
    if "cpu_time_with_setup_s" in result.diagnostics:
        out["cpu_with_setup_s"] = result.diagnostics["cpu_time_with_setup_s"]
        out["setup_s"] = result.diagnostics.get("setup_time_s")
    if cpu is not None:
        out["cpu_per_particle_step_s"] = cpu / (steps * n)
        out["cpu_per_simulated_day_s"] = cpu / t * 86400.0
    return out


def gate_fluxes(result: runner.RunResult) -> dict:
    """Each gate's mass flux (kg s^-1) at the result's output times."""
    return {
        name: {"t_s": s["t"].tolist(), "mass_flux_kg_s": s["mass_flux"].tolist()}
        for name, s in gates.series(result).items()
    }


def compare(
    t_end: float = 300.0,
    *,
    scene: str = "nares_marquis",
    output_interval: float | None = None,
    path=None,
    threads: int = 1,
    nice: int = 10,
    sph_set: tuple[str, ...] = (),
) -> dict:
    """SIMP and our SPH (elliptical law, explicit path unless ``sph_set`` overrides, for example
    ``("sph.stress=implicit", "sph.dt=600.0")``; ``sph.threads = threads``) on ``scene`` to
    ``t_end`` seconds, outputs every ``output_interval`` (``t_end / 10`` by default), both on
    ``threads`` cores: the fields' differences, the gate fluxes and the costs, as a dictionary."""
    every = float(output_interval or t_end / 10.0)
    sets = [
        f"time.t_end={t_end!r}",
        f"time.output_interval={every!r}",
        f"sph.threads={int(threads)}",
        *sph_set,
    ]
    sc = scenes.load(scene, sets)
    simp = simp_peer.run(sc, t_end, path=path, output_interval=every, threads=threads, nice=nice)
    before = resource.getrusage(resource.RUSAGE_SELF)
    sph = runner.execute(sc, "sph")
    after = resource.getrusage(resource.RUSAGE_SELF)
    # our CPU time includes the set-up (neighbour lists, loading the compiled kernels)
    sph.diagnostics["cpu_time_with_setup_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {
        "scene": scene,
        "t_end_s": float(t_end),
        "output_interval_s": every,
        "threads": int(threads),
        "simp_commit": simp.params.get("commit"),
        "sph_set": sets,
        "status": {"sph": sph.status, "simp": simp.status, "simp_reason": simp.reason},
        "fields": fields_side_by_side(sph, simp),
        "gates": {"sph": gate_fluxes(sph), "simp": gate_fluxes(simp)},
        "cost": {"sph": cost(sph), "simp": cost(simp)},
        "dt_s": {
            "sph_mean": sph.t_end_s / max(sph.steps, 1),
            "simp_first": simp.diagnostics.get("dt_first_s"),
            "simp_last": simp.diagnostics.get("dt_last_s"),
        },
    }


def self_difference(t_end: float = 60.0, *, output_interval: float | None = None, path=None, nice: int = 10) -> dict:
    """SIMP's shipped experiment against SIMP run from ``nares_marquis``, to ``t_end`` (s) with
    outputs every ``output_interval`` (``t_end / 5``): at each output the largest and rms
    difference of the speed at matched particles, and the largest speed, m s^-1. The two differ
    only in the particles' order (SIMP's cell by cell, ours row by row) and so in the order of
    its sums: this is how far SIMP's own round-off carries in that time."""
    every = float(output_interval or t_end / 5.0)
    sc = scenes.load("nares_marquis")
    ex = simp_peer.shipped(t_end, path=path, print_step=1000, int_stat=False, save_step=every, nice=nice)
    try:
        t_s, raw = simp_peer.read_outputs(ex.run_dir / "fortran" / "data" / simp_peer.OUTPUT)
    finally:
        shutil.rmtree(ex.run_dir.parent, ignore_errors=True)
    ours = simp_peer.run(sc, t_end, path=path, output_interval=every, nice=nice)
    sites = sc.particle_sites()
    key = {(round(x), round(y)): j for j, (x, y) in enumerate(sites)}
    idx = np.array([key[(round(x), round(y))] for x, y in zip(raw["x"][0], raw["y"][0])])
    rows = []
    for k, t in enumerate(t_s):
        j = int(np.argmin(np.abs(ours.t - t)))
        a = np.hypot(raw["u"][k], raw["v"][k])
        b = np.hypot(ours.fields["u"][j], ours.fields["v"][j])[idx]
        rows.append(
            {
                "t_s": float(t),
                "dt_ours_s": float(ours.t[j] - t),
                "max_speed": float(a.max()),
                "max_abs_diff_speed": float(np.max(np.abs(a - b))),
                "rms_diff_over_rms_speed": float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(a**2))),
            }
        )
    return {"t_end_s": float(t_end), "steps": ours.steps, "outputs": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m comparisons.simp_compare", description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=300.0, help="simulated seconds (default 300)")
    ap.add_argument("--output-interval", type=float, default=None, help="s between outputs (t_end / 10)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--simp", default=None, help=f"SIMP checkout (default ${simp_peer.ENV})")
    ap.add_argument("--json", default=None, help="write the result here (default: stdout)")
    ap.add_argument("--self", action="store_true", help="SIMP's shipped run against SIMP from our scene instead")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an override of our SPH's run, repeatable (sph.stress=implicit --set sph.dt=600.0 for the implicit path)",
    )
    args = ap.parse_args(argv)
    try:
        if args.self:
            res = self_difference(args.t_end, output_interval=args.output_interval, path=args.simp)
        else:
            res = compare(
                args.t_end,
                output_interval=args.output_interval,
                path=args.simp,
                threads=args.threads,
                sph_set=tuple(args.set),
            )
    except simp_peer.SimpError as err:
        print(f"simp_compare: error: {err}", file=sys.stderr)
        return 2
    text = json.dumps(res, indent=1, default=float)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
