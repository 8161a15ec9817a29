"""Free drift: the steady velocity of ice with no internal stress under the scene's wind, water
drag and Coriolis (Eqs. 4-5 with the stress divergence dropped and d/dt = 0)::

    0 =  m f v + tau_ax + C_w (v sin b - u cos b)
    0 = -m f u + tau_ay - C_w (v cos b + u sin b)

with ``m`` the ice mass per unit area (``rho h_ice``, kg m^-2) and ``tau_a`` the air stress of
Eq. 2 (:func:`scenes.wind_drag`). It is scene physics, not a method's numerics: the closed
forms (``analytic``) report it and the grid sizes its domain box by it, so both call this one
solve of the 2 x 2 balance.
"""

from __future__ import annotations

import math

import numpy as np

from .params import PhysicalParams, Wind, wind_drag


def free_drift_velocity(physics: PhysicalParams, wind: Wind, *, mass_per_area: float) -> tuple[float, float]:
    """Steady free-drift velocity (u, v), m s^-1, of ice of ``mass_per_area`` kg m^-2.

    Keyword-only, so that neither a concentration nor a density can be passed where the mass
    per unit area is meant (a pack of solid-ice density rho and concentration A has
    ``mass_per_area = rho A h_ice``). Without drag and Coriolis the balance is singular: the
    result is NaN under wind, 0 without it.
    """
    cb, sb = math.cos(physics.beta), math.sin(physics.beta)
    cw, f = physics.C_w, physics.f
    tx, ty = wind_drag(physics, wind)
    mf = mass_per_area * f
    # [[-cw cb, m f + cw sb], [-(m f + cw sb), -cw cb]] @ (u, v) = -(tx, ty)
    a = np.array([[-cw * cb, mf + cw * sb], [-(mf + cw * sb), -cw * cb]])
    if abs(np.linalg.det(a)) == 0.0:
        return (math.nan, math.nan) if (tx or ty) else (0.0, 0.0)
    u, v = np.linalg.solve(a, -np.array([tx, ty]))
    return float(u), float(v)
