"""The elliptical viscous-plastic law, quadratic drag and their closed forms against independent checks."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from analytic import elliptical as ell
from analytic import quadratic_drag as qd

FIELD = {"P_star": 2.75e4, "C_strength": 20.0, "e": 2.0, "delta_min": 2e-9}


def random_strain_rates(rng, n, scale):
    return (rng.normal(0, scale, n) for _ in range(3))


# ------------------------------------------------------------------ 1. the yield curve


def test_strength_is_hiblers():
    assert ell.strength(1.0, 1.0, P_star=2.75e4, C_strength=20.0) == pytest.approx(2.75e4)
    assert ell.strength(2.0, 0.9, P_star=2.75e4, C_strength=20.0) == pytest.approx(5.5e4 * math.exp(-2.0))


def test_deformation_equals_hiblers_expanded_form():
    rng = np.random.default_rng(1)
    e11, e22, e12 = random_strain_rates(rng, 1000, 1e-6)
    for e in (0.7, 1.0, 2.0, 3.5):
        ei2 = e**-2
        hibler = np.sqrt((e11**2 + e22**2) * (1 + ei2) + 4 * ei2 * e12**2 + 2 * e11 * e22 * (1 - ei2))
        assert np.allclose(ell.deformation(e11, e22, e12, e=e), hibler, rtol=1e-13, atol=0)


def test_deformation_is_invariant_under_rotation():
    rng = np.random.default_rng(2)
    e11, e22, e12 = random_strain_rates(rng, 50, 1e-6)
    t = 0.7
    c, s = math.cos(t), math.sin(t)
    r11 = c * c * e11 + s * s * e22 + 2 * s * c * e12
    r22 = s * s * e11 + c * c * e22 - 2 * s * c * e12
    r12 = (c * c - s * s) * e12 + s * c * (e22 - e11)
    assert np.allclose(ell.deformation(r11, r22, r12, e=2.0), ell.deformation(e11, e22, e12, e=2.0), rtol=1e-12)


@pytest.mark.parametrize("k_t", [0.0, 0.05, 0.3, 0.9])
@pytest.mark.parametrize("e", [1.0, 2.0, 3.0])
def test_plastic_states_lie_on_the_shifted_ellipse(k_t, e):
    rng = np.random.default_rng(3)
    e11, e22, e12 = random_strain_rates(rng, 2000, 1e-6)
    h = rng.uniform(0.1, 3.0, e11.size)
    A = rng.uniform(0.8, 1.0, e11.size)
    kw = dict(FIELD, e=e, k_t=k_t)
    keep = ell.deformation(e11, e22, e12, e=e) > 100 * kw["delta_min"]
    assert keep.sum() > 1900
    e11, e22, e12, h, A = (x[keep] for x in (e11, e22, e12, h, A))
    s11, s22, s12 = ell.stress(e11, e22, e12, h, A, **kw)
    s1, s2 = ell.principal_stresses(s11, s22, s12)
    P = ell.strength(h, A, P_star=kw["P_star"], C_strength=kw["C_strength"])
    F = ell.yield_function(s1, s2, P=P, e=e, k_t=k_t)
    assert np.max(np.abs(F)) < 1e-12


@pytest.mark.parametrize("regularisation", ell.REGULARISATIONS)
def test_viscous_states_lie_inside_on_the_scaled_ellipse(regularisation):
    rng = np.random.default_rng(4)
    e11, e22, e12 = random_strain_rates(rng, 2000, 3e-9)
    k_t, e = 0.1, 2.0
    kw = dict(FIELD, k_t=k_t, regularisation=regularisation)
    s1, s2 = ell.principal_stresses(*ell.stress(e11, e22, e12, 1.0, 1.0, **kw))
    delta = ell.deformation(e11, e22, e12, e=e)
    reg = ell.regularised_deformation(delta, delta_min=kw["delta_min"], regularisation=regularisation)
    viscous = delta < 0.9 * kw["delta_min"] if regularisation == "max" else delta > 0
    assert viscous.sum() > 100
    P = kw["P_star"]
    F = ell.yield_function(s1, s2, P=P, e=e, k_t=k_t)
    assert np.all(F[viscous] < -1e-3)
    # exactly on the ellipse scaled about the origin by Delta / Delta_reg
    Fs = ell.yield_function(s1, s2, P=P * delta / reg, e=e, k_t=k_t)
    assert np.max(np.abs(Fs[viscous])) < 1e-10


def test_rigid_ice_carries_no_stress_and_regularisations_agree_far_above_delta_min():
    assert np.allclose(ell.stress(0.0, 0.0, 0.0, 1.0, 1.0, k_t=0.2, **FIELD), 0.0)
    args = (3e-6, -1e-6, 2e-6, 1.0, 1.0)
    ref = np.array(ell.stress(*args, k_t=0.2, **FIELD))
    for r in ("sqrt", "sum", "tanh"):
        assert np.allclose(ell.stress(*args, k_t=0.2, regularisation=r, **FIELD), ref, rtol=2e-3)
    with pytest.raises(ValueError, match="regularisation"):
        ell.regularised_deformation(1.0, delta_min=1e-9, regularisation="cap")


@pytest.mark.parametrize("k_t", [0.0, 0.05, 0.5])
def test_yield_curve_extremes(k_t):
    P, e = 3e4, 2.0
    s1, s2 = ell.yield_curve(P=P, e=e, k_t=k_t, n=20001)
    assert np.max(np.abs(ell.yield_function(s1, s2, P=P, e=e, k_t=k_t))) < 1e-12
    sI, sII = 0.5 * (s1 + s2), 0.5 * (s2 - s1)
    assert sI.min() == pytest.approx(-P, rel=1e-12)
    assert sI.max() == pytest.approx(k_t * P, rel=1e-12, abs=1e-9)
    assert sII.max() == pytest.approx(P * (1 + k_t) / (2 * e), rel=1e-8)
    assert np.all(s1 <= s2 + 1e-9)


def test_eta_is_zeta_over_e_squared_and_replacement_pressure():
    zeta, eta, P_r = ell.viscosities(1e-7, -2e-7, 5e-8, 1.5, 0.95, k_t=0.1, **FIELD)
    assert eta == pytest.approx(zeta / 4.0)
    P = ell.strength(1.5, 0.95, P_star=FIELD["P_star"], C_strength=FIELD["C_strength"])
    delta = ell.deformation(1e-7, -2e-7, 5e-8, e=2.0)
    assert zeta == pytest.approx(1.1 * P / (2 * delta)) and P_r == pytest.approx(0.9 * P)


@pytest.mark.parametrize("regularisation", ell.REGULARISATIONS)
@pytest.mark.parametrize("scale", [1e-9, 1e-6])
def test_stress_tangent_against_finite_differences(regularisation, scale):
    rng = np.random.default_rng(5)
    kw = dict(FIELD, k_t=0.07, regularisation=regularisation)
    for _ in range(20):
        x = rng.normal(0, scale, 3)
        J = ell.stress_tangent(*x, 1.2, 0.97, **kw)
        d = 1e-6 * np.linalg.norm(x)
        near_kink = abs(ell.deformation(*x, e=2.0) - kw["delta_min"]) < 1e-3 * kw["delta_min"]
        if regularisation == "max" and near_kink:
            continue
        fd = np.empty((3, 3))
        for j in range(3):
            xp, xm = x.copy(), x.copy()
            xp[j] += d
            xm[j] -= d
            sp, sm = np.array(ell.stress(*xp, 1.2, 0.97, **kw)), np.array(ell.stress(*xm, 1.2, 0.97, **kw))
            fd[:, j] = (sp - sm) / (2 * d)
        assert np.allclose(J, fd, rtol=1e-6, atol=1e-7 * np.abs(fd).max())


def test_plastic_tangent_annihilates_the_strain_rate():
    x = np.array([2e-6, -1e-6, 7e-7])
    J = ell.stress_tangent(*x, 1.0, 1.0, k_t=0.1, **FIELD)
    assert np.linalg.norm(J @ x) < 1e-12 * np.linalg.norm(J) * np.linalg.norm(x)
    with pytest.raises(ValueError, match="Delta = 0"):
        ell.stress_tangent(0.0, 0.0, 0.0, 1.0, 1.0, k_t=0.1, **FIELD)


# ------------------------------------------------------------------ 2. uniaxial strengths


@pytest.mark.parametrize("k_t", [0.0, 0.02, 0.1, 0.5, 0.95])
@pytest.mark.parametrize("e", [1.0, 1.5, 2.0, 4.0])
def test_uniaxial_strengths_against_a_search_along_the_curve(k_t, e):
    P = 2.75e4
    a, c = 0.5 * (1 + k_t) * P, 0.5 * (1 - k_t) * P

    def principal(t):
        sI, sII = -c + a * math.cos(t), a / e * math.sin(t)
        return sI - sII, sI + sII

    # compressive: sigma_2 = 0 with sigma_1 < 0, on the compressive side of the curve
    t_c = brentq(lambda t: principal(t)[1], math.pi / 2 * 0 + 1e-12, math.pi, xtol=1e-15)
    s1_c, _ = principal(t_c)
    assert s1_c < 0
    assert ell.uniaxial_compressive_strength(P=P, e=e, k_t=k_t) == pytest.approx(-s1_c, rel=1e-11)
    if k_t > 0:
        t_t = brentq(lambda t: principal(t)[0], 0.0, t_c, xtol=1e-15)
        assert ell.uniaxial_tensile_strength(P=P, e=e, k_t=k_t) == pytest.approx(principal(t_t)[1], rel=1e-9)
    else:
        assert ell.uniaxial_tensile_strength(P=P, e=e, k_t=k_t) == 0.0


def test_uniaxial_compressive_strength_of_the_standard_ellipse():
    assert ell.uniaxial_compressive_strength(P=1.0, e=2.0, k_t=0.0) == pytest.approx(0.4)
    assert ell.uniaxial_compressive_strength(P=1.0, e=1.0, k_t=0.0) == pytest.approx(1.0)


# ------------------------------------------------------------------ 3. quadratic free drift

DRAG = {"rho_a": 1.3, "C_da": 1.2e-3, "rho_w": 1026.0, "C_dw": 5.5e-3}


@pytest.mark.parametrize("f", [0.0, 1.44e-4, -1.3e-4])
@pytest.mark.parametrize("alpha_deg,beta_deg", [(0.0, 0.0), (22.5, 22.5), (-10.0, 25.0), (0.0, -60.0)])
@pytest.mark.parametrize("current", [(0.0, 0.0), (0.1, -0.05)])
@pytest.mark.parametrize("tilt", [False, True])
def test_quadratic_free_drift_balances_to_round_off(f, alpha_deg, beta_deg, current, tilt):
    kw = dict(
        DRAG,
        U_a=7.0,
        V_a=-4.0,
        m=910.0 * 1.3,
        f=f,
        alpha_deg=alpha_deg,
        beta_deg=beta_deg,
        U_w=current[0],
        V_w=current[1],
        A=0.9,
        geostrophic_tilt=tilt,
    )
    u, v = qd.quadratic_free_drift_velocity(**kw)
    rx, ry = qd.quadratic_momentum_residual(u, v, **kw)
    scale = DRAG["rho_a"] * DRAG["C_da"] * (7.0**2 + 4.0**2)
    assert abs(rx) < 1e-12 * scale and abs(ry) < 1e-12 * scale
    # an independent root finder from the free-drift guess lands on the same velocity
    ref = fsolve(lambda x: qd.quadratic_momentum_residual(x[0], x[1], **kw), [0.1, 0.1], xtol=1e-12)
    assert np.allclose([u, v], ref, atol=1e-10)


def test_quadratic_free_drift_limit_without_coriolis_or_turning():
    u, v = qd.quadratic_free_drift_velocity(
        **DRAG, U_a=9.3 * math.cos(1.0), V_a=9.3 * math.sin(1.0), m=910.0, f=0.0, alpha_deg=0.0, beta_deg=0.0
    )
    ratio = math.sqrt(DRAG["rho_a"] * DRAG["C_da"] / (DRAG["rho_w"] * DRAG["C_dw"]))
    assert math.hypot(u, v) == pytest.approx(ratio * 9.3, rel=1e-14)
    assert math.atan2(v, u) == pytest.approx(1.0, rel=1e-14)


def test_quadratic_free_drift_turns_right_in_the_north_and_slows():
    kw = dict(DRAG, U_a=10.0, V_a=0.0, m=910.0 * 2.0, alpha_deg=0.0, beta_deg=0.0)
    u0, v0 = qd.quadratic_free_drift_velocity(**kw, f=0.0)
    u1, v1 = qd.quadratic_free_drift_velocity(**kw, f=1.4e-4)
    assert v1 < 0 and math.hypot(u1, v1) < math.hypot(u0, v0)


def test_quadratic_free_drift_refuses_what_it_cannot_solve():
    with pytest.raises(ValueError, match="rho_w C_dw"):
        qd.quadratic_free_drift_velocity(
            rho_a=1.3,
            C_da=1e-3,
            rho_w=1026.0,
            C_dw=0.0,
            U_a=1.0,
            V_a=0.0,
            m=900.0,
            f=1e-4,
            alpha_deg=0.0,
            beta_deg=0.0,
        )
    with pytest.raises(ValueError, match="beta"):
        qd.quadratic_free_drift_velocity(**DRAG, U_a=1.0, V_a=0.0, m=900.0, f=1e-4, alpha_deg=0.0, beta_deg=80.0)


# ------------------------------------------------------------------ 4. the one-cell channel

# J.-F. Lemieux's parameters in CICE-Consortium/CICE issue 687
CHANNEL = ell.ChannelParams(
    P=2.75e4, e=2.0, k_t=0.0, delta_min=2e-9, width=20e3, rho_a=1.2, C_da=1.2e-3, rho_w=1026.0, C_dw=5.5e-3
)


def lemieux_687(ua):
    """The formulas of the issue's script, A = 1 (uastar, uplast, uvisc)."""
    p = CHANNEL
    ratio = p.rho_a * p.C_da / (p.rho_w * p.C_dw)
    uastar = math.sqrt((0.5 * p.e * p.delta_min * p.width) ** 2 / ratio + p.P / (p.rho_a * p.C_da * p.e * p.width))
    if ua >= uastar:
        return uastar, math.sqrt(ratio * ua**2 - p.P / (p.rho_w * p.C_dw * p.e * p.width))
    B = p.P / (p.rho_w * p.C_dw * p.e**2 * p.width**2 * p.delta_min)
    return uastar, -B + math.sqrt(B**2 + ratio * ua**2)


