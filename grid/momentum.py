"""Compiled loops of one iteration of the grid's implicit step: the linearised momentum rows.

One iteration linearises the step's equations about the iterate w^k = (u^k, v^k) (see
``grid.implicit`` for the scheme) and assembles, for each active face, one row of

    M/dt (w - w_n) = -h (div sigma)  + Coriolis + a (tau_a + water drag),

the whole right-hand side implicit in w^{k+1}: the pressure ``P^k + c^2 (rho^{k+1} - rho^k)``
through the continuity equation, the viscous-plastic stress of Eq. 7 with the viscosities of
Eq. 8 from w^k, the coast's tangential stress with its coefficient from w^k (``grid.walls``),
Coriolis and the water drag as they are (linear). Three kernels, in the order ``grid.implicit``
calls them: :func:`linearise` (pressure, its slope, strain rates and viscosities about w^k),
:func:`corner_coefficients` (the shear stress's coefficient at every corner) and :func:`assemble`
(the rows, each a sum of named terms). Layout and names as in ``grid.kernels``.
"""

from __future__ import annotations

import numpy as np

from . import eos, forcing, rheology, walls
from .jit import inline, kernel
from .kernels import wrap_j
from .mesh import INTERIOR, TIP, WALL

#: below (1 - this) rho_0 the pressure's linearisation uses no slope (the pressure is zero there)
SLOPE_BAND = 0.02
#: the slope is taken no steeper than at this fraction of the way from rho_0 to rho_max (only an
#: iterate overshooting towards rho_max gets there; at convergence the slope does not matter)
SLOPE_CAP = 0.9


# -- strain rates, viscosities, coast coefficients about the iterate -------------------------------

@kernel
def linearise(rho_k, sea, u, v, uid, vid, ctype, cnx, cny, prm, p, slope, d, eta, exy, exy_ok):
    """Pressure, its slope, ``d = exx - eyy`` and eta (Eq. 8) on cells, and the shear strain rate
    on corners, at the iterate (u, v) whose continuity gives ``rho_k``.

    ``exy_ok`` marks corners where the shear strain rate is defined: interior corners whose four
    faces are active, and, with the no-slip coast, wall and tip corners (the wall's velocity zero
    half a cell beyond the last face). At a Coulomb wall the ice slides: no strain rate there.
    """
    dx = prm.dx
    nyc = ctype.shape[1]
    for i in range(prm.nx + 1):
        for cj in range(nyc):
            exy[i, cj] = 0.0
            exy_ok[i, cj] = 0
            t = ctype[i, cj]
            jb = wrap_j(cj - 1, prm)
            if t == INTERIOR:
                if uid[i, jb] < 0 or uid[i, cj] < 0 or vid[i - 1, cj] < 0 or vid[i, cj] < 0:
                    continue
                exy[i, cj] = 0.5 * (u[i, cj] - u[i, jb] + v[i, cj] - v[i - 1, cj]) / dx
                exy_ok[i, cj] = 1
            elif prm.coulomb:
                continue
            elif t == WALL:
                vt = walls.tangential_velocity(i, cj, cnx[i, cj], cny[i, cj], u, v, prm)
                exy[i, cj] = -vt / dx
                exy_ok[i, cj] = 1
            elif t == TIP:
                # wall faces hold zero velocity, so the plain differences are the no-slip ones
                ut = u[i, cj] if cj < prm.ny or prm.periodic else 0.0
                ub = u[i, jb] if cj > 0 or prm.periodic else 0.0
                vr = v[i, cj] if i < prm.nx else 0.0
                vl = v[i - 1, cj] if i > 0 else 0.0
                exy[i, cj] = 0.5 * (ut - ub + vr - vl) / dx
                exy_ok[i, cj] = 1
    cap = prm.rho_0 + 0.999 * (prm.rho_max - prm.rho_0)
    slope_cap = prm.rho_0 + SLOPE_CAP * (prm.rho_max - prm.rho_0)
    for i in range(prm.nx):
        for j in range(prm.ny):
            p[i, j] = 0.0
            slope[i, j] = 0.0
            d[i, j] = 0.0
            eta[i, j] = 0.0
            if sea[i, j] == 0:
                continue
            r = min(rho_k[i, j], cap)
            p[i, j] = eos.pressure(r, prm.gamma, prm.rho_0, prm.rho_max)
            if r > (1.0 - SLOPE_BAND) * prm.rho_0:
                slope[i, j] = eos.slope(min(r, slope_cap), prm.gamma, prm.rho_0, prm.rho_max)
            jn = wrap_j(j + 1, prm)
            d[i, j] = (u[i + 1, j] - u[i, j] - v[i, jn] + v[i, j]) / dx
            s = 0.0
            k = 0
            for ci, cj in ((i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)):
                cj = wrap_j(cj, prm)
                if exy_ok[ci, cj]:
                    s += exy[ci, cj]
                    k += 1
            e2 = (2.0 * s / k) ** 2 if k > 0 else 0.0
            eta[i, j] = rheology.viscosity(p[i, j], d[i, j], e2, prm.sin_phi, prm.eta_max)


