"""Probe time series: u, v and P at fixed points, as kernel-weighted averages of particles.

At a probe q the weight of particle j is ``A_j W(|r_j - q|, h)`` with the Gaussian of Eq. 14,
``W = exp(-d^2/h^2) / (pi h^2)``, h the scene's particle spacing Delta and ``A_j`` the area of
sea the particle stands for (Delta^2 for an SPH particle, ``pi r^2 / concentration`` for a
floe). The sum of the weights is the ice coverage at q: about 1 inside the ice, 1/2 at its
edge. Values are Shepard-normalised averages, ``sum(w f) / sum(w)``, and NaN while the
coverage is below 1/2 (no ice at the probe). The same rule serves SPH and floes, so their
series can be compared point for point.

A grid run (``params["lattice"]``) has its fields on fixed cells: its probe values are the
bilinear interpolation of the cell-centre fields between the four centres around the probe,
over those of them that are sea (the weights of land cells dropped and the rest renormalised,
so a probe between the last sea cell and the coast takes the sea cells' values), and the
coverage is the interpolated concentration ``rho / rho_0``, NaN-ruled the same way.
"""

from __future__ import annotations

import numpy as np

from .results import is_grid

CUTOFF = 3.0  # kernel radii; exp(-9) = 1.2e-4 of the peak is left out


def particle_masses(result) -> np.ndarray:
    """Real mass of each particle (SPH) or floe, kg: ``rho_ice c h_ice A`` with A the sea area
    the particle stands for and c the concentration the method represents (the scene's for SPH,
    the achieved packing for floes, so that ``c A = pi r^2``); used by ``metrics.energy`` and ``gates``."""
    scene = result.scene
    floes = "r" in result.fields
    c = float(result.diagnostics.get("concentration", scene.ice.concentration)) if floes else scene.ice.concentration
    return scene.physics.rho * c * scene.physics.h_ice * np.asarray(result.area, dtype=float)


def gaussian_weights(
    x: np.ndarray,
    y: np.ndarray,
    area: np.ndarray,
    qx: float,
    qy: float,
    h: float,
    period_y: float | None = None,
) -> np.ndarray:
    dx = x - qx
    dy = y - qy
    if period_y:
        dy = dy - period_y * np.round(dy / period_y)
    r2 = (dx * dx + dy * dy) / (h * h)
    w = np.where(r2 < CUTOFF * CUTOFF, np.exp(-r2), 0.0) * area / (np.pi * h * h)
    return w


def bilinear_weights(result, qx: float, qy: float):
    """Indices (into the cells of a grid run) and bilinear weights of the sea cells around (qx, qy)."""
    lat = result.params["lattice"]
    dx, ny = lat["dx"], lat["ny"]
    x, y = result.fields["x"][0], result.fields["y"][0]
    index = {
        (int(i), int(j)): n
        for n, (i, j) in enumerate(
            zip(
                np.rint((x - lat["x0"]) / dx - 0.5).astype(int),
                np.rint((y - lat["y0"]) / dx - 0.5).astype(int),
            )
        )
    }
    fx = (qx - lat["x0"]) / dx - 0.5
    fy = (qy - lat["y0"]) / dx - 0.5
    if lat.get("periodic"):
        fy = np.mod(fy, ny)
    i0, j0 = int(np.floor(fx)), int(np.floor(fy))
    ax, ay = fx - i0, fy - j0
    cells, weights = [], []
    for di, wx in ((0, 1 - ax), (1, ax)):
        for dj, wy in ((0, 1 - ay), (1, ay)):
            j = (j0 + dj) % ny if lat.get("periodic") else j0 + dj
            n = index.get((i0 + di, j))
            if n is not None and wx * wy > 0:
                cells.append(n)
                weights.append(wx * wy)
    w = np.asarray(weights)
    return np.asarray(cells, dtype=int), (w / w.sum() if w.size else w)


def _grid_series(result) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    rho_0 = result.params["rho_0"]
    for probe in result.scene.probes:
        cells, w = bilinear_weights(result, probe.x, probe.y)
        cols = {k: np.full(len(result.t), np.nan) for k in ("u", "v", "p", "coverage")}
        if cells.size:
            cols["coverage"] = result.fields["rho"][:, cells] @ w / rho_0
            ice = cols["coverage"] >= 0.5
            for k in ("u", "v", "p"):
                cols[k] = np.where(ice, result.fields[k][:, cells] @ w, np.nan)
        out[probe.name] = {"t": np.asarray(result.t, dtype=float), **cols}
    return out


def series(result) -> dict[str, dict[str, np.ndarray]]:
    """For each probe name: arrays ``t, u, v, p, coverage`` over the output times."""
    if is_grid(result):
        return _grid_series(result)
    scene = result.scene
    h = scene.ice.spacing
    out = {}
    for probe in scene.probes:
        cols = {k: np.full(len(result.t), np.nan) for k in ("u", "v", "p", "coverage")}
        for k in range(len(result.t)):
            w = gaussian_weights(
                result.fields["x"][k],
                result.fields["y"][k],
                result.area,
                probe.x,
                probe.y,
                h,
                scene.domain.periodic_y,
            )
            total = w.sum()
            cols["coverage"][k] = total
            if total < 0.5:
                continue
            cols["u"][k] = np.dot(w, result.fields["u"][k]) / total
            cols["v"][k] = np.dot(w, result.fields["v"][k]) / total
            if "p" in result.fields:
                cols["p"][k] = np.dot(w, result.fields["p"][k]) / total
        out[probe.name] = {"t": np.asarray(result.t, dtype=float), **cols}
    return out
