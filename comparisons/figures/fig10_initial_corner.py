"""Fig. 10: the initial particles of the corner coast, (a) SPH and (b) discrete floes."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection

from .common import Section, draw_coast, finish, particle_scatter, set_box
from .corner_common import sph_and_dem

NAME = "fig10_initial_corner"


cases = sph_and_dem


def draw(runs, out_dir, quick: bool) -> Section:
    a, b = (runs[c] for c in cases(quick))
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 7.5))
    particle_scatter(axes[0], a.result, 0, facecolor="#9ecae1", edgecolor="#3182bd", lw=0.4)
    particle_scatter(axes[1], b.result, 0, facecolor="#fdd0a2", edgecolor="#e6550d", lw=0.4)
    # The DEM's own coast particles, from its package: imported when drawn, as a run imports it.
    from dem.floes import coast_particles

    cx, cy, cr = coast_particles(
        b.result.scene, b.result.params["coast_particle_diameter"], b.result.params["coast_particle_spacing"]
    )
    for ax in axes:
        draw_coast(ax, a.result.scene, lw=1.5)
        set_box(ax, a.result.scene)
        ax.set(xlabel="x (km)", ylabel="y (km)")
        for p in a.result.scene.probes:
            ax.plot(p.x / 1e3, p.y / 1e3, "k*", ms=9)
    d = 2 * cr / 1e3
    axes[1].add_collection(
        EllipseCollection(
            d,
            d,
            np.zeros_like(d),
            units="xy",
            offsets=np.column_stack([cx, cy]) / 1e3,
            offset_transform=axes[1].transData,
            facecolor="k",
        )
    )
    axes[0].set_title(f"(a) SPH: {a.result.n} particles, Delta = {a.result.scene.ice.spacing / 1e3:g} km")
    axes[1].set_title(
        f"(b) discrete floes: {b.result.n}, diameters "
        f"{b.result.scene.ice.floe_diameter[0] / 1e3:g}-{b.result.scene.ice.floe_diameter[1] / 1e3:g} km"
    )
    return finish(
        fig,
        out_dir,
        NAME,
        "Fig. 10: initial particles, corner coast",
        "Our reconstruction of the paper's corner (docs/physics.md; the figure itself is not in "
        "the text): a 20 x 42 lattice at Delta = 7.1 km against an east coast, a north coast and a "
        "convex corner where the coast turns north again, both corners rounded with radius Delta. "
        "The star is the probe at (140, 220) km. In (b) black disks are the fixed particles of the coast.",
        [
            ("SPH particles", str(a.result.n), "834"),
            ("floes", str(b.result.n), "824"),
            ("fixed coast particles", str(len(cx)), "not given"),
        ],
    )