@kernel
def corner_coefficients(rho_k, sea, u, v, uid, vid, ctype, cnx, cny, prm, p, d, eta, exy, exy_ok, kz):
    """The shear stress of every corner as ``tau = -kz (du/dy + dv/dx)`` (interior, tip) or
    ``tau = kz (n_x v_t + n_y u_t)`` (wall): ``kz = eta_z / dx`` from Eq. 8 at the corner, or the
    coast's coefficient ``K`` (Coulomb: ``min(mu sigma_nn / |v_t|, 2 eta_max / dx)``; no-slip:
    ``2 eta_w / dx``; ``grid.walls``). Zero where the corner carries no stress."""
    dx = prm.dx
    kmax = 2.0 * prm.eta_max / dx
    for i in range(prm.nx + 1):
        for cj in range(ctype.shape[1]):
            kz[i, cj] = 0.0
            t = ctype[i, cj]
            if t == INTERIOR or (t == TIP and not prm.coulomb):
                if not exy_ok[i, cj]:
                    continue
                ps = 0.0
                ds = 0.0
                k = 0
                for ci, cc in ((i - 1, cj - 1), (i, cj - 1), (i - 1, cj), (i, cj)):
                    if ci < 0 or ci >= prm.nx:
                        continue
                    if not prm.periodic and (cc < 0 or cc >= prm.ny):
                        continue
                    cc = wrap_j(cc, prm)
                    if sea[ci, cc]:
                        ps += p[ci, cc]
                        ds += d[ci, cc]
                        k += 1
                e = 2.0 * exy[i, cj]
                dd = ds / k
                kz[i, cj] = rheology.viscosity(ps / k, dd, e * e, prm.sin_phi, prm.eta_max) / dx
            elif t == WALL:
                nx_ = cnx[i, cj]
                ny_ = cny[i, cj]
                if walls.sea_face(i, cj, nx_, ny_, uid, vid, prm)[0] < 0:
                    continue
                vt = walls.tangential_velocity(i, cj, nx_, ny_, u, v, prm)
                c1i, c1j, c2i, c2j, di, dj = walls.sea_cells(i, cj, nx_, ny_, prm)
                if prm.coulomb:
                    s = 0.5 * (walls.normal_stress(rho_k, sea, p, eta, d, c1i, c1j, di, dj, nx_, prm)
                               + walls.normal_stress(rho_k, sea, p, eta, d, c2i, c2j, di, dj, nx_, prm))
                    kz[i, cj] = walls.coulomb_coefficient(s, vt, prm.mu, kmax)
                else:
                    pw = 0.5 * (walls.extrapolate(p, sea, rho_k, c1i, c1j, di, dj, prm)
                                + walls.extrapolate(p, sea, rho_k, c2i, c2j, di, dj, prm))
                    dw = 0.5 * (d[c1i, c1j] + d[c2i, c2j])
                    e = 2.0 * vt / dx
                    eta_w = rheology.viscosity(max(pw, 0.0), dw, e * e, prm.sin_phi, prm.eta_max)
                    kz[i, cj] = 2.0 * eta_w / dx


