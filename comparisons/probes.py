"""Probe time series: u, v and P at fixed points, as kernel-weighted averages of particles.

At a probe q the weight of particle j is ``A_j W(|r_j - q|, h)`` with the Gaussian of Eq. 14,
``W = exp(-d^2/h^2) / (pi h^2)``, h the scene's particle spacing Delta and ``A_j`` the area of
sea the particle stands for (Delta^2 for an SPH particle, ``pi r^2 / concentration`` for a
floe). The sum of the weights is the ice coverage at q: about 1 inside the ice, 1/2 at its
edge. Values are Shepard-normalised averages, ``sum(w f) / sum(w)``, and NaN while the
coverage is below 1/2 (no ice at the probe). The same rule serves SPH and floes, so their
series can be compared point for point.
"""

from __future__ import annotations

import numpy as np

CUTOFF = 3.0  # kernel radii; exp(-9) = 1.2e-4 of the peak is left out


def gaussian_weights(x: np.ndarray, y: np.ndarray, area: np.ndarray, qx: float, qy: float,
                     h: float, period_y: float | None = None) -> np.ndarray:
    dx = x - qx
    dy = y - qy
    if period_y:
        dy = dy - period_y * np.round(dy / period_y)
    r2 = (dx * dx + dy * dy) / (h * h)
    w = np.where(r2 < CUTOFF * CUTOFF, np.exp(-r2), 0.0) * area / (np.pi * h * h)
    return w


def series(result) -> dict[str, dict[str, np.ndarray]]:
    """For each probe name: arrays ``t, u, v, p, coverage`` over the output times."""
    scene = result.scene
    h = scene.ice.spacing
    out = {}
    for probe in scene.probes:
        cols = {k: np.full(len(result.t), np.nan) for k in ("u", "v", "p", "coverage")}
        for k in range(len(result.t)):
            w = gaussian_weights(result.fields["x"][k], result.fields["y"][k], result.area,
                                 probe.x, probe.y, h, scene.domain.periodic_y)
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
