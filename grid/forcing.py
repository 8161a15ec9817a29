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

All three terms are implicit in the momentum solve; these functions give their coefficients:
:func:`coefficients` the scene's constants (Python, once per run), the inlined ones below each
face's (``grid.momentum.assemble`` writes a row as their sum, one term each).
"""

from __future__ import annotations

import math

from scenes import PhysicalParams, Wind, wind_drag

from .jit import inline


def coefficients(physics: PhysicalParams, wind: Wind) -> dict:
    """Wind stress (N m^-2) and the drag and Coriolis constants the kernels use."""
    tx, ty = wind_drag(physics, wind)
    return {
        "tau_ax": tx,
        "tau_ay": ty,
        "f": physics.f,
        "cw_cos": physics.C_w * math.cos(physics.beta),
        "cw_sin": physics.C_w * math.sin(physics.beta),
    }


@inline
def face_mass(rho_1, rho_2, h):
    """``M = h (rho_1 + rho_2) / 2``, kg m^-2: the ice mass per unit area at a face, from the 2D
    densities rho_1, rho_2 (kg m^-3) of its two cells and the ice thickness h (m)."""
    return 0.5 * h * (rho_1 + rho_2)


@inline
def ice_fraction(rho_1, rho_2, rho_0):
    """``a``, the fraction of a face's sea the ice covers (dimensionless): ``min(1, rho / rho_0)``
    of its two cells, averaged (see the module docstring)."""
    return 0.5 * (min(1.0, rho_1 / rho_0) + min(1.0, rho_2 / rho_0))


@inline
def wind(a, tau):
    """``a tau_a``, N m^-2: the wind stress tau (one component, N m^-2) on the covered fraction a."""
    return a * tau


@inline
def water_drag(a, cw_cos, cw_sin):
    """``(a C_w cos b, a C_w sin b)``, kg m^-2 s^-1: the water drag's coefficient along the face's
    own velocity (it opposes it) and across, on the other component (it turns the ice)."""
    return a * cw_cos, a * cw_sin


@inline
def coriolis(m, f):
    """``M f``, kg m^-2 s^-1: the Coriolis force per unit area is ``M f (v, -u)`` (``-f k x v``)."""
    return m * f
