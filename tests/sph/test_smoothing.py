"""The Gaussian kernel (Eq. 14): accuracy of the vectorisable exp, normalisation, gradient."""

import math

import numpy as np
import pytest
from numba import njit

from sph import smoothing


@njit
def _exp_many(q):
    out = np.empty_like(q)
    for i in range(q.size):
        out[i] = smoothing.exp_neg(q[i])
    return out


@njit
def _wg(r2, inv_h2, cut2, w0):
    out = np.empty((r2.size, 2))
    for i in range(r2.size):
        out[i, 0], out[i, 1] = smoothing.kernel_and_gradient_factor(r2[i], inv_h2, cut2, w0)
    return out


def test_polynomial_exp_is_round_off_accurate():
    q = np.linspace(0.0, 16.0, 200_001)
    rel = np.abs(_exp_many(q) / np.exp(-q) - 1.0)
    assert rel.max() < 5e-15


def test_kernel_integrates_to_one():
    h = 7000.0
    r = np.linspace(0, 8 * h, 400_001)
    integral = np.trapezoid(2 * math.pi * r * smoothing.W(r, h), r)
    assert integral == pytest.approx(1.0, abs=1e-10)


def test_lattice_sum_is_one_at_h_equal_delta():
    """On the square lattice of spacing Delta = h, sum Delta^2 W = (sum_n e^{-n^2})^2 / pi,
    which Poisson summation puts within 1e-3 of 1 (the SPH density estimate is consistent)."""
    h = d = 7000.0
    n = np.arange(-6, 7)
    gx, gy = np.meshgrid(n * d, n * d)
    s = (d * d * smoothing.W(np.hypot(gx, gy), h)).sum()
    assert s == pytest.approx(1.0, abs=1e-3)


def test_gradient_matches_finite_differences():
    h = 7000.0
    rng = np.random.default_rng(1)
    for dx, dy in rng.uniform(-2.5 * h, 2.5 * h, (50, 2)):
        gx, gy = smoothing.grad_W(dx, dy, h)
        e = 1e-3
        fx = (smoothing.W(math.hypot(dx + e, dy), h) - smoothing.W(math.hypot(dx - e, dy), h)) / (2 * e)
        fy = (smoothing.W(math.hypot(dx, dy + e), h) - smoothing.W(math.hypot(dx, dy - e), h)) / (2 * e)
        assert gx == pytest.approx(fx, rel=1e-6, abs=1e-22)
        assert gy == pytest.approx(fy, rel=1e-6, abs=1e-22)


def test_compiled_kernel_matches_formula_and_cuts_off():
    h = 7000.0
    r = np.linspace(0, 5 * h, 1001)
    wg = _wg(r * r, 1 / h**2, 9.0, 1 / (math.pi * h * h))
    inside = r < 3 * h
    assert np.allclose(wg[inside, 0], smoothing.W(r[inside], h), rtol=1e-13)
    assert np.allclose(wg[inside, 1], -2 * smoothing.W(r[inside], h) / h**2, rtol=1e-13)
    assert np.all(wg[~inside] == 0.0)
    # Far candidates never give inf * 0.
    assert np.all(np.isfinite(_wg(np.array([1e30, 1e12]), 1 / h**2, 9.0, 1.0)))
