"""SPH against the DEM on the corner coast: ice-edge distance and probe velocity over time, and
coarse-grained DEM velocity and pressure fields next to SPH's."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import edges, probes
from .common import Section, colour_top, draw_coast, map_axes, save
from .corner_common import sph_and_dem

NAME = "sph_vs_dem_corner"


cases = sph_and_dem


def _ice_box(ra, rb, margin: float) -> tuple[float, float, float, float]:
    """The box holding the ice of both runs at their last output, plus ``margin``, m."""
    xs = np.concatenate([r.fields["x"][-1] for r in (ra, rb)])
    ys = np.concatenate([r.fields["y"][-1] for r in (ra, rb)])
    ok = np.isfinite(xs) & np.isfinite(ys)
    return (
        float(xs[ok].min()) - margin,
        float(xs[ok].max()) + margin,
        float(ys[ok].min()) - margin,
        float(ys[ok].max()) + margin,
    )


def draw(runs, out_dir, quick: bool) -> Section:
    a, b = (runs[c] for c in cases(quick))
    ra, rb = a.result, b.result
    ks = range(0, min(len(ra.t), len(rb.t)), max(1, min(len(ra.t), len(rb.t)) // 40))
    t_edge = [ra.t[k] / 86400 for k in ks]
    d_edge = [edges.edge_distance(ra, rb, k, k) / 1e3 for k in ks]
    sa, sb = probes.series(ra), probes.series(rb)
    name = next(iter(sa))
    n = min(len(ra.t), len(rb.t))
    dvel = np.hypot(sa[name]["u"][:n] - sb[name]["u"][:n], sa[name]["v"][:n] - sb[name]["v"][:n])
    fig = plt.figure(figsize=(13, 9))
    gs = fig.add_gridspec(2, 4, height_ratios=(1, 2.1))
    ax = fig.add_subplot(gs[0, 0:2])
    ax.plot(t_edge, d_edge, "o-", ms=3)
    ax.set(xlabel="time (days)", ylabel="mean edge distance (km)", title="(a) ice edge: SPH against DEM")
    ax = fig.add_subplot(gs[0, 2:4])
    ax.plot(ra.t[:n] / 86400, dvel, color="C3", label="|v_SPH - v_DEM|")
    ax.plot(ra.t[:n] / 86400, np.hypot(sa[name]["u"][:n], sa[name]["v"][:n]), color="C0", lw=1, label="SPH speed")
    ax.plot(rb.t[:n] / 86400, np.hypot(sb[name]["u"][:n], sb[name]["v"][:n]), color="C1", lw=1, label="DEM speed")
    ax.set(xlabel="time (days)", ylabel="speed at the probe (m/s)", title=f"(b) probe {name}")
    ax.legend(fontsize=8)
    # The field panels show where the ice is at the end (both methods), not the whole coast, and
    # each pair of compared panels shares one colour scale, set by the values both hold.
    bounds = _ice_box(ra, rb, margin=15e3)
    grids = []
    for r in (ra, rb):
        gx, gy, _, fields = edges.coarse_fields(r, -1, bounds=bounds)
        grids.append((gx, gy, np.hypot(fields["u"], fields["v"]), fields.get("p")))
    v_max = colour_top([g[2] for g in grids])
    p_max = colour_top([g[3] / 1e3 for g in grids if g[3] is not None])
    panels = {}
    for j, (r, label) in enumerate(((ra, "SPH"), (rb, "DEM"))):
        gx, gy, speed, p = grids[j]
        ax = panels[("v", j)] = fig.add_subplot(gs[1, j])
        m_v = ax.pcolormesh(gx / 1e3, gy / 1e3, speed, vmin=0, vmax=v_max, cmap="viridis", shading="auto")
        ax.set_title(f"({'cd'[j]}) {label} speed")
        ax = panels[("p", j)] = fig.add_subplot(gs[1, 2 + j])
        m_p = None
        if p is not None:
            m_p = ax.pcolormesh(gx / 1e3, gy / 1e3, p / 1e3, vmin=0, vmax=p_max, cmap="magma", shading="auto")
        ax.set_title(f"({'ef'[j]}) {label} pressure")
        for key in ("v", "p"):
            ax = panels[(key, j)]
            draw_coast(ax, r.scene, lw=1)
            map_axes(ax, bounds)
            if j == 0 and key == "v":
                ax.set_ylabel("y (km)")
    fig.colorbar(m_v, ax=[panels[("v", 0)], panels[("v", 1)]], shrink=0.8, label="speed (m/s)")
    if m_p is not None:
        fig.colorbar(m_p, ax=[panels[("p", 0)], panels[("p", 1)]], shrink=0.8, label="pressure (kPa)")
    path = save(fig, out_dir, NAME)
    last = np.isfinite(dvel)
    numbers = [
        ("mean edge distance over the run (km)", f"{np.nanmean(d_edge):.1f}", "paper: 'reasonable agreement'"),
        ("edge distance at the end (km)", f"{d_edge[-1]:.1f}", ""),
        ("mean probe velocity difference (m/s)", f"{float(np.mean(dvel[last])):.4f}" if last.any() else "n/a", ""),
        ("SPH / DEM status", f"{a.summary['status']} / {b.summary['status']}", ""),
        (
            "DEM stiffness K1 (N/m); largest overlap / smaller radius",
            f"{rb.params['K1']:.3g} ({rb.params.get('K1_mode', 'fixed')}); "
            f"{b.summary.get('max_overlap_ratio', float('nan')):.3f}",
            'dem.K1 = "auto": converged (dem_stiffness_convergence); the paper\'s 2.5e5 overlaps 0.41',
        ),
    ]
    return Section(
        NAME,
        "SPH against the DEM on the corner coast",
        [path],
        "(a) the symmetric mean distance between the two ice edges (1/2 contours of the kernel "
        "coverage, the same rule for particles and floes); (b) the velocity difference at the "
        "probe; (c-f) the DEM coarse-grained with the SPH kernel (h = Delta) next to the SPH "
        "fields at the end, zoomed to the ice, each pair on one colour scale (0 to the 99th "
        "percentile of both). The DEM pressure is the floes' contact stress (Love-Weber) per "
        "area of sea, so the two pressures are comparable.",
        numbers,
    )
