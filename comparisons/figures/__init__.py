"""Figures: each module lists the runs it needs and draws from their results only.

``draw_all(out_dir, only, quick)`` gathers the cases of the selected figures, runs the missing
ones in parallel through the cache (simulating), then draws every figure (plotting) and writes
``REPORT.md`` beside them: what each figure shows, its key numbers next to the paper's
statement or the analytic value, and the wall time of the runs behind it.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import re
import sys
import time
from importlib import import_module, resources
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

import scenes  # noqa: E402

from .. import sweep  # noqa: E402
from ..version import summary_code_version  # noqa: E402
from .common import Runs, Section  # noqa: E402

# Each figure's picture is reused when nothing it depends on changed (see _stamp).

# File names are the contract (the README and REPORT.md link them); the module of each figure has the same name.
FIGURES = (
    "fig05_initial_straight",
    "fig06a_velocity_vs_x",
    "fig06b_pressure_vs_x",
    "fig07_eta_max",
    "fig08_beta_bc",
    "fig10_initial_corner",
    "fig11_corner_9_5_days",
    "fig12_probe_timeseries",
    "speed_vs_accuracy",
    "stability_map",
    "convergence",
    "sph_vs_dem_corner",
    "dem_stiffness_convergence",
    "corners_sharp_vs_rounded",
    "corner_coast_gif",
    "analytic_profiles",
    "edge_sharpness",
    "grid_vs_sph_corner",
    "corner_speed_vs_accuracy",
    "strait_arch",
    "strait_elliptical",
    "arch_regime_map",
    "mehlmann_box",
    "nares_arch",
)


#: figures whose runs take hours: drawn by ``--long``, ``--only`` or ``--quick`` (see ``modules``)
LONG_FIGURES = (
    "corner_speed_vs_accuracy",
    "arch_regime_map",
    "mehlmann_box",
    "dem_stiffness_convergence",
    "nares_arch",
)


def style() -> None:
    plt.style.use(str(resources.files("comparisons").joinpath("broken_ice.mplstyle")))


def modules(only=(), quick: bool = False, long: bool = False):
    """The figure modules to draw: those named by ``only`` (all by default); a module marked
    ``LONG`` (its runs take hours) only when named, with ``long``, or in ``quick`` mode (its coarse
    cases are cheap)."""
    unknown = set(only) - set(FIGURES)
    if unknown:
        raise scenes.SceneError("--only", sorted(unknown), "unknown figure; known: " + ", ".join(FIGURES))
    mods = [import_module(f"comparisons.figures.{n}") for n in FIGURES if not only or n in only]
    return [m for m in mods if only or quick or long or m.__name__.rsplit(".", 1)[-1] not in LONG_FIGURES]


def draw_all(
    out_dir: Path,
    only=(),
    quick: bool = False,
    cache_dir: Path | None = None,
    force: bool = False,
    jobs: int | None = None,
    progress: bool = True,
    long: bool = False,
    cached: bool = False,
) -> list[Section]:
    """Draw the selected figures. With ``cached``, compute nothing: a figure marked ``PARTIAL``
    draws what the cache holds of its runs (and says what is missing), any other figure missing a
    run is left as an earlier call drew it."""
    out_dir = Path(out_dir)
    mods = modules(only, quick, long)
    wanted = {m.NAME: m.cases(quick) for m in mods}
    all_cases = list(dict.fromkeys(c for cs in wanted.values() for c in cs))
    t0 = time.perf_counter()
    if cached:
        table = sweep.cached_cases(all_cases, cache_dir=cache_dir)
        missing = {m.NAME: sum(c not in table for c in wanted[m.NAME]) for m in mods}
        by_name = {m.NAME: m for m in mods}
        for name, k in missing.items():
            if k:
                print(
                    f"broken-ice: {name}: {k} of its {len(wanted[name])} runs are not cached"
                    + ("; drawn from the others" if getattr(by_name[name], "PARTIAL", False) else "; not drawn"),
                    file=sys.stderr,
                )
        mods = [m for m in mods if not missing[m.NAME] or getattr(m, "PARTIAL", False)]
        wanted = {m.NAME: [c for c in wanted[m.NAME] if c in table] for m in mods}
    else:
        table = sweep.run_cases(all_cases, jobs=jobs, cache_dir=cache_dir, force=force, progress=progress)
    t_runs = time.perf_counter() - t0
    out_dir.mkdir(parents=True, exist_ok=True)
    style()
    runs = Runs(table)
    stamps_path = out_dir / STAMPS
    stamps = _read_stamps(stamps_path)
    sections = []
    for m in mods:
        stamp = _stamp(m, wanted[m.NAME], table, quick)
        old = stamps.get(m.NAME)
        if old and old["stamp"] == stamp and all((out_dir / f).exists() for f in old["section"]["files"]):
            section = Section(**{**old["section"], "files": [out_dir / f for f in old["section"]["files"]]})
        else:
            section = m.draw(runs, out_dir, quick)
            plt.close("all")
            stamps[m.NAME] = {
                "stamp": stamp,
                "section": {
                    "name": section.name,
                    "title": section.title,
                    "files": [Path(f).name for f in section.files],
                    "what": section.what,
                    "numbers": [list(n) for n in section.numbers],
                },
            }
        section.runs_behind = (len(wanted[m.NAME]), runs.wall(wanted[m.NAME]))
        section.laws = laws(wanted[m.NAME])
        stamps[m.NAME]["runs_behind"] = list(section.runs_behind)
        stamps[m.NAME]["laws"] = section.laws
        stamps[m.NAME]["quick"] = quick
        sections.append(section)
    if only or len(sections) < len(FIGURES):
        sections = _with_kept(sections, stamps, out_dir, quick)
    _write_stamps(stamps_path, stamps)
    write_report(out_dir / "REPORT.md", sections, runs, quick, t_runs, time.perf_counter() - t0)
    return sections


STAMPS = ".figures.json"


def _with_kept(sections: list[Section], stamps: dict, out_dir: Path, quick: bool) -> list[Section]:
    """The drawn sections together with those an earlier call of the same mode left in
    ``out_dir`` (files present), in the order of FIGURES, so that ``--only`` does not drop
    the other figures from REPORT.md. A figure with no stamp (the stamps file is not committed,
    so a fresh clone has none) keeps its section of the existing REPORT.md, verbatim, when that
    report is of the same mode and its files are there."""
    drawn = {s.name: s for s in sections}
    written = _report_sections(out_dir / "REPORT.md", quick)
    out = []
    for name in FIGURES:
        if name in drawn:
            out.append(drawn[name])
            continue
        old = stamps.get(name)
        if not old or old.get("quick") != quick:
            if name in written and all((out_dir / f).exists() for f in written[name][1]):
                out.append(
                    Section(name, "", [out_dir / f for f in written[name][1]], "", kept=True, raw=written[name][0])
                )
            continue
        files = [out_dir / f for f in old["section"]["files"]]
        if not all(f.exists() for f in files):
            continue
        runs_behind = tuple(old["runs_behind"]) if old.get("runs_behind") else None
        out.append(
            Section(**{**old["section"], "files": files}, kept=True, runs_behind=runs_behind, laws=old.get("laws", ""))
        )
    return out


def _kept_note(s: Section, quick: bool) -> list[str]:
    if s.kept and s.name in LONG_FIGURES and not quick:  # --quick draws it with the others
        return [
            "*Kept from an earlier `broken-ice figures --long` call: its runs take hours, so the "
            "default call neither redraws it nor checks it against the current runs.*",
            "",
        ]
    if s.kept:
        return [
            "*Kept from an earlier call: `--only` named other figures, so this one was "
            "neither redrawn nor checked against the current runs.*",
            "",
        ]
    return []


def _report_sections(path: Path, quick: bool) -> dict[str, tuple[str, list[str]]]:
    """``{figure: (its section's markdown, its files)}`` of an existing REPORT.md written in the
    same mode (see write_report: a section opens with ``## title`` and lists its files as
    ``![name](file)`` or ``- `file```); empty when there is none."""
    try:
        text = path.read_text()
    except OSError:
        return {}
    if ("Mode: quick" in text) != quick:
        return {}
    out = {}
    for block in re.split(r"^(?=## )", text, flags=re.M)[1:]:
        images = re.findall(r"^!\[([^\]]+)\]\(([^)]+)\)$", block, flags=re.M)
        listed = re.findall(r"^- `([^`]+)`$", block, flags=re.M)
        if images:
            out[images[0][0]] = (block.strip(), [f for _, f in images] + listed)
    return out


def _figure_modules_used(module) -> set[Path]:
    """The files of the other figure modules whose functions or classes ``module`` imports (the
    strait's figures draw with ``strait_arch``'s): an edit of one of them is an edit of this figure."""
    out = set()
    for value in vars(module).values():
        name = value.__name__ if inspect.ismodule(value) else getattr(value, "__module__", None)
        if isinstance(name, str) and name.startswith(__name__ + ".") and name != module.__name__:
            f = getattr(sys.modules.get(name), "__file__", None)
            if f:
                out.add(Path(f))
    return out


def _stamp(module, cases, table, quick: bool) -> str:
    """What a figure depends on: its module's code, the shared figure code, its runs' folders
    (whose names end in the runs' cache keys) and the code that derived their summaries (which a
    folder's name does not tell). The same stamp means the same picture."""
    h = hashlib.sha256(str(quick).encode())
    h.update(summary_code_version().encode())
    here = Path(__file__).parent
    style_file = here.parent / "broken_ice.mplstyle"
    files = {Path(module.__file__), *here.glob("*common.py"), here / "layout.py", style_file, Path(__file__)}
    files |= _figure_modules_used(module)
    for f in sorted(files):
        h.update(f.read_bytes())
    for c in cases:
        h.update(str(table[c][0]).encode())
    return h.hexdigest()


def _read_stamps(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def _write_stamps(path: Path, stamps: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(stamps, indent=1))
    tmp.replace(path)


def law_of(scene: scenes.Scene, method: str) -> str:
    """The physics a run of ``method`` on ``scene`` uses: its rheology (the continua's) and drag."""
    drag = "quadratic drag" if scene.physics.quadratic else "linear drag"
    if method in ("dem", "pymunk"):
        return f"discrete floes, {drag}"
    r = scene.rheology
    if r.elliptical:
        law = (
            f"elliptical VP (e = {r.e:g}, P* = {r.P_star:g} N m^-2, k_t = {r.k_t:g}, delta_min = {r.delta_min:g} s^-1)"
        )
    else:
        law = f"Mohr-Coulomb (the paper's, sin phi = {scene.physics.sin_phi:g})"
    return f"{law}, {drag}"


def laws(cases) -> str:
    """One line for REPORT.md: which law each method of a figure's runs uses."""
    by_law: dict[str, list[str]] = {}
    for c in cases:
        try:
            scene = scenes.load(c.scene, overrides=list(c.overrides))
        except scenes.SceneError:
            continue
        methods = by_law.setdefault(law_of(scene, c.method), [])
        if c.method not in methods:
            methods.append(c.method)
    return "; ".join(f"{', '.join(ms)}: {law}" for law, ms in by_law.items())


def write_report(path: Path, sections: list[Section], runs: Runs, quick: bool, t_runs: float, t_all: float) -> None:
    lines = ["# broken-ice figures", ""]
    mode = (
        "quick (coarse, short runs: a smoke test, not the paper's resolution)" if quick else "full (paper resolution)"
    )
    lines += [
        f"Mode: {mode}. Runs took {t_runs:.0f} s of wall time in this call (cached runs cost nothing); "
        f"everything {t_all:.0f} s. Simulated wall times below are those of the runs when they were computed.",
        "",
    ]
    for s in sections:
        if s.raw is not None:
            lines += [s.raw, ""] + ([] if "*Kept from an earlier" in s.raw else _kept_note(s, quick))
            continue
        lines += [f"## {s.title}", ""]
        for f in s.files:
            rel = Path(f).name
            lines.append(f"![{s.name}]({rel})" if rel.endswith((".png", ".gif")) else f"- `{rel}`")
        lines += ["", s.what.strip(), ""]
        if s.numbers:
            lines += ["| quantity | ours | paper / analytic |", "|---|---|---|"]
            lines += [f"| {q} | {o} | {r} |" for q, o, r in s.numbers]
            lines.append("")
        if s.laws:
            lines += [f"Laws: {s.laws}.", ""]
        if s.runs_behind and s.runs_behind[0]:
            n, wall = s.runs_behind
            lines.append(f"Runs behind it: {n}, {wall:.1f} s of stepping wall time in all.")
            lines.append("")
        lines += _kept_note(s, quick)
    path.write_text("\n".join(lines) + "\n")
