"""Figures: each module lists the runs it needs and draws from their results only.

``draw_all(out_dir, only, quick)`` draws every registered figure into ``out_dir``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from importlib import import_module, resources  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402

FIGURES = ("analytic_profiles",)


def style() -> None:
    plt.style.use(str(resources.files("comparisons").joinpath("broken_ice.mplstyle")))


def draw_all(out_dir: Path, only=(), quick: bool = False) -> list[Path]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    style()
    names = [n for n in FIGURES if not only or n in only]
    unknown = set(only) - set(FIGURES)
    if unknown:
        from scenes import SceneError
        raise SceneError("--only", sorted(unknown), "unknown figure; known: " + ", ".join(FIGURES))
    written = []
    for name in names:
        module = import_module(f"comparisons.figures.{name}")
        written.extend(module.draw(out_dir, quick=quick))
    return written
