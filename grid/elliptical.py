"""Compiled loops of the elliptical viscous-plastic law on the C grid (Hibler 1979, with the
tensile factor and the replacement pressure; ``grid.rheology`` holds the point formulas).

The state of an elliptical run: mean thickness ``h`` (m) and concentration ``A`` on cells, u on
u faces, v on v faces (layout of ``grid.mesh``). Stresses are the field's: tension positive,
vertically integrated (N m^-1); the force per unit area on the ice is ``+div sigma``::

    s11 = (zeta + eta) e11 + (zeta - eta) e22 - P_r / 2          at cell centres
    s22 = (zeta - eta) e11 + (zeta + eta) e22 - P_r / 2
    s12 = 2 eta_z e12                                            at corners

zeta, eta and P_r at centres from Delta of the centre's e11, e22 and the mean of e12^2 over its
four corners (MITgcm's average of the squares, seaice_calc_viscosities.F), eta_z the mean of the
eta of the ice cells around the corner (MITgcm's etaZ).

A corner carries shear stress only where every sea cell around it holds ice: beside open water
it is a free edge (no tangential traction, as the normal stress of an empty cell is zero), so a
uniform patch drifts freely. Where land touches a corner, the missing face velocity is the
coast's ghost ``g`` times the sea face's: ``g = -1`` no-slip (the wall's velocity zero half a cell
beyond the face: ``du/dy = 2 u / dx``, the one-cell channel of docs/rheology.md), ``g = +1``
free-slip (the difference vanishes, so does the wall's shear stress; MITgcm's masked etaZ).

The momentum rows (per face, m = rho_i h, a = A at the face, both the mean of its two cells)::

    m du/dt = div(sigma)_x + m f (v - t V_w) + a tau_ax + a c [cos b (U_w - u) - sin b (V_w - v)]
    m dv/dt = div(sigma)_y - m f (u - t U_w) + a tau_ay + a c [sin b (U_w - u) + cos b (V_w - v)]

``t = 1`` with the geostrophic sea-surface tilt (Coriolis on the ice velocity relative to the
current), ``c = rho_w C_dw |U_w - u|`` (quadratic, lagged) or ``C_w`` (linear), v at a u face the
mean of its active cross faces. ``assemble`` writes them, backward Euler with zeta, eta, P_r and
c lagged, as the Picard rows of ``grid.implicit``; ``grid.mevp`` iterates them explicitly.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import rheology
from .jit import inline, kernel
from .kernels import wrap_j
from .momentum import _push


class EllParams(NamedTuple):
    """The constants of an elliptical run's kernels, SI units."""

    dx: float
    nx: int
    ny: int
    periodic: bool
    rho_i: float  # ice density, kg m^-3
    P_star: float  # N m^-2
    C_strength: float
    e: float
    k_t: float
    delta_min: float  # s^-1
    reg: int  # rheology.REG_*
    f: float
    cos_b: float
    sin_b: float
    quadratic: bool  # water drag rho_w C_dw |U_w - u| (True) or C_w (False)
    cdw: float  # rho_w C_dw, kg m^-3
    C_w: float  # kg m^-2 s^-1 (linear drag)
    ghost: float  # -1 no-slip, +1 free-slip
    tilt: bool  # geostrophic sea-surface tilt
    h_min: float  # m: a cell with less ice is open water


@inline
def _cell_ice(h, sea, i, j, prm):
    """0 outside the box or on land, 1 open water, 2 a cell holding ice."""
    if i < 0 or i >= prm.nx:
        return 0
    if prm.periodic:
        j = j % prm.ny
    elif j < 0 or j >= prm.ny:
        return 0
    if sea[i, j] == 0:
        return 0
    return 2 if h[i, j] > prm.h_min else 1


@inline
def _ghost_pair(a_wet, b_wet, g):
    """Coefficients of ``a - b`` where the face missing on land takes g times the other's value."""
    if a_wet and b_wet:
        return 1.0, -1.0
    if a_wet:
        return 1.0 - g, 0.0
    if b_wet:
        return 0.0, g - 1.0
    return 0.0, 0.0


