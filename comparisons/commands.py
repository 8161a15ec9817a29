"""Sub-commands beyond ``run`` and ``analytic``: figures (and, as they land, sweeps and benchmarks)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import scenes
from scenes.methods import METHODS


def command(sub, func, help: str):
    """Add the sub-command that ``func`` (``cmd_NAME``) runs, named NAME and described by func's
    docstring (argparse re-wraps it), so that ``--help`` and a reader of the code see one text."""
    p = sub.add_parser(func.__name__.removeprefix("cmd_"), help=help, description=func.__doc__)
    p.set_defaults(func=func)
    return p


def set_arg(p, help: str) -> None:
    """The repeatable ``--set SECTION.KEY=VALUE`` into ``args.overrides``, as scenes.load takes them."""
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE", help=help)


def _cache_args(p) -> None:
    p.add_argument(
        "--cache",
        type=Path,
        default=None,
        metavar="DIR",
        help="run cache folder (default: $BROKEN_ICE_CACHE or .broken-ice-cache)",
    )
    p.add_argument("--force", action="store_true", help="recompute runs even when the cache has them")
    p.add_argument("--jobs", type=int, default=None, metavar="N", help="parallel worker processes (default: all cores)")


def register(sub) -> None:
    p = command(sub, cmd_sweep, "run a grid of cases in parallel and tabulate their summaries")
    p.add_argument("scene", help="a shipped scene name or a scene TOML file")
    p.add_argument("--method", required=True, choices=tuple(METHODS))
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="SECTION.KEY=V1,V2,...",
        help="values of one parameter (repeatable; the cases are all combinations)",
    )
    set_arg(p, "a fixed override applied to every case (repeatable)")
    p.add_argument("--out", type=Path, default=None, metavar="CSV", help="where to write the table (default: print it)")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask distributed cluster at ADDRESS (extra [distributed])",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _cache_args(p)

    p = command(sub, cmd_figures, "draw the figures into a folder, with REPORT.md")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("figures"),
        metavar="DIR",
        help="folder for the PNG files and REPORT.md (default: figures)",
    )
    p.add_argument("--only", action="append", default=[], metavar="NAME", help="draw only this figure (repeatable)")
    p.add_argument(
        "--quick",
        action="store_true",
        help="coarse, short runs for a smoke test (minutes, not the paper's resolution)",
    )
    p.add_argument(
        "--long",
        action="store_true",
        help="also the figures whose runs take hours (corner_speed_vs_accuracy: the explicit "
        "reference of the jammed corner at steps below Eq. 34; arch_regime_map: 270 six-day runs of the "
        "strait; mehlmann_box: veris beside the grid; dem_stiffness_convergence; nares_arch: 28-day runs "
        "of every method on nares_marquis); they are cached like all runs",
    )
    p.add_argument(
        "--cached",
        action="store_true",
        help="compute nothing: draw from the runs already cached (a --long figure draws the part "
        "whose runs are there and lists the missing ones; other figures missing a run are left as they were)",
    )
    _cache_args(p)
    register_bench(sub)
    register_soak(sub)


def announce(scene: scenes.Scene) -> None:
    """Say on stderr what the scene took on the user's behalf (:attr:`scenes.Scene.notes`)."""
    for note in scene.notes:
        print(f"broken-ice: {note}", file=sys.stderr)


def cmd_sweep(args) -> int:
    """Run the Cartesian product of --grid values of a scene through a method, in parallel
    processes, through the run cache, and write one CSV row per case with every summary key."""
    # Each command imports its own modules when it runs (pandas for sweeps, matplotlib for figures),
    # so the other commands do not pay for them.
    from . import sweep

    if args.jobs is not None and args.jobs < 1:
        raise scenes.SceneError("--jobs", args.jobs, "must be an integer >= 1")
    cases = sweep.grid_cases(args.scene, args.method, args.grid, args.overrides)
    refuse_foreign(cases, args.method)
    if cases:
        announce(cases[0].load_scene())
    results = sweep.run_cases(
        cases,
        jobs=args.jobs,
        cache_dir=args.cache,
        force=args.force,
        progress=not args.quiet,
        scheduler=args.scheduler,
    )
    df = sweep.table(results)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.out.with_name(args.out.name + ".tmp")
        df.to_csv(tmp, index=False)
        tmp.replace(args.out)
        print(f"wrote {len(df)} cases to {args.out}")
    else:
        print(df.to_csv(index=False), end="")
    return 0


