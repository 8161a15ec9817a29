"""The coast on the grid: what a wall corner touches, and the coefficient of its shear stress.

The coast runs along cell faces (``grid.mesh``). At a ``WALL`` corner, with ``n = (n_x, n_y)``
the wall's normal towards the land, one sea face lies beside the corner along the wall and two
sea cells touch it. The coast's tangential stress there is ``tau = K (n_x v + n_y u)`` with
(u, v) that face's velocity (east wall: ``tau_xy = K v``; the friction on the ice, ``-h tau_xy``
per unit length, opposes v), and K:

* Coulomb (the SPH walls' Eq. 26): ``K = min(mu sigma_nn / |v_t|, 2 eta_max / dx)``, sigma_nn
  the normal stress of the two cells extrapolated half a cell to the wall;
* no-slip: ``K = 2 eta_w / dx``, eta_w Eq. 8 at the wall (the wall's velocity zero half a cell
  beyond the face), computed in ``grid.momentum.corner_coefficients``.
"""

from __future__ import annotations

from .jit import inline
from .kernels import CONC_MIN, wrap_j


@inline
def tangential_velocity(i, cj, nx_, ny_, u, v, prm):
    """``n_x v + n_y u`` at wall corner (i, cj), m s^-1: the coast's shear stress is ``K`` times this."""
    if nx_ == 1:
        return v[i - 1, cj]
    if nx_ == -1:
        return -v[i, cj]
    if ny_ == 1:
        return u[i, wrap_j(cj - 1, prm)]
    return -u[i, cj]


@inline
def sea_face(i, cj, nx_, ny_, uid, vid, prm):
    """Unknown id (-1: inactive) and sign of the sea face beside a wall corner (``tau = K sign w``)."""
    if nx_ == 1:
        return vid[i - 1, cj], 1.0
    if nx_ == -1:
        return vid[i, cj], -1.0
    if ny_ == 1:
        return uid[i, wrap_j(cj - 1, prm)], 1.0
    return uid[i, cj], -1.0


@inline
def sea_cells(i, cj, nx_, ny_, prm):
    """The two sea cells beside a wall corner, and the step from each to its inner neighbour:
    ``(c1i, c1j, c2i, c2j, di, dj)``."""
    if nx_ != 0:
        ci = i - 1 if nx_ == 1 else i
        return ci, wrap_j(cj - 1, prm), ci, wrap_j(cj, prm), -nx_, 0
    cjj = cj - 1 if ny_ == 1 else cj
    return i - 1, wrap_j(cjj, prm), i, wrap_j(cjj, prm), 0, -ny_


@inline
def normal_stress(rho_k, sea, p, eta, d, ci, cj, di, dj, nx_, prm):
    """sigma_nn of cell (ci, cj) extrapolated half a cell to the wall from its inner neighbour, Pa
    (Eq. 7: ``sigma_xx = P - eta d`` at an x wall, ``sigma_yy = P + eta d`` at a y wall)."""
    s = p[ci, cj] - eta[ci, cj] * d[ci, cj] if nx_ != 0 else p[ci, cj] + eta[ci, cj] * d[ci, cj]
    ii = ci + di
    jj = cj + dj
    if ii < 0 or ii >= prm.nx:
        return s
    if prm.periodic:
        jj = jj % prm.ny
    elif jj < 0 or jj >= prm.ny:
        return s
    if sea[ii, jj] == 0 or rho_k[ii, jj] <= CONC_MIN * prm.rho_0:
        return s
    s2 = p[ii, jj] - eta[ii, jj] * d[ii, jj] if nx_ != 0 else p[ii, jj] + eta[ii, jj] * d[ii, jj]
    return s + 0.5 * (s - s2)


@inline
def extrapolate(x, sea, rho_k, ci, cj, di, dj, prm):
    """``x`` of cell (ci, cj) extrapolated half a cell to the wall from its inner neighbour (x
    itself where that neighbour is land, outside the box or holds no ice)."""
    ii = ci + di
    jj = cj + dj
    if ii < 0 or ii >= prm.nx:
        return x[ci, cj]
    if prm.periodic:
        jj = jj % prm.ny
    elif jj < 0 or jj >= prm.ny:
        return x[ci, cj]
    if sea[ii, jj] == 0 or rho_k[ii, jj] <= CONC_MIN * prm.rho_0:
        return x[ci, cj]
    return x[ci, cj] + 0.5 * (x[ci, cj] - x[ii, jj])


@inline
def coulomb_coefficient(sigma_nn, vt, mu, kmax):
    """K of the Coulomb coast, kg m^-2 s^-1: ``mu max(sigma_nn, 0) / |v_t|``, at most ``kmax =
    2 eta_max / dx`` (the no-slip coast's K at eta_max, so a wall the ice barely slides along stays
    finite), and 0 where the ice does not press on the coast."""
    limit = mu * max(sigma_nn, 0.0)
    if limit < kmax * abs(vt):
        return limit / abs(vt)
    return kmax if limit > 0.0 else 0.0
