"""Compiled loops of the grid method on its state: the layout's helpers, the unknowns of a step,
the face densities and continuity update that move the mass, and the outputs and checks of a
step. No I/O; Python (``grid.implicit``, ``grid.solver``) calls them. The linearised momentum
rows of one iteration are ``grid.momentum``'s.

Layout and names as in ``grid.mesh``: ``rho[i, j]`` on cells, ``u[i, j]`` on u faces (between
cells (i-1, j) and (i, j)), ``v[i, j]`` on v faces (between (i, j-1) and (i, j)), corners
``(i, j)`` at the cells' shared vertex. Unknowns are the velocities of the *active* faces, those
with ice on at least one side (``number_unknowns``); every other face has velocity zero.
"""

from __future__ import annotations

from typing import NamedTuple

from . import advection, eos
from .jit import inline, kernel

#: faces with less ice than this fraction of rho_0 on both sides are not solved (velocity 0)
CONC_MIN = 1e-10


class Params(NamedTuple):
    """Everything the kernels need, SI units (see ``grid.numerics``)."""

    dx: float
    h: float  # ice thickness, m
    rho_0: float
    rho_max: float
    gamma: float
    sin_phi: float
    eta_max: float
    f: float
    tau_ax: float  # N m^-2
    tau_ay: float
    cw_cos: float  # C_w cos b, kg m^-2 s^-1
    cw_sin: float
    mu: float  # coast friction
    coulomb: bool  # coast law: Coulomb (True) or no-slip
    scheme: int  # advection.UPWIND, MC, SUPERBEE
    periodic: bool
    nx: int
    ny: int


@inline
def wrap_j(j, prm):
    """Row (or v-face or corner row) j wrapped into the box when periodic in y; j itself otherwise."""
    if prm.periodic:
        return j % prm.ny
    return j


@inline
def _cell_rho(rho, sea, i, j, prm):
    """rho of cell (i, j), or -1 outside the box or on land."""
    if i < 0 or i >= prm.nx:
        return -1.0
    if prm.periodic:
        j = j % prm.ny
    elif j < 0 or j >= prm.ny:
        return -1.0
    if sea[i, j] == 0:
        return -1.0
    return rho[i, j]


# -- bookkeeping -------------------------------------------------------------------------------


@kernel
def number_unknowns(rho, uwater, vwater, prm, uid, vid):
    """Number the active faces (ice on either side, above CONC_MIN); -1 for the others."""
    lim = CONC_MIN * prm.rho_0
    n = 0
    nyv = vid.shape[1]
    for j in range(prm.ny):
        for i in range(prm.nx + 1):
            uid[i, j] = -1
            if uwater[i, j] and max(rho[i - 1, j], rho[i, j]) > lim:
                uid[i, j] = n
                n += 1
    for j in range(nyv):
        for i in range(prm.nx):
            vid[i, j] = -1
            if vwater[i, j] and max(rho[i, wrap_j(j - 1, prm)], rho[i, j % prm.ny]) > lim:
                vid[i, j] = n
                n += 1
    return n


@kernel
def scatter(x, uid, vid, u, v):
    """Face velocities from the unknown vector (zero on inactive faces)."""
    for i in range(uid.shape[0]):
        for j in range(uid.shape[1]):
            k = uid[i, j]
            u[i, j] = x[k] if k >= 0 else 0.0
    for i in range(vid.shape[0]):
        for j in range(vid.shape[1]):
            k = vid[i, j]
            v[i, j] = x[k] if k >= 0 else 0.0


@kernel
def gather(u, v, uid, vid, x):
    for i in range(uid.shape[0]):
        for j in range(uid.shape[1]):
            if uid[i, j] >= 0:
                x[uid[i, j]] = u[i, j]
    for i in range(vid.shape[0]):
        for j in range(vid.shape[1]):
            if vid[i, j] >= 0:
                x[vid[i, j]] = v[i, j]


# -- continuity -------------------------------------------------------------------------------


