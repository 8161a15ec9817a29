"""The Gaussian smoothing kernel of Eq. 14 and its gradient, in 2D.

``W(r, h) = exp(-r^2 / h^2) / (pi h^2)`` (Eq. 14), normalised to 1 over the plane (Eq. 12);
``grad_i W_ik = -2 (r_i - r_k) / h^2 * W_ik``.

It is cut off at ``cutoff * h`` (default 3 h): the mass of the Gaussian beyond radius R h is
exp(-R^2), 1.2e-4 at R = 3, so the cut-off changes kernel sums by about 1e-4 while keeping
about 28 neighbours per particle at h = Delta.

``exp(-q)`` is evaluated as ``p(q/16)^16`` with ``p(y) = e^{-1/2} sum_k (-(y - 1/2))^k / k!``, the
degree-15 Taylor polynomial of exp(-y) about y = 1/2, on [0, 1]: pure multiply-adds, which
LLVM vectorises (the PyPI llvmlite has no vector ``exp``). The truncation error is below
1e-17; the four squarings multiply the polynomial's rounding error by 16, leaving a relative
error of a few 1e-15 for q in [0, 16] (tested against numpy), i.e. round-off. q is clamped to
the cut-off before the polynomial so that far candidates, masked to zero, never give inf * 0.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import inline

_C = tuple(math.exp(-0.5) * (-1.0) ** k / math.factorial(k) for k in range(16))


@inline
def exp_neg(q):
    """exp(-q) for 0 <= q <= 16, vectorisable (see the module docstring)."""
    z = q * 0.0625 - 0.5
    p = _C[15]
    p = _C[14] + z * p
    p = _C[13] + z * p
    p = _C[12] + z * p
    p = _C[11] + z * p
    p = _C[10] + z * p
    p = _C[9] + z * p
    p = _C[8] + z * p
    p = _C[7] + z * p
    p = _C[6] + z * p
    p = _C[5] + z * p
    p = _C[4] + z * p
    p = _C[3] + z * p
    p = _C[2] + z * p
    p = _C[1] + z * p
    p = _C[0] + z * p
    p = p * p
    p = p * p
    p = p * p
    return p * p


@inline
def kernel_and_gradient_factor(r2, inv_h2, cut2, w0):
    """``(W, G)`` with ``W`` Eq. 14 and ``grad_i W = G * (r_i - r_k)``, zero beyond the cut-off.

    ``w0 = 1 / (pi h^2)``; ``G = -2 W / h^2``.
    """
    q = r2 * inv_h2
    inside = q < cut2
    w = w0 * exp_neg(min(q, cut2)) * inside
    return w, -2.0 * inv_h2 * w


def W(r, h):
    """Eq. 14 with numpy (no cut-off), for tests and reference code."""
    r = np.asarray(r, dtype=float)
    return np.exp(-(r / h) ** 2) / (np.pi * h * h)


def grad_W(dx, dy, h):
    """``grad_i W_ik`` for separation ``r_i - r_k = (dx, dy)``, numpy, no cut-off."""
    w = np.exp(-(dx * dx + dy * dy) / (h * h)) / (np.pi * h * h)
    g = -2.0 * w / (h * h)
    return g * dx, g * dy
