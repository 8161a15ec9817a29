"""Quadratic air and water drag, and free drift under them (the field's drag law).

The drag of the sea-ice models (MITgcm, CICE, veris, SIMP), in the sign conventions of
scenes/params.py (x east, y north, ``k x u = (-v, u)``, turning angles counter-clockwise as in
Eqs. 4-5 of Gutfraind & Savage 1997)::

    tau_a = A rho_a C_da |U_a| R(alpha) U_a
    tau_w = A rho_w C_dw |U_w - u| R(beta) (U_w - u)

with ``R(t) = [[cos t, -sin t], [sin t, cos t]]``. Our linear law is the special case
``C_a = rho_a C_da |U_a|``, ``C_w = rho_w C_dw |U_w - u|``. The factor A (ice concentration)
is CICE's (``aiX * rhow * Cw`` in ice_dyn_shared.F90) and MITgcm's with
``SEAICEscaleSurfStress``; with A = 1 it drops out.

Free drift (no internal stress, d/dt = 0, a uniform current U_w)::

    0 = tau_a + tau_w(u) - m f k x u            (m = rho_i h, kg m^-2)

Written for the relative velocity ``w = U_w - u`` in complex notation (``k x`` is ``i``,
``R(beta)`` is ``exp(i beta)``), with ``c = A rho_w C_dw``::

    w (c |w| exp(i beta) + i m f) = -G,      G = tau_a - m f k x U_w

so its magnitude ``s = |w|`` solves the quartic (the magnitude equation)::

    c^2 s^4 + 2 c m f sin(beta) s^3 + (m f)^2 s^2 = |G|^2,

whose left side increases monotonically in s > 0 when sin^2(beta) < 8/9 (|beta| < 70.5 deg),
so the positive root is unique; then ``w = -G / (c s exp(i beta) + i m f)`` and
``u = U_w - w``. For beta = 0 the quartic is a quadratic in s^2::

    s^2 = (-(m f)^2 + sqrt((m f)^4 + 4 c^2 |G|^2)) / (2 c^2),

and with f = 0 and no turning ``|u| = sqrt(rho_a C_da / (rho_w C_dw)) |U_a|`` for U_w = 0.
With ``geostrophic_tilt`` the sea-surface tilt of a geostrophic current, ``-m g grad(eta)
= m f k x U_w``, is added (CICE's ``ssh_stress = 'geostrophic'``) and cancels the Coriolis
term of U_w: then ``G = tau_a``.
"""

from __future__ import annotations

import math

from scipy.optimize import brentq


def _rotate(x: float, y: float, angle_deg: float) -> tuple[float, float]:
    t = math.radians(angle_deg)
    c, s = math.cos(t), math.sin(t)
    return c * x - s * y, s * x + c * y


def quadratic_air_stress(
    *, U_a: float, V_a: float, rho_a: float, C_da: float, alpha_deg: float, A: float = 1.0
) -> tuple[float, float]:
    """Air stress ``A rho_a C_da |U_a| R(alpha) U_a``, N m^-2.

    Parameters
    ----------
    U_a, V_a : float
        Wind components (east, north), m s^-1. The wind is taken as much faster than the ice,
        as our Eq. 2 (MITgcm's and veris's ``useRelativeWind`` subtracts the ice velocity).
    rho_a : float
        Air density, kg m^-3 (MITgcm 1.3, CICE 1.2).
    C_da : float
        Air-ice drag coefficient, dimensionless (MITgcm SEAICE_drag 1e-3, CICE 1.2e-3).
    alpha_deg : float
        Air turning angle, degrees counter-clockwise (as scenes.PhysicalParams.alpha_deg).
    A : float
        Concentration factor on the stress (1 to ignore).
    """
    speed = math.hypot(U_a, V_a)
    tx, ty = _rotate(U_a, V_a, alpha_deg)
    k = A * rho_a * C_da * speed
    return k * tx, k * ty


