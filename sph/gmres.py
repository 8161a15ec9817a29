"""GMRES for the implicit step's linear model ``A_k d = R`` (``sph.implicit_operator``), matrix-free
and right preconditioned by the inverses of A_k's 2 x 2 diagonal blocks.

Every dot product is summed in particle order (the vectors are serial loops), so the iteration
gives the same bits on any number of threads.
"""

from __future__ import annotations

import math

import numpy as np

from .implicit_operator import M11, M12, M21, M22, divergence_pass, gradient_pass
from .jit import serial

# The vector operations of GMRES are serial: they stream over memory once per call, a few percent
# of the two pair passes of each iteration, and as parallel loops each would be another compiled
# kernel (compilation time) for no measurable gain.

@serial
def _precondition(co, su, sv, du, dv):
    """``(du, dv) = M^-1 (su, sv)`` with the stored inverse diagonal blocks."""
    for i in range(su.shape[0]):
        a = su[i]
        b = sv[i]
        du[i] = co[M11, i] * a + co[M12, i] * b
        dv[i] = co[M21, i] * a + co[M22, i] * b


@serial
def _dot(kb, b, wu, wv):
    """``w . kb[b]``."""
    s = 0.0
    for i in range(wu.shape[0]):
        s += wu[i] * kb[b, 0, i] + wv[i] * kb[b, 1, i]
    return s


@serial
def _subtract(kb, j, h, wu, wv):
    """``w -= sum_b h[b] kb[b]`` over the basis vectors 0..j; returns the new w.w."""
    s = 0.0
    for i in range(wu.shape[0]):
        a = wu[i]
        b_ = wv[i]
        for b in range(j + 1):
            a -= h[b] * kb[b, 0, i]
            b_ -= h[b] * kb[b, 1, i]
        wu[i] = a
        wv[i] = b_
        s += a * a + b_ * b_
    return s


@serial
def _scaled_copy(kb, j, wu, wv, scale):
    for i in range(wu.shape[0]):
        kb[j, 0, i] = wu[i] * scale
        kb[j, 1, i] = wv[i] * scale


@serial
def _combine(kb, m, yv, su, sv):
    """``s = sum_b yv[b] kb[b]`` over the first m basis vectors."""
    for i in range(su.shape[0]):
        a = 0.0
        b_ = 0.0
        for b in range(m):
            a += yv[b] * kb[b, 0, i]
            b_ += yv[b] * kb[b, 1, i]
        su[i] = a
        sv[i] = b_


@serial
def gmres(x, y, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt, co, ru, rv, du, dv, zu, zv, wu,
          wv, sxx, syy, txy, kb, hs, red, rtol):
    """Solve ``A_k d = R`` (R in ru, rv) for d (into du, dv) from d = 0 by right-preconditioned
    GMRES, at most ``kb.shape[0] - 1`` iterations, until the residual has fallen by ``rtol``.
    Classical Gram-Schmidt with one re-orthogonalisation (two passes over memory).

    ``hs`` holds the Hessenberg matrix (rows 0..m, columns 0..m-1) and, in its last three
    columns, the Givens cosines and sines and the rotated right-hand side. Returns the
    iterations taken.
    """
    m = kb.shape[0] - 1
    beta = math.sqrt(_subtract(kb, -1, hs[0], ru, rv))   # j = -1: nothing subtracted, R.R
    if beta == 0.0:
        for i in range(du.shape[0]):
            du[i] = 0.0
            dv[i] = 0.0
        return 0
    _scaled_copy(kb, 0, ru, rv, 1.0 / beta)
    cs = m
    sn = m + 1
    gg = m + 2
    for r in range(m + 1):
        hs[r, gg] = 0.0
    hs[0, gg] = beta
    done = 0
    h = np.zeros(m + 1)
    h2 = np.zeros(m + 1)
    for j in range(m):
        _precondition(co, kb[j, 0], kb[j, 1], zu, zv)
        gradient_pass(x, y, zu, zv, zu, zv, rho, vol, vpm, apm, nl_start, nl, nl_img, nl_g, prm, segs, arcs, dt, False,
                      co, sxx, syy, txy)
        divergence_pass(x, y, zu, zv, zu, zv, nl_start, nl, nl_img, nl_g, prm, dt, False, co, sxx, syy, txy,
                        wu, wv, red)
        for b in range(j + 1):
            h[b] = 0.0
        ww = 0.0
        for _sweep in range(2):  # classical Gram-Schmidt, twice
            for b in range(j + 1):
                h2[b] = _dot(kb, b, wu, wv)
                h[b] += h2[b]
            ww = _subtract(kb, j, h2, wu, wv)
        hn = math.sqrt(ww)
        for b in range(j + 1):
            hs[b, j] = h[b]
        hs[j + 1, j] = hn
        if hn > 0.0:
            _scaled_copy(kb, j + 1, wu, wv, 1.0 / hn)
        # Givens rotations: the earlier ones on the new column, then a new one for its last entry.
        for b in range(j):
            t = hs[b, cs] * hs[b, j] + hs[b, sn] * hs[b + 1, j]
            hs[b + 1, j] = -hs[b, sn] * hs[b, j] + hs[b, cs] * hs[b + 1, j]
            hs[b, j] = t
        a = hs[j, j]
        b2 = hs[j + 1, j]
        rr = math.sqrt(a * a + b2 * b2)
        if rr == 0.0:
            hs[j, cs] = 1.0
            hs[j, sn] = 0.0
        else:
            hs[j, cs] = a / rr
            hs[j, sn] = b2 / rr
        hs[j, j] = rr
        hs[j + 1, j] = 0.0
        hs[j + 1, gg] = -hs[j, sn] * hs[j, gg]
        hs[j, gg] = hs[j, cs] * hs[j, gg]
        done = j + 1
        if abs(hs[j + 1, gg]) <= rtol * beta or hn == 0.0:
            break
    yv = np.zeros(done)
    for b in range(done - 1, -1, -1):
        s = hs[b, gg]
        for q in range(b + 1, done):
            s -= hs[b, q] * yv[q]
        yv[b] = s / hs[b, b] if hs[b, b] != 0.0 else 0.0
    _combine(kb, done, yv, zu, zv)
    _precondition(co, zu, zv, du, dv)
    return done