def refuse_foreign(cases, method: str) -> None:
    """Refuse a sweep that sets a key of a method section ``method`` does not read: its cases
    would be identical (``run`` only warns: :func:`comparisons.sections.foreign`)."""
    import scenes

    from . import sections

    ignored: dict[str, list] = {}
    for case in cases:
        for text in sections.foreign(case.overrides, method):
            key, value = scenes.parse_override(text)
            ignored.setdefault(key, []).append(value)
    for key, values in ignored.items():
        section, values = key.split(".")[0], list(dict.fromkeys(values))
        what = "every case would be the same run" if len(values) > 1 else "every case would ignore it"
        raise scenes.SceneError(
            key,
            values if len(values) > 1 else values[0],
            f"is a key of [{section}], which the {method} method does not read: {what}; "
            f"sweep it with --method {section}, or leave it out",
        )


def cmd_figures(args) -> int:
    """Draw every figure from cached runs (computing missing runs first) and write REPORT.md beside
    them."""
    from .figures import draw_all  # matplotlib: only when drawing (see cmd_sweep)

    if args.jobs is not None and args.jobs < 1:
        raise scenes.SceneError("--jobs", args.jobs, "must be an integer >= 1")
    options = ("only", "quick", "force", "jobs", "long", "cached")
    draw_all(args.out, cache_dir=args.cache, **{k: getattr(args, k) for k in options})
    return 0


def register_bench(sub) -> None:
    p = command(sub, cmd_bench, "measure speed, scaling and memory of every method")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the figures as JSON to FILE")
    p.add_argument("--quick", action="store_true", help="small sizes and few repetitions (a smoke test)")
    p.add_argument(
        "--only",
        metavar="PARTS",
        help="comma-separated parts to run, e.g. pairs,roofline,sizes (an unknown part lists them all; the "
        "roofline needs pairs)",
    )


def cmd_bench(args) -> int:
    """Benchmarks of the SPH pair loops, parallel speed-up, cost and memory per particle, the
    straight coast at C = 0.005, DEM against pymunk, SPH against a numpy step and (with the [peers]
    extra) PySPH. Prints a table; never asserts a time."""
    from .bench import main as bench_main  # imported only when benchmarking (see cmd_sweep)

    return bench_main(args)


def register_soak(sub) -> None:
    p = command(sub, cmd_soak, "long corner-coast runs: do SPH and DEM stay bounded?")
    p.add_argument("--days", type=float, default=30.0, help="simulated days (default 30)")
    p.add_argument("--methods", default="sph,dem", help="comma-separated methods (default sph,dem; also pymunk, grid)")
    p.add_argument("--json", type=Path, default=None, metavar="FILE", help="write the checks as JSON")
    _cache_args(p)


def soak_checks(summary: dict) -> dict:
    """The boundedness checks of one soak run."""
    gap = summary.get("min_coast_gap_seen_m", summary.get("min_coast_gap_m"))
    checks = {
        "status_ok": summary.get("status") == "ok",
        "never_through_coast": gap is not None and gap > 0,
        "density_below_rho_max": summary.get("rho_max_ratio") is None or summary["rho_max_ratio"] < 1.0,
        # Spin-up can approach the free-drift energy; anything well above it means growth.
        "energy_bounded": (summary.get("ke_max_over_free_drift") or 0.0) < 1.2,
    }
    checks["bounded"] = all(checks.values())
    return checks


def cmd_soak(args) -> int:
    """Run the corner coast for many days at the default numerics (SPH and DEM, in parallel, through
    the cache) and check that every run stays bounded: status ok, no particle through the coast,
    density below rho_max, kinetic energy below 1.2 times that of the whole field in free drift.
    Exit status 3 if any run is not bounded."""
    from . import sweep  # pandas: only when sweeping (see cmd_sweep)

    if not (args.days > 0):
        raise scenes.SceneError("--days", args.days, "must be > 0")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for m in methods:
        if m not in METHODS:
            raise scenes.SceneError("--methods", m, "must be one of " + ", ".join(METHODS))
    cases = [sweep.Case("corner_coast", m, (f"time.t_end={args.days * 86400:g}",)) for m in methods]
    results = sweep.run_cases(cases, jobs=args.jobs, cache_dir=args.cache, force=args.force)
    report = {}
    for case, (path, s) in results.items():
        report[case.method] = {
            "folder": str(path),
            **soak_checks(s),
            **{
                k: s.get(k)
                for k in (
                    "status",
                    "reason",
                    "steps",
                    "wall_time_s",
                    "min_coast_gap_seen_m",
                    "min_coast_gap_m",
                    "rho_max_ratio",
                    "ke_max_over_free_drift",
                    "max_overlap_ratio",
                )
            },
        }
    for m, r in report.items():
        print(
            f"{m:7s} bounded={r['bounded']}  "
            + "  ".join(
                f"{k}={r[k]}"
                for k in (
                    "status",
                    "min_coast_gap_seen_m",
                    "min_coast_gap_m",
                    "rho_max_ratio",
                    "ke_max_over_free_drift",
                    "max_overlap_ratio",
                )
                if r.get(k) is not None
            )
        )
    if args.json is not None:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0 if all(r["bounded"] for r in report.values()) else 3
