"""The ``broken-ice`` command line.

Exit status: 0 done, 2 bad input (one message, no traceback), 3 a run went unstable,
130 / 143 interrupted by SIGINT / SIGTERM (a checkpoint is left to ``--resume`` from).
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from pathlib import Path

import numpy as np

import analytic
import scenes
from scenes.methods import METHODS

from . import budget, commands, metrics, output, runner, sections
from .commands import announce, command, set_arg
from .formats import parse, require
from .progress import Progress, compile_note
from .version import run_code_version

EXIT_OK, EXIT_INPUT, EXIT_UNSTABLE = 0, 2, 3


class UsageError(scenes.SceneError):
    pass


def _scene_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "scene",
        help="a shipped scene (" + ", ".join(scenes.available()) + ") or the path of a scene TOML file",
    )
    set_arg(
        p,
        "override one scene value, e.g. --set sph.C=0.03 --set coast.corners=sharp "
        "(repeatable; values are read as TOML, bare words as strings)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="broken-ice",
        description="Wind-driven broken ice against a coast, four ways: SPH with Mohr-Coulomb "
        "rheology, discrete floes (the DEM and its pymunk baseline), an Eulerian "
        "finite-difference grid, and the closed-form straight-coast solution of "
        "Gutfraind & Savage (1997).",
        epilog="Exit status: 0 done, 2 bad input, 3 unstable run, 130/143 interrupted.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    command(sub, cmd_scenes, "list the shipped scenes")

    p = command(sub, cmd_analytic, "closed-form results for a scene")
    _scene_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = command(sub, cmd_run, "run a scene through one method")
    _scene_args(p)
    p.add_argument(
        "--method",
        required=True,
        choices=tuple(METHODS),
        help="sph: continuum SPH; dem: latching-spring floes; pymunk: rigid-body baseline; "
        "grid: Eulerian finite-difference viscous-plastic model",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="write params.json, summary.json, run.json, snapshots.npz (and probes.csv, "
        "edges.csv, gates.csv) into DIR, atomically; checkpoints go there while running",
    )
    p.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the interrupted run whose checkpoint is in DIR (implies --out DIR)",
    )
    p.add_argument(
        "--format",
        default="npz",
        metavar="LIST",
        help="snapshot formats written with --out, comma-separated: npz (default), netcdf "
        "(snapshots.nc, for xarray) and vtk (snapshots.pvd and vtk/, for ParaView); "
        "netcdf and vtk need the optional extra [io]",
    )
    p.add_argument(
        "--checkpoint-every",
        type=float,
        default=300.0,
        metavar="SECONDS",
        help="wall-clock seconds between checkpoints when --out is given (default 300)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")

    _add_later_commands(sub)
    return parser


def _add_later_commands(sub) -> None:
    """Commands whose modules are imported only when used (:mod:`comparisons.commands`)."""
    commands.register(sub)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except scenes.SceneError as err:
        print(f"broken-ice: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except BrokenPipeError:
        return EXIT_OK


# -- commands --------------------------------------------------------------------------------


def cmd_scenes(args) -> int:
    """List the shipped scene files with their descriptions."""
    for name in scenes.available():
        s = scenes.load(name)
        print(f"{name:16s} {s.description}")
    return EXIT_OK


def analytic_summary(scene: scenes.Scene) -> dict:
    """The closed-form numbers of a scene, as ``broken-ice analytic --json`` prints them.

    Free drift and the SPH step limits at rest apply to every scene. The straight-coast solution
    (Eqs. 39 and 41) applies only beside a coast: for a straight-coast scene (periodic, one
    segment) its numbers are top-level keys (``v_analytic``, ``p_wall``, ``width_m``, ...); for a
    coast of several segments they are listed per segment beside the initial ice
    (``straight_coast_segments``: each segment's end points, the normal towards its land and the
    ice's width across it), each read as if that segment were an infinite straight coast, and
    the wall limits use the largest applicable wall pressure; a scene without a coast has none.
    """
    # A method's package, imported only by the command that needs it (as comparisons.methods does).
    from sph.numerics import SPHNumerics

    out: dict = {"scene": scene.name}
    straight = metrics.is_straight_coast(scene)
    out["coast"] = "straight" if straight else ("segments" if scene.coast is not None else None)
    wall = None  # (p_wall, v) that the wall step limits use
    if straight:
        width = metrics._initial_width(scene)
        normal = metrics._coast_normal_deg(scene)
        sol = analytic.solve(scene.physics, scene.wind, width, scene.ice.concentration, normal)
        out.update(
            {
                "v_analytic": sol.v,
                "dpdx": sol.dpdx,
                "p_wall": sol.p_wall,
                "width_m": width,
                "coast_normal_deg": normal,
                "analytic_applicable": sol.applicable,
                "coast_segment": 0,
            }
        )
        wall = (sol.p_wall, sol.v)
    elif scene.coast is not None:
        segments = []
        for item in _segments_beside_ice(scene):
            sol = analytic.solve(
                scene.physics, scene.wind, item["width_m"], scene.ice.concentration, item["coast_normal_deg"]
            )
            item.update(
                {
                    "v_analytic": sol.v,
                    "dpdx": sol.dpdx,
                    "p_wall": sol.p_wall,
                    "analytic_applicable": sol.applicable,
                }
            )
            segments.append(item)
            if sol.applicable and (wall is None or sol.p_wall > wall[0]):
                wall = (sol.p_wall, sol.v)
        out["straight_coast_segments"] = segments
    out["straight_coast_scene"] = straight
    u, v = analytic.free_drift_velocity(scene.physics, scene.wind, concentration=scene.ice.concentration)
    out.update(
        {
            "free_drift_u": u,
            "free_drift_v": v,
            "free_drift_speed": math.hypot(u, v),
            "spin_up_time_s": analytic.spin_up_time(scene.physics, scene.ice.concentration),
        }
    )
    num = SPHNumerics.from_scene(scene)
    c0 = analytic.sound_speed(num.rho_0, gamma=num.gamma, rho_0=num.rho_0, rho_max=num.rho_max)
    out.update(
        {
            "sph_C": num.C,
            "sound_speed_rest": c0,
            "dt_cfl_rest_s": analytic.cfl_step(C=num.C, h=num.h, c=c0),
            "dt_per_C_rest_s": analytic.cfl_step(C=1.0, h=num.h, c=c0),
        }
    )
    if wall is not None:
        rho_wall = analytic.density_for_pressure(
            max(wall[0], 0.0), gamma=num.gamma, rho_0=num.rho_0, rho_max=num.rho_max
        )
        c_wall = analytic.sound_speed(rho_wall, gamma=num.gamma, rho_0=num.rho_0, rho_max=num.rho_max)
        out.update(
            {
                "sound_speed_wall": c_wall,
                "rho_wall_over_rho0": rho_wall / num.rho_0,
                "dt_cfl_wall_s": analytic.cfl_step(C=num.C, h=num.h, c=c_wall, s=abs(wall[1])),
                "dt_per_C_wall_s": analytic.cfl_step(C=1.0, h=num.h, c=c_wall, s=abs(wall[1])),
            }
        )
    out.update(
        {
            "eta_max": num.eta_max,
            "dt_viscous_eq34_s": analytic.viscous_step_eq34(num.eta_max, num.rho_0, num.delta),
            "dt_viscous_eq33_s": analytic.viscous_step(
                num.eta_max, num.rho_0, num.delta, scene.physics.C_w, scene.physics.beta, scene.physics.h_ice
            ),
        }
    )
    return out


def _segments_beside_ice(scene: scenes.Scene) -> list[dict]:
    """The coast segments that some initial ice lies beside (its foot on the segment falls
    within the segment), with the direction towards their land and the ice's width across them:
    from the segment's line to the farthest ice edge, m."""
    sites = scene.particle_sites()
    radius = (
        np.array([f.diameter / 2 for f in scene.ice.floes])
        if scene.ice.floes
        else np.full(len(sites), scene.ice.spacing / 2)
    )
    out = []
    for i, (x0, y0, x1, y1, nx, ny) in enumerate(scene.coast.geometry.segments):
        length = math.hypot(x1 - x0, y1 - y0)
        tx, ty = (x1 - x0) / length, (y1 - y0) / length
        along = (sites[:, 0] - x0) * tx + (sites[:, 1] - y0) * ty
        gap = (sites[:, 0] - x0) * nx + (sites[:, 1] - y0) * ny  # towards the water
        beside = (along > 0) & (along < length) & (gap > 0)
        if not beside.any():
            continue
        out.append(
            {
                "segment": i,
                "from_m": [float(x0), float(y0)],
                "to_m": [float(x1), float(y1)],
                "coast_normal_deg": math.degrees(math.atan2(-ny, -nx)) + 0.0,
                "width_m": float(np.max(gap[beside] + radius[beside])),
            }
        )
    return out


def cmd_analytic(args) -> int:
    """Eq. 41 (along-coast speed), Eq. 39 (pressure), free drift (Eqs. 4-5 without stress) and the
    step limits of Eqs. 29-30 and 33-34 for a scene's parameters."""
    scene = scenes.load(args.scene, args.overrides)
    announce(scene)
    out = analytic_summary(scene)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        _print_summary(out)
    return EXIT_OK


def cmd_run(args) -> int:
    """Run a scene through SPH, the DEM, the pymunk baseline or the grid and print its summary. Exit
    status 3 if the run goes unstable."""
    out_dir = args.resume or args.out
    if args.resume is not None and args.out is not None and args.out != args.resume:
        raise UsageError("--out", str(args.out), "must be the same folder as --resume (or left out)")
    if args.resume is not None and not (args.resume / runner.CHECKPOINT_NAME).exists():
        raise UsageError("--resume", str(args.resume), f"holds no {runner.CHECKPOINT_NAME} to continue from")
    if not (args.checkpoint_every > 0 and math.isfinite(args.checkpoint_every)):
        raise UsageError("--checkpoint-every", args.checkpoint_every, "must be a number of seconds > 0")
    formats = parse(args.format)
    require(formats)
    if out_dir is None and formats != ("npz",):
        raise UsageError("--format", args.format, "applies to the files of --out DIR; give --out")
    scene = budget.load(args.scene, args.overrides, args.method)
    announce(scene)
    for text in sections.foreign(args.overrides, args.method):
        print(
            f"broken-ice: warning: --set {text}: the {args.method} method does not read "
            f"[{text.split('.')[0]}], so this run ignores it",
            file=sys.stderr,
        )
    if out_dir is not None:
        output.check_out_dir(out_dir)
    progress = Progress(f"{args.method} {scene.name}", enabled=not args.quiet)
    progress.note("estimate: " + budget.estimate(scene, args.method).describe())
    if progress.enabled:
        note = compile_note(args.method, scene.numerics(args.method))
        if note:
            progress.note(note)
    try:
        result = runner.execute(
            scene,
            args.method,
            progress=progress,
            checkpoint_dir=out_dir,
            checkpoint_every_s=args.checkpoint_every,
            resume=args.resume is not None,
        )
    except runner.Interrupted as err:
        progress.done()
        print(f"broken-ice: {err}", file=sys.stderr)
        return 128 + err.signum
    progress.done()
    summary = metrics.summarize(result)
    if out_dir is not None:
        output.write_run(result, summary, out_dir, run_code_version(args.method), formats)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_summary(summary)
    if summary["status"] != "ok":
        print(f"broken-ice: run unstable: {summary['reason']}", file=sys.stderr)
        return EXIT_UNSTABLE
    return EXIT_OK


def _print_summary(summary: dict) -> None:
    for k, v in summary.items():
        if isinstance(v, float):
            print(f"{k:22s} {v:.6g}")
        elif isinstance(v, (dict, list)):
            print(f"{k:22s} {json.dumps(v)}")
        else:
            print(f"{k:22s} {v}")


if __name__ == "__main__":  # pragma: no cover
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    sys.exit(main())
