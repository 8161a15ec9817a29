"""Sharp against rounded corners: speed and pressure fluctuations near each corner."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .common import Reading, Section, draw_coast, particle_scatter, save
from .corner_common import sph

NAME = "corners_sharp_vs_rounded"


def cases(quick: bool):
    return [sph(quick, corners="rounded"), sph(quick, corners="sharp")]


def draw(runs, out_dir, quick: bool) -> Section:
    rounded, sharp = (runs[c] for c in cases(quick))
    fig = plt.figure(figsize=(12, 4.4))
    gs = fig.add_gridspec(1, 4)
    ax_s = fig.add_subplot(gs[0, 0])
    ax_p = fig.add_subplot(gs[0, 1])
    labels = ["concave corner (142, 298.2) km", "convex corner (0, 298.2) km"]
    numbers = []
    width = 0.38
    for k, (run, name, color) in enumerate(((rounded, "rounded", "C0"), (sharp, "sharp", "C3"))):
        stats = run.summary.get("corners") or []
        sd = [c.get("speed_std", np.nan) for c in stats]
        pd_ = [c.get("p_std", np.nan) / 1e3 for c in stats]
        xs = np.arange(len(stats)) + (k - 0.5) * width
        ax_s.bar(xs, sd, width, color=color, label=name)
        ax_p.bar(xs, pd_, width, color=color, label=name)
        for c, lab in zip(stats, labels):
            numbers.append(
                (
                    f"{name}, {lab}: std of speed (m/s), of pressure (kPa), samples",
                    f"{c.get('speed_std', float('nan')):.4f}, {c.get('p_std', float('nan')) / 1e3:.2f}, {c['n_samples']}",
                    "paper: sharp corners give large fluctuations",
                )
            )
    for ax, lab in ((ax_s, "std of speed (m/s)"), (ax_p, "std of pressure (kPa)")):
        ax.set_xticks(range(2), ["concave", "convex"])
        ax.set_ylabel(lab)
        ax.legend(fontsize=8)
    ax_s.set_title("within 2 Delta of each corner, last day", fontsize=9)
    # The two pressure panels are compared, so they share one colour scale.
    top = max(np.nanpercentile(run.result.fields["p"][-1] / 1e3, 99) for run in (rounded, sharp))
    maps = []
    for j, (run, name) in enumerate(((rounded, "rounded"), (sharp, "sharp"))):
        ax = fig.add_subplot(gs[0, 2 + j])
        r = run.result
        p = r.fields["p"][-1] / 1e3
        coll = particle_scatter(ax, r, -1, color_by=p, cmap="magma", clim=(0, top), lw=0)
        draw_coast(ax, r.scene, lw=1.5)
        ax.set(xlim=(100, 150), ylim=(255, 305), xlabel="x (km)", title=f"{name}: P at the end")
        if j == 0:
            ax.set_ylabel("y (km)")
        maps.append((ax, coll))
    fig.colorbar(maps[0][1], ax=[a for a, _ in maps], shrink=0.7, label="pressure P (kPa)")
    path = save(fig, out_dir, NAME)
    a, b = Reading(rounded.summary), Reading(sharp.summary)
    numbers.append(("status rounded / sharp", f"{a.summary['status']} / {b.summary['status']}", ""))
    return Section(
        NAME,
        "Sharp against rounded corners (SPH, C = 0.1)",
        [path],
        "The paper rounds both corners with radius Delta because joining the walls directly "
        "'gives large velocity and pressure fluctuations'. Pooled over the particles within 2 Delta "
        "of each corner and over the last day, the standard deviations of speed and pressure "
        "measure those fluctuations for both geometries; the right panels show the pressure near "
        "the concave corner at the end.",
        numbers,
    )
