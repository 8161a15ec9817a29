"""Body forces per unit mass on a particle: Coriolis, wind drag, water drag (Eqs. 22-23).

Each term is its own function so the acceleration reads as one visible sum in
``sph.kernels``. Velocities are the half-step velocities ``v_{n+1/2}`` (Section 4.2).

* Coriolis: ``(+f v, -f u)``, i.e. ``-f k x v`` (Eq. 1).
* Wind drag: ``tau_a / (rho_i h_ice)`` with ``tau_a = C_a (U_a cos a - V_a sin a,
  U_a sin a + V_a cos a)`` (Eq. 2), independent of the ice velocity.
* Water drag: ``C_w (v sin b - u cos b, -(v cos b + u sin b)) / (rho_i h_ice)``; the printed
  Eq. 23 has ``- u sin b`` in the second component, a misprint of Eqs. 3 and 5 (erratum 1).

Coriolis and water drag are linear in the velocity; the implicit step (``sph.implicit``) takes
them as 2 x 2 matrices, ``*_matrix``, whose product with (u, v) is the term above.
"""

from __future__ import annotations

import math

from .jit import inline


@inline
def coriolis(u, v, f):
    """``-f k x v``, m s^-2."""
    return f * v, -f * u


@inline
def wind_drag(rho, tau_ax_over_h, tau_ay_over_h):
    """Air stress over ``rho_i h_ice``, m s^-2 (``tau_a / h_ice`` is precomputed)."""
    return tau_ax_over_h / rho, tau_ay_over_h / rho


@inline
def water_drag(u, v, rho, cw_over_h, cos_b, sin_b):
    """Linear water drag over ``rho_i h_ice`` (Eqs. 3, 5; corrected Eq. 23), m s^-2."""
    k = cw_over_h / rho
    return k * (v * sin_b - u * cos_b), -k * (v * cos_b + u * sin_b)


@inline
def coriolis_matrix(f):
    """``coriolis`` as ``((m11, m12), (m21, m22))``, s^-1: ``(f v, -f u)``."""
    return 0.0, f, -f, 0.0


@inline
def water_drag_matrix(rho, cw_over_h, cos_b, sin_b):
    """``water_drag`` as ``((m11, m12), (m21, m22))``, s^-1."""
    k = cw_over_h / rho
    return -k * cos_b, k * sin_b, -k * sin_b, -k * cos_b


# -- the field's forcing (``Params.field_forcing``) -----------------------------------------------
# Quadratic drag, a wind that varies in space and time, an ocean current with its geostrophic
# sea-surface tilt, and the elliptical law's thickness and concentration (docs/sph.md, "Forcing
# of the field"). Per unit mass with the particle's ice mass per area ``M = rho_i h`` (kg m^-2)
# and concentration A:
#
#   air    tau_a = C_a R(alpha) U_a                       (linear, Eq. 2)
#                  A rho_a C_da |U_a| R(alpha) U_a         (quadratic)
#   water  tau_w = C_w R(beta) (U_w - u)                  (linear, Eq. 3)
#                  A rho_w C_dw |U_w - u| R(beta) (U_w - u) (quadratic)
#   Coriolis -f k x (u - U_w) with the geostrophic tilt (``ocean.tilt``), else -f k x u
#
# R(angle) = [[cos, -sin], [sin, cos]], the rotation of scenes/params.py and analytic/quadratic_drag.py.

OCEAN_REST, OCEAN_UNIFORM, OCEAN_GYRE = 0, 1, 2


@inline
def wind_velocity(x, y, t, prm):
    """The wind at (x, y) and time t, m s^-1: uniform, or the moving vortex of ``scenes.Wind``
    (``|U_a| = peak (r / radius) exp(1 - r / radius)`` along ``-R(convergence) (x - c(t)) / r``,
    ``R = [[cos, sin], [-sin, cos]]``, c(t) = centre + centre velocity t)."""
    if not prm.wind_vortex:
        return prm.wind_u, prm.wind_v
    rx = x - (prm.vortex_cx + prm.vortex_cu * t)
    ry = y - (prm.vortex_cy + prm.vortex_cv * t)
    r = math.sqrt(rx * rx + ry * ry)
    if r == 0.0:
        return 0.0, 0.0
    s = prm.vortex_peak * math.exp(1.0 - r / prm.vortex_radius) / prm.vortex_radius  # |U_a| / r
    c = prm.vortex_cos
    sn = prm.vortex_sin
    return -s * (c * rx + sn * ry), -s * (-sn * rx + c * ry)


