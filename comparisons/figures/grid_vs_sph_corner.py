"""The grid against SPH (and the DEM) on the corner coast: speed and pressure fields side by
side on shared colour scales, the three ice edges on one map, the probe's velocity and the
distance between the edges over time."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import edges, probes
from .common import Section, colour_top, draw_coast, map_axes, save
from .corner_common import dem, grid, sph

NAME = "grid_vs_sph_corner"


def cases(quick: bool):
    return [sph(quick), dem(quick), grid(quick)]


def _grid_map(result, name, k=-1):
    gx, gy, conc = edges.grid_concentration(result, k)
    lat = result.params["lattice"]
    i = np.rint((result.fields["x"][k] - lat["x0"]) / lat["dx"] - 0.5).astype(int)
    j = np.rint((result.fields["y"][k] - lat["y0"]) / lat["dx"] - 0.5).astype(int)
    out = np.full(conc.shape, np.nan)
    out[j, i] = result.fields[name][k]
    return gx, gy, np.where(conc >= 0.5, out, np.nan)


def draw(runs, out_dir, quick: bool) -> Section:
    a, b, g = (runs[c] for c in cases(quick))
    ra, rb, rg = a.result, b.result, g.result
    fig = plt.figure(figsize=(14, 9), layout="constrained")
    gs = fig.add_gridspec(2, 4)
    x0, x1, y0, y1 = ra.scene.ice.bounds()
    bounds = (x0 - 60e3, x1 + 20e3, y0 - 10e3, y1 + 150e3)
    gx, gy, cov, fa = edges.coarse_fields(ra, -1, bounds=bounds)
    speed_g, p_g = _speed(rg), _grid_map(rg, "p")
    # Each compared pair on one scale that shows its structure (common.colour_top).
    v_top = colour_top([np.hypot(fa["u"], fa["v"]), speed_g[2]])
    p_top = colour_top([fa["p"] / 1e3, p_g[2] / 1e3])
    panels = [
        (0, 0, "SPH speed (m/s)", gx, gy, np.hypot(fa["u"], fa["v"]), v_top, "viridis"),
        (0, 1, "grid speed (m/s)", *speed_g, v_top, "viridis"),
        (1, 0, "SPH pressure (kPa)", gx, gy, fa["p"] / 1e3, p_top, "magma"),
        (1, 1, "grid pressure (kPa)", *p_g[:2], p_g[2] / 1e3, p_top, "magma"),
    ]
    for row, col, title, px, py, val, vmax, cmap in panels:
        ax = fig.add_subplot(gs[row, col])
        m = ax.pcolormesh(px / 1e3, py / 1e3, val, vmin=0, vmax=vmax, cmap=cmap, shading="nearest")
        draw_coast(ax, ra.scene, lw=1)
        map_axes(ax, bounds, title=f"({'abcd'[2 * row + col]}) {title}", ylabel="y (km)" if col == 0 else None)
        if col == 1:
            fig.colorbar(m, ax=ax, shrink=0.8)
    ax = fig.add_subplot(gs[:, 2])
    for r, color, label in ((ra, "C0", "SPH"), (rb, "C1", "DEM"), (rg, "C3", "grid (MC)")):
        for n, ring in enumerate(edges.outline(r, -1).rings):
            ax.plot(ring[:, 0] / 1e3, ring[:, 1] / 1e3, color=color, lw=1, label=label if n == 0 else None)
    draw_coast(ax, ra.scene, lw=1.5)
    map_axes(ax, bounds, title=f"(e) ice edges at {ra.t[-1] / 86400:.1f} days")
    ax.legend(fontsize=8, loc="lower left")
    n = min(len(ra.t), len(rb.t), len(rg.t))
    ks = range(0, n, max(1, n // 30))
    t_edge = np.array([ra.t[k] / 86400 for k in ks])
    d_gs = np.array([edges.edge_distance(rg, ra, k, k) / 1e3 for k in ks])
    d_gd = np.array([edges.edge_distance(rg, rb, k, k) / 1e3 for k in ks])
    d_sd = np.array([edges.edge_distance(ra, rb, k, k) / 1e3 for k in ks])
    ax = fig.add_subplot(gs[0, 3])
    ax.plot(t_edge, d_gs, "o-", ms=3, color="C3", label="grid - SPH")
    ax.plot(t_edge, d_gd, "s-", ms=3, color="C1", label="grid - DEM")
    ax.plot(t_edge, d_sd, "^-", ms=3, color="C0", label="SPH - DEM")
    ax.set(xlabel="time (days)", ylabel="mean edge distance (km)", title="(f) distance between the edges")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(gs[1, 3])
    series = [
        (probes.series(r), color, label)
        for r, color, label in ((ra, "C0", "SPH"), (rb, "C1", "DEM"), (rg, "C3", "grid"))
    ]
    name = next(iter(series[0][0]))
    for s, color, label in series:
        ax.plot(s[name]["t"] / 86400, s[name]["v"], color=color, lw=1, label=label)
    ax.set(xlabel="time (days)", ylabel="v (m/s)", title=f"(g) probe {name}: northward velocity")
    ax.legend(fontsize=8)
    path = save(fig, out_dir, NAME)
    vg = np.array(g.summary.get("probes", {}).get(name, {}).get("v_day_means") or [], dtype=float)
    va = np.array(a.summary.get("probes", {}).get(name, {}).get("v_day_means") or [], dtype=float)
    numbers = [
        (
            "mean edge distance grid - SPH, grid - DEM, SPH - DEM over the run (km)",
            f"{np.nanmean(d_gs):.1f}, {np.nanmean(d_gd):.1f}, {np.nanmean(d_sd):.1f}",
            "paper: SPH and DEM in 'reasonable agreement'",
        ),
        (
            "edge area at the end, grid / SPH / DEM (km^2)",
            f"{g.summary.get('edge_area_m2', np.nan) / 1e6:.0f} / {a.summary.get('edge_area_m2', np.nan) / 1e6:.0f} / "
            f"{b.summary.get('edge_area_m2', np.nan) / 1e6:.0f}",
            "",
        ),
        (
            "probe v, last day mean: grid / SPH (m/s)",
            f"{vg[-1]:.4f} / {va[-1]:.4f}" if vg.size and va.size else "n/a",
            "",
        ),
        (
            "moving fraction (> 1 cm/s) at the end: grid / SPH",
            f"{g.summary.get('moving_fraction')} / {a.summary.get('moving_fraction')}",
            "",
        ),
        (
            "wall time of the run: grid / SPH / DEM (s)",
            f"{g.summary.get('wall_time_s', 0):.0f} / {a.summary.get('wall_time_s', 0):.0f} / {b.summary.get('wall_time_s', 0):.0f}",
            "paper: SPH 'considerably' slower than finite differences",
        ),
    ]
    return Section(
        NAME,
        "The grid against SPH and the DEM on the corner coast",
        [path],
        "(a-d) SPH (kernel-averaged, h = Delta) and the grid (its cells) at the end, on shared colour "
        "scales, blank where the ice covers less than half the sea; (e) the 1/2 edge of each method "
        "(grid: its concentration; SPH, DEM: the kernel coverage); (f) the symmetric mean distance "
        "between the edges over time; (g) the probe's northward velocity.",
        numbers,
    )


def _speed(result, k: int = -1):
    gx, gy, u = _grid_map(result, "u", k)
    _, _, v = _grid_map(result, "v", k)
    return gx, gy, np.hypot(u, v)
