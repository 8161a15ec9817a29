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
from numba import prange

from . import elliptical, forcing, kernels, momentum, rheology, walls
from .jit import inline, kernel, parallel
from .kernels import wrap_j
from .mesh import WALL


@parallel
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
    velocity change of the last iteration, m/s.

    An iteration is three loops over rows of cells (``numba.prange``): the corners' strain rates,
    the centres' stresses, then the corners' stresses with the faces' velocities. Every entry is
    written by the row that owns it, from the previous loop's arrays, so the bits do not depend on
    the thread count. The velocities and the corners' stresses of the iteration go to second
    buffers (the faces read the previous iterate; a v face reads the corner row above its own,
    which it computes again as that row's owner does), swapped after each iteration. What the
    land mask decides is in weights and in ``uid, vid >= 0``, selects rather than branches. The
    west and east u faces and (closed in y) the south and north v faces of the box are land
    (``grid.mesh``): zero. A select takes two values computed before it: with a load inside its
    branch, LLVM keeps the branch and the loop slows several fold."""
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
    # corners: the e12 stencil's coefficients over 2 dx (its faces u[i, jt], u[i, jb], v[i, cj],
    # v[i - 1, cj], clamped into the arrays where the coefficient is zero) and 1 / (ice cells around)
    c_ut = np.zeros((nx + 1, nyc))
    c_ub = np.zeros((nx + 1, nyc))
    c_vr = np.zeros((nx + 1, nyc))
    c_vl = np.zeros((nx + 1, nyc))
    inv_k = np.zeros((nx + 1, nyc))
    g = 0.5 / dx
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
            c_ut[i, cj], c_ub[i, cj], c_vr[i, cj], c_vl[i, cj] = g * cut, g * cub, g * cvr, g * cvl
    # faces: the momentum row's terms that the iterations do not change (grid.elliptical's rows:
    # beta m/dt, m/dt u^n, (beta + 1) m/dt, the concentration and forcing_fixed's parts) and the
    # cross faces' weights 1 / (active ones), 0 for the inactive or absent
    fu = np.zeros((10, nx + 1, ny))
    fv = np.zeros((10, nx, nyv))
    wu = np.zeros((4, nx + 1, ny))
    wv = np.zeros((4, nx, nyv))
    for kind in range(2):
        imax = nx + 1 if kind == 0 else nx
        jmax = ny if kind == 0 else nyv
        f = fu if kind == 0 else fv
        wq = wu if kind == 0 else wv
        for i in range(imax):
            for j in range(jmax):
                if (uid[i, j] if kind == 0 else vid[i, j]) < 0:
                    f[_DEN, i, j] = 1.0
                    continue
                m, a = elliptical.face_state(kind, i, j, h, A, prm)
                mdt = m / dt
                uw = uwu[i, j] if kind == 0 else uwv[i, j]
                vw = vwu[i, j] if kind == 0 else vwv[i, j]
                mf, at, aw, tl = elliptical.forcing_fixed(
                    kind, m, a, tax[i, j] if kind == 0 else tay[i, j], uw, vw, prm
                )
                f[_BM, i, j] = beta * mdt
                f[_MUN, i, j] = mdt * (u_n[i, j] if kind == 0 else v_n[i, j])
                f[_DEN, i, j] = (beta + 1.0) * mdt
                f[_A, i, j], f[_MF, i, j], f[_AT, i, j], f[_AW, i, j], f[_TL, i, j] = a, mf, at, aw, tl
                f[_UW, i, j], f[_VW, i, j] = uw, vw
                cnt = 0
                for q in range(4):
                    fi, fj, ok = elliptical._cross(kind, i, j, q, prm)
                    act = ok and (vid[fi, fj] if kind == 0 else uid[fi, fj]) >= 0
                    wq[q, i, j] = 1.0 if act else 0.0
                    cnt += 1 if act else 0
                if cnt > 0:
                    for q in range(4):
                        wq[q, i, j] /= cnt
    inv_dx = 1.0 / dx
    inv_a = 1.0 / alpha
    inv_e2 = 1.0 / (prm.e * prm.e)
    e12 = np.zeros((nx + 1, nyc))
    eta = np.zeros((nx + 2, nyc + 1))  # eta[i + 1, j + 1] of cell (i, j), a ring of zeros around
    u0, v0, s12_0 = u, v, s12
    u_b = np.empty_like(u)
    v_b = np.empty_like(v)
    s12_b = np.empty_like(s12)
    jb0 = ny - 1 if prm.periodic else 0  # the v face below row 0, the corner row below corner 0
    for _ in range(iterations):
        for r in prange(nx + 1):
            i = np.int64(r)  # prange's index is unsigned: i - 1 would be a float
            right = min(i, nx - 1)  # the v faces right and left of the corner row, clamped
            left = max(i - 1, 0)
            e12[i, 0] = _e12(i, 0, 0, jb0, right, left, u, v, c_ut, c_ub, c_vr, c_vl)
            for cj in range(1, ny):
                e12[i, cj] = _e12(i, cj, cj, cj - 1, right, left, u, v, c_ut, c_ub, c_vr, c_vl)
            if nyc > ny:
                e12[i, ny] = _e12(i, ny, ny - 1, ny - 1, right, left, u, v, c_ut, c_ub, c_vr, c_vl)
        for r in prange(nx):
            i = np.int64(r)
            # the regularisation is chosen outside the row's loop, which each branch then runs with
            # its constant: with the choice inside (one branch calls tanh) LLVM does not vectorise the
            # loop, which then costs three quarters of the iteration
            if prm.reg == rheology.REG_SUM:
                _centre_row(i, u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, rheology.REG_SUM)
            elif prm.reg == rheology.REG_MAX:
                _centre_row(i, u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, rheology.REG_MAX)
            elif prm.reg == rheology.REG_SQRT:
                _centre_row(i, u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, rheology.REG_SQRT)
            else:
                _centre_row(i, u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, rheology.REG_TANH)
            if prm.periodic:
                eta[i + 1, 0] = eta[i + 1, ny]
        for r in prange(nx + 1):
            i = np.int64(r)
            for cj in range(nyc):
                x = _s12(i, cj, s12, inv_k, eta, e12, inv_a)
                s12_b[i, cj] = x if inv_k[i, cj] != 0.0 else 0.0
            if i == 0 or i == nx:
                u_b[i, :] = 0.0
            else:
                for j in range(ny - 1):
                    u_b[i, j] = _u_face(i, j, j + 1, u, v, s1, s2, s12_b, uid, wu, fu, inv_dx, prm)
                jn = wrap_j(ny, prm)
                u_b[i, ny - 1] = _u_face(i, ny - 1, jn, u, v, s1, s2, s12_b, uid, wu, fu, inv_dx, prm)
            if i < nx:
                if prm.periodic:
                    v_b[i, 0] = _v_face(
                        i, 0, ny - 1, u, v, s1, s2, s12, s12_b, inv_k, eta, e12, vid, wv, fv, inv_dx, inv_a, prm
                    )
                else:
                    v_b[i, 0] = 0.0
                    v_b[i, ny] = 0.0
                # the wrapped row below j = 0 (periodic only) is outside the loop, whose indices then
                # run in step (a select of the wrap inside it kept it from vectorising)
                for j in range(1, ny):
                    v_b[i, j] = _v_face(
                        i, j, j - 1, u, v, s1, s2, s12, s12_b, inv_k, eta, e12, vid, wv, fv, inv_dx, inv_a, prm
                    )
        u, u_b = u_b, u
        v, v_b = v_b, v
        s12, s12_b = s12_b, s12
    # the largest change of the last iteration (u_b, v_b hold the iterate before it)
    change = 0.0
    for i in range(nx + 1):
        for j in range(ny):
            if uid[i, j] >= 0:
                change = max(change, abs(u[i, j] - u_b[i, j]))
    for i in range(nx):
        for j in range(nyv):
            if vid[i, j] >= 0:
                change = max(change, abs(v[i, j] - v_b[i, j]))
    if iterations % 2 == 1:
        u0[:] = u
        v0[:] = v
        s12_0[:] = s12
    return change


# the rows of the faces' fixed terms in ``solve``
_BM, _MUN, _DEN, _A, _MF, _AT, _AW, _TL, _UW, _VW = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9


@inline
def _e12(i, cj, jt, jb, ir, il, u, v, c_ut, c_ub, c_vr, c_vl):
    """e12 at corner (i, cj) from its faces (zero where the corner carries no shear stress)."""
    return (
        c_ut[i, cj] * u[i, jt] + c_ub[i, cj] * u[i, jb] + c_vr[i, cj] * v[ir, cj] + c_vl[i, cj] * v[il, cj]
    )


@inline
def _centre_row(i, u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, reg):
    """``_centre`` along row i of cells, with the regularisation ``reg`` (a constant)."""
    ny = prm.ny
    for j in range(ny - 1):
        _centre(i, j, j + 1, u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, reg)
    _centre(i, ny - 1, wrap_j(ny, prm), u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, reg)


@inline
def _centre(i, j, jn, u, v, e12, P, prm, inv_dx, inv_e2, inv_a, s1, s2, eta, reg):
    """One iteration of the stresses at centre (i, j) (jn the row above, wrapped), and its eta."""
    p = P[i, j]
    a = (u[i + 1, j] - u[i, j]) * inv_dx
    b = (v[i, jn] - v[i, j]) * inv_dx
    sq = 0.25 * (e12[i, j] ** 2 + e12[i + 1, j] ** 2 + e12[i, jn] ** 2 + e12[i + 1, jn] ** 2)
    ep = a + b
    em = a - b
    delta = math.sqrt(ep * ep + (em * em + 4.0 * sq) * inv_e2)
    z, et, pr = rheology.elliptical_viscosities(p, delta, prm.e, prm.k_t, prm.delta_min, reg)
    n1 = s1[i, j] + (2.0 * z * ep - pr - s1[i, j]) * inv_a
    n2 = s2[i, j] + (2.0 * et * em - s2[i, j]) * inv_a
    ice = p != 0.0
    eta[i + 1, j + 1] = et if ice else 0.0
    s1[i, j] = n1 if ice else 0.0
    s2[i, j] = n2 if ice else 0.0


@inline
def _s12(i, cj, s12, inv_k, eta, e12, inv_a):
    """One iteration of the shear stress at corner (i, cj) where it carries one (inv_k != 0),
    eta_z the mean of its ice cells' eta (the zeros of the others and of the ring add nothing)."""
    k = inv_k[i, cj]
    etz = 0.0 + eta[i, cj] + eta[i, cj + 1] + eta[i + 1, cj] + eta[i + 1, cj + 1]
    return s12[i, cj] + (2.0 * etz * k * e12[i, cj] - s12[i, cj]) * inv_a


@inline
def _u_cross(i, j, jn, u, v, w, f, prm):
    """``(v, c)`` at u face (i, j): the mean of its active cross faces and the water drag's
    coefficient at the iterate (jn the row above, wrapped)."""
    wx = 0.0
    wx += w[0, i, j] * v[i - 1, j]
    wx += w[1, i, j] * v[i - 1, jn]
    wx += w[2, i, j] * v[i, j]
    wx += w[3, i, j] * v[i, jn]
    return wx, elliptical.water_coefficient(u[i, j], wx, f[_UW, i, j], f[_VW, i, j], 0, prm)


@inline
def _v_cross(i, j, jb, u, v, w, f, prm):
    """``(u, c)`` at v face (i, j), as ``_u_cross`` (jb the row below, wrapped)."""
    wx = 0.0
    wx += w[0, i, j] * u[i, jb]
    wx += w[1, i, j] * u[i, j]
    wx += w[2, i, j] * u[i + 1, jb]
    wx += w[3, i, j] * u[i + 1, j]
    return wx, elliptical.water_coefficient(v[i, j], wx, f[_UW, i, j], f[_VW, i, j], 1, prm)


@inline
def _velocity(wp, wx, c, div, f, i, j, kind, prm):
    """A face's velocity of the next iteration: ``grid.elliptical``'s row with the water drag's
    coefficient c at the iterate (wp along the face, wx across) and ``f`` the step's fixed terms."""
    own, cross, rhs = elliptical.forcing_of_drag(
        kind, f[_A, i, j], c, f[_MF, i, j], f[_AT, i, j], f[_AW, i, j], f[_TL, i, j], prm
    )
    return (f[_BM, i, j] * wp + f[_MUN, i, j] + div + rhs - cross * wx) / (f[_DEN, i, j] + own)


@inline
def _u_face(i, j, jn, u, v, s1, s2, s12, uid, w, f, inv_dx, prm):
    """u face (i, j) of the next iteration (jn the corner row above, wrapped; 0 if inactive)."""
    wx, c = _u_cross(i, j, jn, u, v, w, f, prm)
    div = (0.5 * (s1[i, j] + s2[i, j] - s1[i - 1, j] - s2[i - 1, j]) + s12[i, jn] - s12[i, j]) * inv_dx
    x = _velocity(u[i, j], wx, c, div, f, i, j, 0, prm)
    return x if uid[i, j] >= 0 else 0.0


@inline
def _v_face(i, j, jb, u, v, s1, s2, s12, s12_new, inv_k, eta, e12, vid, w, f, inv_dx, inv_a, prm):
    """v face (i, j) of the next iteration (jb the row below, wrapped; 0 if inactive). The corner
    above it, (i + 1, j), is the next row's, computed here again."""
    wx, c = _v_cross(i, j, jb, u, v, w, f, prm)
    x = _s12(i + 1, j, s12, inv_k, eta, e12, inv_a)
    above = x if inv_k[i + 1, j] != 0.0 else 0.0
    div = (0.5 * (s1[i, j] - s2[i, j] - s1[i, jb] + s2[i, jb]) + above - s12_new[i, j]) * inv_dx
    x = _velocity(v[i, j], wx, c, div, f, i, j, 1, prm)
    return x if vid[i, j] >= 0 else 0.0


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