@inline
def ocean_velocity(x, y, prm):
    """The ocean current at (x, y), m s^-1: at rest, uniform, or the solid-body gyre of
    ``scenes.Ocean`` (speed ``speed r / radius``, ``gyre_sign`` +1 counter-clockwise)."""
    if prm.ocean_kind == OCEAN_REST:
        return 0.0, 0.0
    if prm.ocean_kind == OCEAN_UNIFORM:
        return prm.ocean_u, prm.ocean_v
    w = prm.gyre_sign * prm.gyre_speed / prm.gyre_radius
    return -w * (y - prm.gyre_cy), w * (x - prm.gyre_cx)


@inline
def air_stress(ua, va, A, prm):
    """``tau_a``, N m^-2: ``C_a R(alpha) U_a`` or ``A rho_a C_da |U_a| R(alpha) U_a``."""
    k = A * prm.rho_a_C_da * math.sqrt(ua * ua + va * va) if prm.quadratic else prm.C_a
    return k * (prm.cos_a * ua - prm.sin_a * va), k * (prm.sin_a * ua + prm.cos_a * va)


@inline
def water_coefficient(u, v, uw, vw, A, prm):
    """The water drag's coefficient k, kg m^-2 s^-1, in ``tau_w = k R(beta) (U_w - u)``: ``C_w``
    or ``A rho_w C_dw |U_w - u|``."""
    if prm.quadratic:
        ru = uw - u
        rv = vw - v
        return A * prm.rho_w_C_dw * math.sqrt(ru * ru + rv * rv)
    return prm.C_w


@inline
def field_forcing(x, y, u, v, t, M, A, prm):
    """Coriolis (with the tilt), air and water stress per unit mass at a particle, m s^-2."""
    ax = 0.0
    ay = 0.0
    uw, vw = ocean_velocity(x, y, prm)
    if prm.has_coriolis:
        if prm.tilt:
            cx, cy = coriolis(u - uw, v - vw, prm.f)
        else:
            cx, cy = coriolis(u, v, prm.f)
        ax += cx
        ay += cy
    ua, va = wind_velocity(x, y, t, prm)
    tx, ty = air_stress(ua, va, A, prm)
    k = water_coefficient(u, v, uw, vw, A, prm)
    ru = uw - u
    rv = vw - v
    tx += k * (prm.cos_b * ru - prm.sin_b * rv)
    ty += k * (prm.sin_b * ru + prm.cos_b * rv)
    return ax + tx / M, ay + ty / M


@inline
def water_drag_tangent(u, v, uw, vw, A, M, prm, newton):
    """The water drag per unit mass as ``c + B w`` exact at ``w = (u, v)`` (the lagged iterate):
    ``(cx, cy, b11, b12, b21, b22)``. Linear drag: its matrix. Quadratic: with ``newton`` the
    tangent ``-k R(beta) (|r| I + r r^T / |r|) / M``, ``r = U_w - w``, else the lagged
    coefficient ``-k |r| R(beta) / M`` (Picard)."""
    ru = uw - u
    rv = vw - v
    cb = prm.cos_b
    sb = prm.sin_b
    if prm.quadratic:
        s = math.sqrt(ru * ru + rv * rv)
        kq = A * prm.rho_w_C_dw / M
        j11 = s
        j12 = 0.0
        j21 = 0.0
        j22 = s
        if newton and s > 0.0:
            j11 += ru * ru / s
            j12 += ru * rv / s
            j21 += rv * ru / s
            j22 += rv * rv / s
        # B = -kq R(beta) J
        b11 = -kq * (cb * j11 - sb * j21)
        b12 = -kq * (cb * j12 - sb * j22)
        b21 = -kq * (sb * j11 + cb * j21)
        b22 = -kq * (sb * j12 + cb * j22)
        ax = kq * s * (cb * ru - sb * rv)
        ay = kq * s * (sb * ru + cb * rv)
    else:
        k = prm.C_w / M
        b11 = -k * cb
        b12 = k * sb
        b21 = -k * sb
        b22 = -k * cb
        ax = k * (cb * ru - sb * rv)
        ay = k * (sb * ru + cb * rv)
    return ax - (b11 * u + b12 * v), ay - (b21 * u + b22 * v), b11, b12, b21, b22
