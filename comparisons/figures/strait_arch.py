"""The strait (docs/strait.md): does the ice arch at the channel's mouth or flow through, method by
method? Fields at the end (speed, with the coasts, the ice edge, the gate and the arch where one
formed) for SPH with the explicit and the implicit stress, the DEM and the grid; the mass flux
through the gate against time for all four on one axis, and its magnitude over the first-day
peak on a log axis with the arch threshold (1 %, comparisons/arch.py)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import arch, edges, gates
from ..results import is_grid
from .common import STRAIT, Section, case, colour_top, draw_coast, save
from .grid_vs_sph_corner import _speed

NAME = "strait_arch"  # a default figure: its four 6-day runs are minutes, not hours (docs/performance.md)

#: the implicit stress's Courant number here: the flowing strait's solves converge far more slowly
#: at C = 2 than at C = 1 (docs/performance.md), and the corner coast found C = 0.5-2 to give the
#: same jammed state (docs/corner_coast.md)
IMPLICIT_C = 1.0

#: (label, colour, method, numerics overrides)
RUNS = (
    ("SPH explicit", "C0", "sph", {}),
    ("SPH implicit", "C2", "sph", {"sph__stress": "implicit", "sph__C": IMPLICIT_C}),
    ("DEM", "C1", "dem", {}),
    ("grid", "C3", "grid", {}),
)
GATE = "mouth"


def cases(quick: bool, runs_spec=RUNS, base=None):
    """The strait's runs of ``runs_spec`` with the overrides ``base`` (``section__key`` keywords) under each."""
    return [case(STRAIT, method, quick=quick, **{**(base or {}), **sets}) for _, _, method, sets in runs_spec]


def _map(result, bounds, k: int = -1):
    """Speed at output ``k`` (m/s): the grid's on its cells, particles' kernel-averaged on a coarse grid."""
    if is_grid(result):
        return _speed(result, k)
    gx, gy, _, f = edges.coarse_fields(result, k, names=("u", "v"), bounds=bounds)
    return gx, gy, np.hypot(f["u"], f["v"])


def arch_panel(ax, result, k: int, field, top: float, gate, where, bounds, *, ylabel: bool, title: str):
    """A map of the speed ``field`` ``(gx, gy, speed)`` of ``result`` at output ``k`` on a scale up to
    ``top`` (m/s): the coasts, the 1/2 ice edge, the gate and, when ``where`` (m upstream of the
    gate) is given, the arch's mean position. Returns the mesh, for a colour bar."""
    gx, gy, speed = field
    mesh = ax.pcolormesh(gx / 1e3, gy / 1e3, speed, vmin=0, vmax=top, cmap="viridis", shading="nearest")
    draw_coast(ax, result.scene, lw=1.2)
    for ring in edges.outline(result, k).rings:
        ax.plot(ring[:, 0] / 1e3, ring[:, 1] / 1e3, color="r", lw=0.8)
    ax.plot([gate.a[0] / 1e3, gate.b[0] / 1e3], [gate.a[1] / 1e3, gate.b[1] / 1e3], color="m", lw=2)
    if where is not None:
        # the arch's mean distance upstream of the gate (the flow is down the channel, -n)
        ys = gate.a[1] + where * (1 if gate.normal[1] < 0 else -1)
        ax.plot([gate.a[0] / 1e3, gate.b[0] / 1e3], [ys / 1e3, ys / 1e3], "w--", lw=1.5)
    ax.set(
        aspect="equal",
        xlim=(bounds[0] / 1e3, bounds[1] / 1e3),
        ylim=(bounds[2] / 1e3, bounds[3] / 1e3),
        xlabel="x (km)",
        ylabel="y (km)" if ylabel else None,
        title=title,
    )
    return mesh


def verdict_text(g: dict) -> str:
    """A gate summary's verdict in words: arch or flow and, for an arch, when it formed, where it
    sits at the end, when it broke and when it formed again."""
    text = g.get("arch_regime", "n/a")
    if text == "arch":
        when = g.get("t_arch_s")
        where = (g.get("arch_at_end") or {}).get("distance_m")
        if (g.get("arch_reason") or "").endswith(arch.HELD):
            text += f", {arch.HELD} (below 1 % of the free-drift flux)"
        elif when is not None:
            text += f", from {when / 86400:.2f} d"
        text += f", {where / 1e3:.0f} km upstream of the gate" if where is not None else ", position n/a"
        if g.get("t_break_s"):
            text += f", broke at {g['t_break_s'] / 86400:.2f} d"
        if g.get("t_rearch_s"):
            text += f", arched again from {g['t_rearch_s'] / 86400:.2f} d to the end"
    return text


