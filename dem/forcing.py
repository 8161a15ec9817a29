"""External forces on a floe (numba): wind and water drag, Coriolis, the water-drag torque.

Equations of motion of floe i (Eq. 35 with the signs of Eqs. 4-5, see erratum 6; Eq. 36)::

    m du/dt = sum_c F_x + A C_a (U_a cos a - V_a sin a) + A C_w (v sin b - u cos b) + m f v
    m dv/dt = sum_c F_y + A C_a (U_a sin a + V_a cos a) - A C_w (v cos b + u sin b) - m f u
    I dw/dt = sum_c r_i T_c - C_w cos(b) w pi r^4 / 2

with A = pi r^2 the floe area, m = rho h_ice A, I = m r^2 / 2 (the paper's linear drag; the
quadratic law below replaces the water terms). Each term is a small function below
(:func:`wind_drag_force`, :func:`water_drag_force`, :func:`coriolis_force`,
:func:`water_drag_torque`, :func:`quadratic_water_drag_force`,
:func:`quadratic_water_drag_torque`), :func:`add_external` is their visible sum, and a term the
scene does not need is not computed. The contact sums ``sum_c`` are :mod:`dem.contacts`'.

Water-drag torque. Eq. 3 applied locally, ``tau_w = -C_w (cos b + sin b k x) v_local``, with
the velocity of the floe's bottom at r' from its centre ``v_local = w k x r'``: since
``k x (k x r') = -r'``, ``tau_w = -C_w w (cos b k x r' - sin b r')``. The torque density
``r' x tau_w`` has z-component ``-C_w cos b w |r'|^2`` (the sin b part is radial and gives
none), so ``Gamma = -C_w cos b w int_0^r rho^2 2 pi rho drho = -C_w cos b w pi r^4 / 2``.
A translation adds a uniform stress (no torque about the centroid) and the spin adds no net
force (``int k x r' dA = 0``), so the two decouple. With ``I = rho h pi r^4 / 2``,
``dw/dt = -C_w cos(b) w / (rho h)``: spin decays with the same e-folding time as drift.

Quadratic drag (``physics.drag = "quadratic"``, the field's law of scenes/params.py). A floe is
solid ice, A = 1 on its area, and the water is at rest, so Eq. 2 and Eq. 3 become::

    A tau_a = A rho_a C_da |U_a| R(a) U_a                (constant: a uniform wind)
    -A tau_w = A rho_w C_dw |u| R(b) (-u)                 (:func:`quadratic_water_drag_force`)

which is the linear form with ``C_a -> rho_a C_da |U_a|`` and ``C_w -> rho_w C_dw |u|``. Its
torque (:func:`quadratic_water_drag_torque`): the bottom at r' moves at ``v_local = w k x r'``,
of speed ``|w| r'``, so ``tau_w = -rho_w C_dw |w| r' R(b) v_local = -rho_w C_dw |w| w r'
(cos b k x r' - sin b r')``. The torque density ``r' x tau_w`` has z-component
``-rho_w C_dw cos b |w| w r'^3``, and ``Gamma = -rho_w C_dw cos b |w| w int_0^r rho^3 2 pi rho
drho = -rho_w C_dw cos b |w| w 2 pi r^5 / 5``. With ``I = rho h pi r^4 / 2`` a lone spinning floe
obeys ``dw/dt = -k |w| w``, ``k = 4 rho_w C_dw cos(b) r / (5 rho h)``, so
``w(t) = w0 / (1 + k |w0| t)``: the spin-down slows as the spin falls, and a larger floe stops
sooner (k grows with r, unlike the linear rate). The law is not linear, so translation and spin
no longer decouple exactly (``|u + w k x r'|`` mixes them); the floe takes the force of its
centre's velocity and the torque of its spin alone, each exact when the other motion is zero.
The spin adds no net force (the integrand is odd in r'), as in the linear law.
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from scenes import Scene, wind_drag

from .jit import JIT

Forcing = namedtuple(
    "Forcing", "tau_ax tau_ay C_w cos_b sin_b f use_wind use_drag use_coriolis quadratic rho_w_C_dw"
)
Forcing.__doc__ = """External forcing: wind stress (N m^-2), C_w (kg m^-2 s^-1; 0 with quadratic
drag), cos/sin beta, f (s^-1), which terms the scene needs, whether the water drag is quadratic
and its ``rho_w C_dw`` (kg m^-3; 0 with linear drag)."""


def scene_forcing(scene: Scene) -> Forcing:
    """The forcing of a scene: its wind stress, drag and Coriolis, each used only when nonzero.

    With quadratic drag the wind stress is ``rho_a C_da |U_a| R(alpha) U_a`` (per unit floe
    area, A = 1) and the water drag's coefficient ``rho_w C_dw`` (the module docstring)."""
    ph = scene.physics
    if ph.quadratic:
        tau_ax, tau_ay = quadratic_wind_stress(scene)
        rho_w_C_dw = ph.rho_w * ph.C_dw
        return Forcing(
            tau_ax,
            tau_ay,
            0.0,
            math.cos(ph.beta),
            math.sin(ph.beta),
            ph.f,
            bool(tau_ax != 0.0 or tau_ay != 0.0),
            bool(rho_w_C_dw > 0.0),
            bool(ph.f != 0.0),
            True,
            rho_w_C_dw,
        )
    tau_ax, tau_ay = wind_drag(ph, scene.wind)
    return Forcing(
        tau_ax,
        tau_ay,
        ph.C_w,
        math.cos(ph.beta),
        math.sin(ph.beta),
        ph.f,
        bool(tau_ax != 0.0 or tau_ay != 0.0),
        bool(ph.C_w > 0.0),
        bool(ph.f != 0.0),
        False,
        0.0,
    )


