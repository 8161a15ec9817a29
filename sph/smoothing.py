"""The Gaussian smoothing kernel of Eq. 14 and its gradient, in 2D.

``W(r, h) = exp(-r^2 / h^2) / (pi h^2)`` (Eq. 14), normalised to 1 over the plane (Eq. 12);
``grad_i W_ik = -2 (r_i - r_k) / h^2 * W_ik``.

It is cut off at ``cutoff * h`` (default 3 h): the mass of the Gaussian beyond radius R h is
exp(-R^2), 1.2e-4 at R = 3, so the cut-off changes kernel sums by about 1e-4 while keeping
about 28 neighbours per particle at h = Delta.

``exp(-q)`` is evaluated as ``e^{-8} P(z)^16`` with ``z = q/16 - 1/2`` in [-1/2, 1/2] for q in
[0, 16] and ``P`` the degree-12 polynomial of ``exp(-z)`` economised on [-1/2, 1/2]: its Taylor
series to degree 40, truncated in the Chebyshev basis (``_economised_exp``, exact rational
arithmetic). The dropped Chebyshev terms sum to 5e-18, so the truncation is far below
rounding. Pure multiply-adds, which LLVM vectorises (the PyPI llvmlite has no vector ``exp``).
``P`` is evaluated in Estrin's scheme, keeping its leading ``1 + z (...)``: a Horner chain of 12
(or the former Taylor form's 15) dependent multiply-adds was latency-bound in the pair loops, and
slower per pass (docs/performance.md). The four squarings multiply the polynomial's rounding error
by 16, leaving a relative error of at most about 4.5e-15 for q in [0, 16] (2e7 points against
numpy), i.e. round-off. Cut-offs beyond 4 h reach q > 16, where the relative error grows (2e-11 at
q = 20, 1.5e-5 at q = 36, the 6 h limit) on kernel values below 2e-9 of the peak. q is clamped to
the cut-off before the polynomial so that far candidates, masked to zero, never give inf * 0.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import inline


def _economised_exp(degree: int = 12, terms: int = 40) -> tuple[float, ...]:
    """Monomial coefficients of the degree-``degree`` economisation of exp(-z) on [-1/2, 1/2].

    The Taylor series (``terms`` terms) in t = 2z is converted to Chebyshev polynomials T_j(t)
    exactly, truncated after T_degree, converted back and rounded once to double.
    """
    from fractions import Fraction

    taylor = [Fraction((-1) ** k, 2**k * math.factorial(k)) for k in range(terms)]  # in t
    cheb = [Fraction(0)] * terms
    for k, a in enumerate(taylor):  # t^k = 2^(1-k) sum_i C(k, i) T_{k-2i}, the T_0 term halved
        for i in range(k // 2 + 1):
            w = Fraction(math.comb(k, i), 2 ** max(k - 1, 0)) if k else Fraction(1)
            if k and k == 2 * i:
                w /= 2
            cheb[k - 2 * i] += a * w
    T = [[Fraction(1)], [Fraction(0), Fraction(1)]]  # monomial coefficients of T_j
    while len(T) <= degree:
        nxt = [Fraction(0)] + [2 * c for c in T[-1]]
        for i, c in enumerate(T[-2]):
            nxt[i] -= c
        T.append(nxt)
    mono = [Fraction(0)] * (degree + 1)
    for j in range(degree + 1):
        for i, c in enumerate(T[j]):
            mono[i] += cheb[j] * c
    return tuple(float(c * 2**k) for k, c in enumerate(mono))  # back to z = t / 2


_P = _economised_exp()
_E8 = math.exp(-8.0)


@inline
def exp_neg(q):
    """exp(-q) for 0 <= q <= 16, vectorisable (see the module docstring)."""
    z = q * 0.0625 - 0.5
    z2 = z * z
    z4 = z2 * z2
    a1 = _P[2] + z * _P[3]
    a2 = _P[4] + z * _P[5]
    a3 = _P[6] + z * _P[7]
    a4 = _P[8] + z * _P[9]
    a5 = _P[10] + z * _P[11]
    hi = (a2 + z2 * a3) + z4 * (a4 + z2 * (a5 + z2 * _P[12]))  # the terms from z^4 on, / z^4
    p = _P[0] + z * ((_P[1] + z * a1) + z * z2 * hi)
    p = p * p
    p = p * p
    p = p * p
    return _E8 * (p * p)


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
    return np.exp(-((r / h) ** 2)) / (np.pi * h * h)


def grad_W(dx, dy, h):
    """``grad_i W_ik`` for separation ``r_i - r_k = (dx, dy)``, numpy, no cut-off."""
    w = np.exp(-(dx * dx + dy * dy) / (h * h)) / (np.pi * h * h)
    g = -2.0 * w / (h * h)
    return g * dx, g * dy
