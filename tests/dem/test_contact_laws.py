"""The contact-law kernels against the plain formulas of docs/physics.md and docs/dem.md."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dem.contacts import normal_force, tangential_force

K1 = 2.5e5
E = 0.7
K2 = K1 / E**2


def plain_normal(a, a_max):
    """F = max(0, min(K1 a, K2 (a - a0))), a0 = a_max (1 - K1/K2)."""
    a0 = a_max * (1 - K1 / K2)
    return np.maximum(0.0, np.minimum(K1 * a, K2 * (a - a0)))


def test_loading_branch_is_K1_nu():
    for a in (1.0, 10.0, 123.4):
        assert normal_force(a, a, K1, K2) == pytest.approx(K1 * a, rel=1e-15)


def test_unloading_reaches_zero_at_nu0():
    a_max = 200.0
    nu0 = a_max * (1 - K1 / K2)
    assert normal_force(nu0, a_max, K1, K2) == pytest.approx(0.0, abs=1e-9 * K1 * a_max)
    assert normal_force(nu0 * (1 + 1e-6), a_max, K1, K2) > 0.0
    assert normal_force(nu0 * (1 - 1e-6), a_max, K1, K2) == 0.0
    assert normal_force(0.5 * nu0, a_max, K1, K2) == 0.0  # latched: no force, not yet apart
    # Continuous at the turning point, and K2 on the way down.
    assert normal_force(a_max, a_max, K1, K2) == pytest.approx(K1 * a_max)
    slope = (normal_force(a_max, a_max, K1, K2) - normal_force(0.9 * a_max, a_max, K1, K2)) / (0.1 * a_max)
    assert slope == pytest.approx(K2, rel=1e-9)


def test_kernel_matches_the_plain_formula_on_a_grid():
    a_max = 150.0
    a = np.linspace(0.0, 1.5 * a_max, 301)
    got = np.array([normal_force(ai, max(ai, a_max), K1, K2) for ai in a])
    np.testing.assert_allclose(got, plain_normal(a, np.maximum(a, a_max)), rtol=1e-14, atol=1e-9)


def test_loading_unloading_loop_dissipates_1_minus_e2():
    """Energy returned over stored is K1/K2 = e^2 (the restitution e = sqrt(K1/K2))."""
    a_max = 100.0
    a = np.linspace(0.0, a_max, 20001)
    stored = np.trapezoid([normal_force(x, x, K1, K2) for x in a], a)
    returned = np.trapezoid([normal_force(x, a_max, K1, K2) for x in a], a)
    assert returned / stored == pytest.approx(E**2, rel=1e-6)


MU, KT0, GAMMA = 0.3, K1 / 3, 1 / 3


def drive(ds_list, N_list, T=0.0, Ts=0.0, d=0):
    """Run the tangential kernel over increments; returns arrays of T and T*."""
    out_T, out_Ts = [], []
    N_old = 0.0
    for ds, N in zip(ds_list, N_list):
        T, Ts, d = tangential_force(T, Ts, d, ds, N, N_old, KT0, GAMMA, MU)
        N_old = N
        out_T.append(T)
        out_Ts.append(Ts)
    return np.array(out_T), np.array(out_Ts)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-50.0, 50.0), st.floats(0.0, 1e8)), min_size=1, max_size=60))
def test_tangential_force_never_exceeds_mu_N(steps):
    ds, N = zip(*steps)
    T, _ = drive(ds, N)
    assert np.all(np.abs(T) <= MU * np.array(N) * (1 + 1e-12) + 1e-9)


def test_stiffness_falls_from_KT0_to_zero_at_mu_N():
    N = 1e7
    ds = np.full(4000, 0.05)
    T, _ = drive(ds, np.full_like(ds, N))
    k = np.diff(np.concatenate([[0.0], T])) / ds
    assert k[0] == pytest.approx(KT0)
    assert np.all(np.diff(k) <= 1e-9)  # softening
    assert T[-1] == pytest.approx(MU * N)  # full slip at the Coulomb limit
    # Mindlin-Deresiewicz law on the way: K_T = KT0 (1 - T/(mu N))^gamma.
    mid = 50
    assert k[mid] == pytest.approx(KT0 * (1 - T[mid - 1] / (MU * N)) ** GAMMA, rel=1e-12)


def test_turning_point_memory_on_reversal():
    N = 1e7
    up = np.full(300, 0.05)
    T_up, _ = drive(up, np.full_like(up, N))
    T1 = T_up[-1]
    assert 0 < T1 < MU * N
    k_before = (T_up[-1] - T_up[-2]) / 0.05
    # Reverse: T* takes the value of T, and the stiffness is back to KT0.
    T_dn, Ts_dn = drive([-0.05, -0.05], [N, N], T=T1, Ts=0.0, d=1)
    assert Ts_dn[0] == T1
    k_after = (T1 - T_dn[0]) / 0.05
    assert k_after == pytest.approx(KT0) and k_after > k_before
    # The unloading branch: K_T = KT0 (1 - (T* - T)/(mu N + T*))^gamma.
    assert (T_dn[0] - T_dn[1]) / 0.05 == pytest.approx(KT0 * (1 - (T1 - T_dn[0]) / (MU * N + T1)) ** GAMMA, rel=1e-12)
    # Far enough back it slips at the opposite Coulomb limit.
    T_full, _ = drive(np.full(20000, -0.05), np.full(20000, N), T=T1, Ts=0.0, d=1)
    assert T_full[-1] == pytest.approx(-MU * N)


def test_turning_point_rescales_with_normal_force():
    T, Ts, d = tangential_force(100.0, 200.0, 1, 0.0, 2e6, 1e6, KT0, GAMMA, MU)
    assert Ts == pytest.approx(400.0)
    T, Ts, d = tangential_force(100.0, 200.0, 1, 0.0, 2e6, 0.0, KT0, GAMMA, MU)
    assert Ts == 0.0


def test_a_sliding_cycle_dissipates_energy():
    """Work done on the contact over a closed displacement cycle is positive: at least mu N
    per unit of full slip, at most mu N per unit of travel."""
    N = 1e7
    s = np.concatenate([np.full(4000, 0.05), np.full(8000, -0.05), np.full(4000, 0.05)])
    T, _ = drive(s, np.full_like(s, N))
    T_mid = np.concatenate([[0.0], T[:-1]]) * 0.5 + T * 0.5
    work = np.sum(T_mid * s)
    assert abs(np.sum(s)) < 1e-9
    assert work > 0
    sliding = np.abs(np.abs(T) - MU * N) < 1e-9 * MU * N
    assert MU * N * np.sum(np.abs(s[sliding])) * (1 - 1e-6) <= work <= MU * N * np.sum(np.abs(s))