def test_channel_reproduces_the_issue_687_formulas():
    ua_star = ell.channel_threshold_wind(CHANNEL)
    assert ua_star == pytest.approx(lemieux_687(1.0)[0], rel=1e-14)
    for ua in (0.5 * ua_star, 0.99 * ua_star, 2.0 * ua_star, 30.0):
        # the issue's -B + sqrt(B^2 + q) loses digits to cancellation in the viscous branch
        assert ell.channel_speed(ua, CHANNEL) == pytest.approx(lemieux_687(ua)[1], rel=1e-6)


@pytest.mark.parametrize("k_t", [0.0, 0.1])
@pytest.mark.parametrize("turn", [0.0, 25.0])
def test_channel_speed_balances_the_stress_of_the_law(k_t, turn):
    p = ell.ChannelParams(**{**CHANNEL.__dict__, "k_t": k_t, "alpha_deg": turn, "beta_deg": turn, "A": 0.95})
    ua_star = ell.channel_threshold_wind(p)
    for ua in (0.3 * ua_star, 0.999 * ua_star, 1.001 * ua_star, 3 * ua_star):
        u = ell.channel_speed(ua, p)
        assert abs(ell.channel_residual(u, ua, p)) < 1e-10 * p.air * ua * ua
    # continuous at the threshold, at the speed where Delta = delta_min
    assert ell.channel_speed(ua_star, p) == pytest.approx(p.threshold_speed, rel=1e-9)
    assert ell.channel_speed(ua_star * (1 - 1e-9), p) == pytest.approx(p.threshold_speed, rel=1e-6)