@kernel
def face_densities(rho, sea, u, v, dt, prm, ru, rv):
    """rho at every face for the flux of velocities (u, v) over dt (``grid.advection``)."""
    c = dt / prm.dx
    for j in range(prm.ny):
        for i in range(prm.nx + 1):
            w = u[i, j]
            if w >= 0.0:
                uu, up, dn = (
                    _cell_rho(rho, sea, i - 2, j, prm),
                    _cell_rho(rho, sea, i - 1, j, prm),
                    _cell_rho(rho, sea, i, j, prm),
                )
            else:
                uu, up, dn = (
                    _cell_rho(rho, sea, i + 1, j, prm),
                    _cell_rho(rho, sea, i, j, prm),
                    _cell_rho(rho, sea, i - 1, j, prm),
                )
            ru[i, j] = _face(uu, up, dn, abs(w) * c, prm.scheme)
    for j in range(rv.shape[1]):
        for i in range(prm.nx):
            w = v[i, j]
            if w >= 0.0:
                uu, up, dn = (
                    _cell_rho(rho, sea, i, j - 2, prm),
                    _cell_rho(rho, sea, i, j - 1, prm),
                    _cell_rho(rho, sea, i, j, prm),
                )
            else:
                uu, up, dn = (
                    _cell_rho(rho, sea, i, j + 1, prm),
                    _cell_rho(rho, sea, i, j, prm),
                    _cell_rho(rho, sea, i, j - 1, prm),
                )
            rv[i, j] = _face(uu, up, dn, abs(w) * c, prm.scheme)


@inline
def _face(uu, up, dn, courant, scheme):
    if up < 0.0 or dn < 0.0:  # a wall: no flux, any value
        return 0.0
    if uu < 0.0:
        uu = up
    return advection.face_value(uu, up, dn, courant, scheme)


@kernel
def continuity(rho_n, sea, ru, rv, u, v, dt, prm, out):
    """``rho_n - dt/dx div(rho_f w)`` on every sea cell (land stays 0)."""
    c = dt / prm.dx
    for i in range(prm.nx):
        for j in range(prm.ny):
            if sea[i, j] == 0:
                out[i, j] = 0.0
                continue
            jn = wrap_j(j + 1, prm)
            div = ru[i + 1, j] * u[i + 1, j] - ru[i, j] * u[i, j] + rv[i, jn] * v[i, jn] - rv[i, j] * v[i, j]
            out[i, j] = rho_n[i, j] - c * div


@kernel
def outflow_courant(u, v, sea, dt, prm):
    """Largest sum over a cell of its outflow Courant numbers (positivity needs <= 1)."""
    worst = 0.0
    c = dt / prm.dx
    for i in range(prm.nx):
        for j in range(prm.ny):
            if sea[i, j] == 0:
                continue
            jn = wrap_j(j + 1, prm)
            out = max(u[i + 1, j], 0.0) - min(u[i, j], 0.0) + max(v[i, jn], 0.0) - min(v[i, j], 0.0)
            worst = max(worst, out * c)
    return worst


# -- checks and outputs ----------------------------------------------------------------------------


@kernel
def cell_velocities(u, v, rho, ru, rv, prm, uc, vc):
    """Face velocities averaged to cell centres, each pair weighted by the density its faces
    carry (as Coriolis weighs the cross faces, ``grid.momentum._cross``; equal weights in uniform
    ice); zero where a cell holds no ice."""
    for i in range(prm.nx):
        for j in range(prm.ny):
            if rho[i, j] > 0.0:
                jn = wrap_j(j + 1, prm)
                uc[i, j] = _weighted(u[i, j], ru[i, j], u[i + 1, j], ru[i + 1, j])
                vc[i, j] = _weighted(v[i, j], rv[i, j], v[i, jn], rv[i, jn])
            else:
                uc[i, j] = 0.0
                vc[i, j] = 0.0


@inline
def _weighted(a, wa, b, wb):
    if wa + wb > 0.0:
        return (wa * a + wb * b) / (wa + wb)
    return 0.5 * (a + b)


@kernel
def pressures(rho, prm, out):
    for i in range(prm.nx):
        for j in range(prm.ny):
            out[i, j] = eos.pressure(rho[i, j], prm.gamma, prm.rho_0, prm.rho_max)


@kernel
def max_speed(u, v):
    s = 0.0
    for x in u.ravel():
        s = max(s, abs(x))
    for x in v.ravel():
        s = max(s, abs(x))
    return s