@inline
def corner_stencil(i, cj, h, sea, uwater, vwater, prm):
    """Whether corner (i, cj) carries shear stress, and ``e12 = (cut u[i, jt] + cub u[i, jb] +
    cvr v[ir, cj] + cvl v[il, cj]) / (2 dx)``: ``(ok, cut, cub, cvr, cvl, jt, jb, ir, il)`` (the
    indices clamped into the arrays where the coefficient is zero)."""
    n_sea = 0
    n_ice = 0
    for ci, cc in ((i - 1, cj - 1), (i, cj - 1), (i - 1, cj), (i, cj)):
        k = _cell_ice(h, sea, ci, cc, prm)
        if k > 0:
            n_sea += 1
        if k == 2:
            n_ice += 1
    if n_sea == 0 or n_ice < n_sea:
        return False, 0.0, 0.0, 0.0, 0.0, 0, 0, 0, 0
    jt = cj
    jb = cj - 1
    if prm.periodic:
        jt = jt % prm.ny
        jb = jb % prm.ny
        t_wet = uwater[i, jt] != 0
        b_wet = uwater[i, jb] != 0
    else:
        t_wet = jt < prm.ny and uwater[i, min(jt, prm.ny - 1)] != 0
        b_wet = jb >= 0 and uwater[i, max(jb, 0)] != 0
        jt = min(jt, prm.ny - 1)
        jb = max(jb, 0)
    r_wet = i < prm.nx and vwater[min(i, prm.nx - 1), cj] != 0
    l_wet = i > 0 and vwater[max(i - 1, 0), cj] != 0
    cut, cub = _ghost_pair(t_wet, b_wet, prm.ghost)
    cvr, cvl = _ghost_pair(r_wet, l_wet, prm.ghost)
    return True, cut, cub, cvr, cvl, jt, jb, min(i, prm.nx - 1), max(i - 1, 0)


@kernel
def viscosities(h, A, sea, uwater, vwater, u, v, prm, P, zeta, eta, P_r, e11, e22, e12, cok, eta_z):
    """Strength, strain rates, zeta, eta, P_r at the ice cells and e12, eta_z at the corners of
    the velocities (u, v) (zero elsewhere; ``cok`` marks the corners that carry shear stress)."""
    dx = prm.dx
    nyc = e12.shape[1]
    for i in range(prm.nx + 1):
        for cj in range(nyc):
            ok, cut, cub, cvr, cvl, jt, jb, ir, il = corner_stencil(i, cj, h, sea, uwater, vwater, prm)
            cok[i, cj] = 1 if ok else 0
            e12[i, cj] = 0.0
            if ok:
                e12[i, cj] = 0.5 * (cut * u[i, jt] + cub * u[i, jb] + cvr * v[ir, cj] + cvl * v[il, cj]) / dx
    for i in range(prm.nx):
        for j in range(prm.ny):
            P[i, j] = 0.0
            zeta[i, j] = 0.0
            eta[i, j] = 0.0
            P_r[i, j] = 0.0
            e11[i, j] = 0.0
            e22[i, j] = 0.0
            if sea[i, j] == 0 or h[i, j] <= prm.h_min:
                continue
            jn = wrap_j(j + 1, prm)
            a = (u[i + 1, j] - u[i, j]) / dx
            b = (v[i, jn] - v[i, j]) / dx
            e11[i, j] = a
            e22[i, j] = b
            s = e12[i, j] ** 2 + e12[i + 1, j] ** 2 + e12[i, jn] ** 2 + e12[i + 1, jn] ** 2
            delta = rheology.deformation(a, b, 0.25 * s, prm.e)
            p = rheology.strength(h[i, j], A[i, j], prm.P_star, prm.C_strength)
            z, et, pr = rheology.elliptical_viscosities(p, delta, prm.e, prm.k_t, prm.delta_min, prm.reg)
            P[i, j] = p
            zeta[i, j] = z
            eta[i, j] = et
            P_r[i, j] = pr
    for i in range(prm.nx + 1):
        for cj in range(nyc):
            eta_z[i, cj] = 0.0
            if cok[i, cj] == 0:
                continue
            s = 0.0
            k = 0
            for ci, cc in ((i - 1, cj - 1), (i, cj - 1), (i - 1, cj), (i, cj)):
                if _cell_ice(h, sea, ci, cc, prm) == 2:
                    s += eta[ci, wrap_j(cc, prm)]
                    k += 1
            eta_z[i, cj] = s / k