def test_channel_limits():
    p = CHANNEL
    ratio = math.sqrt(p.rho_a * p.C_da / (p.rho_w * p.C_dw))
    # no strength: free drift, for any wind
    free = ell.ChannelParams(**{**p.__dict__, "P": 0.0})
    assert ell.channel_speed(10.0, free) == pytest.approx(ratio * 10.0, rel=1e-14)
    # strong wind: the plastic wall stress becomes negligible
    assert ell.channel_speed(1e4, p) == pytest.approx(ratio * 1e4, rel=1e-5)
    # delta_min -> 0: the threshold is the plastic wall stress alone
    rigid = ell.ChannelParams(**{**p.__dict__, "delta_min": 1e-20})
    plastic_only = math.sqrt(p.P / (p.rho_a * p.C_da * p.e * p.width))
    assert ell.channel_threshold_wind(rigid) == pytest.approx(plastic_only)
    assert ell.channel_speed(0.5 * ell.channel_threshold_wind(rigid), rigid) < 1e-12
    # the tensile factor widens the ellipse's shear half-width by (1 + k_t)
    tens = ell.ChannelParams(**{**rigid.__dict__, "k_t": 0.21})
    assert ell.channel_threshold_wind(tens) == pytest.approx(1.1 * plastic_only, rel=1e-12)


