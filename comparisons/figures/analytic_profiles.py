"""The closed-form straight-coast profiles: Eq. 41's speed and Eq. 39's pressure across the strip."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import analytic
import scenes

from .. import metrics


def draw(out_dir: Path, quick: bool = False) -> list[Path]:
    scene = scenes.load("straight_coast")
    width = metrics._initial_width(scene)
    sol = analytic.solve(scene.physics, scene.wind, width, scene.ice.concentration)
    x = np.linspace(0, width, 200)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    a1.plot(x / 1e3, np.full_like(x, sol.v), color="k")
    a1.set(xlabel="distance from the free edge x (km)", ylabel="along-coast speed v (m/s)",
           title="Eq. 41", ylim=(0, 1.5 * sol.v))
    a2.plot(x / 1e3, sol.pressure(x) / 1e3, color="k")
    a2.set(xlabel="distance from the free edge x (km)", ylabel="pressure P (kPa)", title="Eq. 39")
    fig.suptitle(f"Straight coast, V_a = {scene.wind.speed} m/s at {scene.wind.zeta_deg} deg: "
                 f"v = {sol.v:.4f} m/s, P_wall = {sol.p_wall / 1e3:.2f} kPa")
    path = out_dir / "analytic_profiles.png"
    fig.savefig(path)
    plt.close(fig)
    return [path]
