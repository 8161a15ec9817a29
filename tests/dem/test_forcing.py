"""External forces on a lone floe: free drift, spin decay, Coriolis sense."""

import math

import numpy as np
import pytest

import analytic
import dem


def test_lone_floe_reaches_the_analytic_free_drift(make_lone_floe):
    scene = make_lone_floe(t_end=3 * 86400.0)
    sim = dem.Simulation(scene, {})
    assert sim.advance(scene.time.t_end, 10**7)
    f = sim.fields()
    # The steady balance of Eqs. 4-5 without stress, solved as a 2x2 linear system.
    ph, wind = scene.physics, scene.wind
    a, b = ph.alpha, ph.beta
    tau = ph.C_a * np.array([wind.U * math.cos(a) - wind.V * math.sin(a),
                             wind.U * math.sin(a) + wind.V * math.cos(a)])
    rho_h_f = ph.rho * ph.h_ice * ph.f
    A = np.array([[-ph.C_w * math.cos(b), rho_h_f + ph.C_w * math.sin(b)],
                  [-(rho_h_f + ph.C_w * math.sin(b)), -ph.C_w * math.cos(b)]])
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
    # The half-step lag of the velocity-dependent terms changes the rate by about k dt / 4.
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
