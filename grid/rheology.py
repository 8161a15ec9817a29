"""Mohr-Coulomb viscous-plastic rheology: Eq. 8 (viscosity) and Eq. 7 (stress), as in the SPH.

With principal strain rates e1 >= e2, ``e1 - e2 = sqrt((exx - eyy)^2 + 4 exy^2)`` and

    eta = min(P sin(phi) / (e1 - e2), eta_max)                           (Eq. 8)
    sigma_ij = P delta_ij - 2 eta (edot_ij - edot_kk delta_ij / 2)       (Eq. 7)

stress positive in compression: ``sigma_xx = P - eta (exx - eyy)``, ``sigma_yy = P + eta (exx -
eyy)``, ``tau_xy = -2 eta exy``. On the yield envelope the deviatoric stress has magnitude
``P sin(phi)`` whatever the strain rate.

One point differs from ``sph/rheology.py`` in form, not in value: with P = 0 and no deformation
the SPH returns eta_max, here 0. Both give zero stress there, but the implicit step lags the
viscosity from one iterate to the next, and a lagged eta_max would freeze stress-free ice
(open water, the free edge) that the next iterate should let move.
"""

from __future__ import annotations

import math

from .jit import inline


@inline
def viscosity(p, d, exy2, sin_phi, eta_max):
    """Eq. 8, kg m^-1 s^-1, from ``d = exx - eyy`` and ``exy2 = (2 exy)^2``."""
    limit = p * sin_phi
    if limit <= 0.0:
        return 0.0
    shear = math.sqrt(d * d + exy2)
    if limit < eta_max * shear:
        return limit / shear
    return eta_max


@inline
def normal_stresses(p, eta, d):
    """Eq. 7: ``(sigma_xx, sigma_yy)``, Pa, from ``d = exx - eyy``."""
    return p - eta * d, p + eta * d


# -- the elliptical law (Hibler 1979), with the tensile factor and the replacement pressure ------
#
# Tension-positive, vertically integrated stresses (N m^-1), as analytic/elliptical.py and the
# field's codes (docs/rheology.md): zeta = (1 + k_t) P / (2 Delta_reg), eta = zeta / e^2,
# P_r = (1 - k_t) P Delta / Delta_reg, s11 = zeta (e11 + e22) + eta (e11 - e22) - P_r / 2.

#: ``grid.elliptical``'s codes for the regularisations of Delta (analytic.elliptical's names)
REG_MAX, REG_SQRT, REG_SUM, REG_TANH = 0, 1, 2, 3
REGULARISATIONS = {"max": REG_MAX, "sqrt": REG_SQRT, "sum": REG_SUM, "tanh": REG_TANH}


@inline
def strength(h, A, P_star, C_strength):
    """``P = P* h exp(-C (1 - A))``, N m^-1, from the mean thickness h (m) and concentration A."""
    return P_star * h * math.exp(-C_strength * (1.0 - A))


@inline
def deformation(e11, e22, e12sq, e):
    """Delta, s^-1, from the cell's e11, e22 and the mean of e12^2 over its corners (MITgcm's
    average of the squares, seaice_calc_viscosities.F; e the ellipse's axis ratio)."""
    ep = e11 + e22
    em = e11 - e22
    return math.sqrt(ep * ep + (em * em + 4.0 * e12sq) / (e * e))


@inline
def regularised(delta, delta_min, reg):
    """Delta_reg, s^-1: ``max``, ``sqrt``, ``sum`` or ``tanh`` (``REG_*``; analytic.elliptical)."""
    if reg == REG_MAX:
        return max(delta, delta_min)
    if reg == REG_SQRT:
        return math.sqrt(delta * delta + delta_min * delta_min)
    if reg == REG_SUM:
        return delta + delta_min
    if delta <= 0.0:
        return delta_min
    return delta_min / math.tanh(delta_min / delta)


@inline
def elliptical_viscosities(P, delta, e, k_t, delta_min, reg):
    """``(zeta, eta, P_r)``: bulk and shear viscosities (N s m^-1) and the replacement pressure
    (Kreyscher et al. 2000; N m^-1) of strength P (N m^-1) at deformation rate delta (s^-1)."""
    dr = regularised(delta, delta_min, reg)
    zeta = (1.0 + k_t) * P / (2.0 * dr)
    return zeta, zeta / (e * e), (1.0 - k_t) * P * delta / dr
