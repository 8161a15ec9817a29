"""The compiled passes against plain formulas and conservation laws."""

import math

import numpy as np
import pytest

import sph
from comparisons.baselines import sph_numpy
from sph import rheology
from sph.solver import disordered
from tests.sph.helpers import QUIET, lone_particle, scene_from


def _quiet_square(changes=None):
    """free_drift's ice as a 70 km square, with no wind, water drag or Coriolis."""
    quiet = {f"physics.{k}": v for k, v in QUIET.items()}
    square = {"kind": "rectangle", "x": [0.0, 70e3], "y": [0.0, 70e3]}
    return scene_from("free_drift", {**quiet, "ice.region": square, **(changes or {})})


def _disordered(scene, seed=0, jitter=0.15, speed=0.05):
    return disordered(scene, None, seed, jitter, speed)


@pytest.mark.parametrize("name", ["straight_coast", "corner_coast"])
def test_compiled_passes_equal_the_numpy_formulas(name):
    sim = _disordered(scene_from(name))
    ref = sph_numpy.evaluate(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.prm, sim.segs, sim.arcs, 1.0)
    scale_a = np.abs(ref["ax"]).max() + np.abs(ref["ay"]).max()
    assert np.allclose(sim.ax, ref["ax"], rtol=0, atol=1e-11 * scale_a)
    assert np.allclose(sim.ay, ref["ay"], rtol=0, atol=1e-11 * scale_a)
    assert np.allclose(sim.drho, ref["drho"], rtol=0, atol=1e-11 * np.abs(ref["drho"]).max())
    assert np.allclose(sim.p, ref["p"], rtol=1e-13)
    pressed = ref["p"] > 0
    assert np.allclose(sim.eta[pressed], ref["eta"][pressed], rtol=1e-9)


def test_pair_forces_conserve_momentum():
    """No wind, drag, Coriolis or walls: the symmetric stress divergence sums to zero."""
    scene = _quiet_square()
    sim = _disordered(scene, jitter=0.3, speed=0.1)
    total = np.array([sim.ax.sum(), sim.ay.sum()])
    scale = np.abs(sim.ax).sum() + np.abs(sim.ay).sum()
    assert scale > 0
    assert np.all(np.abs(total) <= 1e-14 * scale)


def test_momentum_conserved_over_many_steps():
    scene = _quiet_square({"sph.dt": 5.0})
    sim = _disordered(scene, jitter=0.2, speed=0.05)
    p0 = np.array([sim.u.sum(), sim.v.sum()])
    sim.advance(2000.0, 10_000)
    assert sim.status == "ok"
    p1 = np.array([sim.u.sum(), sim.v.sum()])
    assert np.allclose(p1, p0, rtol=0, atol=1e-12 * np.abs(sim.u).sum())


def test_uniformly_moving_patch_stays_uniform():
    """At the free-drift velocity nothing but the uniform balance acts: no spurious stress."""
    import analytic

    scene = scene_from("free_drift")
    u, v = analytic.free_drift_velocity(scene.physics, scene.wind)
    scene = scene_from("free_drift", {"ice.velocity": [u, v], "time.t_end": 7200.0})
    sim = sph.Simulation(scene)
    assert np.all(sim.p == 0) and np.all(sim.drho == 0)
    sim.advance(7200.0, 10**6)
    f = sim.fields()
    assert np.allclose(f["u"], u, rtol=1e-12) and np.allclose(f["v"], v, rtol=1e-12)
    assert np.all(f["rho"] == sim.num.rho_0)
    d = f["x"] - scene.particle_sites()[:, 0]
    assert np.allclose(d, d[0], rtol=0, atol=1e-6)