@kernel
def stresses(zeta, eta, P_r, e11, e22, e12, eta_z, s11, s22, s12):
    """The VP stress of the strain rates (N m^-1): s11, s22 at centres, s12 at corners."""
    for i in range(s11.shape[0]):
        for j in range(s11.shape[1]):
            z = zeta[i, j]
            et = eta[i, j]
            s11[i, j] = (z + et) * e11[i, j] + (z - et) * e22[i, j] - 0.5 * P_r[i, j]
            s22[i, j] = (z - et) * e11[i, j] + (z + et) * e22[i, j] - 0.5 * P_r[i, j]
    for i in range(s12.shape[0]):
        for j in range(s12.shape[1]):
            s12[i, j] = 2.0 * eta_z[i, j] * e12[i, j]


# -- the faces --------------------------------------------------------------------------------


@kernel
def number_unknowns(h, uwater, vwater, prm, uid, vid):
    """Number the active faces (a water face with ice in a cell beside it); -1 for the others."""
    n = 0
    for j in range(prm.ny):
        for i in range(prm.nx + 1):
            uid[i, j] = -1
            if uwater[i, j] and max(h[i - 1, j], h[i, j]) > prm.h_min:
                uid[i, j] = n
                n += 1
    for j in range(vid.shape[1]):
        for i in range(prm.nx):
            vid[i, j] = -1
            if vwater[i, j] and max(h[i, wrap_j(j - 1, prm)], h[i, j % prm.ny]) > prm.h_min:
                vid[i, j] = n
                n += 1
    return n


@inline
def cross_mean(kind, i, j, uid, vid, u, v, prm):
    """Mean of the active cross faces around face (i, j) (the four v faces of a u face, the four
    u faces of a v face) and their count: the other velocity component at the face."""
    s = 0.0
    k = 0
    for q in range(4):
        fi, fj, ok = _cross(kind, i, j, q, prm)
        if not ok:
            continue
        if kind == 0:
            if vid[fi, fj] >= 0:
                s += v[fi, fj]
                k += 1
        elif uid[fi, fj] >= 0:
            s += u[fi, fj]
            k += 1
    return (s / k if k > 0 else 0.0), k


@inline
def _cross(kind, i, j, q, prm):
    """Index of the q-th cross face of face (i, j), and whether it exists."""
    if kind == 0:
        ii = i - 1 if q < 2 else i
        if ii < 0 or ii >= prm.nx:
            return 0, 0, False
        jj = j if q % 2 == 0 else j + 1
        if prm.periodic:
            jj = jj % prm.ny
        return ii, jj, True
    ii = i if q < 2 else i + 1
    jj = j - 1 if q % 2 == 0 else j
    if prm.periodic:
        jj = jj % prm.ny
    elif jj < 0 or jj >= prm.ny:
        return 0, 0, False
    return ii, jj, True


@inline
def face_state(kind, i, j, h, A, prm):
    """``(m, a)`` at face (i, j): the ice mass per unit area ``rho_i h`` (kg m^-2) and the
    concentration, each the mean of the face's two cells."""
    if kind == 0:
        c1i, c1j, c2i, c2j = i - 1, j, i, j
    else:
        c1i, c1j, c2i, c2j = i, wrap_j(j - 1, prm), i, j
    return 0.5 * prm.rho_i * (h[c1i, c1j] + h[c2i, c2j]), 0.5 * (A[c1i, c1j] + A[c2i, c2j])


@inline
def water_coefficient(w, w_cross, uw, vw, kind, prm):
    """``c`` of the water drag at a face, kg m^-2 s^-1: ``rho_w C_dw |U_w - u|`` with the face's
    velocity (w along the face's normal, w_cross the other component; lagged) or ``C_w``."""
    if not prm.quadratic:
        return prm.C_w
    # the square root of the sum of squares, as MITgcm, CICE and veris write it: math.hypot's
    # guard against overflow is a library call per face and mEVP iteration, for speeds that are
    # nowhere near overflow or underflow
    if kind == 0:
        du, dv = uw - w, vw - w_cross
    else:
        du, dv = uw - w_cross, vw - w
    return prm.cdw * math.sqrt(du * du + dv * dv)


