"""The DEM and pymunk Simulation classes: collisions, conservation, checkpoints, reports."""

import math

import numpy as np
import pytest

import dem
import scenes
from dem import contacts
from dem.rigid import PymunkSimulation


def restitution(sim):
    f = sim.fields()
    return (f["u"][1] - f["u"][0]) / 0.4  # separation over approach speed


@pytest.mark.parametrize("e", [0.7, 0.5])
def test_two_floes_restitution_is_sqrt_K1_over_K2(two_floes, e):
    sim = dem.Simulation(two_floes, {"e": e})
    assert sim.advance(two_floes.time.t_end, 10**6)
    assert restitution(sim) == pytest.approx(math.sqrt(sim.num.K1 / sim.num.K2), rel=0.01)
    assert restitution(sim) == pytest.approx(e, rel=0.01)
    assert sim.partner.max() < 0  # the contact record was dropped once apart


def test_pymunk_restitution_is_the_product_of_elasticities(two_floes):
    sim = PymunkSimulation(two_floes, {})
    assert sim.advance(two_floes.time.t_end, 10**6)
    assert restitution(sim) == pytest.approx(0.7, rel=0.05)


def test_latched_contact_is_kept_until_the_floes_part(two_floes):
    """While 0 < a < nu_0 the force is zero but the record stays; it goes when a <= 0."""
    sim = dem.Simulation(two_floes, {"dt": 5.0})
    seen_latched = False
    while sim.t < two_floes.time.t_end:
        sim.advance(two_floes.time.t_end, 1)
        x = sim.kin[0]
        a = 6000.0 - (x[1] - x[0])
        has = sim.n_used[0] > 0
        assert has == (a > 0)
        if has:
            a_max = sim.hist[0][0, 0]
            nu0 = a_max * (1 - sim.num.K1 / sim.num.K2)
            N = sim.hist[3][0, 0]
            assert N == pytest.approx(contacts.normal_force(a, a_max, sim.num.K1, sim.num.K2))
            if 0 < a < nu0:
                seen_latched = True
                assert N == 0.0
    assert seen_latched


def test_floe_pressure_is_the_contact_sum(two_floes):
    sim = dem.Simulation(two_floes, {})
    sim.advance(2900.0, 10**6)
    assert sim.n_used[0] == 1
    N = sim.hist[3][0, 0]
    f = sim.fields()
    A_rep = math.pi * 3000.0**2 / sim.concentration
    np.testing.assert_allclose(f["p"], 3000.0 * N / (2 * 1.0 * A_rep))
    np.testing.assert_allclose(f["area"], A_rep)


def kinetic_energy(sim):
    x, y, u, v, w = sim.kin
    r, m, inertia, area = sim.props
    return float(np.sum(0.5 * m * (u * u + v * v) + 0.5 * inertia * w * w))


def oblique(mu, e=1.0):
    """A grazing collision: 0.1 m/s closing, 0.6 m/s sliding past, level at contact."""
    scene = scenes.load(
        "two_floes",
        {
            "ice.floes": [
                {"x": -3100.0, "y": -600.0, "diameter": 6000.0, "u": 0.05, "v": 0.3},
                {"x": 3100.0, "y": 600.0, "diameter": 6000.0, "u": -0.05, "v": -0.3},
            ]
        },
    )
    sim = dem.Simulation(scene, {"mu": mu, "e": e})
    E0 = kinetic_energy(sim)
    assert sim.advance(scene.time.t_end, 10**6)
    assert sim.n_used.sum() == 0
    return sim, E0, kinetic_energy(sim)


def test_a_sliding_contact_dissipates_energy():
    sim, E0, E1 = oblique(mu=0.0)
    assert E1 == pytest.approx(E0, rel=1e-3)  # elastic, frictionless: energy kept
    assert np.all(sim.kin[4] == 0.0)
    sim, E0, E1 = oblique(mu=0.3)
    assert E1 < 0.97 * E0  # friction took energy
    assert np.all(np.abs(sim.kin[4]) > 0)  # and spun the floes
    w = sim.kin[4]
    assert w[0] == pytest.approx(w[1])  # equal torques r T on both


def test_pair_forces_conserve_momentum():
    """The straight-coast strip without its coast and forcing: a periodic granular gas."""
    data, _ = scenes.read_table("straight_coast")
    data.pop("coast")
    data = scenes.apply_overrides(
        data,
        {"physics.C_a": 0.0, "physics.C_w": 0.0, "physics.f": 0.0, "wind.speed": 0.0, "time.t_end": 20000.0},
    )
    scene = scenes.Scene.from_dict(data)
    sim = dem.Simulation(scene, {})
    rng = np.random.default_rng(0)
    sim.kin[2][:] = rng.normal(0, 0.2, sim.n)
    sim.kin[3][:] = rng.normal(0, 0.2, sim.n)
    sim.refresh_forces()
    m = sim.props[1]
    p0 = np.array([np.sum(m * sim.kin[2]), np.sum(m * sim.kin[3])])
    scale = np.sum(m * np.hypot(sim.kin[2], sim.kin[3]))
    assert sim.advance(scene.time.t_end, 10**6)
    d = sim.diagnostics()
    assert d["n_contacts"] > 10 and d["max_floe_overlap_ratio"] > 0.01
    p1 = np.array([np.sum(m * sim.kin[2]), np.sum(m * sim.kin[3])])
    assert np.all(np.abs(p1 - p0) < 1e-12 * scale)
    assert np.sum(np.abs(sim.load[0])) > 0  # there were forces to balance


