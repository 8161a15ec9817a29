"""Time-step limits of the explicit SPH scheme (Section 4.2).

* Courant-Friedrichs-Lewy step, Eq. 29: ``dt = C h / (c + s)``, with the sound speed from
  differentiating the equation of state Eq. 9, ``P = gamma (rho - rho_0) / (rho_max - rho)``.
  The printed Eq. 30 is dimensionally wrong (erratum 3, docs/physics.md#misprints); the derivative is
  ``dP/drho = gamma (rho_max - rho_0) / (rho_max - rho)^2``, so
  ``c = sqrt(gamma (rho_max - rho_0)) / (rho_max - rho)``.
* Viscous limit, Eq. 33: forward Euler on ``rho h dv/dt = h d/dx(eta dv/dx) + ... - C_w v cos b``
  (Eq. 32, erratum 5) is stable for
  ``dt < dx^2 / (2 (eta/rho) (1 - cos(lambda dx)) + C_w cos(b) dx^2 / (rho h))``; its worst
  wave number (``cos = -1``) and large-eta form is Eq. 34, ``dt < dx^2 / (eta / rho)``.
"""

from __future__ import annotations

import math


def sound_speed(rho: float, *, gamma: float, rho_0: float, rho_max: float) -> float:
    """Sound speed sqrt(dP/drho) of Eq. 9 (corrected Eq. 30), m s^-1.

    Below rho_0 the pressure is zero and clipped; the slope just above rho_0 is used there,
    as the scheme sees it on compression. The constants are keyword-only so that no call can
    swap rho_0 and rho_max (the compiled ``sph.eos.sound_speed`` takes them by position).
    """
    rho = max(rho, rho_0)
    if rho >= rho_max:
        return math.inf
    return math.sqrt(gamma * (rho_max - rho_0)) / (rho_max - rho)


def density_for_pressure(p: float, *, gamma: float, rho_0: float, rho_max: float) -> float:
    """Inverse of Eq. 9: the density at pressure p >= 0, kg m^-3 (constants keyword-only, as in
    :func:`sound_speed`)."""
    return (gamma * rho_0 + p * rho_max) / (gamma + p)


def cfl_step(*, C: float, h: float, c: float, s: float = 0.0) -> float:
    """Eq. 29, dt = C h / (c + s), s: C the Courant number, h the smoothing length (m), c the sound
    speed and s the flow speed (m s^-1). Keyword-only: ``sph.kernels.cfl_step`` takes other
    arguments with C last, and C, h and c are easily swapped by position."""
    return C * h / (c + s)


def viscous_step(
    eta: float,
    rho: float,
    dx: float,
    C_w: float = 0.0,
    beta: float = 0.0,
    h_ice: float = 1.0,
    cos_lambda_dx: float = -1.0,
) -> float:
    """Forward-Euler stability limit of Eq. 32 for a constant viscosity, Eq. 33, s.

    ``cos_lambda_dx = -1`` is the least stable wave; with ``C_w = 0`` and that wave this is
    ``dx^2 / (4 eta / rho)``: a quarter of the paper's large-eta approximation Eq. 34, which
    replaces the factor 2 (1 - cos) = 4 by 1 (see :func:`viscous_step_eq34`).
    """
    denom = 2 * (eta / rho) * (1 - cos_lambda_dx) + C_w * math.cos(beta) / (rho * h_ice) * dx * dx
    return math.inf if denom == 0 else dx * dx / denom


def viscous_step_eq34(eta: float, rho: float, dx: float) -> float:
    """The paper's Eq. 34, ``dt < dx^2 / (eta / rho)``, s (about 0.45 s for eta = 1e11)."""
    return dx * dx / (eta / rho)
