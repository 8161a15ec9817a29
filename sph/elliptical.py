"""Hibler's (1979) elliptical viscous-plastic law with the tensile factor k_t and the replacement
pressure (Kreyscher et al. 2000), as numba kernels inlined into the passes; the closed forms and
their sources are ``analytic.elliptical`` and docs/rheology.md.

The field's convention here: the stress ``(s11, s22, s12)`` is tension-positive and vertically
integrated, N m^-1::

    P       = P_star h exp(-C_strength (1 - A))                 (h mean thickness, A concentration)
    Delta   = sqrt((e11 + e22)^2 + e^-2 ((e11 - e22)^2 + 4 e12^2))
    zeta    = (1 + k_t) P / (2 Delta_reg),   eta = zeta / e^2,   P_r = (1 - k_t) P Delta / Delta_reg
    s11     = zeta (e11 + e22) + eta (e11 - e22) - P_r / 2,   s22 with -eta,   s12 = 2 eta e12

The passes turn it into our Mohr-Coulomb momentum's per-thickness, compression-positive stress
``sigma_ij(ours) = -s_ij k`` with the particle's ``k = rho / (rho_i h)`` (m^-1; see docs/sph.md,
"The elliptical law"), so that the symmetric divergence of Eq. 21 gives ``div(s) / (rho_i h)``.

Regularisations of Delta (``REG_*``, the names of ``analytic.elliptical``): max, sqrt, sum, tanh.
"""

from __future__ import annotations

import math

from .jit import inline

REG_MAX, REG_SQRT, REG_SUM, REG_TANH = 0, 1, 2, 3
#: the tangent's guard at rest, in units of delta_min (``tangent``)
G_FLOOR = 1e-6
#: ``analytic.elliptical.REGULARISATIONS`` in the order of ``REG_*``
REGULARISATIONS = ("max", "sqrt", "sum", "tanh")


@inline
def strength(h, A, P_star, C_strength):
    """``P = P_star h exp(-C_strength (1 - A))`` (Hibler 1979, Eq. 17), N m^-1."""
    return P_star * h * math.exp(-C_strength * (1.0 - A))


@inline
def deformation(e11, e22, e12, inv_e2):
    """Delta, s^-1 (MITgcm's form, non-negative by construction); ``inv_e2 = 1 / e^2``."""
    ep = e11 + e22
    em = e11 - e22
    return math.sqrt(ep * ep + (em * em + 4.0 * e12 * e12) * inv_e2)


@inline
def regularised(delta, delta_min, reg):
    """``(Delta_reg, dDelta_reg / dDelta)`` for the regularisation ``reg`` (``REG_*``)."""
    if reg == REG_MAX:
        if delta > delta_min:
            return delta, 1.0
        return delta_min, 0.0
    if reg == REG_SQRT:
        r = math.sqrt(delta * delta + delta_min * delta_min)
        return r, delta / r
    if reg == REG_SUM:
        return delta + delta_min, 1.0
    # tanh: delta_min / tanh(delta_min / Delta), delta_min at rest
    if delta <= 0.0:
        return delta_min, 0.0
    x = delta_min / delta
    if x > 350.0:
        return delta_min, 0.0
    s = math.sinh(x)
    return delta_min / math.tanh(x), (x / s) * (x / s)


@inline
def stress(e11, e22, e12, P, inv_e2, k_t, delta_min, reg):
    """``(s11, s22, s12, zeta, eta, Delta)``: the stress (N m^-1, tension positive), the bulk and
    shear viscosities (N s m^-1) and Delta (s^-1) at the strain rate ``(e11, e22, e12)``."""
    delta = deformation(e11, e22, e12, inv_e2)
    dreg, slope = regularised(delta, delta_min, reg)
    q = P / dreg
    zeta = 0.5 * (1.0 + k_t) * q
    eta = zeta * inv_e2
    half_pr = 0.5 * (1.0 - k_t) * q * delta
    ep = e11 + e22
    em = e11 - e22
    return zeta * ep + eta * em - half_pr, zeta * ep - eta * em - half_pr, 2.0 * eta * e12, zeta, eta, delta


@inline
def tangent(e11, e22, e12, P, inv_e2, k_t, delta_min, reg, newton):
    """The tangent ``d(s11, s22, s12) / d(e11, e22, e12)`` as nine numbers, row by row, N s m^-1.

    ``q = P / Delta_reg``, ``L = [[1 + e^-2, 1 - e^-2, 0], [1 - e^-2, 1 + e^-2, 0], [0, 0, 2 e^-2]]``:

        dsigma/de = q [(1 + k_t)/2 L - (1 - k_t)/2 (1, 1, 0) g^T] - (q / Delta_reg) r' S g^T

    (``analytic.elliptical.stress_tangent``; S = sigma / q). ``newton`` False: the secant
    ``q (1 + k_t)/2 L`` alone, the viscosities and the replacement pressure lagged (Picard).

    The guard at Delta -> 0: ``g = dDelta/de`` is the direction of the strain rate on a cone
    (the replacement pressure ``P_r ~ P Delta / delta_min`` of viscous creep is a cone about the
    rigid state) and has no limit at rest. It is kept exact down to ``Delta = G_FLOOR delta_min``
    (Newton then removes the cone's pressure of a nearly rigid pack, radially, in one
    correction) and taken as zero below, where the pressure it would act on is below
    ``G_FLOOR`` of the viscous stress scale.
    """
    delta = deformation(e11, e22, e12, inv_e2)
    dreg, slope = regularised(delta, delta_min, reg)
    q = P / dreg
    a = 0.5 * (1.0 + k_t) * q
    l1 = a * (1.0 + inv_e2)
    l2 = a * (1.0 - inv_e2)
    l3 = a * 2.0 * inv_e2
    if not newton:
        return l1, l2, 0.0, l2, l1, 0.0, 0.0, 0.0, l3
    ep = e11 + e22
    em = e11 - e22
    inv = 1.0 / delta if delta > G_FLOOR * delta_min else 0.0
    g1 = (ep + em * inv_e2) * inv
    g2 = (ep - em * inv_e2) * inv
    g3 = 4.0 * e12 * inv_e2 * inv
    b = 0.5 * (1.0 - k_t) * q
    # S = (1 + k_t)/2 L e - (1 - k_t)/2 Delta (1, 1, 0); the rank-one weight r' / Delta_reg
    c = slope / dreg
    half = 0.5 * (1.0 + k_t)
    S1 = half * ((1.0 + inv_e2) * e11 + (1.0 - inv_e2) * e22) - 0.5 * (1.0 - k_t) * delta
    S2 = half * ((1.0 - inv_e2) * e11 + (1.0 + inv_e2) * e22) - 0.5 * (1.0 - k_t) * delta
    S3 = half * 2.0 * inv_e2 * e12
    qc = q * c
    return (l1 - b * g1 - qc * S1 * g1, l2 - b * g2 - qc * S1 * g2, -b * g3 - qc * S1 * g3,
            l2 - b * g1 - qc * S2 * g1, l1 - b * g2 - qc * S2 * g2, -b * g3 - qc * S2 * g3,
            -qc * S3 * g1, -qc * S3 * g2, l3 - qc * S3 * g3)
