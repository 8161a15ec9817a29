"""Mohr-Coulomb viscous-plastic rheology: Eq. 8 (viscosity) and Eq. 7 (stress).

With principal strain rates e1 >= e2, ``e1 - e2 = sqrt((exx - eyy)^2 + 4 exy^2)`` and

    eta = min(P sin(phi) / (e1 - e2), eta_max)                           (Eq. 8)
    sigma_ij = P delta_ij - 2 eta (edot_ij - edot_kk delta_ij / 2)       (Eq. 7)

stress positive in compression. On the yield envelope (eta < eta_max) the principal stresses
satisfy sigma_1 - sigma_2 = (sigma_1 + sigma_2) sin(phi) (Eq. 6): the deviatoric stress has
magnitude P sin(phi) whatever the strain rate. With no deformation (e1 = e2) eta = eta_max.
"""

from __future__ import annotations

import math

from .jit import inline


@inline
def viscosity(p, exx, eyy, exy, sin_phi, eta_max):
    """Eq. 8, kg m^-1 s^-1."""
    shear = math.sqrt((exx - eyy) * (exx - eyy) + 4.0 * exy * exy)
    limit = p * sin_phi
    if limit < eta_max * shear:
        return limit / shear
    return eta_max


@inline
def stress(p, eta, exx, eyy, exy):
    """Eq. 7: ``(sigma_xx, sigma_yy, tau_xy)``, Pa."""
    half_diff = 0.5 * (exx - eyy)
    return p - 2.0 * eta * half_diff, p + 2.0 * eta * half_diff, -2.0 * eta * exy
