"""The modified EVP solver (Bouillon et al. 2013; Kimmritz et al. 2015) of one time step: the
whole iteration in one compiled kernel.

mEVP is a pseudo-time iteration towards the backward-Euler VP step (docs/rheology.md has the
codes' forms). With p the iteration, n the time level and ``sigma(u)`` the VP stress of
``grid.elliptical`` at velocity u::

    sigma^{p+1} = sigma^p + (sigma(u^p) - sigma^p) / alpha                  (centres and corners)
    (beta + 1) m/dt u^{p+1} + a c cos(b) u^{p+1}
        = beta m/dt u^p + m/dt u^n + div sigma^{p+1} + R(u^p)

MITgcm's form (seaice_evp.F: ``m (beta + 1)/dt`` and the water drag in the denominator) and
CICE's (``cca = (brlx + 1) m/dt + vrel cosw``): the drag along the face implicit with its
coefficient ``c`` lagged at u^p, Coriolis and the drag's turning R from the cross faces of u^p.
At a fixed point ``u^{p+1} = u^p`` this is the Picard step's equation; the iteration count is
fixed (no stopping test, as in the three codes). The stresses carry over from one time step to
the next (the models' initial guess). ``sigma1 = s11 + s22``, ``sigma2 = s11 - s22`` at centres
and s12 at corners are stepped as the models step them.
"""

from __future__ import annotations

from . import elliptical
from .jit import kernel
from .kernels import wrap_j


@kernel
def solve(h, A, sea, uwater, vwater, uid, vid, u_n, v_n, u, v, tax, tay, uwu, vwu, uwv, vwv, prm, dt,
          alpha, beta, iterations, s1, s2, s12, P, zeta, eta, P_r, e11, e22, e12, cok, eta_z, u_new, v_new):
    """``iterations`` mEVP iterations of one step from the iterate (u, v) (in: u_n, v_n; out: the
    step's velocities) and the stresses (s1 = s11 + s22, s2 = s11 - s22 at centres, s12 at corners;
    in and out). Returns the largest face velocity change of the last iteration, m/s."""
    dx = prm.dx
    change = 0.0
    inv_a = 1.0 / alpha
    for _ in range(iterations):
        elliptical.viscosities(h, A, sea, uwater, vwater, u, v, prm, P, zeta, eta, P_r, e11, e22, e12, cok, eta_z)
        for i in range(prm.nx):
            for j in range(prm.ny):
                if zeta[i, j] == 0.0 and P_r[i, j] == 0.0:
                    s1[i, j] = 0.0
                    s2[i, j] = 0.0
                    continue
                ep = e11[i, j] + e22[i, j]
                em = e11[i, j] - e22[i, j]
                s1[i, j] += (2.0 * zeta[i, j] * ep - P_r[i, j] - s1[i, j]) * inv_a
                s2[i, j] += (2.0 * eta[i, j] * em - s2[i, j]) * inv_a
        for i in range(s12.shape[0]):
            for j in range(s12.shape[1]):
                if cok[i, j] == 0:
                    s12[i, j] = 0.0
                else:
                    s12[i, j] += (2.0 * eta_z[i, j] * e12[i, j] - s12[i, j]) * inv_a
        change = 0.0
        for kind in range(2):
            imax = prm.nx + 1 if kind == 0 else prm.nx
            jmax = prm.ny if kind == 0 else vid.shape[1]
            for i in range(imax):
                for j in range(jmax):
                    r = uid[i, j] if kind == 0 else vid[i, j]
                    if r < 0:
                        continue
                    m, a = elliptical.face_state(kind, i, j, h, A, prm)
                    wp = u[i, j] if kind == 0 else v[i, j]
                    wx, cnt = elliptical.cross_mean(kind, i, j, uid, vid, u, v, prm)
                    uw = uwu[i, j] if kind == 0 else uwv[i, j]
                    vw = vwu[i, j] if kind == 0 else vwv[i, j]
                    c = elliptical.water_coefficient(wp, wx, uw, vw, kind, prm)
                    tau = tax[i, j] if kind == 0 else tay[i, j]
                    own, cross, rhs = elliptical.forcing_terms(kind, m, a, c, tau, uw, vw, prm)
                    if kind == 0:
                        div = (0.5 * (s1[i, j] + s2[i, j]) - 0.5 * (s1[i - 1, j] + s2[i - 1, j])
                               + s12[i, wrap_j(j + 1, prm)] - s12[i, j]) / dx
                        w_old = u_n[i, j]
                    else:
                        jb = wrap_j(j - 1, prm)
                        div = (0.5 * (s1[i, j] - s2[i, j]) - 0.5 * (s1[i, jb] - s2[i, jb])
                               + s12[i + 1, j] - s12[i, j]) / dx
                        w_old = v_n[i, j]
                    w = (beta * m / dt * wp + m / dt * w_old + div + rhs - cross * wx) / (
                        (beta + 1.0) * m / dt + own)
                    change = max(change, abs(w - wp))
                    if kind == 0:
                        u_new[i, j] = w
                    else:
                        v_new[i, j] = w
        for i in range(u.shape[0]):
            for j in range(u.shape[1]):
                u[i, j] = u_new[i, j] if uid[i, j] >= 0 else 0.0
        for i in range(v.shape[0]):
            for j in range(v.shape[1]):
                v[i, j] = v_new[i, j] if vid[i, j] >= 0 else 0.0
    return change
