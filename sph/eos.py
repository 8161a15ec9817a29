"""The equation of state, Eq. 9, and its sound speed (corrected Eq. 30).

``P = gamma (rho - rho_0) / (rho_max - rho)`` for rho > rho_0, and 0 below (the ice takes no
tension). ``c = sqrt(dP/drho) = sqrt(gamma (rho_max - rho_0)) / (rho_max - rho)``; the printed
Eq. 30 omits a power of (rho_max - rho) (erratum 3 of docs/physics.md). Below rho_0 the sound speed
of the compressed branch at rho_0 is used for the time step. The constants are chosen in
``sph.numerics``.

Argument order: ``(rho, gamma, rho_0, rho_max)``, NOT that of ``analytic.sound_speed``
``(rho, gamma, rho_max, rho_0)``. These are numba kernels inlined into the loops, which cannot
take keyword-only arguments; Python callers should name every argument after ``rho``
(``sound_speed.py_func(rho, gamma=..., rho_0=..., rho_max=...)``).
"""

from __future__ import annotations

import math

from .jit import inline


@inline
def pressure(rho, gamma, rho_0, rho_max):
    """Eq. 9, Pa (zero below rho_0). Note the order: rho_0 before rho_max (module docstring)."""
    if rho <= rho_0:
        return 0.0
    return gamma * (rho - rho_0) / (rho_max - rho)


@inline
def sound_speed(rho, gamma, rho_0, rho_max):
    """sqrt(dP/drho) of Eq. 9, m s^-1 (at rho_0 for rho below it). Note the order: rho_0 before
    rho_max, unlike ``analytic.sound_speed`` (module docstring)."""
    r = rho if rho > rho_0 else rho_0
    return math.sqrt(gamma * (rho_max - rho_0)) / (rho_max - r)
