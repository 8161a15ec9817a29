"""The closed forms against independent checks."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import analytic
import scenes
from scenes import PhysicalParams, Wind

PAPER = PhysicalParams()
WIND = Wind(9.3, 45.0)


def test_paper_numbers():
    sol = analytic.solve(PAPER, WIND, width=112e3)
    # By hand: C_a V_a = 0.11718; numerator 0.11718 (sin 67.5 - 0.3 cos 67.5) = 0.09481;
    # denominator 0.039312 + 0.652 (0.3 sin 22.5 + cos 22.5) = 0.71654.
    assert sol.v == pytest.approx(0.09481 / 0.71654, rel=1e-4)
    assert sol.dpdx == pytest.approx(
        0.11718 * math.cos(math.radians(67.5)) + (910 * 1.44e-4 + 0.652 * math.sin(math.radians(22.5))) * sol.v,
        rel=1e-4,
    )
    assert sol.p_wall == pytest.approx(sol.dpdx * 112e3)
    assert sol.applicable


def test_eq39_slope_satisfies_eq37_and_eq40_with_eq41_speed():
    sol = analytic.solve(PAPER, WIND, width=112e3)
    r37, r40 = analytic.residuals(PAPER, WIND, sol.v, sol.dpdx)
    scale = PAPER.C_a * WIND.speed
    assert abs(r37) < 1e-14 * scale and abs(r40) < 1e-14 * scale


def test_printed_numerator_equals_compact_form():
    """Eq. 41's printed numerator is sin(zeta + alpha) - cos(zeta + alpha) sin(phi)."""
    for zeta in np.linspace(-180, 180, 37):
        w = Wind(9.3, zeta)
        v = analytic.along_coast_speed(PAPER, w)
        z, a, s = math.radians(zeta), PAPER.alpha, PAPER.sin_phi
        den = PAPER.rho * PAPER.f * s + PAPER.C_w * (math.sin(PAPER.beta) * s + math.cos(PAPER.beta))
        assert v == pytest.approx(PAPER.C_a * 9.3 * (math.sin(z + a) - math.cos(z + a) * s) / den, abs=1e-15)


def test_zero_wind_gives_rest():
    sol = analytic.solve(PAPER, Wind(0.0, 45.0), width=112e3)
    assert sol.v == 0 and sol.dpdx == 0 and not sol.applicable
    assert analytic.free_drift_velocity(PAPER, Wind(0.0, 10.0)) == (0.0, 0.0)


def test_offshore_wind_is_not_applicable():
    assert not analytic.solve(PAPER, Wind(9.3, 225.0), width=112e3).applicable


def test_rotated_coast_frame():
    """A coast facing north with the wind rotated by 90 degrees is the same problem."""
    a = analytic.solve(PAPER, WIND, 112e3)
    b = analytic.solve(PAPER, Wind(9.3, 135.0), 112e3, coast_normal_deg=90.0)
    assert a.v == pytest.approx(b.v) and a.dpdx == pytest.approx(b.dpdx)


@settings(max_examples=200, deadline=None)
@given(
    speed=st.floats(0, 30),
    zeta=st.floats(-180, 180),
    f=st.floats(-2e-4, 2e-4),
    cw=st.floats(0.01, 2),
    ca=st.floats(0, 0.05),
    beta=st.floats(-45, 45),
    alpha=st.floats(-45, 45),
    conc=st.floats(0.3, 1.0),
)
def test_free_drift_balances_eqs_4_5_to_round_off(speed, zeta, f, cw, ca, beta, alpha, conc):
    p = replace(PAPER, f=f, C_w=cw, C_a=ca, beta_deg=beta, alpha_deg=alpha)
    w = Wind(speed, zeta)
    u, v = analytic.free_drift_velocity(p, w, concentration=conc)
    rx, ry = analytic.momentum_residual(p, w, u, v, conc)
    scale = ca * speed + 1e-30
    assert abs(rx) <= 1e-12 * scale and abs(ry) <= 1e-12 * scale


def test_free_drift_without_coriolis_or_turning_follows_the_wind():
    p = replace(PAPER, f=0.0, alpha_deg=0.0, beta_deg=0.0)
    u, v = analytic.free_drift_velocity(p, WIND)
    assert math.atan2(v, u) == pytest.approx(math.radians(45.0))
    assert math.hypot(u, v) == pytest.approx(p.C_a * 9.3 / p.C_w)


def test_free_drift_turns_right_of_the_wind_stress_in_the_north():
    u, v = analytic.free_drift_velocity(PAPER, WIND)
    tx, ty = scenes.wind_drag(PAPER, WIND)
    assert tx * v - ty * u < 0  # the drift lies clockwise of the air stress


def test_sound_speed_is_the_derivative_of_eq9():
    gamma, rho0, rmax = 8e4, 910.0, 1001.0
    eos = lambda r: gamma * (r - rho0) / (rmax - r)  # noqa: E731
    for rho in (911.0, 930.0, 990.0):
        d = 1e-4
        c2 = (eos(rho + d) - eos(rho - d)) / (2 * d)
        c = analytic.sound_speed(rho, gamma=gamma, rho_0=rho0, rho_max=rmax)
        assert c == pytest.approx(math.sqrt(c2), rel=1e-7)
    p = 10661.8
    assert eos(analytic.density_for_pressure(p, gamma=gamma, rho_0=rho0, rho_max=rmax)) == pytest.approx(p)


def test_eq34_numbers_of_the_paper():
    assert analytic.viscous_step_eq34(1e11, 910, 7000) == pytest.approx(0.4459, rel=1e-3)
    assert analytic.viscous_step_eq34(5e9, 910, 7000) == pytest.approx(8.918, rel=1e-3)
    # Eq. 33 at the worst wave and no drag is a quarter of Eq. 34.
    assert analytic.viscous_step(1e11, 910, 7000) == pytest.approx(0.4459 / 4, rel=1e-3)
    assert analytic.cfl_step(C=0.05, h=7000, c=31.8) == pytest.approx(11.0, rel=1e-2)
