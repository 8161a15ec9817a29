"""The DEM's Verlet neighbour lists: they bound the contact search and never change a result."""

import numpy as np
import pytest

import dem
import dem.solver
import scenes


def short(name, hours, **over):
    return scenes.load(name, {"time.t_end": hours * 3600.0, "time.output_interval": 1800.0, **over})


def overlapping(sim):
    """Every overlapping pair (i < j) and floe-coast contact (i, n + k), by brute force."""
    x, y = sim.kin[0], sim.kin[1]
    r = sim.props[0]
    cx, cy, cr = sim.coast
    found = set()
    for px, py, pr, code, lower in ((x, y, r, 0, True), (cx, cy, cr, sim.n, False)):
        dx = px[None, :] - x[:, None]
        dy = py[None, :] - y[:, None]
        if sim.period:
            dy -= sim.period * np.floor(dy / sim.period + 0.5)
        a = r[:, None] + pr[None, :] - np.sqrt(dx * dx + dy * dy)
        i, j = np.nonzero(a > 0.0)
        keep = j > i if lower else np.ones(len(i), bool)
        found |= {(int(p), int(q) + code) for p, q in zip(i[keep], j[keep])}
    return found


def records(sim):
    return {(i, int(sim.partner[i, s])) for i in range(sim.n) for s in range(sim.n_used[i])}


@pytest.mark.parametrize("name", ["straight_coast", "corner_coast"])
def test_contact_records_are_exactly_the_overlapping_pairs(name):
    scene = short(name, hours=4.0)
    sim = dem.Simulation(scene, {})
    for t in (3600.0, 7200.0, 14400.0):
        assert sim.advance(t, 10**6)
        assert records(sim) == overlapping(sim)
    assert sim.list_builds > 1 and len(records(sim)) > 100


def test_results_do_not_depend_on_the_skin(monkeypatch):
    """Rows are sorted by partner, so contacts are met (and forces summed) in one order
    whenever and wherever the lists were built; a periodic strip with its coast."""
    scene = short("straight_coast", hours=3.0)
    states = []
    for skin in (0.01, 0.1, 0.6):
        monkeypatch.setattr(dem.solver, "SKIN_OVER_MIN_RADIUS", skin)
        sim = dem.Simulation(scene, {})
        assert sim.advance(scene.time.t_end, 10**7)
        states.append((sim.list_builds, sim.state()))
    assert states[0][0] > states[1][0] > states[2][0]
    for _, st in states[1:]:
        for key in st:
            np.testing.assert_array_equal(st[key], states[0][1][key], err_msg=key)


def test_moving_floes_by_hand_is_seen_without_refresh(two_floes):
    """The lists are checked against where they were built, so a floe put into contact by
    hand (no refresh_forces) is still found on the next step."""
    sim = dem.Simulation(two_floes, {})
    assert sim.n_used.sum() == 0
    x = sim.kin[0]
    x[1] = x[0] + 6000.0 - 50.0   # 50 m overlap (radii 3 km)
    sim.advance(sim.t + sim.dt, 1)
    assert sim.n_used[0] == 1 and sim.partner[0, 0] == 1
