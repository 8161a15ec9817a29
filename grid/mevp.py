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
At a fixed point ``u^{p+1} = u^p`` this is the Picard step's equation (``grid.elliptical``'s
rows); the iteration count is fixed (no stopping test, as in the three codes). The stresses carry
over from one time step to the next (the models' initial guess). ``sigma1 = s11 + s22``,
``sigma2 = s11 - s22`` at centres and s12 at corners are stepped as the models step them.

What does not change within a step (the corners' stencils, the strength, the faces' mass and
concentration, the cross faces) is computed once before the iterations, so an iteration is
arithmetic only.
"""

from __future__ import annotations

import math

import numpy as np

from . import elliptical, forcing, kernels, momentum, rheology, walls
from .jit import kernel
from .kernels import wrap_j
from .mesh import WALL


@kernel
def solve(
    h,
    A,
    sea,
    uwater,
    vwater,
    uid,
    vid,
    u_n,
    v_n,
    u,
    v,
    tax,
    tay,
    uwu,
    vwu,
    uwv,
    vwv,
    prm,
    dt,
    alpha,
    beta,
    iterations,
    s1,
    s2,
    s12,
):
    """``iterations`` mEVP iterations of one step from the iterate (u, v) (in: the start of the
    iteration, out: the step's velocities; u_n, v_n the previous step's) and the stresses (s1 =
    s11 + s22, s2 = s11 - s22 at centres, s12 at corners; in and out). Returns the largest face
    velocity change of the last iteration, m/s."""
    nx, ny = prm.nx, prm.ny
    nyc = s12.shape[1]
    nyv = v.shape[1]
    dx = prm.dx
    # -- what the step fixes --
    P = np.zeros((nx, ny))
    for i in range(nx):
        for j in range(ny):
            if sea[i, j] != 0 and h[i, j] > prm.h_min:
                P[i, j] = rheology.strength(h[i, j], A[i, j], prm.P_star, prm.C_strength)
    # corners: the e12 stencil (coefficients over 2 dx, face indices) and 1 / (ice cells around)
    cc = np.zeros((nx + 1, nyc, 4))
    ci = np.zeros((nx + 1, nyc, 4), np.int64)
    inv_k = np.zeros((nx + 1, nyc))
    for i in range(nx + 1):
        for cj in range(nyc):
            ok, cut, cub, cvr, cvl, jt, jb, ir, il = elliptical.corner_stencil(
                i, cj, h, sea, uwater, vwater, prm
            )
            if not ok:
                continue
            k = 0
            for di, dj in ((-1, -1), (0, -1), (-1, 0), (0, 0)):
                if elliptical._cell_ice(h, sea, i + di, cj + dj, prm) == 2:
                    k += 1
            inv_k[i, cj] = 1.0 / k
            g = 0.5 / dx
            cc[i, cj, 0], cc[i, cj, 1], cc[i, cj, 2], cc[i, cj, 3] = g * cut, g * cub, g * cvr, g * cvl
            ci[i, cj, 0], ci[i, cj, 1], ci[i, cj, 2], ci[i, cj, 3] = jt, jb, ir, il
    # faces: mass, concentration, the cross faces' count
    mu_ = np.zeros((nx + 1, ny))
    au_ = np.zeros((nx + 1, ny))
    mv_ = np.zeros((nx, nyv))
    av_ = np.zeros((nx, nyv))
    for i in range(nx + 1):
        for j in range(ny):
            if uid[i, j] >= 0:
                mu_[i, j], au_[i, j] = elliptical.face_state(0, i, j, h, A, prm)
    for i in range(nx):
        for j in range(nyv):
            if vid[i, j] >= 0:
                mv_[i, j], av_[i, j] = elliptical.face_state(1, i, j, h, A, prm)
    # the cross faces of each face (the four v faces of a u face, the four u faces of a v face):
    # clamped indices and weights 1 / (active ones), 0 for the inactive or absent
    xu_i = np.zeros((nx + 1, ny, 4), np.int64)
    xu_j = np.zeros((nx + 1, ny, 4), np.int64)
    xu_w = np.zeros((nx + 1, ny, 4))
    xv_i = np.zeros((nx, nyv, 4), np.int64)
    xv_j = np.zeros((nx, nyv, 4), np.int64)
    xv_w = np.zeros((nx, nyv, 4))
    for kind in range(2):
        imax = nx + 1 if kind == 0 else nx
        jmax = ny if kind == 0 else nyv
        for i in range(imax):
            for j in range(jmax):
                if (uid[i, j] if kind == 0 else vid[i, j]) < 0:
                    continue
                cnt = 0
                for q in range(4):
                    fi, fj, ok = elliptical._cross(kind, i, j, q, prm)
                    act = ok and (vid[fi, fj] if kind == 0 else uid[fi, fj]) >= 0
                    if kind == 0:
                        xu_i[i, j, q], xu_j[i, j, q], xu_w[i, j, q] = fi, fj, 1.0 if act else 0.0
                    else:
                        xv_i[i, j, q], xv_j[i, j, q], xv_w[i, j, q] = fi, fj, 1.0 if act else 0.0
                    cnt += 1 if act else 0
                for q in range(4):
                    if cnt > 0:
                        if kind == 0:
                            xu_w[i, j, q] /= cnt
                        else:
                            xv_w[i, j, q] /= cnt
    inv_dx = 1.0 / dx
    e12 = np.zeros((nx + 1, nyc))
    eta = np.zeros((nx, ny))
    u_new = u.copy()
    v_new = v.copy()
    inv_a = 1.0 / alpha
    inv_e2 = 1.0 / (prm.e * prm.e)
    change = 0.0
    for _ in range(iterations):
        # strain rates at the corners
        for i in range(nx + 1):
            for cj in range(nyc):
                if inv_k[i, cj] == 0.0:
                    continue
                e12[i, cj] = (
                    cc[i, cj, 0] * u[i, ci[i, cj, 0]]
                    + cc[i, cj, 1] * u[i, ci[i, cj, 1]]
                    + cc[i, cj, 2] * v[ci[i, cj, 2], cj]
                    + cc[i, cj, 3] * v[ci[i, cj, 3], cj]
                )
        # the centres' stresses
        for i in range(nx):
            for j in range(ny):
                p = P[i, j]
                if p == 0.0:
                    eta[i, j] = 0.0
                    s1[i, j] = 0.0
                    s2[i, j] = 0.0
                    continue
                jn = wrap_j(j + 1, prm)
                a = (u[i + 1, j] - u[i, j]) * inv_dx
                b = (v[i, jn] - v[i, j]) * inv_dx
                sq = 0.25 * (e12[i, j] ** 2 + e12[i + 1, j] ** 2 + e12[i, jn] ** 2 + e12[i + 1, jn] ** 2)
                ep = a + b
                em = a - b
                delta = math.sqrt(ep * ep + (em * em + 4.0 * sq) * inv_e2)
                z, et, pr = rheology.elliptical_viscosities(p, delta, prm.e, prm.k_t, prm.delta_min, prm.reg)
                eta[i, j] = et
                s1[i, j] += (2.0 * z * ep - pr - s1[i, j]) * inv_a
                s2[i, j] += (2.0 * et * em - s2[i, j]) * inv_a
        # the corners' stresses
        for i in range(nx + 1):
            for cj in range(nyc):
                k = inv_k[i, cj]
                if k == 0.0:
                    s12[i, cj] = 0.0
                    continue
                jb = wrap_j(cj - 1, prm)
                etz = 0.0
                if i > 0:
                    etz += eta[i - 1, jb] if cj > 0 or prm.periodic else 0.0
                    etz += eta[i - 1, cj] if cj < ny else 0.0
                if i < nx:
                    etz += eta[i, jb] if cj > 0 or prm.periodic else 0.0
                    etz += eta[i, cj] if cj < ny else 0.0
                s12[i, cj] += (2.0 * etz * k * e12[i, cj] - s12[i, cj]) * inv_a
        # the velocities
        change = 0.0
        for i in range(nx + 1):
            for j in range(ny):
                if uid[i, j] < 0:
                    continue
                mdt = mu_[i, j] / dt
                wp = u[i, j]
                wx = 0.0
                for q in range(4):
                    wx += xu_w[i, j, q] * v[xu_i[i, j, q], xu_j[i, j, q]]
                c = elliptical.water_coefficient(wp, wx, uwu[i, j], vwu[i, j], 0, prm)
                own, cross, rhs = elliptical.forcing_terms(
                    0, mu_[i, j], au_[i, j], c, tax[i, j], uwu[i, j], vwu[i, j], prm
                )
                div = (
                    0.5 * (s1[i, j] + s2[i, j] - s1[i - 1, j] - s2[i - 1, j])
                    + s12[i, wrap_j(j + 1, prm)]
                    - s12[i, j]
                ) * inv_dx
                w = (beta * mdt * wp + mdt * u_n[i, j] + div + rhs - cross * wx) / ((beta + 1.0) * mdt + own)
                change = max(change, abs(w - wp))
                u_new[i, j] = w
        for i in range(nx):
            for j in range(nyv):
                if vid[i, j] < 0:
                    continue
                mdt = mv_[i, j] / dt
                wp = v[i, j]
                wx = 0.0
                for q in range(4):
                    wx += xv_w[i, j, q] * u[xv_i[i, j, q], xv_j[i, j, q]]
                c = elliptical.water_coefficient(wp, wx, uwv[i, j], vwv[i, j], 1, prm)
                own, cross, rhs = elliptical.forcing_terms(
                    1, mv_[i, j], av_[i, j], c, tay[i, j], uwv[i, j], vwv[i, j], prm
                )
                jb = wrap_j(j - 1, prm)
                div = (
                    0.5 * (s1[i, j] - s2[i, j] - s1[i, jb] + s2[i, jb]) + s12[i + 1, j] - s12[i, j]
                ) * inv_dx
                w = (beta * mdt * wp + mdt * v_n[i, j] + div + rhs - cross * wx) / ((beta + 1.0) * mdt + own)
                change = max(change, abs(w - wp))
                v_new[i, j] = w
        for i in range(nx + 1):
            for j in range(ny):
                u[i, j] = u_new[i, j] if uid[i, j] >= 0 else 0.0
        for i in range(nx):
            for j in range(nyv):
                v[i, j] = v_new[i, j] if vid[i, j] >= 0 else 0.0
    return change


# -- the Mohr-Coulomb law (Eqs. 7-9) under mEVP ------------------------------------------------


@kernel
def solve_mohr_coulomb(
    rho_n,
    sea,
    uwater,
    vwater,
    ctype,
    cnx,
    cny,
    uid,
    vid,
    u_n,
    v_n,
    u,
    v,
    prm,
    dt,
    alpha,
    beta,
    iterations,
    sxx,
    syy,
    tau,
    work_p,
    work_slope,
    work_d,
    work_eta,
    work_exy,
    work_ok,
    work_kz,
    ru,
    rv,
    rho_k,
    lag_faces,
):
    """mEVP for the paper's law: the same iteration with ``sigma(u^p)`` the stress the Picard step
    of ``grid.momentum`` linearises about (Eq. 9's pressure of the continuity update of u^p, Eq. 8's
    viscosity, the coast's Coulomb or no-slip coefficient), relaxed as the elliptical stresses are:
    ``sxx, syy`` (Pa, compression positive, at centres) and ``tau`` (at corners), in and out. At a
    fixed point this is the backward-Euler step ``grid.implicit`` solves. Returns the largest face
    velocity change of the last iteration, m/s."""
    nx, ny = prm.nx, prm.ny
    nyv = v.shape[1]
    nyc = tau.shape[1]
    g = prm.h / prm.dx
    m_ref = 0.5 * prm.rho_0 * prm.h
    inv_a = 1.0 / alpha
    u_new = u.copy()
    v_new = v.copy()
    change = 0.0
    for it in range(iterations):
        if it == 0 or not lag_faces:
            kernels.face_densities(rho_n, sea, u, v, dt, prm, ru, rv)
        kernels.continuity(rho_n, sea, ru, rv, u, v, dt, prm, rho_k)
        momentum.linearise(
            rho_k,
            sea,
            u,
            v,
            uid,
            vid,
            ctype,
            cnx,
            cny,
            prm,
            work_p,
            work_slope,
            work_d,
            work_eta,
            work_exy,
            work_ok,
        )
        momentum.corner_coefficients(
            rho_k,
            sea,
            u,
            v,
            uid,
            vid,
            ctype,
            cnx,
            cny,
            prm,
            work_p,
            work_d,
            work_eta,
            work_exy,
            work_ok,
            work_kz,
        )
        for i in range(nx):
            for j in range(ny):
                s_xx, s_yy = rheology.normal_stresses(work_p[i, j], work_eta[i, j], work_d[i, j])
                sxx[i, j] += (s_xx - sxx[i, j]) * inv_a
                syy[i, j] += (s_yy - syy[i, j]) * inv_a
        for i in range(nx + 1):
            for cj in range(nyc):
                k = work_kz[i, cj]
                t = 0.0
                if k != 0.0:
                    if ctype[i, cj] == WALL:
                        t = k * walls.tangential_velocity(i, cj, cnx[i, cj], cny[i, cj], u, v, prm)
                    else:
                        jb = wrap_j(cj - 1, prm)
                        ut = u[i, cj] if cj < ny else 0.0
                        ub = u[i, jb] if cj > 0 or prm.periodic else 0.0
                        vr = v[i, cj] if i < nx else 0.0
                        vl = v[i - 1, cj] if i > 0 else 0.0
                        t = -k * (ut - ub + vr - vl)
                tau[i, cj] += (t - tau[i, cj]) * inv_a
        change = 0.0
        for kind in range(2):
            imax = nx + 1 if kind == 0 else nx
            jmax = ny if kind == 0 else nyv
            for i in range(imax):
                for j in range(jmax):
                    r = uid[i, j] if kind == 0 else vid[i, j]
                    if r < 0:
                        continue
                    if kind == 0:
                        c1i, c1j, c2i, c2j, z1i, z1j, z2i, z2j = i - 1, j, i, j, i, j, i, wrap_j(j + 1, prm)
                    else:
                        c1i, c1j, c2i, c2j, z1i, z1j, z2i, z2j = i, wrap_j(j - 1, prm), i, j, i, j, i + 1, j
                    r1 = rho_n[c1i, c1j]
                    r2 = rho_n[c2i, c2j]
                    m = forcing.face_mass(r1, r2, prm.h)
                    a = forcing.ice_fraction(r1, r2, prm.rho_0)
                    drag, turning = forcing.water_drag(a, prm.cw_cos, prm.cw_sin)
                    cor = forcing.coriolis(m, prm.f) + turning
                    wind = forcing.wind(a, prm.tau_ax if kind == 0 else prm.tau_ay)
                    wp = u[i, j] if kind == 0 else v[i, j]
                    w_old = u_n[i, j] if kind == 0 else v_n[i, j]
                    # the cross faces, weighted by the density they carry (grid.momentum._cross)
                    cross = 0.0
                    if cor != 0.0:
                        wsum = 0.0
                        cnt = 0
                        for q in range(4):
                            c, rf = momentum._cross(kind, i, j, q, uid, vid, ru, rv, prm)
                            if c >= 0:
                                wsum += rf
                                cnt += 1
                        for q in range(4):
                            c, rf = momentum._cross(kind, i, j, q, uid, vid, ru, rv, prm)
                            if c >= 0:
                                fi, fj, ok = elliptical._cross(kind, i, j, q, prm)
                                wq = rf / wsum if wsum > 0.0 else 1.0 / cnt
                                cross += wq * (v[fi, fj] if kind == 0 else u[fi, fj])
                        cross *= -cor if kind == 0 else cor
                    if kind == 0:
                        stress = g * (sxx[c2i, c2j] - sxx[c1i, c1j]) + g * (tau[z2i, z2j] - tau[z1i, z1j])
                    else:
                        stress = g * (syy[c2i, c2j] - syy[c1i, c1j]) + g * (tau[z2i, z2j] - tau[z1i, z1j])
                    mdt = m / dt
                    # a face of little ice (the pack's edge) takes a beta as large as gives it the
                    # pseudo-inertia of half a pack cell (Kimmritz et al.'s 2016 local beta): the
                    # bound gamma grows as 1 / m, the fixed point does not depend on beta
                    b = beta * max(1.0, m_ref / m)
                    w = (b * mdt * wp + mdt * w_old + wind - cross - stress) / ((b + 1.0) * mdt + drag)
                    change = max(change, abs(w - wp))
                    if kind == 0:
                        u_new[i, j] = w
                    else:
                        v_new[i, j] = w
        for i in range(nx + 1):
            for j in range(ny):
                u[i, j] = u_new[i, j] if uid[i, j] >= 0 else 0.0
        for i in range(nx):
            for j in range(nyv):
                v[i, j] = v_new[i, j] if vid[i, j] >= 0 else 0.0
    return change
