"""Cases and a profile plot shared by the straight-coast figures (Figs. 5-8)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .common import STRAIGHT, Reading, case, straight_profile, straight_solution

PAPER_C = (0.005, 0.01, 0.03, 0.05)
QUICK_C = (0.01, 0.05)


def c_cases(quick: bool, eta_max: float = 1e11):
    return [case(STRAIGHT, quick=quick, sph__C=c, sph__eta_max=eta_max) for c in (QUICK_C if quick else PAPER_C)]


def profile_panel(ax, run, label: str, what: str = "v", color="C0", show_analytic=True):
    """All particles' v (or P) against distance from the free edge, with the analytic line."""
    result = run.result
    dist, v, p, interior = straight_profile(result)
    sol = straight_solution(result.scene)
    if what == "v":
        ax.plot(dist / 1e3, v, ".", color=color, ms=3, label=label)
        if show_analytic:
            ax.axhline(sol.v, color="k", lw=1.2, label="Eq. 41")
        ax.set_ylabel("along-coast speed v (m/s)")
    else:
        ax.plot(dist / 1e3, p / 1e3, ".", color=color, ms=3, label=label)
        if show_analytic:
            xs = np.linspace(0, sol.width, 50)
            ax.plot(xs / 1e3, sol.dpdx * xs / 1e3, color="k", lw=1.2, label="Eq. 39")
        ax.set_ylabel("pressure P (kPa)")
    ax.set_xlabel("distance from the free edge x (km)")
    ax.legend(loc="best", fontsize=8)


def profile_row(runs, cs, what: str):
    """One panel per case of a C sweep, sharing the y axis; yields ``(ax, C, Reading)`` to label."""
    fig, axes = plt.subplots(1, len(cs), figsize=(3.2 * len(cs), 3.9), sharey=True, layout="constrained")
    rows = []
    for ax, c, color in zip(axes, cs, ("C0", "C1", "C2", "C3")):
        run = runs[c]
        C = run.result.params["C"]
        profile_panel(ax, run, f"C = {C:g}", what, color)
        if ax is not axes[0]:
            ax.set_ylabel("")
        rows.append((ax, C, Reading(run.summary)))
    return fig, rows
