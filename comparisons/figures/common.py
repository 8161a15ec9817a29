"""What every figure shares: the cases it can ask for, the results it reads, plot helpers.

A figure module defines ``NAME``, ``cases(quick) -> list[Case]`` and
``draw(runs, out_dir, quick) -> Section``; ``draw`` only reads results. Cases are built here,
from the shipped scenes and canonical (sorted) overrides, so two figures asking for the same
run share one cache entry. ``quick`` swaps in coarse, short versions for the CI smoke test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.ticker import NullFormatter

import analytic

from .. import cache, metrics
from ..cases import CORNER, QUICK, STRAIGHT, STRAIT, case, fmt  # noqa: F401 (the figures' names)
from ..sweep import Case
from . import layout


@dataclass
class Section:
    """A figure's entry in REPORT.md."""

    name: str
    title: str
    files: list[Path]
    what: str
    numbers: list[tuple[str, str, str]] = field(default_factory=list)  # quantity, ours, reference
    kept: bool = False  # drawn by an earlier call and left as it was (``--only`` named others)
    runs_behind: tuple[int, float] | None = None  # number of runs and their stepping wall time, s
    raw: str | None = None  # kept as an earlier REPORT.md wrote it, verbatim (no stamp of it was left)
    laws: str = ""  # which rheology and drag each method of its runs uses (figures.laws)


class Runs:
    """Results of the cases, read from the cache on first use."""

    def __init__(self, table: dict):
        self._table = table
        self._loaded = {}

    def __getitem__(self, c: Case):
        if c not in self._loaded:
            path, _ = self._table[c]
            result, summary = cache.load_run(path)
            self._loaded[c] = cache.CachedRun(Path(path), result, summary, computed=False)
        return self._loaded[c]

    def summary(self, c: Case) -> dict:
        return self._table[c][1]

    def __contains__(self, c: Case) -> bool:
        return c in self._table

    def wall(self, cases) -> float:
        return float(sum(self.summary(c).get("wall_time_s") or 0.0 for c in cases))


def save(fig, out_dir: Path, name: str) -> Path:
    """Save ``fig`` as ``<name>.png``, checking that no two of its texts overlap (:mod:`.layout`)."""
    path = Path(out_dir) / f"{name}.png"
    layout.save_checked(fig, path)
    plt.close(fig)
    return path


def finish(fig, out_dir: Path, name: str, title: str, what: str, numbers=()) -> Section:
    """The end of every ``draw``: ``fig`` saved as ``<name>.png`` (:func:`save`) and its entry in
    REPORT.md, with the figure's one file."""
    return Section(name, title, [save(fig, out_dir, name)], what, list(numbers))


def colour_top(grids, q: float = 0.99) -> float:
    """The top of a colour scale shared by compared panels: the ``q`` quantile of the finite values
    of all ``grids``, rounded up to two significant digits (a fixed top such as 60 kPa leaves
    fields of a few kPa black)."""
    values = [np.ravel(g)[np.isfinite(np.ravel(g))] for g in grids]
    values = np.concatenate(values) if values else np.zeros(0)
    top = float(np.quantile(values, q)) if values.size else 1.0
    if not top > 0:
        return 1.0
    e = math.floor(math.log10(top)) - 1
    return math.ceil(top / 10**e) * 10**e


def ticks_at(ax, values, axis: str = "x", template: str = "{:.3g}") -> None:
    """Label a (log) axis at ``values`` only: a log axis spanning less than a decade labels its
    minor ticks too, and in a narrow panel those labels run into each other."""
    values = sorted(set(float(v) for v in values if np.isfinite(v)))
    target = ax.xaxis if axis == "x" else ax.yaxis
    (ax.set_xticks if axis == "x" else ax.set_yticks)(values, [template.format(v) for v in values])
    target.set_minor_formatter(NullFormatter())


def straight_profile(result, k: int = -1):
    """Distance from the current free edge (m), along-coast speed (m/s) and pressure (Pa)."""
    dist, column, interior, width = metrics.straight_coast_frame(result, k)
    v = metrics.along_speed(result, k)
    p = result.fields["p"][k] if "p" in result.fields else None
    return dist, v, p, interior


def straight_solution(scene):
    return analytic.solve(
        scene.physics,
        scene.wind,
        metrics._initial_width(scene),
        scene.ice.concentration,
        metrics._coast_normal_deg(scene),
    )


def draw_coast(ax, scene, km: bool = True, **kw) -> None:
    """The coast line and a hatch of its land side."""
    if scene.coast is None:
        return
    s = 1e-3 if km else 1.0
    for pts in scene.coast.geometry.lines(scene.ice.spacing / 8):
        ax.plot(pts[:, 0] * s, pts[:, 1] * s, color=kw.get("color", "k"), lw=kw.get("lw", 2.0), zorder=3)


def particle_scatter(ax, result, k: int, color_by=None, km: bool = True, **kw):
    """Particles as disks of their size: SPH particles of diameter Delta, floes of their radius."""
    s = 1e-3 if km else 1.0
    x, y = result.fields["x"][k] * s, result.fields["y"][k] * s
    if "r" in result.fields:
        d = 2 * result.fields["r"][k] * s
    else:
        d = np.full_like(x, result.scene.ice.spacing * s)
    clim = kw.pop("clim", None)
    coll = EllipseCollection(
        d, d, np.zeros_like(d), units="xy", offsets=np.column_stack([x, y]), offset_transform=ax.transData, **kw
    )
    if color_by is not None:
        coll.set_array(np.asarray(color_by))
        if clim is not None:
            coll.set_clim(*clim)
    ax.add_collection(coll)
    ax.set_aspect("equal")
    return coll


def map_axes(ax, bounds, **more) -> None:
    """A map panel: equal axes over ``bounds = (x0, x1, y0, y1)`` (m), drawn in km, x labelled;
    ``more`` as ``ax.set`` takes it (title, ylabel)."""
    ax.set(aspect="equal", xlim=(bounds[0] / 1e3, bounds[1] / 1e3), ylim=(bounds[2] / 1e3, bounds[3] / 1e3),
           xlabel="x (km)", **more)  # fmt: skip


def set_box(ax, scene, margin_km: float = 30.0, quick: bool = False) -> None:
    x0, x1, y0, y1 = scene.ice.bounds()
    ax.set_xlim(x0 / 1e3 - margin_km, x1 / 1e3 + margin_km)
    ax.set_ylim(y0 / 1e3 - margin_km, y1 / 1e3 + margin_km)


@dataclass
class Reading:
    """Small helper to pull numbers out of summaries with a default."""

    summary: dict

    def get(self, key, default=float("nan")):
        v = self.summary.get(key)
        return default if v is None else v

    @cached_property
    def ok(self) -> bool:
        return self.summary.get("status") == "ok"
