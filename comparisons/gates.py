"""Ice flux through gates: area and mass per second across a line segment, at every output.

A gate (``[[gates]]``, :class:`scenes.Gate`) runs from a to b; its normal n is a -> b
turned left, so ice crossing towards the left of a -> b counts positive. At every output the
fluxes are line integrals along the gate,

    mass flux  F_m = int_a^b M(q) v(q).n dl    (kg s^-1),
    area flux  F_a = int_a^b c(q) v(q).n dl    (m^2 s^-1: ice-covered area per second),

with M the areal mass density of the ice (kg m^-2) and c its concentration (ice area per sea
area). Every method here carries one ice thickness h_ice (compression raises the concentration,
there is no ridged thickness), so ``M = rho_ice h_ice c`` and ``F_a = F_m / (rho_ice h_ice)``.

How each method's field gives M v.n at a point q of the gate (the rules of
:mod:`comparisons.probes`):

* particles (SPH, floes): the coverage times the Shepard average of v.n, i.e. the kernel sum
  ``sum_j m_j / A_j * (v_j.n) * A_j W(|r_j - q|, h)`` (Gaussian of Eq. 14, h the scene's
  Delta), with ``m_j`` the real mass of the particle: ``rho_0 h_ice Delta^2`` for an SPH
  particle (rho_0 = rho_ice c, the scene's concentration), ``rho_ice h_ice pi r^2`` for a floe.
  The NaN rule of the probes (coverage below 1/2) is not applied: a thin edge carries little
  flux, not none. The Gaussian's integral across any straight line is 1, so the time integral
  of F_m equals the change of the smoothed mass on the positive side, ``sum_j m_j Phi(s_j)``
  (``Phi`` the normal distribution of the kernel's marginal, s_j the signed distance to the
  gate's line), whenever no particle comes within 3 h of the gate's ends: a gate across a
  channel should therefore reach into the land on both sides (its points on land carry the
  kernel tails of the particles next to the coast);
* grid cells: the bilinear interpolation of the cell-centre mass flux density
  ``rho_cell h_ice (v.n)`` over the sea cells round q (probes' rule), zero at points on land.

The gate is sampled at the midpoints of equal pieces no longer than Delta/2 (the cell size dx/2
for the grid), each standing for its piece's length: with h = Delta the midpoint rule of a
Gaussian is exact to ~1e-8.
"""

from __future__ import annotations

import math

import numpy as np

import analytic

from . import arch
from . import probes as probe_mod
from .results import is_grid

#: pieces per smoothing length (or cell) along a gate
PIECES_PER_H = 2
DAY = 86400.0


def sample_points(gate, spacing: float) -> tuple[np.ndarray, float]:
    """Midpoints of ``ceil(L / (spacing / 2))`` equal pieces of the gate, shape (P, 2), m, and
    the pieces' length, m."""
    n = max(1, int(math.ceil(gate.length / (spacing / PIECES_PER_H) - 1e-9)))
    s = (np.arange(n) + 0.5) / n
    a, b = np.asarray(gate.a, dtype=float), np.asarray(gate.b, dtype=float)
    return a[None, :] + s[:, None] * (b - a)[None, :], gate.length / n


def _particle_flux(result, gate) -> np.ndarray:
    scene = result.scene
    h = scene.ice.spacing
    pts, dl = sample_points(gate, h)
    nx, ny = gate.normal
    m = probe_mod.particle_masses(result)
    area = np.asarray(result.area, dtype=float)
    out = np.zeros(len(result.t))
    for k in range(len(result.t)):
        x, y = result.fields["x"][k], result.fields["y"][k]
        ok = np.isfinite(x) & np.isfinite(y)
        w = probe_mod.gaussian_weights(
            x[None, ok], y[None, ok], area[None, ok], pts[:, 0:1], pts[:, 1:2], h, scene.domain.periodic_y
        )
        vn = result.fields["u"][k][ok] * nx + result.fields["v"][k][ok] * ny
        # coverage * Shepard mean of (m/A) v.n at every point = sum_j w_j (m_j / A_j) vn_j
        out[k] = float(np.sum(w @ (m[ok] / area[ok] * vn))) * dl
    return out


def _grid_flux(result, gate) -> np.ndarray:
    scene = result.scene
    dx = result.params["lattice"]["dx"]
    pts, dl = sample_points(gate, dx)
    nx, ny = gate.normal
    if scene.coast is not None:
        wet = scene.coast.geometry.signed_distance(pts[:, 0], pts[:, 1]) >= 0
    else:
        wet = np.ones(len(pts), dtype=bool)
    density = result.fields["rho"] * scene.physics.h_ice * (result.fields["u"] * nx + result.fields["v"] * ny)
    out = np.zeros(len(result.t))
    for (qx, qy), keep in zip(pts, wet):
        if not keep:
            continue
        cells, w = probe_mod.bilinear_weights(result, qx, qy)
        if cells.size:
            out += density[:, cells] @ w * dl
    return out


