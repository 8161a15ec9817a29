"""Sub-commands beyond ``run`` and ``analytic``: figures (and, as they land, sweeps and benchmarks)."""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("figures", help="draw the figures into a folder, with REPORT.md",
                       description="Draw every figure from cached runs (computing missing runs "
                                   "first) and write REPORT.md beside them.")
    p.add_argument("--out", type=Path, default=Path("figures"), metavar="DIR",
                   help="folder for the PNG files and REPORT.md (default: figures)")
    p.add_argument("--only", action="append", default=[], metavar="NAME",
                   help="draw only this figure (repeatable)")
    p.add_argument("--quick", action="store_true",
                   help="coarse, short runs for a smoke test (minutes, not the paper's resolution)")
    p.set_defaults(func=cmd_figures)
    register_bench(sub)


def cmd_figures(args) -> int:
    from .figures import draw_all
    draw_all(args.out, only=args.only, quick=args.quick)
    return 0


def register_bench(sub) -> None:
    p = sub.add_parser("bench", help="measure speed, scaling and memory of every method",
                       description="Benchmarks of the SPH pair loops, parallel speed-up, cost and memory "
                                   "per particle, the straight coast at C = 0.005, DEM against pymunk, "
                                   "SPH against a numpy step and (with the [peers] extra) PySPH. Prints a "
                                   "table; never asserts a time.")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the figures as JSON to FILE")
    p.add_argument("--quick", action="store_true", help="small sizes and few repetitions (a smoke test)")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args) -> int:
    from .bench import main as bench_main
    return bench_main(args)