@inline
def forcing_terms(kind, m, a, c, tau, uw, vw, prm):
    """The body forces of a face's row, ``(own, cross, rhs)``: the coefficient of the face's own
    velocity (water drag along it, kg m^-2 s^-1), of the cross component (Coriolis and the drag's
    turning, with its sign for the row), and the forcing independent of the ice (wind ``a tau``,
    the drag of the current, the geostrophic tilt; N m^-2)."""
    mf, at, aw, tl = forcing_fixed(kind, m, a, tau, uw, vw, prm)
    return forcing_of_drag(kind, a, c, mf, at, aw, tl, prm)


@inline
def forcing_fixed(kind, m, a, tau, uw, vw, prm):
    """The parts of ``forcing_terms`` that the drag's coefficient c does not change, ``(m f, a tau,
    the current's direction in the drag, the tilt m f V_w or m f U_w)``: mEVP computes them once a
    step, its iterations only ``forcing_of_drag``."""
    mf = m * prm.f
    if kind == 0:
        return mf, a * tau, prm.cos_b * uw - prm.sin_b * vw, mf * vw
    return mf, a * tau, prm.sin_b * uw + prm.cos_b * vw, mf * uw


@inline
def forcing_of_drag(kind, a, c, mf, at, aw, tl, prm):
    """``forcing_terms`` of the water drag's coefficient c and the parts of ``forcing_fixed``."""
    ac = a * c
    own = ac * prm.cos_b
    cor = mf + ac * prm.sin_b
    rhs = at + ac * aw
    if kind == 0:
        if prm.tilt:
            rhs -= tl
        return own, -cor, rhs
    if prm.tilt:
        rhs += tl
    return own, cor, rhs


# -- Picard's rows ----------------------------------------------------------------------------


@kernel
def assemble(
    h,
    A,
    sea,
    uwater,
    vwater,
    uid,
    vid,
    u_n,
    v_n,
    uk,
    vk,
    tax,
    tay,
    uwu,
    vwu,
    uwv,
    vwv,
    prm,
    dt,
    n,
    zeta,
    eta,
    P_r,
    cok,
    eta_z,
):
    """The linear system of one Picard iteration about (uk, vk), rows scaled by their diagonal:
    ``(rows, cols, vals, b, diag)`` (COO, duplicates summed by the caller's conversion). zeta, eta,
    P_r, eta_z (from ``viscosities`` of the iterate) and the water drag's coefficient are lagged;
    the stress is linear in the new velocities (backward Euler), P_r on the right-hand side."""
    cap = 26 * n + 1
    rows = np.empty(cap, np.int64)
    cols = np.empty(cap, np.int64)
    vals = np.empty(cap, np.float64)
    b = np.zeros(n)
    diag = np.zeros(n)
    nnz = 0
    dx = prm.dx
    for kind in range(2):
        imax = prm.nx + 1 if kind == 0 else prm.nx
        jmax = prm.ny if kind == 0 else vid.shape[1]
        for i in range(imax):
            for j in range(jmax):
                r = uid[i, j] if kind == 0 else vid[i, j]
                if r < 0:
                    continue
                m, a = face_state(kind, i, j, h, A, prm)
                wk = uk[i, j] if kind == 0 else vk[i, j]
                wx, cnt = cross_mean(kind, i, j, uid, vid, uk, vk, prm)
                uw = uwu[i, j] if kind == 0 else uwv[i, j]
                vw = vwu[i, j] if kind == 0 else vwv[i, j]
                c = water_coefficient(wk, wx, uw, vw, kind, prm)
                own, cross, rhs = forcing_terms(
                    kind, m, a, c, tax[i, j] if kind == 0 else tay[i, j], uw, vw, prm
                )
                # inertia and the drag along the face ...
                coef = m / dt + own
                nnz = _push(rows, cols, vals, nnz, r, r, coef)
                diag[r] += coef
                b[r] += m / dt * (u_n[i, j] if kind == 0 else v_n[i, j]) + rhs
                # ... Coriolis and the drag's turning on the cross faces ...
                if cross != 0.0 and cnt > 0:
                    for q in range(4):
                        fi, fj, ok = _cross(kind, i, j, q, prm)
                        if not ok:
                            continue
                        fid = vid[fi, fj] if kind == 0 else uid[fi, fj]
                        if fid >= 0:
                            nnz = _push(rows, cols, vals, nnz, r, fid, cross / cnt)
                # ... and the stress divergence: two cells, two corners.
                if kind == 0:
                    cells = ((i - 1, j, -1.0), (i, j, 1.0))
                    corners = ((i, j, -1.0), (i, wrap_j(j + 1, prm), 1.0))
                else:
                    cells = ((i, wrap_j(j - 1, prm), -1.0), (i, j, 1.0))
                    corners = ((i, j, -1.0), (i + 1, j, 1.0))
                for ci, cj, sgn in cells:
                    nnz = _normal_stress(
                        kind,
                        r,
                        ci,
                        cj,
                        sgn / dx,
                        uid,
                        vid,
                        zeta,
                        eta,
                        P_r,
                        prm,
                        rows,
                        cols,
                        vals,
                        nnz,
                        diag,
                        b,
                    )
                for zi, zj, sgn in corners:
                    if cok[zi, zj]:
                        nnz = _shear_stress(
                            r,
                            zi,
                            zj,
                            sgn / dx,
                            h,
                            sea,
                            uwater,
                            vwater,
                            uid,
                            vid,
                            eta_z,
                            prm,
                            rows,
                            cols,
                            vals,
                            nnz,
                            diag,
                        )
    for q in range(nnz):
        vals[q] /= diag[rows[q]]
    for r in range(n):
        b[r] /= diag[r]
    return rows[:nnz], cols[:nnz], vals[:nnz], b, diag


