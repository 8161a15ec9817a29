"""The equation of state, Eq. 9, and its slope (corrected Eq. 30): the SPH's, cell by cell.

``P = gamma (rho - rho_0) / (rho_max - rho)`` for rho > rho_0 and 0 below (the ice takes no
tension), with rho the cell's 2D density (ice mass per unit area and unit thickness, kg m^-3)
and ``rho_0 = rho_ice * concentration``. Its slope ``dP/drho = gamma (rho_max - rho_0) /
(rho_max - rho)^2`` is the square of the sound speed (erratum 3 of docs/physics.md); the implicit
step (``grid.implicit``) uses it to linearise the pressure through the continuity equation.
"""

from __future__ import annotations

from .jit import inline


@inline
def pressure(rho, gamma, rho_0, rho_max):
    """Eq. 9, Pa (zero below rho_0)."""
    if rho <= rho_0:
        return 0.0
    return gamma * (rho - rho_0) / (rho_max - rho)


@inline
def slope(rho, gamma, rho_0, rho_max):
    """``dP/drho`` of Eq. 9 at rho (at rho_0 below it), m^2 s^-2: the sound speed squared."""
    r = rho if rho > rho_0 else rho_0
    d = rho_max - r
    return gamma * (rho_max - rho_0) / (d * d)
