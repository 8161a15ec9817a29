"""Steady, fully developed flow along a straight coast (Section 6.1.1, Eqs. 37-41).

The ice moves parallel to a coast at x = W with its free edge at x = 0; the stress is on the
Mohr-Coulomb yield envelope everywhere and the speed falls towards the wall,
``sgn(dv/dx) = -1``. The cross-shore balance (Eq. 37) and the along-shore balance with the
yield stress ``tau = -P sin(phi) sgn(dv/dx)`` (Eq. 40) give

* a constant along-coast speed (Eq. 41)::

    v = C_a V_a [sin(zeta + alpha) - cos(zeta + alpha) sin(phi)]
        / (rho h f sin(phi) + C_w (sin(beta) sin(phi) + cos(beta)))

  (the printed numerator ``(cos z sin a + sin z cos a) + (sin z sin a - cos z cos a) sin phi``
  is the same expression);
* a pressure growing linearly from zero at the free edge (Eq. 39)::

    dP/dx = C_a V_a cos(zeta + alpha) / h + (rho f + C_w sin(beta) / h) v.

``rho`` here is the pack density, solid-ice density times concentration. The result is a
limit: the paper's SPH shows a small speed gradient from stress states inside the envelope.
A coast whose wall does not face x is handled by rotating the wind into the coast's frame
(``coast_normal_deg``: direction from the water towards the land).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from scenes import PhysicalParams, Wind


@dataclass(frozen=True)
class StraightCoastSolution:
    """The analytic straight-coast state (SI units).

    Attributes
    ----------
    v : float
        Along-coast speed, Eq. 41, m s^-1 (positive: land on the right of the motion).
    dpdx : float
        Pressure gradient towards the coast, Eq. 39, Pa m^-1.
    width : float
        Distance from the free edge to the coast, m.
    p_wall : float
        Pressure at the coast, ``dpdx * width``, Pa.
    applicable : bool
        False when the wind pushes the ice off the coast (dP/dx <= 0) or the speed is not
        positive, so the assumed state cannot exist.
    """

    v: float
    dpdx: float
    width: float
    p_wall: float
    applicable: bool

    def pressure(self, x) -> np.ndarray:
        """Pressure at distance x from the free edge (Eq. 39), Pa; zero beyond the ice."""
        x = np.asarray(x, dtype=float)
        return np.where((x >= 0) & (x <= self.width), self.dpdx * x, np.nan)


def _frame(wind: Wind, coast_normal_deg: float) -> float:
    """Wind direction in the coast frame (x' towards the land), radians."""
    return wind.zeta - math.radians(coast_normal_deg)


def along_coast_speed(
    physics: PhysicalParams, wind: Wind, concentration: float = 1.0, coast_normal_deg: float = 0.0
) -> float:
    """Along-coast speed of Eq. 41, m s^-1."""
    rho = physics.rho * concentration
    zeta = _frame(wind, coast_normal_deg)
    a, b, s = physics.alpha, physics.beta, physics.sin_phi
    num = (
        physics.C_a
        * wind.speed
        * (
            (math.cos(zeta) * math.sin(a) + math.sin(zeta) * math.cos(a))
            + (math.sin(zeta) * math.sin(a) - math.cos(zeta) * math.cos(a)) * s
        )
    )
    den = rho * physics.h_ice * physics.f * s + physics.C_w * (math.sin(b) * s + math.cos(b))
    return num / den


def pressure_gradient(
    physics: PhysicalParams, wind: Wind, v: float, concentration: float = 1.0, coast_normal_deg: float = 0.0
) -> float:
    """Integrand of Eq. 39 (from Eq. 37), dP/dx in Pa m^-1, for along-coast speed v."""
    rho = physics.rho * concentration
    zeta = _frame(wind, coast_normal_deg)
    a, b = physics.alpha, physics.beta
    onshore = physics.C_a * wind.speed * (math.cos(zeta) * math.cos(a) - math.sin(zeta) * math.sin(a))
    return onshore / physics.h_ice + (rho * physics.f + physics.C_w * math.sin(b) / physics.h_ice) * v


def solve(
    physics: PhysicalParams, wind: Wind, width: float, concentration: float = 1.0, coast_normal_deg: float = 0.0
) -> StraightCoastSolution:
    """Eq. 41 and Eq. 39 together for an ice strip of the given width (m)."""
    v = along_coast_speed(physics, wind, concentration, coast_normal_deg)
    dpdx = pressure_gradient(physics, wind, v, concentration, coast_normal_deg)
    return StraightCoastSolution(v=v, dpdx=dpdx, width=width, p_wall=dpdx * width, applicable=bool(dpdx > 0 and v > 0))


def residuals(
    physics: PhysicalParams, wind: Wind, v: float, dpdx: float, concentration: float = 1.0
) -> tuple[float, float]:
    """Left-hand sides of Eq. 37 and Eq. 40 (with sgn(dv/dx) = -1), N m^-2 (zero when solved)."""
    rho = physics.rho * concentration
    a, b, s, h = physics.alpha, physics.beta, physics.sin_phi, physics.h_ice
    z = wind.zeta
    cav = physics.C_a * wind.speed
    eq37 = (
        cav * (math.cos(z) * math.cos(a) - math.sin(z) * math.sin(a))
        + (rho * h * physics.f + physics.C_w * math.sin(b)) * v
        - h * dpdx
    )
    eq40 = (
        cav * (math.cos(z) * math.sin(a) + math.sin(z) * math.cos(a))
        - physics.C_w * math.cos(b) * v
        + h * s * dpdx * (-1.0)
    )
    return eq37, eq40