def short(name, hours=2.0, **over):
    return scenes.load(name, {"time.t_end": hours * 3600.0, "time.output_interval": 1800.0, **over})


def test_resume_is_bit_identical_however_steps_are_grouped():
    scene = short("straight_coast", hours=3.0)
    a = dem.Simulation(scene, {})
    assert a.advance(scene.time.t_end, 10**7)
    b = dem.Simulation(scene, {})
    while b.t < 5400.0:
        b.advance(5400.0, 37)
    saved = {k: np.array(v) for k, v in b.state().items()}
    c = dem.Simulation(scene, {})
    c.restore(saved)
    while c.t < scene.time.t_end:
        c.advance(scene.time.t_end, 101)
    assert c.steps == a.steps and c.t == a.t
    sa, sc = a.state(), c.state()
    assert sa.keys() == sc.keys()
    for key in sa:
        np.testing.assert_array_equal(sa[key], sc[key], err_msg=key)
    assert c.diagnostics()["n_contacts"] > 0


def test_advance_lands_exactly_on_the_target(two_floes):
    sim = dem.Simulation(two_floes, {})
    assert sim.advance(1234.567, 10**6)
    assert sim.t == 1234.567
    assert not sim.advance(5000.0, 3) and sim.steps == math.ceil(1234.567 / sim.dt) + 3


def test_instability_stops_the_run_and_says_why(two_floes):
    sim = dem.Simulation(two_floes, {"dt": 1500.0, "K1": 1e8})  # dt far beyond the contact period
    assert not sim.advance(two_floes.time.t_end, 10**6)
    assert sim.status == "unstable"
    assert sim.reason.startswith("step ") and ", t = " in sim.reason and "dt = 1500 s" in sim.reason
    assert "floe" in sim.reason
    assert not sim.advance(two_floes.time.t_end, 10)


def test_a_floe_beyond_the_coast_particles_reach_is_caught_on_the_land_side():
    # A floe far inland (158 km east of the east coast) touches no coast particle, so only
    # the signed-distance check at output time can see that it is through the coast.
    scene = short("corner_coast", hours=1.0)
    sim = dem.Simulation(scene, {})
    sim.kin[0][0], sim.kin[1][0] = 300e3, 100e3
    sim.refresh_forces()
    assert sim.status == "ok"
    assert not sim.advance(1800.0, 10**6)
    assert sim.status == "unstable" and "floe 0" in sim.reason
    assert "crossed the coast" in sim.reason and "on the land side" in sim.reason
    assert sim.t == 1800.0  # the chunk ran; the output so far is kept by the runner


def test_fields_and_diagnostics():
    scene = short("corner_coast", hours=1.0)
    sim = dem.Simulation(scene, {"K1": 2.5e3})
    assert sim.n == 824
    f = sim.fields()
    assert set(f) >= {"x", "y", "u", "v", "r", "omega", "p", "area"}
    assert all(a.shape == (824,) for a in f.values())
    assert np.sum(f["area"]) == pytest.approx(scene.ice.area())
    sim.advance(scene.time.t_end, 10**6)
    d = sim.diagnostics()
    for key in ("max_overlap_ratio", "n_floes", "dt_s", "concentration", "contact_period_s"):
        assert key in d
    assert d["n_coast_particles"] > 1000
    assert d["max_overlap_ratio"] > 0.1 and "K1" in d["note"]  # a very soft K1
    stiff = dem.Simulation(scenes.load("two_floes"), {})
    stiff.advance(6000.0, 10**6)
    assert "note" not in stiff.diagnostics()


def test_pymunk_restore_continues(two_floes):
    scene = short("corner_coast", hours=1.0)
    a = PymunkSimulation(scene, {})
    a.advance(1800.0, 10**6)
    saved = a.state()
    b = PymunkSimulation(scene, {})
    b.restore(saved)
    np.testing.assert_array_equal(b.fields()["x"], a.fields()["x"])
    np.testing.assert_array_equal(b.fields()["p"], a.fields()["p"])
    assert b.advance(3600.0, 10**6) and a.advance(3600.0, 10**6)
    assert b.steps == a.steps and b.status == "ok"
    # Contacts restart cold after a restore: close, not bit-identical.
    assert np.max(np.abs(b.fields()["x"] - a.fields()["x"])) < 50.0
