"""How sharp each method keeps the ice edge of the corner coast: the distance between the 0.1
and 0.9 contours of concentration (the grid's own field) or of the kernel coverage (SPH
particles, DEM floes) against time, for the grid with both advection schemes at two cell sizes.
The paper's claim (Section 7): on a fixed grid "because of problems of artificial diffusion at
the edge, it is not possible to obtain a sharp definition of the edge location"."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .. import edges
from ..results import is_grid
from .common import Section, draw_coast, finish
from .corner_common import GRID_DX_FACTORS, grid, sph_and_dem

NAME = "edge_sharpness"
SCHEMES = ("upwind", "mc")


def grid_cases(quick: bool):
    return [grid(quick, s, f) for f in GRID_DX_FACTORS for s in SCHEMES]


def cases(quick: bool):
    return sph_and_dem(quick) + grid_cases(quick)


def width_series(result, every_s: float = 21600.0):
    """Times (days) and edge widths (km) every ``every_s`` seconds of output."""
    ks = [k for k in range(len(result.t)) if abs(result.t[k] / every_s - round(result.t[k] / every_s)) < 1e-9]
    return (np.array([result.t[k] / 86400 for k in ks]), np.array([edges.edge_width(result, k) / 1e3 for k in ks]))


def _label(run) -> str:
    r = run.result
    if is_grid(r):
        return f"grid {r.params['advection']}, dx = {r.params['dx'] / 1e3:g} km"
    return {"sph": "SPH (kernel coverage, h = Delta)", "dem": "DEM (kernel coverage of floes)"}[r.method]


def draw(runs, out_dir, quick: bool) -> Section:
    fig = plt.figure(figsize=(13, 5.2), layout="constrained")
    gs = fig.add_gridspec(1, 3, width_ratios=(1.6, 1, 1))
    ax = fig.add_subplot(gs[0, 0])
    styles = {"sph": ("k", "-"), "dem": ("0.5", "-")}
    numbers = []
    for c in cases(quick):
        run = runs[c]
        r = run.result
        t, w = width_series(r)
        if is_grid(r):
            color = "C0" if r.params["advection"] == "mc" else "C3"
            ls = "-" if r.params["dx"] == min(runs[g].result.params["dx"] for g in grid_cases(quick)) else "--"
        else:
            color, ls = styles[r.method]
        ax.plot(t, w, color=color, ls=ls, marker="o", ms=2.5, label=_label(run))
        finite = np.isfinite(w)
        numbers.append(
            (
                f"{_label(run)}: edge width at the end, mean over the run (km)",
                f"{w[finite][-1]:.1f}, {np.mean(w[finite]):.1f}" if finite.any() else "n/a",
                "paper: a fixed grid cannot keep the edge sharp",
            )
        )
    ax.set(xlabel="time (days)", ylabel="edge width: 0.1 to 0.9 contour (km)", title="(a) edge width against time")
    ax.legend(fontsize=7, loc="upper left")
    fine = [
        g
        for g in grid_cases(quick)
        if runs[g].result.params["dx"] == min(runs[h].result.params["dx"] for h in grid_cases(quick))
    ]
    for j, c in enumerate(fine[:2]):
        r = runs[c].result
        gx, gy, conc = edges.grid_concentration(r, -1)
        axm = fig.add_subplot(gs[0, 1 + j])
        m = axm.pcolormesh(gx / 1e3, gy / 1e3, conc, vmin=0, vmax=1.1, cmap="Blues", shading="nearest")
        axm.contour(gx / 1e3, gy / 1e3, conc, levels=(0.1, 0.5, 0.9), colors=("C1", "C3", "k"), linewidths=0.8)
        draw_coast(axm, r.scene, lw=1)
        x0, x1, y0, y1 = r.scene.ice.bounds()
        axm.set(
            xlim=(x0 / 1e3 - 80, x1 / 1e3 + 20),
            ylim=(y0 / 1e3 - 20, y1 / 1e3 + 170),
            aspect="equal",
            xlabel="x (km)",
            ylabel="y (km)" if j == 0 else None,
            title=f"({'bc'[j]}) {r.params['advection']}, {r.t[-1] / 86400:.1f} d: 0.1/0.5/0.9",
        )
        if j == 1:
            fig.colorbar(m, ax=axm, shrink=0.7, label="concentration rho / rho_0")
    title = "Edge sharpness: the grid's artificial diffusion against SPH and the DEM"
    what = (
        "(a) The mean distance between the 0.1 and 0.9 contours of each method's ice field, away "
        "from the coast (points within 2 Delta of it left out): the grid's own concentration "
        "rho / rho_0 (first-order upwind red, flux-limited MC blue; solid at dx = Delta, dashed at "
        "2 Delta), and the Gaussian kernel coverage (h = Delta) of the SPH particles and the floes, "
        "which has a width of 1.8 h = 12.9 km even for a perfectly sharp edge. (b, c) The grid's "
        "concentration at the end with its 0.1, 0.5 and 0.9 contours."
    )
    return finish(fig, out_dir, NAME, title, what, numbers)
