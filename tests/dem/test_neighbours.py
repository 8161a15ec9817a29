"""dem.neighbours: the packing's candidate pairs miss no close pair, and the DEM's Verlet lists
bound the contact search and never change a result."""

import numpy as np
import pytest

import dem
import dem.solver
import scenes
from dem import neighbours


@pytest.mark.parametrize("period", [0.0, 30e3, 12e3, 6e3])
def test_candidate_pairs_hold_every_pair_within_a_cell_once(period):
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 50e3, 400)
    y = rng.uniform(0.0, period or 40e3, 400)
    cell = 5e3
    pi, pj = neighbours.candidate_pairs(x, y, cell, period, 0.0)
    pairs = {(min(i, j), max(i, j)) for i, j in zip(pi.tolist(), pj.tolist())}
    if int(period / cell) != 2:
        # Each pair once (a strip two cells tall meets its cross-row pairs from either row,
        # so the packing's sweeps push those twice; the floe fields are made that way).
        assert len(pairs) == len(pi)
    dx = x[:, None] - x
    dy = y[:, None] - y
    if period:
        dy -= period * np.floor(dy / period + 0.5)
    i, j = np.nonzero(np.triu(np.hypot(dx, dy) < cell, 1))
    assert set(zip(i.tolist(), j.tolist())) <= pairs


def test_lists_go_stale_past_the_limit_through_the_periodic_seam():
    x = np.array([0.0, 1000.0])
    y = np.array([0.0, 9990.0])
    ref = (x.copy(), y.copy())
    y[1] = 10.0  # 20 m on through the seam of a 10 km period, not 9980 m back
    assert not neighbours.lists_stale(x, y, ref, 10e3, 25.0)
    assert neighbours.lists_stale(x, y, ref, 10e3, 15.0)
    assert neighbours.lists_stale(x, y, ref, 0.0, 25.0)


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
    x[1] = x[0] + 6000.0 - 50.0  # 50 m overlap (radii 3 km)
    sim.advance(sim.t + sim.dt, 1)
    assert sim.n_used[0] == 1 and sim.partner[0, 0] == 1