def test_stress_on_yield_line_when_plastic():
    rng = np.random.default_rng(3)
    sin_phi = 0.3
    for _ in range(500):
        p = rng.uniform(0, 2e4)
        exx, eyy, exy = rng.normal(0, 1e-6, 3)
        eta = rheology.viscosity(p, exx, eyy, exy, sin_phi, 1e11)
        sxx, syy, txy = rheology.stress(p, eta, exx, eyy, exy)
        mean = 0.5 * (sxx + syy)
        radius = math.hypot(0.5 * (sxx - syy), txy)
        s1, s2 = mean + radius, mean - radius
        if eta < 1e11:
            assert s1 - s2 == pytest.approx((s1 + s2) * sin_phi, rel=1e-12, abs=1e-9)
        else:
            assert s1 - s2 <= (s1 + s2) * sin_phi * (1 + 1e-12) + 1e-9


def test_stress_in_a_run_lies_on_or_inside_the_envelope():
    scene = scene_from("straight_coast", {"time.t_end": 7200.0})
    sim = sph.Simulation(scene)
    sim.advance(7200.0, 10**6)
    rho2 = sim.rho**2
    sxx, syy, txy = sim.sxx * rho2, sim.syy * rho2, sim.txy * rho2
    radius = np.hypot(0.5 * (sxx - syy), txy)
    mean = 0.5 * (sxx + syy)
    plastic = (sim.eta < sim.num.eta_max) & (sim.p > 0)
    assert plastic.sum() > 100
    assert np.allclose(2 * radius[plastic], 2 * mean[plastic] * 0.3, rtol=1e-9)
    assert np.all(2 * radius <= 2 * mean * 0.3 * (1 + 1e-9) + 1e-6)


def _wall_accel(scene, dt=1.0):
    sim = sph.Simulation(scene, {**scene.numerics("sph"), "dt": dt})
    return sim, sim.ax[0], sim.ay[0]


def test_lone_particle_against_a_straight_wall_gets_eqs_25_26():
    beta, d, mu = 6.5e6, 7000.0, 0.3
    gap = 2000.0
    scene = lone_particle(112e3 - gap, 0.0, 0.0, 0.5, [[112e3, -50e3], [112e3, 50e3]])  # sliding
    sim, ax, ay = _wall_accel(scene)
    m = sim.num.mass * scene.physics.h_ice
    fn = beta * (d / 2 - gap)
    assert ax == pytest.approx(-fn / m, rel=1e-12)  # pushed west, into the water
    assert ay == pytest.approx(-mu * fn / m, rel=1e-12)  # friction against the motion
    # Beyond Delta/2 nothing acts.
    scene = lone_particle(112e3 - 3600.0, 0.0, 0.0, 0.05, [[112e3, -50e3], [112e3, 50e3]])
    assert _wall_accel(scene)[1:] == (0.0, 0.0)


def test_lone_particle_on_a_rounded_corner():
    """Inside the concave arc the normal points to the arc centre."""
    pts = [[142e3, -100e3], [142e3, 298.2e3], [0.0, 298.2e3], [0.0, 450e3]]
    cx, cy, R = 142e3 - 7e3, 298.2e3 - 7e3, 7e3
    ang = math.radians(45)
    r = R - 1500.0
    scene = lone_particle(cx + r * math.cos(ang), cy + r * math.sin(ang), 0.0, 0.0, pts)
    sim, ax, ay = _wall_accel(scene)
    m = sim.num.mass * scene.physics.h_ice
    fn = 6.5e6 * (3500.0 - 1500.0)
    assert ax == pytest.approx(-fn / m * math.cos(ang), rel=1e-9)
    assert ay == pytest.approx(-fn / m * math.sin(ang), rel=1e-9)


def test_friction_cap_stops_but_never_reverses():
    """A slow particle: Eq. 26 would reverse it within a step; the cap brings it to rest."""
    scene = lone_particle(112e3 - 2000.0, 0.0, 0.0, 1e-6, [[112e3, -50e3], [112e3, 50e3]])
    dt = 10.0
    sim, ax, ay = _wall_accel(scene, dt=dt)
    assert ay == pytest.approx(-1e-6 / dt, rel=1e-12)
    sim_paper = sph.Simulation(scene, {"beta_bc": 6.5e6, "dt": dt, "wall_friction": "paper"})
    assert abs(sim_paper.ay[0] * dt) > 1e-6  # as printed, it would overshoot