@inline
def _normal_stress(kind, r, ci, cj, g, uid, vid, zeta, eta, P_r, prm, rows, cols, vals, nnz, diag, b):
    """``g s_nn`` of cell (ci, cj) in row r (s11 in u rows, s22 in v rows; g = +-1/dx): its
    viscous part on the left (negated: the row is ``... - div sigma = rhs``), ``-P_r / 2`` right."""
    z = zeta[ci, cj]
    et = eta[ci, cj]
    if z == 0.0 and P_r[ci, cj] == 0.0:
        return nnz
    c11 = (z + et) if kind == 0 else (z - et)  # coefficient of e11
    c22 = (z - et) if kind == 0 else (z + et)
    jn = wrap_j(cj + 1, prm)
    for fid, coef in ((uid[ci + 1, cj], c11), (uid[ci, cj], -c11), (vid[ci, jn], c22), (vid[ci, cj], -c22)):
        if fid < 0:
            continue
        a = -g * coef / prm.dx
        nnz = _push(rows, cols, vals, nnz, r, fid, a)
        if fid == r:
            diag[r] += a
    b[r] -= g * 0.5 * P_r[ci, cj]
    return nnz


@inline
def _shear_stress(r, zi, zj, g, h, sea, uwater, vwater, uid, vid, eta_z, prm, rows, cols, vals, nnz, diag):
    """``g s12`` of corner (zi, zj) in row r, ``s12 = eta_z (cut u_t + cub u_b + cvr v_r + cvl v_l) / dx``."""
    ok, cut, cub, cvr, cvl, jt, jb, ir, il = corner_stencil(zi, zj, h, sea, uwater, vwater, prm)
    k = eta_z[zi, zj] / prm.dx
    for fid, coef in ((uid[zi, jt], cut), (uid[zi, jb], cub), (vid[ir, zj], cvr), (vid[il, zj], cvl)):
        if fid < 0 or coef == 0.0:
            continue
        a = -g * k * coef
        nnz = _push(rows, cols, vals, nnz, r, fid, a)
        if fid == r:
            diag[r] += a
    return nnz


@kernel
def cell_velocities(u, v, h, prm, uc, vc):
    """Face velocities averaged to the ice cells' centres (zero in open water)."""
    for i in range(prm.nx):
        for j in range(prm.ny):
            if h[i, j] > prm.h_min:
                uc[i, j] = 0.5 * (u[i, j] + u[i + 1, j])
                vc[i, j] = 0.5 * (v[i, j] + v[i, wrap_j(j + 1, prm)])
            else:
                uc[i, j] = 0.0
                vc[i, j] = 0.0