def quadratic_water_stress(
    u: float,
    v: float,
    *,
    U_w: float = 0.0,
    V_w: float = 0.0,
    rho_w: float,
    C_dw: float,
    beta_deg: float,
    A: float = 1.0,
) -> tuple[float, float]:
    """Water stress ``A rho_w C_dw |U_w - u| R(beta) (U_w - u)`` on ice moving at (u, v), N m^-2.

    Parameters
    ----------
    u, v : float
        Ice velocity, m s^-1.
    U_w, V_w : float
        Ocean current, m s^-1.
    rho_w : float
        Water density, kg m^-3 (1026 in MITgcm's rhoConst default, CICE and SIMP).
    C_dw : float
        Water-ice drag coefficient, dimensionless (MITgcm SEAICE_waterDrag 5.5e-3).
    beta_deg : float
        Water turning angle, degrees (as scenes.PhysicalParams.beta_deg).
    A : float
        Concentration factor on the stress.
    """
    wx, wy = U_w - u, V_w - v
    k = A * rho_w * C_dw * math.hypot(wx, wy)
    tx, ty = _rotate(wx, wy, beta_deg)
    return k * tx, k * ty


# Keyword-only parameters a few to a line (not one a line: the two functions share them).
# fmt: off
def quadratic_momentum_residual(
    u: float, v: float, *, U_a: float, V_a: float, m: float, f: float, rho_a: float, C_da: float,
    rho_w: float, C_dw: float, alpha_deg: float, beta_deg: float, U_w: float = 0.0, V_w: float = 0.0,
    A: float = 1.0, geostrophic_tilt: bool = False,
) -> tuple[float, float]:
    # fmt: on
    """Steady free-drift momentum balance ``tau_a + tau_w - m f k x u`` at (u, v), N m^-2.

    ``m`` is the ice mass per unit area ``rho_i h``, kg m^-2; ``f`` the Coriolis parameter, s^-1.
    Zero at the free-drift velocity.
    """
    ax, ay = quadratic_air_stress(U_a=U_a, V_a=V_a, rho_a=rho_a, C_da=C_da, alpha_deg=alpha_deg, A=A)
    wx, wy = quadratic_water_stress(u, v, U_w=U_w, V_w=V_w, rho_w=rho_w, C_dw=C_dw, beta_deg=beta_deg, A=A)
    rx = ax + wx + m * f * v
    ry = ay + wy - m * f * u
    if geostrophic_tilt:
        rx -= m * f * V_w
        ry += m * f * U_w
    return rx, ry


# fmt: off
def quadratic_free_drift_velocity(
    *, U_a: float, V_a: float, m: float, f: float, rho_a: float, C_da: float, rho_w: float, C_dw: float,
    alpha_deg: float, beta_deg: float, U_w: float = 0.0, V_w: float = 0.0, A: float = 1.0,
    geostrophic_tilt: bool = False,
) -> tuple[float, float]:
    # fmt: on
    """Steady free-drift ice velocity (u, v) under quadratic drag and Coriolis, m s^-1.

    Solves the magnitude equation of the module docstring for ``s = |U_w - u|`` (the positive
    root of a monotone quartic, bracketed and found by Brent's method; exact for beta = 0 by the
    quadratic in s^2) and recovers the direction from the complex balance. Arguments as in
    :func:`quadratic_momentum_residual`.
    """
    c = A * rho_w * C_dw
    if not c > 0:
        raise ValueError(f"A rho_w C_dw must be positive for quadratic drag, got {c!r}")
    if math.sin(math.radians(beta_deg)) ** 2 >= 8.0 / 9.0:
        raise ValueError(
            f"beta_deg = {beta_deg!r}: the magnitude equation has a unique root only for |beta| < 70.5 deg"
        )
    ax, ay = quadratic_air_stress(U_a=U_a, V_a=V_a, rho_a=rho_a, C_da=C_da, alpha_deg=alpha_deg, A=A)
    g = complex(ax, ay)
    if not geostrophic_tilt:
        g -= m * f * 1j * complex(U_w, V_w)
    G2 = abs(g) ** 2
    if G2 == 0.0:
        return float(U_w), float(V_w)
    mf = m * f
    b = math.radians(beta_deg)
    if beta_deg == 0.0:
        s = math.sqrt((-(mf**2) + math.sqrt(mf**4 + 4.0 * c * c * G2)) / (2.0 * c * c))
    else:

        def quartic(s: float) -> float:
            return s * s * ((c * s * math.cos(b)) ** 2 + (c * s * math.sin(b) + mf) ** 2) - G2

        hi = math.sqrt(abs(g) / c) + abs(mf) / c + 1e-300
        while quartic(hi) < 0:
            hi *= 2.0
        s = brentq(quartic, 0.0, hi, xtol=1e-300, rtol=1e-15, maxiter=200)
    w = -g / (c * s * complex(math.cos(b), math.sin(b)) + 1j * mf)
    u = complex(U_w, V_w) - w
    return float(u.real), float(u.imag)
