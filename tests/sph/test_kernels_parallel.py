"""The parallel time loop on a scene large enough to use every thread (the straight coast runs
on one): the same bits on one and two threads; and the neighbour lists hold every pair."""

import numba
import numpy as np
import pytest

import sph
from sph import neighbours, solver
from tests.sph.helpers import scene_from


def _patch(side=70):
    """A disordered, compressed, periodic patch of side**2 particles (above the parallel threshold)."""
    L = side * 7000.0
    return scene_from(
        "free_drift",
        {
            "ice.region": {"kind": "rectangle", "x": [0.0, L], "y": [0.0, L]},
            "domain.periodic_y": L,
            "sph.dt": 20.0,
            "time.t_end": 3600.0,
            "time.output_interval": 600.0,
        },
    )


def _shake(sim, seed=0):
    rng = np.random.default_rng(seed)
    n = sim.n
    sim.x += rng.uniform(-0.2, 0.2, n) * 7000.0
    sim.y += rng.uniform(-0.2, 0.2, n) * 7000.0
    sim.u[:] = rng.normal(0, 0.5, n)
    sim.v[:] = rng.normal(0, 0.5, n)
    sim.rho[:] = sim.num.rho_0 * (1 + rng.uniform(0, 0.03, n))


def _run(threads, t_end=600.0):
    scene = _patch()
    sim = sph.Simulation(scene, {**scene.numerics("sph"), "threads": threads})
    _shake(sim)
    sim.advance(t_end, 10**6)
    assert sim.status == "ok", sim.reason
    return sim


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
def test_parallel_loop_bit_identical_on_one_and_two_threads():
    a = _run(1)
    b = _run(2)
    assert a.n >= solver.PARALLEL_MIN_PARTICLES and b.loop_threads == 2
    assert a.diagnostics()["sorts"] >= 1  # the lists were rebuilt in the loop
    for k in ("x", "y", "u", "v", "rho", "p"):
        assert np.array_equal(a.fields()[k], b.fields()[k]), k
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def test_lists_hold_every_pair_within_the_reach_once():
    scene = _patch(side=20)
    sim = sph.Simulation(scene)
    _shake(sim, seed=2)
    sim.advance(600.0, 10**6)
    sim.build_lists()
    n, reach, period = sim.n, sim.prm.reach, sim.prm.period
    dx = sim.x_ref[:, None] - sim.x_ref[None, :]
    dy = sim.y_ref[:, None] - sim.y_ref[None, :]
    for i in range(0, n, 7):
        run = slice(int(sim.nl_start[i]), int(sim.nl_start[i + 1]))
        assert (run.stop - run.start) % neighbours.LIST_PAD == 0
        j, img = sim.nl[run].astype(np.int64), sim.nl_img[run].astype(np.int64)
        real = ~((j == i) & (img == 0))  # padding is the particle itself
        found = sorted(zip(j[real], img[real]))
        want = []
        for w in (-2, -1, 0, 1, 2):
            d2 = dx[i] ** 2 + (dy[i] - w * period) ** 2
            want += [(k, w) for k in np.nonzero(d2 < reach * reach)[0] if not (k == i and w == 0)]
        assert found == sorted(want), i
