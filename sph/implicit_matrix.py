"""The Newton operator of the implicit step assembled as sparse-matrix entries, for the direct
solve of each correction (``sph.linear_solver = "direct"``, ``sph.implicit_direct``).

The operator of ``sph.implicit_operator`` at the linearisation point held in ``co``,

    ``A_k = I - dt (-m D T G + B)``,

as a product of three sparse factors and the local blocks, with the velocities interleaved
(``(u_0, v_0, u_1, v_1, ...)``: unknown ``2 i + a``):

* G (4N x 2N), Eq. 24 as ``_velocity_gradient`` sums it: row ``4 i + c`` is particle i's
  ``(du/dx, du/dy, dv/dx, dv/dy)[c]``, ``sum_j V_j g_ij (v_j - v_i) (r_i - r_j)``;
* T (3N x 4N), block diagonal: particle i's linearised stress over rho_n^2 (``sigma_xx,
  sigma_yy, tau_xy``) per unit gradient component, Mohr-Coulomb's lagged viscosity and
  linearised pressure (``_linear_stress``) or the ellipse's consistent tangent
  (``_elliptical_linear_stress``), evaluated on the unit gradients so that T is the operator's
  own arithmetic;
* D (2N x 3N), the symmetric stress divergence of Eq. 21 as ``stress_divergence`` sums it:
  ``sum_j (s_i + s_j) . grad_i W_ij``, row ``2 i + a``;
* B (2N x 2N), the local 2 x 2 blocks ``co[B11..B22]`` (Coriolis, water drag, the walls).

The kernels write each entry to a fixed place (a list entry's to its own slot, a particle's sums
over its list in list order to the particle's), so the matrix does not depend on the thread count.
"""

from __future__ import annotations

from numba import prange

from .implicit_operator import (
    B11,
    B12,
    B21,
    B22,
    DHX,
    DHY,
    EPAR,
    EPERP,
    KPD,
    RINV2,
    ZETA,
    _elliptical_linear_stress,
    _linear_stress,
)
from .jit import parallel
from .stepping import N_CHUNKS, chunk

#: triplets per list entry (and per particle, for its own sums) of G and of D
PER_ENTRY = 4


@parallel
def gradient_and_divergence_entries(x, y, vol, nl_start, nl, nl_img, nl_g, prm, g_row, g_col, g_val,
                                    d_row, d_col, d_val):
    """G's and D's triplets (see the module docstring), D with its factor ``-m``.

    List entry k (particle i, neighbour j) fills slots ``4 k .. 4 k + 3`` (the neighbour's
    columns), particle i slots ``4 (n_entries + i) ..`` (its own column, the sums over its list).
    The arrays hold ``4 (nl_start[n] + n)`` entries each.
    """
    n = x.shape[0]
    nchunk = min(N_CHUNKS, n)
    period = prm.period
    m = prm.mass
    own = PER_ENTRY * nl_start[n]
    for c in prange(nchunk):
        lo, hi = chunk(c, nchunk, n)
        for i in range(lo, hi):
            xi = x[i]
            yi = y[i]
            gi_x = 0.0   # sum_j V_j g (r_i - r_j): the gradient's own column
            gi_y = 0.0
            di_x = 0.0   # sum_j g (r_i - r_j): the divergence's own column
            di_y = 0.0
            for k in range(nl_start[i], nl_start[i + 1]):
                j = nl[k]
                g = nl_g[k]
                dx = xi - x[j]
                dy = yi - (y[j] + nl_img[k] * period)
                gv = vol[j] * g
                gi_x += gv * dx
                gi_y += gv * dy
                gx = g * dx
                gy = g * dy
                di_x += gx
                di_y += gy
                s = PER_ENTRY * k
                # G: du/dx, du/dy from u_j; dv/dx, dv/dy from v_j
                g_row[s] = 4 * i
                g_col[s] = 2 * j
                g_val[s] = gv * dx
                g_row[s + 1] = 4 * i + 1
                g_col[s + 1] = 2 * j
                g_val[s + 1] = gv * dy
                g_row[s + 2] = 4 * i + 2
                g_col[s + 2] = 2 * j + 1
                g_val[s + 2] = gv * dx
                g_row[s + 3] = 4 * i + 3
                g_col[s + 3] = 2 * j + 1
                g_val[s + 3] = gv * dy
                # D: x row from sigma_xx_j, tau_xy_j; y row from tau_xy_j, sigma_yy_j
                d_row[s] = 2 * i
                d_col[s] = 3 * j
                d_val[s] = -m * gx
                d_row[s + 1] = 2 * i
                d_col[s + 1] = 3 * j + 2
                d_val[s + 1] = -m * gy
                d_row[s + 2] = 2 * i + 1
                d_col[s + 2] = 3 * j + 2
                d_val[s + 2] = -m * gx
                d_row[s + 3] = 2 * i + 1
                d_col[s + 3] = 3 * j + 1
                d_val[s + 3] = -m * gy
            s = own + PER_ENTRY * i
            g_row[s] = 4 * i
            g_col[s] = 2 * i
            g_val[s] = -gi_x
            g_row[s + 1] = 4 * i + 1
            g_col[s + 1] = 2 * i
            g_val[s + 1] = -gi_y
            g_row[s + 2] = 4 * i + 2
            g_col[s + 2] = 2 * i + 1
            g_val[s + 2] = -gi_x
            g_row[s + 3] = 4 * i + 3
            g_col[s + 3] = 2 * i + 1
            g_val[s + 3] = -gi_y
            d_row[s] = 2 * i
            d_col[s] = 3 * i
            d_val[s] = -m * di_x
            d_row[s + 1] = 2 * i
            d_col[s + 1] = 3 * i + 2
            d_val[s + 1] = -m * di_y
            d_row[s + 2] = 2 * i + 1
            d_col[s + 2] = 3 * i + 2
            d_val[s + 2] = -m * di_x
            d_row[s + 3] = 2 * i + 1
            d_col[s + 3] = 3 * i + 1
            d_val[s + 3] = -m * di_y


@parallel
def stress_and_local_blocks(prm, co, t_val, b_val):
    """T's 3 x 4 block of each particle into ``t_val[i]`` (row: sigma_xx, sigma_yy, tau_xy over
    rho_n^2; column: du/dx, du/dy, dv/dx, dv/dy) and B's 2 x 2 block into ``b_val[i]``."""
    n = co.shape[1]
    for i in prange(n):
        r2inv = co[RINV2, i]
        for c in range(4):
            gxx = 1.0 if c == 0 else 0.0
            gxy = 1.0 if c == 1 else 0.0
            gyx = 1.0 if c == 2 else 0.0
            gyy = 1.0 if c == 3 else 0.0
            if prm.elliptical:
                a_s, a_y, a_t = _elliptical_linear_stress(co, i, gxx, gxy, gyx, gyy)
            else:
                a_s, a_y, a_t = _linear_stress(co[EPERP, i], co[EPAR, i], co[DHX, i], co[DHY, i], co[KPD, i],
                                               co[ZETA, i], gxx, gxy, gyx, gyy)
            t_val[i, 0, c] = a_s * r2inv
            t_val[i, 1, c] = a_y * r2inv
            t_val[i, 2, c] = a_t * r2inv
        b_val[i, 0, 0] = co[B11, i]
        b_val[i, 0, 1] = co[B12, i]
        b_val[i, 1, 0] = co[B21, i]
        b_val[i, 1, 1] = co[B22, i]