# ------------------------------------------------------------------ 5. the straight coast

COAST = {
    "wind_speed": 9.3,
    "zeta_deg": 45.0,
    "width": 112e3,
    "rho_a": 1.3,
    "C_da": 1.2e-3,
    "alpha_deg": 22.5,
    "rho_w": 1026.0,
    "C_dw": 5.5e-3,
    "beta_deg": 22.5,
    "f": 1.44e-4,
    "rho_i": 910.0,
    "P_star": 2.75e4,
    "e": 2.0,
    "k_t": 0.0,
    "delta_min": 2e-9,
}


@pytest.mark.parametrize("k_t", [0.0, 0.05])
def test_straight_coast_satisfies_the_1d_momentum_balance(k_t):
    sol = ell.straight_coast_elliptical(**{**COAST, "k_t": k_t})
    assert sol.applicable, sol.reason
    x = np.linspace(5e3, 107e3, 40)
    dx = 20.0
    kw = {
        "P_star": COAST["P_star"],
        "C_strength": 20.0,
        "e": COAST["e"],
        "k_t": k_t,
        "delta_min": COAST["delta_min"],
    }

    def stresses(xx):
        _v, dvdx, _p, h = sol.at(xx)
        s11, _, s12 = ell.stress(0.0, 0.0, 0.5 * dvdx, h, 1.0, **kw)
        return s11, s12

    (a11, a12), (b11, b12) = stresses(x + dx), stresses(x - dx)
    ds11, ds12 = (a11 - b11) / (2 * dx), (a12 - b12) / (2 * dx)
    v, dvdx, _p, h = sol.at(x)
    assert np.all(dvdx < 0) and np.all(np.abs(dvdx) / COAST["e"] > COAST["delta_min"])
    tax, tay = ell.quadratic_air_stress_components(9.3, math.radians(45.0), 1.3, 1.2e-3, 22.5)
    b = math.radians(22.5)
    m = 910.0 * h
    fx = tax + 1026.0 * 5.5e-3 * v * v * math.sin(b) + m * COAST["f"] * v
    fy = tay - 1026.0 * 5.5e-3 * v * v * math.cos(b)
    scale = math.hypot(tax, tay)
    assert np.max(np.abs(ds11 + fx)) < 1e-6 * scale
    assert np.max(np.abs(ds12 + fy)) < 1e-6 * scale