# -- the linear system: each row a sum of named terms ------------------------------------------------

@kernel
def assemble(rho_n, rho_k, sea, ru, rv, u_n, v_n, uk, vk, uid, vid, ctype, cnx, cny, prm, dt, n,
             p, slope, d, eta, kz):
    """The linear system of one iteration, rows scaled by their diagonal.

    Returns ``(rows, cols, vals, b, diag)`` (COO, duplicates summed by the caller's conversion).
    For an active u face between cells L and R, with corners B (below) and T (above)::

        (M/dt + a C_w cos b) u - (M f + a C_w sin b) v_bar
            + h/dx (sigma_xx,R - sigma_xx,L) + h/dx (tau_T - tau_B) = M/dt u_n + a tau_ax

    and the same for v faces with ``+ (M f + a C_w sin b) u_bar``, ``tau_ay`` and
    ``h/dx (tau_right - tau_left) + h/dx (sigma_yy,top - sigma_yy,bottom)``. ``M`` and ``a`` (the
    ice-covered fraction, ``grid.forcing``) come from rho_n; v_bar is the mean of the active v
    faces around the u face. In a cell, ``sigma = P^{k+1} I - eta_k (...)`` with
    ``P^{k+1} = P_k + slope_k (rho^{k+1} - rho_k)`` and ``rho^{k+1} - rho_k = -dt/dx sum_faces
    (+-) rho_f (w^{k+1} - w^k)``: the pressure is implicit through the continuity equation.
    """
    cap = 24 * n + 1
    rows = np.empty(cap, np.int64)
    cols = np.empty(cap, np.int64)
    vals = np.empty(cap, np.float64)
    b = np.zeros(n)
    diag = np.zeros(n)
    nnz = 0
    g = prm.h / prm.dx
    nyv = vid.shape[1]
    for kind in range(2):
        imax = prm.nx + 1 if kind == 0 else prm.nx
        jmax = prm.ny if kind == 0 else nyv
        for i in range(imax):
            for j in range(jmax):
                r = uid[i, j] if kind == 0 else vid[i, j]
                if r < 0:
                    continue
                c1i, c1j, c2i, c2j, z1i, z1j, z2i, z2j = _stencil(kind, i, j, prm)
                r1 = rho_n[c1i, c1j]
                r2 = rho_n[c2i, c2j]
                m = forcing.face_mass(r1, r2, prm.h)
                a = forcing.ice_fraction(r1, r2, prm.rho_0)
                w_n = u_n[i, j] if kind == 0 else v_n[i, j]
                tau = prm.tau_ax if kind == 0 else prm.tau_ay
                drag, turning = forcing.water_drag(a, prm.cw_cos, prm.cw_sin)
                # inertia + water drag on the face's own velocity = inertia of w_n + wind ...
                nnz = _own_face_term(r, _inertia(m, dt), drag, w_n, forcing.wind(a, tau),
                                     rows, cols, vals, nnz, diag, b)
                # ... + Coriolis and the water drag's turning, on the cross faces ...
                nnz = _cross_face_term(kind, i, j, r, forcing.coriolis(m, prm.f) + turning, uid, vid, ru, rv,
                                       prm, rows, cols, vals, nnz)
                # ... + the normal stress of the two cells ...
                nnz = _normal_stress_term(kind, r, c1i, c1j, -g, uid, vid, ru, rv, uk, vk, p, slope, eta, dt,
                                          prm, rows, cols, vals, nnz, diag, b)
                nnz = _normal_stress_term(kind, r, c2i, c2j, g, uid, vid, ru, rv, uk, vk, p, slope, eta, dt,
                                          prm, rows, cols, vals, nnz, diag, b)
                # ... + the shear stress of the two corners.
                nnz = _shear_stress_term(r, z1i, z1j, -g, kz, ctype, cnx, cny, uid, vid, prm,
                                         rows, cols, vals, nnz, diag)
                nnz = _shear_stress_term(r, z2i, z2j, g, kz, ctype, cnx, cny, uid, vid, prm,
                                         rows, cols, vals, nnz, diag)
    for q in range(nnz):
        vals[q] /= diag[rows[q]]
    for r in range(n):
        b[r] /= diag[r]
    return rows[:nnz], cols[:nnz], vals[:nnz], b, diag


