"""The closed-form straight-coast profiles: Eq. 41's speed and Eq. 39's pressure across the strip."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

import scenes

from .common import Section, finish, straight_solution

NAME = "analytic_profiles"


def cases(quick: bool):
    return []


def draw(runs, out_dir, quick: bool) -> Section:
    scene = scenes.load("straight_coast")
    sol = straight_solution(scene)
    x = np.linspace(0, sol.width, 200)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    a1.plot(x / 1e3, np.full_like(x, sol.v), color="k")
    a1.set(
        xlabel="distance from the free edge x (km)",
        ylabel="along-coast speed v (m/s)",
        title="Eq. 41",
        ylim=(0, 1.5 * sol.v),
    )
    a2.plot(x / 1e3, sol.pressure(x) / 1e3, color="k")
    a2.set(xlabel="distance from the free edge x (km)", ylabel="pressure P (kPa)", title="Eq. 39")
    fig.suptitle(
        f"Straight coast, V_a = {scene.wind.speed} m/s towards {scene.wind.zeta_deg} deg: "
        f"v = {sol.v:.4f} m/s, P at the coast = {sol.p_wall / 1e3:.2f} kPa"
    )
    return finish(
        fig,
        out_dir,
        NAME,
        "Analytic straight-coast solution (Eqs. 39, 41)",
        "Steady, fully developed flow with the stress on the yield envelope everywhere: a constant "
        "along-coast speed (Eq. 41) and a pressure rising linearly from the free edge (Eq. 39).",
        [
            ("v (m/s)", f"{sol.v:.5f}", "Eq. 41"),
            ("dP/dx (Pa/m)", f"{sol.dpdx:.5f}", "Eq. 39"),
            ("P at the coast (kPa)", f"{sol.p_wall / 1e3:.3f}", "Eq. 39 at 112 km"),
        ],
    )
