"""Free drift: ice with no internal stress, steady under wind, water drag and Coriolis.

Eqs. 4-5 with the stress divergence dropped and d/dt = 0 are linear in (u, v)::

    0 =  rho h f v + tau_ax + C_w (v sin b - u cos b)
    0 = -rho h f u + tau_ay - C_w (v cos b + u sin b)

with ``tau_a = C_a (U_a cos a - V_a sin a, U_a sin a + V_a cos a)`` (Eq. 2). The same balance
holds per floe in the discrete model (Eq. 35 with the corrected signs: forces per unit area
times the floe area), so one solution serves every method. Departures from it decay as an
inertial oscillation with e-folding time ``rho h / (C_w cos b)``.
"""

from __future__ import annotations

import math

from scenes import PhysicalParams, Wind, wind_drag
from scenes.drift import free_drift_velocity as _solve


def free_drift_velocity(physics: PhysicalParams, wind: Wind, *, concentration: float = 1.0) -> tuple[float, float]:
    """Steady free-drift velocity (u, v), m s^-1, of a pack of the given concentration: the 2 x 2
    balance above, solved once for every method by :func:`scenes.drift.free_drift_velocity`
    (mass per unit area ``rho concentration h_ice``)."""
    return _solve(physics, wind, mass_per_area=physics.rho * concentration * physics.h_ice)


def momentum_residual(
    physics: PhysicalParams, wind: Wind, u: float, v: float, concentration: float = 1.0
) -> tuple[float, float]:
    """Right-hand sides of Eqs. 4-5 without stress, N m^-2 (zero in free drift)."""
    rho_h = physics.rho * concentration * physics.h_ice
    cb, sb = math.cos(physics.beta), math.sin(physics.beta)
    tx, ty = wind_drag(physics, wind)
    rx = rho_h * physics.f * v + tx + physics.C_w * (v * sb - u * cb)
    ry = -rho_h * physics.f * u + ty - physics.C_w * (v * cb + u * sb)
    return rx, ry


def spin_up_time(physics: PhysicalParams, concentration: float = 1.0) -> float:
    """E-folding time of departures from free drift, ``rho h / (C_w cos beta)``, s."""
    if physics.C_w == 0:
        return math.inf
    return physics.rho * concentration * physics.h_ice / (physics.C_w * math.cos(physics.beta))
