"""Body forces on the ice of a cell face: Coriolis, wind drag, water drag (Eqs. 4-5, corrected).

Per unit area of sea, with ``M = rho h_ice`` the ice mass per unit area at the face (the mean
of its two cells) and ``a`` the fraction of the face's sea covered by ice::

    M du/dt = ... + M f v + a [tau_ax + C_w (v sin b - u cos b)]
    M dv/dt = ... - M f u + a [tau_ay - C_w (v cos b + u sin b)]

with ``tau_a = C_a (U_a cos a - V_a sin a, U_a sin a + V_a cos a)`` (Eq. 2) and the water drag
of Eqs. 3 and 5 (``+ u sin b`` in the second component: erratum 1 of docs/physics.md).

The area fraction. A cell holds ``rho / rho_0`` of a pack at the scene's density rho_0 while
that is below 1, and is covered when the ice is compressed: ``a = min(1, rho / rho_0)`` per
cell, averaged over the face's two cells. Wind and water act on the ice, not on the open water
beside it: a cell the edge half fills gets half the stress and has half the mass, so its ice
drifts exactly as the SPH's particles do (acceleration ``tau / (rho h)``, rho at least rho_0).
Eq. 4 read literally in a cell half filled (stresses on the whole cell, mass halved) would make
the edge's ice feel half the Coriolis force of the pack behind it and drift at another speed
and angle. Sea-ice models on grids weigh the stresses by concentration the same way (CICE,
MITgcm: ``a tau``).

All three terms are implicit in the momentum solve; these functions give their coefficients.
"""

from __future__ import annotations

import math

import numpy as np

from scenes import PhysicalParams, Wind, wind_drag


def coefficients(physics: PhysicalParams, wind: Wind) -> dict:
    """Wind stress (N m^-2) and the drag and Coriolis constants the kernels use."""
    tx, ty = wind_drag(physics, wind)
    return {"tau_ax": tx, "tau_ay": ty, "f": physics.f, "cw_cos": physics.C_w * math.cos(physics.beta),
            "cw_sin": physics.C_w * math.sin(physics.beta)}


def free_drift_velocity(physics: PhysicalParams, wind: Wind, rho: float) -> tuple[float, float]:
    """Steady free drift (u, v) of ice of 2D density rho (kg m^-3), m s^-1: the 2x2 balance
    ``0 = rho h f v + tau_ax + C_w (v sin b - u cos b)``, ``0 = -rho h f u + tau_ay - C_w (v cos b
    + u sin b)``. The grid uses its speed to size the domain box."""
    c = coefficients(physics, wind)
    mf = rho * physics.h_ice * physics.f
    a = np.array([[-c["cw_cos"], mf + c["cw_sin"]], [-(mf + c["cw_sin"]), -c["cw_cos"]]])
    rhs = -np.array([c["tau_ax"], c["tau_ay"]])
    if abs(np.linalg.det(a)) == 0.0:
        return (math.nan, math.nan) if rhs.any() else (0.0, 0.0)
    u, v = np.linalg.solve(a, rhs)
    return float(u), float(v)
