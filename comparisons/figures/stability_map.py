"""Stability map of the straight coast: C by eta_max, each cell stable or unstable, coloured by
the velocity dispersion, with the CFL and Eq. 34 limits drawn; (a) the paper's explicit scheme,
(b) the implicit stress (``sph.stress = "implicit"``)."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.patches import Rectangle

import analytic

from .common import STRAIGHT, Reading, Section, case, finish

NAME = "stability_map"
C_FULL = (0.005, 0.01, 0.03, 0.05, 0.1, 0.3, 0.5, 0.7, 1.0, 2.0)
ETA_FULL = (5e9, 1e11, 1e12)
C_QUICK = (0.05, 0.3, 2.0)
ETA_QUICK = (5e9, 1e11)
#: the implicit stress's Courant numbers (sph.C is at most 10)
C_IMPLICIT = (0.3, 1.0, 2.0, 4.0, 10.0)
C_IMPLICIT_QUICK = (1.0, 10.0)
FAIL_DISPERSION = 0.10


def grid(quick: bool, stress: str = "explicit"):
    if stress == "implicit":
        return (C_IMPLICIT_QUICK, ETA_QUICK) if quick else (C_IMPLICIT, ETA_FULL)
    return (C_QUICK, ETA_QUICK) if quick else (C_FULL, ETA_FULL)


def _case(quick, c, e, stress):
    extra = {"sph__stress": "implicit"} if stress == "implicit" else {}
    return case(STRAIGHT, quick=quick, sph__C=c, sph__eta_max=e, **extra)


def cases(quick: bool):
    out = []
    for stress in ("explicit", "implicit"):
        cs, etas = grid(quick, stress)
        out += [_case(quick, c, e, stress) for e in etas for c in cs]
    return out


def _edges(values):
    v = np.log10(values)
    mid = (v[1:] + v[:-1]) / 2
    return 10 ** np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _panel(fig, ax, runs, quick: bool, stress: str):
    """One scheme's map on ``ax``; returns its numbers for REPORT.md."""
    cs, etas = grid(quick, stress)
    disp = np.full((len(etas), len(cs)), np.nan)
    unstable = np.zeros_like(disp, dtype=bool)
    dt_per_C = []
    for i, e in enumerate(etas):
        for j, c in enumerate(cs):
            s = Reading(runs.summary(_case(quick, c, e, stress)))
            unstable[i, j] = not s.ok
            disp[i, j] = s.get("v_dispersion")
            if s.ok and s.get("dt_s") == s.get("dt_s"):
                dt_per_C.append(s.get("dt_s") / c)
    xe, ye = _edges(np.array(cs)), _edges(np.array(etas))
    shown = np.where(unstable, np.nan, np.clip(disp, 1e-5, None))
    mesh = ax.pcolormesh(xe, ye, shown, norm=LogNorm(vmin=1e-4, vmax=0.3), cmap="viridis", shading="flat")
    fig.colorbar(mesh, ax=ax, label="velocity dispersion (column std / v_analytic)")
    for i in range(len(etas)):
        for j in range(len(cs)):
            centre = (math.sqrt(xe[j] * xe[j + 1]), math.sqrt(ye[i] * ye[i + 1]))  # on the log axes
            if unstable[i, j]:
                cell = ((xe[j], ye[i]), xe[j + 1] - xe[j], ye[i + 1] - ye[i])
                ax.add_patch(Rectangle(*cell, facecolor="0.85", edgecolor="C3", hatch="xx", lw=0))
                box = {"boxstyle": "square,pad=0.15", "fc": "0.85", "ec": "none"}  # legible over the hatch
                ax.text(*centre, "unstable", ha="center", va="center", fontsize=7, color="C3", rotation=90, zorder=5,
                        bbox=box)  # fmt: skip
            elif disp[i, j] > FAIL_DISPERSION:
                ax.text(*centre, ">10%", ha="center", va="center", fontsize=7, color="w")
    k = float(np.median(dt_per_C)) if dt_per_C else 220.0
    eta_line = np.geomspace(ye[0], ye[-1], 50)
    scene = runs[_case(quick, cs[0], etas[0], stress)].result.scene
    rho, d = scene.rho_pack, scene.ice.spacing
    ax.plot(
        [analytic.viscous_step_eq34(e, rho, d) / k for e in eta_line],
        eta_line,
        "w--",
        lw=1.5,
        label="Eq. 34: dt = Delta^2 rho / eta",
    )
    ax.plot(
        [
            analytic.viscous_step(e, rho, d, scene.physics.C_w, scene.physics.beta, scene.physics.h_ice) / k
            for e in eta_line
        ],
        eta_line,
        "w:",
        lw=1.5,
        label="Eq. 33, worst wave",
    )
    ax.axvline(1.0, color="C1", lw=1.5, label="CFL, Eq. 29 with C = 1")
    title = "(a) explicit (the paper's scheme)" if stress == "explicit" else "(b) implicit stress"
    ax.set(
        xscale="log",
        yscale="log",
        xlim=(min(xe[0], 0.8), xe[-1]),
        ylim=(ye[0], ye[-1]),
        xlabel=f"C (dt ~ {k:.0f} C s)",
        ylabel="eta_max (kg m^-1 s^-1)",
        title=title,
    )
    ax.legend(loc="lower left", fontsize=7, framealpha=0.7, frameon=True)
    numbers = []
    for i, e in enumerate(etas):
        failing = [c for j, c in enumerate(cs) if unstable[i, j] or disp[i, j] > FAIL_DISPERSION]
        first = min(failing) if failing else None
        worst_ok = max((c for j, c in enumerate(cs) if not unstable[i, j]), default=None)
        numbers.append(
            (
                f"{stress}, eta_max = {e:g}: smallest failing C (unstable or dispersion > 10 %)",
                f"{first:g}" if first else "none",
                f"Eq. 34 gives C ~ {analytic.viscous_step_eq34(e, rho, d) / k:.3g}",
            )
        )
        numbers.append(
            (
                f"{stress}, eta_max = {e:g}: largest stable C, its dispersion",
                f"{worst_ok:g}, {100 * disp[i, cs.index(worst_ok)]:.2f} %" if worst_ok else "none",
                "paper: converged only for C <= 0.01 (1e11)"
                if stress == "explicit"
                else f"sph.C is at most {max(C_IMPLICIT):g}",
            )
        )
    return numbers


def draw(runs, out_dir, quick: bool) -> Section:
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.6), layout="constrained")
    numbers = _panel(fig, axes[0], runs, quick, "explicit") + _panel(fig, axes[1], runs, quick, "implicit")
    fig.suptitle("Straight coast, 20 h: where the SPH solver fails")
    return finish(
        fig,
        out_dir,
        NAME,
        "Stability map: C by eta_max",
        "Each cell is one 20 h straight-coast run. Unstable cells stopped themselves (a speed "
        "above sph.max_speed, the density reaching rho_max, a particle through the coast, a solve "
        "that did not converge, or NaN), with step, time and reason in their summary. The dashed "
        "line is the paper's viscous limit (Eq. 34), the dotted its forward-Euler form at the worst "
        "wave number (Eq. 33), the orange line the CFL limit. (a) The viscous lines do not bound the "
        "stable region of the explicit scheme: the Mohr-Coulomb rheology caps the stress, so the "
        "eta_max regime is rare and bounded. (b) The implicit stress takes the pressure, the stress "
        "and the walls at the end of the step: neither Eq. 34 nor the CFL limit binds it.",
        numbers,
    )