def test_straight_coast_water_drag_matches_the_drag_module():
    sol = ell.straight_coast_elliptical(**COAST)
    v = float(sol.at(50e3)[0])
    wx, wy = qd.quadratic_water_stress(0.0, v, rho_w=1026.0, C_dw=5.5e-3, beta_deg=22.5)
    b = math.radians(22.5)
    assert wx == pytest.approx(1026.0 * 5.5e-3 * v * v * math.sin(b))
    assert wy == pytest.approx(-1026.0 * 5.5e-3 * v * v * math.cos(b))


def test_straight_coast_limits():
    sol = ell.straight_coast_elliptical(**COAST)
    assert sol.mu == pytest.approx(0.5)
    v, _dvdx, p, h = sol.at(np.array([0.0, 112e3]))
    # at the free edge (no ice mass) v solves the quadratic without Coriolis, Eq. 41's analogue
    tax, tay = ell.quadratic_air_stress_components(9.3, math.radians(45.0), 1.3, 1.2e-3, 22.5)
    b, c = math.radians(22.5), 1026.0 * 5.5e-3
    v0 = math.sqrt((tay - 0.5 * tax) / (c * (math.cos(b) + 0.5 * math.sin(b))))
    assert v[0] == pytest.approx(v0, rel=1e-12)
    assert p[0] == 0.0 and h[0] == 0.0 and p[1] > 0 and v[1] < v[0]
    # f = 0: v is uniform, the ice cannot be plastic, and there is no steady state
    none = ell.straight_coast_elliptical(**{**COAST, "f": 0.0})
    assert not none.applicable and "not plastic" in none.reason
    # an offshore wind does not drive the assumed state
    assert not ell.straight_coast_elliptical(**{**COAST, "zeta_deg": 225.0}).applicable
