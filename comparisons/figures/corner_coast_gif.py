"""corner_coast.gif: SPH and DEM over the 9.5 days, side by side."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from . import layout
from .common import Section, draw_coast, set_box
from .corner_common import sph_and_dem

NAME = "corner_coast_gif"
FRAMES = 40


cases = sph_and_dem


def draw(runs, out_dir, quick: bool) -> Section:
    a, b = (runs[c] for c in cases(quick))
    ra, rb = a.result, b.result
    n = min(len(ra.t), len(rb.t))
    frames = np.unique(np.linspace(0, n - 1, min(FRAMES, n)).astype(int))
    fig, axes = plt.subplots(1, 2, figsize=(8, 6), dpi=70)
    arts = []
    for ax, r, label in zip(axes, (ra, rb), ("SPH", "DEM")):
        draw_coast(ax, r.scene, lw=1.2)
        set_box(ax, r.scene, margin_km=60)
        ax.set_aspect("equal")
        size = 4 if "r" not in r.fields else 4 * (r.fields["r"][0] / np.mean(r.fields["r"][0])) ** 2
        sc = ax.scatter(
            r.fields["x"][0] / 1e3,
            r.fields["y"][0] / 1e3,
            s=size,
            c=np.zeros(r.n),
            vmin=0,
            vmax=0.25,
            cmap="viridis",
            lw=0,
        )
        ax.set(title=label, xlabel="x (km)")
        arts.append(sc)
    title = fig.suptitle("")

    def update(k):
        for sc, r in zip(arts, (ra, rb)):
            sc.set_offsets(np.column_stack([r.fields["x"][k], r.fields["y"][k]]) / 1e3)
            sc.set_array(np.hypot(r.fields["u"][k], r.fields["v"][k]))
        title.set_text(f"t = {ra.t[k] / 86400:.2f} days (colour: speed, 0-0.25 m/s)")
        return arts

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    path = out_dir / "corner_coast.gif"
    anim.save(path, writer=PillowWriter(fps=6))
    layout.record(fig, path)  # the last frame
    plt.close(fig)
    return Section(
        NAME,
        "corner_coast.gif: SPH and DEM over the run",
        [path],
        f"{len(frames)} frames from t = 0 to {ra.t[n - 1] / 86400:.2f} days; colour is speed.",
    )
