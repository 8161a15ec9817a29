"""Fig. 11: SPH particles and floes after 9.5 days, side by side."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import edges
from .common import Reading, Section, draw_coast, finish, particle_scatter, set_box
from .corner_common import sph_and_dem

NAME = "fig11_corner_9_5_days"


cases = sph_and_dem


def draw(runs, out_dir, quick: bool) -> Section:
    a, b = (runs[c] for c in cases(quick))
    fig, axes = plt.subplots(1, 2, figsize=(10, 8))
    numbers = []
    for ax, run, label in zip(axes, (a, b), ("SPH", "DEM")):
        r = run.result
        speed = np.hypot(r.fields["u"][-1], r.fields["v"][-1])
        coll = particle_scatter(ax, r, -1, color_by=speed, cmap="viridis", clim=(0, 0.25), lw=0)
        for ring in edges.outline(r, -1).rings:
            ax.plot(ring[:, 0] / 1e3, ring[:, 1] / 1e3, color="C3", lw=0.8)
        draw_coast(ax, r.scene, lw=1.5)
        set_box(ax, r.scene, margin_km=60)
        s = Reading(run.summary)
        ax.set(
            xlabel="x (km)",
            ylabel="y (km)",
            title=f"({'ab'[label == 'DEM']}) {label} at {r.t[-1] / 86400:.2f} days ({s.summary['status']})",
        )
        numbers.append(
            (
                f"{label}: ice-edge area (km^2), max x, max y (km)",
                f"{s.get('edge_area_m2') / 1e6:.0f}, {s.get('edge_max_x_m') / 1e3:.1f}, {s.get('edge_max_y_m') / 1e3:.1f}",
                "paper: 'reasonable agreement' between the two",
            )
        )
    fig.colorbar(coll, ax=axes, shrink=0.6, label="speed (m/s)")
    what = (
        "Particle positions coloured by speed, with the ice edge (the 1/2 contour of the kernel coverage, red). Ice "
        "driven north-east jams in the concave corner; some escapes west along the north coast and turns north round "
        "the convex corner."
    )
    return finish(fig, out_dir, NAME, "Fig. 11: the corner coast after 9.5 days, SPH and DEM", what, numbers)