@inline
def _stencil(kind, i, j, prm):
    """The two cells beside face (i, j) (L, R of a u face; bottom, top of a v face) and the two
    corners at its ends (B, T; left, right): ``(c1i, c1j, c2i, c2j, z1i, z1j, z2i, z2j)``."""
    if kind == 0:
        return i - 1, j, i, j, i, j, i, wrap_j(j + 1, prm)
    return i, wrap_j(j - 1, prm), i, j, i, j, i + 1, j


@inline
def _inertia(m, dt):
    """``M/dt``, kg m^-2 s^-1: backward Euler's ``M dw/dt`` is this times ``w - w_n``."""
    return m / dt


@inline
def _own_face_term(r, inertia, drag, w_n, wind, rows, cols, vals, nnz, diag, b):
    """``(M/dt + a C_w cos b) w`` on the left of row r, ``M/dt w_n + a tau_a`` on its right (N m^-2):
    the inertia, the water drag against the face's own velocity w (m s^-1), the old velocity w_n
    and the wind ``wind = a tau_a``."""
    coef = inertia + drag
    nnz = _push(rows, cols, vals, nnz, r, r, coef)
    diag[r] += coef
    b[r] += inertia * w_n + wind
    return nnz


@inline
def _cross_face_term(kind, i, j, r, cor, uid, vid, ru, rv, prm, rows, cols, vals, nnz):
    """``-cor v_bar`` in a u row, ``+cor u_bar`` in a v row, with ``cor = M f + a C_w sin b``
    (kg m^-2 s^-1: Coriolis and the water drag's turning) and the bar the mean of the active
    cross faces weighted by the density each carries (``_cross``). Nothing where cor is zero."""
    if cor == 0.0:
        return nnz
    wsum = 0.0
    cnt = 0
    for q in range(4):
        c, rf = _cross(kind, i, j, q, uid, vid, ru, rv, prm)
        if c >= 0:
            wsum += rf
            cnt += 1
    sgn = -1.0 if kind == 0 else 1.0
    for q in range(4):
        c, rf = _cross(kind, i, j, q, uid, vid, ru, rv, prm)
        if c >= 0:
            wq = rf / wsum if wsum > 0.0 else 1.0 / cnt
            nnz = _push(rows, cols, vals, nnz, r, c, sgn * cor * wq)
    return nnz


@inline
def _normal_stress_term(kind, r, ci, cj, sgn, uid, vid, ru, rv, uk, vk, p, slope, eta, dt, prm,
                        rows, cols, vals, nnz, diag, b):
    """``sgn sigma_nn`` of cell (ci, cj) in row r: sgn ``-h/dx`` for the cell behind the face,
    ``+h/dx`` for the one ahead; sigma_nn (Pa) is Eq. 7's ``sigma_xx = P - eta d`` (u rows) or
    ``sigma_yy = P + eta d`` (v rows), ``d = exx - eyy`` from the cell's four faces, eta from the
    iterate. The pressure is Newton's ``P_k + slope_k (rho^{k+1} - rho_k)``, the density change
    through the continuity equation (``-dt/dx sum_f (+-) rho_f w_f``, less its value at w^k): each
    active face gets ``sgn (lambda_f + d-sign eta / dx)``, ``lambda_f = -slope dt/dx (+-) rho_f``,
    and ``sgn (P_k - sum_f lambda_f w_f^k)`` goes to the right-hand side."""
    dx = prm.dx
    lam_scale = -slope[ci, cj] * dt / dx
    e = eta[ci, cj] / dx
    dsign = -1.0 if kind == 0 else 1.0   # sigma_xx = P - eta d, sigma_yy = P + eta d
    q0 = p[ci, cj]
    for fk, fi, fj, out, ds in _cell_faces(ci, cj, prm):
        if fk == 0:
            fid = uid[fi, fj]
            rf = ru[fi, fj]
            wk = uk[fi, fj]
        else:
            fid = vid[fi, fj]
            rf = rv[fi, fj]
            wk = vk[fi, fj]
        if fid < 0:
            continue
        lam = lam_scale * out * rf
        q0 -= lam * wk
        coef = sgn * (lam + dsign * e * ds)
        nnz = _push(rows, cols, vals, nnz, r, fid, coef)
        if fid == r:
            diag[r] += coef
    b[r] -= sgn * q0
    return nnz