def quadratic_wind_stress(scene: Scene) -> tuple[float, float]:
    """Quadratic air stress on solid ice, ``rho_a C_da |U_a| R(alpha) U_a``, N m^-2 (the law of
    scenes/params.py with A = 1; a uniform wind, so one value for every floe)."""
    ph, wind = scene.physics, scene.wind
    ca, sa = math.cos(ph.alpha), math.sin(ph.alpha)
    k = ph.rho_a * ph.C_da * math.hypot(wind.U, wind.V)
    return k * (wind.U * ca - wind.V * sa), k * (wind.U * sa + wind.V * ca)


@njit(**JIT)
def wind_drag_force(area, tau_ax, tau_ay):
    """Wind drag on a floe, ``A tau_a`` (Eq. 2 in the component form of Eqs. 4-5), N.

    ``tau_a = C_a (U_a cos a - V_a sin a, U_a sin a + V_a cos a)`` in N m^-2 (precomputed,
    independent of the ice velocity); ``area`` in m^2.
    """
    return area * tau_ax, area * tau_ay


@njit(**JIT)
def water_drag_force(u, v, area, C_w, cos_b, sin_b):
    """Water drag on a floe, ``-A tau_w`` (Eq. 3 in the component form of Eqs. 4-5), N.

    ``A C_w (v sin b - u cos b, -(v cos b + u sin b))`` with u, v in m s^-1, C_w in
    kg m^-2 s^-1; it opposes the motion (erratum 6 on Eq. 35).
    """
    return area * C_w * (v * sin_b - u * cos_b), -area * C_w * (v * cos_b + u * sin_b)


@njit(**JIT)
def coriolis_force(u, v, m, f):
    """Coriolis force ``-m f k x v = (m f v, -m f u)`` (Eqs. 1, 4-5; erratum 6), N."""
    return m * f * v, -m * f * u


@njit(**JIT)
def water_drag_torque(w, r, C_w, cos_b):
    """Water-drag torque on a floe spinning at w (s^-1), ``-C_w cos(b) w pi r^4 / 2``, N m.

    Derived in the module docstring from Eq. 3 integrated over the floe's bottom.
    """
    return -C_w * cos_b * w * math.pi * r**4 / 2.0


@njit(**JIT)
def quadratic_water_drag_force(u, v, area, rho_w_C_dw, cos_b, sin_b):
    """Quadratic water drag on a floe in water at rest, ``A rho_w C_dw |u| R(b) (-u)``, N.

    The linear :func:`water_drag_force` with ``C_w = rho_w C_dw |u|``; u, v in m s^-1,
    ``rho_w_C_dw`` in kg m^-3.
    """
    k = area * rho_w_C_dw * math.sqrt(u * u + v * v)
    return k * (v * sin_b - u * cos_b), -k * (v * cos_b + u * sin_b)


@njit(**JIT)
def quadratic_water_drag_torque(w, r, rho_w_C_dw, cos_b):
    """Quadratic water-drag torque on a floe spinning at w (s^-1),
    ``-rho_w C_dw cos(b) |w| w 2 pi r^5 / 5``, N m (derived in the module docstring)."""
    return -rho_w_C_dw * cos_b * abs(w) * w * 2.0 * math.pi * r**5 / 5.0


@njit(**JIT)
def add_external(u, v, w, r, m, area, forcing, fcx, fcy, tcz):
    """Total force and torque on a floe: its contact sums ``(fcx, fcy, tcz)`` (N, N m) plus the
    terms the scene needs.

    Scalars only (a floe's u, v, w, r, m, area), so the per-floe call passes no arrays.
    """
    wx = wy = dx = dy = cx = cy = dtq = 0.0
    if forcing.use_wind:
        wx, wy = wind_drag_force(area, forcing.tau_ax, forcing.tau_ay)
    if forcing.use_drag:
        if forcing.quadratic:
            dx, dy = quadratic_water_drag_force(u, v, area, forcing.rho_w_C_dw, forcing.cos_b, forcing.sin_b)
            dtq = quadratic_water_drag_torque(w, r, forcing.rho_w_C_dw, forcing.cos_b)
        else:
            dx, dy = water_drag_force(u, v, area, forcing.C_w, forcing.cos_b, forcing.sin_b)
            dtq = water_drag_torque(w, r, forcing.C_w, forcing.cos_b)
    if forcing.use_coriolis:
        cx, cy = coriolis_force(u, v, m, forcing.f)
    # Eq. 35 (signs of Eqs. 4-5) and Eq. 36: one visible sum.
    return fcx + wx + dx + cx, fcy + wy + dy + cy, tcz + dtq


@njit(**JIT)
def external_forces(u, v, w, r, m, area, forcing, fx, fy, tq):
    """External force and torque on every floe (no contacts), written into fx, fy, tq.

    The rigid-body baseline applies these through pymunk; same terms as the DEM.
    """
    for i in range(u.shape[0]):
        fx[i], fy[i], tq[i] = add_external(u[i], v[i], w[i], r[i], m[i], area[i], forcing, 0.0, 0.0, 0.0)