def series(result) -> dict[str, dict[str, np.ndarray]]:
    """For each gate name: arrays ``t`` (s), ``mass_flux`` (kg s^-1) and ``area_flux``
    (m^2 s^-1) over the output times."""
    scene = result.scene
    t = np.asarray(result.t, dtype=float)
    flux = _grid_flux if is_grid(result) else _particle_flux
    out = {}
    for gate in scene.gates:
        fm = flux(result, gate) if len(t) else np.zeros(0)
        out[gate.name] = {
            "t": t,
            "mass_flux": fm,
            "area_flux": fm / (scene.physics.rho * scene.physics.h_ice),
        }
    return out


def time_integral(t: np.ndarray, values: np.ndarray) -> float:
    """Trapezoidal integral of ``values`` over the outputs ``t`` (s), finite samples only."""
    ok = np.isfinite(values)
    return float(np.trapezoid(values[ok], t[ok])) if np.count_nonzero(ok) > 1 else 0.0


def summary_of(t: np.ndarray, fm: np.ndarray, rho_h: float) -> dict:
    """The summary numbers of one gate's mass-flux series (kg s^-1) over the outputs ``t`` (s)."""
    first = t <= t[0] + DAY + 1e-6
    last = t >= t[-1] - DAY - 1e-6
    k = int(np.argmax(np.abs(np.where(first, fm, 0.0))))
    through = time_integral(t, fm)
    return {
        # the first-day value of largest magnitude, with its sign
        "mass_flux_peak_first_day_kg_s": float(fm[k]),
        "t_peak_s": float(t[k]),
        "mass_flux_mean_last_day_kg_s": float(np.mean(fm[last])),
        "mass_through_kg": through,
        "area_flux_peak_first_day_m2_s": float(fm[k]) / rho_h,
        "area_flux_mean_last_day_m2_s": float(np.mean(fm[last])) / rho_h,
        "area_through_m2": through / rho_h,
    }


def free_drift_velocity(scene, concentration: float) -> tuple[float, float]:
    """The scene's free drift, m s^-1: the paper's linear balance, or the field's quadratic one
    (drag stresses scaled by the concentration, as the continua take them)."""
    ph = scene.physics
    if not ph.quadratic:
        return analytic.free_drift_velocity(ph, scene.wind, concentration=concentration)
    return analytic.quadratic_free_drift_velocity(
        U_a=scene.wind.U, V_a=scene.wind.V, m=ph.rho * concentration * ph.h_ice, f=ph.f, rho_a=ph.rho_a,
        C_da=ph.C_da, rho_w=ph.rho_w, C_dw=ph.C_dw, alpha_deg=ph.alpha_deg, beta_deg=ph.beta_deg, A=concentration,
    )  # fmt: skip


def free_drift_flux(scene, gate, floes: bool = False) -> float | None:
    """The ice mass a second that free drift (no internal stress) carries across ``gate``, kg
    s^-1: rho_i h A |u_fd . n| times the gate's length (A = 1 within floes), with the scene's
    free drift (:func:`free_drift_velocity`); None when the wind is not uniform."""
    if not scene.wind.uniform:
        return None
    conc = 1.0 if floes else scene.ice.concentration
    u, v = free_drift_velocity(scene, conc)
    nx, ny = gate.normal
    ph = scene.physics
    return float(ph.rho * ph.h_ice * conc * abs(u * nx + v * ny) * gate.length)


def gate_summary(result) -> dict:
    """For each gate: :func:`summary_of` its mass-flux series, the arch verdict
    (:func:`comparisons.arch.detect`) and, for an arch, where it sits when it forms and at the
    end (:func:`comparisons.arch.position`)."""
    scene = result.scene
    rho_h = scene.physics.rho * scene.physics.h_ice
    out = {}
    for name, data in series(result).items():
        if len(data["t"]) == 0:
            continue
        item = summary_of(data["t"], data["mass_flux"], rho_h)
        gate = next(g for g in scene.gates if g.name == name)
        item["free_drift_flux_kg_s"] = free = free_drift_flux(scene, gate, floes="r" in result.fields)
        verdict = arch.detect(data["t"], data["mass_flux"], free_flux=free)
        item.update(verdict.to_dict())
        if verdict.regime == "arch":
            sign = 1.0 if item["mass_flux_peak_first_day_kg_s"] >= 0 else -1.0
            k = int(np.searchsorted(data["t"], verdict.t_arch_s))
            item["arch_at_formation"] = arch.position(result, gate, k, sign)
            item["arch_at_end"] = arch.position(result, gate, -1, sign)
        out[name] = item
    return out
