"""SPH against the DEM on the corner coast: ice-edge distance and probe velocity over time, and
coarse-grained DEM velocity and pressure fields next to SPH's."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial import cKDTree

from .. import edges, probes
from .common import Section, draw_coast, save
from .corner_common import dem, sph

NAME = "sph_vs_dem_corner"


def cases(quick: bool):
    return [sph(quick), dem(quick)]


def edge_distance(ra, rb, ka: int, kb: int) -> float:
    """Symmetric mean distance between two ice-edge outlines, m."""
    pa = edges.outline(ra, ka).rings
    pb = edges.outline(rb, kb).rings
    if not pa or not pb:
        return float("nan")
    a, b = np.vstack(pa), np.vstack(pb)
    da, _ = cKDTree(b).query(a)
    db, _ = cKDTree(a).query(b)
    return 0.5 * (da.mean() + db.mean())


def draw(runs, out_dir, quick: bool) -> Section:
    a, b = (runs[c] for c in cases(quick))
    ra, rb = a.result, b.result
    ks = range(0, min(len(ra.t), len(rb.t)), max(1, min(len(ra.t), len(rb.t)) // 40))
    t_edge = [ra.t[k] / 86400 for k in ks]
    d_edge = [edge_distance(ra, rb, k, k) / 1e3 for k in ks]
    sa, sb = probes.series(ra), probes.series(rb)
    name = next(iter(sa))
    n = min(len(ra.t), len(rb.t))
    dvel = np.hypot(sa[name]["u"][:n] - sb[name]["u"][:n], sa[name]["v"][:n] - sb[name]["v"][:n])
    fig = plt.figure(figsize=(13, 8))
    gs = fig.add_gridspec(2, 4)
    ax = fig.add_subplot(gs[0, 0:2])
    ax.plot(t_edge, d_edge, "o-", ms=3)
    ax.set(xlabel="time (days)", ylabel="mean edge distance (km)", title="(a) ice edge: SPH against DEM")
    ax = fig.add_subplot(gs[0, 2:4])
    ax.plot(ra.t[:n] / 86400, dvel, color="C3", label="|v_SPH - v_DEM|")
    ax.plot(ra.t[:n] / 86400, np.hypot(sa[name]["u"][:n], sa[name]["v"][:n]), color="C0", lw=1, label="SPH speed")
    ax.plot(rb.t[:n] / 86400, np.hypot(sb[name]["u"][:n], sb[name]["v"][:n]), color="C1", lw=1, label="DEM speed")
    ax.set(xlabel="time (days)", ylabel="m/s", title=f"(b) probe {name}")
    ax.legend(fontsize=8)
    x0, x1, y0, y1 = ra.scene.ice.bounds()
    bounds = (x0 - 60e3, x1 + 20e3, y0 - 10e3, y1 + 150e3)
    for j, (r, label) in enumerate(((ra, "SPH"), (rb, "DEM"))):
        gx, gy, cov, fields = edges.coarse_fields(r, -1, bounds=bounds)
        speed = np.hypot(fields["u"], fields["v"])
        ax = fig.add_subplot(gs[1, j])
        m = ax.pcolormesh(gx / 1e3, gy / 1e3, speed, vmin=0, vmax=0.2, cmap="viridis", shading="auto")
        draw_coast(ax, r.scene, lw=1)
        ax.set(aspect="equal", title=f"({'cd'[j]}) {label} speed (m/s)", xlabel="x (km)")
        fig.colorbar(m, ax=ax, shrink=0.7)
        ax = fig.add_subplot(gs[1, 2 + j])
        if "p" in fields:
            m = ax.pcolormesh(gx / 1e3, gy / 1e3, fields["p"] / 1e3, vmin=0, vmax=60, cmap="magma", shading="auto")
            fig.colorbar(m, ax=ax, shrink=0.7)
        draw_coast(ax, r.scene, lw=1)
        ax.set(aspect="equal", title=f"({'ef'[j]}) {label} pressure (kPa)", xlabel="x (km)")
    path = save(fig, out_dir, NAME)
    last = np.isfinite(dvel)
    numbers = [("mean edge distance over the run (km)", f"{np.nanmean(d_edge):.1f}", "paper: 'reasonable agreement'"),
               ("edge distance at the end (km)", f"{d_edge[-1]:.1f}", ""),
               ("mean probe velocity difference (m/s)", f"{float(np.mean(dvel[last])):.4f}" if last.any() else "n/a", ""),
               ("SPH / DEM status", f"{a.summary['status']} / {b.summary['status']}", "")]
    return Section(NAME, "SPH against the DEM on the corner coast", [path],
                   "(a) the symmetric mean distance between the two ice edges (1/2 contours of the kernel "
                   "coverage, the same rule for particles and floes); (b) the velocity difference at the "
                   "probe; (c-f) the DEM coarse-grained with the SPH kernel (h = Delta) next to the SPH "
                   "fields at the end. The DEM pressure is the floes' contact stress (Love-Weber) per "
                   "area of sea, so the two pressures are comparable.", numbers)