@inline
def _shear_stress_term(r, zi, zj, sgn, kz, ctype, cnx, cny, uid, vid, prm, rows, cols, vals, nnz, diag):
    """``sgn tau`` of corner (zi, zj) in row r: sgn ``-h/dx`` for the corner behind, ``+h/dx`` ahead;
    ``tau = K sign w`` at a wall (``grid.walls``), ``-kz (du/dy + dv/dx)`` elsewhere, its
    coefficient kz (kg m^-2 s^-1) from ``corner_coefficients``. Nothing where kz is zero."""
    k = kz[zi, zj]
    if k == 0.0:
        return nnz
    if ctype[zi, zj] == WALL:
        c, coef = walls.sea_face(zi, zj, cnx[zi, zj], cny[zi, zj], uid, vid, prm)
        coef *= sgn * k
        nnz = _push(rows, cols, vals, nnz, r, c, coef)
        if c == r:
            diag[r] += coef
        return nnz
    jb = wrap_j(zj - 1, prm)
    for c, s in ((uid[zi, zj] if zj < uid.shape[1] else -1, 1.0),
                 (uid[zi, jb] if zj > 0 or prm.periodic else -1, -1.0),
                 (vid[zi, zj] if zi < prm.nx else -1, 1.0),
                 (vid[zi - 1, zj] if zi > 0 else -1, -1.0)):
        if c < 0:
            continue
        coef = -sgn * k * s
        nnz = _push(rows, cols, vals, nnz, r, c, coef)
        if c == r:
            diag[r] += coef
    return nnz


@inline
def _push(rows, cols, vals, nnz, r, c, a):
    rows[nnz] = r
    cols[nnz] = c
    vals[nnz] = a
    return nnz + 1


@inline
def _cell_faces(ci, cj, prm):
    """(kind, i, j, outflow sign, d-sign) of the four faces of cell (ci, cj): kind 0 u, 1 v;
    outflow +1 east/north; ``d = exx - eyy`` takes +u_E - u_W - v_N + v_S (over dx)."""
    jn = wrap_j(cj + 1, prm)
    return ((0, ci + 1, cj, 1.0, 1.0), (0, ci, cj, -1.0, -1.0), (1, ci, jn, 1.0, -1.0),
            (1, ci, cj, -1.0, 1.0))


@inline
def _cross(kind, i, j, q, uid, vid, ru, rv, prm):
    """Unknown id (-1 if inactive or absent) and carried density of the q-th cross face around a
    face: the four v faces touching u face (i, j), or the four u faces touching v face (i, j).

    Coriolis acts on the ice's velocity. Beside the free edge a face with open water on its
    upwind side has a velocity (the stress-free ice's free drift) but carries no ice: its face
    density for the flux is zero. Weighting the cross faces by the density they carry keeps such
    a face out of the mean (in uniform ice the weights are equal: the usual C-grid average); the
    plain mean slowed the whole strip through its edge cells (docs/grid.md)."""
    if kind == 0:
        ii = i - 1 if q < 2 else i
        if ii < 0 or ii >= prm.nx:
            return -1, 0.0
        jj = j if q % 2 == 0 else j + 1
        if prm.periodic:
            jj = jj % prm.ny
        return vid[ii, jj], rv[ii, jj]
    ii = i if q < 2 else i + 1
    jj = j - 1 if q % 2 == 0 else j
    if prm.periodic:
        jj = jj % prm.ny
    elif jj < 0 or jj >= prm.ny:
        return -1, 0.0
    return uid[ii, jj], ru[ii, jj]