def verdicts(runs, quick: bool, runs_spec=RUNS, base=None) -> list[dict]:
    """Per method: its label, colour, run and the gate's summary (arch or flow, when, where)."""
    out = []
    for (label, colour, _, _), c in zip(runs_spec, cases(quick, runs_spec, base)):
        run = runs[c]
        out.append(
            {"label": label, "colour": colour, "run": run, "gate": (run.summary.get("gates") or {}).get(GATE, {})}
        )
    return out


def draw(runs, out_dir, quick: bool) -> Section:
    return draw_strait(runs, out_dir, quick, name=NAME, title="The strait: arch or flow at the channel's mouth")


def draw_strait(runs, out_dir, quick: bool, *, name: str, title: str, runs_spec=RUNS, base=None, law="") -> Section:
    """The strait's figure and REPORT section for the runs ``runs_spec`` on the scene with ``base``
    overrides; ``law`` names the physics in the section's text."""
    items = verdicts(runs, quick, runs_spec, base)
    scene = items[0]["run"].result.scene
    gate = next(g for g in scene.gates if g.name == GATE)
    x0, x1, y0, y1 = scene.ice.bounds()
    bounds = (x0 - 20e3, x1 + 20e3, y0 - 150e3, y1 + 40e3)
    maps = [_map(it["run"].result, bounds) for it in items]
    top = colour_top([m[2] for m in maps])
    fig = plt.figure(figsize=(15, 10), layout="constrained")
    gs = fig.add_gridspec(2, 4, height_ratios=(1.6, 1.0))
    for n, (it, field) in enumerate(zip(items, maps)):
        g = it["gate"]
        where = (g.get("arch_at_end") or {}).get("distance_m") if g.get("arch_regime") == "arch" else None
        m = arch_panel(
            fig.add_subplot(gs[0, n]),
            it["run"].result,
            -1,
            field,
            top,
            gate,
            where,
            bounds,
            ylabel=n == 0,
            title=f"({'abcd'[n]}) {it['label']}: {g.get('arch_regime', 'n/a')}",
        )
    fig.colorbar(m, ax=fig.axes[:4], shrink=0.7, label="speed (m/s)")
    ax = fig.add_subplot(gs[1, :2])
    rel = fig.add_subplot(gs[1, 2:])
    for it in items:
        s = gates.series(it["run"].result)[GATE]
        t = s["t"] / 86400
        ax.plot(t, s["mass_flux"] / 1e6, color=it["colour"], lw=1.2, label=it["label"])
        peak = it["gate"].get("arch_peak_kg_s")
        if peak:
            rel.semilogy(
                t, np.maximum(np.abs(s["mass_flux"]) / peak, 1e-6), color=it["colour"], lw=1.2, label=it["label"]
            )
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(
        xlabel="time (days)",
        ylabel="mass flux through the gate (10^6 kg/s)",
        title=f"({'abcdef'[len(items)]}) ice mass through the mouth per second (positive: down the channel)",
    )
    ax.legend(fontsize=8)
    rel.axhline(0.01, color="k", ls="--", lw=0.8, label="arch threshold (1 %)")
    rel.set(
        xlabel="time (days)",
        ylabel="|mass flux| / first-day peak",
        ylim=(1e-6, 2.0),
        title=f"({'abcdef'[len(items) + 1]}) the flux against the arch criterion",
    )
    rel.legend(fontsize=8, loc="lower left")
    path = save(fig, out_dir, name)
    numbers = []
    for it in items:
        g, summary = it["gate"], it["run"].summary
        text = verdict_text(g)
        numbers.append(
            (
                f"{it['label']}: arch or flow (first-day peak {g.get('arch_peak_kg_s') or 0:.3g} kg/s; "
                f"mass through {g.get('mass_through_kg') or 0:.3g} kg; run {summary.get('status')}, "
                f"{summary.get('wall_time_s') or 0:.0f} s)",
                text,
                "Marquis et al. (2024): SPH arches at 5.3 m/s, FDM needs more shear strength"
                if it["label"].startswith(("SPH", "grid"))
                else "Damsgaard et al. (2018): floes jam by chance, likelier with time",
            )
        )
    maps_last, flux, ratio = "abcdef"[len(items) - 1], "abcdef"[len(items)], "abcdef"[len(items) + 1]
    return Section(
        name,
        title,
        [path],
        law + f"(a-{maps_last}) speed at the end (SPH and DEM kernel-averaged with h = Delta, the grid on its "
        "cells; blank where the ice covers less than half the sea), the coasts (black), the 1/2 ice edge (red), "
        "the gate (magenta) and, where the ice arched, the arch's mean position (white dashes, comparisons/arch.py); "
        f"({flux}) the mass flux through the gate; ({ratio}) its magnitude over its first-day peak, with the arch "
        "threshold: an arch is a whole day below it (a pack that never flows, below 1 % of the free-drift flux across "
        "the gate throughout, is held from the start: comparisons/arch.py).",
        numbers,
    )
