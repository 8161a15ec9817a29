"""The implicit SPH step's linear operator assembled as a scipy.sparse matrix: the alternative to
the matrix-free GMRES of ``sph.gmres``, measured against it by ``broken-ice bench``.

``A = I - dt (D S G + B)`` (``sph.implicit_operator``): G maps the velocities (u then v, 2N) to the velocity
gradients of Eq. 24 (du/dx, du/dy, dv/dx, dv/dy per particle, 4N), S each particle's gradient to its
linearised stress over rho^2 (3 per particle, block diagonal), D the stresses to the symmetric
stress divergence (Eq. 21, 2N), B the local 2 x 2 blocks (Coriolis, drag, walls). The product has
the neighbours of neighbours in every row, about 4 x 110 non-zeros at the default cut-off. A test
checks the assembled matrix against the matrix-free operator.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from sph import implicit_operator as I


def _entries(sim):
    """Per list entry: row particle i, neighbour j, and the kernel gradient (gx, gy) = g (r_i - r_j)."""
    n = sim.n
    starts = sim.nl_start.astype(np.int64)
    counts = np.diff(starts)
    i = np.repeat(np.arange(n), counts)
    k = np.arange(starts[-1])
    j = sim.nl[k].astype(np.int64)
    dy_img = sim.nl_img[k].astype(float) * sim.prm.period
    dx = sim.x[i] - sim.x[j]
    dy = sim.y[i] - (sim.y[j] + dy_img)
    g = sim.nl_g[k]
    return i, j, g * dx, g * dy


def assemble(sim, dt: float) -> sp.csr_matrix:
    """The operator A of the last linearisation in ``sim.co`` (after ``sph.implicit.evaluate_residual``)."""
    n = sim.n
    co = sim.co
    i, j, gx, gy = _entries(sim)
    vol = sim.vol
    # G: rows gxx (0..n), gxy (n..2n), gyx (2n..3n), gyy (3n..4n); columns u (0..n), v (n..2n).
    w = vol[j]
    rows, cols, vals = [], [], []
    for comp, (col_off, grad) in enumerate(((0, gx), (0, gy), (n, gx), (n, gy))):
        r = comp * n + i
        rows += [r, r]
        cols += [col_off + j, col_off + i]
        vals += [w * grad, -w * grad]
    G = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(4 * n, 2 * n))
    # S: the linearised stress (sxx, syy, txy) / rho^2 of each gradient component, from _linear_stress.
    ep, ea, hx, hy, kp, z, r2 = (
        co[I.EPERP],
        co[I.EPAR],
        co[I.DHX],
        co[I.DHY],
        co[I.KPD],
        co[I.ZETA],
        co[I.RINV2],
    )
    idx = np.arange(n)
    s_rows, s_cols, s_vals = [], [], []
    unit = np.zeros((4, 4))
    np.fill_diagonal(unit, 1.0)
    for comp in range(4):
        g4 = [np.full(n, unit[comp, q]) for q in range(4)]
        dxx = g4[0] - g4[3]
        dyy = g4[1] + g4[2]
        div = g4[0] + g4[3]
        proj = (ep - ea) * (hx * dxx + hy * dyy) + kp * div
        sx = -ep * dxx + proj * hx
        sy = -ep * dyy + proj * hy
        mean = -z * div
        for out, val in ((0, mean + sx), (1, mean - sx), (2, sy)):
            s_rows.append(out * n + idx)
            s_cols.append(comp * n + idx)
            s_vals.append(val * r2)
    S = sp.csr_matrix((np.concatenate(s_vals), (np.concatenate(s_rows), np.concatenate(s_cols))), shape=(3 * n, 4 * n))
    # D: a_x,i = -m sum (s_xx + s_xx,j) gx + (t_i + t_j) gy; a_y,i = -m sum (t + t_j) gx + (s_yy + s_yy,j) gy.
    m = sim.prm.mass
    d_rows, d_cols, d_vals = [], [], []
    for row_off, col_off, grad in ((0, 0, gx), (0, 2 * n, gy), (n, 2 * n, gx), (n, n, gy)):
        d_rows += [row_off + i, row_off + i]
        d_cols += [col_off + i, col_off + j]
        d_vals += [-m * grad, -m * grad]
    D = sp.csr_matrix((np.concatenate(d_vals), (np.concatenate(d_rows), np.concatenate(d_cols))), shape=(2 * n, 3 * n))
    B = sp.bmat([[sp.diags(co[I.B11]), sp.diags(co[I.B12])], [sp.diags(co[I.B21]), sp.diags(co[I.B22])]])
    return (sp.identity(2 * n) - dt * (D @ (S @ G) + B)).tocsr()


def block_jacobi(sim) -> sp.csr_matrix:
    """The matrix-free solver's preconditioner M^-1 (``sph.implicit_operator.diagonal_blocks``) as a matrix."""
    co = sim.co
    return sp.bmat([[sp.diags(co[I.M11]), sp.diags(co[I.M12])], [sp.diags(co[I.M21]), sp.diags(co[I.M22])]]).tocsr()
