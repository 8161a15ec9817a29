"""External forces (dem.forcing): each term's formula, their sum, and a lone floe's free drift,
spin decay and Coriolis sense."""

import math

import numpy as np
import pytest

import analytic
import dem
from dem import forcing


def test_the_external_force_is_the_sum_of_the_terms_the_scene_needs(make_lone_floe):
    scene = make_lone_floe()
    fc = forcing.scene_forcing(scene)
    assert fc.use_wind and fc.use_drag and fc.use_coriolis
    u, v, w, r = 0.1, -0.05, 2e-4, 3000.0
    area = math.pi * r * r
    m = scene.physics.rho * scene.physics.h_ice * area
    terms = [
        forcing.wind_drag_force(area, fc.tau_ax, fc.tau_ay),
        forcing.water_drag_force(u, v, area, fc.C_w, fc.cos_b, fc.sin_b),
        forcing.coriolis_force(u, v, m, fc.f),
    ]
    fx, fy, tq = forcing.add_external(u, v, w, r, m, area, fc, 1.0, 2.0, 3.0)
    assert fx == pytest.approx(1.0 + sum(t[0] for t in terms), rel=1e-14)
    assert fy == pytest.approx(2.0 + sum(t[1] for t in terms), rel=1e-14)
    assert tq == 3.0 + forcing.water_drag_torque(w, r, fc.C_w, fc.cos_b)
    # The formulas of Eqs. 2-5 (erratum 6), written out here.
    ph = scene.physics
    assert terms[1] == pytest.approx(
        (
            area * ph.C_w * (v * math.sin(ph.beta) - u * math.cos(ph.beta)),
            -area * ph.C_w * (v * math.cos(ph.beta) + u * math.sin(ph.beta)),
        )
    )
    assert terms[2] == pytest.approx((m * ph.f * v, -m * ph.f * u))
    # A term the scene does not need adds nothing: no wind, no water, no rotation.
    calm = forcing.scene_forcing(make_lone_floe({"wind.speed": 0.0, "physics.C_w": 0.0, "physics.f": 0.0}))
    assert not (calm.use_wind or calm.use_drag or calm.use_coriolis)
    assert forcing.add_external(u, v, w, r, m, area, calm, 1.0, 2.0, 3.0) == (1.0, 2.0, 3.0)
    fx_all, fy_all, tq_all = (np.zeros(1) for _ in range(3))
    forcing.external_forces(*(np.array([q]) for q in (u, v, w, r, m, area)), fc, fx_all, fy_all, tq_all)
    assert (fx_all[0], fy_all[0], tq_all[0]) == forcing.add_external(u, v, w, r, m, area, fc, 0.0, 0.0, 0.0)


def test_lone_floe_reaches_the_analytic_free_drift(make_lone_floe):
    scene = make_lone_floe(t_end=3 * 86400.0)
    sim = dem.Simulation(scene, {})
    assert sim.advance(scene.time.t_end, 10**7)
    f = sim.fields()
    # The steady balance of Eqs. 4-5 without stress, solved as a 2x2 linear system.
    ph, wind = scene.physics, scene.wind
    a, b = ph.alpha, ph.beta
    tau = ph.C_a * np.array([wind.U * math.cos(a) - wind.V * math.sin(a), wind.U * math.sin(a) + wind.V * math.cos(a)])
    rho_h_f = ph.rho * ph.h_ice * ph.f
    A = np.array(
        [
            [-ph.C_w * math.cos(b), rho_h_f + ph.C_w * math.sin(b)],
            [-(rho_h_f + ph.C_w * math.sin(b)), -ph.C_w * math.cos(b)],
        ]
    )
    u, v = np.linalg.solve(A, -tau)
    assert (u, v) == pytest.approx(analytic.free_drift_velocity(ph, wind), rel=1e-12)
    err = math.hypot(f["u"][0] - u, f["v"][0] - v) / math.hypot(u, v)
    assert err < 0.01
    assert err < 1e-9  # in fact exact: the steady state of the scheme is the balance itself
    assert f["omega"][0] == 0.0  # translation does not spin a disk


def test_a_floe_pack_in_free_drift_moves_as_one():
    import scenes

    scene = scenes.load("free_drift", {"time.t_end": 2 * 86400.0})
    sim = dem.Simulation(scene, {})
    assert sim.advance(scene.time.t_end, 10**7)
    f = sim.fields()
    u, v = analytic.free_drift_velocity(scene.physics, scene.wind)
    np.testing.assert_allclose(f["u"], u, rtol=1e-6)
    np.testing.assert_allclose(f["v"], v, rtol=1e-6)
    assert sim.diagnostics()["max_overlap_ratio"] == 0.0  # equal forcing per unit mass: no contact


@pytest.mark.parametrize("dt", [None, 2.0])
def test_spin_decays_at_the_derived_rate(dt, make_lone_floe):
    """I dw/dt = -C_w cos(b) w pi r^4 / 2 with I = rho h pi r^4 / 2: w ~ exp(-C_w cos b t / rho h)."""
    scene = make_lone_floe({"wind.speed": 0.0}, t_end=4 * 3600.0)
    sim = dem.Simulation(scene, {} if dt is None else {"dt": dt})
    w0 = 1e-4
    sim.kin[4][:] = w0
    sim.refresh_forces()
    assert sim.advance(scene.time.t_end, 10**7)
    ph = scene.physics
    k = ph.C_w * math.cos(ph.beta) / (ph.rho * ph.h_ice)
    measured = -math.log(sim.fields()["omega"][0] / w0) / scene.time.t_end
    # The half-step lag of the velocity-dependent terms raises the rate by about k dt / 2.
    assert measured == pytest.approx(k, rel=max(1e-4, 0.6 * k * sim.dt))
    f = sim.fields()
    assert f["u"][0] == 0.0 and f["v"][0] == 0.0  # spin does not drive translation


def test_coriolis_turns_motion_to_the_right(make_lone_floe):
    scene = make_lone_floe({"wind.speed": 0.0, "physics.C_w": 0.0}, u=0.1, t_end=600.0)
    sim = dem.Simulation(scene, {})
    assert sim.advance(600.0, 10**6)
    f = sim.fields()
    assert f["v"][0] < 0 < f["u"][0]
    angle = math.atan2(-f["v"][0], f["u"][0])
    assert angle == pytest.approx(scene.physics.f * 600.0, rel=1e-3)
