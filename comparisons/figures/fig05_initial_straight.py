"""Fig. 5: the initial SPH particles of the straight coast."""

from __future__ import annotations

import matplotlib.pyplot as plt

from .common import Section, draw_coast, finish, particle_scatter
from .straight_common import c_cases

NAME = "fig05_initial_straight"


def cases(quick: bool):
    return c_cases(quick)[:1]


def draw(runs, out_dir, quick: bool) -> Section:
    run = runs[cases(quick)[0]]
    r = run.result
    scene = r.scene
    fig, ax = plt.subplots(figsize=(5.4, 5))
    particle_scatter(ax, r, 0, facecolor="#9ecae1", edgecolor="#3182bd", lw=0.6)
    draw_coast(ax, scene)
    L = scene.domain.periodic_y / 1e3
    for yy in (0, L):
        ax.axhline(yy, color="0.5", ls="--", lw=1)
    ax.set(
        xlim=(-10, 125),
        ylim=(-10, L + 10),
        xlabel="x (km)",
        ylabel="y (km)",
        title=f"{r.n} SPH particles at t = 0 (Delta = {scene.ice.spacing / 1e3:g} km)",
    )
    ax.text(1, L + 3, "free edge", fontsize=8)
    ax.text(113, L / 2, "coast", rotation=90, va="center", fontsize=8)
    ax.text(60, -7, "periodic in y (dashed)", ha="center", fontsize=8, color="0.4")
    return finish(
        fig,
        out_dir,
        NAME,
        "Fig. 5: initial SPH particles, straight coast",
        "A 16 x 16 square lattice at Delta = 7 km, free edge at x = 0, coast at x = 112 km, "
        "periodic in y with a period of 112 km; all particles at rest. Each disk has the "
        "particle's imaginary diameter Delta used by the wall force (Eq. 25).",
        [("particles", str(r.n), "256")],
    )
